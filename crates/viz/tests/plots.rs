//! Plots: written, right size, not blank, text drawn, bad input rejected.

mod common;

use common::{distinct_colours, luma_variance, read_png, tmp_dir, Rgb};
use quadgait_viz::{demo, plot_plan_time, plot_plan_xy, plot_sweep, SweepPlot, SweepPoint, VizError};

fn check_plot(img: &Rgb) {
    assert_eq!((img.width, img.height), (1000, 800));
    let v = luma_variance(img, 0, 0, img.width, img.height);
    assert!(v > 100.0, "variance {v}: blank plot?");
    assert!(distinct_colours(img) > 8, "too few colours");
}

/// Pixels that differ between two images in the rows [y0, y1).
fn diff_rows(a: &Rgb, b: &Rgb, y0: usize, y1: usize) -> usize {
    (y0..y1).flat_map(|y| (0..a.width).map(move |x| (x, y))).filter(|&(x, y)| a.px(x, y) != b.px(x, y)).count()
}

fn sweep(keys: usize) -> SweepPlot {
    let mut points = Vec::new();
    for i in 0..5 {
        for j in 0..(if keys == 2 { 4 } else { 1 }) {
            let a = 0.05 + 0.03 * f64::from(i);
            let mut values = vec![a];
            if keys == 2 {
                values.push(0.5 + 0.1 * f64::from(j));
            }
            points.push(SweepPoint { values, distance: 10.0 * a, fell: i >= 3 });
        }
    }
    SweepPlot {
        title: "sweep".into(),
        keys: ["step length [m]", "step time [s]"].iter().take(keys).map(|s| s.to_string()).collect(),
        points,
    }
}

#[test]
fn plan_plots_are_written_and_not_blank() {
    let dir = tmp_dir("plan");
    let plan = demo::plan(4.0, 0.01);
    plot_plan_xy(dir.join("xy.png"), &plan).expect("xy plot");
    plot_plan_time(dir.join("t.png"), &plan).expect("time plot");
    check_plot(&read_png(&dir.join("xy.png")));
    check_plot(&read_png(&dir.join("t.png")));
}

#[test]
fn replaced_footholds_are_outlined_in_black() {
    let dir = tmp_dir("replaced");
    let plan = demo::plan(4.0, 0.01);
    let mut marked = plan.clone();
    marked.replaced = plan.footholds.iter().skip(6).take(2).cloned().collect();
    assert_eq!(marked.replaced.len(), 2);
    plot_plan_xy(dir.join("plain.png"), &plan).expect("plain");
    plot_plan_xy(dir.join("marked.png"), &marked).expect("marked");
    let (a, b) = (read_png(&dir.join("plain.png")), read_png(&dir.join("marked.png")));
    check_plot(&b);
    let black = |img: &Rgb| img.data.chunks(3).filter(|c| c == &[0, 0, 0]).count();
    // two outlines and a legend entry add black pixels
    assert!(black(&b) > black(&a) + 40, "black px: {} marked vs {} plain", black(&b), black(&a));
    // the data area (below the 40 px title) changed
    assert!(diff_rows(&a, &b, 40, 800) > 40);
}

#[test]
fn sweep_plots_for_one_and_two_keys_are_written_and_not_blank() {
    let dir = tmp_dir("sweep");
    plot_sweep(dir.join("s1.png"), &sweep(1)).expect("1 key");
    plot_sweep(dir.join("s2.png"), &sweep(2)).expect("2 keys");
    let (a, b) = (read_png(&dir.join("s1.png")), read_png(&dir.join("s2.png")));
    check_plot(&a);
    check_plot(&b);
    // fell is drawn red (255, 0, 0) and survived green (30, 150, 60), both present
    for img in [&a, &b] {
        let red = img.data.chunks(3).filter(|c| c == &[255, 0, 0]).count();
        let green = img.data.chunks(3).filter(|c| c == &[30, 150, 60]).count();
        assert!(red > 20 && green > 20, "red {red}, green {green}");
    }
}

#[test]
fn plot_text_renders_with_the_font() {
    // same plot with and without a caption: only if the font works do the caption rows differ
    let dir = tmp_dir("font");
    let mut plan = demo::plan(2.0, 0.01);
    plan.title = String::new();
    plot_plan_time(dir.join("a.png"), &plan).expect("plot");
    plan.title = "Caption text MMMM".into();
    plot_plan_time(dir.join("b.png"), &plan).expect("plot");
    let (a, b) = (read_png(&dir.join("a.png")), read_png(&dir.join("b.png")));
    let d = diff_rows(&a, &b, 0, 30);
    assert!(d > 200, "caption changed only {d} px: is the font missing?");
}

#[test]
fn plots_reject_bad_input() {
    let dir = tmp_dir("plotbad");
    let mut plan = demo::plan(1.0, 0.01);
    plan.samples[4].com[0] = f64::NAN;
    assert!(matches!(plot_plan_xy(dir.join("a.png"), &plan), Err(VizError::Invalid { .. })));
    assert!(matches!(plot_plan_time(dir.join("a.png"), &plan), Err(VizError::Invalid { .. })));
    let mut s = sweep(2);
    s.keys.push("third".into());
    assert!(matches!(plot_sweep(dir.join("b.png"), &s), Err(VizError::Invalid { .. })));
    let mut s = sweep(1);
    s.points[0].values.push(1.0);
    assert!(matches!(plot_sweep(dir.join("b.png"), &s), Err(VizError::Invalid { .. })));
    let mut s = sweep(1);
    s.points[1].distance = f64::INFINITY;
    assert!(matches!(plot_sweep(dir.join("b.png"), &s), Err(VizError::Invalid { .. })));
    // one point only, all on one value: still a plot, no degenerate range panic
    let one = SweepPlot {
        title: "one".into(),
        keys: vec!["k".into()],
        points: vec![SweepPoint { values: vec![1.0], distance: 0.0, fell: true }],
    };
    plot_sweep(dir.join("c.png"), &one).expect("single point");
    check_plot(&read_png(&dir.join("c.png")));
}
