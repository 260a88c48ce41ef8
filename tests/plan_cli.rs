//! `quadgait plan` through the real binary: every gait scenario with the seed's Table 1 figures, the
//! disturbance pair of seed section 8.4, a planner failure and bad input.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

use quadgait_scenario::{GaitKind, Scenario};
use quadgait_viz::Image;
use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The seed's stance (Table 1): `quadgait plan` needs no robot, so these run as the seed did.
const SEED: [&str; 6] =
    ["--set", "robot.com_height=0.56", "--set", "robot.length=0.9303", "--set", "robot.half_width=0.259394"];
const SCENARIOS: [&str; 8] = [
    "trot_phi0",
    "trot_phi90",
    "trot_phi45",
    "walk_phi0",
    "walk_phi90",
    "walk_phi45",
    "trot_phi0_disturb_04",
    "trot_phi0_disturb_05",
];
/// The steering schedules (`[[command]]`), planned by `steered_plans_turn_start_and_stop`.
const STEERED: [&str; 7] =
    ["turn_in_place", "circle", "lateral", "backward", "walk_turn", "start_stop", "figure_eight"];
/// The fast and the robust scenarios, planned by `fast_and_robust_scenarios_plan_inside_their_squares`.
const FAST_AND_ROBUST: [&str; 13] = [
    "trot_fast",
    "trot_fast_lateral",
    "trot_fast_turn",
    "walk_fast",
    "trot_step_up",
    "trot_slope_up",
    "trot_slope_down",
    "trot_blocks",
    "walk_blocks",
    "trot_payload",
    "trot_weak",
    "trot_noisy",
    "trot_friction_low",
];
const COLUMNS: usize = 28;

mod common;
use common::Tmp;

fn tmp(name: &str) -> Tmp {
    common::tmp("plan", name)
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_quadgait"))
        .current_dir(ROOT)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start quadgait")
}

fn scenario_path(name: &str) -> String {
    format!("scenarios/{name}.toml")
}

fn plan_args<'a>(scenario: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["plan", scenario];
    a.extend(SEED);
    a.extend(extra);
    a.extend(["--out", out]);
    a
}

fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("summary field {key} missing or not a number: {v}"))
}

/// Rows of a CSV after its header, each split on commas.
fn csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(str::to_string).collect()).collect())
}

fn f(s: &str) -> f64 {
    let v: f64 = s.parse().unwrap_or_else(|e| panic!("{s:?}: {e}"));
    assert!(v.is_finite(), "{s} not finite");
    v
}

fn expected_header() -> Vec<String> {
    let mut h: Vec<String> = "t,com_x,com_y,com_z,com_vx,com_vy,com_vz,zmp_x,zmp_y,center_x,center_y"
        .split(',')
        .map(str::to_string)
        .collect();
    for leg in ["LF", "LH", "RF", "RH"] {
        h.extend(["x", "y", "z"].map(|a| format!("{leg}_{a}")));
    }
    h.extend(["LF", "LH", "RF", "RH"].map(|l| format!("{l}_contact")));
    h.push("changed".into());
    h
}

/// A written plot: 1000 x 800 px and not one flat colour.
fn check_png(p: &Path) {
    let img = Image::read_png(p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((img.width, img.height), (1000, 800), "{}", p.display());
    let v = img.luma_variance();
    assert!(v > 100.0, "{}: luminance variance {v}: blank?", p.display());
}

/// Checks one scenario's outputs against figures computed here from the scenario and the seed.
fn check_run(name: &str, out: &Path, o: &Output) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{name}: {err}");
    assert!(err.trim().is_empty(), "{name}: stderr {err}");
    let mut set: Vec<String> = Vec::new();
    for pair in SEED.chunks(2) {
        set.push(pair[1].to_string());
    }
    let sc = Scenario::load(&Path::new(ROOT).join(scenario_path(name)), &set).expect("scenario");
    let dt = sc.mpc.timestep;
    let n_ticks = (sc.trial.duration / dt).round() as usize;
    // the walk's own square for a plan that only walks (gait.walk_zmp_square), else the foot's;
    // a trot's four-feet phases hold a larger one (gait.trot_four_feet_square): the bound is then
    // that one's where the row stands on four feet
    let half = sc.zmp_square() / 2.0;
    let half_four = sc.hold_square().map_or(half, |h| h / 2.0);

    let s = read_json(&out.join("summary.json"));
    for key in [
        "com_start",
        "com_end",
        "distance_m",
        "heading_deg",
        "max_zmp_violation_m",
        "changed_count",
        "mpc_solve_us",
        "qp_failures",
        "ticks",
        "wall_s",
    ] {
        assert!(!s[key].is_null(), "{name}: summary has no {key}: {s}");
    }
    for key in ["median", "p99", "max"] {
        let v = s["mpc_solve_us"][key].as_f64().expect("solve time");
        assert!(v > 0.0 && v.is_finite(), "{name}: mpc_solve_us.{key} = {v}");
    }
    let (med, p99, max) =
        (num(&s["mpc_solve_us"], "median"), num(&s["mpc_solve_us"], "p99"), num(&s["mpc_solve_us"], "max"));
    assert!(med <= p99 && p99 <= max, "{name}: solve times {med} {p99} {max} not ordered");
    assert_eq!(num(&s, "qp_failures"), 0.0, "{name}");
    assert!(s["error"].is_null(), "{name}: {}", s["error"]);
    assert_eq!(num(&s, "ticks") as usize, n_ticks, "{name}");
    let viol = num(&s, "max_zmp_violation_m");
    assert!(viol < 1e-5, "{name}: ZMP {viol} m outside its square");

    // plan.csv: one row per tick, every ZMP inside its square (recomputed here), CoM at h_c
    let (header, rows) = csv(&out.join("plan.csv"));
    assert_eq!(header, expected_header(), "{name}: plan.csv header");
    assert_eq!(rows.len(), n_ticks, "{name}: plan.csv rows");
    let mut changed_rows = 0;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), COLUMNS, "{name}: row {k} has {} fields", r.len());
        let v: Vec<f64> = r.iter().map(|x| f(x)).collect();
        assert!((v[0] - k as f64 * dt).abs() < 1e-6, "{name}: row {k} at t = {}", v[0]);
        assert!((v[3] - sc.robot.com_height).abs() < 1e-9, "{name}: CoM z {}", v[3]);
        // printed to 1e-6 m: allow that rounding on top of the 1e-5 tolerance
        let h = if (23..27).all(|c| v[c] == 1.0) { half_four } else { half };
        let out_x = (v[7] - v[9]).abs() - h;
        let out_y = (v[8] - v[10]).abs() - h;
        assert!(out_x < 1.2e-5 && out_y < 1.2e-5, "{name}: t = {}: ZMP ({}, {}) outside {}", v[0], v[7], v[8], v[9]);
        for leg in 0..4 {
            let contact = v[23 + leg];
            assert!(contact == 0.0 || contact == 1.0, "{name}: contact flag {contact}");
            let z = v[11 + 3 * leg + 2];
            if contact == 1.0 {
                assert_eq!(z, 0.0, "{name}: t = {}: foot {leg} in contact at z = {z}", v[0]);
            } else {
                assert!((0.0..=sc.gait.swing_height + 1e-9).contains(&z), "{name}: swing z {z}");
            }
        }
        changed_rows += v[27] as usize;
    }
    let changed = num(&s, "changed_count") as usize;
    assert_eq!(changed_rows, changed, "{name}: changed rows vs changed_count");
    let first: Vec<f64> = rows[0][1..4].iter().map(|x| f(x)).collect();
    let start: Vec<f64> = s["com_start"].as_array().expect("com_start").iter().filter_map(Value::as_f64).collect();
    assert_eq!(start.len(), 3);
    for i in 0..3 {
        assert!((first[i] - start[i]).abs() < 1e-6, "{name}: com_start {start:?} vs first row {first:?}");
    }
    // the seed's frame: hind feet at x = 0, CoM between the feet at (disp_C / 2, 0)
    assert!((start[0] - sc.robot.length / 2.0).abs() < 1e-9 && start[1].abs() < 1e-12, "{name}: {start:?}");

    // footsteps.csv: the initial stance, then every step started before the end
    let (fh, steps) = csv(&out.join("footsteps.csv"));
    assert_eq!(fh, ["step", "leg", "x", "y", "replaced"], "{name}");
    let (moving, step_time) = match sc.gait.kind {
        GaitKind::Walk => (1, 0.5),
        _ => (2, 0.8),
    };
    let n_steps = ((sc.trial.duration - sc.gait.initial_stance) / step_time).ceil() as usize;
    assert_eq!(steps.len(), 4 + moving * n_steps, "{name}: footholds");
    assert_eq!(num(&s, "footholds") as usize, steps.len(), "{name}");
    let (l, w) = (sc.robot.length, sc.robot.half_width);
    let initial = [("LF", l, w), ("LH", 0.0, w), ("RF", l, -w), ("RH", 0.0, -w)];
    for (row, (leg, x, y)) in steps.iter().zip(initial) {
        assert_eq!((row[0].as_str(), row[1].as_str()), ("-1", leg), "{name}");
        assert!((f(&row[2]) - x).abs() < 1e-6 && (f(&row[3]) - y).abs() < 1e-6, "{name}: {row:?}");
    }
    let replaced = steps.iter().filter(|r| r[4] == "1").count();
    assert_eq!(replaced > 0, changed > 0, "{name}: {replaced} re-placed footholds, changed_count {changed}");

    let d = num(&s, "distance_m");
    let heading = num(&s, "heading_deg");
    let ce: Vec<f64> = s["com_end"].as_array().expect("com_end").iter().filter_map(Value::as_f64).collect();
    assert!(((ce[0] - start[0]).hypot(ce[1] - start[1]) - d).abs() < 1e-9, "{name}: distance_m");
    if sc.disturbance.duration == 0.0 {
        assert_eq!(changed, 0, "{name}: nothing to re-place without a disturbance");
        let err = (heading - sc.gait.heading_deg + 540.0).rem_euclid(360.0) - 180.0;
        assert!(err.abs() < 3.0, "{name}: CoM went along {heading} deg");
        assert!(d > 0.5, "{name}: CoM moved {d} m");
        // every later step of a foot moves it by step_length along phi; the first step moves
        // one foot (walk) or one diagonal (trot) by half of it
        let (c, sn) = (sc.gait.heading_rad().cos(), sc.gait.heading_rad().sin());
        let mut last: Vec<(f64, f64)> = initial.iter().map(|&(_, x, y)| (x, y)).collect();
        for r in &steps[4..] {
            let leg = ["LF", "LH", "RF", "RH"].iter().position(|n| *n == r[1]).expect("leg name");
            let (x, y) = (f(&r[2]), f(&r[3]));
            let a = if r[0] == "0" { 0.5 * sc.gait.step_length } else { sc.gait.step_length };
            let (dx, dy) = (x - last[leg].0, y - last[leg].1);
            assert!((dx - a * c).abs() < 2e-6 && (dy - a * sn).abs() < 2e-6, "{name}: step {r:?} moved ({dx}, {dy})");
            last[leg] = (x, y);
        }
    }
    check_png(&out.join("plan_xy.png"));
    check_png(&out.join("plan_time.png"));
}

#[test]
fn every_gait_scenario_plans_with_the_zmp_inside_its_square() {
    let dir = tmp("all");
    let outs: Vec<PathBuf> = SCENARIOS.iter().map(|n| dir.0.join(n)).collect();
    let paths: Vec<String> = SCENARIOS.iter().map(|n| scenario_path(n)).collect();
    let out_strs: Vec<String> = outs.iter().map(|p| p.display().to_string()).collect();
    // all at once: each is one process
    let children: Vec<Child> = (0..SCENARIOS.len()).map(|i| spawn(&plan_args(&paths[i], &out_strs[i], &[]))).collect();
    let outputs: Vec<Output> = children.into_iter().map(|c| c.wait_with_output().expect("wait")).collect();
    for ((name, out), o) in SCENARIOS.iter().zip(&outs).zip(&outputs) {
        check_run(name, out, o);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("MPC solve median"), "{name}: human summary missing: {stdout}");
    }
    // seed section 8.4: 0.4 m/s^2 needs no replacement, 0.5 m/s^2 does
    let changed = |name: &str| {
        let i = SCENARIOS.iter().position(|n| *n == name).expect("listed");
        num(&read_json(&outs[i].join("summary.json")), "changed_count")
    };
    assert_eq!(changed("trot_phi0_disturb_04"), 0.0);
    assert!(changed("trot_phi0_disturb_05") > 0.0);
}

#[test]
fn every_shipped_gait_scenario_is_in_the_list() {
    for e in std::fs::read_dir(Path::new(ROOT).join("scenarios")).expect("scenarios/") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            let sc = Scenario::load(&p, &[]).expect("shipped scenario loads");
            let stem = p.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
            if sc.gait.kind != GaitKind::Stand {
                let listed = SCENARIOS.contains(&stem.as_str())
                    || STEERED.contains(&stem.as_str())
                    || FAST_AND_ROBUST.contains(&stem.as_str());
                assert!(listed, "{stem} is a gait scenario the plan tests do not run");
            }
        }
    }
}

#[test]
fn a_failing_mpc_stops_the_run_writes_the_summary_and_exits_1() {
    let dir = tmp("fail");
    let out = dir.0.join("out");
    let o = spawn(&plan_args(
        "scenarios/trot_phi0_disturb_05.toml",
        &out.display().to_string(),
        // without the DCM projection this push leaves the CoM uncapturable: the QP is infeasible
        &["--set", "disturbance.accel=[0,20]", "--set", "mpc.project_dcm=false"],
    ))
    .wait_with_output()
    .expect("wait");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains("IS-MPC"), "{err}");
    let s = read_json(&out.join("summary.json"));
    assert_eq!(num(&s, "qp_failures"), 1.0);
    assert!(s["error"].as_str().is_some_and(|e| e.contains("not solved")), "{}", s["error"]);
    // it stopped during the disturbance (3.8 s to 3.94 s), well before the end
    let ticks = num(&s, "ticks");
    assert!((380.0..2000.0).contains(&ticks), "ticks {ticks}");
    let (_, rows) = csv(&out.join("plan.csv"));
    assert_eq!(rows.len(), ticks as usize);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = tmp("bad");
    let out = dir.0.join("o").display().to_string();
    let file_not_dir = dir.0.join("file");
    std::fs::write(&file_not_dir, "x").expect("write");
    let under_file = file_not_dir.join("out").display().to_string();
    let cases: Vec<Vec<&str>> = vec![
        vec!["plan", "scenarios/no_such.toml", "--out", &out],
        vec!["plan", "scenarios/trot_phi0.toml", "--set", "mpc.timestep=-1", "--out", &out],
        vec!["plan", "scenarios/trot_phi0.toml", "--set", "gait.no_such_key=1", "--out", &out],
        vec!["plan", "scenarios/trot_phi0.toml", "--set", "robot.length", "--out", &out],
        vec!["plan", "scenarios/trot_phi0.toml", "--set", "trial.duration=nan", "--out", &out],
        vec!["plan", "scenarios/trot_phi0.toml", "--set", "trial.duration=0.001", "--out", &out],
        vec!["plan", "scenarios/trot_phi0.toml", "--bogus"],
        vec!["plan"],
        vec!["plan", "scenarios/trot_phi0.toml", "--set", "trial.duration=0.5", "--out", &under_file],
    ];
    let children: Vec<Child> = cases.iter().map(|a| spawn(a)).collect();
    for (args, c) in cases.iter().zip(children) {
        let o = c.wait_with_output().expect("wait");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line expected: {err}");
        assert!(err.starts_with("quadgait: "), "{args:?}: {err}");
    }
    assert!(!Path::new(&out).join("summary.json").exists(), "bad input wrote outputs");
}

#[test]
fn println_panicked_when_stdout_was_closed_early() {
    // `quadgait plan ... | head -0`: the reader is gone before the summary is printed
    let dir = tmp("pipe");
    let out = dir.0.join("out").display().to_string();
    let mut child = spawn(&["plan", "scenarios/walk_phi0.toml", "--set", "trial.duration=1", "--out", &out]);
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(Path::new(&out).join("summary.json").exists());
}

/// The steering schedules plan on the LIP: the ZMP stays in its (turned, shrunk) square, the plan's
/// yaw is the realized yaw rates integrated by hand, every segment's mean velocities meet its
/// command, and the xy plot is drawn.
#[test]
fn steered_plans_turn_start_and_stop() {
    let dir = tmp("steered");
    let outs: Vec<PathBuf> = STEERED.iter().map(|n| dir.0.join(n)).collect();
    let children: Vec<Child> = STEERED
        .iter()
        .zip(&outs)
        .map(|(n, o)| spawn(&plan_args(&scenario_path(n), &o.display().to_string(), &[])))
        .collect();
    for ((name, out), c) in STEERED.iter().zip(&outs).zip(children) {
        let o = c.wait_with_output().expect("wait");
        assert_eq!(o.status.code(), Some(0), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let s = read_json(&out.join("summary.json"));
        assert!(num(&s, "max_zmp_violation_m") < 1e-9, "{name}: {s}");
        let segs = s["segments"].as_array().unwrap_or_else(|| panic!("{name}: no segments: {s}"));
        let mut yaw = 0.0;
        let mut moving = false;
        for (i, g) in segs.iter().enumerate() {
            assert_eq!(g["ok"], serde_json::Value::Bool(true), "{name} segment {i}: {s}");
            if g["gait"] != "stand" {
                let from = if moving { num(g, "at") } else { num(g, "at") + 0.5 };
                moving = true;
                yaw += num(g, "realized_yaw_rate_deg") * (num(g, "until") - from);
            }
        }
        assert!(
            (num(&s, "plan_yaw_deg") - yaw).abs() < 1e-6,
            "{name}: plan yaw {} against {yaw}",
            num(&s, "plan_yaw_deg")
        );
        assert!(out.join("plan_xy.png").exists(), "{name}");
    }
}

/// The fast and robust scenarios plan on the LIP with the ZMP inside its squares and move the CoM
/// (the commanded ones by the speed rule, its periods on the MPC's grid: no segment off).
#[test]
fn fast_and_robust_scenarios_plan_inside_their_squares() {
    let dir = tmp("fast_robust");
    let outs: Vec<PathBuf> = FAST_AND_ROBUST.iter().map(|n| dir.0.join(n)).collect();
    let children: Vec<Child> = FAST_AND_ROBUST
        .iter()
        .zip(&outs)
        .map(|(n, o)| spawn(&plan_args(&scenario_path(n), &o.display().to_string(), &[])))
        .collect();
    for ((name, out), c) in FAST_AND_ROBUST.iter().zip(&outs).zip(children) {
        let o = c.wait_with_output().expect("wait");
        assert_eq!(o.status.code(), Some(0), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let s = read_json(&out.join("summary.json"));
        // The regression of the speed rule's off-grid periods (0.259 s, 0.333 s): the ZMP left its
        // square by up to 1.5 mm between two MPC samples.
        assert!(num(&s, "max_zmp_violation_m") < 1e-9, "{name}: {s}");
        assert!(num(&s, "distance_m") > 0.5, "{name}: {s}");
        if let Some(segs) = s["segments"].as_array() {
            for (i, g) in segs.iter().enumerate() {
                assert_eq!(g["ok"], serde_json::Value::Bool(true), "{name} segment {i}: {s}");
            }
        }
    }
}
