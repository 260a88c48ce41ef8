//! The walking controller's pure-Rust half, testable without DART.
//!
//! Each MPC tick (every `mpc.timestep`) the controller
//! 1. feeds the measured CoM back into the IS-MPC planner through the gated, dead-banded law of
//!    [`feedback`] and ticks the planner ([`PlanStage`]);
//! 2. turns the planner's references into whole-body targets in the world frame ([`FrameMap`]):
//!    the CoM, a level base, and per leg ([`LegTracker`]) the stance foot where it stands or the
//!    swing foot on its profile, with the task velocities for the joint rates;
//! 3. logs what it saw and asked ([`TickLog`]).
//!
//! The root package runs the IK on those targets (on DART's kinematics, `quadgait-dart`) and
//! hands the joint references ([`Reference`]) to the physics loop, which applies the torque law of
//! [`torque`] every physics step. Options ([`ControlOptions`]), state ([`PlanStage`],
//! [`LegTracker`]) and instrumentation ([`TickLog`], [`PlanStats`]) are separate types.

pub mod feedback;
pub mod frame;
pub mod legs;
pub mod log;
pub mod options;
pub mod rotation;
pub mod torque;
pub mod wbc;

pub use feedback::{deadband, settle_time, Gate, Halt, Measurement, PlanOutput, PlanStage, PlanStats};
pub use frame::FrameMap;
pub use legs::{liftoff_weight, FootTargets, LegTracker};
pub use log::{support_lost, tick_log_csv, zmp_support_margin, TickLog};
pub use options::{ControlError, ControlOptions, PerGait};
pub use rotation::rotation_log;
pub use torque::{
    accel_base_force, accelerating_contact_forces, accelerating_feedforward, balance_feedforward, contact_forces,
    joint_torques, Gains, Jac, Reference,
};
pub use wbc::{
    base_task, com_task, knee_acceleration_bound, orientation_error, posture_acceleration, swing_task, Task, Wbc,
    WbcError, WbcOptions, WbcOutput, WbcState, WbcTargets, WbcTerms,
};
