//! The one error type of the crate.

use clarabel::solver::SolverStatus;
use quadgait_qp::QpStatus;
use thiserror::Error;

/// Everything that can go wrong when configuring or running the IS-MPC.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MpcError {
    /// A configuration field is out of its domain (non-finite, zero, negative, `P < C`, ...).
    #[error("invalid MPC configuration: `{field}` {reason}")]
    InvalidConfig {
        /// Name of the offending field, e.g. `"prediction_horizon"`.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// A field of [`crate::MpcInput`] (time, CoM state, ZMP, disturbance) is not usable.
    #[error("invalid MPC input: `{field}` {reason}")]
    InvalidInput {
        /// Name of the offending field.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// A fictitious foot of the plan is malformed (non-finite, move_end before move_start,
    /// overlapping or unsorted moving phases).
    #[error("invalid footstep plan at index {index}: {reason}")]
    InvalidPlan {
        /// Plan index of the offending foot.
        index: usize,
        /// Why it is rejected.
        reason: String,
    },
    /// The plan does not hold enough feet (at least the initial support is needed).
    #[error("footstep plan too short: {got} feet given, at least {needed} needed")]
    PlanTooShort {
        /// Minimum number of fictitious feet.
        needed: usize,
        /// Number of feet given.
        got: usize,
    },
    /// clarabel ended with a status other than `Solved`/`AlmostSolved`
    /// (e.g. `PrimalInfeasible` when the CoM state cannot be captured with the ZMP in its squares).
    #[error(
        "QP at t = {t} s not solved: clarabel status {status:?}{}",
        if QpStatus::from_clarabel(*status).is_proven_unsolvable() {
            " (no ZMP trajectory inside the squares satisfies the stability and kinematic constraints: \
             the CoM state is out of reach of the plan)"
        } else {
            ""
        }
    )]
    Solver {
        /// Final clarabel status.
        status: SolverStatus,
        /// MPC time of the failing tick, s.
        t: f64,
    },
    /// clarabel rejected the problem data, or `quadgait-qp` an entry outside its matrices
    /// (should not happen once the config is validated; `t = 0` when building the QP in
    /// [`crate::Mpc::new`]).
    #[error("clarabel setup failed at t = {t} s: {reason}")]
    Setup {
        /// clarabel's message.
        reason: String,
        /// MPC time, s.
        t: f64,
    },
}
