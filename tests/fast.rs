//! The fast scenarios in DART (issue: faster): 20 s each with the whole-body controller, and
//! each passes only if the robot walked the commanded speed: no fall, the verdict (slip, torque,
//! segment speeds), and the last segment's measured mean velocity checked here against the command.

mod common;

use common::{f, passed, trial, walked, with};

/// The last command segment's measured means (m/s, deg/s) and its step time from the summary.
fn last_segment(s: &serde_json::Value) -> (f64, f64, f64) {
    let segs = s["segments"].as_array().expect("segments");
    let g = segs.last().expect("a segment");
    assert!(g["cut"].is_null(), "the command was cut: {g:#}");
    (f(g, "mean_vx"), f(g, "mean_vy"), f(g, "mean_yaw_rate_deg"))
}

#[test]
fn trot_fast_trots_at_half_a_metre_per_second() {
    let (code, s, _) = trial("fast", "trot_fast", &[]);
    walked("trot_fast", code, &s);
    let (vx, vy, _) = last_segment(&s);
    assert!((vx - 0.5).abs() < 0.025 && vy.abs() < 0.025, "{vx} {vy}");
    // 0.5 m/s after a 2 s ramp from the 0.5 s stance: at least 9 m in 20 s.
    assert!(f(&s, "distance_m") > 9.0, "{}", f(&s, "distance_m"));
    // The whole-body QP at 500 Hz (`wbc.steps_per_solve` 2, the ticks on even steps): one solve
    // per two of the 20 000 physics steps, none failed.
    let w = &s["wbc"];
    assert_eq!((w["solves"].as_u64(), w["failures"].as_u64()), (Some(10_000), Some(0)), "{w:#}");
}

#[test]
fn trot_fast_lateral_trots_sideways_at_a_quarter_metre_per_second() {
    let (code, s, _) = trial("fast", "trot_fast_lateral", &[]);
    walked("trot_fast_lateral", code, &s);
    let (vx, vy, _) = last_segment(&s);
    assert!((vy - 0.25).abs() < 0.0125 && vx.abs() < 0.0125, "{vx} {vy}");
}

#[test]
fn trot_fast_turn_turns_at_30_deg_per_second_while_trotting_0_4() {
    let (code, s, _) = trial("fast", "trot_fast_turn", &[]);
    walked("trot_fast_turn", code, &s);
    let (vx, vy, w) = last_segment(&s);
    assert!((vx - 0.4).abs() < 0.02 && vy.abs() < 0.02 && (w - 30.0).abs() < 1.5, "{vx} {vy} {w}");
}

#[test]
fn walk_fast_walks_at_0_15() {
    let (code, s, _) = trial("fast", "walk_fast", &[]);
    walked("walk_fast", code, &s);
    let (vx, vy, _) = last_segment(&s);
    assert!((vx - 0.15).abs() < 0.0075 && vy.abs() < 0.0075, "{vx} {vy}");
}

/// The bug this pins: with 1.0 s trot steps at 30 deg the body lags its plan on the second
/// diagonal (the plan's ZMP sits off the two feet's line), LF's swing target comes out of reach,
/// and the whole-body QP's Cartesian swing task drove the knee straight and through (KFE −0.79
/// to +0.24 rad in 0.1 s, joint accelerations of 600 rad/s²): the leg landed inverted and the
/// trot fell at 2.96 s. The knee bound (`wbc.knee_limit`) keeps the knee bent; without it the
/// same 3.5 s still falls, so the scenario still reproduces the defect.
#[test]
fn wbc_swing_beyond_reach_does_not_invert_the_knee() {
    // On the seed's plan (the point foot's square in the four-feet phases too), where the defect showed.
    let sets = [
        "control.kind=wbc",
        "mpc.feedback=false",
        "gait.step_time=1.0",
        "gait.heading_deg=30",
        "trial.duration=3.5",
        "gait.trot_four_feet_square=0.02",
    ];
    let (code, s, _) = trial("fast", "trot_phi0", &sets);
    passed(code, &s);
    assert!(f(&s, "peak_joint_torque_nm") < 70.0, "{s:#}");
    let (code, s, _) = trial("fast", "trot_phi0", &with(&sets, "wbc.knee_limit=false"));
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "without the knee bound: {s:#}");
}

/// Regression: the whole-body controller with the MPC closed on the measured CoM (`mpc.feedback`,
/// then the default) fell at 4.18 s on the seed trot. The ideal biped's ZMP square lets the plan put
/// its ZMP up to 13.7 mm off the two standing feet's line; the WBC, which makes the contact forces
/// the plan implies, cannot, so the body drifted off its reference on every diagonal and the fed
/// back CoM drove the plan further out. With `mpc.trot_zmp_band` the plan keeps its ZMP within
/// 3.4 mm of that line and the loop closes; without it the same 6 s still fall.
#[test]
fn wbc_with_the_mpc_fed_back_trots_once_the_zmp_stays_on_the_diagonal() {
    // On the seed's plan (the point foot's square in the four-feet phases too), where the fall showed.
    let sets = ["mpc.feedback=true", "mpc.trot_zmp_band=0.0034", "trial.duration=6", "gait.trot_four_feet_square=0.02"];
    let (code, s, _) = trial("fast", "trot_phi0", &sets);
    assert_eq!((code, &s["passed"]), (0, &serde_json::Value::Bool(true)), "{s:#}");
    assert!(f(&s, "mpc_feedback_ticks") > 100.0, "the MPC must be fed back: {s:#}");
    assert!(f(&s, "com_tracking_rmse_m") < 0.005, "{s:#}");
    let (code, s, _) = trial("fast", "trot_phi0", &sets[..1].iter().chain(&sets[2..]).copied().collect::<Vec<_>>());
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "without the band: {s:#}");
}

/// The MPC on the full measured state: with the whole-body controller it may start every tick from
/// the measured CoM position and velocity (gate off, no deadband, a velocity gain of 1) once its
/// ZMP stays on the standing diagonal (`mpc.trot_zmp_band`). Without the band the same 8 s fall:
/// the plan puts its ZMP off the two feet's line, which no contact force can follow, the body
/// drifts from the plan, and the plan restarted from the drifted body asks for more of it.
#[test]
fn wbc_trots_on_the_full_measured_state_every_tick_once_the_zmp_stays_on_the_diagonal() {
    let full = [
        "mpc.feedback=true",
        "control.feedback_gate=false",
        "control.feedback_velocity_gain=1",
        "control.feedback_deadband=0",
        "trial.duration=8",
    ];
    let (code, s, _) = trial("fast", "trot_phi0", &with(&full, "mpc.trot_zmp_band=0.002"));
    assert_eq!((code, &s["passed"]), (0, &serde_json::Value::Bool(true)), "{s:#}");
    assert_eq!(f(&s, "mpc_feedback_ticks"), f(&s, "mpc_ticks"), "every tick fed back: {s:#}");
    assert_eq!(f(&s, "changed_count"), 0.0, "no foot re-placed: {s:#}");
    let (code, s, _) = trial("fast", "trot_phi0", &full);
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "without the band: {s:#}");
}

/// The whole-body controller's speed envelope at every heading (docs/measurements.md: a 0.7 m/s
/// trot, 0.8 m/s falls at 60 deg): the 0.7 m/s trot at 60 deg, one of the headings that fall at
/// 0.8, with steps of up to 0.35 m at the speed rule's 0.25 s.
#[test]
fn the_wbc_trots_0_7_m_per_s_at_60_deg() {
    let sets = ["trial.duration=10", "command[0].vx=0.35", "command[0].vy=0.606218", "gait.max_step_length=0.35"];
    let (code, s, _) = trial("fast", "trot_fast", &sets);
    passed(code, &s);
    let (vx, vy, _) = last_segment(&s);
    assert!((vx - 0.35).abs() < 0.035 && (vy - 0.606218).abs() < 0.035, "{vx} {vy}");
}

/// Regression: the walk at 0.25 m/s passed to the left and fell to the right (and failed at every
/// heading from 210 to 330 deg): the seed's walk order is chiral, so the two were not mirror
/// images. A walk that moves right now steps the mirrored order (`gait.walk_order` `auto`) and
/// walks; in the seed's order the same walk still falls.
#[test]
fn the_wbc_walks_0_25_m_per_s_to_the_right_in_the_mirrored_order() {
    let sets = [
        "trial.duration=10",
        "command[0].gait=walk",
        "command[0].vx=0.0",
        "command[0].vy=-0.25",
        "gait.step_time=0.5",
        "gait.swing_time=0.35",
        "gait.min_step_time=0.3",
        "gait.max_step_length=0.3",
        "gait.max_acceleration=0.1",
    ];
    let (code, s, _) = trial("fast", "trot_fast", &sets);
    passed(code, &s);
    let (vx, vy, _) = last_segment(&s);
    assert!((vy + 0.25).abs() < 0.025 && vx.abs() < 0.025, "{vx} {vy}");
    assert_eq!(s["options"]["walk_order"], "auto", "{s:#}");
    let (code, s, _) = trial("fast", "trot_fast", &with(&sets, "gait.walk_order=seed"));
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "in the seed's order: {s:#}");
}
