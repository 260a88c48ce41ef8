//! `quadgait sweep` with a `[push_map]`: the generated cases, the maximum rule, bad tables, the
//! shipped push maps, and the real binary on a tiny push map of the trot (2 directions, 1 onset,
//! 5 and 60 N s, 3 s trials; the 60 N s pushes topple it), run directly and in two shards then collected.

mod common;
use common::{csv_split, tmp};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use quadgait::sweep::{
    max_impulse_survived, push_map_csv, push_map_rows, PushOutcome, Sweep, TrialResult, PUSH_MAP_KEYS,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn quadgait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadgait")).args(args).output().expect("run quadgait")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A CSV file as rows of column name → cell.
fn read_csv(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head = csv_split(lines.next().expect("header"));
    lines
        .map(|l| {
            let cells = csv_split(l);
            assert_eq!(cells.len(), head.len(), "row {l}");
            head.iter().cloned().zip(cells).collect()
        })
        .collect()
}

/// PNG signature, then width and height from the IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(b.len() > 24 && b[..8] == [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a], "{} is no PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

fn num(cell: &str) -> f64 {
    cell.parse().unwrap_or_else(|_| panic!("`{cell}` is not a number"))
}

const TABLE: &str = "[push_map]\ndirections_deg = [0.0, 45.0, 90.0]\nonsets = [6.3, 6.7]\nimpulses = [10, 20.0]\n";

#[test]
fn a_push_map_is_a_case_list_direction_slowest_then_onset_then_impulse() {
    let text = format!("base = \"b.toml\"\nset = [\"trial.duration=12\"]\n{TABLE}");
    let sw = Sweep::parse_str(&text, Path::new("/tmp/pm/x.toml")).expect("parse");
    assert_eq!(sw.keys, PUSH_MAP_KEYS);
    assert_eq!(sw.trials.len(), 3 * 2 * 2);
    let pm = sw.push_map.as_ref().expect("push map");
    assert_eq!((pm.duration, pm.target_ns), (0.1, None), "duration defaults to 0.1 s");
    // Hand-worked: trial = (4 d + 2 o + i); 45 deg, 20 N s over 0.1 s = 200 N at 45 deg.
    let want_set = |force: &str, start: &str| {
        vec![
            "trial.duration=12".to_string(),
            format!("push.force={force}"),
            format!("push.start={start}"),
            "push.duration=0.1".into(),
        ]
    };
    assert_eq!(sw.trials[0].set, want_set("[100.0, 0.0, 0.0]", "6.3"));
    assert_eq!(sw.trials[1].set, want_set("[200.0, 0.0, 0.0]", "6.3"));
    assert_eq!(sw.trials[2].set, want_set("[100.0, 0.0, 0.0]", "6.7"));
    assert_eq!(sw.trials[7].set, want_set("[141.421356, 141.421356, 0.0]", "6.7"));
    // 90 deg: x is 0, not 6e-15.
    assert_eq!(sw.trials[9].set, want_set("[0.0, 200.0, 0.0]", "6.3"));
    for (k, t) in sw.trials.iter().enumerate() {
        assert_eq!(t.index, k);
        let (d, o, i) = (k / 4, (k / 2) % 2, k % 2);
        assert_eq!(pm.index(d, o, i), k);
        let v: Vec<f64> =
            t.values.iter().take(3).map(|v| v.as_ref().and_then(|v| v.as_float()).expect("float")).collect();
        assert_eq!(v, [[0.0, 45.0, 90.0][d], [10.0, 20.0][i], [6.3, 6.7][o]], "trial {k}");
    }
}

#[test]
fn the_largest_impulse_survived_needs_every_smaller_one_to_pass() {
    use PushOutcome::{Fell, Halted, Missing, Survived};
    // The brief's case: a fall at 20 N s and a pass at 30 N s give 10, not 30 (in any order).
    assert_eq!(max_impulse_survived(&[(10.0, Survived), (20.0, Fell), (30.0, Survived)]), Some(10.0));
    assert_eq!(max_impulse_survived(&[(30.0, Survived), (10.0, Survived), (20.0, Fell)]), Some(10.0));
    assert_eq!(max_impulse_survived(&[(10.0, Fell), (20.0, Survived)]), Some(0.0), "the smallest fell: 0");
    assert_eq!(max_impulse_survived(&[(10.0, Halted), (20.0, Survived)]), Some(0.0), "a halted trial did not survive");
    assert_eq!(max_impulse_survived(&[(10.0, Survived), (20.0, Survived)]), Some(20.0));
    // A missing trial below the first failure leaves the maximum open; above it, it does not matter.
    assert_eq!(max_impulse_survived(&[(10.0, Survived), (20.0, Missing), (30.0, Survived)]), None);
    assert_eq!(max_impulse_survived(&[(10.0, Survived), (20.0, Fell), (30.0, Missing)]), Some(10.0));

    // The same through the rows of a sweep: 2 directions x 2 onsets x 3 impulses (10, 20, 30).
    let text = "base = \"b\"\n[push_map]\ndirections_deg = [0.0, 180.0]\nonsets = [1.0, 2.0]\n\
                impulses = [10.0, 20.0, 30.0]\n";
    let sw = Sweep::parse_str(text, Path::new("x.toml")).expect("parse");
    let row = |index: usize, exit: i32, fell: bool, passed: Option<bool>| TrialResult {
        index,
        exit_code: Some(exit),
        fell: Some(fell),
        passed,
        ..TrialResult::default()
    };
    let results = vec![
        // 0 deg at 1 s: pass, fall, pass -> 10
        row(0, 0, false, Some(true)),
        row(1, 1, true, Some(false)),
        row(2, 0, false, Some(true)),
        // 0 deg at 2 s: pass, pass, verdict failed without a fall (survived: a slide) -> 30
        row(3, 0, false, Some(true)),
        row(4, 0, false, Some(true)),
        row(5, 0, false, Some(false)),
        // 180 deg at 1 s: halted (exit 1, no fall) at 10 -> 0
        row(6, 1, false, None),
        row(7, 0, false, Some(true)),
        row(8, 0, false, Some(true)),
        // 180 deg at 2 s: pass, then trial 10 has no row (missing), 11 a row without a summary -> unknown
        row(9, 0, false, Some(true)),
        TrialResult { index: 11, error: Some("not run: trials/011 not found".into()), ..TrialResult::default() },
    ];
    let rows = push_map_rows(&sw, &results);
    let got: Vec<(f64, f64, Option<f64>, Option<f64>)> =
        rows.iter().map(|r| (r.direction_deg, r.onset_s, r.max_impulse_survived_ns, r.all_onsets_ns)).collect();
    assert_eq!(
        got,
        [
            (0.0, 1.0, Some(10.0), Some(10.0)),
            (0.0, 2.0, Some(30.0), Some(10.0)),
            (180.0, 1.0, Some(0.0), None),
            (180.0, 2.0, None, None)
        ]
    );
    assert_eq!(rows[0].first_failure, Some((20.0, PushOutcome::Fell)));
    assert_eq!(rows[1].first_failure, None);
    assert_eq!(rows[2].first_failure, Some((10.0, PushOutcome::Halted)));
    assert_eq!((rows[3].first_failure, rows[3].missing.clone()), (None, vec![10, 11]));
    let csv = push_map_csv(&sw, &rows);
    assert_eq!(
        csv,
        "direction_deg,onset_s,max_impulse_survived_ns,all_onsets_ns,first_failure_ns,first_failure,missing\n\
         0,1,10,10,20,fell,\n0,2,30,10,,,\n180,1,0,,10,halted,\n180,2,,,,,010 011\n"
    );
}

#[test]
fn bad_push_map_tables_name_the_file_and_the_key() {
    let parse = |body: &str| Sweep::parse_str(&format!("base = \"b\"\n{body}"), Path::new("/tmp/pm/x.toml"));
    let cases = [
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = []\n", "push_map.impulses"),
        ("[push_map]\ndirections_deg = []\nonsets = [1.0]\nimpulses = [1.0]\n", "push_map.directions_deg"),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = []\nimpulses = [1.0]\n", "push_map.onsets"),
        (
            "[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [1.0]\nduration = -0.1\n",
            "push_map.duration",
        ),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [1.0]\nduration = 0.0\n", "push_map.duration"),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [0.0]\n", "push_map.impulses"),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [-10.0]\n", "push_map.impulses"),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [nan]\n", "push_map.impulses"),
        ("[push_map]\ndirections_deg = [inf]\nonsets = [1.0]\nimpulses = [1.0]\n", "push_map.directions_deg"),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [-1.0]\nimpulses = [1.0]\n", "push_map.onsets"),
        ("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [10.0, 10.0]\n", "push_map.impulses"),
        ("[push_map]\ndirections_deg = [0.0, 360.0]\nonsets = [1.0]\nimpulses = [1.0]\n", "push_map.directions_deg"),
        (
            "[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [1.0]\ntarget_ns = 0.0\n",
            "push_map.target_ns",
        ),
        ("set = [\"push.start=2.0\"]\n[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [1.0]\n", "set"),
        ("[grid]\n\"a.b\" = [1]\n[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [1.0]\n", "push_map"),
    ];
    for (body, key) in cases {
        let e = parse(body).expect_err(body).to_string();
        assert!(e.starts_with(&format!("/tmp/pm/x.toml: {key}: ")), "{body}\n{e}");
    }
    // Keys the table does not know, and a missing list, are refused by the parser (with the line).
    let e = parse("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\nimpulses = [1.0]\nimpulse = [2.0]\n")
        .expect_err("unknown")
        .to_string();
    assert!(e.contains("impulse"), "{e}");
    let e = parse("[push_map]\ndirections_deg = [0.0]\nonsets = [1.0]\n").expect_err("no impulses").to_string();
    assert!(e.contains("impulses"), "{e}");

    // The binary: exit 2, the file and key on stderr, nothing written.
    let t = tmp("push-map", "bad");
    let trot = root().join("scenarios/trot_phi0.toml");
    let out = t.0.join("out");
    let bad = [
        ("empty", "impulses = []\n", "push_map.impulses"),
        ("negative", "impulses = [10.0]\nduration = -0.1\n", "push_map.duration"),
        // A push ending after its trial would never be applied whole.
        ("late", "impulses = [10.0]\n", "push_map.onsets"),
    ];
    for (name, tail, key) in bad {
        let file = t.0.join(format!("{name}.toml"));
        let duration = if name == "late" { 1.0 } else { 3.0 };
        let body = format!(
            "base = {:?}\nset = [\"trial.duration={duration}\"]\n[push_map]\ndirections_deg = [0.0]\nonsets = [0.95]\n{tail}",
            s(&trot)
        );
        std::fs::write(&file, body).expect("write");
        for extra in [&[][..], &["--list"][..], &["--collect", s(&t.0)][..]] {
            if name == "late" && extra.first() == Some(&"--collect") {
                continue; // --collect does not read the base scenario, so it cannot know the trial's duration
            }
            let mut args = vec!["sweep", s(&file), "--out", s(&out)];
            args.extend_from_slice(extra);
            let o = quadgait(&args);
            assert_eq!(o.status.code(), Some(2), "{name} {extra:?}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(e.contains(&format!("{}: {key}: ", s(&file))), "{name} {extra:?}: {e}");
            assert!(!out.exists(), "{name}: something was written");
        }
    }
}

#[test]
fn every_shipped_sweep_loads_with_its_independent_trial_count() {
    let dir = root().join("scenarios/sweeps");
    let mut push_maps = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("scenarios/sweeps") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let sw = Sweep::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let table: toml::Table = toml::from_str(&std::fs::read_to_string(&path).expect("read")).expect("toml");
        let len = |v: &toml::Value| v.as_array().expect("list").len();
        let want = if let Some(g) = table.get("grid").and_then(|g| g.as_table()) {
            g.values().map(len).product::<usize>()
        } else if let Some(p) = table.get("push_map").and_then(|p| p.as_table()) {
            push_maps.push(path.file_stem().expect("stem").to_string_lossy().to_string());
            ["directions_deg", "onsets", "impulses"].iter().map(|k| len(&p[*k])).product()
        } else {
            len(&table["case"])
        };
        assert_eq!(sw.trials.len(), want, "{}", path.display());
        assert!(sw.base.is_file(), "{}: base {}", path.display(), sw.base.display());
    }
    push_maps.sort();
    assert_eq!(push_maps, ["push_map_trot", "push_map_walk"]);
    for (name, base, onsets, target) in [
        ("push_map_trot", "trot_phi0.toml", [6.3, 6.7, 7.1, 7.5], 45.0),
        ("push_map_walk", "walk_phi0.toml", [6.1, 6.6, 7.1, 7.6], 20.0),
    ] {
        let sw = Sweep::load(&dir.join(format!("{name}.toml"))).expect("load");
        assert_eq!(sw.base.file_name().and_then(|n| n.to_str()), Some(base));
        let pm = sw.push_map.as_ref().expect("push map");
        assert_eq!(pm.directions_deg, (0..8).map(|k| 45.0 * f64::from(k)).collect::<Vec<_>>());
        assert_eq!(pm.onsets, onsets);
        assert_eq!(pm.impulses, [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
        assert_eq!((pm.duration, pm.target_ns), (0.1, Some(target)));
        assert_eq!(sw.trials.len(), 192);
        assert!(sw.trials.iter().all(|t| t.set[..2] == ["trial.duration=12", "control.kind=ik_pd"]), "{name}");
    }
}

/// A trial's outcome from its results.csv row: survived when it ran to its end without a fall.
fn outcome(row: Option<&HashMap<String, String>>) -> PushOutcome {
    match row {
        None => PushOutcome::Missing,
        Some(r) if r["fell"].is_empty() => PushOutcome::Missing,
        Some(r) if r["fell"] == "true" => PushOutcome::Fell,
        Some(r) if r["exit_status"] == "0" => PushOutcome::Survived,
        Some(_) => PushOutcome::Halted,
    }
}

#[test]
fn a_tiny_push_map_direct_and_in_shards_gives_the_same_map() {
    let t = tmp("push-map", "tiny");
    let file = t.0.join("tiny.toml");
    let trot = root().join("scenarios/trot_phi0.toml");
    // The trot's second step swings from 1.3 to 1.8 s: the pushes land in its middle.
    std::fs::write(
        &file,
        format!(
            "base = {:?}\nset = [\"trial.duration=3\"]\n[push_map]\ndirections_deg = [0.0, 90.0]\nonsets = [1.5]\n\
             impulses = [5.0, 60.0]\ntarget_ns = 20.0\n",
            s(&trot)
        ),
    )
    .expect("write");
    let direct = t.0.join("direct");
    let o = quadgait(&["sweep", s(&file), "--jobs", "2", "--out", s(&direct)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("push map, largest impulse survived"), "{o:?}");
    assert_eq!(png_size(&direct.join("push_map.png")), (1000, 800));
    assert!(std::fs::metadata(direct.join("push_map.png")).expect("png").len() > 5_000);

    // The maxima, recomputed from results.csv: trial = 2 d + i.
    let results = read_csv(&direct.join("results.csv"));
    assert_eq!(results.len(), 4);
    let map = read_csv(&direct.join("push_map.csv"));
    assert_eq!(map.len(), 2);
    for (d, row) in map.iter().enumerate() {
        assert_eq!((num(&row["direction_deg"]), num(&row["onset_s"])), ([0.0, 90.0][d], 1.5));
        let o: Vec<PushOutcome> = (0..2).map(|i| outcome(results.get(2 * d + i))).collect();
        for (i, r) in results[2 * d..2 * d + 2].iter().enumerate() {
            assert_eq!(num(&r["push_map.direction_deg"]), [0.0, 90.0][d]);
            assert_eq!(num(&r["push_map.impulse_ns"]), [5.0, 60.0][i]);
            assert_eq!(r["push.duration"], "0.1");
            let f = [5.0, 60.0][i] / 0.1;
            let force = if d == 0 { format!("[{f:.1}, 0.0, 0.0]") } else { format!("[0.0, {f:.1}, 0.0]") };
            assert_eq!(r["push.force"], force);
            assert_ne!(o[i], PushOutcome::Missing, "{r:?}");
        }
        let want = match (o[0], o[1]) {
            (PushOutcome::Survived, PushOutcome::Survived) => 60.0,
            (PushOutcome::Survived, _) => 5.0,
            _ => 0.0,
        };
        assert_eq!(num(&row["max_impulse_survived_ns"]), want, "{row:?} {o:?}");
        // One onset: the least over the onsets is the onset's maximum.
        assert_eq!(row["all_onsets_ns"], row["max_impulse_survived_ns"]);
        assert_eq!(row["missing"], "");
        let first_fail = o.iter().position(|x| *x != PushOutcome::Survived);
        assert_eq!(row["first_failure_ns"], first_fail.map(|i| ["5", "60"][i]).unwrap_or(""));
        assert_eq!(row["first_failure"], first_fail.map(|i| o[i].as_str()).unwrap_or(""));
    }

    // The same sweep in two shards: no map from a shard, the collected one equals the direct run's.
    let shards = [t.0.join("shard1"), t.0.join("shard2")];
    for (k, dir) in shards.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        let o = quadgait(&["sweep", s(&file), "--jobs", "2", "--shard", &shard, "--out", s(dir)]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(!dir.join("push_map.csv").exists() && !dir.join("push_map.png").exists(), "shard {shard}");
    }
    let merged = t.0.join("merged");
    let o = quadgait(&["sweep", s(&file), "--collect", s(&shards[0]), s(&shards[1]), "--out", s(&merged)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = |dir: &Path| std::fs::read_to_string(dir.join("push_map.csv")).expect("push_map.csv");
    assert_eq!(text(&merged), text(&direct));
    assert_eq!(png_size(&merged.join("push_map.png")), (1000, 800));

    // One shard alone: the other's trials (001, 003: the 60 N s pushes) are missing, never passes.
    let half = t.0.join("half");
    let o = quadgait(&["sweep", s(&file), "--collect", s(&shards[0]), "--out", s(&half)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("push map: 2 of 4 trials missing"), "{}", stderr(&o));
    let map_half = read_csv(&half.join("push_map.csv"));
    for (d, (row, full)) in map_half.iter().zip(&map).enumerate() {
        assert_eq!(row["missing"], format!("{:03}", 2 * d + 1));
        let smallest_passed = outcome(results.get(2 * d)) == PushOutcome::Survived;
        // Unknown when the 5 N s push passed (the 60 N s one might have too), else what the direct run said.
        let want = if smallest_passed { String::new() } else { full["max_impulse_survived_ns"].clone() };
        assert_eq!(row["max_impulse_survived_ns"], want, "{row:?}");
        assert_eq!(row["all_onsets_ns"], want);
    }
    assert_eq!(png_size(&half.join("push_map.png")), (1000, 800));
}
