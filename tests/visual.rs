//! A trial's visual outputs through the real binary: `replay.html` and `snapshots.png` of a standing
//! trial and of a shove that topples it; the replay page in headless Chromium (skipped, saying so, only
//! when Chromium is not installed).

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use quadgait_dart::Robot;
use quadgait_viz::Image;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const MAX_REPLAY_BYTES: u64 = 5_000_000;
const SHOVE: [&str; 6] = ["--set", "push.start=2", "--set", "push.duration=0.25", "--set", "push.force=[0,900,0]"];

mod common;
use common::Tmp;

fn tmp(name: &str) -> Tmp {
    common::tmp("visual", name)
}

fn trial(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadgait"))
        .current_dir(ROOT)
        .args(["trial", "scenarios/stand.toml"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .stdin(Stdio::null())
        .output()
        .expect("run quadgait trial")
}

/// URDF links that have collision shapes: what the replay draws.
fn drawn_links() -> usize {
    let robot = Robot::builtin().expect("URDF");
    robot.links.iter().filter(|l| !l.shapes.is_empty()).count()
}

/// Pixels that differ between tiles `a` and `b` of the 3 x 2 grid, below the time label.
fn tile_difference(img: &Image, a: usize, b: usize) -> usize {
    let (tw, th) = (img.width / 3, img.height / 2);
    let origin = |k: usize| ((k % 3) * tw, (k / 3) * th);
    let ((ax, ay), (bx, by)) = (origin(a), origin(b));
    let mut n = 0;
    for y in 50..th - 1 {
        for x in 1..tw - 1 {
            if img.get(ax + x, ay + y) != img.get(bx + x, by + y) {
                n += 1;
            }
        }
    }
    n
}

fn check_outputs(out: &Path) -> Image {
    let html = out.join("replay.html");
    let size = std::fs::metadata(&html).unwrap_or_else(|e| panic!("{}: {e}", html.display())).len();
    assert!(size > 10_000 && size < MAX_REPLAY_BYTES, "replay.html is {size} bytes");
    let img = Image::read_png(&out.join("snapshots.png")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((img.width, img.height), (1200, 800));
    let v = img.luma_variance();
    assert!(v > 100.0, "snapshots.png luminance variance {v}: blank?");
    img
}

#[test]
fn standing_and_toppled_trials_write_a_replay_and_snapshots_that_show_it() {
    let dir = tmp("trials");
    let (stand, shove) = (dir.0.join("stand"), dir.0.join("shove"));
    let o = trial(&stand, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let img = check_outputs(&stand);
    // standing still: the first and last tiles are the same picture
    let same = tile_difference(&img, 0, 5);
    eprintln!("stand: {same} px differ");
    assert!(same < 1500, "a standing robot changed {same} px between the first and last snapshot");

    let o = trial(&shove, &SHOVE);
    assert_eq!(o.status.code(), Some(1), "the shove should topple it: {}", String::from_utf8_lossy(&o.stdout));
    let img = check_outputs(&shove);
    // fallen: the last tile looks nothing like the first
    let moved = tile_difference(&img, 0, 5);
    eprintln!("shove: {moved} px differ");
    assert!(moved > 5_000, "only {moved} px differ between standing and fallen snapshots");
    // the red FELL label is in the last tile's top row, not in the first's
    let red = |k: usize| {
        let (x0, y0) = ((k % 3) * 400, (k / 3) * 400);
        (y0..y0 + 45)
            .flat_map(|y| (x0..x0 + 400).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get(x, y).is_some_and(|p| p[0] > 180 && p[1] < 60 && p[2] < 60))
            .count()
    };
    assert!(red(5) > 30 && red(0) == 0, "FELL label: {} red px in the last tile, {} in the first", red(5), red(0));
    // 20 s at the 0.01 s MPC tick: 2000 ticks and the final state
    for (d, frames) in [(&stand, Some(2001)), (&shove, None)] {
        if let Some(p) = page_problems(&d.join("replay.html"), &dir.0, frames) {
            assert!(p.is_empty(), "{}: {p:#?}", d.display());
        }
    }
}

#[test]
fn a_long_trial_replay_is_thinned_to_stay_under_5_mb() {
    // 60 s at the 0.01 s tick is 6001 frames of 7 f32 per drawn link: ~3.7 MB of poses, ~4.9 MB in
    // base64 before the CoM, the ZMP and the page itself
    let dir = tmp("long");
    let out = dir.0.join("long");
    let o = trial(&out, &["--set", "trial.duration=60"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = 6001 * drawn_links() * 28;
    assert!(whole > quadgait::replay::MAX_POSE_BYTES, "the case does not exercise thinning ({whole} bytes)");
    check_outputs(&out);
    // the design bound: at most MAX_POSE_BYTES of poses, 4/3 of that in base64, plus < 0.5 MB of the rest
    let size = std::fs::metadata(out.join("replay.html")).expect("replay").len() as f64;
    let bound = quadgait::replay::MAX_POSE_BYTES as f64 * 4.0 / 3.0 + 0.5e6;
    assert!(size < bound, "replay.html {size} bytes above the thinning bound {bound}");
}

/// Loads `page` in headless Chromium (`--dump-dom`) and returns what is wrong with it (empty: nothing);
/// `None` when Chromium is not installed. Kills the browser (by its pid) after 120 s.
fn page_problems(page: &Path, scratch: &Path, frames: Option<usize>) -> Option<Vec<String>> {
    let chrome = quadgait_viz::chromium_for_test(&format!("replay page {}", page.display()))?;
    let profile = scratch.join(format!(
        "profile-{}",
        page.parent().and_then(Path::file_name).map(|n| n.to_string_lossy().to_string()).unwrap_or_default()
    ));
    let child = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=4000",
            "--window-size=1000,700",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start chromium");
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let watchdog = std::thread::spawn(move || {
        if rx.recv_timeout(Duration::from_secs(120)).is_err() {
            let _ = Command::new("kill").arg("-9").arg(id.to_string()).status();
        }
    });
    let start = Instant::now();
    let out = child.wait_with_output().expect("wait chromium");
    let _ = tx.send(());
    let _ = watchdog.join();
    eprintln!("chromium took {:.1} s on {}", start.elapsed().as_secs_f64(), page.display());
    let dom = String::from_utf8_lossy(&out.stdout);
    let err = String::from_utf8_lossy(&out.stderr);
    let mut problems: Vec<String> = err
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .filter(|l| !l.contains("GL Driver Message"))
        .map(str::to_string)
        .collect();
    if !dom.contains("<body data-status=\"ok\"") {
        problems.push(format!("page status not ok: {}", dom.chars().take(300).collect::<String>()));
    }
    if !dom.contains("<div id=\"errors\"></div>") {
        problems.push("errors recorded in the page".into());
    }
    let want = match frames {
        Some(n) => format!("rendered webgl frames={n} links={}", drawn_links()),
        None => "rendered webgl frames=".to_string(),
    };
    if !dom.contains(&want) || !dom.contains(&format!("links={}", drawn_links())) {
        let tag = "<div id=\"status\">";
        let status = dom.find(tag).map(|i| dom[i + tag.len()..].split('<').next().unwrap_or("")).unwrap_or("");
        problems.push(format!("status {status:?}, expected a WebGL render with {want}"));
    }
    Some(problems)
}
