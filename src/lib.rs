//! quadgait: IS-MPC quadruped gaits checked on ANYmal B in DART.
//!
//! This root package is the only place that knows DART:
//! - [`dart`]: the cxx bridge and the safe [`Sim`] wrapper (DOF layout in its docs:
//!   `q = [rot(3), pos(3), LF_HAA, LF_HFE, LF_KFE, LH_.., RF_.., RH_..]`);
//! - [`robot`]: the URDF read with urdf-rs (joints, limits, mass, feet, collision shapes);
//! - [`ik`]: damped least-squares whole-body IK on DART's Jacobians;
//! - [`plan_cmd`]: `quadgait plan`, the planner alone (no DART) and its CSV, JSON and plots;
//! - [`replay`]: a trial's replay page and snapshots through quadgait-viz;
//! - [`trial`]: the DART trial loop, the standing controller, fall detection and outputs.
//! - [`walk`]: the walking controller (planner + whole-body IK per MPC tick) and the gait figures.
//! - [`sweep`]: `quadgait sweep`, many trials of one scenario as parallel child processes.
//!
//! Leg order everywhere: LF, LH, RF, RH; per leg HAA, HFE, KFE.

pub mod dart;
pub mod error;
pub mod ik;
pub mod plan_cmd;
pub mod replay;
pub mod robot;
pub mod setup;
pub mod sweep;
pub mod trial;
pub mod walk;

pub use dart::{Collision, Dynamics, RobotState, Sim, SimConfig, SimError, SimState};
pub use error::AppError;
pub use robot::Robot;
