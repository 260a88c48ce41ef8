//! quadgait-viz: every picture quadgait shows.
//!
//! * [`write_replay_html`]: one self-contained HTML page (inline JS + WebGL) that replays a trial in 3D.
//! * [`render_snapshots`]: a PNG grid of frames evenly spread over a trial, drawn by a small software
//!   rasteriser (z-buffer, Lambert shading), no display needed.
//! * [`plot_plan_xy`], [`plot_plan_time`], [`plot_sweep`]: PNG plots made with plotters.
//!
//! Units are SI throughout (m, s, rad). World frame: z up, ground plane at [`ReplayData::ground_z`] (0 by
//! default) with the terrain's static boxes ([`ReplayData::terrain`], none by default) on it.
//! Quaternions are stored `[w, x, y, z]` (Hamilton convention, rotating link-frame vectors into the world).
//! Rotations from roll-pitch-yaw follow URDF: `R = Rz(yaw) * Ry(pitch) * Rx(roll)`.
//!
//! Filling [`ReplayData`]: one [`LinkGeometry`] per URDF link (its `<collision>` primitives with their
//! `<origin>`), then per logged instant one [`Pose`] per link in the same order ([`Pose::from_isometry`]
//! takes DART's world transform), the CoM, the ZMP if known; planned [`Foothold`]s (with the yaw of the
//! body that places them); `fell_at`; the commanded `[x, y, yaw]` path if the trial was steered; the ground
//! plane's height and the terrain's [`TerrainBox`]es if the ground is not the plane z = 0.
//! Every entry point validates its input first and returns [`VizError::Invalid`] on non-finite numbers,
//! zero quaternions, mismatched pose counts or decreasing times.
//!
//! System packages (Debian): to build, `libfontconfig1-dev libfreetype-dev` (plotters' `ttf` text);
//! to draw plot text, a sans-serif font known to fontconfig (`fonts-dejavu-core`); for the browser tests,
//! `chromium` ([`find_chromium`]; with `CI` set a missing browser fails them, else they print
//! `SKIPPED`).
//!
//! The replay page reads `#t=SECONDS` (open paused at that time) and `#nowebgl` (force the 2D top view)
//! from its address.

pub mod demo;

/// Where Debian (or another distribution) installs a headless-capable Chromium: the first of
/// `/usr/bin/chromium`, `/usr/bin/chromium-browser`, `/usr/bin/google-chrome` that exists.
pub fn find_chromium() -> Option<std::path::PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"]
        .iter()
        .map(std::path::PathBuf::from)
        .find(|p| p.exists())
}

/// [`find_chromium`] for a browser test: a test without a browser says `SKIPPED` on stderr, but
/// when the `CI` variable is set (CI installs the browser) a missing one panics: the test fails
/// instead of passing without having run.
pub fn chromium_for_test(test: &str) -> Option<std::path::PathBuf> {
    let found = find_chromium();
    if found.is_none() {
        if std::env::var_os("CI").is_some() {
            panic!("{test}: CI is set but chromium is not installed (apt-get install -y chromium)");
        }
        eprintln!(
            "SKIPPED: {test}: chromium is not installed (apt-get install -y chromium); the browser test did not run"
        );
    }
    found
}
mod font;
mod geom;
mod plots;
mod raster;
mod replay;
mod terrain;

pub use geom::{quat_to_matrix, rpy_to_matrix, Mat3, Vec3};
pub use plots::{
    plot_plan_time, plot_plan_xy, plot_push_map, plot_sweep, sweep_groups, PlanPlot, PlanSample, PushMapPlot,
    PushMapSeries, SweepPlot, SweepPoint, SweepSpot, ZmpBox,
};
pub use raster::{render_frame, render_snapshots, snapshot_image, Camera, Image};
pub use replay::{replay_html_string, write_replay_html};
pub use terrain::TerrainBox;

use serde::{Deserialize, Serialize};

/// Errors of quadgait-viz.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The input data are inconsistent or not finite.
    #[error("invalid input: {what}")]
    Invalid {
        /// What is wrong, in words.
        what: String,
    },
    /// Writing a file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file being written.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("cannot encode PNG {path}: {message}")]
    Png {
        /// The file being written.
        path: String,
        /// The encoder's message.
        message: String,
    },
    /// plotters failed (drawing or font).
    #[error("plot {path} failed: {message}")]
    Plot {
        /// The file being written.
        path: String,
        /// plotters' message.
        message: String,
    },
}

pub(crate) fn invalid(what: impl Into<String>) -> VizError {
    VizError::Invalid { what: what.into() }
}

/// A collision primitive and its placement in a link: the robot model's own types
/// (`quadgait-robot`), drawn as they are read from the URDF.
pub use quadgait_robot::{Collision, Shape};

/// A link and its collision primitives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkGeometry {
    /// Link name, as in the URDF.
    pub name: String,
    /// Collision primitives (may be empty: such a link is not drawn).
    pub collisions: Vec<Collision>,
}

/// The robot's drawable geometry: its links, in the order used by every [`Frame::poses`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotGeometry {
    /// Links, in pose order.
    pub links: Vec<LinkGeometry>,
}

/// World pose of a link: `p_world = position + R(rotation) * p_link`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Link frame origin in the world (m).
    pub position: [f32; 3],
    /// Unit quaternion `[w, x, y, z]`; normalised on use, a zero quaternion is rejected.
    pub rotation: [f32; 4],
}

impl Pose {
    /// Identity rotation at `position`.
    pub fn at(position: [f32; 3]) -> Self {
        Pose { position, rotation: [1.0, 0.0, 0.0, 0.0] }
    }

    /// From an nalgebra isometry (what DART's transforms convert to).
    pub fn from_isometry(iso: &nalgebra::Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation.quaternion();
        Pose {
            position: [t.x as f32, t.y as f32, t.z as f32],
            rotation: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
        }
    }

    /// From a position and a row-major 3x3 rotation matrix (must be a rotation, det = +1).
    pub fn from_matrix(position: [f64; 3], r: [[f64; 3]; 3]) -> Self {
        let m = nalgebra::Matrix3::from_fn(|i, j| r[i][j]);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(m);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
        Pose {
            position: [position[0] as f32, position[1] as f32, position[2] as f32],
            rotation: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
        }
    }
}

/// One logged instant of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Time since the trial start (s).
    pub t: f64,
    /// World pose of every link, in [`RobotGeometry::links`] order.
    pub poses: Vec<Pose>,
    /// Centre of mass in the world (m).
    pub com: [f64; 3],
    /// Measured or planned ZMP on the ground (m), if known.
    pub zmp: Option<[f64; 2]>,
}

/// A planned foothold: a square of side `side` centred at `xy` on the ground, turned by `yaw` about z.
///
/// `Default` (leg 0 at the origin, side 0, yaw 0) is only a base for `..Default::default()`: a side of 0
/// does not validate.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Foothold {
    /// Leg index, 0..4, in quadgait's order LF, LH, RF, RH ([`LEG_NAMES`]; used for the colour).
    pub leg: usize,
    /// Centre on the ground (m).
    pub xy: [f64; 2],
    /// Edge length (m), e.g. 0.02.
    pub side: f64,
    /// Planned touchdown time (s), if known; the replay highlights footholds already reached.
    pub t_touchdown: Option<f64>,
    /// Orientation of the square about z (rad, counter-clockwise from +x), e.g. the body's yaw when the
    /// foot is placed. 0 (the default, also when the JSON has no `yaw`) draws it axis-aligned, as before.
    #[serde(default)]
    pub yaw: f64,
}

impl Foothold {
    /// Corners `xy + R(yaw) (+-side/2, +-side/2)` (m), counter-clockwise, starting at (-, -).
    pub fn corners(&self) -> [[f64; 2]; 4] {
        square_corners(self.xy, self.side, self.yaw)
    }
}

/// Corners `c + R(yaw) (+-side/2, +-side/2)` of a square of edge `side` (m) centred at `c` (m), turned by
/// `yaw` (rad) about z, counter-clockwise from (-, -). With yaw 0 they are exactly `c +- side/2`.
pub(crate) fn square_corners(c: [f64; 2], side: f64, yaw: f64) -> [[f64; 2]; 4] {
    let h = 0.5 * side;
    let (s, co) = yaw.sin_cos();
    [[-h, -h], [h, -h], [h, h], [-h, h]].map(|[x, y]| [c[0] + co * x - s * y, c[1] + s * x + co * y])
}

/// Everything the replay page and the snapshots need.
///
/// `Default` (no frames, dt 0) is only a base for `..Default::default()`: it does not validate.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ReplayData {
    /// Caption shown on the page.
    pub title: String,
    /// Log period (s), e.g. 0.01.
    pub dt: f64,
    /// Robot geometry.
    pub robot: RobotGeometry,
    /// Frames, in increasing time.
    pub frames: Vec<Frame>,
    /// Planned footholds.
    pub footholds: Vec<Foothold>,
    /// Time the robot was judged fallen (s), `None` if it survived.
    pub fell_at: Option<f64>,
    /// Commanded pose path: `[x, y, yaw]` (m, m, rad) of the pose the command schedule integrates to, in
    /// order along the path, one per sample at any spacing (no times). Drawn on the ground beside the CoM
    /// trace, with heading marks (chevrons along the yaw); empty (the default, also when the JSON has no
    /// `command_path`) draws nothing.
    #[serde(default)]
    pub command_path: Vec<[f64; 3]>,
    /// Height of the ground plane (m), drawn checkered under the terrain boxes; 0 (the default, also when
    /// the JSON has no `ground_z`) is the plane z = 0.
    #[serde(default)]
    pub ground_z: f64,
    /// Static boxes of the terrain on the ground plane, drawn shaded in [`TERRAIN_COLOUR`]; the footholds,
    /// the ZMP path and the commanded path are drawn on their top. Empty (the default, also when the JSON
    /// has no `terrain`) draws none.
    #[serde(default)]
    pub terrain: Vec<TerrainBox>,
}

/// `x` is finite and > 0.
pub(crate) fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl ReplayData {
    /// Whether the ground is more than the plane z = 0: terrain boxes, or the plane at another height.
    pub fn has_terrain(&self) -> bool {
        !self.terrain.is_empty() || self.ground_z != 0.0
    }

    /// Height of the ground at (x, y) (m): the highest terrain box top over it, else [`Self::ground_z`].
    pub fn ground_height(&self, x: f64, y: f64) -> f64 {
        terrain::Surface::new(self.ground_z, &self.terrain).height(x, y)
    }

    /// Checks the data: at least one frame, increasing finite times, one pose per link,
    /// finite numbers (foothold yaws, command path points and the ground included), non-zero quaternions,
    /// positive sizes, terrain box rotations that are rotations.
    pub fn validate(&self) -> Result<(), VizError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid(format!("dt must be > 0, got {}", self.dt)));
        }
        if self.frames.is_empty() {
            return Err(invalid("no frames"));
        }
        for link in &self.robot.links {
            for c in &link.collisions {
                let ok = match c.shape {
                    Shape::Box { size } => size.iter().all(|s| s.is_finite() && *s > 0.0),
                    Shape::Cylinder { radius, length } => {
                        radius.is_finite() && radius > 0.0 && length.is_finite() && length > 0.0
                    }
                    Shape::Sphere { radius } => radius.is_finite() && radius > 0.0,
                };
                if !ok || !finite(&c.xyz) || !finite(&c.rpy) {
                    return Err(invalid(format!(
                        "link {}: collision with non-positive or non-finite size/origin",
                        link.name
                    )));
                }
            }
        }
        let n = self.robot.links.len();
        let mut last_t = f64::NEG_INFINITY;
        for (i, f) in self.frames.iter().enumerate() {
            if !f.t.is_finite() || f.t < last_t {
                return Err(invalid(format!("frame {i}: time {} not finite or decreasing", f.t)));
            }
            last_t = f.t;
            if f.poses.len() != n {
                return Err(invalid(format!("frame {i}: {} poses for {n} links", f.poses.len())));
            }
            for p in &f.poses {
                let ok_p = p.position.iter().all(|x| x.is_finite());
                let qn: f32 = p.rotation.iter().map(|x| x * x).sum();
                if !ok_p || !qn.is_finite() || qn < 1e-12 {
                    return Err(invalid(format!("frame {i}: non-finite pose or zero quaternion")));
                }
            }
            if !finite(&f.com) || f.zmp.is_some_and(|z| !finite(&z)) {
                return Err(invalid(format!("frame {i}: non-finite CoM or ZMP")));
            }
        }
        for (i, fh) in self.footholds.iter().enumerate() {
            if !(finite(&fh.xy) && positive(fh.side) && fh.yaw.is_finite()) || fh.leg > 3 {
                return Err(invalid(format!("foothold {i}: bad centre, side, yaw or leg index")));
            }
            if fh.t_touchdown.is_some_and(|t| !t.is_finite()) {
                return Err(invalid(format!("foothold {i}: non-finite touchdown time")));
            }
        }
        if self.fell_at.is_some_and(|t| !t.is_finite()) {
            return Err(invalid("fell_at not finite"));
        }
        if let Some(i) = self.command_path.iter().position(|p| !finite(p)) {
            return Err(invalid(format!("command path point {i}: not finite")));
        }
        if !self.ground_z.is_finite() {
            return Err(invalid(format!("ground_z {} not finite", self.ground_z)));
        }
        if let Some(i) = self.terrain.iter().position(|b| !b.is_valid()) {
            return Err(invalid(format!(
                "terrain box {i}: non-finite centre, non-positive half extent or a rotation that is not one"
            )));
        }
        Ok(())
    }
}

/// The four legs in quadgait's order: the index of [`Foothold::leg`] and [`LEG_COLOURS`].
pub const LEG_NAMES: [&str; 4] = ["LF", "LH", "RF", "RH"];

/// Colours of the four legs LF, LH, RF, RH (sRGB): red, green, blue, orange.
pub const LEG_COLOURS: [[u8; 3]; 4] = [[214, 39, 40], [44, 160, 44], [31, 119, 180], [255, 127, 14]];

/// Colour of the commanded path ([`ReplayData::command_path`], [`PlanPlot::command_path`]) in every
/// picture (sRGB): teal.
pub const COMMAND_PATH_COLOUR: [u8; 3] = [0, 140, 140];

/// Colour of the terrain's boxes ([`ReplayData::terrain`]) in the replay page and the snapshots (sRGB),
/// before shading: sand, unlike the robot's slate grey and leg colours and the grey-green ground plane.
pub const TERRAIN_COLOUR: [u8; 3] = [196, 170, 128];

/// Heading marks of a commanded `[x, y, yaw]` path: chevrons pointing along the commanded yaw, so they
/// show even where the yaw follows the path. One at the first point, then one at each point at least
/// [`MARK_EVERY`] m of path length or [`MARK_TURN`] rad of yaw past the previous mark (so turning on the
/// spot is marked too). A mark is `[left wing, tip, right wing]` on the ground (m): the tip at the point,
/// the wings [`MARK_DEPTH`] m behind it along the yaw and [`MARK_DEPTH`]/2 m to either side.
pub(crate) fn heading_marks(path: &[[f64; 3]]) -> Vec<[[f64; 2]; 3]> {
    let mut out = Vec::new();
    let (mut walked, mut last_yaw) = (f64::INFINITY, 0.0);
    for (i, p) in path.iter().enumerate() {
        if i > 0 {
            walked += (p[0] - path[i - 1][0]).hypot(p[1] - path[i - 1][1]);
        }
        if walked >= MARK_EVERY || (p[2] - last_yaw).abs() >= MARK_TURN {
            (walked, last_yaw) = (0.0, p[2]);
            let (s, c) = p[2].sin_cos();
            let (back, side) = (MARK_DEPTH, 0.5 * MARK_DEPTH);
            let wing = |k: f64| [p[0] - back * c - k * side * s, p[1] - back * s + k * side * c];
            out.push([wing(1.0), [p[0], p[1]], wing(-1.0)]);
        }
    }
    out
}

/// Path length between two heading marks of the commanded path (m).
pub(crate) const MARK_EVERY: f64 = 0.25;
/// Change of commanded yaw between two heading marks of the commanded path (rad).
pub(crate) const MARK_TURN: f64 = 0.3;
/// Depth of a heading mark of the commanded path, tip to wings along the yaw (m).
pub(crate) const MARK_DEPTH: f64 = 0.04;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_from_matrix_and_isometry_give_back_the_rotation() {
        let r = rpy_to_matrix([0.3, -0.7, 2.1]);
        let p = Pose::from_matrix([1.0, 2.0, 3.0], r);
        let back = quat_to_matrix(p.rotation.map(f64::from));
        for i in 0..3 {
            for j in 0..3 {
                assert!((back[i][j] - r[i][j]).abs() < 1e-6, "({i},{j}): {} vs {}", back[i][j], r[i][j]);
            }
        }
        let iso =
            nalgebra::Isometry3::new(nalgebra::Vector3::new(1.0, 2.0, 3.0), nalgebra::Vector3::new(0.0, 0.0, 0.5));
        let q = Pose::from_isometry(&iso);
        // rotation of 0.5 rad about z: w = cos 0.25, z = sin 0.25
        assert!((q.rotation[0] - 0.25f32.cos()).abs() < 1e-6 && (q.rotation[3] - 0.25f32.sin()).abs() < 1e-6);
        assert_eq!(q.position, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn foothold_corners_at_yaw_zero_are_exactly_centre_plus_minus_half_side_and_turn_about_the_centre() {
        let f = Foothold { leg: 1, xy: [0.3, -0.1], side: 0.02, t_touchdown: None, yaw: 0.0 };
        let h = 0.5 * f.side;
        let (x, y) = (f.xy[0], f.xy[1]);
        assert_eq!(f.corners(), [[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]]);
        // turned by 90 deg: the (+, -) corner goes to (+, +)
        let t = Foothold { yaw: std::f64::consts::FRAC_PI_2, ..f }.corners();
        assert!((t[1][0] - (x + h)).abs() < 1e-12 && (t[1][1] - (y + h)).abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn heading_marks_are_spaced_by_path_length_or_turn_and_point_along_the_yaw() {
        // 1 m along x in steps of 1/8 m (exact in binary), yaw 90 deg: marks at x = 0, 0.25, ..., 1, along +y
        let path: Vec<[f64; 3]> = (0..=8).map(|i| [0.125 * f64::from(i), 0.0, std::f64::consts::FRAC_PI_2]).collect();
        let marks = heading_marks(&path);
        assert_eq!(marks.len(), 5, "{marks:?}");
        for (k, [l, tip, r]) in marks.iter().enumerate() {
            assert_eq!(tip, &[0.25 * k as f64, 0.0], "mark {k}");
            // wings behind the tip (-y), left wing to the left of +y (-x)
            assert!((l[1] + MARK_DEPTH).abs() < 1e-12 && (r[1] + MARK_DEPTH).abs() < 1e-12, "mark {k}: {l:?} {r:?}");
            assert!(
                (l[0] - tip[0] + 0.5 * MARK_DEPTH).abs() < 1e-12 && (r[0] - tip[0] - 0.5 * MARK_DEPTH).abs() < 1e-12
            );
        }
        assert!(heading_marks(&[]).is_empty());
        // turning on the spot by 1 rad in 0.1 rad steps: the first point, then a point about every 0.3 rad
        let spin: Vec<[f64; 3]> = (0..=10).map(|i| [1.0, 2.0, 0.1 * f64::from(i)]).collect();
        let tips: Vec<[f64; 2]> = heading_marks(&spin).iter().map(|m| m[1]).collect();
        assert_eq!(tips, vec![[1.0, 2.0]; 4]);
    }

    #[test]
    fn replay_data_round_trips_through_json_in_the_urdf_like_shape_form() {
        let d = demo::trial(0.05, 0.01, true, true);
        let s = serde_json::to_string(&d).expect("serialise");
        let back: ReplayData = serde_json::from_str(&s).expect("parse");
        // serde_json's default float parsing may differ by an ulp: compare structure and values to 1e-12
        assert_eq!(back.robot, d.robot);
        assert_eq!(back.frames.len(), d.frames.len());
        assert_eq!(back.fell_at.is_some(), d.fell_at.is_some());
        for (a, b) in back.frames.iter().zip(&d.frames) {
            assert!((a.t - b.t).abs() < 1e-12 && (a.com[2] - b.com[2]).abs() < 1e-12);
            assert_eq!(a.poses, b.poses, "f32 poses are exact");
        }
        // a collision is written like the figures file: {"shape": "cylinder", "radius", "length", "xyz", "rpy"}
        let c: Collision = serde_json::from_str(
            r#"{"shape":"cylinder","length":0.1,"radius":0.05,"xyz":[0.227,0.116,0],"rpy":[0,1.5708,0]}"#,
        )
        .expect("collision");
        assert_eq!(c.shape, Shape::Cylinder { radius: 0.05, length: 0.1 });
    }

    #[test]
    fn terrain_round_trips_through_json_and_old_json_has_none() {
        let mut d = demo::trial(0.05, 0.01, false, false);
        d.ground_z = -0.02;
        d.terrain = vec![TerrainBox {
            rotation: rpy_to_matrix([0.0, -0.1, 0.3]),
            ..TerrainBox::axis_aligned([1.0, 0.0, -0.3], [0.5, 2.0, 0.3])
        }];
        d.validate().expect("valid");
        let back: ReplayData = serde_json::from_str(&serde_json::to_string(&d).expect("serialise")).expect("parse");
        assert_eq!((back.ground_z, back.terrain.len()), (-0.02, 1));
        for i in 0..3 {
            assert!((back.terrain[0].center[i] - d.terrain[0].center[i]).abs() < 1e-12);
            assert!((back.terrain[0].rotation[i][2] - d.terrain[0].rotation[i][2]).abs() < 1e-12);
        }
        let mut v = serde_json::to_value(&d).expect("to JSON");
        let obj = v.as_object_mut().expect("object");
        obj.remove("terrain");
        obj.remove("ground_z");
        let old: ReplayData = serde_json::from_value(v).expect("old JSON loads");
        assert!(old.terrain.is_empty() && old.ground_z == 0.0 && !old.has_terrain());
        assert!(ReplayData { ground_z: f64::NAN, ..d }.validate().is_err());
    }
}
