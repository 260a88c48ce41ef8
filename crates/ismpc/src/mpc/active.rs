//! One axis's QP solved exactly for a guessed active set, by primal-dual active-set steps.
//!
//! With a set of inequality rows held as equalities (ZMP offsets `u_i` at `±foot_size / 2`,
//! kinematic rows at a bound) the QP is equality-constrained. With `F` the free `u`, `A` the
//! held ones, `T = P_FF` (tridiagonal), `B = P_Fe`, `E = P_ee`, `y_0 = T⁻¹ (q_F + P_FA u_A)`,
//! `Y = T⁻¹ B`, `y_g = T⁻¹ g_F`, `γ = g_F' y_g`, `K` the held kinematic rows with bounds `b_K`
//! and `r` the stability row's right-hand side, its KKT conditions reduce to
//! ```text
//! [ E - B'Y       K'   h - B'y_g ] [e]   [ -q_e - P_eA u_A + B'y_0 ]
//! [ K             0    0         ] [μ] = [ b_K                     ]
//! [ (h - B'y_g)'  0    -γ        ] [λ]   [ r - g_A'u_A + g_F'y_0   ]
//! ```
//! with `u_F = -(y_0 + Y e + y_g λ)`; the same matrix with right-hand side `(0, 0, 1)` gives
//! the solution's derivative with respect to `r` ([`Mpc::speculate`]). The point solves the QP
//! when the free rows hold and the held rows' multipliers are non-negative; otherwise the
//! violated rows join the set and the negative ones leave it, at most [`MAX_STEPS`] times
//! before clarabel takes over. From one tick to the next the horizon slides by one sample and
//! the set barely moves, so the last tick's set, shifted, is usually already the answer.

use nalgebra::{DMatrix, DVector};

use super::Mpc;

/// Slack on the primal bounds (m) and on the multipliers' signs (relative to the largest
/// multiplier, at least 1) when a point is checked for optimality.
const PRIMAL_TOL: f64 = 1e-9;
const DUAL_TOL: f64 = 1e-9;

/// Tolerance of [`Mpc::kkt_holds`] (m on the constraints, relative on the stationarity).
const KKT_TOL: f64 = 1e-8;

/// Active-set steps before giving up on a guess.
const MAX_STEPS: usize = 16;

/// An inequality row of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Row {
    /// `±u_i <= foot_size / 2` (`upper`: the `+` row), `u_i` the variable at index `i`.
    Zmp { i: usize, upper: bool },
    /// `lo_k <= e_k - e_{k-1} <= hi_k` (`upper`: the `<= hi` row).
    Kin { k: usize, upper: bool },
}

/// Which inequality rows of one axis hold with equality: `None` free, `Some(upper)` held at
/// the upper (`+foot_size / 2`, `hi`) or lower bound. `zmp` has `C` entries, `kin` one per
/// decision footstep.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct ActiveSet {
    pub(super) zmp: Vec<Option<bool>>,
    pub(super) kin: Vec<Option<bool>>,
}

impl ActiveSet {
    /// From clarabel's slacks `s` and multipliers `z` in logical row order (the stability row,
    /// then `2C` ZMP rows, then `2F'` kinematic rows), `m` decision footsteps: a row is held
    /// when its multiplier exceeds its slack. Both rows of a sample cannot hold (the square is
    /// `foot_size > 0` wide): when an inactive row's multiplier has not decayed below its slack
    /// yet, the row with the smaller slack is the held one.
    pub(super) fn from_clarabel(c: usize, m: usize, s: &[f64], z: &[f64]) -> Option<ActiveSet> {
        if s.len() < 1 + 2 * c + 2 * m || z.len() != s.len() {
            return None;
        }
        let held = |up: usize, lo: usize| match (z[up] > s[up], z[lo] > s[lo]) {
            (false, false) => None,
            (true, false) => Some(true),
            (false, true) => Some(false),
            (true, true) => Some(s[up] <= s[lo]),
        };
        Some(ActiveSet {
            zmp: (0..c).map(|i| held(1 + 2 * i, 2 + 2 * i)).collect(),
            kin: (0..m).map(|k| held(1 + 2 * c + 2 * k, 2 + 2 * c + 2 * k)).collect(),
        })
    }
}

/// An active set with the tick it held at: the guess for the next ticks.
#[derive(Debug, Clone)]
pub(super) struct Warm {
    /// Absolute sample index `round(t / dt)` of the tick.
    n: i64,
    /// Plan indices of its decision footsteps.
    dec: Vec<usize>,
    set: ActiveSet,
}

/// The equality-constrained QP's solution for one active set.
#[derive(Debug, Clone)]
pub(super) struct EqSolution {
    /// `[u_1..u_C, e_0..e_{F'-1}]` (idle slots 0).
    pub(super) x: Vec<f64>,
    /// `dx / dr`, the set held.
    pub(super) dx: Vec<f64>,
    /// The held rows: `(row, multiplier, d multiplier / dr)`.
    pub(super) held: Vec<(Row, f64, f64)>,
    /// The stability row's multiplier.
    lambda: f64,
}

impl Mpc {
    /// Whether [`Mpc::solve_active`] is used: per-axis QPs with the stability row, and
    /// [`crate::config::SolverOptions::active_set`] on.
    pub(super) fn active_set_applies(&self) -> bool {
        self.cfg.solver.active_set && self.cfg.layout != crate::config::QpLayout::Block && self.cfg.stability_constraint
    }

    /// The guess for axis `a` of the prepared tick: the remembered set moved to this tick's
    /// samples (the last sample repeated past its end) and footsteps (new ones free); all free
    /// when nothing is remembered.
    pub(super) fn guess(&self, a: usize) -> ActiveSet {
        let (c, tk) = (self.cfg.control_horizon, &self.tick);
        match &self.warm[a] {
            Some(w) if w.set.zmp.len() == c => {
                let shift = tk.n - w.n;
                ActiveSet {
                    zmp: (0..c).map(|i| w.set.zmp[(i as i64 + shift).clamp(0, c as i64 - 1) as usize]).collect(),
                    kin: tk
                        .dec
                        .iter()
                        .map(|j| w.dec.iter().position(|d| d == j).and_then(|p| w.set.kin.get(p).copied().flatten()))
                        .collect(),
                }
            }
            _ => ActiveSet { zmp: vec![None; c], kin: vec![None; tk.dec.len()] },
        }
    }

    /// Remembers `set` as axis `a`'s active set at the prepared tick.
    pub(super) fn remember(&mut self, a: usize, set: ActiveSet) {
        self.warm[a] = Some(Warm { n: self.tick.n, dec: self.tick.dec.clone(), set });
    }

    /// Axis `a`'s QP from the active set `guess` by active-set steps: the solution and its set,
    /// or None when the steps do not reach the optimum or meet a singular system.
    pub(super) fn solve_active(&self, a: usize, guess: ActiveSet) -> Option<(EqSolution, ActiveSet)> {
        let q = self.q_axis(a);
        let mut set = guess;
        for _ in 0..MAX_STEPS {
            let sol = self.solve_eq(a, &set, &q)?;
            match self.repair(a, &set, &sol.x, sol.held.iter().map(|&(row, z, _)| (row, z))) {
                None if self.kkt_holds(a, &sol, &q) => return Some((sol, set)),
                None => return None,
                Some(next) => set = next,
            }
        }
        None
    }

    /// Checks the point `x` with the held rows' multipliers `held` against axis `a`'s prepared
    /// QP: None when it is optimal (free rows inside their bounds, multipliers non-negative),
    /// else `set` with the violated free rows added and the negative held rows dropped.
    pub(super) fn repair(
        &self,
        a: usize,
        set: &ActiveSet,
        x: &[f64],
        held: impl Iterator<Item = (Row, f64)> + Clone,
    ) -> Option<ActiveSet> {
        let (c, tk) = (self.cfg.control_horizon, &self.tick);
        let half = 0.5 * self.cfg.foot_size;
        let zmax = held.clone().fold(0.0f64, |acc, (_, z)| acc.max(z.abs()));
        let dual_tol = DUAL_TOL * zmax.max(1.0);
        let mut next = set.clone();
        let mut changed = false;
        for (row, z) in held {
            if z < -dual_tol {
                match row {
                    Row::Zmp { i, .. } => next.zmp[i] = None,
                    Row::Kin { k, .. } => next.kin[k] = None,
                }
                changed = true;
            }
        }
        for (i, s) in set.zmp.iter().enumerate() {
            if s.is_none() && x[i].abs() > half + PRIMAL_TOL {
                next.zmp[i] = Some(x[i] > 0.0);
                changed = true;
            }
        }
        for (k, s) in set.kin.iter().enumerate() {
            let v = x[c + k] - if k > 0 { x[c + k - 1] } else { 0.0 };
            let [lo, hi] = tk.kin[a][k];
            if s.is_none() && (v > hi + PRIMAL_TOL || v < lo - PRIMAL_TOL) {
                next.kin[k] = Some(v > hi);
                changed = true;
            }
        }
        changed.then_some(next)
    }

    /// Whether `sol` meets the KKT conditions of axis `a`'s prepared QP (linear term `q`) on the
    /// full matrices ([`Mpc::p_entries`], [`Mpc::a_entries`]), independently of how it was found: every
    /// constraint within [`KKT_TOL`] (m) and `P x + q + A'y` within [`KKT_TOL`] of each
    /// variable's `sum_j |P_ij x_j| + |q_i| + 1` (a near-singular reduced system passes its own
    /// residual check with huge multipliers but fails this one). Signs are [`Mpc::repair`]'s.
    fn kkt_holds(&self, a: usize, sol: &EqSolution, q: &[f64]) -> bool {
        let c = self.cfg.control_horizon;
        let x = &sol.x;
        if self.violation(a, x) > KKT_TOL {
            return false;
        }
        let mut grad = q.to_vec();
        let mut scale: Vec<f64> = q.iter().map(|v| 1.0 + v.abs()).collect();
        self.p_entries(&[a], |r, col, v| {
            grad[r] += v * x[col];
            scale[r] += (v * x[col]).abs();
            if r != col {
                grad[col] += v * x[r];
                scale[col] += (v * x[r]).abs();
            }
        });
        // Multipliers by logical row: stability, 2C ZMP rows, 2F' kinematic rows.
        let mut y = vec![0.0; 1 + self.n_ineq_axis()];
        y[0] = sol.lambda;
        for &(row, z, _) in &sol.held {
            let r = match row {
                Row::Zmp { i, upper } => 1 + 2 * i + usize::from(!upper),
                Row::Kin { k, upper } => 1 + 2 * c + 2 * k + usize::from(!upper),
            };
            y[r] = z;
        }
        self.a_entries(&[a], |r, col, v| grad[col] += v * y[r]);
        grad.iter().zip(&scale).all(|(g, s)| g.abs() <= KKT_TOL * s)
    }

    /// Axis `a`'s prepared QP (linear term `q`, [`Mpc::q_axis`]) with the rows of `set` held as
    /// equalities (module docs): its solution, derivative with respect to the stability row's
    /// right-hand side and the held rows' multipliers. None when the reduced system is singular
    /// or badly solved.
    pub(super) fn solve_eq(&self, a: usize, set: &ActiveSet, q: &[f64]) -> Option<EqSolution> {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let tk = &self.tick;
        let m = tk.dec.len();
        if set.zmp.len() != c || set.kin.len() != m {
            return None;
        }
        let half = 0.5 * self.cfg.foot_size;
        let wz = self.wz();
        if q.len() != c + nf {
            return None;
        }
        let fixed = |i: usize| set.zmp[i].map(|up| if up { half } else { -half });
        let free: Vec<usize> = (0..c).filter(|&i| set.zmp[i].is_none()).collect();
        let nfr = free.len();
        let diag: Vec<f64> = free.iter().map(|&j| self.p_uu(j)).collect();
        let off: Vec<f64> = (1..nfr).map(|l| if free[l] == free[l - 1] + 1 { -wz } else { 0.0 }).collect();
        // Right-hand sides: columns B_k = P_Fe_k, g_F and q_F + P_FA u_A.
        let mut cols: Vec<Vec<f64>> = (0..m).map(|k| free.iter().map(|&j| self.p_ue(j, k)).collect()).collect();
        cols.push(free.iter().map(|&j| self.g[j]).collect());
        cols.push(
            free.iter()
                .map(|&j| {
                    let left = if j > 0 { fixed(j - 1).unwrap_or(0.0) } else { 0.0 };
                    let right = if j + 1 < c { fixed(j + 1).unwrap_or(0.0) } else { 0.0 };
                    q[j] - wz * (left + right)
                })
                .collect(),
        );
        let sol = thomas(&diag, &off, &cols)?;
        let (y, yg, y0) = (&sol[..m], &sol[m], &sol[m + 1]);
        let gf = &cols[m];
        let dot = |p: &[f64], r: &[f64]| p.iter().zip(r).map(|(a, b)| a * b).sum::<f64>();
        let held_u: Vec<(usize, f64)> = (0..c).filter_map(|i| fixed(i).map(|u| (i, u))).collect();
        let kin: Vec<(usize, bool)> = set.kin.iter().enumerate().filter_map(|(k, s)| s.map(|up| (k, up))).collect();
        let n = m + kin.len() + 1;
        let mut mat = DMatrix::<f64>::zeros(n, n);
        let mut rhs = DVector::<f64>::zeros(n);
        for k in 0..m {
            for k2 in 0..m {
                mat[(k, k2)] = self.p_ee(k.min(k2), k.max(k2)) - dot(&cols[k], &y[k2]);
            }
            let v = tk.h[k] - dot(&cols[k], yg);
            mat[(k, n - 1)] = v;
            mat[(n - 1, k)] = v;
            rhs[k] = -q[c + k] - held_u.iter().map(|&(i, u)| self.p_ue(i, k) * u).sum::<f64>() + dot(&cols[k], y0);
        }
        for (r, &(k, upper)) in kin.iter().enumerate() {
            let sgn = if upper { 1.0 } else { -1.0 };
            mat[(m + r, k)] = sgn;
            mat[(k, m + r)] = sgn;
            if k > 0 {
                mat[(m + r, k - 1)] = -sgn;
                mat[(k - 1, m + r)] = -sgn;
            }
            let [lo, hi] = tk.kin[a][k];
            rhs[m + r] = if upper { hi } else { -lo };
        }
        mat[(n - 1, n - 1)] = -dot(gf, yg);
        rhs[n - 1] = tk.stab_rhs[a] - held_u.iter().map(|&(i, u)| self.g[i] * u).sum::<f64>() + dot(gf, y0);
        let mut unit = DVector::<f64>::zeros(n);
        unit[n - 1] = 1.0;
        let lu = mat.clone().lu();
        let (w, dw) = (lu.solve(&rhs)?, lu.solve(&unit)?);
        let scale = 1.0 + mat.amax() * w.amax().max(dw.amax());
        let bad = |w: &DVector<f64>, b: &DVector<f64>| {
            w.iter().any(|v| !v.is_finite()) || (&mat * w - b).amax() > 1e-8 * (scale + b.amax())
        };
        if bad(&w, &rhs) || bad(&dw, &unit) {
            return None;
        }
        let (lam, dlam) = (w[n - 1], dw[n - 1]);
        let mut x = vec![0.0; c + nf];
        let mut dx = vec![0.0; c + nf];
        for &(i, u) in &held_u {
            x[i] = u;
        }
        for (l, &j) in free.iter().enumerate() {
            x[j] = -(y0[l] + (0..m).map(|k| w[k] * y[k][l]).sum::<f64>() + yg[l] * lam);
            dx[j] = -((0..m).map(|k| dw[k] * y[k][l]).sum::<f64>() + yg[l] * dlam);
        }
        for k in 0..m {
            x[c + k] = w[k];
            dx[c + k] = dw[k];
        }
        // ZMP rows' multipliers from the stationarity of their (held) variable,
        // (P x)_i + q_i + g_i λ ± z_i = 0; the kinematic rows' are the system's μ.
        let px = |v: &[f64], i: usize| {
            let mut s = self.p_uu(i) * v[i];
            if i > 0 {
                s -= wz * v[i - 1];
            }
            if i + 1 < c {
                s -= wz * v[i + 1];
            }
            s + (0..m).map(|k| self.p_ue(i, k) * v[c + k]).sum::<f64>()
        };
        let mut held = Vec::with_capacity(held_u.len() + kin.len());
        for &(i, u) in &held_u {
            let upper = u > 0.0;
            let sgn = if upper { 1.0 } else { -1.0 };
            let z = -sgn * (px(&x, i) + q[i] + self.g[i] * lam);
            let dz = -sgn * (px(&dx, i) + self.g[i] * dlam);
            held.push((Row::Zmp { i, upper }, z, dz));
        }
        for (r, &(k, upper)) in kin.iter().enumerate() {
            held.push((Row::Kin { k, upper }, w[m + r], dw[m + r]));
        }
        Some(EqSolution { x, dx, held, lambda: lam })
    }
}

/// Solves `T y = b` for every column `b` of `cols`, `T` symmetric tridiagonal (`diag`, `off`
/// the sub/super-diagonal) and positive definite; None on a non-positive pivot.
fn thomas(diag: &[f64], off: &[f64], cols: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = diag.len();
    // LDL': l_i = off_{i-1} / d_{i-1}, d_i = diag_i - l_i off_{i-1}.
    let mut d = vec![0.0; n];
    let mut l = vec![0.0; n];
    for i in 0..n {
        d[i] = diag[i];
        if i > 0 {
            l[i] = off[i - 1] / d[i - 1];
            d[i] -= l[i] * off[i - 1];
        }
        if d[i] <= 0.0 || !d[i].is_finite() {
            return None;
        }
    }
    Some(
        cols.iter()
            .map(|b| {
                let mut y = b.clone();
                for i in 1..n {
                    y[i] -= l[i] * y[i - 1];
                }
                for i in 0..n {
                    y[i] /= d[i];
                }
                for i in (0..n.saturating_sub(1)).rev() {
                    y[i] -= l[i + 1] * y[i + 1];
                }
                y
            })
            .collect(),
    )
}
