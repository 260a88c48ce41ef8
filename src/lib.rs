//! quadgait: IS-MPC quadruped gaits checked on ANYmal B in DART — the application.
//!
//! Data flows one way: scenario ([`quadgait_scenario`]) → [`setup`] → planner
//! ([`quadgait_planner`]) → control ([`quadgait_control`], with the IK and the simulator of
//! [`quadgait_dart`]) → [`trial`] loop → [`metrics`] → outputs ([`run`], [`replay`]).
//! - [`setup`]: the one translation of scenario keys into each layer's settings;
//! - [`trial`]: the DART loop, the standing controller, fall detection, the slip meter;
//! - [`sensing`]: what the controller reads of the simulated state (noise, delay);
//! - [`gait`]: the walking controller's DART half (planner thread, IK) and its trial;
//! - [`metrics`]: gait figures and the verdict against `[verdict]`;
//! - [`run`]: a trial from a scenario file to summary.json, trial.csv and the tick log;
//! - [`plan_cmd`]: `quadgait plan`, the planner alone on its LIP;
//! - [`sweep`]: `quadgait sweep`, many trials as parallel child processes;
//! - [`bench`]: `quadgait bench`;
//! - [`replay`]: a trial's replay page and snapshots through quadgait-viz.
//!
//! Leg order everywhere: LF, LH, RF, RH; per leg HAA, HFE, KFE.

pub mod bench;
pub mod error;
pub mod gait;
pub mod metrics;
pub mod plan_cmd;
pub mod replay;
pub mod run;
pub mod sensing;
pub mod setup;
pub mod sweep;
pub mod trial;

pub use error::AppError;
