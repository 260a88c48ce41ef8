//! The root package's one error type, and the exit code each failure maps to.

use std::path::PathBuf;

/// Every failure of the `quadgait` binary and library that is not a fall.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The scenario file or an override is invalid (names file and key).
    #[error(transparent)]
    Scenario {
        #[from]
        source: quadgait_scenario::ScenarioError,
    },
    /// A scenario key's value was refused further down (names file and key).
    #[error("{file}: {key}: {reason}")]
    Setup { file: PathBuf, key: String, reason: String },
    /// The simulator side failed (DART, the URDF, the IK's domain).
    #[error(transparent)]
    Dart {
        #[from]
        source: quadgait_dart::DartError,
    },
    /// The planner could not be built from the scenario.
    #[error("{file}: planner: {source}")]
    Planner {
        file: PathBuf,
        #[source]
        source: quadgait_planner::PlannerError,
    },
    /// A value given to the library is out of its domain.
    #[error("invalid input `{key}`: {reason}")]
    Input { key: String, reason: String },
    /// The IK could not reach the requested stance.
    #[error("{path}: IK misses the stance by {miss_mm:.1} mm ({context}): {reason}")]
    Ik { path: PathBuf, miss_mm: f64, context: String, reason: String },
    /// A bug: a thread that died, a state that cannot happen.
    #[error("internal error: {what}")]
    Internal { what: String },
}

impl AppError {
    /// The process exit code: 3 for an internal error, 2 for everything else (bad input or a
    /// setup failure).
    pub fn exit_code(&self) -> u8 {
        match self {
            AppError::Internal { .. } => 3,
            _ => 2,
        }
    }
}

impl From<quadgait_robot::RobotError> for AppError {
    fn from(e: quadgait_robot::RobotError) -> Self {
        AppError::Dart { source: e.into() }
    }
}

#[cfg(test)]
mod tests {
    use super::AppError;

    /// 3 is for bugs only; every input or setup failure is 2.
    #[test]
    fn internal_errors_exit_3_and_the_rest_2() {
        assert_eq!(AppError::Internal { what: "thread died".into() }.exit_code(), 3);
        assert_eq!(AppError::Input { key: "k".into(), reason: "r".into() }.exit_code(), 2);
        let setup = AppError::Setup { file: "s.toml".into(), key: "robot.urdf".into(), reason: "gone".into() };
        assert_eq!(setup.exit_code(), 2);
        assert_eq!(setup.to_string(), "s.toml: robot.urdf: gone");
    }
}
