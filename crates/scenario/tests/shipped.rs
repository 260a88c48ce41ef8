//! Every scenario file the project ships parses and validates.
use std::path::Path;

fn toml_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            // Sweep files have their own schema (a base scenario and a grid): checked by the root package.
            if p.file_name().is_some_and(|n| n != "sweeps") {
                toml_files(&p, out);
            }
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

#[test]
fn every_shipped_scenario_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files = Vec::new();
    toml_files(&dir, &mut files);
    assert!(files.len() >= 9, "expected the stand and the eight gait scenarios, found {files:?}");
    for f in &files {
        let s = quadgait_scenario::Scenario::load(f, &[]).unwrap_or_else(|e| panic!("{e}"));
        if let Some(u) = &s.robot.urdf {
            assert!(u.exists(), "{}: robot.urdf {} does not exist", f.display(), u.display());
        }
    }
}
