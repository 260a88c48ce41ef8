//! The robot model: what quadgait reads from a URDF (urdf-rs) — the 12 leg joints with their
//! limits, the total mass, the foot spheres and every link's collision primitives — and the
//! built-in ANYmal B description, embedded in the binary so that an installed `quadgait` needs
//! no source tree.
//!
//! Pure Rust: the DART crate builds its world from [`Robot::urdf_text`], the controller reads
//! joint limits and masses, and the replay draws [`Collision`] shapes, all from this one type.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The project's ANYmal B URDF (`urdf/anymal_b.urdf`), embedded at build time.
pub const ANYMAL_B_URDF: &str = include_str!("../../../urdf/anymal_b.urdf");

/// How [`Robot::path`] names the embedded model in messages.
pub const BUILTIN_NAME: &str = "<built-in anymal_b.urdf>";

/// Why a URDF could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Not valid URDF, or missing something quadgait needs.
    #[error("{path}: invalid URDF: {reason}")]
    Urdf { path: PathBuf, reason: String },
}

/// Number of generalized coordinates and velocities: 6 (free base, [rot(3), pos(3)]) + 12 joints.
pub const NDOF: usize = 18;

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

/// A collision primitive in its own frame (URDF conventions); sizes in m. Serialized with a
/// `shape` tag (`box`, `cylinder`, `sphere`), as the replay page reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Shape {
    /// Centred at the origin; full edge lengths `size` = (x, y, z), m.
    Box {
        /// Edge lengths, m.
        size: [f64; 3],
    },
    /// Centred at the origin, axis along local z.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Full length along local z, m.
        length: f64,
    },
    /// Centred at the origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
}

/// One collision primitive fixed to a link: `T_link_shape = (xyz, R(rpy))`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Collision {
    /// The primitive.
    #[serde(flatten)]
    pub shape: Shape,
    /// Origin in the link frame, m.
    pub xyz: [f64; 3],
    /// Fixed-axis roll, pitch, yaw in the link frame, rad (R = Rz(y) Ry(p) Rx(r)).
    pub rpy: [f64; 3],
}

/// Collision shapes of one link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShapes {
    pub link: String,
    pub shapes: Vec<Collision>,
}

/// What quadgait needs to know about the robot.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The URDF file it was read from ([`BUILTIN_NAME`] for the embedded model).
    pub path: PathBuf,
    /// The URDF text itself (handed to DART).
    pub urdf_text: String,
    /// The URDF as parsed once here (the Rust kinematic model reads its tree).
    pub urdf: urdf_rs::Robot,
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
    pub fn load(path: &Path) -> Result<Robot, RobotError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| RobotError::Io { path: path.to_path_buf(), source })?;
        Robot::from_text(path, text)
    }

    /// The embedded ANYmal B model ([`ANYMAL_B_URDF`]).
    pub fn builtin() -> Result<Robot, RobotError> {
        Robot::from_text(Path::new(BUILTIN_NAME), ANYMAL_B_URDF.to_string())
    }

    /// The file at `path`, or the embedded model when `path` is None.
    pub fn load_or_builtin(path: Option<&Path>) -> Result<Robot, RobotError> {
        match path {
            Some(p) => Robot::load(p),
            None => Robot::builtin(),
        }
    }

    /// Whether this is the embedded model (no folder to resolve URDF-relative files from).
    pub fn is_builtin(&self) -> bool {
        self.path == Path::new(BUILTIN_NAME)
    }

    /// Parse URDF text; `path` is only used in error messages.
    pub fn from_text(path: &Path, text: String) -> Result<Robot, RobotError> {
        let bad = |reason: String| RobotError::Urdf { path: path.to_path_buf(), reason };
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
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => Shape::Box { size: size.0 },
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        Shape::Cylinder { radius: *radius, length: *length }
                    }
                    urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                    other => return Err(bad(format!("link {}: unsupported collision geometry {other:?}", link.name))),
                };
                shapes.push(Collision { shape, xyz: c.origin.xyz.0, rpy: c.origin.rpy.0 });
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
                .find_map(|s| match s.shape {
                    Shape::Sphere { radius } => Some((radius, s.xyz)),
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
        Ok(Robot {
            path: path.to_path_buf(),
            urdf_text: text,
            urdf,
            joints,
            total_mass,
            foot_radius,
            foot_offsets,
            links,
        })
    }

    /// Effort limits of the 12 joints, N m, quadgait order.
    pub fn effort_limits(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.joints.get(i).map_or(0.0, |j| j.effort))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded model is the shipped file, parsed: 12 joints, four feet of one radius.
    #[test]
    fn builtin_model_is_the_shipped_urdf() {
        let r = Robot::builtin().expect("embedded URDF parses");
        assert!(r.is_builtin());
        assert_eq!(r.joints.len(), 12);
        assert!(r.foot_radius > 0.0);
        let file = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/anymal_b.urdf"))
            .expect("urdf/anymal_b.urdf");
        assert_eq!(r.urdf_text, file);
    }

    #[test]
    fn a_missing_file_names_it() {
        let e = Robot::load(Path::new("/nonexistent/robot.urdf")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/robot.urdf: cannot read"), "{e}");
    }

    /// The replay page reads shapes as `{"shape": "box", "size": [...], "xyz": .., "rpy": ..}`.
    #[test]
    fn collision_serializes_with_a_shape_tag() {
        let c = Collision { shape: Shape::Sphere { radius: 0.03 }, xyz: [0.0; 3], rpy: [0.0; 3] };
        let v = serde_json::to_value(&c).expect("json");
        assert_eq!(v["shape"], "sphere");
        assert_eq!(v["radius"], 0.03);
    }
}
