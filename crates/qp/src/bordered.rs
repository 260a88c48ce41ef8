//! The bordered-tridiagonal QP and its primal-dual active set: long, banded problems with a few
//! dense variables (the IS-MPC's axis QP, about 160 + 3 variables), solved in `O(n)` per step
//! where a dense method needs `O(n³)` once and `O(n²)` per step.
//!
//! # Problem
//!
//! ```text
//! minimize    ½ xᵀ P x + qᵀ x,              x = (u, v),  u ∈ Rⁿ (banded), v ∈ Rᵐ (border)
//!
//!             P = [ T   B ]                 T: n x n symmetric tridiagonal,
//!                 [ Bᵀ  D ]                 B: n x m, D: m x m symmetric (m small)
//!
//! subject to  gᵀu + hᵀv = r                 one dense equality row
//!             lo_i <= u_i <= hi_i           box rows, i = 0..n
//!             lo_k <= (K v)_k <= hi_k       border rows, K: p x m, k = 0..p
//! ```
//!
//! `P` positive definite, with `T` (and `T` restricted to any subset of the banded variables,
//! which follows) positive definite. Handed to a general solver ([`BorderedQp::to_dense`]) the
//! equality row comes first, then per box row `i` the pair `u_i <= hi_i`, `-u_i <= -lo_i`, then
//! per border row the pair `K_k v <= hi_k`, `-K_k v <= -lo_k`: the row order of
//! [`BorderedSet::from_multipliers_and_slacks`].
//!
//! # One working set
//!
//! With a set of box and border rows held with equality ([`BorderedSet`]) the QP is equality
//! constrained. With `F` the free banded variables and `A` the held ones (at their bound
//! `u_A`), `T_FF` (tridiagonal: the rows and columns of `F`), `y_0 = T_FF⁻¹ (q_F + T_FA u_A)`,
//! `Y = T_FF⁻¹ B_F`, `y_g = T_FF⁻¹ g_F`, `γ = g_Fᵀ y_g`, `K_W` the held border rows (sign `±`
//! by their side) with bounds `b_W`, its KKT conditions reduce to the small system
//!
//! ```text
//! [ D - B_FᵀY        K_Wᵀ  h - B_Fᵀy_g ] [v]   [ -q_v - B_Aᵀu_A + B_Fᵀy_0 ]
//! [ K_W              0     0           ] [μ] = [ b_W                      ]
//! [ (h - B_Fᵀy_g)ᵀ   0     -γ          ] [λ]   [ r - g_Aᵀu_A + g_Fᵀy_0    ]
//! ```
//!
//! (`m + |W| + 1` unknowns, solved by LU) with `u_F = -(y_0 + Y v + y_g λ)`; the `T_FF⁻¹`
//! products are `m + 2` tridiagonal solves (Thomas' algorithm, `O(n)` each). The held box rows'
//! multipliers follow from the stationarity of their variables. The same matrix with
//! right-hand side `(0, 0, 1)` gives the derivative of the solution and of the multipliers with
//! respect to `r`, the working set held ([`BorderedSolution::dx`]): while that set stays
//! optimal the solution is affine in `r` (used to move a solution computed ahead to a changed
//! right-hand side without solving again).
//!
//! # Steps
//!
//! From a guessed set ([`BorderedQp::solve`]): solve the working set; when a free row is
//! violated (beyond [`BorderedSettings::primal_tolerance`]) it joins the set, when a held row's
//! multiplier is negative (beyond [`BorderedSettings::dual_tolerance`], relative) it leaves,
//! all at once; repeat, at most [`BorderedSettings::max_steps`] times. This primal-dual active
//! set has no convergence guarantee from a poor guess (unlike the dense solver's dual method),
//! and is not meant to: started from the last control tick's set it is mostly right at once,
//! and when it does not get there the caller solves the QP with clarabel and takes the set
//! clarabel's point holds. A point is returned only when it passes the KKT conditions on the
//! full data ([`BorderedQp::kkt_holds`]), so no wrong point is handed out, whatever the guess:
//! an infeasible problem never passes.

use nalgebra::{DMatrix, DVector};

use crate::problem::{finite_check, finite_check_s, shape_check, symmetry_check};
use crate::{ActiveSet, ActiveSetExit, QpError, QpProblem};

/// Which bound of a two-sided row holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// `lo <= row`.
    Lower,
    /// `row <= hi`.
    Upper,
}

impl Side {
    /// `+1` for the upper row (`row <= hi`), `-1` for the lower (`-row <= -lo`).
    fn sign(self) -> f64 {
        match self {
            Side::Upper => 1.0,
            Side::Lower => -1.0,
        }
    }

    /// The bound of `[lo, hi]` this side holds at.
    fn of(self, bounds: [f64; 2]) -> f64 {
        match self {
            Side::Upper => bounds[1],
            Side::Lower => bounds[0],
        }
    }

    /// The right-hand side of the row in `≤` form: `hi`, or `-lo`.
    fn rhs(self, bounds: [f64; 2]) -> f64 {
        match self {
            Side::Upper => bounds[1],
            Side::Lower => -bounds[0],
        }
    }
}

/// An inequality row of a [`BorderedQp`], at one side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BorderedRow {
    /// The box row of banded variable `u_i`.
    Box {
        /// Index of the banded variable.
        i: usize,
        /// Which bound.
        side: Side,
    },
    /// Border row `k`, `(K v)_k`.
    Border {
        /// Index of the border row.
        k: usize,
        /// Which bound.
        side: Side,
    },
}

/// A bordered-tridiagonal QP (module docs). The fields are public so that a caller solving one
/// such QP every control tick can refill them in place; [`BorderedQp::validate`] checks them,
/// and every solve checks the sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct BorderedQp {
    /// Diagonal of `T` (`n`).
    pub t_diag: Vec<f64>,
    /// Off-diagonal of `T`, `t_off[i] = T[i][i + 1]` (`n - 1`).
    pub t_off: Vec<f64>,
    /// `B`, the coupling of the banded and the border variables in `P` (`n x m`).
    pub b: DMatrix<f64>,
    /// `D`, the border variables' block of `P` (`m x m`, symmetric).
    pub d: DMatrix<f64>,
    /// Linear cost `q = (q_u, q_v)` (`n + m`).
    pub q: Vec<f64>,
    /// Banded part `g` of the equality row (`n`).
    pub g: Vec<f64>,
    /// Border part `h` of the equality row (`m`).
    pub h: Vec<f64>,
    /// Right-hand side `r` of the equality row.
    pub r: f64,
    /// Box `[lo_i, hi_i]` of each banded variable (`n`).
    pub u_bounds: Vec<[f64; 2]>,
    /// `K`, the border rows (`p x m`).
    pub k: DMatrix<f64>,
    /// Bounds `[lo_k, hi_k]` of each border row (`p`).
    pub k_bounds: Vec<[f64; 2]>,
}

/// Which rows of a [`BorderedQp`] a working set holds: `None` free, `Some(side)` held at that
/// bound; one entry per box row (`n`) and per border row (`p`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct BorderedSet {
    /// Per banded variable.
    pub boxes: Vec<Option<Side>>,
    /// Per border row.
    pub border: Vec<Option<Side>>,
}

impl BorderedSet {
    /// Nothing held (a cold start), for `n` box and `p` border rows.
    pub fn free(n: usize, p: usize) -> BorderedSet {
        BorderedSet { boxes: vec![None; n], border: vec![None; p] }
    }

    /// The set an interior-point solution points at, from the multipliers `mu` and slacks
    /// `slack` of the `2n + 2p` inequality rows in the order of [`BorderedQp::to_dense`]: a row
    /// holds when its multiplier exceeds its slack
    /// ([`ActiveSet::from_multipliers_and_slacks`], the rule of the dense solver). Both rows of
    /// a pair cannot hold (unless `lo = hi`); when the inactive one's multiplier has not yet
    /// decayed below its slack, the row with the smaller slack is the held one.
    /// [`QpError::DimensionMismatch`] for slices of another length.
    pub fn from_multipliers_and_slacks(n: usize, p: usize, mu: &[f64], slack: &[f64]) -> Result<BorderedSet, QpError> {
        shape_check("slacks", (slack.len(), 1), (2 * (n + p), 1))?;
        let held = ActiveSet::from_multipliers_and_slacks(mu, slack)?;
        let mut set = BorderedSet::free(n, p);
        let mut pair = vec![(false, false); n + p];
        for &row in held.rows() {
            let (up, lo) = &mut pair[row / 2];
            *(if row % 2 == 0 { up } else { lo }) = true;
        }
        for (j, &(up, lo)) in pair.iter().enumerate() {
            let side = match (up, lo) {
                (false, false) => None,
                (true, false) => Some(Side::Upper),
                (false, true) => Some(Side::Lower),
                (true, true) => Some(if slack[2 * j] <= slack[2 * j + 1] { Side::Upper } else { Side::Lower }),
            };
            if j < n {
                set.boxes[j] = side;
            } else {
                set.border[j - n] = side;
            }
        }
        Ok(set)
    }
}

/// A held row's multiplier (`>= 0` at the optimum; `P x + q + gλ + Σ sign μ a = 0`) and its
/// derivative with respect to `r`, the working set held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldRow {
    /// The row and its side.
    pub row: BorderedRow,
    /// Its multiplier `μ`, objective units per row unit.
    pub multiplier: f64,
    /// `dμ / dr`.
    pub d_multiplier: f64,
}

/// The solution of a [`BorderedQp`] with a working set held as equalities.
#[derive(Debug, Clone, PartialEq)]
pub struct BorderedSolution {
    /// `x = (u, v)` (`n + m`).
    pub x: Vec<f64>,
    /// `dx / dr`, the set held (`n + m`).
    pub dx: Vec<f64>,
    /// The held rows, box rows by increasing `i` first, then border rows by increasing `k`.
    pub held: Vec<HeldRow>,
    /// The equality row's multiplier `λ`.
    pub lambda: f64,
    /// `dλ / dr`.
    pub d_lambda: f64,
}

/// Settings of [`BorderedQp::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BorderedSettings {
    /// Working sets tried before giving up ([`ActiveSetExit::IterationLimit`]), the guess
    /// included. Default 48. Most ticks need one or two, but a run of held box rows that must
    /// all leave goes one row per step (each release makes its neighbour's multiplier
    /// negative), and such a run of 20-30 rows forms in the IS-MPC's horizon tail once a gait
    /// period. A step is `O(n)`: 48 of them on the IS-MPC's 160-sample axis QP cost less than
    /// one clarabel solve of it.
    pub max_steps: usize,
    /// A free row counts as violated beyond this, absolute, in the row's units. Default `1e-9`.
    pub primal_tolerance: f64,
    /// A held row's multiplier counts as negative below `-dual_tolerance · max(1, max |μ|)`.
    /// Default `1e-9`.
    pub dual_tolerance: f64,
    /// Tolerance of the final check ([`BorderedQp::kkt_holds`]): every row within it (absolute,
    /// row units) and the Lagrangian's gradient within it relative to each variable's
    /// `1 + |q_j| + Σ_l |P_jl x_l|`. Default `1e-8`.
    pub kkt_tolerance: f64,
}

impl Default for BorderedSettings {
    fn default() -> BorderedSettings {
        BorderedSettings { max_steps: 48, primal_tolerance: 1e-9, dual_tolerance: 1e-9, kkt_tolerance: 1e-8 }
    }
}

impl BorderedSettings {
    /// Checks every field: `max_steps >= 1`, tolerances finite and in `(0, 1)`.
    pub fn validate(&self) -> Result<(), QpError> {
        if self.max_steps == 0 {
            return Err(QpError::InvalidSettings { name: "max_steps", value: 0.0, reason: "must be at least 1" });
        }
        for (name, value) in [
            ("primal_tolerance", self.primal_tolerance),
            ("dual_tolerance", self.dual_tolerance),
            ("kkt_tolerance", self.kkt_tolerance),
        ] {
            if !(value > 0.0 && value < 1.0) {
                return Err(QpError::InvalidSettings { name, value, reason: "must be in (0, 1)" });
            }
        }
        Ok(())
    }
}

/// `aᵀb`, summed in order.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>()
}

impl BorderedQp {
    /// Banded variables `n`.
    pub fn n(&self) -> usize {
        self.t_diag.len()
    }

    /// Border variables `m`.
    pub fn m(&self) -> usize {
        self.h.len()
    }

    /// Border rows `p`.
    pub fn p(&self) -> usize {
        self.k_bounds.len()
    }

    /// Checks that the sizes agree (`n` from `t_diag`, `m` from `h`, `p` from `k_bounds`).
    pub fn check_sizes(&self) -> Result<(), QpError> {
        let (n, m, p) = (self.n(), self.m(), self.p());
        shape_check("t_off", (self.t_off.len(), 1), (n.saturating_sub(1), 1))?;
        shape_check("B", self.b.shape(), (n, m))?;
        shape_check("D", self.d.shape(), (m, m))?;
        shape_check("q", (self.q.len(), 1), (n + m, 1))?;
        shape_check("g", (self.g.len(), 1), (n, 1))?;
        shape_check("u_bounds", (self.u_bounds.len(), 1), (n, 1))?;
        shape_check("K", self.k.shape(), (p, m))
    }

    /// [`BorderedQp::check_sizes`], every entry finite (the first offending one named, vectors
    /// as columns), `D` symmetric to [`crate::SYMMETRY_TOLERANCE`]. Not called by the solve
    /// (a non-finite entry fails its final check instead).
    pub fn validate(&self) -> Result<(), QpError> {
        self.check_sizes()?;
        let bounds = |b: &[[f64; 2]]| DMatrix::from_row_slice(b.len(), 2, b.as_flattened());
        finite_check_s("t_diag", &self.t_diag)?;
        finite_check_s("t_off", &self.t_off)?;
        finite_check("B", &self.b)?;
        finite_check("D", &self.d)?;
        finite_check_s("q", &self.q)?;
        finite_check_s("g", &self.g)?;
        finite_check_s("h", &self.h)?;
        finite_check_s("r", &[self.r])?;
        finite_check("u_bounds", &bounds(&self.u_bounds))?;
        finite_check("K", &self.k)?;
        finite_check("k_bounds", &bounds(&self.k_bounds))?;
        symmetry_check(&self.d)
    }

    /// The same QP in the dense general form, rows in the order of the module docs (for
    /// clarabel and the dense solver, and to compare them).
    pub fn to_dense(&self) -> Result<QpProblem, QpError> {
        self.check_sizes()?;
        let (n, m) = (self.n(), self.m());
        let mut h = DMatrix::zeros(n + m, n + m);
        self.p_entries(|r, c, v| {
            h[(r, c)] = v;
            h[(c, r)] = v;
        });
        let rows = 1 + 2 * (n + self.p());
        let mut a = DMatrix::zeros(rows, n + m);
        self.a_entries(|r, c, v| a[(r, c)] = v);
        let b = self.row_rhs();
        let a_eq = a.rows(0, 1).into_owned();
        let a_in = a.rows(1, rows - 1).into_owned();
        QpProblem::new(
            h,
            DVector::from_column_slice(&self.q),
            a_eq,
            DVector::from_element(1, b[0]),
            a_in,
            DVector::from_column_slice(&b[1..]),
        )
    }

    /// `½ xᵀPx + qᵀx`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let mut px = vec![0.0; x.len()];
        self.p_entries(|r, c, v| {
            px[r] += v * x[c];
            if r != c {
                px[c] += v * x[r];
            }
        });
        0.5 * dot(x, &px) + dot(&self.q, x)
    }

    /// Emits the upper triangle of `P` in a fixed order: per banded variable `j` the entry
    /// `(j - 1, j)` of `T` then `(j, j)`; then per border variable `k` its column of `B` and the
    /// entries `(k2, k)`, `k2 <= k`, of `D` (indices into `x`).
    fn p_entries(&self, mut emit: impl FnMut(usize, usize, f64)) {
        let (n, m) = (self.n(), self.m());
        for j in 0..n {
            if j > 0 {
                emit(j - 1, j, self.t_off[j - 1]);
            }
            emit(j, j, self.t_diag[j]);
        }
        for k in 0..m {
            for j in 0..n {
                emit(j, n + k, self.b[(j, k)]);
            }
            for k2 in 0..=k {
                emit(n + k2, n + k, self.d[(k2, k)]);
            }
        }
    }

    /// Emits the rows' nonzero entries `(row, col, value)` in the order of the module docs: the
    /// equality row (0), the box pairs (`1 + 2i`, `2 + 2i`), the border pairs.
    fn a_entries(&self, mut emit: impl FnMut(usize, usize, f64)) {
        let (n, m) = (self.n(), self.m());
        for i in 0..n {
            emit(0, i, self.g[i]);
        }
        for k in 0..m {
            emit(0, n + k, self.h[k]);
        }
        for i in 0..n {
            emit(1 + 2 * i, i, 1.0);
            emit(2 + 2 * i, i, -1.0);
        }
        for r in 0..self.p() {
            let (ru, rl) = (1 + 2 * n + 2 * r, 2 + 2 * n + 2 * r);
            for j in 0..m {
                let v = self.k[(r, j)];
                if v != 0.0 {
                    emit(ru, n + j, v);
                    emit(rl, n + j, -v);
                }
            }
        }
    }

    /// The rows' right-hand sides in the order of [`BorderedQp::a_entries`] (`≤` form).
    fn row_rhs(&self) -> Vec<f64> {
        let mut b = Vec::with_capacity(1 + 2 * (self.n() + self.p()));
        b.push(self.r);
        for &bounds in self.u_bounds.iter().chain(&self.k_bounds) {
            b.extend([Side::Upper.rhs(bounds), Side::Lower.rhs(bounds)]);
        }
        b
    }

    /// `(K v)_k` of `x = (u, v)`.
    fn border_value(&self, x: &[f64], k: usize) -> f64 {
        let n = self.n();
        let mut v = 0.0;
        for j in 0..self.m() {
            let c = self.k[(k, j)];
            if c != 0.0 {
                v += c * x[n + j];
            }
        }
        v
    }

    /// Largest violation of the rows at `x`: `|gᵀu + hᵀv - r|` and every row's excess over its
    /// bound (0 when all hold), row units.
    pub fn violation(&self, x: &[f64]) -> f64 {
        let n = self.n();
        let (u, v) = x.split_at(n.min(x.len()));
        let eq = (v.iter().zip(&self.h).fold(dot(&self.g, u), |acc, (x, h)| acc + h * x) - self.r).abs();
        let boxes = u.iter().zip(&self.u_bounds).map(|(&x, &[lo, hi])| (x - hi).max(-x + lo));
        let border = (0..self.p()).map(|k| {
            let kv = self.border_value(x, k);
            let [lo, hi] = self.k_bounds[k];
            (kv - hi).max(-kv + lo)
        });
        boxes.chain(border).fold(eq.max(0.0), f64::max)
    }

    /// Whether `sol` meets the KKT conditions on the full data, however it was found: every
    /// row within `tol` (absolute, row units) and the Lagrangian's gradient
    /// `P x + q + gλ + Σ ±μ a` within `tol` of each variable's `1 + |q_j| + Σ_l |P_jl x_l|`
    /// (a near-singular reduced system passes its own residual check with huge multipliers but
    /// fails this one). Multiplier signs are [`BorderedQp::next_set`]'s.
    pub fn kkt_holds(&self, sol: &BorderedSolution, tol: f64) -> bool {
        let x = &sol.x;
        let (n, m) = (self.n(), self.m());
        if x.len() != n + m || self.violation(x) > tol {
            return false;
        }
        let mut grad = self.q.clone();
        let mut scale: Vec<f64> = self.q.iter().map(|v| 1.0 + v.abs()).collect();
        // P x, term by term in the order of `p_entries`: T's entries (j - 1, j) and (j, j),
        // then per border variable B's column and D's upper entries.
        let (xu, xv) = x.split_at(n);
        {
            let (gu, su) = (&mut grad[..n], &mut scale[..n]);
            for j in 0..n {
                if j > 0 {
                    let o = self.t_off[j - 1];
                    let (a, b) = (o * xu[j], o * xu[j - 1]);
                    gu[j - 1] += a;
                    su[j - 1] += a.abs();
                    gu[j] += b;
                    su[j] += b.abs();
                }
                let a = self.t_diag[j] * xu[j];
                gu[j] += a;
                su[j] += a.abs();
            }
        }
        let bm = self.b.as_slice();
        for k in 0..m {
            let (mut gk, mut sk) = (grad[n + k], scale[n + k]);
            let (gu, su) = (&mut grad[..n], &mut scale[..n]);
            for (j, &v) in bm[k * n..(k + 1) * n].iter().enumerate() {
                let (a, b) = (v * xv[k], v * xu[j]);
                gu[j] += a;
                su[j] += a.abs();
                gk += b;
                sk += b.abs();
            }
            (grad[n + k], scale[n + k]) = (gk, sk);
            for k2 in 0..=k {
                let v = self.d[(k2, k)];
                let a = v * xv[k];
                grad[n + k2] += a;
                scale[n + k2] += a.abs();
                if k2 != k {
                    let b = v * xv[k2];
                    grad[n + k] += b;
                    scale[n + k] += b.abs();
                }
            }
        }
        // The rows' terms: the equality row's, then the held rows' (a free row's multiplier is
        // zero and adds nothing).
        let lam = sol.lambda;
        for (gi, g) in grad.iter_mut().zip(self.g.iter().chain(&self.h)) {
            *gi += g * lam;
        }
        for held in &sol.held {
            match held.row {
                BorderedRow::Box { i, side } => grad[i] += side.sign() * held.multiplier,
                BorderedRow::Border { k, side } => {
                    for j in 0..m {
                        let v = self.k[(k, j)];
                        if v != 0.0 {
                            grad[n + j] += side.sign() * v * held.multiplier;
                        }
                    }
                }
            }
        }
        grad.iter().zip(&scale).all(|(g, s)| g.abs() <= tol * s)
    }

    /// Checks the point `x` with the held rows' multipliers `held` against the QP for the
    /// working set `set`: `None` when it is optimal for it (free rows inside their bounds,
    /// multipliers non-negative, to `s`'s tolerances), else `set` with the violated free rows
    /// added (at the side they cross) and the negative held rows released.
    pub fn next_set(
        &self,
        set: &BorderedSet,
        x: &[f64],
        held: impl Iterator<Item = (BorderedRow, f64)> + Clone,
        s: &BorderedSettings,
    ) -> Option<BorderedSet> {
        let tol = s.primal_tolerance;
        let zmax = held.clone().fold(0.0f64, |acc, (_, z)| acc.max(z.abs()));
        let dual_tol = s.dual_tolerance * zmax.max(1.0);
        let mut next = set.clone();
        let mut changed = false;
        for (row, z) in held {
            if z < -dual_tol {
                match row {
                    BorderedRow::Box { i, .. } => next.boxes[i] = None,
                    BorderedRow::Border { k, .. } => next.border[k] = None,
                }
                changed = true;
            }
        }
        let crossed = |v: f64, [lo, hi]: [f64; 2]| {
            (v > hi + tol || v < lo - tol).then_some(if v > hi { Side::Upper } else { Side::Lower })
        };
        for (i, held) in set.boxes.iter().enumerate() {
            if let (None, Some(side)) = (held, crossed(x[i], self.u_bounds[i])) {
                next.boxes[i] = Some(side);
                changed = true;
            }
        }
        for (k, held) in set.border.iter().enumerate() {
            if held.is_none() {
                if let Some(side) = crossed(self.border_value(x, k), self.k_bounds[k]) {
                    next.border[k] = Some(side);
                    changed = true;
                }
            }
        }
        changed.then_some(next)
    }

    /// The QP from the working set `guess` by active-set steps (module docs): the solution and
    /// the set it holds, or why it stopped (sizes that disagree: [`ActiveSetExit::InvalidData`];
    /// a singular working-set system or a `T_FF` that is not positive definite:
    /// [`ActiveSetExit::NotPositiveDefinite`]; the final check failed:
    /// [`ActiveSetExit::KktCheckFailed`]; [`BorderedSettings::max_steps`] sets tried:
    /// [`ActiveSetExit::IterationLimit`]).
    pub fn solve(
        &self,
        guess: BorderedSet,
        s: &BorderedSettings,
    ) -> Result<(BorderedSolution, BorderedSet), ActiveSetExit> {
        if self.check_sizes().is_err() || guess.boxes.len() != self.n() || guess.border.len() != self.p() {
            return Err(ActiveSetExit::InvalidData);
        }
        let mut set = guess;
        for _ in 0..s.max_steps {
            let sol = self.solve_set(&set).ok_or(ActiveSetExit::NotPositiveDefinite)?;
            match self.next_set(&set, &sol.x, sol.held.iter().map(|h| (h.row, h.multiplier)), s) {
                None if self.kkt_holds(&sol, s.kkt_tolerance) => return Ok((sol, set)),
                None => return Err(ActiveSetExit::KktCheckFailed),
                Some(next) => set = next,
            }
        }
        Err(ActiveSetExit::IterationLimit)
    }

    /// The QP with the rows of `set` held as equalities (module docs): its solution, the held
    /// rows' multipliers and their derivatives with respect to `r`. `None` when the sizes
    /// disagree, `T_FF` is not positive definite, or the reduced system is singular or badly
    /// solved. Not checked against the other rows (see [`BorderedQp::solve`]).
    pub fn solve_set(&self, set: &BorderedSet) -> Option<BorderedSolution> {
        let (n, m) = (self.n(), self.m());
        if set.boxes.len() != n || set.border.len() != self.p() || self.check_sizes().is_err() {
            return None;
        }
        let q = &self.q;
        // B column-major: B[j][k] at k n + j.
        let bm = self.b.as_slice();
        let fixed = |i: usize| set.boxes[i].map(|side| side.of(self.u_bounds[i]));
        let free: Vec<usize> = (0..n).filter(|&i| set.boxes[i].is_none()).collect();
        let nfr = free.len();
        // Right-hand sides, one column of `nfr` after the other in `rhs`: B_F,k (k < m), g_F,
        // q_F + T_FA u_A; their solutions T_FF⁻¹ (Y, y_g, y_0) in `sol`, the same layout.
        let mut rhs = vec![0.0; (m + 2) * nfr];
        for (l, &j) in free.iter().enumerate() {
            for k in 0..m {
                rhs[k * nfr + l] = bm[k * n + j];
            }
            rhs[m * nfr + l] = self.g[j];
            let left = if j > 0 { fixed(j - 1).map_or(0.0, |u| self.t_off[j - 1] * u) } else { 0.0 };
            let right = if j + 1 < n { fixed(j + 1).map_or(0.0, |u| self.t_off[j] * u) } else { 0.0 };
            rhs[(m + 1) * nfr + l] = q[j] + (left + right);
        }
        let mut sol = rhs.clone();
        thomas(&self.t_diag, &self.t_off, &free, &mut sol)?;
        let col = |k: usize| k * nfr..(k + 1) * nfr;
        let (gf, yg, y0) = (&rhs[col(m)], &sol[col(m)], &sol[col(m + 1)]);
        let held_u: Vec<(usize, f64, Side)> =
            (0..n).filter_map(|i| set.boxes[i].map(|side| (i, side.of(self.u_bounds[i]), side))).collect();
        let kin: Vec<(usize, Side)> =
            set.border.iter().enumerate().filter_map(|(k, s)| s.map(|side| (k, side))).collect();
        let nn = m + kin.len() + 1;
        let mut mat = DMatrix::<f64>::zeros(nn, nn);
        let mut rhs_w = DVector::<f64>::zeros(nn);
        for k in 0..m {
            let bk = &rhs[col(k)];
            for k2 in 0..m {
                mat[(k, k2)] = self.d[(k, k2)] - dot(bk, &sol[col(k2)]);
            }
            let v = self.h[k] - dot(bk, yg);
            mat[(k, nn - 1)] = v;
            mat[(nn - 1, k)] = v;
            rhs_w[k] = -q[n + k] - held_u.iter().map(|&(i, u, _)| bm[k * n + i] * u).sum::<f64>() + dot(bk, y0);
        }
        for (r, &(k, side)) in kin.iter().enumerate() {
            let sgn = side.sign();
            for j in 0..m {
                let c = self.k[(k, j)];
                if c != 0.0 {
                    mat[(m + r, j)] = sgn * c;
                    mat[(j, m + r)] = sgn * c;
                }
            }
            rhs_w[m + r] = side.rhs(self.k_bounds[k]);
        }
        mat[(nn - 1, nn - 1)] = -dot(gf, yg);
        rhs_w[nn - 1] = self.r - held_u.iter().map(|&(i, u, _)| self.g[i] * u).sum::<f64>() + dot(gf, y0);
        let mut unit = DVector::<f64>::zeros(nn);
        unit[nn - 1] = 1.0;
        let lu = mat.clone().lu();
        let (w, dw) = (lu.solve(&rhs_w)?, lu.solve(&unit)?);
        let scale = 1.0 + mat.amax() * w.amax().max(dw.amax());
        let bad = |w: &DVector<f64>, b: &DVector<f64>| {
            w.iter().any(|v| !v.is_finite()) || (&mat * w - b).amax() > 1e-8 * (scale + b.amax())
        };
        if bad(&w, &rhs_w) || bad(&dw, &unit) {
            return None;
        }
        let (lam, dlam) = (w[nn - 1], dw[nn - 1]);
        let mut x = vec![0.0; n + m];
        let mut dx = vec![0.0; n + m];
        for &(i, u, _) in &held_u {
            x[i] = u;
        }
        for (l, &j) in free.iter().enumerate() {
            x[j] = -(y0[l] + (0..m).map(|k| w[k] * sol[k * nfr + l]).sum::<f64>() + yg[l] * lam);
            dx[j] = -((0..m).map(|k| dw[k] * sol[k * nfr + l]).sum::<f64>() + yg[l] * dlam);
        }
        for k in 0..m {
            x[n + k] = w[k];
            dx[n + k] = dw[k];
        }
        // Held box rows' multipliers from the stationarity of their variable,
        // (P x)_i + q_i + g_i λ ± μ_i = 0; the border rows' are the system's μ.
        let px = |v: &[f64], i: usize| {
            let mut s = self.t_diag[i] * v[i];
            if i > 0 {
                s += self.t_off[i - 1] * v[i - 1];
            }
            if i + 1 < n {
                s += self.t_off[i] * v[i + 1];
            }
            s + (0..m).map(|k| bm[k * n + i] * v[n + k]).sum::<f64>()
        };
        let mut held = Vec::with_capacity(held_u.len() + kin.len());
        for &(i, _, side) in &held_u {
            let sgn = side.sign();
            let multiplier = -sgn * (px(&x, i) + q[i] + self.g[i] * lam);
            let d_multiplier = -sgn * (px(&dx, i) + self.g[i] * dlam);
            held.push(HeldRow { row: BorderedRow::Box { i, side }, multiplier, d_multiplier });
        }
        for (r, &(k, side)) in kin.iter().enumerate() {
            held.push(HeldRow { row: BorderedRow::Border { k, side }, multiplier: w[m + r], d_multiplier: dw[m + r] });
        }
        Some(BorderedSolution { x, dx, held, lambda: lam, d_lambda: dlam })
    }
}

/// Solves `T_FF y = b` in place for every column `b` of `cols` (columns of `free.len()` one
/// after the other), `T_FF` the rows and columns `free` (increasing) of the symmetric
/// tridiagonal `T` (`diag`, `off` its sub/super-diagonal; entries between indices that are not
/// neighbours in `T` are zero), positive definite, by its `L D Lᵀ` factor (Thomas' algorithm);
/// `None` on a non-positive pivot.
fn thomas(diag: &[f64], off: &[f64], free: &[usize], cols: &mut [f64]) -> Option<()> {
    let n = free.len();
    if n == 0 {
        return Some(());
    }
    // LDL': l_i = off_{i-1} / d_{i-1}, d_i = diag_i - l_i off_{i-1}.
    let mut d = vec![0.0; n];
    let mut l = vec![0.0; n];
    for i in 0..n {
        d[i] = diag[free[i]];
        if i > 0 {
            let o = if free[i] == free[i - 1] + 1 { off[free[i - 1]] } else { 0.0 };
            l[i] = o / d[i - 1];
            d[i] -= l[i] * o;
        }
        if d[i] <= 0.0 || !d[i].is_finite() {
            return None;
        }
    }
    for y in cols.chunks_exact_mut(n) {
        for i in 1..n {
            y[i] -= l[i] * y[i - 1];
        }
        for (yi, di) in y.iter_mut().zip(&d) {
            *yi /= di;
        }
        for i in (0..n - 1).rev() {
            y[i] -= l[i + 1] * y[i + 1];
        }
    }
    Some(())
}
