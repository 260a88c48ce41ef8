//! `quadgait sweep`: the sweep file schema, the shipped sweeps, and the real
//! binary on short standing trials (2 s, so the tests do not depend on the
//! walking controller).

mod common;
use common::csv_split;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use quadgait::sweep::{csv_field, plot_value, read_summary, sweep_plot, trial_dir_name, Sweep, TrialResult};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quadgait"))
}

/// A fresh temp folder; removed by [`Tmp::done`] after a passing test, kept after a failing one.
struct Tmp(PathBuf);

impl Tmp {
    fn new(name: &str) -> Tmp {
        let d = std::env::temp_dir().join(format!("quadgait-sweep-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("tmp dir");
        Tmp(d)
    }
    fn done(self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A sweep file in `dir` whose `base` points at the project's stand.toml.
fn write_sweep(dir: &Path, name: &str, body: &str) -> PathBuf {
    let stand = root().join("scenarios/stand.toml");
    let text = format!("base = {:?}\n{body}", stand.display().to_string());
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).expect("write sweep");
    p
}

fn sweep(file: &Path, out: &Path) -> Output {
    bin()
        .args(["sweep", file.to_str().expect("utf8"), "--jobs", "2", "--out", out.to_str().expect("utf8")])
        .output()
        .expect("run quadgait sweep")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// results.csv as (header, rows of name → cell).
fn read_csv(dir: &Path) -> (Vec<String>, Vec<std::collections::HashMap<String, String>>) {
    let text = std::fs::read_to_string(dir.join("results.csv")).expect("results.csv");
    let mut lines = text.lines();
    let head = csv_split(lines.next().expect("header"));
    let rows = lines
        .map(|l| {
            let cells = csv_split(l);
            assert_eq!(cells.len(), head.len(), "row {l}");
            head.iter().cloned().zip(cells).collect()
        })
        .collect();
    (head, rows)
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("json")
}

/// PNG signature, then width and height from the IHDR chunk (bytes 16..24, big-endian).
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).expect("png");
    assert!(b.len() > 24 && b[..8] == [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a], "{} is no PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

fn num(cell: &str) -> f64 {
    cell.parse().unwrap_or_else(|_| panic!("`{cell}` is not a number"))
}

#[test]
fn every_shipped_sweep_parses_and_validates() {
    let dir = root().join("scenarios/sweeps");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("scenarios/sweeps") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        n += 1;
        let s = Sweep::load(&path).unwrap_or_else(|e| panic!("{e}"));
        // Independent count: the product of the grid's list lengths (or the number of cases), read with toml.
        let table: toml::Table = toml::from_str(&std::fs::read_to_string(&path).expect("read")).expect("toml");
        let len = |v: &toml::Value| v.as_array().expect("list").len();
        let want = if let Some(g) = table.get("grid").and_then(|g| g.as_table()) {
            g.values().map(len).product::<usize>()
        } else if let Some(p) = table.get("push_map").and_then(|p| p.as_table()) {
            ["directions_deg", "onsets", "impulses"].iter().map(|k| len(&p[*k])).product()
        } else {
            len(&table["case"])
        };
        assert_eq!(s.trials.len(), want, "{}", path.display());
        assert!(s.base.is_file(), "{}: base {}", path.display(), s.base.display());
    }
    assert!(n >= 2, "only {n} sweep files");
    // The brief's two sweeps: 12 headings x 3 step lengths, 5 forces x 3 durations.
    let h = Sweep::parse_file(&dir.join("headings.toml")).expect("headings");
    assert_eq!(h.keys, ["gait.heading_deg", "gait.step_length"]);
    let p = Sweep::parse_file(&dir.join("pushes.toml")).expect("pushes");
    assert_eq!(p.keys, ["push.force", "push.duration"]);
    assert!(p.trials.iter().all(|t| t.set[0] == "push.start=5.0"));
}

#[test]
fn grid_keys_keep_file_order_and_the_first_key_varies_slowest() {
    // "z.k" before "a.k": a sorted map would swap them.
    let text =
        "base = \"b.toml\"\nset = [\"trial.duration=1\"]\n[grid]\n\"z.k\" = [1, 2]\n\"a.k\" = [10.0, 20.0, 30.0]\n";
    let s = Sweep::parse_str(text, Path::new("/tmp/sw/x.toml")).expect("parse");
    assert_eq!(s.keys, ["z.k", "a.k"]);
    assert_eq!(s.base, Path::new("/tmp/sw/b.toml"));
    assert_eq!(s.name, "x");
    // Hand-worked table: trial = 3 * i_z + i_a.
    let want = [(1, 10.0), (1, 20.0), (1, 30.0), (2, 10.0), (2, 20.0), (2, 30.0)];
    assert_eq!(s.trials.len(), want.len());
    for (t, (z, a)) in s.trials.iter().zip(want) {
        assert_eq!(t.set, vec!["trial.duration=1".to_string(), format!("z.k={z}"), format!("a.k={a:.1}")]);
    }
}

#[test]
fn unquoted_dotted_grid_keys_and_vector_values() {
    let text = "base = \"b.toml\"\n[grid]\ngait.heading_deg = [0.0, 90.0]\npush.force = [[0.0, 300.0, -400.0]]\n";
    let s = Sweep::parse_str(text, Path::new("x.toml")).expect("parse");
    assert_eq!(s.keys, ["gait.heading_deg", "push.force"]);
    assert_eq!(s.trials[1].set, ["gait.heading_deg=90.0", "push.force=[0.0, 300.0, -400.0]"]);
    // A vector is plotted by its norm: |(0, 300, -400)| = 500.
    assert_eq!(s.trials[1].values[1].as_ref().and_then(plot_value), Some(500.0));
}

#[test]
fn cases_collect_keys_in_order_of_first_use_and_the_last_assignment_wins() {
    let text = "base = \"b\"\n[[case]]\nset = [\"b.x=1\"]\n[[case]]\nset = [\"a.y=2\", \"b.x=3\", \"b.x=4\"]\n";
    let s = Sweep::parse_str(text, Path::new("x.toml")).expect("parse");
    assert_eq!(s.keys, ["b.x", "a.y"]);
    assert_eq!(s.trials[0].values, vec![Some(toml::Value::Integer(1)), None]);
    assert_eq!(s.trials[1].values, vec![Some(toml::Value::Integer(4)), Some(toml::Value::Integer(2))]);
}

#[test]
fn schema_errors_name_file_and_key() {
    let cases = [
        ("base = \"b\"\n", "grid"),
        ("base = \"b\"\n[grid]\n\"a.b\" = []\n", "grid.\"a.b\""),
        ("base = \"b\"\n[grid]\n\"a.b\" = [1]\n[[case]]\nset = []\n", "case"),
        ("base = \"b\"\nset = [\"nokey\"]\n[grid]\n\"a.b\" = [1]\n", "set"),
        ("base = \"b\"\n[[case]]\nset = [\"=1\"]\n", "case[0].set"),
    ];
    for (text, key) in cases {
        let e = Sweep::parse_str(text, Path::new("/tmp/sw/x.toml")).expect_err(text).to_string();
        assert!(e.starts_with(&format!("/tmp/sw/x.toml: {key}: ")), "{e}");
    }
    // serde errors carry the line.
    let e = Sweep::parse_str("base = \"b\"\nextra = 1\n[grid]\n\"a.b\" = [1]\n", Path::new("x.toml")).expect_err("u");
    assert!(e.to_string().starts_with("x.toml:2: ") && e.to_string().contains("extra"), "{e}");
    let e = Sweep::parse_str("base = \"b\"\n[grid]\n\"a.b\" = 5\n", Path::new("x.toml")).expect_err("scalar");
    assert!(e.to_string().starts_with("x.toml:3: "), "{e}");
    let e = Sweep::parse_str("[grid]\n\"a.b\" = [1]\n", Path::new("x.toml")).expect_err("no base");
    assert!(e.to_string().contains("base"), "{e}");
}

#[test]
fn a_grid_beyond_the_trial_cap_is_refused() {
    let l = (0..1000).map(|i| i.to_string()).collect::<Vec<_>>().join(",");
    let text = format!("base = \"b\"\n[grid]\n\"a.a\" = [{l}]\n\"a.b\" = [{l}]\n");
    let e = Sweep::parse_str(&text, Path::new("x.toml")).expect_err("too big").to_string();
    assert!(e.contains("grid.\"a.b\"") && e.contains("more than"), "{e}");
}

#[test]
fn summary_without_distance_uses_the_com_displacement() {
    let mut r = TrialResult::default();
    let v = serde_json::json!({"fell": false, "fall_time_s": null, "com_start": [1.0, 1.0, 0.5],
        "com_end": [4.0, 5.0, 0.5], "peak_joint_torque_nm": 12.5});
    read_summary(&mut r, &v);
    assert_eq!((r.fell, r.fall_time_s, r.passed, r.peak_joint_torque_nm), (Some(false), None, None, Some(12.5)));
    assert!((r.distance_m.expect("d") - 5.0).abs() < 1e-12, "3-4-5 triangle");
    assert!((r.heading_deg.expect("h") - 53.130_102_354_155_98).abs() < 1e-9, "atan(4/3)");
    // Fields the summary has win over the CoM.
    let v = serde_json::json!({"fell": true, "fall_time_s": 2.5, "distance_m": 0.7, "heading_deg": -90.0,
        "passed": false, "com_start": [0.0, 0.0, 0.5], "com_end": [0.0, 0.0, 0.2]});
    read_summary(&mut r, &v);
    assert_eq!(
        (r.distance_m, r.heading_deg, r.passed, r.fall_time_s),
        (Some(0.7), Some(-90.0), Some(false), Some(2.5))
    );
    // Standing still: no heading; garbage: nothing, and no NaN.
    let v = serde_json::json!({"fell": false, "com_start": [0.0, 0.0, 0.5], "com_end": [0.0, 0.0, 0.5]});
    read_summary(&mut r, &v);
    assert_eq!((r.distance_m, r.heading_deg), (Some(0.0), None));
    let v = serde_json::json!({"fell": "no", "com_start": [0.0, "x", 0.5], "com_end": [1.0], "distance_m": "far"});
    read_summary(&mut r, &v);
    assert_eq!((r.fell, r.distance_m, r.heading_deg), (None, None, None));
}

#[test]
fn plot_axes_are_the_varying_numeric_keys() {
    let fake = |s: &Sweep| -> Vec<TrialResult> {
        (0..s.trials.len())
            .map(|i| TrialResult {
                index: i,
                exit_code: Some(0),
                fell: Some(i % 2 == 1),
                distance_m: Some(0.5 * i as f64),
                ..TrialResult::default()
            })
            .collect()
    };
    // A constant key and a string key are no axes; of three varying keys the first two are.
    let text = "base = \"b\"\n[grid]\n\"k.c\" = [7.0]\n\"k.s\" = [\"u\", \"v\"]\n\"k.x\" = [1.0, 2.0]\n\
                \"k.y\" = [3, 4]\n\"k.z\" = [5.0, 6.0]\n";
    let s = Sweep::parse_str(text, Path::new("x.toml")).expect("parse");
    let p = sweep_plot(&s, &fake(&s));
    assert_eq!(p.keys, ["k.x", "k.y"]);
    assert_eq!(p.points.len(), 16);
    // The varying keys that are no axis are named: their trials share the plotted points.
    assert!(p.title.ends_with("(k.s, k.z overlaid)"), "{}", p.title);
    // trial 5 = (s 0, x 1, y 0, z 1) in mixed radix 2-2-2-2: x = 2.0, y = 3
    assert_eq!((p.points[5].values.clone(), p.points[5].fell, p.points[5].distance), (vec![2.0, 3.0], true, 2.5));
    // Nothing varies: the trial number is the axis, distance the ordinate.
    let s = Sweep::parse_str("base = \"b\"\n[[case]]\nset = []\n[[case]]\nset = []\n", Path::new("x.toml")).expect("p");
    let p = sweep_plot(&s, &fake(&s));
    assert_eq!(p.keys, ["trial"]);
    assert!(!p.title.contains("overlaid"), "{}", p.title);
    assert_eq!(p.points.iter().map(|q| q.values[0]).collect::<Vec<_>>(), [0.0, 1.0]);
    assert!(!p.title.contains("not drawn"), "{}", p.title);
    // A trial without a result is left out and counted in the title.
    let p = sweep_plot(&s, &fake(&s)[1..]);
    assert_eq!(p.points.len(), 1);
    assert!(p.title.contains("1 of 2 trials not drawn"), "{}", p.title);
}

#[test]
fn csv_fields_with_commas_are_quoted_and_trial_folders_are_padded() {
    assert_eq!(csv_field("[0.0, 1.0]"), "\"[0.0, 1.0]\"");
    assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    assert_eq!(csv_field("0.1"), "0.1");
    assert_eq!(csv_split(&csv_field("a, \"b\"")), ["a, \"b\""]);
    assert_eq!(trial_dir_name(7, 12), "007");
    assert_eq!(trial_dir_name(7, 1001), "0007");
    assert_eq!(plot_value(&toml::Value::String("trot".into())), None);
}

#[test]
fn a_four_trial_sweep_writes_four_rows_and_a_plot() {
    let t = Tmp::new("four");
    let file = write_sweep(
        &t.0,
        "four",
        "set = [\"trial.duration=2\"]\n[grid]\n\"control.kp\" = [300.0, 350.0]\n\"fall.max_tilt_deg\" = [30.0, 40.0]\n",
    );
    let out = t.0.join("out");
    let o = sweep(&file, &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (head, rows) = read_csv(&out);
    assert_eq!(head[..3], ["trial", "control.kp", "fall.max_tilt_deg"]);
    for h in ["exit_status", "fell", "fall_time_s", "distance_m", "heading_deg", "peak_joint_torque_nm", "wall_s"] {
        assert!(head.iter().any(|x| x == h), "no column {h}: {head:?}");
    }
    assert_eq!(rows.len(), 4);
    let want = [(300.0, 30.0), (300.0, 40.0), (350.0, 30.0), (350.0, 40.0)];
    for (i, (row, (kp, tilt))) in rows.iter().zip(want).enumerate() {
        assert_eq!(row["trial"], format!("{i:03}"));
        assert_eq!((num(&row["control.kp"]), num(&row["fall.max_tilt_deg"])), (kp, tilt));
        assert_eq!(row["exit_status"], "0", "{row:?}");
        assert_eq!(row["fell"], "false");
        assert_eq!(row["fall_time_s"], "");
        // The row's figures are those of the trial's own summary.json; its folder has the replay
        // but no snapshot strip (`quadgait trial --no-snapshots`).
        let dir = out.join("trials").join(format!("{i:03}"));
        assert!(dir.join("replay.html").is_file() && !dir.join("snapshots.png").exists(), "{}", dir.display());
        let s = summary(&dir);
        assert!((s["duration_s"].as_f64().expect("dur") - 2.0).abs() < 1e-6);
        let (a, b) = (&s["com_start"], &s["com_end"]);
        let d = (b[0].as_f64().expect("x") - a[0].as_f64().expect("x"))
            .hypot(b[1].as_f64().expect("y") - a[1].as_f64().expect("y"));
        assert!((num(&row["distance_m"]) - d).abs() < 1e-4, "{} vs {d}", row["distance_m"]);
        assert!((num(&row["peak_joint_torque_nm"]) - s["peak_joint_torque_nm"].as_f64().expect("tau")).abs() < 0.01);
        assert!(num(&row["wall_s"]) >= s["wall_s"].as_f64().expect("wall"), "process wall includes the loop's");
    }
    assert_eq!(png_size(&out.join("results.png")), (1000, 800));
    t.done();
}

#[test]
fn a_trial_that_falls_is_recorded_as_fallen() {
    let t = Tmp::new("fall");
    let file = write_sweep(
        &t.0,
        "fall",
        "set = [\"trial.duration=2\", \"push.start=0.5\", \"push.duration=0.25\"]\n\
         [[case]]\nset = [\"push.force=[0.0, 0.0, 0.0]\"]\n\
         [[case]]\nset = [\"push.force=[0.0, 900.0, 0.0]\"]\n",
    );
    let out = t.0.join("out");
    let o = sweep(&file, &out);
    assert_eq!(o.status.code(), Some(0), "a sweep with a fall still ran: {}", stderr(&o));
    let (head, rows) = read_csv(&out);
    assert_eq!(head[1], "push.force");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1]["push.force"], "[0.0, 900.0, 0.0]");
    assert_eq!((rows[0]["exit_status"].as_str(), rows[0]["fell"].as_str()), ("0", "false"));
    assert_eq!((rows[1]["exit_status"].as_str(), rows[1]["fell"].as_str()), ("1", "true"), "{:?}", rows[1]);
    let s = summary(&out.join("trials/001"));
    let ft = num(&rows[1]["fall_time_s"]);
    assert!(ft > 0.5 && ft < 2.0, "fell at {ft}");
    assert!((ft - s["fall_time_s"].as_f64().expect("t")).abs() < 1e-3);
    // One swept key: distance vs |push.force| (0 and 900 N), the fall marked.
    let sw = Sweep::load(&file).expect("load");
    let mut results = Vec::new();
    for i in 0..2 {
        let mut r = TrialResult { index: i, exit_code: Some(i as i32), ..TrialResult::default() };
        read_summary(&mut r, &summary(&out.join("trials").join(format!("{i:03}"))));
        results.push(r);
    }
    let plot = sweep_plot(&sw, &results);
    assert_eq!(plot.keys, ["|push.force|"]);
    let pts: Vec<(f64, bool)> = plot.points.iter().map(|p| (p.values[0], p.fell)).collect();
    assert_eq!(pts, [(0.0, false), (900.0, true)]);
    assert_eq!(png_size(&out.join("results.png")), (1000, 800));
    t.done();
}

#[test]
fn a_bad_key_fails_the_sweep_before_any_trial_runs() {
    let t = Tmp::new("badkey");
    // The bad key is in the third case: nothing may run, not even the good first two.
    let file = write_sweep(
        &t.0,
        "bad",
        "set = [\"trial.duration=2\"]\n[[case]]\nset = [\"gait.heading_deg=0\"]\n[[case]]\nset = []\n\
         [[case]]\nset = [\"gait.heding_deg=30\"]\n",
    );
    let out = t.0.join("out");
    let o = sweep(&file, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(file.to_str().expect("utf8")) && e.contains("gait.heding_deg"), "{e}");
    assert!(!out.join("trials").exists() && !out.join("results.csv").exists());
    // A value out of range is named the same way (the scenario's own validation).
    let file = write_sweep(&t.0, "bad2", "[grid]\n\"trial.duration\" = [2.0, -1.0]\n");
    let o = sweep(&file, &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad2.toml: trial.duration: trial 001"), "{}", stderr(&o));
    // A missing base file and a bad --jobs are bad input too.
    let file = t.0.join("nobase.toml");
    std::fs::write(&file, "base = \"missing.toml\"\n[grid]\n\"gait.heading_deg\" = [0.0]\n").expect("write");
    let o = sweep(&file, &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nobase.toml: base: "), "{}", stderr(&o));
    let o = bin().args(["sweep", file.to_str().expect("utf8"), "--jobs", "0"]).output().expect("run");
    assert_eq!(o.status.code(), Some(2));
    t.done();
}

#[test]
fn a_trial_that_cannot_start_is_a_row_with_its_error() {
    let t = Tmp::new("ik");
    // Valid for the scenario schema (<= 2 m), out of the IK's reach at run time: the trial exits 2.
    let file = write_sweep(&t.0, "ik", "set = [\"trial.duration=2\"]\n[grid]\n\"robot.com_height\" = [0.50, 1.5]\n");
    let out = t.0.join("out");
    let o = sweep(&file, &out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["exit_status"], "0");
    assert_eq!((rows[1]["exit_status"].as_str(), rows[1]["fell"].as_str()), ("2", ""));
    assert!(rows[1]["error"].contains("IK"), "{:?}", rows[1]);
    t.done();
}

#[test]
fn ctrl_c_keeps_finished_rows_and_kills_running_trials() {
    let t = Tmp::new("ctrlc");
    // One job: a 0.2 s trial, then 20 s ones; SIGINT once the first has finished.
    let file = write_sweep(
        &t.0,
        "long",
        "[[case]]\nset = [\"trial.duration=0.2\"]\n[[case]]\nset = [\"trial.duration=20\"]\n\
         [[case]]\nset = [\"trial.duration=20\"]\n",
    );
    let out = t.0.join("out");
    let mut child = bin()
        .args(["sweep", file.to_str().expect("utf8"), "--jobs", "1", "--out", out.to_str().expect("utf8")])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let t0 = Instant::now();
    while !out.join("trials/001/stderr.txt").exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "trial 001 never started");
        std::thread::sleep(Duration::from_millis(20));
    }
    // The first row is on disk while the sweep still runs.
    let csv = out.join("results.csv");
    while std::fs::read_to_string(&csv).map(|t| t.lines().count()).unwrap_or(0) < 2 {
        assert!(t0.elapsed() < Duration::from_secs(60), "no partial results.csv");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(child.try_wait().expect("try_wait").is_none(), "the sweep ended before Ctrl-C");
    assert_eq!(read_csv(&out).1.len(), 1);
    std::thread::sleep(Duration::from_millis(300));
    let k = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill");
    assert!(k.success());
    let t1 = Instant::now();
    let status = child.wait().expect("wait");
    assert!(t1.elapsed() < Duration::from_secs(5), "took {:?} to stop", t1.elapsed());
    assert_eq!(status.code(), Some(130));
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 1, "only the finished trial: {rows:?}");
    assert_eq!(rows[0]["trial"], "000");
    assert!(!out.join("trials/001/summary.json").exists(), "trial 001 was killed, not finished");
    assert!(!out.join("trials/002").exists(), "no new trial after Ctrl-C");
    t.done();
}
