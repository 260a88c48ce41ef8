//! Sweeps beyond one machine: `quadgait sweep --shard K/N`, `--list`, `--collect DIR...`, GNU
//! parallel and `scripts/slurm-sweep.sh`, on short standing trials of `scenarios/stand.toml`
//! (0.3 s; a 3 deg tilt limit and a 600 N shove make some of them fall within that).

mod common;
use common::csv_split;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use quadgait::sweep::{shell_quote, trial_command_line, Shard, Sweep};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_quadgait"))
}

fn bin() -> Command {
    Command::new(exe())
}

/// A fresh temp folder; removed by [`Tmp::done`] after a passing test, kept after a failing one.
struct Tmp(PathBuf);

impl Tmp {
    fn new(name: &str) -> Tmp {
        let d = std::env::temp_dir().join(format!("quadgait-cluster-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("tmp dir");
        Tmp(d)
    }
    fn done(self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Common settings: 0.3 s standing, a shove from 0.05 s, a fall beyond 3 deg of tilt.
const SHORT: &str =
    "set = [\"trial.duration=0.3\", \"push.start=0.05\", \"push.duration=0.25\", \"fall.max_tilt_deg=3.0\"]\n";

/// Six trials: two gains times no shove, a small one and one that tips the robot over 3 deg (exit 1).
const SIX: &str = "[grid]\n\"control.kp\" = [300.0, 340.0]\n\"push.force\" = [[0.0, 0.0, 0.0], [0.0, 20.0, 0.0], [0.0, 600.0, 0.0]]\n";

/// A sweep file in `dir` whose `base` is the project's stand.toml (absolute).
fn write_sweep(dir: &Path, name: &str, body: &str) -> PathBuf {
    let stand = root().join("scenarios/stand.toml");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, format!("base = {:?}\n{SHORT}{body}", stand.display().to_string())).expect("write sweep");
    p
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8 path")
}

fn quadgait(args: &[&str]) -> Output {
    bin().args(args).output().expect("run quadgait")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// results.csv as (header, rows of cells).
fn read_csv(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("results.csv")).expect("results.csv");
    let mut lines = text.lines();
    let head = csv_split(lines.next().expect("header"));
    (head, lines.map(csv_split).collect())
}

fn cell<'a>(head: &[String], row: &'a [String], col: &str) -> &'a str {
    let i = head.iter().position(|h| h == col).unwrap_or_else(|| panic!("no column {col} in {head:?}"));
    &row[i]
}

/// Every column of two results.csv but `wall_s` (each run's own time) is equal, and so is the header.
fn assert_same_rows_but_wall(a: &Path, b: &Path) {
    let (ha, ra) = read_csv(a);
    let (hb, rb) = read_csv(b);
    assert_eq!(ha, hb, "headers of {} and {}", a.display(), b.display());
    assert_eq!(ra.len(), rb.len());
    let wall = ha.iter().position(|h| h == "wall_s").expect("wall_s column");
    for (x, y) in ra.iter().zip(&rb) {
        let strip =
            |r: &[String]| r.iter().enumerate().filter(|(i, _)| *i != wall).map(|(_, c)| c.clone()).collect::<Vec<_>>();
        assert_eq!(strip(x), strip(y), "\n{}\n{}", a.display(), b.display());
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json")).expect("json")
}

/// GNU parallel, or why not: missing fails the test under CI, else it is skipped.
fn gnu_parallel() -> bool {
    let ok = Command::new("parallel")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).contains("GNU parallel"));
    if !ok {
        // moreutils also ships a `parallel`, with another syntax: that is no GNU parallel either.
        let why = "GNU parallel not found (Debian package `parallel`, in dev.sh TEST_PACKAGES)";
        assert!(std::env::var_os("CI").is_none(), "CI is set and {why}");
        eprintln!("SKIPPED: {why}");
    }
    ok
}

/// GNU parallel running `input` lines (commands) through /bin/sh, two at a time.
fn parallel(args: &[OsString], input: Option<&str>) -> Output {
    use std::io::Write;
    let mut child = Command::new("parallel")
        .args(["--will-cite", "--jobs", "2"])
        .args(args)
        .env("PARALLEL_SHELL", "/bin/sh")
        .stdin(if input.is_some() { Stdio::piped() } else { Stdio::null() })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn parallel");
    if let Some(text) = input {
        child.stdin.take().expect("stdin").write_all(text.as_bytes()).expect("feed parallel");
    }
    child.wait_with_output().expect("parallel")
}

#[test]
fn shards_are_k_of_n_and_cover_the_sweep_once() {
    assert_eq!(Shard::parse("1/1").expect("1/1"), Shard { k: 1, n: 1 });
    assert_eq!(Shard::parse("3/4").expect("3/4").to_string(), "3/4");
    for bad in ["3/2", "0/3", "a/b", "1/0", "2", "", "1/3/4", "+1/3", "-1/3", " 1/3", "1/ 3", "1.0/3"] {
        let e = Shard::parse(bad).expect_err(bad).to_string();
        assert!(e.contains("--shard") && !e.contains('\n'), "{bad}: {e}");
    }
    let sw = Sweep::parse_str(&format!("base = \"b\"\n{SHORT}{SIX}"), Path::new("x.toml")).expect("parse");
    assert_eq!(sw.trials.len(), 6);
    let picked = |k| sw.selected(Some(Shard { k, n: 4 })).iter().map(|t| t.index).collect::<Vec<_>>();
    assert_eq!([picked(1), picked(2), picked(3), picked(4)], [vec![0, 4], vec![1, 5], vec![2], vec![3]]);
    assert_eq!(sw.selected(None).len(), 6);
    // More shards than trials: the extra ones are empty, not errors.
    assert!(sw.selected(Some(Shard { k: 9, n: 9 })).is_empty());
}

#[test]
fn shell_words_come_back_unchanged_through_sh() {
    let words = [
        "plain",
        "",
        "it's",
        "a b",
        "push.force=[0.0, 900.0, 0.0]",
        "$HOME",
        "`id`",
        "\\n",
        "*",
        "~",
        "a\nb",
        "'",
        "''",
        "x=\"y\"",
        "é",
    ];
    let args: Vec<OsString> = words.iter().map(OsString::from).collect();
    // printf '%s\0' WORD... through sh, each word as the command line quotes it.
    let mut line = b"printf '%s\\0'".to_vec();
    for a in &args {
        line.push(b' ');
        line.extend(shell_quote(a));
    }
    let o = Command::new("sh").arg("-c").arg(String::from_utf8(line).expect("utf8")).output().expect("sh");
    assert!(o.status.success(), "{}", stderr(&o));
    let back: Vec<String> = String::from_utf8(o.stdout).expect("utf8").split('\0').map(str::to_string).collect();
    assert_eq!(back[..words.len()], words.map(str::to_string));
    // Plain words stay bare, others are quoted, a quote is '\''.
    assert_eq!(shell_quote("control.kp=300.0".as_ref()), b"control.kp=300.0");
    assert_eq!(shell_quote("it's".as_ref()), b"'it'\\''s'");
    let l = trial_command_line(Path::new("/a b/quadgait"), &["trial".into(), "x y".into()]);
    assert_eq!(String::from_utf8(l).expect("utf8"), "'/a b/quadgait' trial 'x y'");
}

#[test]
fn list_prints_one_self_contained_line_per_trial() {
    let t = Tmp::new("list");
    // A relative base and a relative --out: the lines must hold absolute paths.
    std::fs::create_dir_all(t.0.join("sw")).expect("mkdir");
    let sweep = t.0.join("sw/six.toml");
    std::fs::write(&sweep, format!("base = \"../stand.toml\"\n{SHORT}{SIX}")).expect("write");
    std::fs::copy(root().join("scenarios/stand.toml"), t.0.join("stand.toml")).expect("copy stand");
    let list = |extra: &[&str]| {
        let o = bin().current_dir(&t.0).args(["sweep", "sw/six.toml", "--list", "--out", "rel"]).args(extra).output();
        let o = o.expect("run");
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(stderr(&o), "", "--list prints the lines only");
        stdout(&o).lines().map(str::to_string).collect::<Vec<_>>()
    };
    let lines = list(&[]);
    assert_eq!(lines.len(), 6, "{lines:#?}");
    assert!(!t.0.join("rel").exists(), "--list writes nothing");
    let sw = Sweep::load(&sweep).expect("load");
    let (exe_word, base) = (shell_quote(exe().as_os_str()), t.0.join("sw/../stand.toml"));
    for (i, (line, trial)) in lines.iter().zip(&sw.trials).enumerate() {
        let mut want = format!(
            "{} trial {} --no-snapshots --set runtime.solve_ahead=false",
            String::from_utf8_lossy(&exe_word),
            s(&base)
        );
        for kv in &trial.set {
            want += &format!(" --set {}", String::from_utf8_lossy(&shell_quote(kv.as_ref())));
        }
        want += &format!(" --out {}/rel/trials/{i:03} --set runtime.spin_wait=false", s(&t.0));
        assert_eq!(line, &want);
    }
    assert!(lines[2].contains(" --set 'push.force=[0.0, 600.0, 0.0]' "), "{}", lines[2]);
    // --jobs 1: the lines will run one at a time, their planner threads may spin.
    assert!(list(&["--jobs", "1"]).iter().zip(&lines).all(|(a, b)| format!("{a} --set runtime.spin_wait=false") == *b));
    // A shard lists its own trials only, the same lines.
    assert_eq!(list(&["--shard", "2/3"]), [lines[1].clone(), lines[4].clone()]);
    // Each line runs as it is, from anywhere: two of them through sh -c in /.
    for i in [1, 2] {
        let o = Command::new("sh").arg("-c").arg(&lines[i]).current_dir("/").output().expect("sh");
        assert_eq!(o.status.code(), Some(if i == 2 { 1 } else { 0 }), "{}: {}", lines[i], stderr(&o));
        let dir = t.0.join(format!("rel/trials/{i:03}"));
        let sm = summary(&dir);
        assert_eq!(sm["fell"], i == 2, "trial {i} is the 600 N shove");
        assert_eq!(sm["options"]["runtime"]["spin_wait"], false);
    }
    // Collecting those two: rows from the summaries (a fall exits 1), the four others not run.
    let o = quadgait(&["sweep", s(&sweep), "--collect", s(&t.0.join("rel")), "--out", s(&t.0.join("c"))]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("4 of 6 trials not run") && stderr(&o).contains("000, 003, 004, 005"),
        "{}",
        stderr(&o)
    );
    let (head, rows) = read_csv(&t.0.join("c"));
    for (i, row) in rows.iter().enumerate() {
        let ran = i == 1 || i == 2;
        assert_eq!(cell(&head, row, "exit_status"), ["", "0", "1"].get(i).copied().unwrap_or(""), "{row:?}");
        assert_eq!(cell(&head, row, "error").starts_with("not run: "), !ran, "{row:?}");
        if ran {
            let sm = summary(&t.0.join(format!("rel/trials/{i:03}")));
            assert_eq!(cell(&head, row, "wall_s"), format!("{:.3}", sm["wall_s"].as_f64().expect("wall")));
            assert_eq!(cell(&head, row, "fell"), (i == 2).to_string());
        }
    }
    t.done();
}

#[test]
fn collect_of_a_direct_run_is_byte_identical_and_names_missing_trials() {
    let t = Tmp::new("collect");
    // A fall (exit 1) and a stance out of reach (exit 2, no summary, its stderr as the error).
    let file = write_sweep(
        &t.0,
        "mixed",
        "[grid]\n\"robot.com_height\" = [0.5, 1.5]\n\"push.force\" = [[0.0, 0.0, 0.0], [0.0, 600.0, 0.0]]\n",
    );
    let (d, c) = (t.0.join("direct"), t.0.join("collected"));
    let o = quadgait(&["sweep", s(&file), "--jobs", "2", "--out", s(&d)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (head, rows) = read_csv(&d);
    let status: Vec<&str> = rows.iter().map(|r| cell(&head, r, "exit_status")).collect();
    assert_eq!(status, ["0", "1", "2", "2"]);
    assert!(cell(&head, &rows[2], "error").contains("IK"), "{:?}", rows[2]);
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("trials/001/exit.json")).expect("exit.json")).expect("j");
    assert_eq!((rec["exit_code"].as_i64(), rec["signal"].is_null()), (Some(1), true), "{rec}");
    let collect = |dirs: &[&Path]| {
        let mut args = vec!["sweep", s(&file), "--out", s(&c), "--collect"];
        args.extend(dirs.iter().map(|p| s(p)));
        quadgait(&args)
    };
    let same = |what: &str| {
        for f in ["results.csv", "results.png"] {
            let (a, b) = (std::fs::read(d.join(f)).expect("direct"), std::fs::read(c.join(f)).expect("collected"));
            assert!(a == b, "{what}: {f} differs:\n{}\n{}", String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
        }
    };
    let o = collect(&[&d]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    same("the direct run's own folder");
    // Trial 003 moved elsewhere: missing from the run's folder (exit 1, named), found when both are given.
    let elsewhere = t.0.join("elsewhere");
    std::fs::create_dir_all(elsewhere.join("trials")).expect("mkdir");
    std::fs::rename(d.join("trials/003"), elsewhere.join("trials/003")).expect("move");
    let o = collect(&[&d]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("1 of 4 trials not run") && e.trim_end().ends_with(": 003"), "{e}");
    let (head, rows) = read_csv(&c);
    assert_eq!(rows.len(), 4);
    let r = &rows[3];
    assert_eq!((cell(&head, r, "exit_status"), cell(&head, r, "fell"), cell(&head, r, "wall_s")), ("", "", "0.000"));
    assert_eq!(cell(&head, r, "error"), "not run: trials/003 not found in the collected folders");
    let o = collect(&[&d, &elsewhere]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    same("the run's folder and the moved trial's");
    // An empty trial folder (a trial killed before it ended) is no result either.
    std::fs::create_dir_all(d.join("trials/003")).expect("mkdir");
    let o = collect(&[&d]);
    assert_eq!(o.status.code(), Some(1));
    assert!(read_csv(&c).1[3].last().expect("error").contains("holds neither exit.json"), "{:?}", read_csv(&c).1[3]);
    // A folder that does not exist is bad input: exit 2, nothing written.
    std::fs::remove_dir_all(&c).expect("rm");
    let o = collect(&[&d, &t.0.join("typo")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--collect") && stderr(&o).contains("typo"), "{}", stderr(&o));
    assert!(!c.exists());
    t.done();
}

#[test]
fn shards_and_list_lines_through_gnu_parallel_collect_to_the_direct_run() {
    if !gnu_parallel() {
        return;
    }
    let t = Tmp::new("parallel");
    let file = write_sweep(&t.0, "six", SIX);
    let d = t.0.join("direct");
    let o = quadgait(&["sweep", s(&file), "--jobs", "2", "--out", s(&d)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Three shards, one command each, run by parallel.
    let shards: Vec<PathBuf> = (1..=3).map(|k| t.0.join(format!("shard_{k}"))).collect();
    let mut args: Vec<OsString> = vec![":::".into()];
    for (k, dir) in shards.iter().enumerate() {
        let words: Vec<OsString> =
            ["sweep", s(&file), "--shard", &format!("{}/3", k + 1), "--jobs", "1", "--out", s(dir)]
                .iter()
                .map(OsString::from)
                .collect();
        args.push(OsString::from(String::from_utf8(trial_command_line(&exe(), &words)).expect("utf8")));
    }
    let o = parallel(&args, None);
    assert!(o.status.success(), "parallel: {}", stderr(&o));
    // Each shard's results.csv has its own rows: trials i with i % 3 == k - 1.
    for (k, dir) in shards.iter().enumerate() {
        let names: Vec<String> = read_csv(dir).1.iter().map(|r| r[0].clone()).collect();
        assert_eq!(names, [format!("{k:03}"), format!("{:03}", k + 3)]);
    }
    let c = t.0.join("collected");
    let mut args = vec!["sweep", s(&file), "--out", s(&c), "--collect"];
    args.extend(shards.iter().map(|p| s(p)));
    let o = quadgait(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("collected 6 of 6 trials from 3 folder(s): 2 fell"), "{}", stdout(&o));
    assert_same_rows_but_wall(&d, &c);
    let (head, rows) = read_csv(&c);
    let status: Vec<&str> = rows.iter().map(|r| cell(&head, r, "exit_status")).collect();
    assert_eq!(status, ["0", "0", "1", "0", "0", "1"], "the 600 N shoves fall");
    // The plot is drawn from the same rows: the same image.
    assert!(std::fs::read(d.join("results.png")).expect("png") == std::fs::read(c.join("results.png")).expect("png"));
    // Two shards only: the third's trials (002, 005) are named and the exit is 1.
    let o = quadgait(&["sweep", s(&file), "--out", s(&t.0.join("part")), "--collect", s(&shards[0]), s(&shards[1])]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("2 of 6 trials not run") && stderr(&o).contains(": 002, 005"), "{}", stderr(&o));
    // The --list lines fed to parallel as they are; collected from their summaries alone.
    let l = t.0.join("listed");
    let o = quadgait(&["sweep", s(&file), "--list", "--out", s(&l)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = parallel(&[], Some(&stdout(&o)));
    assert_eq!(o.status.code(), Some(2), "parallel counts the two falls (exit 1) as failed jobs: {}", stderr(&o));
    let c2 = t.0.join("collected_list");
    let o = quadgait(&["sweep", s(&file), "--out", s(&c2), "--collect", s(&l)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_same_rows_but_wall(&d, &c2);
    t.done();
}

/// A folder for PATH holding `bash`, a few coreutils and `quadgait` (links), and no `srun`.
fn path_without_srun(dir: &Path) -> PathBuf {
    let bin_dir = dir.join("bin");
    std::fs::create_dir_all(&bin_dir).expect("mkdir");
    let path = std::env::var_os("PATH").unwrap_or_default();
    for tool in ["bash", "env", "mkdir", "cat", "ls", "dirname", "basename"] {
        if let Some(p) = std::env::split_paths(&path).map(|d| d.join(tool)).find(|p| p.is_file()) {
            std::os::unix::fs::symlink(p, bin_dir.join(tool)).expect("link tool");
        }
    }
    std::os::unix::fs::symlink(exe(), bin_dir.join("quadgait")).expect("link quadgait");
    bin_dir
}

/// Environment, arguments, and a word the script's error must hold.
type ScriptCase<'a> = (&'a [(&'a str, &'a str)], &'a [&'a str], &'a str);

fn slurm_script(path: &Path, vars: &[(&str, &str)], args: &[&str]) -> Output {
    Command::new(root().join("scripts/slurm-sweep.sh"))
        .args(args)
        .env_clear()
        .env("PATH", path)
        .envs(vars.iter().copied())
        .output()
        .expect("run slurm-sweep.sh")
}

#[test]
fn the_slurm_script_runs_its_shard_directly_without_srun() {
    let t = Tmp::new("slurm");
    let file = write_sweep(&t.0, "six", SIX);
    let out = t.0.join("out");
    let path = path_without_srun(&t.0);
    let task = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "3")];
    let mut vars = vec![("SWEEP", s(&file)), ("OUT", s(&out))];
    vars.extend(task);
    let o = slurm_script(&path, &vars, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Task 1 of 3 is shard 2/3: trials 001 and 004, in OUT/shard_1.
    let shard = out.join("shard_1");
    let names: Vec<String> = read_csv(&shard).1.iter().map(|r| r[0].clone()).collect();
    assert_eq!(names, ["001", "004"]);
    for i in 0..6 {
        assert_eq!(shard.join(format!("trials/{i:03}/summary.json")).is_file(), i % 3 == 1, "trial {i}");
    }
    assert!(stderr(&o).contains("--shard 2/3") && stderr(&o).contains("--jobs 1"), "{}", stderr(&o));
    // Missing or inconsistent variables: exit 2 with a line saying which.
    let cases: [ScriptCase; 5] = [
        (&[], &[], "SWEEP"),
        (&[], &["s.toml"], "OUT"),
        (&[("SLURM_ARRAY_TASK_COUNT", "3")], &["s.toml", "o"], "SLURM_ARRAY_TASK_ID"),
        (&[("SLURM_ARRAY_TASK_ID", "0")], &["s.toml", "o"], "SLURM_ARRAY_TASK_COUNT"),
        (&[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "3")], &["s.toml", "o"], "0-2"),
    ];
    for (vars, args, word) in cases {
        let o = slurm_script(&path, vars, args);
        assert_eq!(o.status.code(), Some(2), "{vars:?} {args:?}: {}", stderr(&o));
        assert!(stderr(&o).starts_with("slurm-sweep.sh: ") && stderr(&o).contains(word), "{}", stderr(&o));
    }
    // With srun on PATH the shard runs through it (a stand-in srun records its arguments); the
    // sweep and folder may be arguments instead of variables.
    let log = t.0.join("srun.log");
    let srun = path.join("srun");
    std::fs::write(&srun, format!("#!/bin/sh\nprintf '%s\\n' \"$@\" > '{}'\n", s(&log))).expect("srun");
    std::fs::set_permissions(&srun, std::os::unix::fs::PermissionsExt::from_mode(0o755)).expect("chmod");
    let mut vars = vec![("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_CPUS_PER_TASK", "4")];
    let exe = exe();
    vars.push(("QUADGAIT", s(&exe)));
    let o = slurm_script(&path, &vars, &[s(&file), s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let shard3 = format!("{}/shard_2", s(&out));
    let want = [
        "--ntasks=1",
        "--cpus-per-task=4",
        s(&exe),
        "sweep",
        s(&file),
        "--shard",
        "3/3",
        "--out",
        &shard3,
        "--jobs",
        "4",
    ];
    assert_eq!(std::fs::read_to_string(&log).expect("srun.log").lines().collect::<Vec<_>>(), want);
    // Collecting the one shard that ran: the others' trials are named.
    let o = quadgait(&["sweep", s(&file), "--collect", s(&shard), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains(": 000, 002, 003, 005"), "{}", stderr(&o));
    t.done();
}

#[test]
fn bad_shards_exit_2_with_one_line_and_write_nothing() {
    let t = Tmp::new("badshard");
    let file = write_sweep(&t.0, "six", SIX);
    let out = t.0.join("out");
    for bad in ["3/2", "0/3", "a/b", "1/0", "2", "", "-1/3", "1/3/4"] {
        for list in [false, true] {
            let mut args = vec!["sweep", s(&file), "--out", s(&out), "--shard", bad];
            if list {
                args.push("--list");
            }
            let o = quadgait(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            let e = stderr(&o);
            assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
            assert!(e.contains("--shard"), "{args:?}: {e}");
            assert_eq!(stdout(&o), "", "{args:?}");
            assert!(!out.exists(), "{args:?} wrote {}", out.display());
        }
    }
    // --collect runs nothing: it takes no --shard (nor --list, --jobs).
    let o = quadgait(&["sweep", s(&file), "--shard", "1/2", "--collect", s(&t.0)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    t.done();
}
