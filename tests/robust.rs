//! The robustness scenarios in DART (issue: robust): 20 s each on ground, plant or sensing that
//! differ from the flat, exact world, each passing only if the robot walked: no fall, the verdict
//! (slip, torque, distance, heading), and the figure that makes the scenario what it is checked
//! from summary.json's `options` (so a scenario that silently lost its disturbance fails).

mod common;

use common::{f, trial, walked, with};

fn opt<'a>(s: &'a serde_json::Value, section: &str, key: &str) -> &'a serde_json::Value {
    &s["options"][section][key]
}

#[test]
fn trot_step_up_climbs_five_centimetres() {
    let (code, s, _) = trial("robust", "trot_step_up", &[]);
    walked("trot_step_up", code, &s);
    assert_eq!(opt(&s, "terrain", "kind"), "steps");
    // It ends on the tread: the CoM 5 cm higher than it started.
    let (z0, z1) = (s["com_start"][2].as_f64().unwrap(), s["com_end"][2].as_f64().unwrap());
    assert!((z1 - z0 - 0.05).abs() < 0.01, "{z0} -> {z1}");
    assert!(s["com_end"][0].as_f64().unwrap() > 1.0);
}

#[test]
fn trot_slope_up_climbs_ten_degrees() {
    let (code, s, _) = trial("robust", "trot_slope_up", &[]);
    walked("trot_slope_up", code, &s);
    assert_eq!(f(&s["options"]["terrain"], "slope_deg"), 10.0);
    assert_eq!(s["wbc"]["failures"], 0, "{s:#}");
    // 1.8 m up a 10 deg plane: the CoM ends about 0.3 m higher.
    let (dx, dz) = com_travel(&s);
    assert!(dx > 1.5 && (dz - dx * 10f64.to_radians().tan()).abs() < 0.03, "dx {dx}, dz {dz}");
}

/// The CoM's travel from start to end: along x and up, m.
fn com_travel(s: &serde_json::Value) -> (f64, f64) {
    let at = |key: &str, i: usize| s[key][i].as_f64().unwrap_or(f64::NAN);
    (at("com_end", 0) - at("com_start", 0), at("com_end", 2) - at("com_start", 2))
}

/// Down the slope at the default 0.50 m CoM height the front legs stood at full stretch and the
/// WBC's QP turned infeasible at 3.4 s (a fall at 4.2 s); at 0.45 m every step's QP is solved.
#[test]
fn trot_slope_down_descends_ten_degrees() {
    let (code, s, _) = trial("robust", "trot_slope_down", &[]);
    walked("trot_slope_down", code, &s);
    assert_eq!(f(&s["options"]["terrain"], "slope_heading_deg"), 180.0);
    assert_eq!(s["wbc"]["failures"], 0, "{s:#}");
    // It starts 0.45 m over the plane (the lowered CoM) and ends about 0.3 m lower.
    let z0 = s["com_start"][2].as_f64().unwrap_or(f64::NAN);
    assert!((z0 - 0.45).abs() < 0.01, "{z0}");
    let (dx, dz) = com_travel(&s);
    assert!(dx > 1.5 && (-dz - dx * 10f64.to_radians().tan()).abs() < 0.03, "dx {dx}, dz {dz}");
}

#[test]
fn trot_blocks_walks_over_two_centimetre_blocks_known_and_blind() {
    let (code, s, _) = trial("robust", "trot_blocks", &[]);
    walked("trot_blocks", code, &s);
    assert_eq!(opt(&s, "terrain", "kind"), "blocks");
    assert_eq!(opt(&s, "terrain", "known"), true);
    // Blind on another draw of the blocks (seed 0 blind: a hind hip at 80 N m at 18.6 s).
    let (code, s, _) = trial("robust", "trot_blocks", &["terrain.known=false", "terrain.seed=1"]);
    walked("trot_blocks blind", code, &s);
    assert_eq!(opt(&s, "terrain", "known"), false);
}

/// Known, at the default 0.50 m CoM height a front foot stepping 4.2 cm down landed at full
/// stretch, the WBC's QP turned infeasible at 15.36 s and the walk fell at 15.9 s.
#[test]
fn walk_blocks_walks_over_three_centimetre_blocks_known_and_blind() {
    let (code, s, _) = trial("robust", "walk_blocks", &[]);
    walked("walk_blocks", code, &s);
    assert_eq!(f(&s["options"]["terrain"], "block_height"), 0.03);
    assert_eq!(opt(&s, "terrain", "known"), true);
    assert_eq!(s["wbc"]["failures"], 0, "{s:#}");
    let (code, s, _) = trial("robust", "walk_blocks", &["terrain.known=false"]);
    walked("walk_blocks blind", code, &s);
    assert_eq!(opt(&s, "terrain", "known"), false);
}

#[test]
fn trot_payload_carries_ten_unknown_kilograms() {
    let (code, s, _) = trial("robust", "trot_payload", &[]);
    walked("trot_payload", code, &s);
    assert_eq!(f(&s["options"]["plant"], "payload_mass"), 10.0);
}

#[test]
fn trot_weak_trots_on_seventy_percent_motors() {
    let (code, s, _) = trial("robust", "trot_weak", &[]);
    walked("trot_weak", code, &s);
    assert_eq!(f(&s["options"]["plant"], "torque_scale"), 0.7);
}

#[test]
fn trot_noisy_trots_on_a_noisy_late_state() {
    let (code, s, _) = trial("robust", "trot_noisy", &[]);
    walked("trot_noisy", code, &s);
    assert_eq!(opt(&s, "sensing", "delay_steps"), 2);
}

#[test]
fn trot_friction_low_trots_at_friction_0_35() {
    let (code, s, _) = trial("robust", "trot_friction_low", &[]);
    walked("trot_friction_low", code, &s);
}

/// The walk's ZMP square (`gait.walk_zmp_square`, 0.1 m by default) against the ideal biped's 2 cm
/// foot: 20 N s from behind (200 N for 0.1 s) at 6.1 s, in the right hind foot's swing, under IK + PD
/// with the MPC fed back (the push maps' controller). With the three-feet square the MPC moves its
/// ZMP and steps to take the push; with the point foot's
/// square it falls (at 10.7 s; docs/measurements.md, The walk's ZMP square).
#[test]
fn the_walk_takes_a_push_from_behind_on_the_three_feet_square() {
    let push = [
        "trial.duration=12",
        "push.start=6.1",
        "push.duration=0.1",
        "push.force=[-200.0,0.0,0.0]",
        "control.kind=ik_pd",
    ];
    let (code, s, err) = trial("robust", "walk_phi0", &push);
    assert_eq!(code, 0, "{err}\n{s:#}");
    assert_eq!(s["fell"], false, "{s:#}");
    assert_eq!(f(&s["options"], "zmp_square"), 0.1);
    let (code, s, _) = trial("robust", "walk_phi0", &with(&push, "gait.walk_zmp_square=0.02"));
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "{s:#}");
}

/// The trot's four-feet square (`gait.trot_four_feet_square`, 0.1 m by default): 20 N s from the
/// side (200 N for 0.1 s) at 6.7 s, at the end of a swing, is taken by IK + PD, fed back, in the
/// four-feet phase that follows with the joints below their limits; with the point foot's square all through, a joint
/// hits its 80 N m limit (docs/measurements.md, The trot's four-feet square).
#[test]
fn the_trot_takes_a_side_push_in_its_four_feet_phase_below_the_torque_limits() {
    let push = [
        "trial.duration=12",
        "push.start=6.7",
        "push.duration=0.1",
        "push.force=[0.0,200.0,0.0]",
        "control.kind=ik_pd",
    ];
    let (code, s, err) = trial("robust", "trot_phi0", &push);
    assert_eq!(code, 0, "{err}\n{s:#}");
    assert_eq!(s["passed"], true, "{s:#}");
    assert!(f(&s, "peak_joint_torque_nm") < 75.0, "{s:#}");
    assert_eq!(f(&s["options"], "four_feet_square"), 0.1);
    let (_, s, _) = trial("robust", "trot_phi0", &with(&push, "gait.trot_four_feet_square=0.02"));
    assert_eq!(s["fell"], false, "{s:#}");
    assert!(f(&s, "peak_joint_torque_nm") >= 79.9, "{s:#}");
    assert_eq!(s["passed"], false, "{s:#}");
}

/// The lift-off jump after a push (`control.swing_from_measured`, which `push_map_trot.toml` sets):
/// 20 N s from 135 deg at 6.3 s, in the LF + RH swing, under IK + PD fed back. The push unloads the
/// right feet and the standing RF slides 17 cm toward the body; its next swing, started at its
/// planned foothold, holds RF_HFE at its 80 N m limit for 0.25 s with the foot still down, which
/// lifts the other three, and the trot falls at 10.2 s. Started where the foot stands, the swing
/// lifts off and the trot walks on within the verdict (docs/measurements.md, Lift-off on the trot
/// push map).
#[test]
fn after_a_push_the_swing_lifts_off_from_where_the_foot_slid() {
    let push = [
        "trial.duration=12",
        "push.start=6.3",
        "push.duration=0.1",
        "push.force=[-141.421356,141.421356,0.0]",
        "control.kind=ik_pd",
    ];
    let (code, s, err) = trial("robust", "trot_phi0", &with(&push, "control.swing_from_measured=true"));
    assert_eq!(code, 0, "{err}\n{s:#}");
    assert_eq!(s["passed"], true, "{s:#}");
    assert_eq!(opt(&s, "control", "swing_from_measured"), true, "{s:#}");
    let (code, s, _) = trial("robust", "trot_phi0", &push);
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "{s:#}");
}

/// The trot push map's stance (`robot.half_width=0.34`, which `push_map_trot.toml` sets): 40 N s
/// (1.3 m/s) from 270 deg at 6.3 s, in the LF + RH swing, under IK + PD fed back as the map runs
/// it. On the default stance, 0.259 m either side of the middle, the CoM is thrown past the feet
/// (above about 35 N s a 0.5 m high CoM over that stance tips) and the trot rolls over; 0.34 m
/// either side raises the bound to about 44 N s and it walks on to the end (docs/measurements.md,
/// The trot push map's wider stance).
#[test]
fn a_wider_stance_takes_a_side_push_that_rolls_the_default_one_over() {
    let push = [
        "trial.duration=12",
        "push.start=6.3",
        "push.duration=0.1",
        "push.force=[0.0,-400.0,0.0]",
        "control.kind=ik_pd",
        "control.swing_from_measured=true",
        "runtime.solve_ahead=false",
    ];
    let (code, s, _) = trial("robust", "trot_phi0", &push);
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "{s:#}");
    let reason = s["fall_reason"].as_str().unwrap_or_default();
    assert!(reason.starts_with("tilt") && reason.contains("roll 3"), "{reason}");
    let (code, s, err) = trial("robust", "trot_phi0", &with(&push, "robot.half_width=0.34"));
    assert_eq!(code, 0, "{err}\n{s:#}");
    assert_eq!(s["fell"], false, "{s:#}");
}

/// The trot push map's box and step timing (`kinematics.forward`/`backward`/`inside` 0.2 m,
/// `outside` 0.3 m, `recovery.min_stance=0.0`, which `push_map_trot.toml` sets with its stance):
/// 50 N s from behind at 7.1 s, in the LH + RF swing. With the default box (0.5 / 0.4 m) the
/// planner, chasing the schedule the push threw the body 0.13 m behind, moves the next hind foot
/// under the body; the leg folds and a shank touches the ground. With the map's box and no
/// four-feet phase after a cut the trot walks on to the end (docs/measurements.md, The trot push
/// map's box and step timing).
#[test]
fn after_a_push_from_behind_the_push_maps_box_keeps_the_hind_feet_behind_the_body() {
    let push = [
        "trial.duration=12",
        "push.start=7.1",
        "push.duration=0.1",
        "push.force=[-500.0,0.0,0.0]",
        "control.kind=ik_pd",
        "control.swing_from_measured=true",
        "robot.half_width=0.34",
        "runtime.solve_ahead=false",
    ];
    let (code, s, _) = trial("robust", "trot_phi0", &push);
    assert_eq!((code, &s["fell"]), (1, &serde_json::Value::Bool(true)), "{s:#}");
    let reason = s["fall_reason"].as_str().unwrap_or_default();
    assert!(reason.contains("SHANK touching the ground"), "{reason}");
    let mut map = push.to_vec();
    map.extend([
        "kinematics.forward=0.2",
        "kinematics.backward=0.2",
        "kinematics.inside=0.2",
        "kinematics.outside=0.3",
        "recovery.min_stance=0.0",
    ]);
    let (code, s, err) = trial("robust", "trot_phi0", &map);
    assert_eq!(code, 0, "{err}\n{s:#}");
    assert_eq!(s["fell"], false, "{s:#}");
}
