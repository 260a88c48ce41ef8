//! Trial → quadgait-viz: `replay.html` (3D replay page) and `snapshots.png` (six frames, 3 × 2) of a
//! DART trial, written by the trial's replay hook ([`write_visuals`] is a [`crate::run::ReplayHook`]).

use std::path::Path;

use quadgait_viz as viz;

use quadgait_dart::Robot;
use quadgait_terrain::Ground;

use crate::error::AppError;
use crate::run::TrialOutcome;
use crate::trial::{Frame, TrialFoothold};

/// Side of a drawn foothold square, m (the scenario's default `robot.foot_size`).
pub const FOOTHOLD_SIDE: f64 = 0.02;
/// Largest embedded pose payload, bytes before base64 (4/3 larger on the page): keeps a replay < 5 MB.
pub const MAX_POSE_BYTES: usize = 3_000_000;
/// Snapshot grid and image size, px.
pub const SNAPSHOT_GRID: (usize, usize) = (3, 2);
pub const SNAPSHOT_SIZE: (usize, usize) = (1200, 800);

fn invalid(what: String) -> AppError {
    AppError::Input { key: "replay".into(), reason: what }
}

/// The drawable geometry: every URDF link that has a DART body in `names` (body order of the frames)
/// and at least one collision shape, in URDF order, with the index of its body in each frame.
pub fn geometry(robot: &Robot, names: &[&str]) -> (viz::RobotGeometry, Vec<usize>) {
    let mut links = Vec::new();
    let mut index = Vec::new();
    for l in &robot.links {
        let Some(i) = names.iter().position(|n| *n == l.link) else { continue };
        if l.shapes.is_empty() {
            continue;
        }
        links.push(viz::LinkGeometry { name: l.link.clone(), collisions: l.shapes.clone() });
        index.push(i);
    }
    (viz::RobotGeometry { links }, index)
}

/// World pose of a row-major 4 × 4 transform `[R p; 0 1]` (m); `None` if not finite.
pub fn pose_of(m: &[f64; 16]) -> Option<viz::Pose> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let r = [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]];
    Some(viz::Pose::from_matrix([m[3], m[7], m[11]], r))
}

/// Every `stride`-th frame (and the last) such that `frames × links × 28 bytes` ≤ [`MAX_POSE_BYTES`].
pub fn frame_stride(frames: usize, links: usize) -> usize {
    let per_frame = (links * 28).max(1);
    let allowed = (MAX_POSE_BYTES / per_frame).max(2);
    frames.div_ceil(allowed).max(1)
}

/// ReplayData of a trial: geometry from the URDF's collision shapes, poses per frame in link order,
/// CoM and ZMP traces, footholds, the fall time and the ground (the `[terrain]` in the summary's options).
pub fn replay_data(outcome: &TrialOutcome, robot: &Robot, title: &str) -> Result<viz::ReplayData, AppError> {
    let zmp = outcome.zmp();
    let ground = Ground::new(&outcome.summary.options.terrain);
    let log = TrialLog {
        frames: &outcome.frames,
        zmp: &zmp,
        footholds: &outcome.footholds,
        fell_at: outcome.summary.trial.fall_time_s,
        command_path: &outcome.command_path,
        ground: &ground,
    };
    replay_data_of(&log, robot, title)
}

/// The parts of a [`TrialOutcome`] a replay shows.
#[derive(Debug, Clone, Copy)]
pub struct TrialLog<'a> {
    pub frames: &'a [Frame],
    /// ZMP per frame (missing entries: unknown), m.
    pub zmp: &'a [Option<[f64; 2]>],
    pub footholds: &'a [TrialFoothold],
    /// s.
    pub fell_at: Option<f64>,
    /// The commanded pose (x, y m; yaw rad) along the run, empty without a command schedule.
    pub command_path: &'a [[f64; 3]],
    /// The ground the trial ran on (its plane and static boxes are drawn).
    pub ground: &'a Ground,
}

/// [`replay_data`] from the log's parts: poses are matched to the URDF's links by body name.
pub fn replay_data_of(log: &TrialLog<'_>, robot: &Robot, title: &str) -> Result<viz::ReplayData, AppError> {
    let first = log.frames.first().ok_or_else(|| invalid("the trial logged no frame".into()))?;
    let names: Vec<&str> = first.poses.iter().map(|(n, _)| n.as_str()).collect();
    let (geom, index) = geometry(robot, &names);
    let n = log.frames.len();
    let stride = frame_stride(n, geom.links.len());
    let picks: Vec<usize> = (0..n).step_by(stride).chain(((n - 1) % stride != 0).then_some(n - 1)).collect();
    let mut frames = Vec::with_capacity(picks.len());
    for &k in &picks {
        let f = &log.frames[k];
        let mut poses = Vec::with_capacity(index.len());
        for (&i, link) in index.iter().zip(&geom.links) {
            let (name, m) = f.poses.get(i).ok_or_else(|| invalid(format!("frame {k}: no pose of {}", link.name)))?;
            if *name != link.name {
                return Err(invalid(format!("frame {k}: body {i} is {name}, expected {}", link.name)));
            }
            poses.push(pose_of(m).ok_or_else(|| invalid(format!("frame {k}: non-finite pose of {name}")))?);
        }
        let zmp = log.zmp.get(k).copied().flatten();
        frames.push(viz::Frame { t: f.time, poses, com: f.com, zmp });
    }
    let dt = match log.frames.get(1) {
        Some(f1) if f1.time > first.time => (f1.time - first.time) * stride as f64,
        _ => 0.01,
    };
    let footholds = log
        .footholds
        .iter()
        .map(|f| viz::Foothold { leg: f.leg, xy: f.xy, side: FOOTHOLD_SIDE, t_touchdown: f.t_touchdown, yaw: f.yaw })
        .collect();
    let command_path = log.command_path.to_vec();
    let terrain = log
        .ground
        .boxes()
        .iter()
        .map(|b| viz::TerrainBox { center: b.center, half_extents: b.half_extents, rotation: b.rotation })
        .collect();
    let data = viz::ReplayData {
        title: title.to_string(),
        dt,
        robot: geom,
        frames,
        footholds,
        fell_at: log.fell_at,
        command_path,
        ground_z: log.ground.plane_z(),
        terrain,
    };
    data.validate().map_err(|e| invalid(e.to_string()))?;
    Ok(data)
}

fn viz_err(path: &Path) -> impl FnOnce(viz::VizError) -> AppError + '_ {
    move |e| AppError::Io { path: path.to_path_buf(), source: std::io::Error::other(e.to_string()) }
}

/// The replay hook: `dir/replay.html` and `dir/snapshots.png` of a trial.
pub fn write_visuals(outcome: &TrialOutcome, robot: &Robot, dir: &Path) -> Result<(), AppError> {
    let data = write_replay_data(outcome, robot, dir)?;
    let png = dir.join("snapshots.png");
    let ((c, r), (w, h)) = (SNAPSHOT_GRID, SNAPSHOT_SIZE);
    viz::render_snapshots(&png, &data, c, r, w, h).map_err(viz_err(&png))?;
    Ok(())
}

/// replay.html alone, no snapshot strip (`quadgait trial --no-snapshots`, a sweep's trials).
pub fn write_replay(outcome: &TrialOutcome, robot: &Robot, dir: &Path) -> Result<(), AppError> {
    write_replay_data(outcome, robot, dir).map(|_| ())
}

/// Writes `dir`/replay.html and returns the replay's data, titled with the folder's name and the
/// trial's end.
fn write_replay_data(outcome: &TrialOutcome, robot: &Robot, dir: &Path) -> Result<viz::ReplayData, AppError> {
    let name = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let s = &outcome.summary.trial;
    let verdict = match s.fall_time_s {
        Some(t) => format!("fell at {t:.2} s"),
        None => format!("{:.1} s, did not fall", s.duration_s),
    };
    let data = replay_data(outcome, robot, &format!("{name}: {verdict}"))?;
    let html = dir.join("replay.html");
    viz::write_replay_html(&html, &data).map_err(viz_err(&html))?;
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_of_reads_a_row_major_transform() {
        // rotation of 90 deg about z, then a translation (1, 2, 3): x_link maps to +y_world
        let m = [0.0, -1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0];
        let p = pose_of(&m).expect("finite");
        assert_eq!(p.position, [1.0, 2.0, 3.0]);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let q = p.rotation;
        assert!((q[0] - s).abs() < 1e-6 && q[1].abs() < 1e-6 && q[2].abs() < 1e-6 && (q[3] - s).abs() < 1e-6);
        let mut bad = m;
        bad[5] = f64::NAN;
        assert!(pose_of(&bad).is_none());
    }

    fn translation(x: f64, y: f64, z: f64) -> [f64; 16] {
        [1.0, 0.0, 0.0, x, 0.0, 1.0, 0.0, y, 0.0, 0.0, 1.0, z, 0.0, 0.0, 0.0, 1.0]
    }

    #[test]
    fn poses_follow_the_urdf_link_order_whatever_the_body_order() {
        let robot = Robot::builtin().expect("URDF");
        // bodies in reverse URDF order, link i at x = i (its URDF index), plus one body the URDF lacks
        let mut bodies: Vec<(String, [f64; 16])> = robot
            .links
            .iter()
            .enumerate()
            .rev()
            .map(|(i, l)| (l.link.clone(), translation(i as f64, 0.0, 0.5)))
            .collect();
        bodies.push(("not_in_urdf".into(), translation(-9.0, 0.0, 0.0)));
        let frames: Vec<Frame> =
            (0..3).map(|k| Frame { time: 0.01 * k as f64, com: [0.0, 0.0, 0.5], poses: bodies.clone() }).collect();
        // ZMP known for the first frame only; the footholds of a stand
        let feet: Vec<TrialFoothold> =
            (0..4).map(|leg| TrialFoothold { leg, xy: [leg as f64, 0.0], t_touchdown: None, yaw: 0.0 }).collect();
        let log = TrialLog {
            frames: &frames,
            zmp: &[Some([0.1, 0.2])],
            footholds: &feet,
            fell_at: Some(0.02),
            command_path: &[],
            ground: &Ground::flat(),
        };
        let d = replay_data_of(&log, &robot, "t").expect("replay data");
        let drawn: Vec<&str> = robot.links.iter().filter(|l| !l.shapes.is_empty()).map(|l| l.link.as_str()).collect();
        let names: Vec<&str> = d.robot.links.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, drawn, "URDF order, shape-less links left out");
        for f in &d.frames {
            for (p, l) in f.poses.iter().zip(&d.robot.links) {
                let i = robot.links.iter().position(|r| r.link == l.name).expect("URDF link");
                assert_eq!(p.position, [i as f32, 0.0, 0.5], "pose of {}", l.name);
            }
        }
        assert_eq!(d.frames.iter().map(|f| f.zmp).collect::<Vec<_>>(), vec![Some([0.1, 0.2]), None, None]);
        assert!((d.dt - 0.01).abs() < 1e-12);
        assert_eq!(d.fell_at, Some(0.02));
        assert_eq!(d.footholds.len(), 4);
        assert_eq!(d.footholds[2].xy, [2.0, 0.0]);

        // a non-finite pose is an error naming the body, not a panic or a NaN on the page
        let mut bad = frames.clone();
        bad[1].poses[0].1[3] = f64::NAN;
        let log = TrialLog { frames: &bad, ..log };
        let e = replay_data_of(&log, &robot, "t").expect_err("NaN pose");
        assert!(e.to_string().contains(&bad[1].poses[0].0), "{e}");
        let log = TrialLog { frames: &[], ..log };
        assert!(replay_data_of(&log, &robot, "t").is_err());
    }

    #[test]
    fn the_replay_draws_the_ground_the_trial_ran_on() {
        use quadgait_terrain::{Terrain, TerrainKind};
        let robot = Robot::builtin().expect("URDF");
        let bodies: Vec<(String, [f64; 16])> =
            robot.links.iter().map(|l| (l.link.clone(), translation(0.0, 0.0, 0.5))).collect();
        let frames = vec![Frame { time: 0.0, com: [0.0, 0.0, 0.5], poses: bodies }];
        let flat = Ground::flat();
        let log =
            TrialLog { frames: &frames, zmp: &[], footholds: &[], fell_at: None, command_path: &[], ground: &flat };
        let d = replay_data_of(&log, &robot, "flat").expect("replay data");
        assert!(d.terrain.is_empty() && d.ground_z == 0.0 && !d.has_terrain());
        for kind in [TerrainKind::Steps, TerrainKind::Blocks, TerrainKind::Slope] {
            let ground = Ground::new(&Terrain { kind, step_count: 2, slope_deg: 5.0, ..Terrain::default() });
            let d = replay_data_of(&TrialLog { ground: &ground, ..log }, &robot, "terrain").expect("replay data");
            assert_eq!(d.ground_z, ground.plane_z(), "{kind:?}");
            let boxes = ground.boxes();
            assert_eq!(d.terrain.len(), boxes.len(), "{kind:?}");
            for (v, b) in d.terrain.iter().zip(&boxes) {
                assert_eq!((v.center, v.half_extents, v.rotation), (b.center, b.half_extents, b.rotation));
            }
            // the drawn surface is the ground's height field
            for (x, y) in [(0.05, 0.05), (0.7, 0.1), (1.3, -0.3), (3.1, 0.5)] {
                let (h, g) = (d.ground_height(x, y), ground.height_at(x, y));
                assert!((h - g).abs() < 1e-9, "{kind:?} at ({x}, {y}): drawn {h}, ground {g}");
            }
        }
    }

    #[test]
    fn frame_stride_keeps_the_pose_payload_under_its_cap() {
        for (frames, links) in [(2001, 22), (20001, 22), (1, 22), (5, 0), (200_001, 40)] {
            let s = frame_stride(frames, links);
            let kept = frames.div_ceil(s) + 1;
            assert!(kept * links * 28 <= MAX_POSE_BYTES + links * 28, "{frames} x {links}: stride {s}");
        }
        assert_eq!(frame_stride(2001, 22), 1, "a 20 s trial at 100 Hz fits whole");
    }
}
