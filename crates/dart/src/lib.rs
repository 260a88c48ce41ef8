//! The DART bridge (the only `#[cxx::bridge]` of quadgait, and the only crate that knows C++) and
//! its safe wrapper [`Sim`], plus the whole-body IK ([`ik`]) and the URDF's kinematics and
//! Coriolis + gravity terms in Rust ([`kinematics`], in DART's conventions, tested against it).
//!
//! # DOF layout (one layout, used everywhere on the Rust side)
//! Generalized positions `q` (18): `[r(3), p(3), LF_HAA, LF_HFE, LF_KFE,
//! LH_HAA, LH_HFE, LH_KFE, RF_..., RH_...]` where `r` is the exponential
//! coordinates (rad) of the base rotation in the world and `p` the base
//! origin in the world (m): DART's FreeJoint positions.
//! Generalized velocities `v` (18): `[ω_b(3), v_b(3), joint rates(12)]` with
//! ω_b, v_b the base's angular (rad/s) and linear (m/s) velocity expressed in
//! the base frame (DART's FreeJoint velocities); joints in the same order as
//! `q`. Jacobians, mass matrix and Coriolis+gravity all use these columns.
//!
//! # What differs from the default world only when asked
//! [`Sim::add_ground_boxes`] (static terrain boxes on top of the ground plane),
//! [`Sim::apply_plant`] (payload, mass scale, joint damping: the simulated robot differs from the
//! URDF) and [`Sim::set_torque_scale`] (weaker motors). Without these calls the world is the
//! ground plane and the URDF robot, and every number is as before they existed.

use std::path::Path;

use cxx::UniquePtr;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

pub mod error;
pub mod ik;
pub mod kinematics;

pub use error::DartError;
pub use quadgait_robot::{foot_link, joint_names, Robot, LEGS, NDOF};

#[cxx::bridge(namespace = "quadgait")]
mod ffi {
    /// Snapshot of the robot, DART DOF order; matrices row-major. Fixed arrays: the per-step
    /// read allocates nothing (18 DOFs, 4 tracked points; the shim throws otherwise).
    struct RawState {
        time: f64,
        q: [f64; 18],
        dq: [f64; 18],
        base_tf: [f64; 16],
        base_lin_vel: [f64; 3],
        base_ang_vel: [f64; 3],
        com: [f64; 3],
        com_vel: [f64; 3],
        points_pos: [f64; 12],
        points_vel: [f64; 12],
        /// Angular velocity of each tracked point's body, rad/s, world.
        points_ang_vel: [f64; 12],
        /// Bit b set: robot body b (DART body index) touched the ground or a terrain box in the
        /// last step.
        contact_bodies: u64,
    }

    /// Dynamics terms, DART DOF order; matrices row-major. Fixed arrays: the per-step read
    /// allocates nothing on the Rust side.
    struct RawDynamics {
        /// M, 18 x 18.
        mass_matrix: [f64; 324],
        coriolis_gravity: [f64; 18],
        /// 3 x 18.
        com_jacobian: [f64; 54],
        /// 3 x 18.
        base_angular_jacobian: [f64; 54],
        /// 4 x 3 x 18.
        point_jacobians: [f64; 216],
        /// J-dot v, world frame: CoM linear (3), base angular (3), tracked points' linear (4 x 3).
        bias: [f64; 18],
    }

    /// The per-step feedforward's terms only, DART DOF order; Jacobians row-major (4 x 3 x 18).
    struct RawControl {
        coriolis_gravity: [f64; 18],
        point_jacobians: [f64; 216],
    }

    /// The IK's terms only (no dynamics), DART DOF order; matrices row-major. `task_jacobian`
    /// rows: CoM linear (3), base angular (3), tracked points' linear (4 x 3); 18 columns.
    struct RawKinematics {
        q: [f64; 18],
        base_tf: [f64; 16],
        com: [f64; 3],
        points_pos: [f64; 12],
        task_jacobian: [f64; 324],
    }

    /// Generalized positions only, DART DOF order.
    struct RawPositions {
        q: [f64; 18],
    }

    unsafe extern "C++" {
        include!("quadgait-dart/cpp/dart_shim.h");

        type DartSim;

        fn new_dart_sim(
            urdf_xml: &str,
            base_uri: &str,
            timestep: f64,
            collision: u8,
            friction: f64,
        ) -> Result<UniquePtr<DartSim>>;
        fn dof_names(self: &DartSim) -> Vec<String>;
        fn body_names(self: &DartSim) -> Vec<String>;
        fn add_point(self: Pin<&mut DartSim>, body: &str, offset: &[f64]) -> Result<usize>;
        fn set_positions(self: Pin<&mut DartSim>, q: &[f64]) -> Result<()>;
        fn set_velocities(self: Pin<&mut DartSim>, dq: &[f64]) -> Result<()>;
        fn set_base(
            self: Pin<&mut DartSim>,
            rot_row_major: &[f64],
            pos: &[f64],
            lin_vel_world: &[f64],
            ang_vel_world: &[f64],
        ) -> Result<()>;
        fn integrate_positions(self: Pin<&mut DartSim>, dq: &[f64]) -> Result<()>;
        fn set_joint_forces(self: Pin<&mut DartSim>, tau: &[f64]) -> Result<()>;
        fn set_ext_force(self: Pin<&mut DartSim>, body: &str, force: &[f64]) -> Result<()>;
        /// 15 values a box: centre (m, world), half extents (m), rotation box -> world (row-major).
        fn add_ground_boxes(self: Pin<&mut DartSim>, boxes: &[f64]) -> Result<()>;
        fn set_ground_height(self: Pin<&mut DartSim>, z: f64) -> Result<()>;
        fn apply_plant(
            self: Pin<&mut DartSim>,
            payload_mass: f64,
            payload_offset: &[f64],
            mass_scale: f64,
        ) -> Result<()>;
        fn set_joint_damping(self: Pin<&mut DartSim>, joint: &str, damping: f64) -> Result<()>;
        fn step(self: Pin<&mut DartSim>, n: u32) -> Result<()>;
        fn read_state(self: &DartSim, with_com: bool) -> Result<RawState>;
        fn read_dynamics(self: &DartSim) -> Result<RawDynamics>;
        fn dart_mass_matrix(self: &DartSim) -> Vec<f64>;
        fn dart_bias_terms(self: &DartSim) -> Vec<f64>;
        fn dart_com(self: &DartSim) -> Vec<f64>;
        fn read_control(self: &DartSim) -> Result<RawControl>;
        fn read_kinematics(self: &DartSim) -> Result<RawKinematics>;
        fn read_positions(self: &DartSim) -> Result<RawPositions>;
        fn body_transforms(self: &DartSim) -> Vec<f64>;
        fn time(self: &DartSim) -> f64;
        fn timestep(self: &DartSim) -> f64;
        fn physics_wall_ns(self: &DartSim) -> u64;
        fn physics_cpu_ns(self: &DartSim) -> u64;
        fn step_count(self: &DartSim) -> u64;
    }
}

/// Name of the body the base force acts on (it carries the base's mass).
pub const BASE_MASS_BODY: &str = "base_inertia";

/// Collision detector used by DART's constraint solver: the scenario's own enum (`trial.collision`).
pub use quadgait_scenario::Collision;

/// The shim's code of a detector (cpp/dart_shim.cc's switch).
fn collision_code(c: Collision) -> u8 {
    match c {
        Collision::Ode => 0,
        Collision::Bullet => 1,
        Collision::Fcl => 2,
        Collision::Dart => 3,
    }
}

/// World settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Physics time step, s.
    pub timestep: f64,
    pub collision: Collision,
    /// Coulomb friction coefficient given to every shape (robot and ground).
    pub friction: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { timestep: 1e-3, collision: Collision::Ode, friction: 1.0 }
    }
}

/// One static box of terrain ([`Sim::add_ground_boxes`]): immobile, welded to the world, with the
/// ground's friction coefficient; a robot body touching it counts as touching the ground. The
/// terrain crate's box: centre (m, world), half extents (m, each > 0), rotation box -> world
/// (row-major, orthonormal within 1e-6, determinant +1).
pub use quadgait_terrain::Block as GroundBox;

/// An error naming (`key`.field) what is wrong with a [`GroundBox`] before DART sees it: a
/// non-finite value, a half extent not > 0, a rotation not orthonormal within 1e-6 or a reflection.
fn check_box(b: &GroundBox, key: &str) -> Result<(), DartError> {
    let bad = |field: &str, reason: String| DartError::Input { key: format!("{key}.{field}"), reason };
    if !b.center.iter().all(|x| x.is_finite()) {
        return Err(bad("center", format!("{:?} m is not finite", b.center)));
    }
    if !b.half_extents.iter().all(|x| x.is_finite() && *x > 0.0) {
        return Err(bad("half_extents", format!("{:?} m: each must be finite and > 0", b.half_extents)));
    }
    if !b.rotation.iter().flatten().all(|x| x.is_finite()) {
        return Err(bad("rotation", "non-finite value".to_string()));
    }
    let r = Matrix3::from_fn(|i, j| b.rotation[i][j]);
    let err = (r.transpose() * r - Matrix3::identity()).amax();
    if err > 1e-6 {
        return Err(bad("rotation", format!("not orthonormal: |RᵀR - I| = {err:e} > 1e-6")));
    }
    if r.determinant() < 0.0 {
        return Err(bad("rotation", "a reflection (determinant -1), not a rotation".to_string()));
    }
    Ok(())
}

/// How the simulated robot differs from its URDF ([`Sim::apply_plant`]): the scenario's
/// `[plant]` (payload mass kg and offset m in the base frame, mass scale, torque scale, joint
/// damping N m s/rad); the controller's model is built elsewhere and does not see it. The default
/// is the URDF robot.
pub use quadgait_scenario::Plant as PlantSpec;

/// An error naming the field (`plant.payload_mass`...) that is out of its domain.
fn validate_plant(p: &PlantSpec) -> Result<(), DartError> {
    let bad = |field: &str, reason: String| DartError::Input { key: format!("plant.{field}"), reason };
    if !(p.payload_mass.is_finite() && p.payload_mass >= 0.0) {
        return Err(bad("payload_mass", format!("{} kg must be finite and >= 0", p.payload_mass)));
    }
    if !p.payload_offset.iter().all(|x| x.is_finite()) {
        return Err(bad("payload_offset", format!("{:?} m is not finite", p.payload_offset)));
    }
    if !(p.mass_scale.is_finite() && p.mass_scale > 0.0) {
        return Err(bad("mass_scale", format!("{} must be finite and > 0", p.mass_scale)));
    }
    if !(p.joint_damping.is_finite() && p.joint_damping >= 0.0) {
        return Err(bad("joint_damping", format!("{} N m s/rad must be finite and >= 0", p.joint_damping)));
    }
    if !(p.torque_scale.is_finite() && p.torque_scale > 0.0 && p.torque_scale <= 10.0) {
        return Err(bad("torque_scale", format!("{} is not in (0, 10]", p.torque_scale)));
    }
    Ok(())
}

/// Base pose and twist, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseState {
    /// Base origin, m.
    pub position: [f64; 3],
    /// Base rotation (base to world), row-major: `rotation[i][j] = R_ij`.
    pub rotation: [[f64; 3]; 3],
    /// Linear velocity of the base origin, m/s, world frame.
    pub lin_vel: [f64; 3],
    /// Angular velocity, rad/s, world frame.
    pub ang_vel: [f64; 3],
}

impl Default for BaseState {
    fn default() -> Self {
        BaseState {
            position: [0.0; 3],
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            lin_vel: [0.0; 3],
            ang_vel: [0.0; 3],
        }
    }
}

impl BaseState {
    /// Roll, pitch, yaw (rad) of `rotation` = Rz(yaw) Ry(pitch) Rx(roll).
    pub fn rpy(&self) -> [f64; 3] {
        let r = &self.rotation;
        let pitch = (-r[2][0]).clamp(-1.0, 1.0).asin();
        let roll = r[2][1].atan2(r[2][2]);
        let yaw = r[1][0].atan2(r[0][0]);
        [roll, pitch, yaw]
    }

    /// Tilt of the base z axis from the world vertical, rad: acos(R_zz).
    pub fn tilt(&self) -> f64 {
        self.rotation[2][2].clamp(-1.0, 1.0).acos()
    }
}

/// Full kinematic state to put the robot in.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotState {
    pub base: BaseState,
    /// Joint angles, rad, quadgait order (LF, LH, RF, RH x HAA, HFE, KFE).
    pub joint_q: [f64; 12],
    /// Joint rates, rad/s, same order.
    pub joint_dq: [f64; 12],
}

/// One snapshot of the simulation, read in one call.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    /// Simulated time, s.
    pub time: f64,
    pub base: BaseState,
    /// Generalized positions in quadgait's layout (module doc).
    pub q: [f64; NDOF],
    /// Generalized velocities in quadgait's layout (module doc).
    pub v: [f64; NDOF],
    /// Whole-body centre of mass, m, world.
    pub com: [f64; 3],
    /// CoM velocity, m/s, world.
    pub com_vel: [f64; 3],
    /// Foot sphere centres, m, world, [`LEGS`] order.
    pub feet: [[f64; 3]; 4],
    /// Foot sphere centre velocities, m/s, world.
    pub feet_vel: [[f64; 3]; 4],
    /// Angular velocities of the foot bodies, rad/s, world.
    pub feet_ang_vel: [[f64; 3]; 4],
    /// Foot body touching the ground (the plane or a [`GroundBox`]) after the last step.
    pub foot_contact: [bool; 4],
    /// Names of the non-foot bodies touching the ground (the plane or a [`GroundBox`]) after the
    /// last step.
    pub other_contacts: Vec<String>,
}

impl SimState {
    /// Joint angles, rad, quadgait order.
    pub fn joint_q(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.q[6 + i])
    }
    /// Joint rates, rad/s, quadgait order.
    pub fn joint_dq(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.v[6 + i])
    }
}

/// 3 x 18 Jacobian in quadgait's velocity layout.
pub type Jac = SMatrix<f64, 3, NDOF>;

/// Dynamics terms at the current state (quadgait's layout, module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics {
    /// Joint-space mass matrix M(q), 18 x 18.
    pub mass_matrix: SMatrix<f64, NDOF, NDOF>,
    /// Coriolis + gravity h(q, v), so that M v' + h = τ + Σ J^T f.
    pub coriolis_gravity: SVector<f64, NDOF>,
    /// CoM linear Jacobian, world frame: ċ = J_c v.
    pub com_jacobian: Jac,
    /// Base angular Jacobian, world frame: ω_world = J_ω v.
    pub base_angular_jacobian: Jac,
    /// Linear Jacobians of the foot sphere centres, world frame, LEGS order.
    pub foot_jacobians: [Jac; 4],
    /// `J̇_com v`, m/s²: the CoM acceleration the Jacobian's rate gives at the current velocities
    /// (`c̈ = J_com v̇ + J̇_com v`).
    pub com_bias: Vector3<f64>,
    /// `J̇_ω v`, rad/s², world frame.
    pub base_angular_bias: Vector3<f64>,
    /// `J̇_foot v` of each foot sphere centre, m/s², world frame, LEGS order.
    pub feet_bias: [Vector3<f64>; 4],
}

/// What the per-step feedforward needs ([`Sim::control_terms`]): h and the foot Jacobians, the
/// same values as the fields of the same name in [`Dynamics`] (quadgait's layout).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlTerms {
    /// Coriolis + gravity h(q, v), N or N m per DOF: M v' + h = τ + Σ Jᵀ f.
    pub coriolis_gravity: SVector<f64, NDOF>,
    /// Linear Jacobians of the foot sphere centres, world frame, LEGS order: ṗ = J v.
    pub foot_jacobians: [Jac; 4],
}

/// 18 x 18 task Jacobian of the IK, world frame, quadgait's velocity columns: rows 0-2 the CoM
/// linear Jacobian (ċ = J v), rows 3-5 the base angular Jacobian (ω = J v), rows 6 + 3 i .. 8 + 3 i
/// foot i's linear Jacobian (ṗ_i = J v), [`LEGS`] order.
pub type TaskJacobian = SMatrix<f64, NDOF, NDOF>;

/// Kinematics at the current configuration ([`Sim::kinematics`]): what the IK needs, no dynamics.
/// The same values as the fields of the same meaning in [`SimState`] and [`Dynamics`].
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    /// Generalized positions, quadgait's layout (module doc).
    pub q: [f64; NDOF],
    /// Base origin, m, world.
    pub base_position: [f64; 3],
    /// Base rotation (base to world), row-major.
    pub base_rotation: [[f64; 3]; 3],
    /// Whole-body centre of mass, m, world.
    pub com: [f64; 3],
    /// Foot sphere centres, m, world, [`LEGS`] order.
    pub feet: [[f64; 3]; 4],
    /// `[J_com; J_ω; J_LF; J_LH; J_RF; J_RH]` (see [`TaskJacobian`]).
    pub task_jacobian: TaskJacobian,
}

impl Kinematics {
    /// Joint angles, rad, quadgait order.
    pub fn joint_q(&self) -> [f64; 12] {
        std::array::from_fn(|i| self.q[6 + i])
    }
}

/// The `k`-th 3-vector of `v` (NaN where short).
fn bias3(v: &[f64], k: usize) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v.get(3 * k + i).copied().unwrap_or(f64::NAN))
}

/// Pose of one body: name and its world transform, row-major 4 x 4.
pub type BodyPose = (String, [f64; 16]);

/// A DART world with the robot and the flat ground (top at z = 0), plus the terrain boxes of
/// [`Sim::add_ground_boxes`] if any.
pub struct Sim {
    inner: UniquePtr<ffi::DartSim>,
    /// `perm[i]` = DART DOF index of quadgait DOF `i`.
    perm: [usize; NDOF],
    robot: Robot,
    effort: [f64; 12],
    body_names: Vec<String>,
    /// DART body index of each foot link, LEGS order (its bit in the shim's contact mask).
    foot_body: [usize; 4],
    /// Factor on the clamped joint torques ([`Sim::set_torque_scale`]), 1 by default.
    torque_scale: f64,
}

fn check_finite(key: &str, v: &[f64]) -> Result<(), DartError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(DartError::Input { key: key.to_string(), reason: "non-finite value".to_string() })
    }
}

impl Sim {
    /// Read the URDF at `urdf` and build the world. A missing or invalid file
    /// is an error naming it; DART failures come back as [`DartError::Dart`].
    pub fn load(urdf: &Path, cfg: &SimConfig) -> Result<Sim, DartError> {
        let robot = Robot::load(urdf).map_err(DartError::from)?;
        Sim::from_robot(robot, cfg)
    }

    /// Build the world from an already parsed robot model.
    pub fn from_robot(robot: Robot, cfg: &SimConfig) -> Result<Sim, DartError> {
        if !(cfg.timestep.is_finite() && cfg.timestep > 0.0) {
            return Err(DartError::Input {
                key: "timestep".into(),
                reason: format!("{} s is not a positive time step", cfg.timestep),
            });
        }
        if !(cfg.friction.is_finite() && cfg.friction >= 0.0) {
            return Err(DartError::Input {
                key: "friction".into(),
                reason: format!("{} is not a friction coefficient", cfg.friction),
            });
        }
        let base_uri = format!("file://{}", robot.path.parent().map(|p| p.display().to_string()).unwrap_or_default());
        let mut inner =
            ffi::new_dart_sim(&robot.urdf_text, &base_uri, cfg.timestep, collision_code(cfg.collision), cfg.friction)
                .map_err(|e| DartError::dart("load", e))?;
        let dofs = inner.dof_names();
        if dofs.len() != NDOF {
            return Err(DartError::Urdf {
                path: robot.path.clone(),
                reason: format!("DART sees {} DOFs, expected {NDOF}", dofs.len()),
            });
        }
        let mut perm = [0usize; NDOF];
        for (i, p) in perm.iter_mut().enumerate().take(6) {
            *p = i;
        }
        for (i, name) in joint_names().iter().enumerate() {
            perm[6 + i] = dofs.iter().position(|d| d == name).ok_or_else(|| DartError::Urdf {
                path: robot.path.clone(),
                reason: format!("DART has no DOF named {name}"),
            })?;
        }
        for leg in 0..4 {
            inner
                .pin_mut()
                .add_point(&foot_link(leg), &robot.foot_offsets[leg])
                .map_err(|e| DartError::dart("add_point", e))?;
        }
        let effort = robot.effort_limits();
        let body_names = inner.body_names();
        let mut foot_body = [0usize; 4];
        for (leg, b) in foot_body.iter_mut().enumerate() {
            let name = foot_link(leg);
            *b = body_names.iter().position(|n| *n == name).ok_or_else(|| DartError::Urdf {
                path: robot.path.clone(),
                reason: format!("DART has no body named {name}"),
            })?;
        }
        Ok(Sim { inner, perm, robot, effort, body_names, foot_body, torque_scale: 1.0 })
    }

    /// The robot model the world was built from: the URDF's, also after [`Sim::apply_plant`]
    /// (its masses, `total_mass` and limits are the URDF's, not the simulated plant's).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Add static terrain boxes to the world, on top of (not instead of) the ground plane: each is
    /// immobile, welded to the world, collides with the robot with the ground's friction
    /// coefficient ([`SimConfig::friction`]), and a robot body touching it counts exactly as one
    /// touching the ground ([`SimState::foot_contact`], [`SimState::other_contacts`]). Boxes do not
    /// collide with the ground or each other (they may overlap or sink into the ground). May be
    /// called at any time (before the stance is set too) and more than once; an empty slice does
    /// nothing. Every box is checked first (an invalid one is a [`DartError::Input`] naming it and
    /// adds none).
    pub fn add_ground_boxes(&mut self, boxes: &[GroundBox]) -> Result<(), DartError> {
        for (i, b) in boxes.iter().enumerate() {
            check_box(b, &format!("ground_boxes[{i}]"))?;
        }
        if boxes.is_empty() {
            return Ok(());
        }
        let flat: Vec<f64> = boxes
            .iter()
            .flat_map(|b| b.center.into_iter().chain(b.half_extents).chain(b.rotation.into_iter().flatten()))
            .collect();
        self.inner.pin_mut().add_ground_boxes(&flat).map_err(|e| DartError::dart("add_ground_boxes", e))
    }

    /// Put the ground plane's top face at height `z` (m, finite; default 0), so that terrain
    /// boxes may reach below z = 0.
    pub fn set_ground_height(&mut self, z: f64) -> Result<(), DartError> {
        if !z.is_finite() {
            return Err(DartError::Input { key: "ground_height".into(), reason: format!("{z} m is not finite") });
        }
        self.inner.pin_mut().set_ground_height(z).map_err(|e| DartError::dart("set_ground_height", e))
    }

    /// Make the simulated robot differ from its URDF (`plant`, checked first: an invalid field is a
    /// [`DartError::Input`] naming it, and nothing changes): a payload body welded to the base (no
    /// collision shape; a 0.1 m cube's inertia about its centre at `payload_offset`), every URDF
    /// link's mass and inertia times `mass_scale`, and `joint_damping` on the 12 actuated joints
    /// (on top of the URDF's; the damping acts in [`Sim::step`] and is not part of h). Each call
    /// replaces the previous one (they do not compound); `PlantSpec::default()` gives back the
    /// URDF's plant, bit for bit (a payload body, once added, stays welded to the base, massless,
    /// and DART prints a zero-mass warning: DART 6.12's `BodyNode::remove` leaves the skeleton's
    /// Jacobians all zero). Its `torque_scale` is [`Sim::set_torque_scale`]'s.
    ///
    /// Afterwards everything the Sim reads describes the changed plant: [`Sim::dynamics`],
    /// [`Sim::control_terms`], [`Sim::kinematics`] and the state's CoM include the payload and the
    /// scaled masses. That is what a test of robustness wants (the controller's model is built
    /// from the URDF elsewhere); [`Sim::robot`] stays the URDF's model.
    pub fn apply_plant(&mut self, plant: &PlantSpec) -> Result<(), DartError> {
        validate_plant(plant)?;
        self.torque_scale = plant.torque_scale;
        let mut pin = self.inner.pin_mut();
        pin.as_mut()
            .apply_plant(plant.payload_mass, &plant.payload_offset, plant.mass_scale)
            .map_err(|e| DartError::dart("apply_plant", e))?;
        for name in joint_names() {
            pin.as_mut()
                .set_joint_damping(&name, plant.joint_damping)
                .map_err(|e| DartError::dart("set_joint_damping", e))?;
        }
        Ok(())
    }

    /// Weaker (or stronger) motors: from now on [`Sim::set_joint_torques`] applies `scale` times the
    /// clamped command. `scale` in (0, 10], 1 by default (then the torques are the clamped command,
    /// bit for bit); anything else is a [`DartError::Input`]. Takes effect at the next
    /// `set_joint_torques`.
    pub fn set_torque_scale(&mut self, scale: f64) -> Result<(), DartError> {
        if !(scale.is_finite() && scale > 0.0 && scale <= 10.0) {
            return Err(DartError::Input { key: "torque_scale".into(), reason: format!("{scale} is not in (0, 10]") });
        }
        self.torque_scale = scale;
        Ok(())
    }

    /// The factor [`Sim::set_joint_torques`] applies to the clamped command (1 by default).
    pub fn torque_scale(&self) -> f64 {
        self.torque_scale
    }

    /// The 12 leg joint names in DART's DOF order.
    pub fn joint_names(&self) -> Vec<String> {
        self.inner.dof_names().into_iter().skip(6).collect()
    }

    /// `perm[i]` = DART DOF index of quadgait DOF `i` (module doc layout).
    pub fn dof_permutation(&self) -> [usize; NDOF] {
        self.perm
    }

    fn to_dart(&self, ours: &[f64; NDOF]) -> [f64; NDOF] {
        let mut d = [0.0; NDOF];
        for (i, &k) in self.perm.iter().enumerate() {
            d[k] = ours[i];
        }
        d
    }

    fn dart_to_ours(&self, dart: &[f64]) -> [f64; NDOF] {
        std::array::from_fn(|i| dart.get(self.perm[i]).copied().unwrap_or(f64::NAN))
    }

    /// Put the robot in `state` (base pose and world-frame twist, joints).
    pub fn set_state(&mut self, state: &RobotState) -> Result<(), DartError> {
        check_finite("joint_q", &state.joint_q)?;
        check_finite("joint_dq", &state.joint_dq)?;
        // Only the base's q is kept here (set_base then sets it): a positions read, not a state read.
        let mut q =
            self.dart_to_ours(&self.inner.read_positions().map_err(|e| DartError::dart("read_positions", e))?.q);
        let mut v = [0.0; NDOF];
        q[6..].copy_from_slice(&state.joint_q);
        v[6..].copy_from_slice(&state.joint_dq);
        let (qd, vd) = (self.to_dart(&q), self.to_dart(&v));
        let mut pin = self.inner.pin_mut();
        pin.as_mut().set_positions(&qd).map_err(|e| DartError::dart("set_positions", e))?;
        pin.as_mut().set_velocities(&vd).map_err(|e| DartError::dart("set_velocities", e))?;
        let rot: Vec<f64> = state.base.rotation.iter().flatten().copied().collect();
        pin.set_base(&rot, &state.base.position, &state.base.lin_vel, &state.base.ang_vel)
            .map_err(|e| DartError::dart("set_base", e))
    }

    /// Set the generalized positions and velocities directly (module layout).
    pub fn set_qv(&mut self, q: &[f64; NDOF], v: &[f64; NDOF]) -> Result<(), DartError> {
        let (qd, vd) = (self.to_dart(q), self.to_dart(v));
        let mut pin = self.inner.pin_mut();
        pin.as_mut().set_positions(&qd).map_err(|e| DartError::dart("set_positions", e))?;
        pin.set_velocities(&vd).map_err(|e| DartError::dart("set_velocities", e))
    }

    /// q ← q ⊕ dq: integrate the generalized velocity `dq` (module layout)
    /// over 1 s with DART's joint integrators (exact on the free joint's
    /// rotation). Velocities are left unchanged. Used by the IK.
    pub fn integrate_positions(&mut self, dq: &[f64; NDOF]) -> Result<(), DartError> {
        let d = self.to_dart(dq);
        self.inner.pin_mut().integrate_positions(&d).map_err(|e| DartError::dart("integrate_positions", e))
    }

    /// Read the snapshot of the robot (one call into DART, no heap allocation unless a
    /// non-foot body touches the ground). The CoM is the simulated plant's (with the payload and
    /// scaled masses of [`Sim::apply_plant`]).
    pub fn state(&self) -> Result<SimState, DartError> {
        self.read_state(true)
    }

    /// [`Sim::state`] without the whole-body CoM and its velocity (`com` and `com_vel` are NaN):
    /// for the physics steps between controller ticks, where only the base, joints, feet and
    /// contacts are read (DART's CoM and CoM velocity cost about 4 % of a step, callgrind).
    pub fn state_without_com(&self) -> Result<SimState, DartError> {
        self.read_state(false)
    }

    fn read_state(&self, with_com: bool) -> Result<SimState, DartError> {
        let raw = self.inner.read_state(with_com).map_err(|e| DartError::dart("read_state", e))?;
        let tf = &raw.base_tf;
        let base = BaseState {
            position: [tf[3], tf[7], tf[11]],
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| tf[4 * i + j])),
            lin_vel: raw.base_lin_vel,
            ang_vel: raw.base_ang_vel,
        };
        let touches = |b: usize| b < 64 && (raw.contact_bodies >> b) & 1 == 1;
        let foot_contact: [bool; 4] = std::array::from_fn(|l| touches(self.foot_body[l]));
        let foot_mask = self.foot_body.iter().fold(0u64, |m, &b| if b < 64 { m | (1u64 << b) } else { m });
        let mut other_contacts = Vec::new();
        if raw.contact_bodies & !foot_mask != 0 {
            for (b, name) in self.body_names.iter().enumerate() {
                if touches(b) && !self.foot_body.contains(&b) {
                    other_contacts.push(name.clone());
                }
            }
            // By name, as before the mask (the fall message lists them in this order).
            other_contacts.sort();
        }
        let v3 = |v: &[f64], o: usize| [v[o], v[o + 1], v[o + 2]];
        Ok(SimState {
            time: raw.time,
            base,
            q: self.dart_to_ours(&raw.q),
            v: self.dart_to_ours(&raw.dq),
            com: raw.com,
            com_vel: raw.com_vel,
            feet: std::array::from_fn(|l| v3(&raw.points_pos, 3 * l)),
            feet_vel: std::array::from_fn(|l| v3(&raw.points_vel, 3 * l)),
            feet_ang_vel: std::array::from_fn(|l| v3(&raw.points_ang_vel, 3 * l)),
            foot_contact,
            other_contacts,
        })
    }

    /// What the IK needs at the current configuration, kinematics only (one call into DART; no
    /// mass matrix, no Coriolis + gravity): q, base pose, CoM, feet and the task Jacobian
    /// `[J_com; J_ω; J_feet]` (18 x 18, see [`TaskJacobian`]). Any DART failure or a non-finite
    /// answer is an error.
    pub fn kinematics(&self) -> Result<Kinematics, DartError> {
        let raw = self.inner.read_kinematics().map_err(|e| DartError::dart("read_kinematics", e))?;
        let finite = raw.q.iter().all(|x| x.is_finite())
            && raw.base_tf.iter().all(|x| x.is_finite())
            && raw.com.iter().all(|x| x.is_finite())
            && raw.points_pos.iter().all(|x| x.is_finite())
            && raw.task_jacobian.iter().all(|x| x.is_finite());
        if !finite {
            return Err(DartError::Dart { op: "read_kinematics", message: "non-finite value".into() });
        }
        let tf = &raw.base_tf;
        let p = self.perm;
        let n = NDOF;
        let jr = &raw.task_jacobian;
        Ok(Kinematics {
            q: self.dart_to_ours(&raw.q),
            base_position: [tf[3], tf[7], tf[11]],
            base_rotation: std::array::from_fn(|i| std::array::from_fn(|j| tf[4 * i + j])),
            com: raw.com,
            feet: std::array::from_fn(|l| {
                [raw.points_pos[3 * l], raw.points_pos[3 * l + 1], raw.points_pos[3 * l + 2]]
            }),
            task_jacobian: TaskJacobian::from_fn(|r, c| jr[r * n + p[c]]),
        })
    }

    fn jac(&self, raw: &[f64], block: usize) -> Jac {
        let n = NDOF;
        Jac::from_fn(|r, c| raw.get(block * 3 * n + r * n + self.perm[c]).copied().unwrap_or(f64::NAN))
    }

    /// Mass matrix, Coriolis+gravity and Jacobians at the current state, of the simulated plant
    /// (after [`Sim::apply_plant`]: with its payload and scaled masses; joint damping is not in h).
    pub fn dynamics(&self) -> Result<Dynamics, DartError> {
        let raw = self.inner.read_dynamics().map_err(|e| DartError::dart("read_dynamics", e))?;
        let n = NDOF;
        let p = self.perm;
        let m = &raw.mass_matrix;
        Ok(Dynamics {
            mass_matrix: SMatrix::from_fn(|r, c| m.get(p[r] * n + p[c]).copied().unwrap_or(f64::NAN)),
            coriolis_gravity: SVector::from_fn(|r, _| raw.coriolis_gravity.get(p[r]).copied().unwrap_or(f64::NAN)),
            com_jacobian: self.jac(&raw.com_jacobian, 0),
            base_angular_jacobian: self.jac(&raw.base_angular_jacobian, 0),
            foot_jacobians: std::array::from_fn(|l| self.jac(&raw.point_jacobians, l)),
            com_bias: bias3(&raw.bias, 0),
            base_angular_bias: bias3(&raw.bias, 1),
            feet_bias: std::array::from_fn(|l| bias3(&raw.bias, 2 + l)),
        })
    }

    /// DART's own `Skeleton::getMassMatrix` at the current state (quadgait's layout): the
    /// reference [`Sim::dynamics`]'s mass matrix is tested against (the shim computes that one
    /// itself by composite rigid bodies, the same matrix to rounding at about a thirtieth of
    /// DART's cost). Not for a loop.
    pub fn dart_mass_matrix(&self) -> SMatrix<f64, NDOF, NDOF> {
        let m = self.inner.dart_mass_matrix();
        let p = self.perm;
        SMatrix::from_fn(|r, c| m.get(p[r] * NDOF + p[c]).copied().unwrap_or(f64::NAN))
    }

    /// DART's own whole-body CoM and CoM velocity (`getCOM`, `getCOMLinearVelocity`; m, m/s,
    /// world): the reference of [`Sim::state`]'s `com` and `com_vel` (computed by the shim with
    /// DART's operations in one pass). Not for a loop.
    pub fn dart_com(&self) -> ([f64; 3], [f64; 3]) {
        let raw = self.inner.dart_com();
        let at = |i: usize| raw.get(i).copied().unwrap_or(f64::NAN);
        ([at(0), at(1), at(2)], [at(3), at(4), at(5)])
    }

    /// DART's own h (`getCoriolisAndGravityForces`) and J̇ v (its classical accelerations with the
    /// generalized accelerations set to zero, and put back) at the current state, quadgait's
    /// layout: the references of [`Sim::dynamics`]'s `coriolis_gravity`, `com_bias`,
    /// `base_angular_bias` and `feet_bias` (computed by the shim in one recursion). Not for a loop.
    pub fn dart_bias_terms(&self) -> (SVector<f64, NDOF>, Vector3<f64>, Vector3<f64>, [Vector3<f64>; 4]) {
        let raw = self.inner.dart_bias_terms();
        let b = |k: usize| bias3(&raw[NDOF.min(raw.len())..], k);
        (
            SVector::from_fn(|r, _| raw.get(self.perm[r]).copied().unwrap_or(f64::NAN)),
            b(0),
            b(1),
            std::array::from_fn(|l| b(2 + l)),
        )
    }

    /// h and the four foot Jacobians only (one call into DART; no mass matrix, no CoM
    /// Jacobian): the per-step read of the feedforward. Any DART failure or a non-finite or
    /// short answer is an error. Like [`Sim::dynamics`], h is the simulated plant's.
    pub fn control_terms(&self) -> Result<ControlTerms, DartError> {
        let raw = self.inner.read_control().map_err(|e| DartError::dart("read_control", e))?;
        // Sizes are fixed by the bridge; finiteness is checked by the shim, and here again.
        if !(raw.coriolis_gravity.iter().all(|x| x.is_finite()) && raw.point_jacobians.iter().all(|x| x.is_finite())) {
            return Err(DartError::Dart { op: "read_control", message: "non-finite value".into() });
        }
        let p = self.perm;
        Ok(ControlTerms {
            coriolis_gravity: SVector::from_fn(|r, _| raw.coriolis_gravity[p[r]]),
            foot_jacobians: std::array::from_fn(|l| self.jac(&raw.point_jacobians, l)),
        })
    }

    /// Joint torques, N m, quadgait order, held until changed. Each command is clamped
    /// to ±(URDF effort limit) = ±80 N m (ANYmal B's peak limit), then multiplied by the torque
    /// scale ([`Sim::set_torque_scale`], 1 by default). Non-finite values are an error. Returns
    /// the torques actually applied (scale × clamped).
    pub fn set_joint_torques(&mut self, tau: &[f64; 12]) -> Result<[f64; 12], DartError> {
        check_finite("joint torques", tau)?;
        // 1.0 * x == x exactly: the default scale applies the clamped command bit for bit.
        let applied: [f64; 12] =
            std::array::from_fn(|i| self.torque_scale * tau[i].clamp(-self.effort[i], self.effort[i]));
        let mut full = [0.0; NDOF];
        full[6..].copy_from_slice(&applied);
        let d = self.to_dart(&full);
        self.inner.pin_mut().set_joint_forces(&d).map_err(|e| DartError::dart("set_joint_forces", e))?;
        Ok(applied)
    }

    /// Force on the base, N, world frame, applied at the base body's CoM
    /// (body [`BASE_MASS_BODY`]), held until changed.
    pub fn set_base_force(&mut self, force: [f64; 3]) -> Result<(), DartError> {
        check_finite("base force", &force)?;
        self.inner.pin_mut().set_ext_force(BASE_MASS_BODY, &force).map_err(|e| DartError::dart("set_ext_force", e))
    }

    /// Advance `n` physics steps. A non-finite DART state is an error.
    pub fn step(&mut self, n: u32) -> Result<(), DartError> {
        self.inner.pin_mut().step(n).map_err(|e| DartError::dart("step", e))
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Physics time step, s.
    pub fn timestep(&self) -> f64 {
        self.inner.timestep()
    }

    /// Wall time spent inside DART's `World::step`, s (summed over all steps).
    pub fn physics_wall_s(&self) -> f64 {
        self.inner.physics_wall_ns() as f64 * 1e-9
    }

    /// The stepping thread's CPU time inside DART's `World::step`, s, over all steps, estimated from
    /// every 7th (a CPU-clock read is a system call): the step's cost as a cluster bills it; the
    /// wall time also counts waits for a core.
    pub fn physics_cpu_s(&self) -> f64 {
        self.inner.physics_cpu_ns() as f64 * 1e-9
    }

    /// Number of physics steps taken.
    pub fn step_count(&self) -> u64 {
        self.inner.step_count()
    }

    /// World transform of every robot body (row-major 4 x 4), DART body order.
    pub fn body_poses(&self) -> Vec<BodyPose> {
        let tf = self.inner.body_transforms();
        self.body_names
            .iter()
            .enumerate()
            .map(|(b, name)| {
                let m: [f64; 16] = std::array::from_fn(|k| tf.get(16 * b + k).copied().unwrap_or(f64::NAN));
                (name.clone(), m)
            })
            .collect()
    }
}

/// Rotation matrix (row-major) of roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn rpy_to_rotation(rpy: [f64; 3]) -> [[f64; 3]; 3] {
    let r = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    let m: Matrix3<f64> = r.into_inner();
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// Convenience: `[x, y, z]` to a nalgebra vector.
pub fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}
