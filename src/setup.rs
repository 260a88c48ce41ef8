//! From a scenario to the settings of each layer: the one place where scenario keys meet the
//! planner, the controller, the thread layout, the loop and the verdict (shared by `quadgait plan`,
//! `quadgait trial`, `sweep` and `bench`).

use quadgait_control::{settle_time, ControlOptions, PerGait};
use quadgait_dart::{Robot, SimConfig};
use quadgait_planner::{
    CommandSegment, Gait, GaitTiming, KinematicBox, MpcConfig, PlannerConfig, QpLayout, Tail, Timing, WalkZmp,
    TROT_STEP_TIME, TROT_SWING_TIME, WALK_STEP_TIME, WALK_SWING_TIME,
};
use quadgait_scenario::{GaitKind, Runtime, Scenario, Verdict};

use crate::error::AppError;
use crate::trial::{FallLimits, PushSpec, TrialConfig};
use quadgait_control::Gains;

/// The line `quadgait trial` and `quadgait plan` print when `gait.step_length` (`requested`, m)
/// was cut to `gait.max_step_length` (the plan's step `planned`, m); None when it was not.
pub fn step_cut_note(planned: f64, requested: f64) -> Option<String> {
    (planned < requested)
        .then(|| format!("steps of {planned:.3} m: gait.step_length {requested:.3} m is cut to gait.max_step_length"))
}

/// A DART trial's settings, each layer's own.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The robot model (`robot.urdf`, or the built-in ANYmal B).
    pub robot: Robot,
    /// The open-loop planner's settings (plans, a trial's reference run); the trial's own planner
    /// differs only in its QP layout ([`crate::gait::loop_layout`]).
    pub planner: PlannerConfig,
    pub control: ControlOptions,
    pub runtime: Runtime,
    pub trial: TrialConfig,
    pub verdict: Verdict,
}

/// Every setting of a trial from the scenario `s`, the robot model loaded (a URDF that cannot be
/// read names the scenario file and `robot.urdf`).
pub fn setup(s: &Scenario) -> Result<Setup, AppError> {
    let robot = Robot::load_or_builtin(s.robot.urdf.as_deref()).map_err(|e| AppError::Setup {
        file: s.source.clone(),
        key: "robot.urdf".into(),
        reason: e.to_string(),
    })?;
    let trial = trial_config(s, robot.total_mass)?;
    Ok(Setup {
        planner: planner_config(s)?,
        control: control_options(s),
        runtime: s.runtime,
        trial,
        verdict: s.verdict.clone(),
        robot,
    })
}

/// The controller's options: `[control]` and `mpc.feedback`, the gait- and controller-dependent
/// defaults resolved.
pub fn control_options(s: &Scenario) -> ControlOptions {
    let c = &s.control;
    let (trot, walk) = (gait_timing(s).trot, gait_timing(s).walk);
    ControlOptions {
        feedback: s.mpc.feedback(c.kind),
        feedback_gain: c.feedback_gain,
        feedback_velocity_gain: c.feedback_velocity_gain,
        feedback_deadband: c.feedback_deadband,
        feedback_velocity_deadband: c.feedback_velocity_deadband,
        feedback_gate: c.feedback_gate,
        feedback_settle: match c.feedback_settle {
            Some(v) => PerGait::both(v),
            None => PerGait { trot: settle_time(trot.0 - trot.1), walk: settle_time(walk.0 - walk.1) },
        },
        ik_iterations: c.ik_iterations(),
        ik_damping: c.ik_damping,
        accel_feedforward: match c.accel_feedforward {
            Some(v) => PerGait::both(v),
            None => PerGait { trot: c.accel_feedforward(GaitKind::Trot), walk: c.accel_feedforward(GaitKind::Walk) },
        },
        swing_from_measured: c.swing_from_measured,
        early_touchdown: c.early_touchdown,
        wbc: (c.kind == quadgait_scenario::ControllerKind::Wbc).then(|| {
            let w = &s.wbc;
            quadgait_control::wbc::WbcOptions {
                kp_com: w.kp_com,
                kd_com: w.kd_com,
                kp_base: w.kp_base,
                kd_base: w.kd_base,
                kp_swing: w.kp_swing,
                kd_swing: w.kd_swing,
                kp_posture: w.kp_posture,
                kd_posture: w.kd_posture,
                w_com: w.w_com,
                w_base: w.w_base,
                w_swing: w.w_swing,
                w_posture: w.w_posture,
                w_force: w.w_force,
                friction: w.friction,
                min_normal_force: w.min_normal_force,
                knee_limit: w.knee_limit,
                min_knee_bend: w.min_knee_bend,
                knee_horizon: w.knee_horizon,
                ..Default::default()
            }
        }),
        wbc_steps_per_solve: s.wbc.steps_per_solve,
        kp: c.kp,
        kd: c.kd,
    }
}

/// The loop's settings: `[trial]`, `[fall]`, the joint gains, and the base force: `push.*`, or
/// `disturbance.*` as the physically equivalent force `F = m a` (N, world x/y) of a robot of
/// `total_mass` kg on its window (both at once is an error naming the keys).
pub fn trial_config(s: &Scenario, total_mass: f64) -> Result<TrialConfig, AppError> {
    let d = &s.disturbance;
    let push = if d.duration > 0.0 && d.accel != [0.0; 2] {
        if s.push.duration > 0.0 {
            return Err(AppError::Setup {
                file: s.source.clone(),
                key: "disturbance".into(),
                reason: "push.* and disturbance.* together are not supported in a trial".into(),
            });
        }
        PushSpec {
            start: d.start,
            duration: d.duration,
            force: [total_mass * d.accel[0], total_mass * d.accel[1], 0.0],
        }
    } else {
        PushSpec { start: s.push.start, duration: s.push.duration, force: s.push.force }
    };
    Ok(TrialConfig {
        duration: s.trial.duration,
        mpc_timestep: s.mpc.timestep,
        sim: SimConfig { timestep: s.trial.physics_timestep, collision: s.trial.collision, friction: s.trial.friction },
        gains: Gains { kp: s.control.kp, kd: s.control.kd },
        push,
        fall: FallLimits { min_base_height: s.fall.min_base_height, max_tilt_deg: s.fall.max_tilt_deg },
        sensing: s.sensing,
        ground: quadgait_terrain::Ground::new(&s.terrain),
        plant: s.plant,
    })
}

/// Radius of the footprint the known-terrain planner reads the ground under, m: ANYmal B's foot
/// sphere (0.031 m) and a margin.
pub const FOOTPRINT_RADIUS: f64 = 0.035;

/// Each gait's step period, swing, longest step and shortest period: its own defaults unless
/// `gait.step_time`, `gait.swing_time`, `gait.max_step_length` or `gait.min_step_time` say (then for
/// every gait of a schedule; an unset `min_step_time` is each gait's step period).
pub fn gait_timing(s: &Scenario) -> GaitTiming {
    let g = &s.gait;
    let (trot_step, walk_step) = (g.step_time.unwrap_or(TROT_STEP_TIME), g.step_time.unwrap_or(WALK_STEP_TIME));
    GaitTiming {
        trot: (trot_step, g.swing_time.unwrap_or(TROT_SWING_TIME)),
        walk: (walk_step, g.swing_time.unwrap_or(WALK_SWING_TIME)),
        min_step: (g.min_step_time.unwrap_or(trot_step), g.min_step_time.unwrap_or(walk_step)),
        tick: s.mpc.timestep,
        max_step: (
            g.max_step_length.unwrap_or(quadgait_scenario::TROT_MAX_STEP_LENGTH),
            g.max_step_length.unwrap_or(quadgait_scenario::WALK_MAX_STEP_LENGTH),
        ),
    }
}

fn gait_of(kind: GaitKind) -> Gait {
    match kind {
        GaitKind::Stand => Gait::Stand,
        GaitKind::Trot => Gait::Trot,
        GaitKind::Walk => Gait::Walk,
    }
}

/// Planner settings of a scenario: stance (robot.*), gait (gait.*), kinematic box (kinematics.*),
/// IS-MPC (mpc.*), the QP layout of the open-loop runs (runtime.parallel_axes) and the plan's
/// length (trial.duration). The LIP disturbance of `quadgait plan` is an input of each tick, not a
/// setting (`Planner::set_external_accel`).
pub fn planner_config(s: &Scenario) -> Result<PlannerConfig, AppError> {
    let gait = gait_of(s.gait.kind);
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
        foot_size: s.zmp_square(),
        hold_size: s.hold_square(),
        com_height: s.robot.com_height,
        tail: match s.mpc.tail {
            quadgait_scenario::Tail::Truncated => Tail::Truncated,
            quadgait_scenario::Tail::Periodic => Tail::Periodic,
        },
        stability_constraint: s.mpc.stability_constraint,
        project_dcm: s.mpc.project_dcm.then_some(s.mpc.dcm_margin),
        layout: if s.runtime.parallel_axes { QpLayout::PerAxisParallel } else { QpLayout::PerAxis },
        ..base
    };
    mpc.validate().map_err(|e| AppError::Setup { file: s.source.clone(), key: "mpc".into(), reason: e.to_string() })?;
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
        walk_order: match s.gait.walk_order {
            quadgait_scenario::WalkOrder::Auto => None,
            quadgait_scenario::WalkOrder::Seed => Some(quadgait_planner::WalkOrder::Seed),
            quadgait_scenario::WalkOrder::Mirrored => Some(quadgait_planner::WalkOrder::Mirrored),
        },
        trot_zmp_band: s.mpc.trot_zmp_band,
        mpc,
        duration: s.trial.duration,
        replace_tolerance: s.zmp_square() / 2.0,
        max_failed_ticks: s.mpc.max_failed_ticks,
        commands: s
            .commands
            .iter()
            .map(|c| CommandSegment {
                at: c.at,
                gait: gait_of(c.gait),
                vx: c.vx,
                vy: c.vy,
                yaw_rate: c.yaw_rate_deg.to_radians(),
            })
            .collect(),
        gait_timing: gait_timing(s),
        max_acceleration: s.gait.max_acceleration.unwrap_or(f64::INFINITY),
        // The planner's frame has its origin at the hind feet's middle: world x = planner x - length / 2.
        ground: (s.terrain.known && s.terrain.kind != quadgait_scenario::TerrainKind::Flat).then(|| {
            quadgait_planner::KnownGround {
                ground: quadgait_terrain::Ground::new(&s.terrain),
                follow: s.terrain.base_follow,
                origin: [-s.robot.length / 2.0, 0.0],
                footprint: FOOTPRINT_RADIUS,
                foothold_shift: s.terrain.foothold_shift,
                edge_margin: s.terrain.edge_margin,
            }
        }),
        recovery: s.recovery.step_timing_for(s.gait.kind).then_some(quadgait_planner::Recovery {
            dcm_error: s.recovery.dcm_error,
            landing_time: s.recovery.landing_time,
            min_swing: s.recovery.min_swing,
            min_stance: s.recovery.min_stance,
        }),
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    fn walk() -> quadgait_scenario::Scenario {
        quadgait_scenario::Scenario::from_str_with("[gait]\nkind = \"walk\"", Path::new("w.toml"), &[])
            .expect("walk scenario")
    }

    /// The scenario crate cannot see the planner's constants; its defaults must be the same figures.
    #[test]
    fn scenario_defaults_are_the_planners() {
        let s = walk();
        assert_eq!(s.gait.walk_zmp_clearance, quadgait_planner::WALK_ZMP_CLEARANCE);
        let cfg = super::planner_config(&s).expect("planner config");
        assert_eq!(cfg.walk_zmp_clearance, quadgait_planner::WALK_ZMP_CLEARANCE);
        assert_eq!(s.gait.swing_time(), quadgait_planner::WALK_SWING_TIME);
        let seed = quadgait_planner::PlannerConfig::seed(quadgait_planner::Gait::Walk, 0.0, 0.1);
        assert_eq!(seed.timing.swing_time, s.gait.swing_time());
        assert_eq!(seed.timing.step_time, s.gait.step_time());
        let trot = quadgait_planner::PlannerConfig::seed(quadgait_planner::Gait::Trot, 0.0, 0.1);
        let t = quadgait_scenario::Scenario::from_str_with("[gait]\nkind = \"trot\"", Path::new("t.toml"), &[])
            .expect("trot scenario");
        assert_eq!((trot.timing.step_time, trot.timing.swing_time), (t.gait.step_time(), t.gait.swing_time()));
    }

    /// The controller's options are the scenario's keys, the settle time from the gait's phase.
    #[test]
    fn control_options_take_the_keys_and_the_settle_rule() {
        let s = walk();
        let o = super::control_options(&s);
        assert!(o.accel_feedforward.walk && !o.accel_feedforward.trot);
        assert_eq!(o.feedback_settle.walk, 0.0, "walk: 0.15 s phase");
        let t = quadgait_scenario::Scenario::from_str_with(
            "[gait]\nkind = \"trot\"\n[control]\nfeedback_deadband = 0.004\nik_iterations = 5",
            Path::new("t.toml"),
            &[],
        )
        .expect("trot");
        let o = super::control_options(&t);
        assert!((o.feedback_settle.trot - 0.1).abs() < 1e-12);
        assert_eq!((o.feedback_deadband, o.ik_iterations, o.accel_feedforward.trot), (0.004, 5, false));
        assert_eq!(o.validate(), Ok(()));
    }
}
