//! The gait trials as dynamic-realizability checks (issue 4): each runs the real `quadgait`
//! binary as its own process (cargo's test threads run two at a time on this machine) and
//! reads summary.json. The verdict is recomputed here from the raw figures (CoM start/end,
//! slip, torque) and the plan's distance is checked against the footstep count by hand.

mod common;

use std::path::{Path, PathBuf};

use common::{f, with};
use serde_json::Value;

/// The folder of the trial labelled `label`.
fn out_dir(label: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("gait_trials").join(label)
}

/// [`common::trial_in`] of `scenarios/FILE` (named with its `.toml`) into [`out_dir`]`(label)`:
/// (exit code, summary.json).
fn trial(label: &str, file: &str, sets: &[&str]) -> (i32, Value) {
    let stem = file.strip_suffix(".toml").expect("a scenario file name ends in .toml");
    let (code, s, _) = common::trial_in(&out_dir(label), stem, sets);
    (code, s)
}

/// `sets` under the comparison controller, IK + PD with the MPC fed back (`control.kind = "ik_pd"`):
/// the regressions below pin bugs of that loop (its IK, its joint PD, the CoM feedback gate, step
/// timing on the measured DCM), which the default whole-body controller, open loop, does not run.
fn ik_pd<'a>(sets: &[&'a str]) -> Vec<&'a str> {
    with(sets, "control.kind=ik_pd")
}

/// Support-point travel of the plan by hand: `n` steps completed by `t_end`, each moving the
/// support point by step_length / 2 (trot: two of four feet) or step_length / 4 (walk: one foot).
fn hand_plan_distance(walk: bool, step_length: f64, duration: f64, step_time: f64) -> f64 {
    let t0 = 0.5;
    let n = ((duration - t0) / step_time).floor();
    n * step_length / if walk { 4.0 } else { 2.0 }
}

/// The criteria of point 4 from the raw figures; panics with all the figures on a failure.
fn check_realizable(name: &str, code: i32, s: &Value, walk: bool, step_length: f64, heading_deg: f64) {
    check_realizable_timed(name, code, s, walk, step_length, heading_deg, if walk { 0.5 } else { 0.8 });
}

/// [`check_realizable`] for steps of `step_time` s.
fn check_realizable_timed(
    name: &str,
    code: i32,
    s: &Value,
    walk: bool,
    step_length: f64,
    heading_deg: f64,
    step_time: f64,
) {
    let xy = |key: &str, i: usize| s[key][i].as_f64().unwrap_or_else(|| panic!("{name}: no {key}[{i}]: {s}"));
    let (dx, dy) = (xy("com_end", 0) - xy("com_start", 0), xy("com_end", 1) - xy("com_start", 1));
    let dist = dx.hypot(dy);
    let head = dy.atan2(dx).to_degrees();
    let plan = f(s, "plan_distance_m");
    let hand = hand_plan_distance(walk, step_length, 20.0, step_time);
    let msg = format!("{name}: {s:#}");
    assert_eq!(code, 0, "exit code: {msg}");
    assert_eq!(s["fell"], Value::Bool(false), "{msg}");
    assert!((f(s, "duration_s") - 20.0).abs() < 1e-6, "{msg}");
    assert!((f(s, "distance_m") - dist).abs() < 1e-9, "distance_m is the CoM displacement: {msg}");
    // The plan goes where its footsteps go (10 % of the hand count: the CoM lags the support).
    assert!((plan / hand - 1.0).abs() < 0.10, "plan {plan} m vs {hand} m by hand: {msg}");
    let dh = (f(s, "plan_heading_deg") - heading_deg + 540.0).rem_euclid(360.0) - 180.0;
    // The plan's CoM ends anywhere in its last ZMP square: the walk's (`gait.walk_zmp_square`)
    // moves the end point up to half its side across the heading.
    let square = if walk { quadgait_scenario::WALK_ZMP_SQUARE } else { 0.0 };
    let tol = 1.0 + (0.5 * square / plan).atan().to_degrees();
    assert!(dh.abs() < tol, "plan heading {dh} deg off, {tol} deg allowed: {msg}");
    // The verdict's limits as the summary states them (`[verdict]`), and their defaults.
    let limit = |c: &str| s["criteria"][c]["limit"].as_f64().unwrap_or_else(|| panic!("no {c} limit: {msg}"));
    let (d_max, h_max, slip_max) = (limit("distance_error"), limit("heading_error_deg"), limit("foot_slip_m"));
    let v = quadgait_scenario::Verdict::default();
    assert_eq!((d_max, h_max, slip_max), (v.max_distance_error, v.max_heading_error_deg, v.max_foot_slip), "{msg}");
    assert!((dist / plan - 1.0).abs() <= d_max, "distance {dist} m vs plan {plan} m: {msg}");
    let eh = (head - f(s, "plan_heading_deg") + 540.0).rem_euclid(360.0) - 180.0;
    assert!(eh.abs() <= h_max, "heading {head} deg: {msg}");
    assert!(f(s, "max_foot_slip_m") < slip_max, "slip: {msg}");
    assert!(f(s, "peak_joint_torque_nm") < 80.0, "torque saturated: {msg}");
    assert!(f(s, "com_tracking_rmse_m") < 0.05, "tracking: {msg}");
    assert_eq!(s["passed"], Value::Bool(true), "verdict: {msg}");
    assert!(f(s, "mpc_ticks") >= 2000.0, "{msg}");
}

/// Also pins the slip bug: swing-foot scuffs counted as stance slip (55 mm reported, 4 mm real).
#[test]
fn trot_phi0_walks_20_s() {
    let (c, s) = trial("trot_phi0", "trot_phi0.toml", &[]);
    check_realizable("trot_phi0", c, &s, false, 0.15, 0.0);
}

#[test]
fn trot_phi90_walks_20_s() {
    let (c, s) = trial("trot_phi90", "trot_phi90.toml", &[]);
    check_realizable("trot_phi90", c, &s, false, 0.15, 90.0);
}

/// Also pins the late-touchdown bug: a planned stance foot still in the air was held there
/// (IK target = its measured position), and the knee saturated at 80 N m when it hit the ground.
#[test]
fn trot_phi45_walks_20_s() {
    let (c, s) = trial("trot_phi45", "trot_phi45.toml", &[]);
    check_realizable("trot_phi45", c, &s, false, 0.10, 45.0);
}

/// Regression: with a 5 mm CoM feedback deadband the trot tipped about its support diagonals at
/// 30 deg with 0.10 m steps (107 mm slip, LF knee at 80 N m at 18.2 s).
#[test]
fn trot_phi30_does_not_tip_about_its_support_diagonals() {
    let (c, s) = trial("trot_phi30", "trot_phi0.toml", &["gait.heading_deg=30.0", "gait.step_length=0.10"]);
    check_realizable("trot_phi30", c, &s, false, 0.10, 30.0);
}

/// The other headings the 5 mm deadband failed at (60 deg: slip and 80 N m; -135 deg: fell at 16.2 s).
#[test]
fn trot_at_60_and_minus_135_deg_walks_20_s() {
    for h in [60.0, -135.0] {
        let name = format!("trot_h{h}");
        let set = format!("gait.heading_deg={h}");
        let (c, s) = trial(&name, "trot_phi0.toml", &[set.as_str(), "gait.step_length=0.10"]);
        check_realizable(&name, c, &s, false, 0.10, h);
    }
}

/// The early-touchdown bug: with the body rolled about its support diagonal a swing foot hit the
/// ground 0.15 s early and was dragged 2.7 cm along the rest of its swing, then skidded back 2 cm
/// when its stance began (21.8 mm stance slip at 120 deg, 0.15 m steps; 9 of the 36 headings-sweep
/// trots slid 2.1-2.7 cm). The foot now stops where it lands.
#[test]
fn trot_at_120_deg_lands_early_without_sliding() {
    let (c, s) = trial("trot_h120", "trot_phi0.toml", &ik_pd(&["gait.heading_deg=120.0"]));
    check_realizable("trot_h120", c, &s, false, 0.15, 120.0);
    assert!(f(&s, "max_foot_slip_m") < 0.012, "slip {}", f(&s, "max_foot_slip_m"));
    // The same trial dragging the early foot on (the old behaviour) slides past the 2 cm limit.
    let (_, off) = trial(
        "trot_h120_dragged",
        "trot_phi0.toml",
        &ik_pd(&["gait.heading_deg=120.0", "control.early_touchdown=false"]),
    );
    assert!(f(&off, "max_foot_slip_m") > 0.015, "slip without the stop {}", f(&off, "max_foot_slip_m"));
}

/// A step longer than the trot realizes at every heading (0.30 m sideways: at 0.25 m the trot at
/// 90 deg saturates a knee and falls) is cut to `gait.max_step_length` (0.20 m), and walks; with
/// the cut lifted the same trial fails.
#[test]
fn a_step_beyond_the_trots_reach_is_cut_to_it_and_walks() {
    let sets = ["gait.heading_deg=90.0", "gait.step_length=0.30", "control.kind=ik_pd"];
    let (c, s) = trial("trot_h90_long", "trot_phi0.toml", &sets);
    check_realizable("trot_h90_long", c, &s, false, 0.20, 90.0);
    assert_eq!((f(&s, "step_length_m"), f(&s, "requested_step_length_m")), (0.20, 0.30));
    let (_, uncut) = trial("trot_h90_long_uncut", "trot_phi0.toml", &with(&sets, "gait.max_step_length=0.30"));
    assert_eq!(uncut["passed"], false, "{uncut:#}");
}

/// The lift-off jump: a trot foot that lands early (the body rolled toward it) stands short of
/// its foothold, and its next swing started at the planned foothold, so the leg's reference
/// jumped (17 cm, 80 N m on the lifting legs, the foot flung 3 cm above its apex) and the trot at
/// 90 deg with 0.25 m steps fell at 5.4 s. With `control.swing_from_measured` the swing starts
/// where the foot stands and that trot walks; it stays opt-in (held pushes fare worse with it
/// under IK + PD; the trot push map sets it).
#[test]
fn with_swing_from_measured_an_early_foot_lifts_off_from_where_it_stands() {
    let sets = ["gait.heading_deg=90.0", "gait.step_length=0.25", "gait.max_step_length=0.25", "control.kind=ik_pd"];
    let (c, s) =
        trial("trot_h90_025_from_measured", "trot_phi0.toml", &with(&sets, "control.swing_from_measured=true"));
    check_realizable("trot_h90_025_from_measured", c, &s, false, 0.25, 90.0);
    assert!(f(&s, "peak_joint_torque_nm") < 65.0, "peak {}", f(&s, "peak_joint_torque_nm"));
    let (_, planned) = trial("trot_h90_025", "trot_phi0.toml", &sets);
    assert_eq!(planned["fell"], Value::Bool(true), "{planned:#}");
    assert_eq!(planned["peak_joint_torque_nm"], 80.0, "{planned:#}");
}

/// The fixed settle bug: the CoM feedback gate opened 0.1 s after the four feet were down,
/// whatever the step time. With 0.6 s steps (a 0.1 s four-feet phase) it opened on one tick a
/// step, and the trot at 120 deg saturated a knee and slid 97 mm; with 1 s steps (0.5 s) the
/// measured sway kept re-placing feet (27 times) and the trot at 30 deg ended 5.7 deg off its
/// heading. The gate now opens for the phase's last 0.2 s (all of a shorter one).
#[test]
fn the_feedback_gate_follows_the_step_time() {
    let (c, s) = trial("trot_h120_step06", "trot_phi0.toml", &ik_pd(&["gait.heading_deg=120.0", "gait.step_time=0.6"]));
    check_realizable_timed("trot_h120_step06", c, &s, false, 0.15, 120.0, 0.6);
    let (c, s) = trial("trot_h30_step10", "trot_phi0.toml", &ik_pd(&["gait.heading_deg=30.0", "gait.step_time=1.0"]));
    check_realizable_timed("trot_h30_step10", c, &s, false, 0.15, 30.0, 1.0);
    // The fixed gate's failure, on the seed's plan (the four-feet square hides it).
    let (_, fixed) = trial(
        "trot_h30_step10_settle01",
        "trot_phi0.toml",
        &ik_pd(&[
            "gait.heading_deg=30.0",
            "gait.step_time=1.0",
            "control.feedback_settle=0.1",
            "gait.trot_four_feet_square=0.02",
        ]),
    );
    assert_eq!(fixed["passed"], Value::Bool(false), "{fixed:#}");
}

/// The straight-knee bug: walking forward-right (300 deg) with 0.15 m steps the front right leg
/// straightens sideways, and with the IK's damping at 1e-4 its knee hit the 80 N m limit at a
/// late touchdown (3.36 s; the stretched leg turned mm of foot target into 0.2 rad of knee
/// reference). At the default 3e-4 the trial passes; the old damping must still saturate.
#[test]
fn walk_at_300_deg_with_long_steps_keeps_its_knees_under_the_limit() {
    let sets = ["gait.heading_deg=300.0", "gait.step_length=0.15", "control.kind=ik_pd"];
    let (c, s) = trial("walk_h300", "walk_phi0.toml", &sets);
    check_realizable("walk_h300", c, &s, true, 0.15, -60.0);
    assert!(f(&s, "peak_joint_torque_nm") < 70.0, "peak {}", f(&s, "peak_joint_torque_nm"));
    // The stretched front right foot rolls: its centre travelled 18.7 mm over a stance, its
    // contact point slid 5.7 mm (measured); slip counted as centre travel was the sweeps' edge.
    let (slip, travel) = (f(&s, "max_foot_slip_m"), f(&s, "max_foot_travel_m"));
    assert!(travel > slip + 0.008, "slip {slip} m, centre travel {travel} m");
    let (_, old) = trial("walk_h300_lambda1e-4", "walk_phi0.toml", &with(&sets, "control.ik_damping=1e-4"));
    assert!(f(&old, "peak_joint_torque_nm") >= 79.9, "peak at 1e-4 {}", f(&old, "peak_joint_torque_nm"));
    assert_eq!(old["peak_joint_torque_joint"], "RF_KFE", "{old:#}");
}

#[test]
fn walk_phi0_walks_20_s() {
    let (c, s) = trial("walk_phi0", "walk_phi0.toml", &[]);
    check_realizable("walk_phi0", c, &s, true, 0.10, 0.0);
}

#[test]
fn walk_phi90_walks_20_s() {
    let (c, s) = trial("walk_phi90", "walk_phi90.toml", &[]);
    check_realizable("walk_phi90", c, &s, true, 0.10, 90.0);
}

#[test]
fn walk_phi45_walks_20_s() {
    let (c, s) = trial("walk_phi45", "walk_phi45.toml", &[]);
    check_realizable("walk_phi45", c, &s, true, 0.10, 45.0);
}

/// Regression: with the walk's ZMP square touching the three-feet triangle's edge the foot opposite
/// the swinging one carried almost nothing and left the ground (about 100 of 600 ticks in 6 s,
/// the robot standing on a diagonal); the default clearance keeps three feet down.
#[test]
fn walk_keeps_three_feet_down_with_its_zmp_square_clear_of_the_triangle_edges() {
    let (code, s) = trial("walk45_support", "walk_phi45.toml", &ik_pd(&["trial.duration=6"]));
    let (code0, s0) =
        trial("walk45_support_edge", "walk_phi45.toml", &ik_pd(&["trial.duration=6", "gait.walk_zmp_clearance=0"]));
    assert_eq!((code, code0), (0, 0), "both walk 6 s: {s} {s0}");
    let (lost, lost0) = (f(&s, "support_lost_ticks"), f(&s0, "support_lost_ticks"));
    assert!(lost <= 30.0, "default clearance: support lost on {lost} ticks");
    assert!(lost0 >= 60.0, "square on the edge: support lost on only {lost0} ticks (the check would not see the bug)");
}

#[test]
fn hard_sideways_shove_while_trotting_topples_it() {
    let (c, s) = trial(
        "trot_shove",
        "trot_phi0.toml",
        &["push.start=5.0", "push.duration=0.25", "push.force=[0.0, 900.0, 0.0]", "trial.duration=8.0"],
    );
    assert_eq!(c, 1, "{s:#}");
    assert_eq!(s["fell"], Value::Bool(true), "{s:#}");
    let t = f(&s, "fall_time_s");
    assert!(t > 5.0 && t < 8.0, "falls after the shove: {s:#}");
    assert_eq!(s["passed"], Value::Bool(false), "{s:#}");
    assert_eq!(s["criteria"]["fell_s"]["ok"], Value::Bool(false), "{s:#}");
}

/// A sideways push (m · 2.75 m/s² for 0.14 s at 3.8 s) that the planner sees through the measured
/// CoM raises `changed`: the feet are re-placed on the real robot and the trot carries on and
/// passes (2 m/s² raises nothing since early-landing feet stop where they land; 3 m/s² re-places
/// twice and saturates a knee).
#[test]
fn a_push_that_raises_changed_re_places_the_feet_and_the_trot_walks_on() {
    // The scenario keeps the seed's point-foot square in the four-feet phases (the default
    // `gait.trot_four_feet_square` takes this push without a replacement).
    let sets = ["disturbance.accel=[0.0, 2.75]", "trial.duration=8.0"];
    let (c, s) = trial("trot_replace", "trot_phi0_disturb_05.toml", &ik_pd(&sets));
    assert_eq!(c, 0, "{s:#}");
    assert!(f(&s, "changed_count") >= 1.0, "no foot replacement: {s:#}");
    assert_eq!(s["fell"], Value::Bool(false), "{s:#}");
    assert_eq!(s["passed"], Value::Bool(true), "{s:#}");
    // trial.csv carries the planner's side per tick: its `changed` column counts the same ticks
    let csv = std::fs::read_to_string(out_dir("trot_replace").join("trial.csv")).expect("trial.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = header.iter().position(|h| *h == "changed").expect("changed column");
    assert!(header.contains(&"com_ref_x") && header.contains(&"zmp_y"), "{header:?}");
    let changed = lines.filter(|l| l.split(',').nth(col) == Some("1")).count();
    assert_eq!(changed as f64, f(&s, "changed_count"));
}

/// Step timing (`[recovery]`): a 40 N s push backward (-400 N for 0.1 s at 6.3 s, in the LF+RH
/// swing) topples the trot when the plan keeps its step times (it falls about 2.5 s later, its
/// reference never hearing of the push); with the step in progress cut short and the next steps
/// sooner it runs its 12 s upright. Its feet slide 0.2 m (a push survived by cutting steps meets
/// the verdict's 20 mm in no trial of the push map), so only the verdict's fall criterion is asked.
#[test]
fn a_push_that_toppled_the_trot_is_survived_by_cutting_the_step_short() {
    let sets = [
        "push.start=6.3",
        "push.duration=0.1",
        "push.force=[-400.0, 0.0, 0.0]",
        "trial.duration=12.0",
        "control.kind=ik_pd",
    ];
    let (c, s) = trial("trot_push_cut", "trot_phi0.toml", &sets);
    assert_eq!(c, 0, "{s:#}");
    assert_eq!(s["fell"], Value::Bool(false), "{s:#}");
    assert!((f(&s, "duration_s") - 12.0).abs() < 1e-6, "{s:#}");
    assert_eq!(s["criteria"]["fell_s"]["ok"], Value::Bool(true), "{s:#}");
    assert!(f(&s, "steps_cut") >= 1.0, "no step cut: {s:#}");
    assert!(f(&s, "max_tilt_deg") < 20.0, "{s:#}");
    assert_eq!(s["options"]["recovery"]["step_timing"], Value::Bool(true), "recorded in options: {s:#}");
    let (_, s0) = trial("trot_push_uncut", "trot_phi0.toml", &with(&sets, "recovery.step_timing=false"));
    assert_eq!(s0["fell"], Value::Bool(true), "without step timing it falls: {s0:#}");
    assert_eq!(f(&s0, "steps_cut"), 0.0, "{s0:#}");
}

/// The distorted-stance bug: after 100 N for 0.3 s sideways the trot's foot replacements kept each
/// later step's displacement, so the re-placed diagonal stayed offset from the other; 75
/// re-placements later the right front foot stood 0.10 m inward, the planned ZMP left the support
/// and the robot fell at 12.06 s. Later steps now restore the stance's shape (10 re-placements
/// over 20 s, passed).
#[test]
fn a_sideways_push_leaves_the_trot_its_stance_shape() {
    let sets = ["push.start=5.0", "push.duration=0.3", "push.force=[0.0, 100.0, 0.0]", "trial.duration=14.0"];
    let (c, s) = trial("trot_push_shape", "trot_phi0.toml", &ik_pd(&sets));
    assert_eq!(c, 0, "{s:#}");
    assert_eq!(s["fell"], Value::Bool(false), "{s:#}");
    assert_eq!(s["passed"], Value::Bool(true), "{s:#}");
    let n = f(&s, "changed_count");
    assert!((1.0..30.0).contains(&n), "{n} foot replacements: {s:#}");
}

/// Regression: a planner failure mid-trial (here provoked by full CoM velocity feedback without
/// the DCM projection, which makes the IS-MPC QP infeasible within seconds) ended the program
/// with exit 2 and no summary, as if the input were bad; now the trial stops there, exit 1,
/// with `halted` and a failed verdict.
#[test]
fn planner_failure_mid_trial_is_exit_1_with_a_summary_not_exit_2() {
    let (c, s) = trial(
        "trot_full_feedback",
        "trot_phi0.toml",
        // Without step timing, which answers an infeasible QP by cutting steps (it then falls instead),
        // and on the seed's plan (the four-feet square keeps this QP feasible).
        &ik_pd(&[
            "trial.duration=8.0",
            "mpc.project_dcm=false",
            "control.feedback_velocity_gain=1",
            "recovery.step_timing=false",
            "gait.trot_four_feet_square=0.02",
        ]),
    );
    assert_eq!(c, 1, "{s:#}");
    assert_eq!(s["fell"], Value::Bool(false), "{s:#}");
    let why = s["halted"].as_str().unwrap_or_else(|| panic!("no halted: {s:#}"));
    assert!(why.starts_with("planner failed at"), "{why}");
    assert!(f(&s, "duration_s") < 8.0, "{s:#}");
    assert_eq!(s["passed"], Value::Bool(false), "{s:#}");
    assert_eq!(s["criteria"]["fell_s"]["ok"], Value::Bool(false), "{s:#}");
}

/// The house move (crates control and dart, one controller interface) changed no figure: the
/// default trot and walk end where they ended before it, with the same peak torque. To 1e-6
/// (m, deg, N m): the moves since of the tick QPs that went to clarabel onto the exact active
/// set, and of the IK onto the Rust kinematic model, shift these figures by up to 3e-7.
#[test]
fn default_trot_and_walk_keep_their_figures_across_the_restructuring() {
    // summary.json of 17e8bbf (before the move), `quadgait trial scenarios/X.toml`.
    // Both under the controller then the default (IK + PD) and with the squares they then had (the point foot's; `gait.walk_zmp_square` and
    // `gait.trot_four_feet_square` came later).
    let pins = [
        (
            "trot_phi0",
            &["gait.trot_four_feet_square=0.02", "control.kind=ik_pd"][..],
            1.8127119703771164,
            -0.7988852077746018,
            40.229389609340785,
        ),
        (
            "walk_phi0",
            &["gait.walk_zmp_square=0.02", "control.kind=ik_pd"][..],
            0.9602027006366448,
            0.6127802748653526,
            41.874580437108015,
        ),
    ];
    for (name, sets, distance, heading, peak) in pins {
        let (c, s) = trial(&format!("{name}_pinned"), &format!("{name}.toml"), sets);
        assert_eq!(c, 0, "{s:#}");
        for (key, want) in [("distance_m", distance), ("heading_deg", heading), ("peak_joint_torque_nm", peak)] {
            assert!((f(&s, key) - want).abs() <= 1e-6, "{name} {key}: {} against {want}", f(&s, key));
        }
        // The options the run used are recorded.
        assert_eq!(s["options"]["control"]["ik_iterations"], 3, "{s:#}");
        assert_eq!(s["options"]["runtime"]["spin_wait"], false, "{s:#}");
    }
}

/// The default controller is the torque-level whole-body QP (`control.kind = "wbc"`) on the
/// planner's open-loop references (`mpc.feedback` unset: off under the WBC; with the gated
/// feedback the trot falls unless `mpc.trot_zmp_band` is set, tests/fast.rs). It walks the default
/// trot and walk more level than IK + PD (roll and pitch below 1 deg, IK + PD's trot 3.65 deg), and
/// summary.json's `options` says which controller and loop ran.
#[test]
fn the_default_whole_body_controller_walks_the_open_loop_plan() {
    for (name, scenario, walk, step) in
        [("wbc_trot", "trot_phi0.toml", false, 0.15), ("wbc_walk", "walk_phi0.toml", true, 0.10)]
    {
        let (c, s) = trial(name, scenario, &[]);
        check_realizable(name, c, &s, walk, step, 0.0);
        assert!(f(&s, "max_tilt_deg") < 1.0, "{name}: tilt {}", f(&s, "max_tilt_deg"));
        assert!(s["options"]["control"]["wbc"].is_object(), "{name}: the options record the WBC's settings");
        assert_eq!(s["options"]["control"]["feedback"], Value::Bool(false), "{name}: open loop: {s:#}");
        assert_eq!(f(&s, "mpc_feedback_ticks"), 0.0, "{name}: {s:#}");
        assert_eq!(s["options"]["control"]["ik_iterations"], 1, "{name}: the IK gives the posture target: {s:#}");
    }
    // IK + PD's default loop is closed on the measured CoM.
    let (_, s) = trial("ik_pd_trot_short", "trot_phi0.toml", &ik_pd(&["trial.duration=3"]));
    assert_eq!(s["options"]["control"]["feedback"], Value::Bool(true), "{s:#}");
    assert!(s["options"]["control"]["wbc"].is_null(), "{s:#}");
    assert!(f(&s, "mpc_feedback_ticks") > 0.0, "{s:#}");
}

/// Faster than the IK + PD can go: with 0.3 s steps of 0.25 m (0.40 m/s) the IK + PD trot saturates
/// a joint at 80 N m and slides 108 mm (docs/measurements.md); the whole-body controller walks the
/// open-loop plan its 20 s within the verdict.
#[test]
fn the_whole_body_controller_trots_at_0_4_m_per_s() {
    let sets = ["gait.step_time=0.3", "gait.swing_time=0.25", "gait.step_length=0.25", "gait.max_step_length=0.4"];
    let (c, s) = trial("wbc_trot_fast", "trot_phi0.toml", &sets);
    check_realizable_timed("wbc_trot_fast", c, &s, false, 0.25, 0.0, 0.3);
    assert!(f(&s, "distance_m") / 20.0 > 0.38, "{s:#}");
}

/// The plan a trial is judged against is the planner's open-loop run (`quadgait plan`'s). With the
/// MPC open loop (the default WBC) the trial takes it from its own planner, which is that run, and
/// runs no second one; fed back (IK + PD) it runs the plan again beside the loop. Both give
/// `quadgait plan`'s distance to the QP solver's tolerance.
#[test]
fn the_plan_figures_are_the_open_loop_plan_with_or_without_a_second_run() {
    let sets = ["trial.duration=4"];
    let out = out_dir("plan_of_trot_4s");
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/trot_phi0.toml");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_quadgait"))
        .arg("plan")
        .arg(&scenario)
        .args(["--set", sets[0], "--out"])
        .arg(&out)
        .output()
        .expect("run quadgait plan");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("plan summary")).expect("json");
    let want = f(&plan, "distance_m");
    assert!(want > 0.3, "{plan:#}");
    for (label, trial_sets, second_run) in
        [("open_loop_trot_4s", sets.to_vec(), false), ("fed_back_trot_4s", ik_pd(&sets), true)]
    {
        let (c, s) = trial(label, "trot_phi0.toml", &trial_sets);
        assert_eq!(c, 0, "{label}: {s:#}");
        let got = f(&s, "plan_distance_m");
        assert!((got - want).abs() < 1e-7, "{label}: plan distance {got} m, quadgait plan {want} m");
        assert_eq!(f(&s, "reference_run_wall_s") > 1e-3, second_run, "{label}: {s:#}");
    }
}
