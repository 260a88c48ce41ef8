//! The DART crate's one error type.

use std::path::PathBuf;

/// Every failure of the simulator side: DART refused a call, a value out of the bridge's domain,
/// or a robot model DART cannot use.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DartError {
    /// DART threw on a call (setup, state, step).
    #[error("DART {op}: {message}")]
    Dart { op: &'static str, message: String },
    /// A value handed to the bridge is out of its domain (non-finite, negative time step...).
    #[error("invalid input `{key}`: {reason}")]
    Input { key: String, reason: String },
    /// The URDF parsed but DART's model of it lacks what quadgait needs.
    #[error("{path}: invalid URDF: {reason}")]
    Urdf { path: PathBuf, reason: String },
    /// The URDF could not be read or parsed.
    #[error(transparent)]
    Robot {
        #[from]
        source: quadgait_robot::RobotError,
    },
}

impl DartError {
    /// Wrap a cxx exception from DART with the name of the call.
    pub(crate) fn dart(op: &'static str, e: cxx::Exception) -> Self {
        DartError::Dart { op, message: e.what().to_string() }
    }
}
