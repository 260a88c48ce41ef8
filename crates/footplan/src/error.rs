//! The crate's single error type.

use crate::leg::{GaitKind, Leg};

/// Everything that can go wrong in `quadgait-footplan`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FootplanError {
    /// A scalar parameter is non-finite or out of its range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParam {
        /// Parameter name as spelled in the API.
        name: &'static str,
        /// The offending value (counts are converted to f64).
        value: f64,
        /// What the value should have been.
        reason: &'static str,
    },
    /// A point argument holds a NaN or an infinity.
    #[error("non-finite input `{name}`: ({x}, {y})")]
    NonFinitePoint {
        /// Argument name.
        name: &'static str,
        /// x component (m).
        x: f64,
        /// y component (m).
        y: f64,
    },
    /// The set of moving legs does not fit the gait.
    #[error("{kind:?} cannot move legs {legs:?}: {reason}")]
    InvalidMovingLegs {
        /// Gait asked for.
        kind: GaitKind,
        /// Legs given.
        legs: Vec<Leg>,
        /// Why they do not fit.
        reason: &'static str,
    },
    /// The two diagonals of a stance are parallel or of zero length, so the trot support point
    /// (their crossing) does not exist.
    #[error("degenerate stance: the diagonals LH-RF and RH-LF do not cross ({context})")]
    DegenerateSupport {
        /// Where it happened.
        context: &'static str,
    },
    /// A function was given a plan of another gait than the one it was asked for.
    #[error("footplan is a {plan:?} plan, but {requested:?} was requested")]
    KindMismatch {
        /// The plan's gait.
        plan: GaitKind,
        /// The gait asked for.
        requested: GaitKind,
    },
    /// The QP solver could not be set up.
    #[error("foot-replacement QP setup failed: {reason}")]
    QpSetup {
        /// Solver message.
        reason: String,
    },
    /// The QP solver ended with a status other than Solved / AlmostSolved.
    #[error("foot-replacement QP ended with status {status}")]
    Qp {
        /// Solver status, as clarabel names it.
        status: String,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), FootplanError> {
    if !value.is_finite() {
        return Err(FootplanError::InvalidParam { name, value, reason: "must be finite" });
    }
    if value <= 0.0 {
        return Err(FootplanError::InvalidParam { name, value, reason: "must be > 0" });
    }
    Ok(())
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<(), FootplanError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(FootplanError::InvalidParam { name, value, reason: "must be finite" })
    }
}

/// Checks that both components of a planar point are finite.
pub(crate) fn finite_point(name: &'static str, p: &nalgebra::Vector2<f64>) -> Result<(), FootplanError> {
    if p.x.is_finite() && p.y.is_finite() {
        Ok(())
    } else {
        Err(FootplanError::NonFinitePoint { name, x: p.x, y: p.y })
    }
}
