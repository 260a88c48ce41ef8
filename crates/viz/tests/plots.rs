//! Plots: written, right size, not blank, text drawn, bad input rejected.

mod common;

use common::{distinct_colours, luma_variance, read_png, tmp_dir, Rgb};
use quadgait_viz::{
    demo, plot_plan_time, plot_plan_xy, plot_sweep, Foothold, PlanPlot, SweepPlot, SweepPoint, VizError, ZmpBox,
    COMMAND_PATH_COLOUR, LEG_COLOURS,
};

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
            points.push(SweepPoint { values, distance: 10.0 * a, fell: i >= 3, passed: Some(i < 2) });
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
    // a NaN yaw of a foothold or a re-placed foothold, a NaN command path point
    let mut plan = demo::turning_plan(2.0, 0.01, 0.3);
    plot_plan_xy(dir.join("ok.png"), &plan).expect("turning plan");
    plan.footholds[3].yaw = f64::NAN;
    assert!(matches!(plot_plan_xy(dir.join("a.png"), &plan), Err(VizError::Invalid { .. })));
    let mut plan = demo::turning_plan(2.0, 0.01, 0.3);
    plan.replaced = vec![Foothold { yaw: f64::NAN, ..plan.footholds[2].clone() }];
    assert!(matches!(plot_plan_xy(dir.join("a.png"), &plan), Err(VizError::Invalid { .. })));
    let mut plan = demo::turning_plan(2.0, 0.01, 0.3);
    plan.command_path[7][1] = f64::NAN;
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
        points: vec![SweepPoint { values: vec![1.0], distance: 0.0, fell: true, passed: Some(false) }],
    };
    plot_sweep(dir.join("c.png"), &one).expect("single point");
    check_plot(&read_png(&dir.join("c.png")));
}

/// Four large footholds (side 0.08 m) on a 0.3 m square and one ZMP square (side 0.1 m) in its middle, all
/// turned by `yaw`.
fn turned_plan(yaw: f64) -> PlanPlot {
    let corners = [[0.0, 0.0], [0.3, 0.0], [0.0, 0.3], [0.3, 0.3]];
    PlanPlot {
        title: "turned".into(),
        footholds: corners
            .iter()
            .enumerate()
            .map(|(leg, &xy)| Foothold { leg, xy, side: 0.08, t_touchdown: None, yaw })
            .collect(),
        zmp_squares: vec![ZmpBox { center: [0.15, 0.15], side: 0.1, theta: yaw }],
        ..Default::default()
    }
}

/// Pixels within 3 per channel of `c`.
fn near(img: &Rgb, c: [u8; 3]) -> usize {
    img.data.chunks(3).filter(|p| (0..3).all(|i| p[i].abs_diff(c[i]) <= 3)).count()
}

/// A leg colour as plotters draws it on white at 80 % opacity.
fn on_white(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| (0.8 * f64::from(v) + 0.2 * 255.0).round() as u8)
}

#[test]
fn turned_footholds_and_zmp_squares_render_and_differ_from_yaw_zero() {
    let dir = tmp_dir("turned");
    plot_plan_xy(dir.join("straight.png"), &turned_plan(0.0)).expect("yaw 0");
    plot_plan_xy(dir.join("turned.png"), &turned_plan(0.6)).expect("yaw 0.6");
    let (a, b) = (read_png(&dir.join("straight.png")), read_png(&dir.join("turned.png")));
    check_plot(&b);
    let d = diff_rows(&a, &b, 40, 800);
    assert!(d > 1000, "turning the squares changed only {d} px");
    // turning keeps each foothold's area: the same count of leg-coloured pixels, to the edges' rounding
    for (leg, c) in LEG_COLOURS.iter().enumerate() {
        let (na, nb) = (near(&a, on_white(*c)), near(&b, on_white(*c)));
        assert!(na > 500, "leg {leg}: {na} px at yaw 0");
        let r = nb as f64 / na as f64;
        assert!((0.85..1.15).contains(&r), "leg {leg}: {nb} px turned vs {na} straight");
    }
    // the ZMP square outline (40, 90, 220) is drawn in both
    let blue = |img: &Rgb| img.data.chunks(3).filter(|p| p == &[40, 90, 220]).count();
    assert!(blue(&a) > 200 && blue(&b) > 200, "ZMP square px: {} straight, {} turned", blue(&a), blue(&b));
}

#[test]
fn plan_json_without_the_new_fields_loads_with_yaw_zero_and_no_command_path() {
    let plan = demo::plan(2.0, 0.01);
    let mut v = serde_json::to_value(&plan).expect("to JSON");
    let obj = v.as_object_mut().expect("object");
    assert!(obj.remove("command_path").is_some());
    for key in ["footholds", "replaced"] {
        for f in obj[key].as_array_mut().expect("array") {
            assert!(f.as_object_mut().expect("foothold").remove("yaw").is_some());
        }
    }
    let back: PlanPlot = serde_json::from_value(v).expect("old JSON loads");
    assert!(back.command_path.is_empty());
    assert!(back.footholds.iter().all(|f| f.yaw == 0.0));
    assert_eq!(back.footholds, plan.footholds);
}

#[test]
fn command_path_is_drawn_dashed_with_a_legend_entry() {
    let dir = tmp_dir("command");
    // footholds in the lower right, the commanded path along the bottom: the upper left, where the
    // legend sits, has no data
    let mut plan = turned_plan(0.3);
    plan.command_path = (0..=60).map(|i| [0.3 * f64::from(i) / 60.0, -0.1]).collect();
    plan.footholds.retain(|f| f.xy[1] < 0.1);
    plan.zmp_squares.clear();
    let mut without = plan.clone();
    without.command_path.clear();
    plot_plan_xy(dir.join("with.png"), &plan).expect("with path");
    plot_plan_xy(dir.join("without.png"), &without).expect("without path");
    let (a, b) = (read_png(&dir.join("with.png")), read_png(&dir.join("without.png")));
    check_plot(&a);
    let teal = |img: &Rgb, x0: usize, x1: usize, y0: usize, y1: usize| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.px(x, y) == COMMAND_PATH_COLOUR)
            .count()
    };
    assert_eq!(teal(&b, 0, 1000, 0, 800), 0, "teal pixels without a command path");
    // the legend's first entry, in the upper-left corner of the plotting area, shows the dashed sample
    let legend = teal(&a, 80, 200, 55, 110);
    assert!(legend >= 8, "only {legend} teal px in the legend");
    // the path: the row with the most teal pixels below the legend holds several dashes
    let row = (200..800).max_by_key(|&y| teal(&a, 0, 1000, y, y + 1)).expect("rows");
    let on: Vec<bool> = (0..1000).map(|x| a.px(x, row) == COMMAND_PATH_COLOUR).collect();
    let dashes = on.windows(2).filter(|w| w[1] && !w[0]).count();
    assert!(dashes >= 10, "{dashes} dashes on row {row}");
    // the legend grew by the entry's text
    assert!(diff_rows(&a, &b, 55, 250) > 100);
}
