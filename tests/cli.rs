//! The real binary: standing trial, a hard shove, bad input (exit 2), and a copy of the binary
//! run away from its source tree.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quadgait"))
}

fn stand_toml() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stand.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadgait-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run quadgait")
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("json")
}

#[test]
fn twenty_second_standing_trial_does_not_fall() {
    let out = tmp("stand");
    let o = run(&["trial", stand_toml().to_str().expect("utf8"), "--out", out.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["fell"], false);
    assert!(s["fall_time_s"].is_null());
    assert!((s["duration_s"].as_f64().expect("dur") - 20.0).abs() < 1e-6);
    let c0 = s["com_start"][2].as_f64().expect("c0");
    let c1 = s["com_end"][2].as_f64().expect("c1");
    assert!((c0 - 0.50).abs() < 1e-4 && (c1 - 0.50).abs() < 5e-3, "{c0} {c1}");
    assert!(s["max_tilt_deg"].as_f64().expect("tilt") < 1.0);
    assert!(s["max_foot_slip_m"].as_f64().expect("slip") < 2e-3);
    let tau = s["peak_joint_torque_nm"].as_f64().expect("tau");
    assert!(tau > 1.0 && tau <= 80.0, "{tau}");
    let joint = s["peak_joint_torque_joint"].as_str().expect("joint name");
    let (leg, kind) = joint.split_once('_').expect("LEG_JOINT");
    assert!(["LF", "LH", "RF", "RH"].contains(&leg) && ["HAA", "HFE", "KFE"].contains(&kind), "{joint}");
    for key in ["wall_s", "physics_wall_s", "physics_cpu_s", "realtime_factor", "min_base_height_m"] {
        assert!(s[key].as_f64().expect(key) > 0.0, "{key}");
    }
    // DART's step in CPU (estimated from every 7th of 20000 steps) within its wall time, up to the
    // estimate's spread.
    let (cpu, wall) = (s["physics_cpu_s"].as_f64().expect("cpu"), s["physics_wall_s"].as_f64().expect("wall"));
    assert!(cpu <= 1.1 * wall, "physics_cpu_s {cpu} against physics_wall_s {wall}");
    // One row per 10 ms from t = 0 plus the final state: 2000 + 1.
    let csv = std::fs::read_to_string(out.join("trial.csv")).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 2001);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), 26 + 12);
    assert_eq!(header[22..26], ["LF_contact", "LH_contact", "RF_contact", "RH_contact"]);
    assert!(lines[2].starts_with("0.010,"));
    let row2: Vec<&str> = lines[2].split(',').collect();
    assert_eq!(row2[22..26], ["1", "1", "1", "1"], "{}", lines[2]);
    // The per-row torque peaks hold the summary's peak, on the summary's joint; the final row has none.
    let col = header.iter().position(|h| *h == format!("tau_{joint}")).expect("torque column");
    let peak_csv = lines[1..lines.len() - 1]
        .iter()
        .map(|l| l.split(',').nth(col).expect("cell").parse::<f64>().expect("torque").abs())
        .fold(0.0, f64::max);
    assert!((peak_csv - tau).abs() < 1e-3, "csv {peak_csv} vs summary {tau}");
    assert!(lines[lines.len() - 1].ends_with(&",".repeat(12)), "{}", lines[lines.len() - 1]);
}

#[test]
fn hard_shove_is_a_fall_with_exit_1() {
    let out = tmp("shove");
    let o = run(&[
        "trial",
        stand_toml().to_str().expect("utf8"),
        "--set",
        "push.start=2",
        "--set",
        "push.duration=0.25",
        "--set",
        "push.force=[0, 900, 0]",
        "--out",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["fell"], true);
    let t = s["fall_time_s"].as_f64().expect("time");
    assert!(t > 2.0 && t < 3.0, "{t}");
    assert!(s["fall_reason"].as_str().expect("reason").len() > 5);
    assert!(s["duration_s"].as_f64().expect("dur") < 3.0);
}

fn expect_exit_2(args: &[&str], needles: &[&str]) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
    }
    assert!(!err.contains("panicked"));
}

#[test]
fn bad_input_exits_2_naming_file_and_key() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).expect("dir");
    let malformed = dir.join("malformed.toml");
    std::fs::write(&malformed, "[trial\nduration = 1\n").expect("write");
    let m = malformed.to_str().expect("utf8");
    expect_exit_2(&["trial", m], &["malformed.toml"]);
    let unknown = dir.join("unknown.toml");
    std::fs::write(&unknown, "[trial]\nspeed = 1\n").expect("write");
    expect_exit_2(&["trial", unknown.to_str().expect("utf8")], &["unknown.toml", "speed"]);
    expect_exit_2(&["trial", "/nonexistent/dir/none.toml"], &["/nonexistent/dir/none.toml"]);
    let st = stand_toml();
    let st = st.to_str().expect("utf8");
    expect_exit_2(&["trial", st, "--set", "robot.com_height=-0.5"], &["stand.toml", "robot.com_height"]);
    expect_exit_2(
        &["trial", st, "--set", "robot.com_height=0.56", "--set", "robot.length=0.93"],
        &["stand.toml", "IK misses the stance by", "mm", "robot.com_height 0.56"],
    );
    expect_exit_2(
        &["trial", st, "--set", "gait.kind=trot", "--set", "gait.swing_time=0.9"],
        &["stand.toml", "gait.swing_time"],
    );
    expect_exit_2(&["trial", st, "--set", "trial.physics_timestep=0.003"], &["stand.toml", "trial.physics_timestep"]);
    let no_urdf = dir.join("nourdf.toml");
    std::fs::write(&no_urdf, "[robot]\nurdf = \"missing.urdf\"\n").expect("write");
    expect_exit_2(&["trial", no_urdf.to_str().expect("utf8")], &["nourdf.toml", "robot.urdf", "missing.urdf"]);
    // The new keys are validated like the old ones.
    expect_exit_2(&["trial", st, "--set", "control.feedback_gain=1.5"], &["stand.toml", "control.feedback_gain"]);
    expect_exit_2(&["trial", st, "--set", "control.ik_iterations=0"], &["stand.toml", "control.ik_iterations"]);
    expect_exit_2(&["trial", st, "--set", "verdict.max_foot_slip=nan"], &["stand.toml", "verdict.max_foot_slip"]);
    expect_exit_2(&["trial", st, "--set", "runtime.threads=2"], &["stand.toml", "threads"]);
    // The robustness sections: an unknown terrain, negative masses and scales, a noise that is not a
    // number, a slope the stance cannot stand on; none writes an output folder.
    let out = dir.join("never");
    let o = out.to_str().expect("utf8");
    let terrain = dir.join("stairs.toml");
    std::fs::write(&terrain, "[terrain]\nkind = \"stairs\"\n").expect("write");
    expect_exit_2(&["trial", terrain.to_str().expect("utf8"), "--out", o], &["stairs.toml", "stairs"]);
    for (set, key) in [
        ("plant.payload_mass=-1", "plant.payload_mass"),
        ("plant.mass_scale=0", "plant.mass_scale"),
        ("plant.torque_scale=-0.5", "plant.torque_scale"),
        ("plant.joint_damping=-1", "plant.joint_damping"),
        ("sensing.base_velocity_noise=nan", "sensing.base_velocity_noise"),
        ("sensing.joint_angle_noise=inf", "sensing.joint_angle_noise"),
        ("terrain.block_height=-0.01", "terrain.block_height"),
        ("gait.min_step_time=0", "gait.min_step_time"),
        ("gait.max_acceleration=0", "gait.max_acceleration"),
        ("terrain.base_follow=2", "terrain.base_follow"),
        ("terrain.foothold_shift=-0.01", "terrain.foothold_shift"),
        ("terrain.edge_margin=nan", "terrain.edge_margin"),
        ("wbc.steps_per_solve=0", "wbc.steps_per_solve"),
        ("wbc.min_knee_bend=-0.1", "wbc.min_knee_bend"),
        ("wbc.min_knee_bend=2", "wbc.min_knee_bend"),
        ("wbc.knee_horizon=0", "wbc.knee_horizon"),
        ("recovery.dcm_error=0", "recovery.dcm_error"),
        ("recovery.landing_time=-0.1", "recovery.landing_time"),
        ("recovery.min_swing=nan", "recovery.min_swing"),
        ("recovery.min_stance=inf", "recovery.min_stance"),
    ] {
        expect_exit_2(&["trial", st, "--set", set, "--out", o], &["stand.toml", key]);
    }
    expect_exit_2(
        &["trial", st, "--set", "terrain.kind=slope", "--set", "terrain.slope_deg=25", "--out", o],
        &["stand.toml", "terrain.slope_deg", "cannot stand"],
    );
    expect_exit_2(
        &["trial", st, "--set", "terrain.kind=slope", "--set", "terrain.slope_deg=15", "--set", "trial.friction=0.2"],
        &["stand.toml", "terrain.slope_deg", "friction"],
    );
    assert!(!out.exists(), "a refused trial wrote {out:?}");
    let bad_urdf = dir.join("bad.urdf");
    std::fs::write(&bad_urdf, "<robot name='x'><link name='a'>").expect("write");
    let bad_urdf_toml = dir.join("badurdf.toml");
    std::fs::write(&bad_urdf_toml, "[robot]\nurdf = \"bad.urdf\"\n").expect("write");
    expect_exit_2(&["trial", bad_urdf_toml.to_str().expect("utf8")], &["bad.urdf"]);
}

/// A binary copied out of the build (as `cargo install` leaves it) still has its robot: the
/// default URDF is built in, not read from the source tree. Run from an empty folder with a
/// scenario of its own, it stands its 0.5 s and says where the model came from.
#[test]
fn a_copied_binary_runs_without_its_source_tree() {
    let dir = tmp("copied");
    std::fs::create_dir_all(&dir).expect("dir");
    let exe = dir.join("quadgait");
    std::fs::copy(env!("CARGO_BIN_EXE_quadgait"), &exe).expect("copy the binary");
    std::fs::write(dir.join("s.toml"), "[trial]\nduration = 0.5\n").expect("write");
    // Another test thread's fork can briefly hold the fresh copy open for writing (ETXTBSY): the
    // flaky-test regression of a loaded CI run; exec again after a pause.
    let run = || {
        Command::new(&exe)
            .current_dir(&dir)
            .args(["trial", "s.toml", "--out", "out"])
            .env_remove("CARGO_MANIFEST_DIR")
            .output()
    };
    let mut o = run();
    for _ in 0..50 {
        match &o {
            Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy => {
                std::thread::sleep(std::time::Duration::from_millis(100));
                o = run();
            }
            _ => break,
        }
    }
    let o = o.expect("run the copy");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&dir.join("out"));
    assert_eq!(s["fell"], false);
    assert!((s["duration_s"].as_f64().expect("dur") - 0.5).abs() < 1e-9);
    assert!(dir.join("out/replay.html").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The controller's per-tick log is a flag, not an environment variable: one row per MPC tick.
#[test]
fn tick_log_flag_writes_one_row_per_tick() {
    let dir = tmp("ticklog");
    let trot = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/trot_phi0.toml");
    let log = dir.join("ticks.csv");
    let o = run(&[
        "trial",
        trot.to_str().expect("utf8"),
        "--set",
        "trial.duration=0.5",
        "--out",
        dir.join("out").to_str().expect("utf8"),
        "--tick-log",
        log.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&log).expect("tick log");
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("t,cx,cy,cz,"), "{}", lines[0]);
    assert_eq!(lines.len(), 1 + 50, "header and 50 ticks");
    let _ = std::fs::remove_dir_all(&dir);
}
