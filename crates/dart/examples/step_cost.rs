//! What one physics step costs with and without reads after it: 2000 steps of the robot
//! dropped with zero torques (the same motion every run), reading after each step nothing
//! (`none`), the state without the CoM (`state`), or that and the feed-forward terms h and the
//! foot Jacobians (`terms`). Count instructions with
//! `valgrind --tool=callgrind target/release/examples/step_cost MODE` and compare
//! `DartSim::step` across the modes: the step's own cost should not depend on what is read.

use quadgait_dart::{BaseState, RobotState, Sim, SimConfig};

/// The upstream standing pose, quadgait order (LF, LH, RF, RH; HAA, HFE, KFE), rad.
const STAND: [f64; 12] = [-0.1, 0.7, -1.0, -0.1, -0.7, 1.0, 0.1, 0.7, -1.0, 0.1, -0.7, 1.0];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "none".into());
    if !["none", "state", "terms"].contains(&mode.as_str()) {
        return Err(format!("mode {mode:?}: expected none, state or terms").into());
    }
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/anymal_b.urdf");
    let mut s = Sim::load(&urdf, &SimConfig::default())?;
    let base = BaseState { position: [0.0, 0.0, 0.5], ..BaseState::default() };
    s.set_state(&RobotState { base, joint_q: STAND, joint_dq: [0.0; 12] })?;
    // A sum of what was read, printed so that no read is optimised away.
    let mut sum = 0.0;
    for _ in 0..2000 {
        s.set_joint_torques(&[0.0; 12])?;
        s.step(1)?;
        if mode != "none" {
            sum += s.state_without_com()?.base.position[2];
        }
        if mode == "terms" {
            sum += s.control_terms()?.coriolis_gravity[5];
        }
    }
    println!("{mode}: read sum {sum}, final base height {} m", s.state()?.base.position[2]);
    Ok(())
}
