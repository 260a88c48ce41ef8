//! Robot model read from the URDF with urdf-rs: joints, limits, mass, foot
//! sphere, collision shapes per link (for the replay).

use std::path::{Path, PathBuf};

use crate::error::AppError;

/// Legs in quadgait's order, used everywhere on the Rust side.
pub const LEGS: [&str; 4] = ["LF", "LH", "RF", "RH"];
/// Joints of one leg in quadgait's order.
pub const LEG_JOINTS: [&str; 3] = ["HAA", "HFE", "KFE"];

/// The 12 actuated joint names in quadgait's order:
/// LF_HAA, LF_HFE, LF_KFE, LH_HAA, ..., RH_KFE.
pub fn joint_names() -> [String; 12] {
    std::array::from_fn(|i| format!("{}_{}", LEGS[i / 3], LEG_JOINTS[i % 3]))
}

/// Foot link name of leg `leg` (0..4 in [`LEGS`] order), e.g. "LF_FOOT".
pub fn foot_link(leg: usize) -> String {
    format!("{}_FOOT", LEGS[leg % 4])
}

/// Limits of one revolute joint as written in the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    pub name: String,
    /// Unit rotation axis in the joint frame.
    pub axis: [f64; 3],
    /// Position limits, rad.
    pub lower: f64,
    pub upper: f64,
    /// Effort limit, N m (the URDF `effort`; quadgait's URDF uses the peak limit).
    pub effort: f64,
    /// Velocity limit, rad/s.
    pub velocity: f64,
}

/// A primitive collision shape; sizes in m.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeKind {
    /// Full edge lengths.
    Box {
        size: [f64; 3],
    },
    /// Axis along the shape frame's z.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
}

/// A collision shape placed in its link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    pub kind: ShapeKind,
    /// Origin in the link frame, m.
    pub xyz: [f64; 3],
    /// Fixed-axis roll, pitch, yaw, rad (R = Rz(y) Ry(p) Rx(r)).
    pub rpy: [f64; 3],
}

/// Collision shapes of one link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShapes {
    pub link: String,
    pub shapes: Vec<CollisionShape>,
}

/// What quadgait needs to know about the robot.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The URDF file it was read from.
    pub path: PathBuf,
    /// The URDF text itself (handed to DART).
    pub urdf_text: String,
    /// The 12 leg joints in quadgait's order.
    pub joints: Vec<JointInfo>,
    /// Sum of all link masses, kg.
    pub total_mass: f64,
    /// Radius of the foot spheres, m (all four must agree).
    pub foot_radius: f64,
    /// Centre of each foot sphere in its FOOT link frame, m, [`LEGS`] order.
    pub foot_offsets: [[f64; 3]; 4],
    /// Collision shapes of every link, in URDF order.
    pub links: Vec<LinkShapes>,
}

impl Robot {
    /// Read and check a URDF file. A missing file or a URDF without the 12
    /// leg joints or the four foot spheres is an error naming the file.
    pub fn load(path: &Path) -> Result<Robot, AppError> {
        let text = std::fs::read_to_string(path).map_err(|source| AppError::Io { path: path.to_path_buf(), source })?;
        Robot::from_text(path, text)
    }

    /// Parse URDF text; `path` is only used in error messages.
    pub fn from_text(path: &Path, text: String) -> Result<Robot, AppError> {
        let bad = |reason: String| AppError::Urdf { path: path.to_path_buf(), reason };
        let urdf = urdf_rs::read_from_string(&text).map_err(|e| bad(e.to_string()))?;
        let mut total_mass = 0.0;
        let mut links = Vec::with_capacity(urdf.links.len());
        for link in &urdf.links {
            let m = link.inertial.mass.value;
            if !m.is_finite() || m < 0.0 {
                return Err(bad(format!("link {} has mass {m}", link.name)));
            }
            total_mass += m;
            let mut shapes = Vec::new();
            for c in &link.collision {
                let kind = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => ShapeKind::Box { size: size.0 },
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        ShapeKind::Cylinder { radius: *radius, length: *length }
                    }
                    urdf_rs::Geometry::Sphere { radius } => ShapeKind::Sphere { radius: *radius },
                    other => return Err(bad(format!("link {}: unsupported collision geometry {other:?}", link.name))),
                };
                shapes.push(CollisionShape { kind, xyz: c.origin.xyz.0, rpy: c.origin.rpy.0 });
            }
            links.push(LinkShapes { link: link.name.clone(), shapes });
        }
        let mut joints = Vec::with_capacity(12);
        for name in joint_names() {
            let j =
                urdf.joints.iter().find(|j| j.name == name).ok_or_else(|| bad(format!("joint {name} is missing")))?;
            if j.joint_type != urdf_rs::JointType::Revolute {
                return Err(bad(format!("joint {name} is not revolute")));
            }
            let l = &j.limit;
            if !(l.effort.is_finite() && l.effort > 0.0) {
                return Err(bad(format!("joint {name} has effort limit {}", l.effort)));
            }
            joints.push(JointInfo {
                name: name.clone(),
                axis: j.axis.xyz.0,
                lower: l.lower,
                upper: l.upper,
                effort: l.effort,
                velocity: l.velocity,
            });
        }
        let mut foot_radius = None;
        let mut foot_offsets = [[0.0; 3]; 4];
        for (leg, offset) in foot_offsets.iter_mut().enumerate() {
            let name = foot_link(leg);
            let link = links.iter().find(|l| l.link == name).ok_or_else(|| bad(format!("link {name} is missing")))?;
            let sphere = link
                .shapes
                .iter()
                .find_map(|s| match s.kind {
                    ShapeKind::Sphere { radius } => Some((radius, s.xyz)),
                    _ => None,
                })
                .ok_or_else(|| bad(format!("link {name} has no collision sphere")))?;
            match foot_radius {
                None => foot_radius = Some(sphere.0),
                Some(r) if (r - sphere.0).abs() > 1e-12 => {
                    return Err(bad(format!("foot spheres differ in radius ({r} m vs {} m at {name})", sphere.0)))
                }
                Some(_) => {}
            }
            *offset = sphere.1;
        }
        let foot_radius = foot_radius.ok_or_else(|| bad("no feet".to_string()))?;
        if foot_radius.is_nan() || foot_radius <= 0.0 {
            return Err(bad(format!("foot radius {foot_radius} m is not positive")));
        }
        Ok(Robot { path: path.to_path_buf(), urdf_text: text, joints, total_mass, foot_radius, foot_offsets, links })
    }

    /// Effort limits of the 12 joints, N m, quadgait order.
    pub fn effort_limits(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.joints.get(i).map_or(0.0, |j| j.effort))
    }
}
