//! Helpers shared by the root package's integration tests (each test crate uses some of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// A fresh folder under the system's temp dir, removed when the test passes, kept when it fails.
pub struct Tmp(pub PathBuf);

impl Drop for Tmp {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// `quadgait-<suite>-<pid>-<name>`, created empty.
pub fn tmp(suite: &str, name: &str) -> Tmp {
    let d = std::env::temp_dir().join(format!("quadgait-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    Tmp(d)
}

/// Split one CSV line (RFC 4180 quotes).
pub fn csv_split(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut chars) = (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// `quadgait trial scenarios/NAME.toml --set ...` into the test's temporary folder `group/NAME-k`,
/// `k` counting this process's calls: exit code, summary.json and stderr. The folder is the call's
/// own, so tests of one binary running in parallel on the same scenario cannot read each other's
/// summary (two tests of tests/fast.rs on `trot_phi0` once did).
pub fn trial(group: &str, name: &str, sets: &[&str]) -> (i32, Value, String) {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join(group).join(format!("{name}-{k}"));
    trial_in(&out, name, sets)
}

/// [`trial`] into the folder `out` (emptied first), for a test that reads the trial's other outputs.
pub fn trial_in(out: &Path, name: &str, sets: &[&str]) -> (i32, Value, String) {
    let _ = std::fs::remove_dir_all(out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(format!("{name}.toml"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_quadgait"));
    cmd.arg("trial").arg(&scenario).arg("--out").arg(out).arg("--set").arg("runtime.spin_wait=false");
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let o = cmd.output().expect("run quadgait");
    let code = o.status.code().unwrap_or(-1);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| {
        panic!("{name}: no summary.json ({e}); exit {code}; stderr: {}", String::from_utf8_lossy(&o.stderr))
    });
    (code, serde_json::from_str(&text).expect("summary.json is JSON"), String::from_utf8_lossy(&o.stderr).to_string())
}

/// `sets` with `extra` appended: the same trial with one more `--set`.
pub fn with<'a>(sets: &[&'a str], extra: &'a str) -> Vec<&'a str> {
    sets.iter().copied().chain([extra]).collect()
}

/// A number of the summary.
pub fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("no number `{key}`: {v:#}"))
}

/// The trial ran to its end (exit 0, no fall) and met the verdict, whatever its duration.
pub fn passed(code: i32, s: &Value) {
    assert_eq!((code, &s["fell"], &s["passed"]), (0, &Value::Bool(false), &Value::Bool(true)), "{s:#}");
}

/// The trial walked its 20 s: exit 0, no fall, the verdict passed (slip, torque, distance,
/// heading, segments), the slip and the torque checked again from the raw figures.
pub fn walked(name: &str, code: i32, s: &Value) {
    let msg = format!("{name}: {s:#}");
    assert_eq!(code, 0, "exit: {msg}");
    assert_eq!(s["fell"], Value::Bool(false), "{msg}");
    assert!((f(s, "duration_s") - 20.0).abs() < 1e-6, "{msg}");
    assert_eq!(s["passed"], Value::Bool(true), "verdict: {msg}");
    assert!(f(s, "max_foot_slip_m") < 0.02, "{msg}");
    assert!(f(s, "peak_joint_torque_nm") < 80.0, "{msg}");
}
