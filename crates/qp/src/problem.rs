//! The problem data and the KKT conditions every returned point is checked against.

use nalgebra::{DMatrix, DVector};

use crate::QpError;

/// Largest accepted `|H_ij - H_ji|`, relative to `max(1, max |H_ij|)`, in [`QpProblem::validate`].
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// A dense convex QP with `n` variables, `m_eq` equality and `m_in` inequality rows:
///
/// ```text
/// minimize    ½ xᵀ H x + gᵀ x
/// subject to  A_eq x  = b_eq      (m_eq rows)
///             A_in x <= b_in      (m_in rows)
/// ```
///
/// `H` (`n x n`) symmetric positive semidefinite; the active-set solver needs it positive
/// definite on the null space of `A_eq` (then the solution is unique), clarabel does not. Any
/// `m_eq` or `m_in` may be 0 (`A_eq` is then `0 x n`). Units are the caller's: each row of
/// `A_eq`/`A_in` and its bound share a unit, the multipliers are in objective units per row unit.
///
/// The data is owned. [`QpProblem::new`] checks sizes, finiteness and the symmetry of `H`;
/// the `update_*` methods overwrite values in place in the style of clarabel's `update_P/q/A/b`
/// and refuse ([`QpError::DimensionChanged`]) data of another size, leaving the problem as it
/// was. They do not check the values: every solve calls [`QpProblem::validate`] first and
/// returns [`crate::QpStatus::InvalidData`] on NaN/inf entries.
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    h: DMatrix<f64>,
    g: DVector<f64>,
    a_eq: DMatrix<f64>,
    b_eq: DVector<f64>,
    a_in: DMatrix<f64>,
    b_in: DVector<f64>,
}

/// KKT residuals of a candidate `(x, λ, μ)` in absolute terms, all `>= 0` (∞-norms):
/// with `r(x) = H x + g + A_eqᵀ λ + A_inᵀ μ` the gradient of the Lagrangian
/// `L = ½ xᵀHx + gᵀx + λᵀ(A_eq x - b_eq) + μᵀ(A_in x - b_in)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KktResiduals {
    /// `max |A_eq x - b_eq|` (row units).
    pub equality: f64,
    /// `max (A_in x - b_in)⁺`, the worst inequality violation (row units).
    pub inequality: f64,
    /// `max (-μ)⁺`, the most negative inequality multiplier (multiplier units).
    pub dual_sign: f64,
    /// `max |r(x)|`, stationarity of the Lagrangian (objective gradient units).
    pub stationarity: f64,
    /// `max μ⁺ (b_in - A_in x)⁺` over the inequality rows (objective units).
    pub complementarity: f64,
}

/// Scaled KKT test: which conditions hold for the tolerances `(primal, dual)`.
///
/// - row `i` (either kind) is satisfied when its violation is `<= primal (1 + |b_i|)`;
/// - a multiplier is non-negative when `μ_i >= -dual max(1, |λ|∞, |μ|∞)`;
/// - stationarity holds when `|r(x)|∞ <= dual max(1, |Hx|∞, |g|∞, |A_eqᵀλ|∞, |A_inᵀμ|∞)`;
/// - complementarity holds when `μ_i⁺ (b_i - a_iᵀx)⁺ <= primal (1 + |b_i|) max(1, |λ|∞, |μ|∞)`.
pub(crate) fn kkt_holds(
    p: &QpProblem,
    x: &DVector<f64>,
    lam: &DVector<f64>,
    mu: &DVector<f64>,
    primal: f64,
    dual: f64,
) -> (KktResiduals, bool) {
    kkt_holds_with(p, x, lam, mu, &p.hx(x), &p.a_in.tr_mul(mu), primal, dual)
}

/// [`kkt_holds`] with `hx` = the gradient of `½ xᵀHx` (`(H + Hᵀ) x / 2`, or `H x` for an exactly
/// symmetric `H`) and `ain_mu` = `A_inᵀ μ` already at hand (the active set's final point has
/// them from its own stationarity).
#[allow(clippy::too_many_arguments)]
pub(crate) fn kkt_holds_with(
    p: &QpProblem,
    x: &DVector<f64>,
    lam: &DVector<f64>,
    mu: &DVector<f64>,
    hx: &DVector<f64>,
    ain_mu: &DVector<f64>,
    primal: f64,
    dual: f64,
) -> (KktResiduals, bool) {
    let mut res = KktResiduals::default();
    let mut ok = true;
    let mscale = 1f64.max(lam.amax()).max(mu.amax());
    let req = &p.a_eq * x - &p.b_eq;
    for (r, b) in req.iter().zip(p.b_eq.iter()) {
        res.equality = res.equality.max(r.abs());
        ok &= r.abs() <= primal * (1.0 + b.abs());
    }
    let rin = &p.a_in * x;
    for ((&ax, &b), &m) in rin.iter().zip(p.b_in.iter()).zip(mu.iter()) {
        let r = ax - b;
        res.inequality = res.inequality.max(r.max(0.0));
        ok &= r <= primal * (1.0 + b.abs());
        res.dual_sign = res.dual_sign.max((-m).max(0.0));
        ok &= m >= -dual * mscale;
        let c = m.max(0.0) * (-r).max(0.0);
        res.complementarity = res.complementarity.max(c);
        ok &= c <= primal * (1.0 + b.abs()) * mscale;
    }
    let aeq_l = p.a_eq.tr_mul(lam);
    let mut stationarity = 0f64;
    for i in 0..x.len() {
        stationarity = stationarity.max((hx[i] + p.g[i] + aeq_l[i] + ain_mu[i]).abs());
    }
    res.stationarity = stationarity;
    let sscale = 1f64.max(hx.amax()).max(p.g.amax()).max(aeq_l.amax()).max(ain_mu.amax());
    ok &= res.stationarity <= dual * sscale;
    ok &= x.iter().chain(lam.iter()).chain(mu.iter()).all(|t| t.is_finite());
    (res, ok)
}

/// [`QpError::DimensionMismatch`] naming `matrix` unless its shape `m` is `expected`.
pub(crate) fn shape_check(matrix: &'static str, m: (usize, usize), expected: (usize, usize)) -> Result<(), QpError> {
    if m == expected {
        Ok(())
    } else {
        Err(QpError::DimensionMismatch {
            matrix,
            expected_rows: expected.0,
            expected_cols: expected.1,
            rows: m.0,
            cols: m.1,
        })
    }
}

/// [`QpError::NonFinite`] naming `matrix` and its first NaN or infinite entry.
pub(crate) fn finite_check(matrix: &'static str, m: &DMatrix<f64>) -> Result<(), QpError> {
    // Column-major scan; report the first non-finite entry.
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            let value = m[(r, c)];
            if !value.is_finite() {
                return Err(QpError::NonFinite { matrix, row: r, col: c, value });
            }
        }
    }
    Ok(())
}

fn finite_check_v(matrix: &'static str, v: &DVector<f64>) -> Result<(), QpError> {
    finite_check_s(matrix, v.as_slice())
}

/// [`finite_check`] of a vector held as a slice (`col` 0).
pub(crate) fn finite_check_s(matrix: &'static str, v: &[f64]) -> Result<(), QpError> {
    match v.iter().position(|t| !t.is_finite()) {
        Some(row) => Err(QpError::NonFinite { matrix, row, col: 0, value: v[row] }),
        None => Ok(()),
    }
}

/// [`QpError::NotSymmetric`] for the first pair of `h` (square) differing by more than
/// [`SYMMETRY_TOLERANCE`] times `max(1, max |h_ij|)`.
pub(crate) fn symmetry_check(h: &DMatrix<f64>) -> Result<(), QpError> {
    let n = h.nrows();
    let tol = SYMMETRY_TOLERANCE * 1f64.max(h.amax());
    let v = h.as_slice();
    for c in 0..n {
        // Column c below the diagonal (contiguous, column-major) against row c right of it.
        for (r, &value) in v[c * n + c + 1..(c + 1) * n].iter().enumerate().map(|(i, x)| (c + 1 + i, x)) {
            let transposed = v[r * n + c];
            if (value - transposed).abs() > tol {
                return Err(QpError::NotSymmetric { row: r, col: c, value, transposed });
            }
        }
    }
    Ok(())
}

fn same_shape(matrix: &'static str, old: (usize, usize), new: (usize, usize)) -> Result<(), QpError> {
    if old == new {
        Ok(())
    } else {
        Err(QpError::DimensionChanged { matrix, rows: old.0, cols: old.1, new_rows: new.0, new_cols: new.1 })
    }
}

impl QpProblem {
    /// The QP `min ½ xᵀHx + gᵀx  s.t.  A_eq x = b_eq, A_in x <= b_in`, validated
    /// ([`QpProblem::validate`]). Use `DMatrix::zeros(0, n)` / `DVector::zeros(0)` for an
    /// absent kind of row, or [`QpProblem::unconstrained`] with the `with_*` builders.
    pub fn new(
        h: DMatrix<f64>,
        g: DVector<f64>,
        a_eq: DMatrix<f64>,
        b_eq: DVector<f64>,
        a_in: DMatrix<f64>,
        b_in: DVector<f64>,
    ) -> Result<QpProblem, QpError> {
        let p = QpProblem { h, g, a_eq, b_eq, a_in, b_in };
        p.validate()?;
        Ok(p)
    }

    /// `min ½ xᵀHx + gᵀx` with no rows (`n = g.len()`), validated.
    pub fn unconstrained(h: DMatrix<f64>, g: DVector<f64>) -> Result<QpProblem, QpError> {
        let n = g.len();
        QpProblem::new(h, g, DMatrix::zeros(0, n), DVector::zeros(0), DMatrix::zeros(0, n), DVector::zeros(0))
    }

    /// This problem with its equality rows replaced by `a_eq x = b_eq`, validated.
    pub fn with_equalities(self, a_eq: DMatrix<f64>, b_eq: DVector<f64>) -> Result<QpProblem, QpError> {
        QpProblem::new(self.h, self.g, a_eq, b_eq, self.a_in, self.b_in)
    }

    /// This problem with its inequality rows replaced by `a_in x <= b_in`, validated.
    pub fn with_inequalities(self, a_in: DMatrix<f64>, b_in: DVector<f64>) -> Result<QpProblem, QpError> {
        QpProblem::new(self.h, self.g, self.a_eq, self.b_eq, a_in, b_in)
    }

    /// Checks the sizes (`H` `n x n`, `A_eq` `m_eq x n`, `A_in` `m_in x n` with `n = g.len()`,
    /// `m_eq = b_eq.len()`, `m_in = b_in.len()`), that every entry is finite and that `H` is
    /// symmetric to [`SYMMETRY_TOLERANCE`]. Errors name the matrix and the sizes or the entry.
    pub fn validate(&self) -> Result<(), QpError> {
        let n = self.g.len();
        shape_check("H", self.h.shape(), (n, n))?;
        shape_check("A_eq", self.a_eq.shape(), (self.b_eq.len(), n))?;
        shape_check("A_in", self.a_in.shape(), (self.b_in.len(), n))?;
        let finite = |v: &[f64]| v.iter().all(|t| t.is_finite());
        let all_finite = finite(self.h.as_slice())
            && finite(self.g.as_slice())
            && finite(self.a_eq.as_slice())
            && finite(self.b_eq.as_slice())
            && finite(self.a_in.as_slice())
            && finite(self.b_in.as_slice());
        if !all_finite {
            // The slow scans name the first non-finite entry.
            finite_check("H", &self.h)?;
            finite_check_v("g", &self.g)?;
            finite_check("A_eq", &self.a_eq)?;
            finite_check_v("b_eq", &self.b_eq)?;
            finite_check("A_in", &self.a_in)?;
            finite_check_v("b_in", &self.b_in)?;
        }
        symmetry_check(&self.h)
    }

    /// Overwrites `H` (same `n x n` size, else [`QpError::DimensionChanged`] and no change).
    pub fn update_h(&mut self, h: &DMatrix<f64>) -> Result<(), QpError> {
        same_shape("H", self.h.shape(), h.shape())?;
        self.h.copy_from(h);
        Ok(())
    }

    /// Overwrites `g` (same length `n`).
    pub fn update_g(&mut self, g: &DVector<f64>) -> Result<(), QpError> {
        same_shape("g", self.g.shape(), g.shape())?;
        self.g.copy_from(g);
        Ok(())
    }

    /// Overwrites `A_eq` (same `m_eq x n` size).
    pub fn update_a_eq(&mut self, a_eq: &DMatrix<f64>) -> Result<(), QpError> {
        same_shape("A_eq", self.a_eq.shape(), a_eq.shape())?;
        self.a_eq.copy_from(a_eq);
        Ok(())
    }

    /// Overwrites `b_eq` (same length `m_eq`).
    pub fn update_b_eq(&mut self, b_eq: &DVector<f64>) -> Result<(), QpError> {
        same_shape("b_eq", self.b_eq.shape(), b_eq.shape())?;
        self.b_eq.copy_from(b_eq);
        Ok(())
    }

    /// Overwrites `A_in` (same `m_in x n` size).
    pub fn update_a_in(&mut self, a_in: &DMatrix<f64>) -> Result<(), QpError> {
        same_shape("A_in", self.a_in.shape(), a_in.shape())?;
        self.a_in.copy_from(a_in);
        Ok(())
    }

    /// Overwrites `b_in` (same length `m_in`).
    pub fn update_b_in(&mut self, b_in: &DVector<f64>) -> Result<(), QpError> {
        same_shape("b_in", self.b_in.shape(), b_in.shape())?;
        self.b_in.copy_from(b_in);
        Ok(())
    }

    /// Number of variables `n`.
    pub fn n(&self) -> usize {
        self.g.len()
    }

    /// Number of equality rows `m_eq`.
    pub fn n_eq(&self) -> usize {
        self.b_eq.len()
    }

    /// Number of inequality rows `m_in`.
    pub fn n_in(&self) -> usize {
        self.b_in.len()
    }

    /// `H`.
    pub fn h(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// `g`.
    pub fn g(&self) -> &DVector<f64> {
        &self.g
    }

    /// `A_eq`.
    pub fn a_eq(&self) -> &DMatrix<f64> {
        &self.a_eq
    }

    /// `b_eq`.
    pub fn b_eq(&self) -> &DVector<f64> {
        &self.b_eq
    }

    /// `A_in`.
    pub fn a_in(&self) -> &DMatrix<f64> {
        &self.a_in
    }

    /// `b_in`.
    pub fn b_in(&self) -> &DVector<f64> {
        &self.b_in
    }

    /// The symmetric part `(H + Hᵀ)/2`, the only part of `H` the objective depends on.
    pub(crate) fn h_sym(&self) -> DMatrix<f64> {
        let mut h = self.h.clone();
        let n = h.nrows();
        let a = h.as_mut_slice();
        for c in 0..n {
            for r in c + 1..n {
                // Column-major: (r, c) at c n + r, (c, r) at r n + c.
                let s = 0.5 * (a[c * n + r] + a[r * n + c]);
                a[c * n + r] = s;
                a[r * n + c] = s;
            }
        }
        h
    }

    /// `(H + Hᵀ) x / 2`, the gradient of `½ xᵀHx`.
    fn hx(&self, x: &DVector<f64>) -> DVector<f64> {
        (&self.h * x + self.h.tr_mul(x)) * 0.5
    }

    /// Objective `½ xᵀHx + gᵀx` (`x.len() == n`).
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.h * x)) + self.g.dot(x)
    }

    /// KKT residuals of `(x, λ, μ)` (lengths `n`, `m_eq`, `m_in`), see [`KktResiduals`].
    pub fn kkt_residuals(&self, x: &DVector<f64>, lambda: &DVector<f64>, mu: &DVector<f64>) -> KktResiduals {
        kkt_holds(self, x, lambda, mu, 0.0, 0.0).0
    }
}
