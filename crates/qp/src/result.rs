//! What a solve returns: the typed status, the solution when there is one, the iterations and
//! the method, and diagnostics and timing apart in [`SolveInfo`].

use std::time::Duration;

use clarabel::solver::SolverStatus;
use nalgebra::DVector;

use crate::{ActiveSet, KktResiduals, QpError};

/// How a solve ended. Check it after every solve: only [`QpStatus::is_solved`] statuses come
/// with a [`QpSolution`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QpStatus {
    /// The active set reached a point that passed the KKT check.
    Solved,
    /// The active set did not reach a verified optimum; clarabel solved the QP (and, unless
    /// disabled, the active set then polished clarabel's point to the exact optimum of the set
    /// clarabel found). See [`QpResult::method`].
    SolvedByFallback,
    /// The constraints admit no point: clarabel reported `PrimalInfeasible` or
    /// `AlmostPrimalInfeasible` (from [`crate::ActiveSetSolver`] alone: a dual ray whose
    /// infeasibility certificate `A_eqᵀλ + A_inᵀμ = 0`, `μ >= 0`, `b_eqᵀλ + b_inᵀμ < 0` was
    /// checked on the data).
    Infeasible,
    /// The objective is unbounded below on the feasible set (clarabel's `DualInfeasible` or
    /// `AlmostDualInfeasible`; only possible when `H` is singular on the null space of `A_eq`).
    Unbounded,
    /// The iteration limit was hit (the active set's alone, or clarabel's `MaxIterations` /
    /// `MaxTime` after the fallback).
    IterationLimit,
    /// Singular or ill-conditioned data, a cycling active set, a point failing the KKT check,
    /// or clarabel's `NumericalError` / `InsufficientProgress`.
    NumericalError,
    /// The problem failed [`crate::QpProblem::validate`] (see [`SolveInfo::error`]).
    InvalidData,
}

impl QpStatus {
    /// The status a clarabel status maps to: `Solved` and `AlmostSolved` to [`QpStatus::Solved`]
    /// (a point the caller still checks), `PrimalInfeasible`/`AlmostPrimalInfeasible` to
    /// [`QpStatus::Infeasible`], `DualInfeasible`/`AlmostDualInfeasible` to
    /// [`QpStatus::Unbounded`], `MaxIterations`/`MaxTime` to [`QpStatus::IterationLimit`], the
    /// rest to [`QpStatus::NumericalError`]. The one place both clarabel paths (the dense
    /// fallback and [`crate::ClarabelQp`]) read clarabel's verdict.
    pub fn from_clarabel(status: SolverStatus) -> QpStatus {
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => QpStatus::Infeasible,
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => QpStatus::Unbounded,
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::IterationLimit,
            SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated
            | SolverStatus::Unsolved => QpStatus::NumericalError,
        }
    }

    /// `Infeasible` or `Unbounded`: clarabel proved the QP has no solution (no retry with
    /// other settings can help).
    pub fn is_proven_unsolvable(self) -> bool {
        matches!(self, QpStatus::Infeasible | QpStatus::Unbounded)
    }

    /// `Solved` or `SolvedByFallback`: a verified solution is attached.
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::SolvedByFallback)
    }

    /// `Infeasible`.
    pub fn is_infeasible(self) -> bool {
        self == QpStatus::Infeasible
    }

    /// `SolvedByFallback`.
    pub fn used_fallback(self) -> bool {
        self == QpStatus::SolvedByFallback
    }
}

/// Which method produced the returned point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// No point returned (failure statuses).
    None,
    /// The active set, from the warm start or cold.
    ActiveSet,
    /// clarabel's interior point as clarabel returned it (polishing was off or failed).
    Clarabel,
    /// The active set restarted from the set clarabel's point holds (rows whose multiplier
    /// exceeds their slack): exact for that set, verified.
    ClarabelPolished,
}

/// Why the active set stopped, reported in [`SolveInfo::active_set_exit`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ActiveSetExit {
    /// Reached a point that passed the KKT check.
    Optimal,
    /// [`crate::ActiveSetSettings::max_iterations`] iterations without reaching the optimum.
    IterationLimit,
    /// A working set came back after an addition (only possible through rounding).
    Cycling,
    /// A violated row could neither be reached (its normal depends on the held ones) nor
    /// swapped in: the certificate of infeasibility passed the check on the data.
    Infeasible,
    /// The reduced Hessian `Zᵀ H Z` (Z a null-space basis of `A_eq`) is not numerically
    /// positive definite, or a held row turned dependent: the method does not apply.
    NotPositiveDefinite,
    /// The equality rows are rank deficient and the dependent ones are not satisfied by the
    /// independent ones (inconsistent, or almost).
    InconsistentEqualities,
    /// The final point or an infeasibility certificate failed the check on the data.
    KktCheckFailed,
    /// The data failed validation; the method did not run.
    InvalidData,
}

/// A verified solution.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The minimizer `x` (`n`).
    pub x: DVector<f64>,
    /// Equality multipliers `λ` (`m_eq`): `Hx + g + A_eqᵀλ + A_inᵀμ = 0`. Redundant equality
    /// rows get 0 from the active set.
    pub eq_multipliers: DVector<f64>,
    /// Inequality multipliers `μ >= 0` (`m_in`), zero on the rows not held.
    pub in_multipliers: DVector<f64>,
    /// `½ xᵀHx + gᵀx`.
    pub objective: f64,
    /// The rows held with equality at `x` (the warm start of the next solve).
    pub active_set: ActiveSet,
}

/// Iterations spent by each method in one solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Iterations {
    /// Active-set iterations (KKT solves for a working set), the polish after clarabel included.
    pub active_set: usize,
    /// clarabel's interior-point iterations (0 when it did not run).
    pub clarabel: u32,
}

/// Diagnostics and timing of one solve, kept apart from the result proper.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolveInfo {
    /// The active set started from a remembered or given set (not from the empty set).
    pub warm_started: bool,
    /// Why the first active-set attempt stopped (`None`: it did not run).
    pub active_set_exit: Option<ActiveSetExit>,
    /// Why the polish after clarabel stopped (`None`: no polish).
    pub polish_exit: Option<ActiveSetExit>,
    /// clarabel's own status (`None`: clarabel did not run).
    pub clarabel_status: Option<SolverStatus>,
    /// KKT residuals of the returned point (`None` without one).
    pub kkt: Option<KktResiduals>,
    /// Why the data was refused ([`QpStatus::InvalidData`]) or clarabel's setup failed.
    pub error: Option<QpError>,
    /// Wall time in the active set (first attempt and polish).
    pub active_set_time: Duration,
    /// Wall time in clarabel (setup and solve).
    pub clarabel_time: Duration,
    /// Wall time of the whole solve (validation included).
    pub total_time: Duration,
}

/// The result of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpResult {
    /// How it ended; check it.
    pub status: QpStatus,
    /// `Some` exactly when `status.is_solved()`: no point is handed out for a failed solve.
    pub solution: Option<QpSolution>,
    /// Which method produced the solution ([`Method::None`] without one).
    pub method: Method,
    /// Iterations per method.
    pub iterations: Iterations,
    /// Diagnostics and timing.
    pub info: SolveInfo,
}

impl QpResult {
    /// `status.is_solved()`.
    pub fn is_solved(&self) -> bool {
        self.status.is_solved()
    }

    /// The solution's `x`, if solved.
    pub fn x(&self) -> Option<&DVector<f64>> {
        self.solution.as_ref().map(|s| &s.x)
    }

    /// The solution, or [`QpError::NotSolved`] with the status.
    pub fn into_solution(self) -> Result<QpSolution, QpError> {
        match self.solution {
            Some(s) if self.status.is_solved() => Ok(s),
            _ => Err(QpError::NotSolved { status: self.status }),
        }
    }

    /// A result without a solution.
    pub(crate) fn failed(status: QpStatus, info: SolveInfo, iterations: Iterations) -> QpResult {
        QpResult { status, solution: None, method: Method::None, iterations, info }
    }
}
