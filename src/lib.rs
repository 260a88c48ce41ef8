//! quadgait: IS-MPC quadruped gaits checked on ANYmal B in DART.
//!
//! This root package is the only place that knows DART (module [`dart`]).

pub mod dart;
pub mod error;
pub mod robot;

pub use dart::{Collision, Dynamics, RobotState, Sim, SimConfig, SimState};
pub use error::AppError;
pub use robot::Robot;
pub mod ik;
pub mod trial;
