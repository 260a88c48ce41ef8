//! From a scenario to the planner's settings: the one place where scenario keys meet
//! `quadgait-planner` (shared by `quadgait plan` and the DART trials).

use quadgait_planner::{Disturbance, Gait, KinematicBox, MpcConfig, PlannerConfig, QpLayout, Tail, Timing, WalkZmp};
use quadgait_scenario::{GaitKind, Scenario};

use crate::error::AppError;

/// The line `quadgait trial` and `quadgait plan` print when `gait.step_length` (`requested`, m)
/// was cut to `gait.max_step_length` (the plan's step `planned`, m); None when it was not.
pub fn step_cut_note(planned: f64, requested: f64) -> Option<String> {
    (planned < requested)
        .then(|| format!("steps of {planned:.3} m: gait.step_length {requested:.3} m is cut to gait.max_step_length"))
}

/// Planner settings of a scenario: stance (robot.*), gait (gait.*), kinematic box (kinematics.*),
/// IS-MPC (mpc.*), the plan's length (trial.duration) and the LIP disturbance (disturbance.*).
pub fn planner_config(s: &Scenario) -> Result<PlannerConfig, AppError> {
    let gait = match s.gait.kind {
        GaitKind::Stand => Gait::Stand,
        GaitKind::Trot => Gait::Trot,
        GaitKind::Walk => Gait::Walk,
    };
    let base = match gait {
        Gait::Walk => MpcConfig::walk(),
        _ => MpcConfig::trot(),
    };
    let mpc = MpcConfig {
        dt: s.mpc.timestep,
        control_horizon: s.control_horizon(),
        prediction_horizon: s.prediction_horizon(),
        footsteps: s.mpc.footsteps,
        beta: s.beta(),
        foot_size: s.robot.foot_size,
        com_height: s.robot.com_height,
        tail: match s.mpc.tail {
            quadgait_scenario::Tail::Truncated => Tail::Truncated,
            quadgait_scenario::Tail::Periodic => Tail::Periodic,
        },
        stability_constraint: s.mpc.stability_constraint,
        project_dcm: s.mpc.project_dcm.then_some(s.mpc.dcm_margin),
        layout: if s.mpc.parallel_axes { QpLayout::PerAxisParallel } else { QpLayout::PerAxis },
        ..base
    };
    mpc.validate()
        .map_err(|e| AppError::Input { key: format!("{}: mpc", s.source.display()), reason: e.to_string() })?;
    let d = &s.disturbance;
    Ok(PlannerConfig {
        gait,
        step_length: s.gait.planned_step_length(),
        heading_rad: s.gait.heading_rad(),
        length: s.robot.length,
        half_width: s.robot.half_width,
        kin: KinematicBox {
            forward: s.kinematics.forward,
            backward: s.kinematics.backward,
            inside: s.kinematics.inside,
            outside: s.kinematics.outside,
        },
        timing: Timing {
            initial_stance: s.gait.initial_stance,
            step_time: s.gait.step_time(),
            swing_time: s.gait.swing_time(),
        },
        swing_height: s.gait.swing_height,
        walk_zmp: match s.gait.walk_zmp {
            quadgait_scenario::WalkZmp::Triangle => WalkZmp::Triangle,
            quadgait_scenario::WalkZmp::Seed => WalkZmp::Seed,
        },
        walk_zmp_clearance: s.gait.walk_zmp_clearance,
        mpc,
        duration: s.trial.duration,
        disturbance: (d.duration > 0.0 && d.accel != [0.0; 2]).then_some(Disturbance {
            start: d.start,
            duration: d.duration,
            accel: d.accel,
        }),
        replace_tolerance: s.robot.foot_size / 2.0,
        max_failed_ticks: s.mpc.max_failed_ticks,
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    /// The scenario crate cannot see the planner's constant; its default must be the same figure.
    #[test]
    fn scenario_default_walk_clearance_is_the_planners() {
        let s = quadgait_scenario::Scenario::from_str_with("[gait]\nkind = \"walk\"", Path::new("w.toml"), &[])
            .expect("walk scenario");
        assert_eq!(s.gait.walk_zmp_clearance, quadgait_planner::WALK_ZMP_CLEARANCE);
        let cfg = super::planner_config(&s).expect("planner config");
        assert_eq!(cfg.walk_zmp_clearance, quadgait_planner::WALK_ZMP_CLEARANCE);
    }
}
