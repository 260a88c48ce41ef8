//! Synthetic trials for tests and demos: a box body and four legs that trot forward, optionally falling.

use crate::geom::{add, mul_mm, mul_mv, rpy_to_matrix, Mat3};
use crate::{
    Collision, Foothold, Frame, LinkGeometry, PlanPlot, PlanSample, Pose, ReplayData, RobotGeometry, Shape, TerrainBox,
    ZmpBox,
};

const HIP: [[f64; 2]; 4] = [[0.3, 0.2], [-0.3, 0.2], [0.3, -0.2], [-0.3, -0.2]];
const LEGS: [&str; 4] = crate::LEG_NAMES;
/// Body height above the ground while standing (m).
pub const BODY_Z: f64 = 0.45;
/// Forward speed (m/s).
pub const SPEED: f64 = 0.1;
/// Gait period (s): each diagonal pair steps once per half period.
pub const PERIOD: f64 = 0.8;

fn box_at(size: [f64; 3], xyz: [f64; 3]) -> Collision {
    Collision { shape: Shape::Box { size }, xyz, rpy: [0.0; 3] }
}

/// Robot geometry: `base` (one box 0.6 x 0.3 x 0.15 m), then per leg `XX_THIGH` (cylinder r 0.03, 0.22 m,
/// hanging down from its frame), `XX_SHANK` (same) and `XX_FOOT` (sphere r 0.03); with `extra` = true also
/// `XX_HIP` (sphere r 0.05) and `XX_KNEE` (sphere r 0.04) per leg, `imu` (small box) and `base_inertia`
/// (no shapes): 22 links with shapes + 1 without, as many as ANYmal B. Link frames of thigh and shank sit at their upper joint.
pub fn robot(extra: bool) -> RobotGeometry {
    let mut links =
        vec![LinkGeometry { name: "base".into(), collisions: vec![box_at([0.6, 0.3, 0.15], [0.0, 0.0, 0.0])] }];
    let seg = |r: f64| Collision {
        shape: Shape::Cylinder { radius: r, length: 0.22 },
        xyz: [0.0, 0.0, -0.11],
        rpy: [0.0; 3],
    };
    for leg in LEGS {
        if extra {
            links.push(LinkGeometry {
                name: format!("{leg}_HIP"),
                collisions: vec![Collision { shape: Shape::Sphere { radius: 0.05 }, xyz: [0.0; 3], rpy: [0.0; 3] }],
            });
        }
        links.push(LinkGeometry { name: format!("{leg}_THIGH"), collisions: vec![seg(0.035)] });
        if extra {
            links.push(LinkGeometry {
                name: format!("{leg}_KNEE"),
                collisions: vec![Collision { shape: Shape::Sphere { radius: 0.04 }, xyz: [0.0; 3], rpy: [0.0; 3] }],
            });
        }
        links.push(LinkGeometry { name: format!("{leg}_SHANK"), collisions: vec![seg(0.025)] });
        links.push(LinkGeometry {
            name: format!("{leg}_FOOT"),
            collisions: vec![Collision { shape: Shape::Sphere { radius: 0.03 }, xyz: [0.0; 3], rpy: [0.0; 3] }],
        });
    }
    if extra {
        links.push(LinkGeometry { name: "imu".into(), collisions: vec![box_at([0.06, 0.06, 0.02], [0.0, 0.0, 0.01])] });
        links.push(LinkGeometry { name: "base_inertia".into(), collisions: vec![] });
    }
    RobotGeometry { links }
}

fn quat_from_matrix(r: &Mat3) -> [f32; 4] {
    Pose::from_matrix([0.0; 3], *r).rotation
}

/// A `duration` s trial at `dt` s of [`robot`]`(extra)` trotting along +x at [`SPEED`]; with `fall`, from
/// 70 % of the duration the whole robot rolls about its x axis to 90 deg within 0.5 s and drops its body
/// to z = 0.15 m, and `fell_at` is set to that instant. The ZMP is the CoM ground projection shifted by
/// 0.02 sin(2 pi t / PERIOD) in y; footholds every half period per diagonal pair.
pub fn trial(duration: f64, dt: f64, extra: bool, fall: bool) -> ReplayData {
    let robot = robot(extra);
    let n = (duration / dt).round().max(1.0) as usize + 1;
    let t_fall = 0.7 * duration;
    let mut frames = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        let x = SPEED * t;
        let (roll, z) = if fall && t > t_fall {
            let s = ((t - t_fall) / 0.5).min(1.0);
            (s * std::f64::consts::FRAC_PI_2, BODY_Z + s * (0.15 - BODY_Z))
        } else {
            (0.0, BODY_Z)
        };
        let rb = rpy_to_matrix([roll, 0.0, 0.0]);
        let pb = [x, 0.0, z];
        let world = |r_local: &Mat3, p_local: [f64; 3]| {
            let r = mul_mm(&rb, r_local);
            let p = add(mul_mv(&rb, p_local), pb);
            Pose { position: p.map(|v| v as f32), rotation: quat_from_matrix(&r) }
        };
        let ident = rpy_to_matrix([0.0; 3]);
        let mut poses = vec![world(&ident, [0.0; 3])];
        for (i, hip_xy) in HIP.iter().enumerate() {
            // diagonal pairs LF+RH (0, 3) and LH+RF (1, 2) swing in antiphase: hip pitch oscillates
            let phase = if i == 0 || i == 3 { 0.0 } else { std::f64::consts::PI };
            let w = std::f64::consts::TAU / PERIOD;
            let q_hip = 0.25 * (w * t + phase).sin();
            let q_knee = -0.5 - 0.2 * (w * t + phase).cos().max(0.0);
            let hip = [hip_xy[0], hip_xy[1], -0.07];
            let r_th = rpy_to_matrix([0.0, q_hip, 0.0]);
            let knee = add(hip, mul_mv(&r_th, [0.0, 0.0, -0.22]));
            let r_sh = mul_mm(&r_th, &rpy_to_matrix([0.0, -q_knee, 0.0]));
            let foot = add(knee, mul_mv(&r_sh, [0.0, 0.0, -0.22]));
            if extra {
                poses.push(world(&ident, hip));
            }
            poses.push(world(&r_th, hip));
            if extra {
                poses.push(world(&ident, knee));
            }
            poses.push(world(&r_sh, knee));
            poses.push(world(&ident, foot));
        }
        if extra {
            poses.push(world(&ident, [0.0, 0.0, 0.075]));
            poses.push(world(&ident, [0.0, 0.0, 0.0]));
        }
        let com = add(pb, mul_mv(&rb, [0.0, 0.0, -0.02]));
        let zmp = [com[0], 0.02 * (std::f64::consts::TAU * t / PERIOD).sin()];
        frames.push(Frame { t, poses, com, zmp: Some(zmp) });
    }
    ReplayData {
        title: format!("synthetic trot, {duration} s{}", if fall { ", falls" } else { "" }),
        dt,
        robot,
        frames,
        footholds: footholds(duration),
        fell_at: if fall { Some(t_fall) } else { None },
        command_path: vec![],
        ground_z: 0.0,
        terrain: vec![],
    }
}

/// Terrain beside [`trial`]'s path (it walks on the plane z = 0 between them): on the left (y 0.45 ..
/// 0.75) a row of blocks from x = -0.5 every 0.4 m, 0.3 m long, their tops at 0.04, 0.08, ... m (sunk
/// 0.3 m below z = 0), and on the right a slab 3 m x 0.6 m x 0.1 m turned -0.2 rad about z (away from
/// the path) and climbing 10 deg along its length, its top 0.1 m high at its low end, centred at
/// (0, -0.75).
pub fn terrain() -> Vec<TerrainBox> {
    let mut out: Vec<TerrainBox> = (0..5)
        .map(|i| {
            let top = 0.04 * f64::from(i + 1);
            let x = -0.5 + 0.4 * f64::from(i);
            TerrainBox::axis_aligned([x + 0.15, 0.6, 0.5 * (top - 0.3)], [0.15, 0.15, 0.5 * (top + 0.3)])
        })
        .collect();
    let r = mul_mm(&rpy_to_matrix([0.0, 0.0, -0.2]), &rpy_to_matrix([0.0, -10f64.to_radians(), 0.0]));
    let h = [1.5, 0.3, 0.05];
    let c = mul_mv(&r, [h[0], 0.0, 0.0]);
    out.push(TerrainBox { center: [c[0], -0.75 + c[1], 0.1 + c[2] - h[2]], half_extents: h, rotation: r });
    out
}

fn footholds(duration: f64) -> Vec<Foothold> {
    let half = 0.5 * PERIOD;
    let steps = (duration / half).floor() as usize;
    let mut out = Vec::new();
    for s in 0..=steps {
        let t = s as f64 * half;
        for (i, h) in HIP.iter().enumerate() {
            let moves = (s % 2 == 0) == (i == 0 || i == 3);
            if s == 0 || moves {
                out.push(Foothold { leg: i, xy: [h[0] + SPEED * t, h[1]], side: 0.02, t_touchdown: Some(t), yaw: 0.0 });
            }
        }
    }
    out
}

/// A plan for the plan plots matching [`trial`]: footholds, one ZMP square of side 0.02 m per half
/// period at the CoM, and samples every `dt` with the band `zmp +- 0.01`.
pub fn plan(duration: f64, dt: f64) -> PlanPlot {
    let n = (duration / dt).round().max(1.0) as usize + 1;
    let samples = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let zmp = [SPEED * t, 0.02 * (std::f64::consts::TAU * t / PERIOD).sin()];
            let com = [SPEED * t, 0.6 * zmp[1]];
            PlanSample {
                t,
                com,
                zmp,
                zmp_min: Some([zmp[0] - 0.01, zmp[1] - 0.01]),
                zmp_max: Some([zmp[0] + 0.01, zmp[1] + 0.01]),
            }
        })
        .collect();
    let half = 0.5 * PERIOD;
    let zmp_squares = (0..=(duration / half).floor() as usize)
        .map(|s| ZmpBox { center: [SPEED * s as f64 * half, 0.0], side: 0.02, theta: 0.0 })
        .collect();
    PlanPlot {
        title: format!("synthetic trot plan, {duration} s"),
        footholds: footholds(duration),
        zmp_squares,
        samples,
        replaced: vec![],
        command_path: vec![],
    }
}

/// Body pose `[x, y, yaw]` (m, m, rad) at time `t` (s) on an arc at [`SPEED`] turning at `yaw_rate`
/// (rad/s), from the origin facing +x (a straight line for a zero rate).
pub fn arc_pose(t: f64, yaw_rate: f64) -> [f64; 3] {
    let yaw = yaw_rate * t;
    if yaw_rate.abs() < 1e-12 {
        return [SPEED * t, 0.0, 0.0];
    }
    let r = SPEED / yaw_rate;
    [r * yaw.sin(), r * (1.0 - yaw.cos()), yaw]
}

/// A steered plan like [`plan`] but along an arc turning at `yaw_rate` (rad/s) ([`arc_pose`]): the
/// footholds are the hips turned with the body's yaw at each touchdown and carry that yaw, the ZMP
/// squares are at the body's position turned by its yaw, the ZMP sways sideways in the body frame, and
/// the command path is the arc sampled every `dt`.
pub fn turning_plan(duration: f64, dt: f64, yaw_rate: f64) -> PlanPlot {
    let n = (duration / dt).round().max(1.0) as usize + 1;
    let sway = |t: f64| 0.02 * (std::f64::consts::TAU * t / PERIOD).sin();
    let samples = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let [x, y, yaw] = arc_pose(t, yaw_rate);
            let (s, c) = yaw.sin_cos();
            let zmp = [x - s * sway(t), y + c * sway(t)];
            let com = [x - 0.6 * s * sway(t), y + 0.6 * c * sway(t)];
            PlanSample {
                t,
                com,
                zmp,
                zmp_min: Some([zmp[0] - 0.01, zmp[1] - 0.01]),
                zmp_max: Some([zmp[0] + 0.01, zmp[1] + 0.01]),
            }
        })
        .collect();
    let half = 0.5 * PERIOD;
    let steps = (duration / half).floor() as usize;
    let mut feet = Vec::new();
    let mut zmp_squares = Vec::new();
    for st in 0..=steps {
        let t = st as f64 * half;
        let [x, y, yaw] = arc_pose(t, yaw_rate);
        let (s, c) = yaw.sin_cos();
        zmp_squares.push(ZmpBox { center: [x, y], side: 0.02, theta: yaw });
        for (i, h) in HIP.iter().enumerate() {
            let moves = (st % 2 == 0) == (i == 0 || i == 3);
            if st == 0 || moves {
                let xy = [x + c * h[0] - s * h[1], y + s * h[0] + c * h[1]];
                feet.push(Foothold { leg: i, xy, side: 0.02, t_touchdown: Some(t), yaw });
            }
        }
    }
    PlanPlot {
        title: format!("synthetic turning plan, {duration} s at {yaw_rate} rad/s"),
        footholds: feet,
        zmp_squares,
        samples,
        replaced: vec![],
        command_path: (0..n).map(|k| arc_pose(k as f64 * dt, yaw_rate)).map(|p| [p[0], p[1]]).collect(),
    }
}
