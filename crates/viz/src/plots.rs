//! PNG plots with plotters (bitmap backend, text through the `ttf` feature: fontconfig + freetype).

use crate::{invalid, square_corners, Foothold, VizError, COMMAND_PATH_COLOUR, LEG_COLOURS};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A fictitious-ZMP square: side `side` (m), centre `center` (m), rotated by `theta` (rad) about z.
///
/// `theta` is the square's yaw: a planner that steers sets it to the body's yaw and the xy plot draws the
/// square turned by it ([`ZmpBox::corners`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ZmpBox {
    /// Centre on the ground (m).
    pub center: [f64; 2],
    /// Edge length (m).
    pub side: f64,
    /// Orientation about z (rad, counter-clockwise from +x): the square's yaw.
    pub theta: f64,
}

impl ZmpBox {
    /// Corners `c + R(theta) (+-s/2, +-s/2)`, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        square_corners(self.center, self.side, self.theta)
    }
}

/// One planner tick for the plan plots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanSample {
    /// Time (s).
    pub t: f64,
    /// CoM in the plane (m).
    pub com: [f64; 2],
    /// ZMP in the plane (m).
    pub zmp: [f64; 2],
    /// Admissible ZMP band at this time: (min x, min y) of the ZMP square (m), if one applies.
    pub zmp_min: Option<[f64; 2]>,
    /// Admissible ZMP band at this time: (max x, max y) of the ZMP square (m), if one applies.
    pub zmp_max: Option<[f64; 2]>,
}

/// What the plan plots show (the seed's Figures 8-15).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanPlot {
    /// Caption.
    pub title: String,
    /// Planned footholds, coloured per leg, each square turned by its [`Foothold::yaw`].
    pub footholds: Vec<Foothold>,
    /// Fictitious ZMP squares, each turned by its [`ZmpBox::theta`].
    pub zmp_squares: Vec<ZmpBox>,
    /// CoM/ZMP trajectory, increasing time.
    pub samples: Vec<PlanSample>,
    /// Footholds moved by the foot replacement (also in `footholds`), outlined in black on the xy plot.
    #[serde(default)]
    pub replaced: Vec<Foothold>,
    /// The path the command schedule integrates to, `[x, y]` (m) in order, drawn on the xy plot as a thin
    /// dashed teal line ([`crate::COMMAND_PATH_COLOUR`]) with the legend entry "commanded path"; empty
    /// (the default, also when the JSON has no `command_path`) draws nothing.
    #[serde(default)]
    pub command_path: Vec<[f64; 2]>,
}

/// One trial of a parameter sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// Values of the swept keys, one per [`SweepPlot::keys`].
    pub values: Vec<f64>,
    /// Distance walked (m).
    pub distance: f64,
    /// Whether the robot fell.
    pub fell: bool,
    /// The verdict of a trial that has one (`passed` in its summary), `None` without.
    #[serde(default)]
    pub passed: Option<bool>,
}

/// A sweep over one or two keys.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SweepPlot {
    /// Caption.
    pub title: String,
    /// Names of the swept keys (1 or 2), used as axis labels.
    pub keys: Vec<String>,
    /// Trials.
    pub points: Vec<SweepPoint>,
}

const W: u32 = 1000;
const H: u32 = 800;
const FONT: &str = "sans-serif";

/// Tick label with 2 to 3 decimals and no "-0.00" (adding +0.0 turns -0.0 into +0.0).
fn tick(v: &f64) -> String {
    let r = (v * 1000.0).round() / 1000.0 + 0.0;
    if (r * 100.0 - (r * 100.0).round()).abs() < 1e-9 {
        format!("{r:.2}")
    } else {
        format!("{r:.3}")
    }
}

fn perr(path: &Path, e: impl std::fmt::Display) -> VizError {
    VizError::Plot { path: path.display().to_string(), message: e.to_string() }
}

fn leg_colour(leg: usize) -> RGBColor {
    let c = LEG_COLOURS[leg.min(3)];
    RGBColor(c[0], c[1], c[2])
}

/// Range `[lo, hi]` of finite values, padded by 5 % (at least `min_pad`); `None` if no value.
fn range(vals: impl Iterator<Item = f64>, min_pad: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return None;
    }
    let pad = (0.05 * (hi - lo)).max(min_pad);
    Some((lo - pad, hi + pad))
}

fn check_plan(plan: &PlanPlot) -> Result<(), VizError> {
    let fin = |v: &[f64]| v.iter().all(|x| x.is_finite());
    for f in plan.footholds.iter().chain(&plan.replaced) {
        if !(fin(&f.xy) && crate::positive(f.side) && f.yaw.is_finite()) || f.leg > 3 {
            return Err(invalid("plan: bad foothold"));
        }
    }
    if plan.command_path.iter().any(|p| !fin(p)) {
        return Err(invalid("plan: non-finite command path point"));
    }
    for z in &plan.zmp_squares {
        if !(fin(&z.center) && crate::positive(z.side) && z.theta.is_finite()) {
            return Err(invalid("plan: bad ZMP square"));
        }
    }
    for s in &plan.samples {
        let band_ok = s.zmp_min.is_none_or(|v| fin(&v)) && s.zmp_max.is_none_or(|v| fin(&v));
        if !s.t.is_finite() || !fin(&s.com) || !fin(&s.zmp) || !band_ok {
            return Err(invalid("plan: non-finite sample"));
        }
    }
    if plan.footholds.is_empty()
        && plan.zmp_squares.is_empty()
        && plan.samples.is_empty()
        && plan.command_path.is_empty()
    {
        return Err(invalid("plan: nothing to plot"));
    }
    Ok(())
}

/// Geometry of the equal-scale xy chart: (x range, y range) grown so that 1 m spans the same number of
/// pixels on both axes of a `pw` x `ph` px plotting area: `(x1-x0)/pw = (y1-y0)/ph`.
pub(crate) fn equal_ranges(x: (f64, f64), y: (f64, f64), pw: f64, ph: f64) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = (x.1 - x.0, y.1 - y.0);
    let m_per_px = (dx / pw).max(dy / ph);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    let (hx, hy) = (0.5 * m_per_px * pw, 0.5 * m_per_px * ph);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

/// Plots footholds per leg (turned by their yaw), the fictitious ZMP squares (turned by their theta), the
/// commanded path if any, and the ZMP and CoM paths in the ground plane, equal axis scale, 1000x800 px PNG.
pub fn plot_plan_xy(path: impl AsRef<Path>, plan: &PlanPlot) -> Result<(), VizError> {
    let path = path.as_ref();
    check_plan(plan)?;
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    draw_plan_xy(&root, plan).map_err(|e| perr(path, e))?;
    root.present().map_err(|e| perr(path, e))?;
    Ok(())
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// The square of a foothold with half edge `h` (m), turned by its yaw, drawn with `style`: at yaw 0 the
/// axis-aligned rectangle (the very element drawn before footholds had a yaw), otherwise the polygon of
/// its four corners (filled) or their closed path (outline).
fn foot_square<DB: DrawingBackend>(f: &Foothold, h: f64, style: ShapeStyle) -> DynElement<'static, DB, (f64, f64)> {
    if f.yaw == 0.0 {
        return Rectangle::new([(f.xy[0] - h, f.xy[1] - h), (f.xy[0] + h, f.xy[1] + h)], style).into_dyn();
    }
    let c: Vec<(f64, f64)> = square_corners(f.xy, 2.0 * h, f.yaw).iter().map(|p| (p[0], p[1])).collect();
    if style.filled {
        Polygon::new(c, style).into_dyn()
    } else {
        let mut closed = c.clone();
        closed.push(c[0]);
        PathElement::new(closed, style).into_dyn()
    }
}

/// Draws the xy chart and returns its scale in px/m along x and along y (equal by construction).
pub(crate) fn draw_plan_xy<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plan: &PlanPlot) -> DrawResult<(f64, f64)>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for f in &plan.footholds {
        xs.extend([f.xy[0] - f.side, f.xy[0] + f.side]);
        ys.extend([f.xy[1] - f.side, f.xy[1] + f.side]);
    }
    for z in &plan.zmp_squares {
        for c in z.corners() {
            xs.push(c[0]);
            ys.push(c[1]);
        }
    }
    for s in &plan.samples {
        xs.extend([s.com[0], s.zmp[0]]);
        ys.extend([s.com[1], s.zmp[1]]);
    }
    for p in &plan.command_path {
        xs.push(p[0]);
        ys.push(p[1]);
    }
    let xr = range(xs.into_iter(), 0.05).ok_or("no x data")?;
    let yr = range(ys.into_iter(), 0.05).ok_or("no y data")?;
    let area = root.titled(&plan.title, (FONT, 24))?;
    let (aw, ah) = area.dim_in_pixel();
    let (margin, xl, yl) = (15u32, 45u32, 65u32);
    let pw = f64::from(aw.saturating_sub(2 * margin + yl).max(10));
    let ph = f64::from(ah.saturating_sub(2 * margin + xl).max(10));
    let (xr, yr) = equal_ranges(xr, yr, pw, ph);
    let mut chart = ChartBuilder::on(&area)
        .margin(margin)
        .x_label_area_size(xl)
        .y_label_area_size(yl)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, 15))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    if !plan.command_path.is_empty() {
        // under everything else: a reference, not data
        let teal = RGBColor(COMMAND_PATH_COLOUR[0], COMMAND_PATH_COLOUR[1], COMMAND_PATH_COLOUR[2]);
        let pts = plan.command_path.iter().map(|p| (p[0], p[1]));
        chart
            .draw_series(DashedLineSeries::new(pts, 8, 5, teal.stroke_width(1)))?
            .label("commanded path")
            .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 21, y)], 8, 5, teal.stroke_width(1)));
    }
    let blue = RGBColor(40, 90, 220);
    let first = plan.zmp_squares.first().map(|_| ());
    for (k, z) in plan.zmp_squares.iter().enumerate() {
        let mut c: Vec<(f64, f64)> = z.corners().iter().map(|p| (p[0], p[1])).collect();
        c.push(c[0]);
        let s = chart.draw_series(std::iter::once(PathElement::new(c, blue.stroke_width(2))))?;
        if k == 0 && first.is_some() {
            s.label("ZMP squares")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], blue.stroke_width(2)));
        }
    }
    for leg in 0..4 {
        let col = leg_colour(leg);
        let feet: Vec<&Foothold> = plan.footholds.iter().filter(|f| f.leg == leg).collect();
        if feet.is_empty() {
            continue;
        }
        chart
            .draw_series(feet.iter().map(|f| foot_square(f, 0.5 * f.side, col.mix(0.8).filled())))?
            .label(crate::LEG_NAMES[leg])
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], col.filled()));
    }
    if !plan.replaced.is_empty() {
        // an outline twice the foothold's side, so it shows around the filled square
        chart
            .draw_series(plan.replaced.iter().map(|f| foot_square(f, f.side, BLACK.stroke_width(2))))?
            .label("re-placed")
            .legend(|(x, y)| Rectangle::new([(x - 1, y - 6), (x + 11, y + 6)], BLACK.stroke_width(2)));
    }
    if !plan.samples.is_empty() {
        let zmp = RGBColor(20, 20, 20);
        let com = RGBColor(200, 0, 200);
        chart
            .draw_series(LineSeries::new(plan.samples.iter().map(|s| (s.zmp[0], s.zmp[1])), zmp.stroke_width(2)))?
            .label("ZMP")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], zmp.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(plan.samples.iter().map(|s| (s.com[0], s.com[1])), com.stroke_width(2)))?
            .label("CoM")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], com.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    let a = chart.backend_coord(&(xr.0, yr.0));
    let b = chart.backend_coord(&(xr.1, yr.1));
    Ok((f64::from(b.0 - a.0) / (xr.1 - xr.0), f64::from(a.1 - b.1) / (yr.1 - yr.0)))
}

/// Plots x(t) and y(t) of CoM and ZMP, with the admissible band [min, max] of the ZMP square shaded,
/// two stacked panels, 1000x800 px PNG.
pub fn plot_plan_time(path: impl AsRef<Path>, plan: &PlanPlot) -> Result<(), VizError> {
    let path = path.as_ref();
    check_plan(plan)?;
    if plan.samples.is_empty() {
        return Err(invalid("plan: no samples for the time plot"));
    }
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    draw_plan_time(&root, plan).map_err(|e| perr(path, e))?;
    root.present().map_err(|e| perr(path, e))?;
    Ok(())
}

fn draw_plan_time<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plan: &PlanPlot) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(&plan.title, (FONT, 24))?;
    let panels = area.split_evenly((2, 1));
    let tr = range(plan.samples.iter().map(|s| s.t), 1e-3).ok_or("no time")?;
    let band = RGBColor(90, 140, 255);
    for (axis, panel) in panels.iter().enumerate() {
        let name = ["x", "y"][axis];
        let vals = plan.samples.iter().flat_map(|s| {
            let mut v = vec![s.com[axis], s.zmp[axis]];
            v.extend(s.zmp_min.map(|m| m[axis]));
            v.extend(s.zmp_max.map(|m| m[axis]));
            v
        });
        let vr = range(vals, 0.02).ok_or("no values")?;
        let mut chart = ChartBuilder::on(panel)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(65)
            .build_cartesian_2d(tr.0..tr.1, vr.0..vr.1)?;
        chart.configure_mesh().x_desc("t [s]").y_desc(format!("{name} [m]")).label_style((FONT, 15)).draw()?;
        // band: one filled polygon per run of samples that have both bounds
        let mut runs: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new()];
        for s in &plan.samples {
            match (s.zmp_min, s.zmp_max) {
                (Some(lo), Some(hi)) => {
                    if let Some(r) = runs.last_mut() {
                        r.push((s.t, lo[axis], hi[axis]));
                    }
                }
                _ => runs.push(Vec::new()),
            }
        }
        let mut labelled = false;
        for r in runs.iter().filter(|r| r.len() >= 2) {
            let mut poly: Vec<(f64, f64)> = r.iter().map(|p| (p.0, p.1)).collect();
            poly.extend(r.iter().rev().map(|p| (p.0, p.2)));
            let s = chart.draw_series(std::iter::once(Polygon::new(poly, band.mix(0.3).filled())))?;
            if !labelled {
                labelled = true;
                s.label("ZMP square min/max")
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], band.mix(0.3).filled()));
            }
        }
        let zmp = RGBColor(20, 20, 20);
        let com = RGBColor(200, 0, 200);
        chart
            .draw_series(LineSeries::new(plan.samples.iter().map(|s| (s.t, s.zmp[axis])), zmp.stroke_width(2)))?
            .label(format!("ZMP {name}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], zmp.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(plan.samples.iter().map(|s| (s.t, s.com[axis])), com.stroke_width(2)))?
            .label(format!("CoM {name}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], com.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

/// Sweep plot, 1000x800 px PNG. Two keys: one point per trial at (key 0, key 1), a green disc if it
/// passed its verdict, an orange ring if it ran to its end without passing (or has no verdict), a
/// red cross if it fell. One key: distance walked vs the key, marked the same way. A spot holding
/// trials that differ in outcome (other keys varying) is labelled "p of n passed, f fell"
/// ([`sweep_groups`]); one whose trials agree shows its marker alone, so a dense centre stays legible.
pub fn plot_sweep(path: impl AsRef<Path>, sweep: &SweepPlot) -> Result<(), VizError> {
    let path = path.as_ref();
    let nk = sweep.keys.len();
    if nk == 0 || nk > 2 {
        return Err(invalid(format!("sweep: {nk} keys, 1 or 2 expected")));
    }
    if sweep.points.is_empty() {
        return Err(invalid("sweep: no points"));
    }
    for (i, p) in sweep.points.iter().enumerate() {
        if p.values.len() != nk || !p.values.iter().all(|v| v.is_finite()) || !p.distance.is_finite() {
            return Err(invalid(format!("sweep point {i}: needs {nk} finite values and a finite distance")));
        }
    }
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    draw_sweep(&root, sweep).map_err(|e| perr(path, e))?;
    root.present().map_err(|e| perr(path, e))?;
    Ok(())
}

fn draw_sweep<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, sweep: &SweepPlot) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(&sweep.title, (FONT, 24))?;
    let green = RGBColor(30, 150, 60);
    let xr = range(sweep.points.iter().map(|p| p.values[0]), 1e-3).ok_or("no x")?;
    let (yr, ydesc) = if sweep.keys.len() == 2 {
        (range(sweep.points.iter().map(|p| p.values[1]), 1e-3).ok_or("no y")?, sweep.keys[1].clone())
    } else {
        let r = range(sweep.points.iter().map(|p| p.distance).chain([0.0]), 0.05).ok_or("no y")?;
        (r, "distance [m]".to_string())
    };
    // headroom for the legend in the upper right corner
    let yr = (yr.0, yr.1 + 0.18 * (yr.1 - yr.0));
    let mut chart = ChartBuilder::on(&area)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart.configure_mesh().x_desc(sweep.keys[0].as_str()).y_desc(ydesc).label_style((FONT, 15)).draw()?;
    let y_of = |p: &SweepPoint| if sweep.keys.len() == 2 { p.values[1] } else { p.distance };
    if sweep.keys.len() == 1 {
        let mut line: Vec<(f64, f64)> = sweep.points.iter().map(|p| (p.values[0], p.distance)).collect();
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(line, BLACK.mix(0.6).stroke_width(1)))?;
    }
    // Trials on one spot (keys beyond the plotted ones) whose outcomes differ: how many passed and fell.
    for g in sweep_groups(sweep) {
        let (x, y) = (g.x, g.y);
        if g.n > 1 && !g.agree() {
            let label = match g.fell {
                0 => format!("{} of {} passed", g.passed, g.n),
                f => format!("{} of {} passed, {f} fell", g.passed, g.n),
            };
            // left of the marker near the right edge, so the label stays inside the plot
            let dx = if x > xr.0 + 0.85 * (xr.1 - xr.0) { -80 } else { 9 };
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y)) + Text::new(label, (dx, -18), (FONT, 13).into_font().color(&BLACK)),
            ))?;
        }
    }
    let orange = RGBColor(230, 140, 20);
    let passed: Vec<&SweepPoint> = sweep.points.iter().filter(|p| !p.fell && p.passed == Some(true)).collect();
    let ran: Vec<&SweepPoint> = sweep.points.iter().filter(|p| !p.fell && p.passed != Some(true)).collect();
    let fell: Vec<&SweepPoint> = sweep.points.iter().filter(|p| p.fell).collect();
    chart
        .draw_series(passed.iter().map(|p| Circle::new((p.values[0], y_of(p)), 6, green.filled())))?
        .label("passed")
        .legend(move |(x, y)| Circle::new((x + 5, y), 5, green.filled()));
    chart
        .draw_series(ran.iter().map(|p| Circle::new((p.values[0], y_of(p)), 6, orange.stroke_width(3))))?
        .label("ran, did not pass")
        .legend(move |(x, y)| Circle::new((x + 5, y), 5, orange.stroke_width(3)));
    chart
        .draw_series(fell.iter().map(|p| Cross::new((p.values[0], y_of(p)), 7, RED.stroke_width(3))))?
        .label("fell")
        .legend(|(x, y)| Cross::new((x + 5, y), 5, RED.stroke_width(3)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// The sweep's plotted spots in first-seen order, y the second key or the distance with one key.
/// Points on the same spot (exactly equal coordinates) are one group.
pub fn sweep_groups(sweep: &SweepPlot) -> Vec<SweepSpot> {
    let mut out: Vec<SweepSpot> = Vec::new();
    for p in &sweep.points {
        let (x, y) = (p.values[0], if sweep.keys.len() == 2 { p.values[1] } else { p.distance });
        let i = match out.iter().position(|g| g.x == x && g.y == y) {
            Some(i) => i,
            None => {
                out.push(SweepSpot { x, y, n: 0, passed: 0, fell: 0 });
                out.len() - 1
            }
        };
        let g = &mut out[i];
        g.n += 1;
        g.passed += usize::from(!p.fell && p.passed == Some(true));
        g.fell += usize::from(p.fell);
    }
    out
}

/// The trials of a sweep plot drawn on one spot ([`sweep_groups`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepSpot {
    /// Where, in the plot's axes.
    pub x: f64,
    pub y: f64,
    /// Trials drawn there, of them passed and fell.
    pub n: usize,
    pub passed: usize,
    pub fell: usize,
}

impl SweepSpot {
    /// Every trial on the spot had the same outcome (all passed, all fell, or all ran without
    /// passing), so its one marker says it all.
    pub fn agree(&self) -> bool {
        self.passed == self.n || self.fell == self.n || (self.passed == 0 && self.fell == 0)
    }
}

/// One line of a push map: a radius (N s) per direction of [`PushMapPlot::directions_deg`], `None`
/// where it is not known (the line is broken there).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PushMapSeries {
    /// Legend entry.
    pub label: String,
    /// Radius per direction, N s (>= 0), or `None`.
    pub radii: Vec<Option<f64>>,
}

/// A push map: the largest impulse survived per push direction, one line per onset and the least
/// over the onsets.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PushMapPlot {
    /// Caption.
    pub title: String,
    /// Push directions, degrees from +x counter-clockwise (world frame), in any order.
    pub directions_deg: Vec<f64>,
    /// One line per onset, thin, in colours.
    pub series: Vec<PushMapSeries>,
    /// The least over the onsets: the bold black line.
    pub all: PushMapSeries,
    /// Rings drawn and labelled, N s (> 0; the sweep's impulses).
    pub rings: Vec<f64>,
    /// A dashed red ring, N s (> 0).
    pub target_ns: Option<f64>,
}

/// Colours of the onsets' lines, in order (then again from the first).
const ONSET_COLOURS: [RGBColor; 6] = [
    RGBColor(40, 90, 220),
    RGBColor(230, 120, 20),
    RGBColor(30, 150, 60),
    RGBColor(160, 60, 190),
    RGBColor(0, 160, 170),
    RGBColor(200, 40, 90),
];

/// A number as a label: Rust's shortest form, no "-0".
fn short(x: f64) -> String {
    format!("{}", x + 0.0)
}

/// The point at radius `r` toward `deg` (degrees from +x, counter-clockwise).
pub(crate) fn polar(r: f64, deg: f64) -> (f64, f64) {
    let (s, c) = deg.to_radians().sin_cos();
    (r * c, r * s)
}

/// The pieces of a closed polar line: runs of consecutive known radii, in direction order `order`
/// (indices into `radii`), each a list of points; a line known everywhere is one run that closes
/// on its first point. A lone known point is a run of one point.
pub(crate) fn polar_runs(dirs: &[f64], radii: &[Option<f64>], order: &[usize]) -> Vec<Vec<(f64, f64)>> {
    let n = order.len();
    let known = |k: usize| radii[order[k % n]].is_some();
    let pt = |k: usize| {
        let i = order[k % n];
        polar(radii[i].unwrap_or(0.0), dirs[i])
    };
    if n == 0 {
        return Vec::new();
    }
    if (0..n).all(known) {
        let mut run: Vec<(f64, f64)> = (0..n).map(pt).collect();
        run.push(pt(0));
        return vec![run];
    }
    // Start right after an unknown one, so no run is cut at the wrap.
    let start = (0..n).find(|&k| !known(k)).map(|k| k + 1).unwrap_or(0);
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for k in start..start + n {
        if known(k) {
            cur.push(pt(k));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Push map, 1000x800 px PNG: a polar plot (0 deg to the right, counter-clockwise, as the world's
/// x-y plane seen from above), radius in N s. Grey rings at [`PushMapPlot::rings`], labelled, and
/// spokes at the directions, labelled in degrees; one closed thin line with dots per onset, the
/// least over the onsets bold black, the target a dashed red ring; a legend upper right.
/// Unknown radii break the lines (the legend says how many directions are unknown).
pub fn plot_push_map(path: impl AsRef<Path>, map: &PushMapPlot) -> Result<(), VizError> {
    let path = path.as_ref();
    let n = map.directions_deg.len();
    if n == 0 {
        return Err(invalid("push map: no directions"));
    }
    if !map.directions_deg.iter().all(|d| d.is_finite()) {
        return Err(invalid("push map: non-finite direction"));
    }
    for s in map.series.iter().chain(std::iter::once(&map.all)) {
        if s.radii.len() != n {
            return Err(invalid(format!("push map: `{}` has {} radii for {n} directions", s.label, s.radii.len())));
        }
        if !s.radii.iter().flatten().all(|r| r.is_finite() && *r >= 0.0) {
            return Err(invalid(format!("push map: `{}` has a radius that is not a finite number >= 0", s.label)));
        }
    }
    if !map.rings.iter().chain(map.target_ns.iter()).all(|r| r.is_finite() && *r > 0.0) {
        return Err(invalid("push map: rings and target must be finite numbers > 0"));
    }
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    draw_push_map(&root, map).map_err(|e| perr(path, e))?;
    root.present().map_err(|e| perr(path, e))?;
    Ok(())
}

/// The circle of radius `r` as a closed path.
fn circle_path(r: f64) -> Vec<(f64, f64)> {
    (0..=180).map(|k| polar(r, 2.0 * f64::from(k))).collect()
}

fn draw_push_map<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, map: &PushMapPlot) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    root.fill(&WHITE)?;
    let area = root.titled(&map.title, (FONT, 22))?;
    let data_max = map.series.iter().chain(std::iter::once(&map.all)).flat_map(|s| s.radii.iter().flatten()).copied();
    let outer = map.rings.iter().copied().chain(map.target_ns).chain(data_max).fold(0.0_f64, f64::max);
    let outer = if outer > 0.0 { outer } else { 1.0 };
    let margin = 15u32;
    let (aw, ah) = area.dim_in_pixel();
    let pw = f64::from(aw.saturating_sub(2 * margin).max(10));
    let ph = f64::from(ah.saturating_sub(2 * margin).max(10));
    let lim = 1.2 * outer;
    let (xr, yr) = equal_ranges((-lim, lim), (-lim, lim), pw, ph);
    // The circle sits left of the middle so that the legend has the right-hand side.
    let shift = (xr.1 - lim).max(0.0) * 0.6;
    let xr = (xr.0 + shift, xr.1 + shift);
    let mut chart = ChartBuilder::on(&area).margin(margin).build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let grid = RGBColor(200, 200, 200);
    let centred =
        |size: u32| TextStyle::from((FONT, size).into_font()).color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
    // Directions in angle order (the lines go round in it).
    let mut order: Vec<usize> = (0..map.directions_deg.len()).collect();
    order.sort_by(|&a, &b| map.directions_deg[a].rem_euclid(360.0).total_cmp(&map.directions_deg[b].rem_euclid(360.0)));
    let angles: Vec<f64> = order.iter().map(|&i| map.directions_deg[i].rem_euclid(360.0)).collect();
    // Ring labels half-way between the first two directions (between spokes, off the lines' vertices).
    let label_deg = match angles.as_slice() {
        [a, b, ..] => 0.5 * (a + b),
        [a] => a + 22.5,
        [] => 22.5,
    };
    let mut rings: Vec<f64> = map.rings.clone();
    rings.sort_by(f64::total_cmp);
    rings.dedup();
    if rings.is_empty() {
        rings.push(outer);
    }
    let ring_out = rings.last().copied().unwrap_or(outer).max(outer);
    for &r in &rings {
        chart.draw_series(std::iter::once(PathElement::new(circle_path(r), grid.stroke_width(1))))?;
    }
    for &a in &angles {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), polar(ring_out, a)],
            grid.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("{}°", short(a)),
            polar(1.1 * ring_out, a),
            centred(16),
        )))?;
    }
    if let Some(t) = map.target_ns {
        let red = RGBColor(210, 30, 30);
        chart
            .draw_series(DashedLineSeries::new(circle_path(t), 10, 6, red.stroke_width(2)))?
            .label(format!("target {} N s", short(t)))
            .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, red.stroke_width(2)));
    }
    let dirs = &map.directions_deg;
    let mut draw_line = |s: &PushMapSeries, colour: RGBColor, width: u32, dot: u32| -> DrawResult<()> {
        for run in polar_runs(dirs, &s.radii, &order) {
            chart.draw_series(std::iter::once(PathElement::new(run, colour.stroke_width(width))))?;
        }
        let unknown = s.radii.iter().filter(|r| r.is_none()).count();
        let label = if unknown > 0 { format!("{} ({unknown} unknown)", s.label) } else { s.label.clone() };
        let pts: Vec<(f64, f64)> = s.radii.iter().zip(dirs).filter_map(|(r, &d)| r.map(|r| polar(r, d))).collect();
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, dot, colour.filled())))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(width)));
        Ok(())
    };
    // The least over the onsets first: it runs along some onset's line everywhere, which stays visible on top.
    draw_line(&map.all, BLACK, 6, 6)?;
    for (k, s) in map.series.iter().enumerate() {
        draw_line(s, ONSET_COLOURS[k % ONSET_COLOURS.len()], 2, 3)?;
    }
    // Ring labels on top of the lines, so that they stay readable.
    for &r in &rings {
        let style = TextStyle::from((FONT, 13).into_font())
            .color(&RGBColor(90, 90, 90))
            .pos(Pos::new(HPos::Left, VPos::Bottom));
        chart.draw_series(std::iter::once(Text::new(format!("{} N s", short(r)), polar(r, label_deg), style)))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_points_on_one_spot_are_counted_together() {
        let pt = |x: f64, y: f64, fell: bool, passed: Option<bool>| SweepPoint {
            values: vec![x, y],
            distance: 1.0,
            fell,
            passed,
        };
        let sweep = SweepPlot {
            title: "t".into(),
            keys: vec!["a".into(), "b".into()],
            points: vec![
                pt(1.0, 0.1, false, Some(true)),
                pt(2.0, 0.1, true, Some(false)),
                pt(1.0, 0.1, true, Some(false)),
                pt(1.0, 0.2, false, None),
                pt(1.0, 0.1, false, Some(false)),
            ],
        };
        let spot = |x, y, n, passed, fell| SweepSpot { x, y, n, passed, fell };
        assert_eq!(
            sweep_groups(&sweep),
            vec![spot(1.0, 0.1, 3, 1, 1), spot(2.0, 0.1, 1, 0, 1), spot(1.0, 0.2, 1, 0, 0)]
        );
    }

    #[test]
    fn only_spots_whose_trials_differ_are_labelled() {
        let spot = |n, passed, fell| SweepSpot { x: 0.0, y: 0.0, n, passed, fell };
        assert!(spot(2, 2, 0).agree() && spot(3, 0, 3).agree() && spot(2, 0, 0).agree());
        assert!(!spot(2, 1, 0).agree() && !spot(2, 1, 1).agree() && !spot(3, 0, 1).agree());
    }

    #[test]
    fn equal_ranges_gives_equal_metres_per_pixel_and_keeps_data() {
        let ((x0, x1), (y0, y1)) = equal_ranges((0.0, 3.0), (-0.2, 0.2), 800.0, 600.0);
        let (sx, sy) = ((x1 - x0) / 800.0, (y1 - y0) / 600.0);
        assert!((sx - sy).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 3.0 && y0 <= -0.2 && y1 >= 0.2);
        // wide data: x range is kept exactly, y is grown
        assert!((x1 - x0 - 3.0).abs() < 1e-12);
    }

    #[test]
    fn tick_labels_have_no_negative_zero() {
        assert_eq!(tick(&-0.0000001), "0.00");
        assert_eq!(tick(&-0.25), "-0.25");
        assert_eq!(tick(&0.125), "0.125");
    }

    #[test]
    fn xy_plot_has_equal_axis_scale_in_pixels() {
        // a long thin plan: 3 m along x, 0.4 m along y
        let plan = PlanPlot {
            title: "equal".into(),
            footholds: (0..30)
                .map(|i| Foothold {
                    leg: i % 4,
                    xy: [0.1 * i as f64, if i % 2 == 0 { 0.2 } else { -0.2 }],
                    side: 0.02,
                    t_touchdown: None,
                    yaw: 0.0,
                })
                .collect(),
            zmp_squares: vec![],
            samples: vec![],
            replaced: vec![],
            command_path: vec![],
        };
        let mut buf = vec![0u8; 3 * 1000 * 800];
        let root = BitMapBackend::with_buffer(&mut buf, (1000, 800)).into_drawing_area();
        let (sx, sy) = match draw_plan_xy(&root, &plan) {
            Ok(s) => s,
            Err(e) => panic!("drawing failed: {e}"),
        };
        assert!(sx > 100.0, "scale {sx} px/m too small");
        assert!((sx - sy).abs() / sx < 0.01, "x {sx} px/m vs y {sy} px/m");
    }

    #[test]
    fn polar_lines_close_when_known_everywhere_and_break_at_unknowns() {
        let dirs = [90.0, 0.0, 270.0, 180.0];
        // angle order: 0, 90, 180, 270 deg = indices 1, 0, 3, 2
        let order = [1, 0, 3, 2];
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        let runs = polar_runs(&dirs, &[Some(2.0), Some(1.0), Some(4.0), Some(3.0)], &order);
        assert_eq!(runs.len(), 1);
        let want = [(1.0, 0.0), (0.0, 2.0), (-3.0, 0.0), (0.0, -4.0), (1.0, 0.0)];
        assert_eq!(runs[0].len(), want.len());
        assert!(runs[0].iter().zip(want).all(|(a, b)| close(*a, b)), "{:?}", runs[0]);
        // 180 deg unknown: one open run from 270 round to 90 deg, across the wrap.
        let runs = polar_runs(&dirs, &[Some(2.0), Some(1.0), Some(4.0), None], &order);
        assert_eq!(runs.len(), 1);
        let want = [(0.0, -4.0), (1.0, 0.0), (0.0, 2.0)];
        assert!(runs[0].len() == 3 && runs[0].iter().zip(want).all(|(a, b)| close(*a, b)), "{:?}", runs[0]);
        // 0 and 180 deg unknown: two lone points; nothing known: nothing.
        assert_eq!(polar_runs(&dirs, &[Some(2.0), None, Some(1.0), None], &order).len(), 2);
        assert!(polar_runs(&dirs, &[None, None, None, None], &order).is_empty());
    }

    #[test]
    fn push_map_draws_and_refuses_bad_input() {
        let dirs: Vec<f64> = (0..8).map(|k| 45.0 * f64::from(k)).collect();
        let line = |label: &str, r: [f64; 8]| PushMapSeries { label: label.into(), radii: r.map(Some).to_vec() };
        let mut map = PushMapPlot {
            title: "push map test".into(),
            directions_deg: dirs,
            series: vec![
                line("push at 6.3 s", [40.0, 30.0, 20.0, 30.0, 50.0, 30.0, 20.0, 30.0]),
                line("push at 6.7 s", [50.0, 40.0, 30.0, 40.0, 60.0, 40.0, 30.0, 20.0]),
            ],
            all: line("every onset (least)", [40.0, 30.0, 20.0, 30.0, 50.0, 30.0, 20.0, 20.0]),
            rings: vec![10.0, 20.0, 30.0, 40.0, 50.0, 60.0],
            target_ns: Some(45.0),
        };
        map.series[1].radii[3] = None;
        let dir = std::env::temp_dir().join(format!("quadgait-viz-pushmap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let png = dir.join("push_map.png");
        plot_push_map(&png, &map).expect("plot");
        let bytes = std::fs::read(&png).expect("png");
        assert!(bytes.len() > 10_000 && bytes[1..4] == *b"PNG", "{} bytes", bytes.len());
        let (w, h) = (
            u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]),
            u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]),
        );
        assert_eq!((w, h), (W, H));
        let _ = std::fs::remove_dir_all(&dir);
        let mut bad = map.clone();
        bad.all.radii.pop();
        assert!(plot_push_map(dir.join("x.png"), &bad).is_err());
        let mut bad = map.clone();
        bad.series[0].radii[0] = Some(-1.0);
        assert!(plot_push_map(dir.join("x.png"), &bad).is_err());
        let mut bad = map;
        bad.target_ns = Some(f64::NAN);
        assert!(plot_push_map(dir.join("x.png"), &bad).is_err());
    }

    #[test]
    fn zmp_box_corners_rotate_about_centre() {
        let z = ZmpBox { center: [1.0, 2.0], side: 2.0, theta: std::f64::consts::FRAC_PI_2 };
        // (+1, -1) rotated by 90 deg is (+1, +1)
        let c = z.corners();
        assert!((c[1][0] - 2.0).abs() < 1e-12 && (c[1][1] - 3.0).abs() < 1e-12, "{c:?}");
    }
}
