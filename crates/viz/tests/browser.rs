//! The replay page in a real headless Chromium: loads without errors, draws with WebGL (SwiftShader), and
//! falls back to a 2D top view when WebGL is refused. Skips, saying so, only if Chromium is not installed and `CI` is not set.

mod common;

use common::{distinct_colours, luma_variance, read_png, tmp_dir};
use quadgait_viz::{demo, write_replay_html};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs Chromium headless on `url` with `extra` arguments; returns (stdout, stderr). Kills it after 120 s.
fn run(chrome: &Path, profile: &Path, url: &str, extra: &[&str]) -> (String, String) {
    // one browser at a time: the machine is small and shared
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = ONE.lock().unwrap_or_else(|e| e.into_inner());
    let mut cmd = Command::new(chrome);
    cmd.args([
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
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(url)
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    let child = cmd.spawn().expect("start chromium");
    let id = child.id();
    let start = Instant::now();
    // a watchdog thread kills this one child (by its pid) if it hangs
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    let watchdog = std::thread::spawn(move || {
        if rx.recv_timeout(Duration::from_secs(120)).is_err() {
            let _ = Command::new("kill").arg("-9").arg(id.to_string()).status();
        }
    });
    let out = child.wait_with_output().expect("wait chromium");
    let _ = tx.send(());
    let _ = watchdog.join();
    eprintln!("chromium {:?} took {:.1} s", extra, start.elapsed().as_secs_f64());
    (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Console lines Chromium logged for the page, minus the GPU driver's performance notes (software GL
/// reads pixels back for the headless compositor: not the page's doing).
fn page_console_problems(stderr: &str) -> Vec<String> {
    stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .filter(|l| !l.contains("GL Driver Message"))
        .map(str::to_string)
        .collect()
}

fn status(dom: &str) -> String {
    let tag = "<div id=\"status\">";
    match dom.find(tag) {
        Some(i) => dom[i + tag.len()..].split('<').next().unwrap_or("").to_string(),
        None => String::new(),
    }
}

#[test]
fn replay_page_loads_in_headless_chromium_without_errors_and_draws() {
    let Some(chrome) = quadgait_viz::chromium_for_test(module_path!()) else {
        return;
    };
    let dir = tmp_dir("browser");
    let page = dir.join("replay.html");
    write_replay_html(&page, &demo::trial(20.0, 0.01, true, true)).expect("write page");
    let url = format!("file://{}", page.display());

    for (mode, url, expect) in
        [("webgl", url.clone(), "rendered webgl"), ("fallback", format!("{url}#nowebgl"), "rendered 2d-fallback")]
    {
        let profile = dir.join(format!("profile-{mode}"));
        let (dom, err) = run(&chrome, &profile, &url, &["--dump-dom"]);
        assert!(
            dom.contains("<body data-status=\"ok\""),
            "{mode}: page status not ok; status {:?}\n{}",
            status(&dom),
            err
        );
        assert!(status(&dom).starts_with(expect), "{mode}: status {:?}", status(&dom));
        assert!(dom.contains("<div id=\"errors\"></div>"), "{mode}: errors recorded in the page");
        assert!(!dom.contains("<title>ERROR"), "{mode}: error in title");
        let problems = page_console_problems(&err);
        assert!(problems.is_empty(), "{mode}: console messages: {problems:#?}");

        let shot = dir.join(format!("{mode}.png"));
        let (_, err) = run(&chrome, &profile, &url, &[&format!("--screenshot={}", shot.display())]);
        let problems = page_console_problems(&err);
        assert!(problems.is_empty(), "{mode} screenshot: console messages: {problems:#?}");
        let img = read_png(&shot);
        assert_eq!((img.width, img.height), (1000, 700));
        // the view canvas starts below the 38 px tool bar
        let v = luma_variance(&img, 0, 60, 1000, 650);
        assert!(v > 30.0, "{mode}: canvas luminance variance {v}: blank?");
        assert!(distinct_colours(&img) > 50, "{mode}: too few colours");
        eprintln!("{mode}: status {:?}, canvas variance {v:.0}", status(&dom));
    }
}

fn element_text<'a>(dom: &'a str, open: &str) -> &'a str {
    match dom.find(open) {
        Some(i) => dom[i + open.len()..].split('<').next().unwrap_or(""),
        None => "",
    }
}

#[test]
fn replay_page_opens_at_the_time_in_the_address_and_shows_the_fall() {
    let Some(chrome) = quadgait_viz::chromium_for_test(module_path!()) else {
        return;
    };
    let dir = tmp_dir("browser-time");
    let page = dir.join("replay.html");
    let d = demo::trial(10.0, 0.01, false, true); // falls at 7 s
    write_replay_html(&page, &d).expect("write page");
    let mut shots = Vec::new();
    for (t, label, fell) in [(0.505, "t = 0.50 s / 10.00 s", false), (9.505, "t = 9.50 s / 10.00 s", true)] {
        let url = format!("file://{}#t={t}", page.display());
        let profile = dir.join(format!("profile-{t}"));
        let (dom, err) = run(&chrome, &profile, &url, &["--dump-dom"]);
        assert!(dom.contains("<body data-status=\"ok\""), "t={t}: status {:?}\n{err}", status(&dom));
        assert_eq!(element_text(&dom, "<span id=\"time\">"), label, "t={t}");
        // paused: the button offers Play
        assert_eq!(element_text(&dom, "<button id=\"play\">"), "Play");
        let fell_shown = dom.contains("<span id=\"fell\" style=\"display: inline;\">FELL at 7.00 s");
        assert_eq!(fell_shown, fell, "t={t}: FELL badge shown {fell_shown}");
        let shot = dir.join(format!("t{t}.png"));
        run(&chrome, &profile, &url, &[&format!("--screenshot={}", shot.display())]);
        shots.push(read_png(&shot));
    }
    // the two instants look different in the canvas (standing vs lying)
    let (a, b) = (&shots[0], &shots[1]);
    let differ =
        (60..650).flat_map(|y| (0..1000).map(move |x| (x, y))).filter(|&(x, y)| a.px(x, y) != b.px(x, y)).count();
    assert!(differ > 5000, "only {differ} px differ between t = 0.5 s and t = 9.5 s");
}

#[test]
fn replay_page_with_one_frame_no_footholds_no_zmp_loads_without_errors() {
    let Some(chrome) = quadgait_viz::chromium_for_test(module_path!()) else {
        return;
    };
    let dir = tmp_dir("browser-min");
    let mut d = demo::trial(0.0, 0.01, false, false);
    d.frames.truncate(1);
    d.frames[0].zmp = None;
    d.footholds.clear();
    assert_eq!(d.frames.len(), 1);
    let page = dir.join("min.html");
    write_replay_html(&page, &d).expect("write page");
    let (dom, err) = run(&chrome, &dir.join("profile"), &format!("file://{}", page.display()), &["--dump-dom"]);
    assert!(dom.contains("<body data-status=\"ok\""), "status {:?}\n{err}", status(&dom));
    assert!(status(&dom).starts_with("rendered webgl frames=1 "), "status {:?}", status(&dom));
    let problems = page_console_problems(&err);
    assert!(problems.is_empty(), "console messages: {problems:#?}");
}

#[test]
fn replay_page_draws_the_command_path_and_turned_footholds_in_both_renderers() {
    let Some(chrome) = quadgait_viz::chromium_for_test(module_path!()) else {
        return;
    };
    let dir = tmp_dir("browser-command");
    let plain = demo::trial(6.0, 0.01, false, false);
    let mut steered = plain.clone();
    // the commanded path turns away to the left of the walked line; the footholds are turned by 0.4 rad
    steered.command_path = (0..=600).map(|k| demo::arc_pose(0.01 * f64::from(k), 0.15)).collect();
    for f in &mut steered.footholds {
        f.yaw = 0.4;
    }
    let (a, b) = (dir.join("plain.html"), dir.join("steered.html"));
    write_replay_html(&a, &plain).expect("write page");
    write_replay_html(&b, &steered).expect("write page");
    for (mode, hash, expect) in
        [("webgl", "#t=3", "rendered webgl"), ("fallback", "#t=3&nowebgl", "rendered 2d-fallback")]
    {
        let url = |p: &Path| format!("file://{}{hash}", p.display());
        let profile = dir.join(format!("profile-{mode}"));
        let (dom, err) = run(&chrome, &profile, &url(&b), &["--dump-dom"]);
        assert!(dom.contains("<body data-status=\"ok\""), "{mode}: status {:?}\n{err}", status(&dom));
        assert!(status(&dom).starts_with(expect), "{mode}: status {:?}", status(&dom));
        assert!(dom.contains("commanded path</div>"), "{mode}: no legend entry for the commanded path");
        let problems = page_console_problems(&err);
        assert!(problems.is_empty(), "{mode}: console messages: {problems:#?}");
        let (plain_dom, _) = run(&chrome, &profile, &url(&a), &["--dump-dom"]);
        // (the script itself holds the words: look for them closing the legend)
        assert!(!plain_dom.contains("commanded path</div>"), "{mode}: legend entry without a command path");
        let mut shots = Vec::new();
        for (name, page) in [("plain", &a), ("steered", &b)] {
            let shot = dir.join(format!("{mode}-{name}.png"));
            run(&chrome, &profile, &url(page), &[&format!("--screenshot={}", shot.display())]);
            shots.push(read_png(&shot));
        }
        let (p, s) = (&shots[0], &shots[1]);
        let differ =
            (60..650).flat_map(|y| (0..1000).map(move |x| (x, y))).filter(|&(x, y)| p.px(x, y) != s.px(x, y)).count();
        // teal-ish pixels (the path's colour, also blended into the ground by anti-aliasing): green and blue
        // alike and well above red; no leg, body, ground or trace colour is
        let teal = |img: &common::Rgb| {
            img.data
                .chunks(3)
                .filter(|c| {
                    let [r, g, b] = [c[0], c[1], c[2]].map(i32::from);
                    g > r + 50 && b > r + 50 && (g - b).abs() < 25
                })
                .count()
        };
        eprintln!("{mode}: {differ} px differ, teal px {} plain, {} steered", teal(p), teal(s));
        assert!(differ > 300, "{mode}: only {differ} px differ with the command path and turned footholds");
        assert!(teal(s) > 100 && teal(p) < 10, "{mode}: teal px {} plain, {} steered", teal(p), teal(s));
    }
}

#[test]
fn replay_script_uses_the_same_pose_and_rpy_conventions_as_rust() {
    let Some(chrome) = quadgait_viz::chromium_for_test(module_path!()) else {
        return;
    };
    use quadgait_viz::{quat_to_matrix, rpy_to_matrix};
    let dir = tmp_dir("browser-selftest");
    // fallen (rolled base, pitched legs) and every primitive given its own non-trivial origin rotation
    let mut d = demo::trial(3.0, 0.01, false, true);
    for (i, l) in d.robot.links.iter_mut().enumerate() {
        for c in &mut l.collisions {
            c.rpy = [0.3 + 0.1 * i as f64, -0.5 + 0.05 * i as f64, 1.1 - 0.2 * i as f64];
            c.xyz = [0.01 * i as f64, -0.02, 0.03];
        }
    }
    let page = dir.join("selftest.html");
    write_replay_html(&page, &d).expect("write page");
    let url = format!("file://{}#selftest", page.display());
    let (dom, err) = run(&chrome, &dir.join("profile"), &url, &["--dump-dom"]);
    assert!(dom.contains("<body data-status=\"ok\""), "status {:?}\n{err}", status(&dom));
    let json = element_text(&dom, "<pre id=\"selftest\" style=\"display: none;\">");
    let got: serde_json::Value = serde_json::from_str(json).unwrap_or_else(|e| panic!("selftest JSON {json:?}: {e}"));
    let got = got.as_array().expect("array");
    let last = d.frames.last().expect("frames");
    let mut k = 0;
    let mv = |m: &[[f64; 3]; 3], v: [f64; 3]| [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2]);
    for (l, pose) in d.robot.links.iter().zip(&last.poses) {
        let rq = quat_to_matrix(pose.rotation.map(f64::from));
        let p = pose.position.map(f64::from);
        for c in &l.collisions {
            let rr = rpy_to_matrix(c.rpy);
            let o = mv(&rq, c.xyz);
            let expect = [
                ("origin", [o[0] + p[0], o[1] + p[1], o[2] + p[2]]),
                ("xAxis", mv(&rq, [rr[0][0], rr[1][0], rr[2][0]])),
                ("zAxis", mv(&rq, [rr[0][2], rr[1][2], rr[2][2]])),
            ];
            for (key, e) in expect {
                for a in 0..3 {
                    let g = got[k][key][a].as_f64().expect("number");
                    assert!((g - e[a]).abs() < 1e-4, "link {} {key}[{a}]: page {g}, rust {}", l.name, e[a]);
                }
            }
            k += 1;
        }
    }
    assert_eq!(k, got.len());
}

#[test]
fn replay_page_draws_the_terrain_in_both_renderers_and_a_flat_page_none() {
    let Some(chrome) = quadgait_viz::chromium_for_test(module_path!()) else {
        return;
    };
    let dir = tmp_dir("browser-terrain");
    let flat = demo::trial(6.0, 0.01, false, false);
    let rough = quadgait_viz::ReplayData { terrain: demo::terrain(), ..flat.clone() };
    let (a, b) = (dir.join("flat.html"), dir.join("terrain.html"));
    write_replay_html(&a, &flat).expect("write page");
    write_replay_html(&b, &rough).expect("write page");
    // sand-coloured pixels: the terrain colour scaled by the shading (plus a little specular white)
    let [tr, tg, tb] = quadgait_viz::TERRAIN_COLOUR.map(f64::from);
    let sand = |img: &common::Rgb| {
        img.data
            .chunks(3)
            .filter(|c| {
                let [r, g, b] = [c[0], c[1], c[2]].map(f64::from);
                r > 60.0 && (g - r * tg / tr).abs() < 12.0 && (b - r * tb / tr).abs() < 12.0
            })
            .count()
    };
    for (mode, hash, expect) in
        [("webgl", "#t=3", "rendered webgl"), ("fallback", "#t=3&nowebgl", "rendered 2d-fallback")]
    {
        let url = |p: &Path| format!("file://{}{hash}", p.display());
        let profile = dir.join(format!("profile-{mode}"));
        let mut shots = Vec::new();
        for (name, page, legend) in [("flat", &a, false), ("terrain", &b, true)] {
            let (dom, err) = run(&chrome, &profile, &url(page), &["--dump-dom"]);
            assert!(dom.contains("<body data-status=\"ok\""), "{mode} {name}: status {:?}\n{err}", status(&dom));
            assert!(status(&dom).starts_with(expect), "{mode} {name}: status {:?}", status(&dom));
            let problems = page_console_problems(&err);
            assert!(problems.is_empty(), "{mode} {name}: console messages: {problems:#?}");
            // (the script holds the word: look for it closing the legend)
            assert_eq!(dom.contains("terrain</div>"), legend, "{mode} {name}: legend entry for the terrain");
            let shot = dir.join(format!("{mode}-{name}.png"));
            run(&chrome, &profile, &url(page), &[&format!("--screenshot={}", shot.display())]);
            shots.push(read_png(&shot));
        }
        // (anti-aliased edges of the orange leg over the grey ground blend to a few sand-like pixels)
        let (f, t) = (sand(&shots[0]), sand(&shots[1]));
        eprintln!("{mode}: sand px {f} flat, {t} terrain");
        assert!(t > 3000 && f < 500, "{mode}: sand px {f} flat, {t} terrain");
    }
}
