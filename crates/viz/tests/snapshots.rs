//! Software-rendered snapshots: size, contents, a fallen robot, bad input.

mod common;

use common::{luma_variance, read_png, tmp_dir};
use quadgait_viz::{demo, render_frame, render_snapshots, Camera, Image, Pose, ReplayData, VizError};

fn without_robot(d: &ReplayData) -> ReplayData {
    let mut e = d.clone();
    for l in &mut e.robot.links {
        l.collisions.clear();
    }
    e
}

/// Screen position by the camera convention documented on [`Camera`] (computed here independently).
fn project(cam: &Camera, w: usize, h: usize, p: [f64; 3]) -> (usize, usize) {
    let (se, ce) = cam.elevation.sin_cos();
    let (sa, ca) = cam.azimuth.sin_cos();
    let f = [-ce * ca, -ce * sa, -se];
    let r = {
        let c = [f[1], -f[0], 0.0]; // f x z
        let n = (c[0] * c[0] + c[1] * c[1]).sqrt();
        [c[0] / n, c[1] / n, 0.0]
    };
    let u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    let d = [p[0] - cam.target[0], p[1] - cam.target[1], p[2] - cam.target[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let x = 0.5 * w as f64 + cam.px_per_m * dot(d, r);
    let y = 0.5 * h as f64 - cam.px_per_m * dot(d, u);
    (x as usize, y as usize)
}

/// Blue over red of a pixel: the body's slate grey (150, 160, 175) is bluish (> 1.1); the ground greys
/// (200, 204, 196), (186, 190, 182) and their shadows are not (< 1).
fn blue_over_red(p: [u8; 3]) -> f64 {
    f64::from(p[2]) / f64::from(p[0]).max(1.0)
}

/// Rows of pixels that differ from the robot-less render; returns the topmost such row.
fn top_robot_row(with: &Image, without: &Image) -> Option<usize> {
    (0..with.height).find(|&y| (0..with.width).any(|x| with.get(x, y) != without.get(x, y)))
}

#[test]
fn snapshots_png_has_expected_size_and_is_not_blank() {
    let d = demo::trial(6.0, 0.01, false, false);
    let dir = tmp_dir("snap");
    let p = dir.join("snapshots.png");
    render_snapshots(&p, &d, 3, 2, 900, 500).expect("render");
    let img = read_png(&p);
    assert_eq!((img.width, img.height), (900, 500));
    let v = luma_variance(&img, 0, 0, 900, 500);
    assert!(v > 50.0, "luminance variance {v} too small: blank image?");
    // every one of the six tiles carries content, not only the first
    for s in 0..6 {
        let (x0, y0) = ((s % 3) * 300, (s / 3) * 250);
        let v = luma_variance(&img, x0, y0, x0 + 300, y0 + 250);
        assert!(v > 20.0, "tile {s} variance {v}");
    }
}

#[test]
fn robot_pixels_differ_from_ground() {
    let d = demo::trial(4.0, 0.01, false, false);
    let (w, h) = (400, 300);
    let cam = Camera::fit(&d, w, h);
    let with = render_frame(&d, 0, &cam, w, h).expect("render");
    let without = render_frame(&without_robot(&d), 0, &cam, w, h).expect("render");
    // the base centre at t = 0 is at (0, 0, BODY_Z): it must show the body, bluish grey
    let (x, y) = project(&cam, w, h, [0.0, 0.0, demo::BODY_Z]);
    let body = with.get(x, y).expect("base centre inside the image");
    let ground = without.get(x, y).expect("inside");
    assert!(blue_over_red(body) > 1.08, "pixel {body:?} at the base is not the body colour");
    assert!(blue_over_red(ground) < 1.0, "pixel {ground:?} without robot is not ground");
    // the robot covers a fair area: at least 0.3 % of the image differs
    let differ = (0..w * h).filter(|i| with.get(i % w, i / w) != without.get(i % w, i / w)).count();
    assert!(differ * 1000 > 3 * w * h, "only {differ} robot pixels");
}

#[test]
fn time_label_is_printed_and_changes() {
    let d = demo::trial(4.0, 0.01, false, false);
    let cam = Camera::fit(&d, 300, 240);
    let a = render_frame(&d, 0, &cam, 300, 240).expect("render");
    let b = render_frame(&d, d.frames.len() - 1, &cam, 300, 240).expect("render");
    // label colour (10, 10, 10) in the top-left band; the band differs between t = 0 and t = 4
    let dark = |img: &Image| {
        (0..120)
            .flat_map(|x| (0..20).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get(x, y) == Some([10, 10, 10]))
            .count()
    };
    assert!(dark(&a) > 30, "no label text");
    let diff = (0..120).flat_map(|x| (0..20).map(move |y| (x, y))).filter(|&(x, y)| a.get(x, y) != b.get(x, y)).count();
    assert!(diff > 10, "label did not change with time");
}

#[test]
fn fallen_log_renders_differently_and_lower() {
    let stand = demo::trial(6.0, 0.01, false, false);
    let fall = demo::trial(6.0, 0.01, false, true);
    let last = stand.frames.len() - 1;
    // a near-horizontal side view from -y: screen up is almost world z
    let cam = Camera {
        target: [0.6, 0.0, 0.25],
        azimuth: (-90.0f64).to_radians(),
        elevation: 5.0f64.to_radians(),
        px_per_m: 300.0,
    };
    let (w, h) = (600, 300);
    let s = render_frame(&stand, last, &cam, w, h).expect("render");
    let f = render_frame(&fall, last, &cam, w, h).expect("render");
    // each compared with its own robot-less render (same CoM trace, same labels)
    let empty_s = render_frame(&without_robot(&stand), last, &cam, w, h).expect("render");
    let empty_f = render_frame(&without_robot(&fall), last, &cam, w, h).expect("render");
    let differ = (0..w * h).filter(|i| s.get(i % w, i / w) != f.get(i % w, i / w)).count();
    assert!(differ > 2000, "fallen and standing renders differ in only {differ} px");
    let (ts, tf) = (
        top_robot_row(&s, &empty_s).expect("standing robot visible"),
        top_robot_row(&f, &empty_f).expect("fallen robot visible"),
    );
    // Screen height of a point = z cos 5deg + y sin 5deg. Standing top: base top z = 0.45 + 0.075 at
    // y = 0.15 -> 0.536 m. Fallen (rolled 90 deg about x, base at z = 0.15): the left hips rise to
    // z = 0.15 + 0.2, the legs (r 0.035) now point along +y up to y = 0.07 + 0.44 -> about 0.43 m.
    // So the fallen top is about 0.11 m (33 px) lower; require 0.08 m.
    let drop_px = tf as f64 - ts as f64;
    eprintln!("standing top row {ts}, fallen top row {tf}, drop {drop_px} px");
    assert!(drop_px > 0.08 * cam.px_per_m, "fallen top only {drop_px} px lower than standing");
    // and the FELL label in red appears on the fallen frame only
    let red = |img: &Image| {
        (0..w).flat_map(|x| (0..30).map(move |y| (x, y))).filter(|&(x, y)| img.get(x, y) == Some([210, 0, 0])).count()
    };
    assert!(red(&f) > 20 && red(&s) == 0, "FELL label: fallen {} px, standing {} px", red(&f), red(&s));
}

#[test]
fn bad_input_is_rejected_not_panicking() {
    let good = demo::trial(1.0, 0.01, false, false);
    let dir = tmp_dir("bad");
    let p = dir.join("x.png");
    let mut nan = good.clone();
    nan.frames[3].poses[0] = Pose::at([f32::NAN, 0.0, 0.0]);
    let mut zero_q = good.clone();
    zero_q.frames[3].poses[1].rotation = [0.0; 4];
    let mut short = good.clone();
    short.frames[2].poses.pop();
    let mut none = good.clone();
    none.frames.clear();
    let mut back = good.clone();
    back.frames[5].t = -1.0;
    for (what, d) in [
        ("nan", nan),
        ("zero quaternion", zero_q),
        ("missing pose", short),
        ("no frames", none),
        ("time going back", back),
    ] {
        let r = render_snapshots(&p, &d, 3, 2, 600, 400);
        assert!(matches!(r, Err(VizError::Invalid { .. })), "{what}: {r:?}");
        let r = quadgait_viz::write_replay_html(dir.join("x.html"), &d);
        assert!(matches!(r, Err(VizError::Invalid { .. })), "{what}: {r:?}");
    }
    for (c, r, w, h) in [(0, 2, 600, 400), (3, 2, 30, 400), (3, 2, 600, 100_000)] {
        let res = render_snapshots(&p, &good, c, r, w, h);
        assert!(matches!(res, Err(VizError::Invalid { .. })), "grid {c}x{r} {w}x{h}: {res:?}");
    }
    let r = render_snapshots("/nonexistent-dir/x.png", &good, 1, 1, 64, 64);
    assert!(matches!(r, Err(VizError::Io { .. })), "{r:?}");
}

#[test]
fn fitted_camera_keeps_the_whole_path_in_view() {
    // 20 s at 0.1 m/s: 2 m of travel, and a fall at the end
    let d = demo::trial(20.0, 0.01, true, true);
    let (w, h) = (400, 300);
    let cam = Camera::fit(&d, w, h);
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (usize::MAX, 0, usize::MAX, 0);
    for f in &d.frames {
        for p in &f.poses {
            let (x, y) = project(&cam, w, h, p.position.map(f64::from));
            assert!(x < w && y < h, "link origin at t = {} projects to ({x}, {y}) outside {w}x{h}", f.t);
            (xmin, xmax, ymin, ymax) = (xmin.min(x), xmax.max(x), ymin.min(y), ymax.max(y));
        }
    }
    // and the fit is tight: the link origins span at least half of the limiting dimension
    assert!(xmax - xmin > w / 2 || ymax - ymin > h / 2, "path spans only {}x{} px", xmax - xmin, ymax - ymin);
}

#[test]
fn extreme_but_finite_values_do_not_panic() {
    let dir = tmp_dir("extreme");
    let base = demo::trial(0.5, 0.01, false, false);
    let mut far = base.clone();
    far.frames[10].poses[0].position = [1e30, -1e30, 1e30];
    let mut huge_com = base.clone();
    huge_com.frames[3].com = [1e300, -1e300, 1e300];
    let mut tiny = base.clone();
    for l in &mut tiny.robot.links {
        for c in &mut l.collisions {
            c.shape = quadgait_viz::Shape::Sphere { radius: 1e-300 };
        }
    }
    for (what, d) in [("far link", far), ("huge CoM", huge_com), ("tiny shapes", tiny)] {
        // any outcome but a panic is acceptable; an image, if made, has the asked size
        let r = std::panic::catch_unwind(|| quadgait_viz::snapshot_image(&d, 3, 2, 300, 200));
        match r {
            Ok(Ok(img)) => assert_eq!((img.width, img.height), (300, 200), "{what}"),
            Ok(Err(e)) => eprintln!("{what}: rejected: {e}"),
            Err(_) => panic!("{what}: panicked"),
        }
        let _ = render_snapshots(dir.join("x.png"), &d, 1, 1, 64, 64);
    }
}

#[test]
fn command_path_and_turned_footholds_show_in_a_frame() {
    use quadgait_viz::COMMAND_PATH_COLOUR;
    let mut d = without_robot(&demo::trial(4.0, 0.01, false, false));
    for f in &mut d.footholds {
        f.side = 0.08;
    }
    let (w, h) = (400, 300);
    let cam = Camera::fit(&d, w, h);
    let last = d.frames.len() - 1;
    let plain = render_frame(&d, last, &cam, w, h).expect("render");
    // the commanded path: 0.1 m to the right of the walked line, turning slowly
    let mut steered = d.clone();
    steered.command_path = (0..=40).map(|k| [0.01 * f64::from(k), -0.1 - 0.001 * f64::from(k), 0.1]).collect();
    let with = render_frame(&steered, last, &cam, w, h).expect("render");
    let teal = |img: &Image| img.data.chunks(3).filter(|c| c == &COMMAND_PATH_COLOUR).count();
    assert_eq!(teal(&plain), 0);
    // 0.4 m of path (about 0.4 * px_per_m px) and two heading marks
    let expect = 0.4 * cam.px_per_m;
    assert!(teal(&with) as f64 > 0.7 * expect, "{} teal px, about {expect:.0} expected", teal(&with));
    // the same camera and data but footholds turned by 45 deg: their squares change
    let mut turned = d.clone();
    for f in &mut turned.footholds {
        f.yaw = std::f64::consts::FRAC_PI_4;
    }
    let t = render_frame(&turned, last, &cam, w, h).expect("render");
    let differ = (0..w * h).filter(|i| plain.get(i % w, i / w) != t.get(i % w, i / w)).count();
    assert!(differ > 100, "turned footholds changed only {differ} px");
}
