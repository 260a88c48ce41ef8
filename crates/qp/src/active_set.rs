//! The warm-started active-set method (dual, Goldfarb–Idnani type) on the equality-reduced,
//! whitened problem.
//!
//! # The KKT system of a working set
//!
//! For a working set `W` of inequality rows held with equality, the QP becomes equality
//! constrained and its optimum solves
//!
//! ```text
//! [ H     A_eqᵀ  A_Wᵀ ] [ x   ]   [ -g   ]
//! [ A_eq  0      0    ] [ λ   ] = [ b_eq ]
//! [ A_W   0      0    ] [ μ_W ]   [ b_W  ]
//! ```
//!
//! and `x` is the QP's optimum exactly when the rows outside `W` hold (`A_in x <= b_in`) and
//! the held rows pull the right way (`μ_W >= 0`).
//!
//! # How the system is solved
//!
//! Once per solve (the data changes every control step anyway):
//!
//! 1. Householder QR with column pivoting of `A_eqᵀ = Q R Pᵀ` gives the rank `r` of `A_eq`, a
//!    point `x_p` on the equality rows and an orthonormal basis `Z` (`n x (n - r)`) of the
//!    null space of `A_eq`: every feasible `x = x_p + Z y`.
//! 2. The reduced Hessian `H_r = ZᵀHZ = L Lᵀ` (Cholesky; this is where "`H` positive definite
//!    on the null space of `A_eq`" is needed), `g_r = Zᵀ(H x_p + g)`.
//! 3. With `w = Lᵀ y`, `u = L⁻¹ g_r`, `U = L⁻¹ (A_in Z)ᵀ` (column `u_i` per inequality row),
//!    `e = b_in - A_in x_p + Uᵀu` and `v = w + u`, the QP is the least-distance problem
//!
//!    ```text
//!    minimize ½ |v|²   subject to   u_iᵀ v <= e_i   (i = 1..m_in),
//!    ```
//!
//!    with the same inequality multipliers `μ` as the original (`u_iᵀv - e_i = a_iᵀx - b_i`).
//!
//! The working-set KKT system above then reduces to `G_WW μ_W = -e_W`, `v = -U_W μ_W` with the
//! Gram matrix `G = UᵀU`, which is positive definite exactly when the held normals are linearly
//! independent. Its Cholesky factor grows by one row when a row joins `W` (`O(|W|²)`) and is
//! kept up to the removed position when one leaves. `λ` follows from the stationarity
//! `A_eqᵀ λ = -(Hx + g + A_inᵀ μ)` through the same QR.
//!
//! # The iteration
//!
//! Start from the guessed set (the last solve's, or one given): held rows whose normals depend
//! on the ones before them are left out, then the most negative multiplier is dropped until all
//! are `>= 0`. From such a dual-feasible start, the dual method (Goldfarb & Idnani 1983) takes
//! the most violated row `p` (largest violation over `|u_p|`: the distance to the row's plane
//! in the whitened metric) and raises its multiplier `t` while keeping `W` held:
//! `μ_W(t) = μ_W - t G_WW⁻¹ G_Wp`, and `p`'s violation falls at the rate
//! `s = G_pp - G_pW G_WW⁻¹ G_Wp` (the squared distance of `u_p` from the span of `U_W`). The full
//! step `t = violation / s` adds `p`; if some held multiplier reaches 0 first, that row is
//! dropped and the step continues. If `s = 0` (the normal of `p` depends on the held ones) and
//! no held multiplier decreases, no point satisfies the rows: the problem is infeasible (a
//! Farkas certificate, checked on the data). Every full step raises the dual objective, so no
//! working set repeats in exact arithmetic; a repeated set (rounding) stops the method as
//! [`ActiveSetExit::Cycling`], as does the iteration limit. The final point is checked against
//! the KKT conditions of the original data before it is returned; when the check fails, up to
//! two steps of iterative refinement of the working set's KKT system (residuals computed on the
//! original data) come first, which recovers the accuracy the whitening loses when `ZᵀHZ` is
//! ill-conditioned.
//!
//! # Why the warm start
//!
//! Consecutive control steps solve nearly the same QP, whose optimal working set rarely
//! changes. Started on the last step's set, the first iteration usually already satisfies all
//! rows with non-negative multipliers: one KKT solve, against one per row added or released
//! from cold (measured on the WBC-sized bench problem: 1.03 to 2.1 iterations per warm step
//! against 18 to 32 cold).

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use crate::dense::{GrowingCholesky, PivotedQr};
use crate::problem::{kkt_holds_with, shape_check};
use crate::{
    ActiveSetExit, Iterations, KktResiduals, Method, QpError, QpProblem, QpResult, QpSolution, QpStatus, SolveInfo,
};

/// Settings of [`ActiveSetSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveSetSettings {
    /// Most iterations (one iteration = one solve of the working set's KKT system, the first
    /// included; a warm start on the optimal set takes exactly one) before giving up with
    /// [`ActiveSetExit::IterationLimit`]. Count, default 200. Lower bounds the worst-case time of
    /// the active set (each iteration is `O(|W|² + m_in (n - m_eq))` after an `O(n² (m_eq + m_in))`
    /// setup), at the price of more clarabel fallbacks on cold starts: a cold solve takes one
    /// iteration per row added plus one per row released on the way, measured 1.5 to 2.5 per
    /// row active at the optimum on random problems (up to about 80 for `n = 60`,
    /// `m_eq = 30`, `m_in = 100`); warm-started control steps mostly take 1.
    pub max_iterations: usize,
    /// Primal feasibility tolerance, relative: a row `i` counts as violated when
    /// `a_iᵀx - b_i > primal_tolerance · (1 + |b_i|)` (row units, i.e. the units of `b_i`, for
    /// `|b_i| <= 1`). Default `1e-9`. Looser accepts points that violate rows by more and may
    /// stop earlier; tighter than rounding (about `1e-13` for well-scaled data) makes the
    /// method chase noise and fail the final check.
    pub primal_tolerance: f64,
    /// Dual feasibility and stationarity tolerance, relative: a multiplier counts as negative
    /// when `μ_i < -dual_tolerance · max(1, |λ|∞, |μ|∞)` (multiplier units: objective per row
    /// unit), and the final check requires `|Hx + g + A_eqᵀλ + A_inᵀμ|∞ <= dual_tolerance ·
    /// max(1, |Hx|∞, |g|∞, |A_eqᵀλ|∞, |A_inᵀμ|∞)`. Default `1e-9`. Looser keeps rows that
    /// barely push the wrong way (slightly suboptimal, fewer iterations); tighter rejects
    /// ill-conditioned problems (their point fails the check and goes to the fallback).
    pub dual_tolerance: f64,
    /// Linear-dependence tolerance, relative (a sine): a constraint normal whose component
    /// orthogonal to the span of the held ones is below this fraction of its length counts as
    /// dependent (never held: the KKT matrix would be singular); the same test ranks `A_eq`, and
    /// its square bounds the smallest accepted Cholesky pivot of `ZᵀHZ` relative to its largest
    /// diagonal entry. Default `1e-7`. Larger treats nearly parallel rows as parallel (robust,
    /// may misjudge nearly degenerate problems, then the final check sends them to the
    /// fallback); smaller factors nearly singular systems (inaccurate points, same outcome).
    pub dependency_tolerance: f64,
}

impl Default for ActiveSetSettings {
    fn default() -> ActiveSetSettings {
        ActiveSetSettings {
            max_iterations: 200,
            primal_tolerance: 1e-9,
            dual_tolerance: 1e-9,
            dependency_tolerance: 1e-7,
        }
    }
}

impl ActiveSetSettings {
    /// Checks every field: `max_iterations >= 1`, tolerances finite and in `(0, 1)`.
    pub fn validate(&self) -> Result<(), QpError> {
        if self.max_iterations == 0 {
            return Err(QpError::InvalidSettings { name: "max_iterations", value: 0.0, reason: "must be at least 1" });
        }
        for (name, value) in [
            ("primal_tolerance", self.primal_tolerance),
            ("dual_tolerance", self.dual_tolerance),
            ("dependency_tolerance", self.dependency_tolerance),
        ] {
            if !(value > 0.0 && value < 1.0) {
                return Err(QpError::InvalidSettings { name, value, reason: "must be in (0, 1)" });
            }
        }
        Ok(())
    }
}

/// A set of inequality rows held with equality (indices into `A_in`/`b_in`), sorted, without
/// repeats, for a problem with [`ActiveSet::n_in`] inequality rows.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct ActiveSet {
    rows: Vec<usize>,
    n_in: usize,
}

impl ActiveSet {
    /// The set of `rows` (any order, repeats merged) of a problem with `n_in` inequality rows;
    /// [`QpError::ActiveSetOutOfRange`] for a row `>= n_in`.
    pub fn new(n_in: usize, rows: impl IntoIterator<Item = usize>) -> Result<ActiveSet, QpError> {
        let mut rows: Vec<usize> = rows.into_iter().collect();
        if let Some(&row) = rows.iter().find(|&&r| r >= n_in) {
            return Err(QpError::ActiveSetOutOfRange { row, rows: n_in });
        }
        rows.sort_unstable();
        rows.dedup();
        Ok(ActiveSet { rows, n_in })
    }

    /// No row held (a cold start).
    pub fn empty(n_in: usize) -> ActiveSet {
        ActiveSet { rows: Vec::new(), n_in }
    }

    /// The set an interior-point solution points at: the rows whose multiplier exceeds their
    /// slack `b_i - a_iᵀx` (clarabel's `z_i > s_i`). Both slices have one entry per
    /// inequality row, else [`QpError::DimensionMismatch`].
    pub fn from_multipliers_and_slacks(multipliers: &[f64], slacks: &[f64]) -> Result<ActiveSet, QpError> {
        shape_check("slacks", (slacks.len(), 1), (multipliers.len(), 1))?;
        let rows = multipliers.iter().zip(slacks).enumerate().filter(|(_, (z, s))| z > s).map(|(i, _)| i).collect();
        Ok(ActiveSet { rows, n_in: slacks.len() })
    }

    /// The held rows, increasing.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// Inequality rows of the problem the set belongs to.
    pub fn n_in(&self) -> usize {
        self.n_in
    }

    /// Number of held rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// No row held.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Whether inequality row `row` is held.
    pub fn contains(&self, row: usize) -> bool {
        self.rows.binary_search(&row).is_ok()
    }
}

/// The equality-reduced, whitened problem of one solve (see the module docs).
struct Reduced {
    /// Symmetric part of `H`.
    h: DMatrix<f64>,
    /// QR of `A_eqᵀ` (`None` without equality rows).
    qr: Option<PivotedQr>,
    /// Null-space basis of `A_eq`, `n x nr` (`None`: no equality rows, `Z = I`).
    z: Option<DMatrix<f64>>,
    /// Point on the equality rows.
    xp: DVector<f64>,
    /// `ZᵀHZ = L Lᵀ`.
    chol: GrowingCholesky,
    /// `L⁻¹ (A_in Z)ᵀ`, `nr x m_in`.
    u: DMatrix<f64>,
    /// `L⁻¹ g_r`.
    uvec: DVector<f64>,
    /// `b_in - A_in x_p + Uᵀ u`.
    e: DVector<f64>,
    /// `|u_i|²`.
    gdiag: Vec<f64>,
}

impl Reduced {
    fn new(p: &QpProblem, s: &ActiveSetSettings) -> Result<Reduced, ActiveSetExit> {
        let h = p.h_sym();
        // Without equality rows Z = I: the reduced Hessian is H itself and U's rows are A_in's.
        let (qr, z, xp, hr, gr, c, d) = if p.n_eq() == 0 {
            (None, None, DVector::zeros(p.n()), None, p.g().clone(), None, p.b_in().clone())
        } else {
            let qr = PivotedQr::new(&p.a_eq().transpose(), s.dependency_tolerance);
            let r = qr.rank;
            let bperm = DVector::from_iterator(r, qr.perm[..r].iter().map(|&i| p.b_eq()[i]));
            let c1 = qr.r11.tr_solve_upper_triangular(&bperm).ok_or(ActiveSetExit::InconsistentEqualities)?;
            let xp = qr.range_combination(c1.as_slice());
            let req = p.a_eq() * &xp - p.b_eq();
            if req.iter().zip(p.b_eq().iter()).any(|(r, b)| r.abs() > s.primal_tolerance * (1.0 + b.abs())) {
                return Err(ActiveSetExit::InconsistentEqualities);
            }
            let z = qr.null_basis();
            let hz = &h * &z;
            let mut hr = z.tr_mul(&hz);
            hr = (&hr + hr.transpose()) * 0.5;
            let gr = z.tr_mul(&(&h * &xp + p.g()));
            let c = p.a_in() * &z;
            let d = p.b_in() - p.a_in() * &xp;
            (Some(qr), Some(z), xp, Some(hr), gr, Some(c), d)
        };
        let chol = {
            let hr = hr.as_ref().unwrap_or(&h);
            let nr = hr.nrows();
            let max_diag = hr.diagonal().amax();
            let min_pivot = s.dependency_tolerance * s.dependency_tolerance * max_diag;
            let mut chol = GrowingCholesky::new(nr);
            let mut col = Vec::with_capacity(nr);
            for j in 0..nr {
                col.clear();
                col.extend_from_slice(&hr.as_slice()[j * nr..j * nr + j]);
                chol.forward(&mut col);
                let piv = GrowingCholesky::pivot(&col, hr[(j, j)]);
                if !chol.push(&col, piv, min_pivot) {
                    return Err(ActiveSetExit::NotPositiveDefinite);
                }
            }
            chol
        };
        // Uᵀ = C L⁻ᵀ column by column (contiguous in column-major storage, long axpys), then U.
        let mi = p.n_in();
        let nr = chol.len();
        let mut ut = c.unwrap_or_else(|| p.a_in().clone());
        for j in 0..nr {
            let lj = chol.row(j);
            let (done, rest) = ut.as_mut_slice().split_at_mut(j * mi);
            let col = &mut rest[..mi];
            for (k, &ljk) in lj[..j].iter().enumerate() {
                col.iter_mut().zip(&done[k * mi..(k + 1) * mi]).for_each(|(a, b)| *a -= ljk * b);
            }
            let ljj = lj[j];
            col.iter_mut().for_each(|a| *a /= ljj);
        }
        let u = ut.transpose();
        let mut uvec = gr;
        chol.forward(uvec.as_mut_slice());
        let e = d + u.tr_mul(&uvec);
        let gdiag = u.column_iter().map(|c| c.norm_squared()).collect();
        Ok(Reduced { h, qr, z, xp, chol, u, uvec, e, gdiag })
    }

    fn gram(&self, i: usize, j: usize) -> f64 {
        self.u.column(i).dot(&self.u.column(j))
    }

    /// `λ` solving `A_eqᵀ λ = -r` on the independent equality rows (0 on the dependent ones),
    /// in the least-squares sense (the part of `r` outside the range of `A_eqᵀ` is left).
    fn eq_multipliers(&self, p: &QpProblem, r: &DVector<f64>) -> Option<DVector<f64>> {
        let mut lam = DVector::zeros(p.n_eq());
        if let Some(qr) = &self.qr {
            let rhs = -qr.range_coordinates(r);
            let lr = qr.r11.solve_upper_triangular(&rhs)?;
            for (j, &i) in qr.perm[..qr.rank].iter().enumerate() {
                lam[i] = lr[j];
            }
        }
        Some(lam)
    }

    /// `x = x_p + Z L⁻ᵀ (v - u)`.
    fn primal(&self, v: &DVector<f64>) -> Option<DVector<f64>> {
        let mut y = v - &self.uvec;
        self.chol.backward(y.as_mut_slice());
        if !y.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(match &self.z {
            Some(z) => &self.xp + z * y,
            None => y,
        })
    }
}

/// What one run of the method produced.
pub(crate) struct Outcome {
    pub(crate) exit: ActiveSetExit,
    pub(crate) iterations: usize,
    pub(crate) warm_started: bool,
    pub(crate) solution: Option<QpSolution>,
    pub(crate) kkt: Option<KktResiduals>,
}

impl Outcome {
    fn stop(exit: ActiveSetExit, iterations: usize, warm_started: bool) -> Outcome {
        Outcome { exit, iterations, warm_started, solution: None, kkt: None }
    }
}

/// The working set and the growing Cholesky factor of its Gram matrix.
struct Working {
    rows: Vec<usize>,
    held: Vec<bool>,
    chol: GrowingCholesky,
    scratch: Vec<f64>,
}

impl Working {
    /// `L⁻¹ G_{W,p}` into `scratch`, and the pivot `G_pp - |L⁻¹ G_{W,p}|²`.
    fn project(&mut self, red: &Reduced, p: usize) -> f64 {
        self.scratch.clear();
        self.scratch.extend(self.rows.iter().map(|&w| red.gram(w, p)));
        self.chol.forward(&mut self.scratch);
        GrowingCholesky::pivot(&self.scratch, red.gdiag[p])
    }

    /// Holds `p` if its normal is independent of the held ones (`pivot > dep² G_pp`).
    fn try_add(&mut self, red: &Reduced, p: usize, dep2: f64) -> bool {
        let piv = self.project(red, p);
        if self.chol.push(&self.scratch, piv, dep2 * red.gdiag[p]) {
            self.rows.push(p);
            self.held[p] = true;
            true
        } else {
            false
        }
    }

    /// Releases the row at position `j`; false when a later row no longer factors.
    fn remove(&mut self, red: &Reduced, j: usize, dep2: f64) -> bool {
        let r = self.rows.remove(j);
        self.held[r] = false;
        self.chol.truncate(j);
        let later: Vec<usize> = self.rows.drain(j..).collect();
        for p in later {
            self.held[p] = false;
            if !self.try_add(red, p, dep2) {
                return false;
            }
        }
        true
    }

    /// `-G_WW⁻¹ rhs` for `rhs` over the held rows.
    fn solve_neg(&self, rhs: impl Iterator<Item = f64>) -> Vec<f64> {
        let mut x: Vec<f64> = rhs.map(|t| -t).collect();
        self.chol.forward(&mut x);
        self.chol.backward(&mut x);
        x
    }

    fn fingerprint(&self) -> u64 {
        let mut sorted = self.rows.clone();
        sorted.sort_unstable();
        let mut h = DefaultHasher::new();
        sorted.hash(&mut h);
        h.finish()
    }
}

/// One run of the method from `guess` (cold when `None`). The data must be valid.
pub(crate) fn run(p: &QpProblem, guess: Option<&ActiveSet>, s: &ActiveSetSettings) -> Outcome {
    let warm_started = guess.is_some_and(|g| !g.is_empty());
    let red = match Reduced::new(p, s) {
        Ok(r) => r,
        Err(exit) => return Outcome::stop(exit, 0, warm_started),
    };
    let (mi, nr) = (p.n_in(), red.chol.len());
    let dep2 = s.dependency_tolerance * s.dependency_tolerance;
    let mut ws = Working {
        rows: Vec::with_capacity(nr.min(mi)),
        held: vec![false; mi],
        chol: GrowingCholesky::new(nr.min(mi)),
        scratch: Vec::with_capacity(nr.min(mi)),
    };
    if let Some(g) = guess {
        for &r in g.rows() {
            // Rows depending on the ones already held are left out.
            if r < mi && !ws.held[r] {
                ws.try_add(&red, r, dep2);
            }
        }
    }
    let pscale = |i: usize| 1.0 + p.b_in()[i].abs();
    let mut seen: Vec<u64> = Vec::new();
    // The row being added and its multiplier so far.
    let mut pending: Option<(usize, f64)> = None;
    let mut iterations = 0;
    loop {
        if iterations == s.max_iterations {
            return Outcome::stop(ActiveSetExit::IterationLimit, iterations, warm_started);
        }
        iterations += 1;
        let mu0 = ws.solve_neg(ws.rows.iter().map(|&w| red.e[w]));
        let (pr, tau) = match pending {
            Some(pt) => pt,
            None => {
                let scale = mu0.iter().fold(1f64, |a, m| a.max(m.abs()));
                let worst = mu0.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1));
                if let Some((j, &m)) = worst {
                    if m < -s.dual_tolerance * scale {
                        if !ws.remove(&red, j, dep2) {
                            return Outcome::stop(ActiveSetExit::NotPositiveDefinite, iterations, warm_started);
                        }
                        continue;
                    }
                }
                // v = -U_W μ_W and the violations u_iᵀv - e_i = a_iᵀx - b_i.
                let mut v = DVector::zeros(nr);
                for (&w, &m) in ws.rows.iter().zip(&mu0) {
                    v.axpy(-m, &red.u.column(w), 1.0);
                }
                let viol = red.u.tr_mul(&v) - &red.e;
                // Of the violated rows, the one farthest in the whitened metric (violation over
                // |u_i|: the distance of the point from the row's plane); a violated row with a
                // zero normal goes first (it makes the problem infeasible).
                let mut best: Option<(usize, f64)> = None;
                for i in (0..mi).filter(|&i| !ws.held[i]) {
                    if viol[i] / pscale(i) > s.primal_tolerance {
                        let dist = viol[i] / red.gdiag[i].sqrt();
                        if best.is_none_or(|b| dist > b.1) {
                            best = Some((i, dist));
                        }
                    }
                }
                match best {
                    None => return finish(p, &red, &ws, &mu0, &v, s, iterations, warm_started),
                    Some((i, _)) => (i, 0.0),
                }
            }
        };
        // Raise row pr's multiplier from tau, keeping the held rows held.
        let piv = ws.project(&red, pr);
        let gpp = red.gdiag[pr];
        let mut dmu = ws.scratch.clone();
        ws.chol.backward(&mut dmu);
        dmu.iter_mut().for_each(|t| *t = -*t);
        let mu: Vec<f64> = mu0.iter().zip(&dmu).map(|(m, d)| m + tau * d).collect();
        // Violation of pr at the current point: u_pᵀ v - e_p with v = -U_W μ - τ u_p.
        let gwp_mu: f64 = ws.rows.iter().zip(&mu).map(|(&w, m)| red.gram(w, pr) * m).sum();
        let viol_p = -gwp_mu - tau * gpp - red.e[pr];
        let dependent = piv <= dep2 * gpp || ws.chol.len() == ws.chol.capacity();
        let t_full = if dependent { f64::INFINITY } else { (viol_p / piv).max(0.0) };
        // A held multiplier blocks when it decreases; rates below 1e-12 of the largest are
        // rounding (they would move it by less than the dual tolerance before p is added).
        let dmax = dmu.iter().fold(0f64, |a, d| a.max(d.abs()));
        let mut t_dual = f64::INFINITY;
        let mut block = None;
        for (j, (&m, &d)) in mu.iter().zip(&dmu).enumerate() {
            if d < -1e-12 * dmax {
                let t = m.max(0.0) / -d;
                if t < t_dual {
                    t_dual = t;
                    block = Some(j);
                }
            }
        }
        match block {
            Some(j) if t_dual < t_full => {
                pending = Some((pr, tau + t_dual));
                if !ws.remove(&red, j, dep2) {
                    return Outcome::stop(ActiveSetExit::NotPositiveDefinite, iterations, warm_started);
                }
            }
            _ if t_full.is_finite() => {
                if !ws.chol.push(&ws.scratch, piv, dep2 * gpp) {
                    return Outcome::stop(ActiveSetExit::NotPositiveDefinite, iterations, warm_started);
                }
                ws.rows.push(pr);
                ws.held[pr] = true;
                pending = None;
                let fp = ws.fingerprint();
                if seen.contains(&fp) {
                    return Outcome::stop(ActiveSetExit::Cycling, iterations, warm_started);
                }
                seen.push(fp);
            }
            _ => {
                let exit = if certificate_holds(p, &red, &ws, &mu, tau, &dmu, pr, s) {
                    ActiveSetExit::Infeasible
                } else {
                    ActiveSetExit::KktCheckFailed
                };
                return Outcome::stop(exit, iterations, warm_started);
            }
        }
    }
}

/// Checks the Farkas certificate `y = (λ, μ)`, `μ_p = 1`, `μ_W = dμ`: `μ >= 0`,
/// `A_eqᵀλ + A_inᵀμ = r ≈ 0` and `b_eqᵀλ + b_inᵀμ < 0` by more than `r` can explain:
/// every feasible `x` would give `b_eqᵀλ + b_inᵀμ >= rᵀx >= -|r|₁ |x|∞`, so the test is
/// `bᵀy < -primal_tolerance (1 + |b_p|) - |r|₁ X` with `X = 10 max(1, |x|∞)` at the current point
/// (`x` from `v = -U_W μ_W - τ u_p`), and `|r|∞ <= dependency_tolerance · Σ |y_i| |a_i|∞`.
#[allow(clippy::too_many_arguments)]
fn certificate_holds(
    p: &QpProblem,
    red: &Reduced,
    ws: &Working,
    mu_w: &[f64],
    tau: f64,
    dmu: &[f64],
    pr: usize,
    s: &ActiveSetSettings,
) -> bool {
    let mut v = red.u.column(pr) * -tau;
    for (&w, &m) in ws.rows.iter().zip(mu_w) {
        v.axpy(-m, &red.u.column(w), 1.0);
    }
    let Some(x) = red.primal(&v) else { return false };
    let mut mu = DVector::zeros(p.n_in());
    mu[pr] = 1.0;
    for (&w, &d) in ws.rows.iter().zip(dmu) {
        mu[w] = d.max(0.0);
    }
    let at = p.a_in().tr_mul(&mu);
    let Some(lam) = red.eq_multipliers(p, &at) else { return false };
    let res = p.a_eq().tr_mul(&lam) + &at;
    let row_max = |a: &DMatrix<f64>, i: usize| a.row(i).amax();
    let size: f64 = (0..p.n_in()).map(|i| mu[i] * row_max(p.a_in(), i)).sum::<f64>()
        + (0..p.n_eq()).map(|i| lam[i].abs() * row_max(p.a_eq(), i)).sum::<f64>();
    let by = p.b_eq().dot(&lam) + p.b_in().dot(&mu);
    let reach = res.lp_norm(1) * 10.0 * 1f64.max(x.amax());
    res.amax() <= s.dependency_tolerance * size && by < -s.primal_tolerance * (1.0 + p.b_in()[pr].abs()) - reach
}

/// Refinement steps [`finish`] may take on the working set's KKT system before the check.
const REFINEMENT_STEPS: usize = 2;

/// Builds the point of the optimal working set and checks it against the KKT conditions of the
/// data. When the check fails, up to [`REFINEMENT_STEPS`] steps of iterative refinement on the
/// working set's KKT system are taken first: the residuals `r_d = Zᵀ(Hx + g + A_Wᵀμ_W)` and
/// `r_p = A_W x - b_W` are computed on the original data and the correction solves
/// `ZᵀHZ δy + ZᵀA_Wᵀ δμ = -r_d`, `A_W Z δy = -r_p` with the same factors (this recovers the
/// accuracy the whitening loses when `ZᵀHZ` is ill-conditioned).
#[allow(clippy::too_many_arguments)]
fn finish(
    p: &QpProblem,
    red: &Reduced,
    ws: &Working,
    mu0: &[f64],
    v: &DVector<f64>,
    s: &ActiveSetSettings,
    iterations: usize,
    warm_started: bool,
) -> Outcome {
    let Some(mut x) = red.primal(v) else {
        return Outcome::stop(ActiveSetExit::NotPositiveDefinite, iterations, warm_started);
    };
    let mut mu_w = mu0.to_vec();
    let mut step = 0;
    loop {
        let mut mu = DVector::zeros(p.n_in());
        for (&w, &m) in ws.rows.iter().zip(&mu_w) {
            mu[w] = m.max(0.0);
        }
        // `red.h` is H's symmetric part (exactly symmetric): its product is the gradient of ½ xᵀHx.
        let hx = &red.h * &x;
        let ain_mu = p.a_in().tr_mul(&mu);
        let grad = &hx + p.g() + &ain_mu;
        let Some(lam) = red.eq_multipliers(p, &grad) else {
            return Outcome::stop(ActiveSetExit::InconsistentEqualities, iterations, warm_started);
        };
        let (kkt, ok) = kkt_holds_with(p, &x, &lam, &mu, &hx, &ain_mu, s.primal_tolerance, s.dual_tolerance);
        if ok {
            // ½ xᵀHx + gᵀx from the gradient already at hand.
            let objective = 0.5 * x.dot(&hx) + p.g().dot(&x);
            let active_set = ActiveSet { rows: sorted(&ws.rows), n_in: p.n_in() };
            return Outcome {
                exit: ActiveSetExit::Optimal,
                iterations,
                warm_started,
                solution: Some(QpSolution { x, eq_multipliers: lam, in_multipliers: mu, objective, active_set }),
                kkt: Some(kkt),
            };
        }
        if step == REFINEMENT_STEPS {
            return Outcome {
                kkt: Some(kkt),
                ..Outcome::stop(ActiveSetExit::KktCheckFailed, iterations, warm_started)
            };
        }
        step += 1;
        // Unclamped multipliers in the residual: the system is linear in them.
        let mut grad = &red.h * &x + p.g();
        for (&w, &m) in ws.rows.iter().zip(&mu_w) {
            grad.axpy(m, &p.a_in().row(w).transpose(), 1.0);
        }
        let mut rho = match &red.z {
            Some(z) => z.tr_mul(&grad),
            None => grad,
        };
        red.chol.forward(rho.as_mut_slice());
        let mut dmu: Vec<f64> =
            ws.rows.iter().map(|&w| (p.a_in().row(w) * &x)[0] - p.b_in()[w] - red.u.column(w).dot(&rho)).collect();
        ws.chol.forward(&mut dmu);
        ws.chol.backward(&mut dmu);
        let mut dw = -rho;
        for (&w, &d) in ws.rows.iter().zip(&dmu) {
            dw.axpy(-d, &red.u.column(w), 1.0);
        }
        red.chol.backward(dw.as_mut_slice());
        match &red.z {
            Some(z) => x += z * dw,
            None => x += dw,
        }
        mu_w.iter_mut().zip(&dmu).for_each(|(m, d)| *m += d);
    }
}

fn sorted(rows: &[usize]) -> Vec<usize> {
    let mut r = rows.to_vec();
    r.sort_unstable();
    r
}

/// The status an active-set exit maps to when no fallback follows.
fn exit_status(exit: ActiveSetExit) -> QpStatus {
    match exit {
        ActiveSetExit::Optimal => QpStatus::Solved,
        ActiveSetExit::IterationLimit => QpStatus::IterationLimit,
        ActiveSetExit::Infeasible => QpStatus::Infeasible,
        ActiveSetExit::InvalidData => QpStatus::InvalidData,
        ActiveSetExit::Cycling
        | ActiveSetExit::NotPositiveDefinite
        | ActiveSetExit::InconsistentEqualities
        | ActiveSetExit::KktCheckFailed => QpStatus::NumericalError,
    }
}

/// The active-set solver alone (no fallback): see the [module docs](self) for the method.
///
/// It remembers the working set of its last verified solve and starts the next solve from it
/// (a set given through [`ActiveSetSolver::warm_start`] replaces it; a set for another number
/// of inequality rows is ignored and the solve starts cold). A failed solve keeps the set.
/// Most callers want [`crate::Solver`], which adds the clarabel fallback.
#[derive(Debug, Clone, Default)]
pub struct ActiveSetSolver {
    settings: ActiveSetSettings,
    warm: Option<ActiveSet>,
}

impl ActiveSetSolver {
    /// A solver with validated `settings` and no warm start.
    pub fn new(settings: ActiveSetSettings) -> Result<ActiveSetSolver, QpError> {
        settings.validate()?;
        Ok(ActiveSetSolver { settings, warm: None })
    }

    /// The settings.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// Starts the next solve from `set`.
    pub fn warm_start(&mut self, set: &ActiveSet) {
        self.warm = Some(set.clone());
    }

    /// Starts the next solve cold (from the empty set).
    pub fn clear_warm_start(&mut self) {
        self.warm = None;
    }

    /// The set the next solve starts from (that of the last verified solve, or the one given).
    pub fn active_set(&self) -> Option<&ActiveSet> {
        self.warm.as_ref()
    }

    /// Validates `problem` and solves it from the remembered set. Statuses: `Solved`,
    /// `Infeasible` (certificate checked), `IterationLimit`, `NumericalError` (see
    /// [`SolveInfo::active_set_exit`] for why), `InvalidData`.
    pub fn solve(&mut self, problem: &QpProblem) -> QpResult {
        let t0 = Instant::now();
        if let Err(e) = problem.validate() {
            let info = SolveInfo {
                active_set_exit: Some(ActiveSetExit::InvalidData),
                error: Some(e),
                total_time: t0.elapsed(),
                ..SolveInfo::default()
            };
            return QpResult::failed(QpStatus::InvalidData, info, Iterations::default());
        }
        let guess = self.warm.as_ref().filter(|g| g.n_in() == problem.n_in());
        let out = run(problem, guess, &self.settings);
        let elapsed = t0.elapsed();
        let info = SolveInfo {
            warm_started: out.warm_started,
            active_set_exit: Some(out.exit),
            kkt: out.kkt,
            active_set_time: elapsed,
            total_time: elapsed,
            ..SolveInfo::default()
        };
        let iterations = Iterations { active_set: out.iterations, clarabel: 0 };
        match out.solution {
            Some(sol) => {
                self.warm = Some(sol.active_set.clone());
                QpResult { status: QpStatus::Solved, solution: Some(sol), method: Method::ActiveSet, iterations, info }
            }
            None => QpResult::failed(exit_status(out.exit), info, iterations),
        }
    }
}
