//! The steering scenarios in DART (issue: velocity commands): each runs the real binary for its
//! schedule, and passes only if the robot walked it: no fall, the verdict's criteria, and the
//! figures checked here again from the raw summary (the yaw by hand from the realized command).

use serde_json::Value;

mod common;

fn trial(name: &str, sets: &[&str]) -> (i32, Value) {
    let (c, s, _) = trial_err(name, sets);
    (c, s)
}

/// [`trial`] with the child's stderr.
fn trial_err(name: &str, sets: &[&str]) -> (i32, Value, String) {
    common::trial("steering", name, sets)
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("no number `{key}`: {v:#}"))
}

/// The schedule walked: exit 0, no fall, verdict passed, every segment within tolerance, the
/// final yaw within 5 deg of the realized yaw rates integrated by hand over the stepping window
/// (from the first segment's start plus the 0.5 s initial stance to the closing stand).
fn check(name: &str, code: i32, s: &Value, duration: f64) {
    let msg = format!("{name}: {s:#}");
    assert_eq!(code, 0, "exit: {msg}");
    assert_eq!(s["fell"], Value::Bool(false), "{msg}");
    assert!((f(s, "duration_s") - duration).abs() < 1e-6, "{msg}");
    assert_eq!(s["passed"], Value::Bool(true), "verdict: {msg}");
    let segs = s["segments"].as_array().unwrap_or_else(|| panic!("no segments: {msg}"));
    let mut yaw = 0.0;
    let mut stepping = true;
    for (i, g) in segs.iter().enumerate() {
        assert_eq!(g["ok"], Value::Bool(true), "segment {i}: {msg}");
        if g["gait"] == "stand" {
            stepping = false;
        }
        if stepping {
            let from = if i == 0 { f(g, "at") + 0.5 } else { f(g, "at") };
            yaw += f(g, "realized_yaw_rate_deg") * (f(g, "until") - from);
        }
    }
    assert!((f(s, "yaw_deg") - yaw).abs() <= 5.0, "yaw {} against {yaw} by hand: {msg}", f(s, "yaw_deg"));
    assert!(f(s, "max_foot_slip_m") < 0.02, "{msg}");
    assert!(f(s, "peak_joint_torque_nm") < 80.0, "{msg}");
    assert!(s["options"].is_object(), "{msg}");
}

#[test]
fn turn_in_place_turns_then_stands() {
    let (c, s) = trial("turn_in_place", &[]);
    check("turn_in_place", c, &s, 20.0);
    // It turned on the spot: the CoM stays within 2 cm of where it started.
    assert!(f(&s, "distance_m") < 0.02, "{s:#}");
    assert!(f(&s, "yaw_deg") > 90.0, "{s:#}");
}

#[test]
fn circle_and_figure_eight_follow_their_turns() {
    let (c, s) = trial("circle", &[]);
    check("circle", c, &s, 20.0);
    assert!(f(&s, "yaw_deg") > 150.0, "{s:#}");
    let (c, s) = trial("figure_eight", &[]);
    check("figure_eight", c, &s, 20.0);
    assert!(f(&s, "yaw_deg").abs() < 10.0, "back to its heading: {s:#}");
}

#[test]
fn lateral_backward_and_walk_turn_walk_their_commands() {
    for name in ["lateral", "backward", "walk_turn"] {
        let (c, s) = trial(name, &[]);
        check(name, c, &s, 20.0);
    }
}

/// A command the gait cannot realize is cut, said once on stderr and in the summary: the segment
/// keeps what was asked and carries the realized values and the reason.
#[test]
fn an_unrealizable_command_is_cut_and_reported() {
    let (c, s, err) = trial_err("turn_in_place", &["command[0].yaw_rate_deg=60", "trial.duration=3"]);
    assert_eq!(c, 0, "{s:#}");
    assert_eq!(err.lines().filter(|l| l.contains("command[0]") && l.contains("cut")).count(), 1, "{err}");
    let g = &s["segments"][0];
    assert_eq!(f(g, "yaw_rate_deg"), 60.0);
    assert!(f(g, "realized_yaw_rate_deg") < 20.0, "{g:#}");
    assert!(g["cut"].as_str().is_some_and(|r| r.contains("scaled by")), "{g:#}");
}

/// Stand 2 s, walk, trot (the gait changes with no stop), stand: each segment's means meet its
/// command, and the robot ends standing still where the plan puts it.
#[test]
fn start_stop_starts_changes_gait_and_stops() {
    let (c, s) = trial("start_stop", &[]);
    check("start_stop", c, &s, 20.0);
    let gaits: Vec<&str> =
        s["segments"].as_array().expect("segments").iter().map(|g| g["gait"].as_str().unwrap_or("")).collect();
    assert_eq!(gaits, ["stand", "walk", "trot", "stand"]);
    let last = &s["segments"][3];
    assert!(f(last, "mean_vx").abs() < 0.01, "standing still at the end: {last:#}");
    assert!((f(&s, "distance_m") - f(&s, "plan_distance_m")).abs() < 0.05, "{s:#}");
}
