//! The dense QP handed to clarabel (the fallback of [`crate::Solver`], and the reference the
//! tests compare both active sets with).
//!
//! clarabel solves `min ½ xᵀPx + qᵀx  s.t.  A x + s = b, s ∈ K` with `P` given by its upper
//! triangle in CSC form. The QP maps to `P` = the upper triangle of the symmetric part of `H`,
//! `q = g`, `A = [A_eq; A_in]`, `b = [b_eq; b_in]` and `K` = the zero cone of dimension `m_eq`
//! (`s = 0`: the equalities) times the nonnegative cone of dimension `m_in` (`s = b_in - A_in x
//! >= 0`). clarabel's dual `z` satisfies `Px + q + Aᵀz = 0`, the sign convention of this crate:
//! `z = (λ, μ)` with `μ >= 0`. The conversion is this module's; setting clarabel up, its solve
//! and the reading of its status are [`ClarabelQp`]'s, shared with the IS-MPC.

use std::time::{Duration, Instant};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, SolverStatus};
use nalgebra::{DMatrix, DVector};

use crate::problem::kkt_holds;
use crate::{ActiveSet, ClarabelQp, Iterations, Method, QpError, QpProblem, QpResult, QpSolution, QpStatus, SolveInfo};

/// clarabel's defaults with its printout off.
pub fn default_clarabel_settings() -> DefaultSettings<f64> {
    DefaultSettings { verbose: false, ..DefaultSettings::default() }
}

/// Upper triangle of the symmetric part of `H` in CSC form (exact zeros left out).
fn csc_upper(h: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = h.ncols();
    let (mut colptr, mut rowval, mut nzval) = (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
    colptr.push(0);
    for c in 0..n {
        for r in 0..=c {
            let v = 0.5 * (h[(r, c)] + h[(c, r)]);
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// `[top; bottom]` in CSC form (exact zeros left out).
fn csc_stacked(top: &DMatrix<f64>, bottom: &DMatrix<f64>) -> CscMatrix<f64> {
    let (mt, n) = top.shape();
    let mb = bottom.nrows();
    let (mut colptr, mut rowval, mut nzval) = (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
    colptr.push(0);
    for c in 0..n {
        for r in 0..mt {
            if top[(r, c)] != 0.0 {
                rowval.push(r);
                nzval.push(top[(r, c)]);
            }
        }
        for r in 0..mb {
            if bottom[(r, c)] != 0.0 {
                rowval.push(mt + r);
                nzval.push(bottom[(r, c)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(mt + mb, n, colptr, rowval, nzval)
}

/// clarabel's answer in the crate's terms.
#[derive(Debug, Clone)]
pub(crate) struct ClarabelRun {
    pub(crate) status: SolverStatus,
    pub(crate) x: DVector<f64>,
    pub(crate) lambda: DVector<f64>,
    pub(crate) mu: DVector<f64>,
    /// Slacks `b_in - A_in x` as clarabel holds them.
    pub(crate) slack: Vec<f64>,
    pub(crate) iterations: u32,
    pub(crate) time: Duration,
}

impl ClarabelRun {
    /// The rows clarabel's point holds (multiplier above slack).
    pub(crate) fn active_set(&self) -> ActiveSet {
        let mu: Vec<f64> = self.mu.iter().copied().collect();
        ActiveSet::from_multipliers_and_slacks(&mu, &self.slack).unwrap_or_else(|_| ActiveSet::empty(mu.len()))
    }
}

/// Solves the (validated) problem with clarabel: a [`ClarabelQp`] set up once and dropped.
pub(crate) fn run_clarabel(p: &QpProblem, settings: &DefaultSettings<f64>) -> Result<ClarabelRun, QpError> {
    let t0 = Instant::now();
    let (n, me, rows) = (p.n(), p.n_eq(), p.n_eq() + p.n_in());
    let q: Vec<f64> = p.g().iter().copied().collect();
    let b: Vec<f64> = p.b_eq().iter().chain(p.b_in().iter()).copied().collect();
    let mut qp = ClarabelQp::from_csc(csc_upper(p.h()), q, csc_stacked(p.a_eq(), p.a_in()), b, me, settings.clone())?;
    let out = qp.solve()?;
    // The point, multipliers and slacks only exist for a solution; a failure's are zeros.
    let kept = |v: Option<&[f64]>| v.filter(|v| v.len() == rows).map_or_else(|| vec![0.0; rows], <[f64]>::to_vec);
    let (z, s) = (kept(qp.multipliers()), kept(qp.slacks()));
    let x = if out.x.len() == n { out.x } else { vec![0.0; n] };
    Ok(ClarabelRun {
        status: out.clarabel_status,
        x: DVector::from_vec(x),
        lambda: DVector::from_column_slice(&z[..me]),
        mu: DVector::from_column_slice(&z[me..]),
        slack: s[me..].to_vec(),
        iterations: out.iterations,
        time: t0.elapsed(),
    })
}

/// clarabel alone, without the active set: the reference the active set is tested against, and
/// what [`crate::Solver`] falls back to.
///
/// A `Solved`/`AlmostSolved` point is returned only when it passes the KKT check on the data
/// at [`ClarabelSolver::kkt_tolerance`] (for both the primal and the dual tolerance, scaled as
/// in [`crate::ActiveSetSettings`]); the status is then [`QpStatus::Solved`] and the method
/// [`Method::Clarabel`]. A new clarabel solver is set up at every solve.
#[derive(Debug, Clone)]
pub struct ClarabelSolver {
    /// clarabel's settings (default: clarabel's defaults, `verbose = false`).
    pub settings: DefaultSettings<f64>,
    /// Relative KKT tolerance a clarabel point must pass. Default `1e-6` (clarabel's own
    /// default tolerances are `1e-8` on the gap and the feasibility residuals, in its scaling).
    pub kkt_tolerance: f64,
}

impl Default for ClarabelSolver {
    fn default() -> ClarabelSolver {
        ClarabelSolver { settings: default_clarabel_settings(), kkt_tolerance: 1e-6 }
    }
}

impl ClarabelSolver {
    /// Validates and solves `problem` with clarabel.
    pub fn solve(&self, problem: &QpProblem) -> QpResult {
        let t0 = Instant::now();
        if let Err(e) = problem.validate() {
            let info = SolveInfo { error: Some(e), total_time: t0.elapsed(), ..SolveInfo::default() };
            return QpResult::failed(QpStatus::InvalidData, info, Iterations::default());
        }
        let mut info = SolveInfo::default();
        let res = match run_clarabel(problem, &self.settings) {
            Ok(r) => r,
            Err(e) => {
                info.error = Some(e);
                info.total_time = t0.elapsed();
                return QpResult::failed(QpStatus::NumericalError, info, Iterations::default());
            }
        };
        info.clarabel_status = Some(res.status);
        info.clarabel_time = res.time;
        let iterations = Iterations { active_set: 0, clarabel: res.iterations };
        let status = QpStatus::from_clarabel(res.status);
        let out = if status.is_solved() {
            match checked_solution(problem, &res, self.kkt_tolerance, &mut info) {
                Some(sol) => QpResult { status, solution: Some(sol), method: Method::Clarabel, iterations, info },
                None => QpResult::failed(QpStatus::NumericalError, info, iterations),
            }
        } else {
            QpResult::failed(status, info, iterations)
        };
        QpResult { info: SolveInfo { total_time: t0.elapsed(), ..out.info }, ..out }
    }
}

/// clarabel's point as a solution if it passes the KKT check at `tol` (residuals into `info`).
pub(crate) fn checked_solution(p: &QpProblem, r: &ClarabelRun, tol: f64, info: &mut SolveInfo) -> Option<QpSolution> {
    let (kkt, ok) = kkt_holds(p, &r.x, &r.lambda, &r.mu, tol, tol);
    info.kkt = Some(kkt);
    ok.then(|| QpSolution {
        x: r.x.clone(),
        eq_multipliers: r.lambda.clone(),
        in_multipliers: r.mu.clone(),
        objective: p.objective(&r.x),
        active_set: r.active_set(),
    })
}
