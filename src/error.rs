//! The root package's one error type.

use std::path::PathBuf;

/// Every failure of the `quadgait` binary and library that is not a fall.
/// All of them end the program with exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The URDF is missing something quadgait needs or is not valid URDF.
    #[error("{path}: invalid URDF: {reason}")]
    Urdf { path: PathBuf, reason: String },
    /// DART refused a call (setup, state, step).
    #[error("DART {op}: {message}")]
    Dart { op: &'static str, message: String },
    /// The scenario file or an override is invalid (names file and key).
    #[error(transparent)]
    Scenario {
        #[from]
        source: quadgait_scenario::ScenarioError,
    },
    /// A value given to the library is out of its domain.
    #[error("invalid input `{key}`: {reason}")]
    Input { key: String, reason: String },
    /// The IK could not reach the requested posture.
    #[error("{path}: IK misses the stance by {miss_mm:.1} mm ({context}): {reason}")]
    Ik { path: PathBuf, miss_mm: f64, context: String, reason: String },
}

impl AppError {
    /// Wrap a cxx exception from DART with the name of the call.
    pub(crate) fn dart(op: &'static str, e: cxx::Exception) -> Self {
        AppError::Dart { op, message: e.what().to_string() }
    }
}
