//! Scenario files of quadgait: the TOML schema, its defaults, validation, and `--set KEY=VALUE` overrides.
//!
//! A scenario is one TOML file with the sections `[robot]`, `[gait]`, `[kinematics]`, `[mpc]`, `[trial]`,
//! `[push]`, `[disturbance]`, `[fall]`, `[control]`, `[runtime]`, `[wbc]`, `[terrain]`, `[plant]`, `[sensing]` and
//! `[verdict]`. Every key has a default, so an empty file is a valid
//! (standing) scenario; unknown keys are refused. Gait-dependent defaults (step time, horizons, footstep
//! weight) follow the seed report: trot 0.8 s steps with C = 160, P = 320; walk 0.5 s steps with C = 100, P = 200.
//!
//! ```
//! let s = quadgait_scenario::Scenario::from_str_with(
//!     "[gait]\nkind = \"trot\"\n", std::path::Path::new("inline.toml"), &["gait.heading_deg=30".into()],
//! ).unwrap();
//! assert_eq!(s.gait.heading_deg, 30.0);
//! assert_eq!(s.control_horizon(), 160);
//! ```

use serde::Deserialize;

pub use quadgait_terrain::{Terrain, TerrainKind};
use std::path::{Path, PathBuf};

/// Every way loading a scenario can fail; each names the file and, where there is one, the key.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{file}: cannot read: {reason}")]
    Io { file: PathBuf, reason: String },
    #[error("{file}:{line}: {reason}")]
    Parse { file: PathBuf, line: usize, reason: String },
    #[error("{file}: --set {assignment}: {reason}")]
    Override { file: PathBuf, assignment: String, reason: String },
    #[error("{file}: {key}: {reason}")]
    Invalid { file: PathBuf, key: String, reason: String },
}

/// Which gait the planner generates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum GaitKind {
    /// No steps: hold the initial stance.
    #[default]
    Stand,
    /// Diagonal pairs move together.
    Trot,
    /// One foot at a time, order 1-3-4-2 (LH, RF, LF, RH).
    Walk,
}

/// The collision detector DART uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Collision {
    #[default]
    Ode,
    Bullet,
    Fcl,
    Dart,
}

impl Collision {
    /// Lower-case name, as written in a scenario ("ode", "bullet", "fcl", "dart").
    pub fn name(self) -> &'static str {
        match self {
            Collision::Ode => "ode",
            Collision::Bullet => "bullet",
            Collision::Fcl => "fcl",
            Collision::Dart => "dart",
        }
    }
}

/// How the stability constraint treats the ZMP beyond the prediction horizon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Tail {
    /// ZMP velocity zero after the prediction horizon.
    #[default]
    Truncated,
    /// The last step of the anticipative tail repeats forever.
    Periodic,
}

/// `[robot]`: the model and its stance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Robot {
    /// URDF file; relative paths are taken from the scenario file's folder (from the working
    /// folder when given by `--set`). Default (unset): the ANYmal B model built into the binary
    /// (the project's `urdf/anymal_b.urdf`).
    pub urdf: Option<PathBuf>,
    /// h_c: CoM height above the ground, m.
    pub com_height: f64,
    /// disp_C: distance between front and hind feet of one side, m.
    pub length: f64,
    /// disp_B: lateral distance from the body's middle to a foot centre, m.
    pub half_width: f64,
    /// Side of the square footstep and of the fictitious ZMP foot, m.
    pub foot_size: f64,
}

impl Default for Robot {
    fn default() -> Self {
        Robot {
            urdf: None,
            // The seed's Table 1 has h_c = 0.56 m, which ANYmal B cannot reach with a level base and this
            // footprint; 0.50 m is reachable (knees about 0.56 rad).
            com_height: 0.50,
            length: 0.88,
            half_width: 0.259,
            foot_size: 0.02,
        }
    }
}

/// Default `gait.walk_zmp_square`, m.
pub const WALK_ZMP_SQUARE: f64 = 0.1;

/// Default `gait.trot_four_feet_square`, m.
pub const TROT_FOUR_FEET_SQUARE: f64 = 0.1;

/// Default `gait.max_step_length` of a trot, m.
pub const TROT_MAX_STEP_LENGTH: f64 = 0.20;
/// Default `gait.max_step_length` of a walk, m.
pub const WALK_MAX_STEP_LENGTH: f64 = 0.15;

/// `[gait]`: what to walk.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gait {
    pub kind: GaitKind,
    /// phi: walking direction in the world x-y plane, degrees from +x, counter-clockwise.
    pub heading_deg: f64,
    /// disp_A: step length along phi, m (the first step of each foot is half of it); a step
    /// longer than [`Gait::max_step_length`] is cut to it.
    pub step_length: f64,
    /// Longest step the plan takes, m: a longer `step_length` is cut to this, keeping phi (as
    /// the seed cuts steps to the kinematic box). Default: trot 0.20, walk 0.15, the longest
    /// steps the closed loop realizes at every heading (docs/measurements.md). The kinematic box
    /// is wider: it also bounds the MPC's footstep corrections.
    pub max_step_length: Option<f64>,
    /// Duration of one step, s. Default: trot 0.8, walk 0.5. With a `[[command]]` schedule it is
    /// the longest step time: a segment steps at `T = clamp(max_step_length / (n |v_foot|),
    /// min_step_time, step_time)` (n steps per cycle: trot 2, walk 4; `v_foot` the fastest foot's
    /// commanded velocity), the longest step time whose step stays within `max_step_length`.
    pub step_time: Option<f64>,
    /// Shortest step time a commanded segment may choose, s (see [`Gait::step_time`]). Default
    /// (unset): `step_time`, so every segment keeps the gait's step time and a faster command is
    /// cut instead. Shorter steps walk faster with the same step length, at more torque.
    pub min_step_time: Option<f64>,
    /// With a `[[command]]` schedule: the largest change of the commanded body velocity (vx, vy),
    /// m/s². A moving segment ramps to its velocity from the previous one's (from standing at the
    /// first step) at this rate. Default (unset): step changes. A fast start on a step change
    /// asks the whole speed of the first step.
    pub max_acceleration: Option<f64>,
    /// Duration of the moving phase inside a step (feet in the air), s. Default: trot 0.5, walk
    /// 0.35. Longer swings slow the feet but shorten the four-feet phase in which the CoM
    /// feedback's gate opens. A commanded segment that steps faster than `step_time` keeps the
    /// ratio: its swing is `swing_time T / step_time`.
    pub swing_time: Option<f64>,
    /// Apex height of the quadratic swing profile, m. Default 0.03 (the seed's 0.02 leaves less
    /// clearance for long steps and pushes; docs/measurements.md).
    pub swing_height: f64,
    /// Quad support before the first step, s.
    pub initial_stance: f64,
    /// Where a walk holds the ZMP while one foot swings: `triangle` (the centroid of the three
    /// standing feet) or `seed` (the previous four-feet centroid, seed section 5, which lies up to
    /// 12 mm outside the three-feet triangle).
    pub walk_zmp: WalkZmp,
    /// `triangle`: clearance of the ZMP square from the edges of the three standing feet's
    /// triangle, m. Default 0.01 (0 puts the square's corner on an edge: the foot opposite the
    /// swinging one then carries almost nothing and leaves the ground; figures at
    /// `quadgait_planner::WALK_ZMP_CLEARANCE`).
    pub walk_zmp_clearance: f64,
    /// Side of the ZMP square of a plan that only walks (every step a walk step), m; plans with
    /// trot steps keep `robot.foot_size`. Default 0.1. Three standing feet hold a square far
    /// larger than the ideal biped's point foot: ANYmal's triangle has an inradius of about 0.19 m,
    /// and the square sits `walk_zmp_square / sqrt(2) + walk_zmp_clearance` inside every edge. A
    /// larger square gives the MPC the ZMP room to take a push and holds the swing-time ZMP
    /// deeper inside the triangle, at the price of more sway (docs/measurements.md, The walk's
    /// ZMP square).
    pub walk_zmp_square: f64,
    /// Side of a trot's ZMP square while all four feet stand (the square held at a diagonals'
    /// crossing between two swings), m, in a plan that only trots. Default 0.1. During the
    /// swings the square keeps `robot.foot_size` (two feet: the ZMP on their segment). The four
    /// feet's support holds a far larger square than the point foot's: room the MPC uses to take
    /// a push (docs/measurements.md, The trot's four-feet square); `robot.foot_size` gives the
    /// seed's plan.
    pub trot_four_feet_square: f64,
    /// The order a `[[command]]` schedule's walks step in: `auto` (default; each walk picks it
    /// when it starts: `mirrored` when its segment moves to the right, body-frame `vy < 0`, else
    /// `seed`), `seed` (LH, RF, LF, RH) or `mirrored` (RH, LF, RF, LH, the seed's left to right).
    /// The seed's order is chiral, so without the mirror a walk to the right is not the mirror
    /// image of the walk to the left (docs/measurements.md, The walk's order). The seed's plans
    /// (no `[[command]]`) step the seed's order.
    pub walk_order: WalkOrder,
}

/// [`Gait::walk_order`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WalkOrder {
    #[default]
    Auto,
    Seed,
    Mirrored,
}

/// Where a walk holds the ZMP during its three-feet phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WalkZmp {
    #[default]
    Triangle,
    Seed,
}

impl Default for Gait {
    fn default() -> Self {
        Gait {
            kind: GaitKind::Stand,
            heading_deg: 0.0,
            step_length: 0.15,
            max_step_length: None,
            step_time: None,
            min_step_time: None,
            max_acceleration: None,
            swing_time: None,
            swing_height: 0.03,
            initial_stance: 0.5,
            walk_zmp: WalkZmp::Triangle,
            walk_zmp_clearance: 0.01,
            walk_zmp_square: WALK_ZMP_SQUARE,
            trot_four_feet_square: TROT_FOUR_FEET_SQUARE,
            walk_order: WalkOrder::Auto,
        }
    }
}

impl Gait {
    /// [`Gait::max_step_length`] with the gait's default when unset, m.
    pub fn max_step_length(&self) -> f64 {
        self.max_step_length.unwrap_or(match self.kind {
            GaitKind::Walk => WALK_MAX_STEP_LENGTH,
            _ => TROT_MAX_STEP_LENGTH,
        })
    }

    /// The step length the plan takes: `step_length` cut to [`Gait::max_step_length`], m.
    pub fn planned_step_length(&self) -> f64 {
        self.step_length.min(self.max_step_length())
    }

    /// Step duration, s, with the gait's default when unset.
    pub fn step_time(&self) -> f64 {
        self.step_time.unwrap_or(match self.kind {
            GaitKind::Walk => 0.5,
            _ => 0.8,
        })
    }
    /// [`Gait::min_step_time`] with its default (`step_time`) when unset, s.
    pub fn min_step_time(&self) -> f64 {
        self.min_step_time.unwrap_or_else(|| self.step_time())
    }
    /// Moving-phase duration, s, with the gait's default when unset.
    pub fn swing_time(&self) -> f64 {
        self.swing_time.unwrap_or(match self.kind {
            GaitKind::Walk => 0.35,
            _ => 0.5,
        })
    }
    /// phi in radians.
    pub fn heading_rad(&self) -> f64 {
        self.heading_deg.to_radians()
    }
}

/// `[kinematics]`: the foot's kinematic box around its previous foothold (seed Figure 3), m.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kinematics {
    /// F: forward range.
    pub forward: f64,
    /// B: backward range.
    pub backward: f64,
    /// I: toward the body's sagittal plane.
    pub inside: f64,
    /// O: away from the body's sagittal plane.
    pub outside: f64,
}

impl Default for Kinematics {
    fn default() -> Self {
        Kinematics { forward: 0.5, backward: 0.5, inside: 0.4, outside: 0.4 }
    }
}

/// `[mpc]`: the IS-MPC of the ideal biped.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mpc {
    /// delta: sampling time, s.
    pub timestep: f64,
    /// C, samples. Default: trot 160, walk 100.
    pub control_horizon: Option<usize>,
    /// P, samples. Default: trot 320, walk 200.
    pub prediction_horizon: Option<usize>,
    /// F': footsteps that are decision variables.
    pub footsteps: usize,
    /// beta: weight of the footstep error. Default: trot 1e7, walk 1e9.
    pub beta: Option<f64>,
    pub tail: Tail,
    /// Enforce the stability constraint (turning it off is for experiments only).
    pub stability_constraint: bool,
    /// In a DART trial, feed the measured CoM back to the MPC (through `[control]`'s gate and
    /// deadbands). Default: off under `control.kind = "wbc"`, whose stance takes a push the plan
    /// never hears of, and on under `"ik_pd"`, whose joint PD would pull a pushed body back to an
    /// unchanged plan; see [`Mpc::feedback`].
    pub feedback: Option<bool>,
    /// Move a CoM state the QP cannot capture (its DCM outside the feasible interval) to the
    /// interval, shrunk by `mpc.dcm_margin`, by changing its velocity (IS-MPC's feasibility
    /// region); off: such a state makes the QP infeasible.
    pub project_dcm: bool,
    /// m: margin of `mpc.project_dcm` inside each end of the feasible DCM interval.
    pub dcm_margin: f64,
    /// Consecutive ticks whose QP may fail (the previous solution is applied meanwhile, and each
    /// failure is counted) before the run stops; 0: the first failure stops it.
    pub max_failed_ticks: usize,
    /// Half width of the band around the standing diagonal that must hold a trot's ZMP, m, > 0;
    /// unset (the default): the ideal biped's square of side `robot.foot_size` alone, which lets
    /// the plan put its ZMP up to 13.7 mm off the two standing feet's line, where no contact
    /// force can put it. Set, the per-axis ZMP square shrinks to lie inside the band around
    /// every standing diagonal of the plan: a plan the feet can realize, less room for the QP.
    pub trot_zmp_band: Option<f64>,
}

impl Mpc {
    /// [`Mpc::feedback`] with the controller's default when unset: on for `ik_pd`, off for `wbc`.
    pub fn feedback(&self, kind: ControllerKind) -> bool {
        self.feedback.unwrap_or(kind == ControllerKind::IkPd)
    }
}

impl Default for Mpc {
    fn default() -> Self {
        Mpc {
            timestep: 0.01,
            control_horizon: None,
            prediction_horizon: None,
            footsteps: 3,
            beta: None,
            tail: Tail::Truncated,
            stability_constraint: true,
            feedback: None,
            project_dcm: true,
            dcm_margin: 0.005,
            max_failed_ticks: 20,
            trot_zmp_band: None,
        }
    }
}

/// `[trial]`: the run.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Trial {
    /// Simulated time, s.
    pub duration: f64,
    /// DART's time step, s.
    pub physics_timestep: f64,
    pub collision: Collision,
    /// Coulomb friction coefficient of feet and ground.
    pub friction: f64,
}

impl Default for Trial {
    fn default() -> Self {
        Trial { duration: 20.0, physics_timestep: 0.001, collision: Collision::Ode, friction: 1.0 }
    }
}

/// `[push]`: an external force on the base, world frame.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Push {
    /// s from the start.
    pub start: f64,
    /// s; 0 = no push.
    pub duration: f64,
    /// N, world frame, applied at the base.
    pub force: [f64; 3],
}

/// `[disturbance]`: an extra CoM acceleration of the planner's LIP (seed section 8.4).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Disturbance {
    /// s from the start.
    pub start: f64,
    /// s; 0 = none.
    pub duration: f64,
    /// m/s², [x, y].
    pub accel: [f64; 2],
}

/// `[fall]`: when a trial counts as fallen.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fall {
    /// Base origin below this height, m.
    pub min_base_height: f64,
    /// Roll or pitch beyond this, degrees.
    pub max_tilt_deg: f64,
}

impl Default for Fall {
    fn default() -> Self {
        Fall { min_base_height: 0.25, max_tilt_deg: 30.0 }
    }
}

/// Steepest `terrain.slope_deg` accepted, degrees: ANYmal's stance cannot stand a steeper plane
/// with a level base (the uphill knees run out of reach), whatever the friction.
pub const MAX_SLOPE_DEG: f64 = 20.0;

/// `[plant]`: how the simulated robot differs from the controller's model (the URDF), which the
/// controller keeps. Defaults: the model itself.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Plant {
    /// A mass fixed to the base, kg (0: none).
    pub payload_mass: f64,
    /// Where the payload's centre of mass sits, m, base frame.
    pub payload_offset: [f64; 3],
    /// Factor on every link's mass and inertia (1).
    pub mass_scale: f64,
    /// Factor on the torque the motors deliver for a command (1; 0.7 = 30 % weaker).
    pub torque_scale: f64,
    /// Viscous damping in every actuated joint, N m s/rad (0).
    pub joint_damping: f64,
}

impl Default for Plant {
    fn default() -> Self {
        Plant { payload_mass: 0.0, payload_offset: [0.0; 3], mass_scale: 1.0, torque_scale: 1.0, joint_damping: 0.0 }
    }
}

impl Plant {
    /// Whether the plant is the model itself.
    pub fn is_model(&self) -> bool {
        *self == Plant::default()
    }
}

/// `[recovery]`: recovery from pushes by step timing (the planner's `Recovery`). When the measured
/// CoM's DCM `x + v / eta` leaves the one the MPC plans from by more than `dcm_error` (or the MPC's
/// QP fails), the step in progress is cut short: its swing lands `landing_time` after the cut (not
/// before `min_swing` has passed), the four-feet phase after it lasts at most `min_stance`, and
/// every later step moves earlier by the time saved.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Recovery {
    /// On or off. Default: on for a trot, off for a walk (its push map measured no better with it:
    /// docs/measurements.md, Pushes from every side). [`Recovery::step_timing_for`] resolves it.
    pub step_timing: Option<bool>,
    /// m: DCM error that cuts the step. Default 0.15 (the undisturbed trot_phi0's largest is
    /// 0.064 m, a 20-50 N s push's 0.25-0.4 m).
    pub dcm_error: f64,
    /// s: from the cut to the cut swing's touchdown and to the next step's start, at the
    /// earliest (at least one MPC tick). Default 0.25 (0.05 and 0.15 measured worse).
    pub landing_time: f64,
    /// s: shortest swing a cut leaves (> 0). Default 0.2.
    pub min_swing: f64,
    /// s: longest four-feet phase after a cut. Default 0.05.
    pub min_stance: f64,
}

impl Default for Recovery {
    fn default() -> Self {
        Recovery { step_timing: None, dcm_error: 0.15, landing_time: 0.25, min_swing: 0.2, min_stance: 0.05 }
    }
}

impl Recovery {
    /// Whether step timing is on for a scenario of `gait.kind` `kind` (a command schedule's moving gait).
    pub fn step_timing_for(&self, kind: GaitKind) -> bool {
        self.step_timing.unwrap_or(kind == GaitKind::Trot)
    }

    /// The settings with `step_timing` resolved for `kind` (as summary.json's `options` records them).
    pub fn resolved(&self, kind: GaitKind) -> Recovery {
        Recovery { step_timing: Some(self.step_timing_for(kind)), ..*self }
    }
}

/// `[sensing]`: what the controller reads of the simulated state. Zero-mean Gaussian noise, one
/// sigma per key, drawn independently per component and physics step from `seed`; defaults: exact.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensing {
    /// Base position, m.
    pub base_position_noise: f64,
    /// Base orientation, rad: each component of a small rotation vector applied to the true one.
    pub base_orientation_noise: f64,
    /// Base linear (m/s) and angular (rad/s) velocity.
    pub base_velocity_noise: f64,
    /// Joint angles, rad.
    pub joint_angle_noise: f64,
    /// Joint velocities, rad/s.
    pub joint_velocity_noise: f64,
    /// Random seed.
    pub seed: u64,
    /// Physics steps between a state and its use by the controller (0: none; 2 = 2 ms at 1 kHz).
    pub delay_steps: u32,
}

impl Default for Sensing {
    fn default() -> Self {
        Sensing {
            base_position_noise: 0.0,
            base_orientation_noise: 0.0,
            base_velocity_noise: 0.0,
            joint_angle_noise: 0.0,
            joint_velocity_noise: 0.0,
            seed: 0,
            delay_steps: 0,
        }
    }
}

impl Sensing {
    /// Whether the controller reads the exact, current state.
    pub fn is_exact(&self) -> bool {
        let s = Sensing { seed: 0, ..*self };
        s == Sensing::default()
    }
}

/// Which controller turns the references into joint torques.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Whole-body IK to joint angles, joint PD plus the stance contacts' feedforward.
    IkPd,
    /// Torque-level whole-body control: a QP every `wbc.steps_per_solve` physics steps on DART's
    /// dynamics (the IK's joint angles only as its posture target). The default.
    #[default]
    Wbc,
}

/// `[control]`: the joint-level controller of DART trials.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    /// `wbc` (default: a torque-level whole-body QP every `wbc.steps_per_solve` physics steps,
    /// the MPC open loop unless `mpc.feedback` is set) or `ik_pd` (IK, joint PD and the contacts'
    /// feedforward, the MPC fed back unless `mpc.feedback = false`).
    pub kind: ControllerKind,
    /// Joint stiffness, N m/rad.
    pub kp: f64,
    /// Joint damping, N m s/rad.
    pub kd: f64,
    /// Damping lambda of the damped least-squares IK, m^2. Default 3e-4: larger keeps a straight
    /// leg away from its singularity (a knee at its torque limit), smaller tracks more exactly.
    pub ik_damping: f64,
    /// Newton iterations of the IK per MPC tick, warm-started from the last tick (>= 1). Default:
    /// 3 under `ik_pd`, whose joint PD tracks the IK's angles; 1 under `wbc`, which takes them only
    /// as its posture target (one iteration measured the same on the seed's sweeps and saves 1 % of
    /// a trial's CPU). [`Control::ik_iterations`] resolves it.
    pub ik_iterations: Option<usize>,
    /// The stance feet also push the base for the planner's CoM acceleration eta^2 (c - z)
    /// (feedforward `J_com,base^T m c''` on top of the static balance). Default: walk on, trot off.
    pub accel_feedforward: Option<bool>,
    /// Each swing starts where the foot stands, not at its planned foothold (the offset fades out
    /// over the swing). Default off: on, long steps and the trot's 0.1 s push map fare better,
    /// but under `ik_pd` pushes held 0.1-0.3 s and the walk's push map fare worse
    /// (docs/measurements.md, Lift-off from where the foot stands).
    pub swing_from_measured: bool,
    /// A swing foot found on the ground in the second half of its swing stops where it landed
    /// and stands there. Default on; off, it is dragged along the rest of its swing path.
    pub early_touchdown: bool,
    /// alpha: weight of the measured CoM position error fed back to the planner,
    /// `c_fb = c_own + alpha dz(c_measured - c_own)`, in [0, 1]. Default 1.
    pub feedback_gain: f64,
    /// The same weight for the CoM velocity error (the tick's mean velocity), in [0, 1]. Default 0.
    pub feedback_velocity_gain: f64,
    /// Half width d of the position error's deadband dz(e) = sign(e) max(|e| - d, 0), m.
    /// Default 0.002: errors within it are left to the whole-body tracking.
    pub feedback_deadband: f64,
    /// Deadband of the velocity error, m/s. Default 0.
    pub feedback_velocity_deadband: f64,
    /// Feed back only while the plan and the robot have the four feet down, after
    /// `control.feedback_settle`. Default on; off, every tick is fed back.
    pub feedback_gate: bool,
    /// Time after the plan's four feet come down before the gate opens, s. Default
    /// max(step_time - swing_time - 0.2, 0): the gate is open for the last 0.2 s of the phase.
    pub feedback_settle: Option<f64>,
}

impl Default for Control {
    fn default() -> Self {
        Control {
            kind: ControllerKind::Wbc,
            kp: 300.0,
            kd: 10.0,
            ik_damping: 3e-4,
            ik_iterations: None,
            accel_feedforward: None,
            swing_from_measured: false,
            early_touchdown: true,
            feedback_gain: 1.0,
            feedback_velocity_gain: 0.0,
            feedback_deadband: 0.002,
            feedback_velocity_deadband: 0.0,
            feedback_gate: true,
            feedback_settle: None,
        }
    }
}

impl Control {
    /// [`Control::ik_iterations`] with the controller's default when unset: 3 under `ik_pd`, 1
    /// under `wbc`.
    pub fn ik_iterations(&self) -> usize {
        self.ik_iterations.unwrap_or(match self.kind {
            ControllerKind::IkPd => 3,
            ControllerKind::Wbc => 1,
        })
    }

    /// [`Control::accel_feedforward`] with the gait's default when unset.
    pub fn accel_feedforward(&self, kind: GaitKind) -> bool {
        self.accel_feedforward.unwrap_or(kind == GaitKind::Walk)
    }
}

/// `[runtime]`: where a trial's planner runs. Thread layout: wall times change; `spin_wait` and
/// `parallel_axes` leave the figures as they are, `solve_ahead` moves them within the QP solver's
/// tolerance (about 1e-9 relative: a speculated solution is the same QP's optimum).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Runtime {
    /// Run the planner on a second thread that solves the next tick's QP while the loop runs the
    /// IK and the physics. Default on; off, the planner runs on the loop's thread.
    pub solve_ahead: bool,
    /// With `solve_ahead`, the two threads poll for their hand-over up to 2 ms before they block.
    /// Default on: faster alone, but it takes a core from other trials when more threads than
    /// cores run (`quadgait sweep --jobs` > 1 turns it off in its trials' command lines).
    pub spin_wait: bool,
    /// Solve the x and y QPs of a tick on two threads in the open-loop planner runs (`quadgait
    /// plan`, a trial's reference run). Default on.
    pub parallel_axes: bool,
}

impl Default for Runtime {
    fn default() -> Self {
        Runtime { solve_ahead: true, spin_wait: true, parallel_axes: true }
    }
}

/// One `[[command]]` segment: a velocity command in the body frame, piecewise constant from `at`
/// until the next segment's `at` (the last until the end of the run).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Command {
    /// s, when this segment starts (strictly increasing; the first is 0).
    pub at: f64,
    /// `stand`, `walk` or `trot`.
    pub gait: GaitKind,
    /// m/s, forward (body x). Default 0.
    #[serde(default)]
    pub vx: f64,
    /// m/s, to the left (body y). Default 0.
    #[serde(default)]
    pub vy: f64,
    /// deg/s, counter-clockwise about z. Default 0.
    #[serde(default)]
    pub yaw_rate_deg: f64,
}

/// `[wbc]`: the torque-level whole-body controller (`control.kind = "wbc"`); the torque limits
/// are the URDF's. Higher task gains track tighter and ask more torque; the weights trade the tasks
/// against each other.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Wbc {
    /// CoM position gain of the CoM acceleration task, 1/s^2. Default 200.0: with `kd_com` a
    /// critically damped task of 14 rad/s, stiff enough that the stance resists a push the open-loop
    /// plan does not hear of; a stiffer task asks more torque and slides long lateral walk steps.
    pub kp_com: f64,
    /// CoM velocity gain, 1/s. Default 28.0 (about `2 sqrt(kp_com)`).
    pub kd_com: f64,
    /// base orientation gain (level, commanded yaw), 1/s^2. Default 100.0.
    pub kp_base: f64,
    /// base angular velocity gain, 1/s. Default 20.0.
    pub kd_base: f64,
    /// swing foot position gain, 1/s^2. Default 400.0.
    pub kp_swing: f64,
    /// swing foot velocity gain, 1/s. Default 40.0.
    pub kd_swing: f64,
    /// gain of the pull toward the IK joint angles, 1/s^2. Default 25.0.
    pub kp_posture: f64,
    /// joint velocity damping of the posture task, 1/s. Default 10.0.
    pub kd_posture: f64,
    /// weight of the CoM task. Default 1.0.
    pub w_com: f64,
    /// weight of the base orientation task. Default 1.0.
    pub w_base: f64,
    /// weight of the swing feet tasks. Default 1.0.
    pub w_swing: f64,
    /// weight of the posture task (> 0: keeps the QP strictly convex). Default 0.0001.
    pub w_posture: f64,
    /// weight of the contact forces (> 0). Default 1e-06.
    pub w_force: f64,
    /// friction coefficient of the contact pyramid (the controller's estimate, not `trial.friction`). Default 0.6.
    pub friction: f64,
    /// smallest normal force of a stance foot, N. Default 5.0.
    pub min_normal_force: f64,
    /// physics steps per QP solve, >= 1; the torques are held (zero-order hold) over the steps
    /// in between, as a drive holds its last command, and a new MPC tick solves at once. 2 solves
    /// at 500 Hz with 1 ms steps, as legged robots' whole-body controllers commonly run: half the
    /// controller's cost per step for 1 ms more lag. Default 2.
    pub steps_per_solve: u32,
    /// keep each knee bent: the QP brakes a knee that would come within `min_knee_bend` of
    /// straight within `knee_horizon` (a swing target beyond the leg's reach otherwise drives the
    /// knee through its singularity and inverts it). Default true.
    pub knee_limit: bool,
    /// smallest knee bend from straight the knee bound keeps, rad, in [0, pi/2). Default 0.1.
    pub min_knee_bend: f64,
    /// look-ahead of the knee bound, s, > 0. Default 0.1.
    pub knee_horizon: f64,
}

impl Default for Wbc {
    fn default() -> Self {
        Wbc {
            kp_com: 200.0,
            kd_com: 28.0,
            kp_base: 100.0,
            kd_base: 20.0,
            kp_swing: 400.0,
            kd_swing: 40.0,
            kp_posture: 25.0,
            kd_posture: 10.0,
            w_com: 1.0,
            w_base: 1.0,
            w_swing: 1.0,
            w_posture: 1e-4,
            w_force: 1e-6,
            friction: 0.6,
            min_normal_force: 5.0,
            steps_per_solve: 2,
            knee_limit: true,
            min_knee_bend: 0.1,
            knee_horizon: 0.1,
        }
    }
}

/// `[verdict]`: the limits a gait trial must meet to pass (the torque limit is the URDF's).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Verdict {
    /// Largest |distance / plan distance - 1| of the CoM's travel, fraction. Default 0.20.
    pub max_distance_error: f64,
    /// Largest difference between the CoM's heading and the plan's, degrees. Default 5.
    pub max_heading_error_deg: f64,
    /// Slide of a stance foot's contact point must stay below this, m. Default 0.02.
    pub max_foot_slip: f64,
    /// With `[[command]]`: largest difference between the base's final yaw and the command's
    /// integrated yaw (as the gait realizes it), degrees. Default 5.
    pub max_yaw_error_deg: f64,
    /// With `[[command]]`: a segment's mean velocities may differ from the command (after any
    /// cut) by this fraction of it, or by `verdict.min_speed_tolerance`, whichever is larger.
    /// Default 0.15.
    pub speed_tolerance: f64,
    /// m/s. Default 0.02.
    pub min_speed_tolerance: f64,
    /// deg/s, the floor of the yaw-rate tolerance (the fraction is `verdict.speed_tolerance`).
    /// Default 2.
    pub min_yaw_rate_tolerance_deg: f64,
    /// s, the start of each segment left out of its means (the gait's transition). Default 1.
    pub settle_s: f64,
}

impl Default for Verdict {
    fn default() -> Self {
        Verdict {
            max_distance_error: 0.20,
            max_heading_error_deg: 5.0,
            max_foot_slip: 0.02,
            max_yaw_error_deg: 5.0,
            speed_tolerance: 0.15,
            min_speed_tolerance: 0.02,
            min_yaw_rate_tolerance_deg: 2.0,
            settle_s: 1.0,
        }
    }
}

/// A whole scenario.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    pub robot: Robot,
    pub gait: Gait,
    pub kinematics: Kinematics,
    pub mpc: Mpc,
    pub trial: Trial,
    pub push: Push,
    pub disturbance: Disturbance,
    pub fall: Fall,
    pub control: Control,
    pub runtime: Runtime,
    pub wbc: Wbc,
    pub terrain: Terrain,
    pub plant: Plant,
    pub sensing: Sensing,
    pub recovery: Recovery,
    pub verdict: Verdict,
    /// `[[command]]`: the velocity command schedule. Empty: one constant segment from `[gait]`
    /// (`kind`, `heading_deg`, `step_length`) with the body's yaw held at 0. Given, its moving gait
    /// becomes `gait.kind` (and so chooses the gait-dependent defaults), and `gait.heading_deg` and
    /// `gait.step_length` are not used.
    #[serde(rename = "command")]
    pub commands: Vec<Command>,
    /// The file it came from (for messages).
    #[serde(skip)]
    pub source: PathBuf,
}

impl Scenario {
    /// Reads, overrides (`KEY=VALUE`, VALUE a TOML value or a bare word) and validates a scenario file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io { file: path.to_path_buf(), reason: e.to_string() })?;
        Self::from_str_with(&text, path, overrides)
    }

    /// As [`Scenario::load`] for text already read; `path` names it in messages and anchors relative paths.
    pub fn from_str_with(text: &str, path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
        let file = path.to_path_buf();
        let parse_err = |e: toml::de::Error| ScenarioError::Parse {
            file: file.clone(),
            line: e.span().map(|s| line_of(text, s.start)).unwrap_or(1),
            reason: e.message().trim().replace('\n', " "),
        };
        // Parse the file alone first so that its own errors carry a line number.
        let mut scenario: Scenario = toml::from_str(text).map_err(parse_err)?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if let Some(u) = scenario.robot.urdf.as_mut().filter(|u| u.is_relative()) {
            *u = base_dir.join(&*u);
        }
        if !overrides.is_empty() {
            let mut table: toml::Table = toml::from_str(text).map_err(parse_err)?;
            for assignment in overrides {
                let (key, value) = parse_assignment(assignment).map_err(|reason| ScenarioError::Override {
                    file: file.clone(),
                    assignment: assignment.clone(),
                    reason,
                })?;
                set_dotted(&mut table, &key, value).map_err(|reason| ScenarioError::Override {
                    file: file.clone(),
                    assignment: assignment.clone(),
                    reason,
                })?;
                // Deserialize after each override so a bad one is named.
                let next: Scenario = toml::Value::Table(table.clone()).try_into().map_err(|e: toml::de::Error| {
                    ScenarioError::Override {
                        file: file.clone(),
                        assignment: assignment.clone(),
                        reason: e.message().trim().replace('\n', " "),
                    }
                })?;
                let urdf = if key == "robot.urdf" { next.robot.urdf.clone() } else { scenario.robot.urdf.clone() };
                scenario = next;
                scenario.robot.urdf = urdf;
            }
        }
        scenario.source = file;
        // A schedule names its gait: the gait-dependent defaults (step time, horizons, ...) follow it.
        if let Some(c) = scenario.commands.iter().find(|c| c.gait != GaitKind::Stand) {
            scenario.gait.kind = c.gait;
        }
        scenario.validate()?;
        Ok(scenario)
    }

    /// Every step of the plan walks: `gait.kind = "walk"` and no `[[command]]` trots.
    pub fn walks_only(&self) -> bool {
        self.gait.kind == GaitKind::Walk && self.commands.iter().all(|c| c.gait != GaitKind::Trot)
    }

    /// Every step of the plan trots: `gait.kind = "trot"` and no `[[command]]` walks.
    pub fn trots_only(&self) -> bool {
        self.gait.kind == GaitKind::Trot && self.commands.iter().all(|c| c.gait != GaitKind::Walk)
    }

    /// Side of the IS-MPC's ZMP square while held at a fictitious foot, m:
    /// `gait.trot_four_feet_square` for a plan that only trots ([`Scenario::trots_only`]), else
    /// none (the square keeps [`Scenario::zmp_square`]).
    pub fn hold_square(&self) -> Option<f64> {
        self.trots_only().then_some(self.gait.trot_four_feet_square)
    }

    /// Side of the IS-MPC's ZMP square, m: `gait.walk_zmp_square` for a plan that only walks
    /// ([`Scenario::walks_only`]), else `robot.foot_size`.
    pub fn zmp_square(&self) -> f64 {
        if self.walks_only() {
            self.gait.walk_zmp_square
        } else {
            self.robot.foot_size
        }
    }

    /// C in samples, with the gait's default when unset.
    pub fn control_horizon(&self) -> usize {
        self.mpc.control_horizon.unwrap_or(match self.gait.kind {
            GaitKind::Walk => 100,
            _ => 160,
        })
    }
    /// P in samples, with the gait's default when unset.
    pub fn prediction_horizon(&self) -> usize {
        self.mpc.prediction_horizon.unwrap_or(match self.gait.kind {
            GaitKind::Walk => 200,
            _ => 320,
        })
    }
    /// beta, with the gait's default when unset.
    pub fn beta(&self) -> f64 {
        self.mpc.beta.unwrap_or(match self.gait.kind {
            GaitKind::Walk => 1e9,
            _ => 1e7,
        })
    }
    /// Physics steps per MPC tick.
    pub fn physics_per_tick(&self) -> usize {
        (self.mpc.timestep / self.trial.physics_timestep).round() as usize
    }

    /// Checks every value for physical sense; the first failure names its key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let bad = |key: &str, reason: String| {
            Err(ScenarioError::Invalid { file: self.source.clone(), key: key.to_string(), reason })
        };
        let positive: [(&str, f64); 17] = [
            ("robot.com_height", self.robot.com_height),
            ("robot.length", self.robot.length),
            ("robot.half_width", self.robot.half_width),
            ("robot.foot_size", self.robot.foot_size),
            ("gait.walk_zmp_square", self.gait.walk_zmp_square),
            ("gait.trot_four_feet_square", self.gait.trot_four_feet_square),
            ("gait.step_time", self.gait.step_time()),
            ("gait.swing_time", self.gait.swing_time()),
            ("gait.max_step_length", self.gait.max_step_length()),
            ("kinematics.forward", self.kinematics.forward),
            ("kinematics.backward", self.kinematics.backward),
            ("kinematics.inside", self.kinematics.inside),
            ("kinematics.outside", self.kinematics.outside),
            ("mpc.timestep", self.mpc.timestep),
            ("mpc.beta", self.beta()),
            ("trial.duration", self.trial.duration),
            ("trial.physics_timestep", self.trial.physics_timestep),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("must be a finite number > 0, got {v}"));
            }
        }
        if let Some(v) = self.mpc.trot_zmp_band.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return bad("mpc.trot_zmp_band", format!("must be a finite number > 0, got {v}"));
        }
        if self.gait.walk_order != WalkOrder::Auto && self.commands.is_empty() {
            return bad(
                "gait.walk_order",
                "orders the walks of a [[command]] schedule; the seed's plans (no [[command]]) step the seed's order"
                    .into(),
            );
        }
        let non_negative: [(&str, f64); 23] = [
            ("mpc.dcm_margin", self.mpc.dcm_margin),
            ("gait.walk_zmp_clearance", self.gait.walk_zmp_clearance),
            ("gait.step_length", self.gait.step_length),
            ("gait.swing_height", self.gait.swing_height),
            ("gait.initial_stance", self.gait.initial_stance),
            ("trial.friction", self.trial.friction),
            ("push.start", self.push.start),
            ("push.duration", self.push.duration),
            ("disturbance.start", self.disturbance.start),
            ("disturbance.duration", self.disturbance.duration),
            ("control.kp", self.control.kp),
            ("control.kd", self.control.kd),
            ("control.ik_damping", self.control.ik_damping),
            ("control.feedback_deadband", self.control.feedback_deadband),
            ("control.feedback_velocity_deadband", self.control.feedback_velocity_deadband),
            ("control.feedback_settle", self.control.feedback_settle.unwrap_or(0.0)),
            ("verdict.max_distance_error", self.verdict.max_distance_error),
            ("verdict.max_heading_error_deg", self.verdict.max_heading_error_deg),
            ("verdict.max_yaw_error_deg", self.verdict.max_yaw_error_deg),
            ("verdict.speed_tolerance", self.verdict.speed_tolerance),
            ("verdict.min_speed_tolerance", self.verdict.min_speed_tolerance),
            ("verdict.min_yaw_rate_tolerance_deg", self.verdict.min_yaw_rate_tolerance_deg),
            ("verdict.settle_s", self.verdict.settle_s),
        ];
        for (key, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, format!("must be a finite number >= 0, got {v}"));
            }
        }
        for (key, v) in [
            ("control.feedback_gain", self.control.feedback_gain),
            ("control.feedback_velocity_gain", self.control.feedback_velocity_gain),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return bad(key, format!("must be a number in [0, 1], got {v}"));
            }
        }
        if !(self.verdict.max_foot_slip.is_finite() && self.verdict.max_foot_slip > 0.0) {
            return bad(
                "verdict.max_foot_slip",
                format!("must be a finite number > 0, got {}", self.verdict.max_foot_slip),
            );
        }
        for (i, c) in self.commands.iter().enumerate() {
            let key = |k: &str| format!("command[{i}].{k}");
            for (k, v) in [("at", c.at), ("vx", c.vx), ("vy", c.vy), ("yaw_rate_deg", c.yaw_rate_deg)] {
                if !v.is_finite() {
                    return bad(&key(k), format!("must be a finite number, got {v}"));
                }
            }
            if i == 0 && c.at != 0.0 {
                return bad(&key("at"), format!("the first segment must start at 0 s, got {}", c.at));
            }
            if i > 0 && c.at <= self.commands[i - 1].at {
                return bad(
                    &key("at"),
                    format!("{} s is not after the previous segment's {} s", c.at, self.commands[i - 1].at),
                );
            }
        }
        for (key, v) in [
            ("wbc.kp_com", self.wbc.kp_com),
            ("wbc.kd_com", self.wbc.kd_com),
            ("wbc.kp_base", self.wbc.kp_base),
            ("wbc.kd_base", self.wbc.kd_base),
            ("wbc.kp_swing", self.wbc.kp_swing),
            ("wbc.kd_swing", self.wbc.kd_swing),
            ("wbc.kp_posture", self.wbc.kp_posture),
            ("wbc.kd_posture", self.wbc.kd_posture),
            ("wbc.w_com", self.wbc.w_com),
            ("wbc.w_base", self.wbc.w_base),
            ("wbc.w_swing", self.wbc.w_swing),
            ("wbc.w_posture", self.wbc.w_posture),
            ("wbc.w_force", self.wbc.w_force),
            ("wbc.friction", self.wbc.friction),
            ("wbc.min_normal_force", self.wbc.min_normal_force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, format!("must be a finite number >= 0, got {v}"));
            }
        }
        for (key, v) in [
            ("wbc.w_posture", self.wbc.w_posture),
            ("wbc.w_force", self.wbc.w_force),
            ("wbc.friction", self.wbc.friction),
        ] {
            if v <= 0.0 {
                return bad(key, format!("must be > 0, got {v}"));
            }
        }
        if self.wbc.steps_per_solve == 0 {
            return bad("wbc.steps_per_solve", "must be at least 1 (a solve every physics step)".into());
        }
        let bend = self.wbc.min_knee_bend;
        if !(bend.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&bend)) {
            return bad("wbc.min_knee_bend", format!("must be in [0, pi/2) rad, got {bend}"));
        }
        let horizon = self.wbc.knee_horizon;
        if !(horizon.is_finite() && horizon > 0.0) {
            return bad("wbc.knee_horizon", format!("must be a finite number > 0, got {horizon}"));
        }
        self.validate_robust()?;
        let r = &self.recovery;
        for (key, v) in [("recovery.dcm_error", r.dcm_error), ("recovery.min_swing", r.min_swing)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("must be a finite number > 0, got {v}"));
            }
        }
        for (key, v) in [("recovery.landing_time", r.landing_time), ("recovery.min_stance", r.min_stance)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, format!("must be a finite number >= 0, got {v}"));
            }
        }
        if self.control.ik_iterations == Some(0) {
            return bad("control.ik_iterations", "must be at least 1".into());
        }
        if !self.gait.heading_deg.is_finite() {
            return bad("gait.heading_deg", "must be finite".into());
        }
        if self.push.force.iter().any(|f| !f.is_finite()) {
            return bad("push.force", "must be three finite numbers (N)".into());
        }
        if self.disturbance.accel.iter().any(|a| !a.is_finite()) {
            return bad("disturbance.accel", "must be two finite numbers (m/s^2)".into());
        }
        if self.robot.com_height > 2.0 {
            return bad("robot.com_height", format!("{} m is not a legged robot's CoM height", self.robot.com_height));
        }
        if self.gait.swing_time() > self.gait.step_time() {
            return bad(
                "gait.swing_time",
                format!("{} s is longer than gait.step_time {} s", self.gait.swing_time(), self.gait.step_time()),
            );
        }
        if self.robot.foot_size >= self.robot.length.min(2.0 * self.robot.half_width) {
            return bad("robot.foot_size", "must be smaller than the stance it stands in".into());
        }
        if let Some(side) = self.hold_square() {
            let room = 0.5 * self.robot.length.min(2.0 * self.robot.half_width);
            if side >= room {
                return bad(
                    "gait.trot_four_feet_square",
                    format!("{side} m is not inside the middle half of the four feet's stance ({room} m)"),
                );
            }
        }
        if self.walks_only() {
            // The square's half diagonal and clearance inside the inradius of the stance's
            // three-feet triangle (legs `length` and `2 half_width`).
            let (l, w) = (self.robot.length, 2.0 * self.robot.half_width);
            let r = 0.5 * (l + w - l.hypot(w));
            let need = self.gait.walk_zmp_square / std::f64::consts::SQRT_2 + self.gait.walk_zmp_clearance;
            if need >= r {
                return bad(
                    "gait.walk_zmp_square",
                    format!(
                        "{} m with gait.walk_zmp_clearance {} m does not fit in the three standing feet's \
                         triangle (inradius {r:.3} m)",
                        self.gait.walk_zmp_square, self.gait.walk_zmp_clearance
                    ),
                );
            }
        }
        let ratio = self.mpc.timestep / self.trial.physics_timestep;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 {
            return bad(
                "trial.physics_timestep",
                format!(
                    "{} s must divide mpc.timestep {} s a whole number of times",
                    self.trial.physics_timestep, self.mpc.timestep
                ),
            );
        }
        if self.trial.duration / self.trial.physics_timestep > 1e8 {
            return bad("trial.duration", "more than 1e8 physics steps".into());
        }
        let c = self.control_horizon();
        let p = self.prediction_horizon();
        if c == 0 {
            return bad("mpc.control_horizon", "must be at least 1 sample".into());
        }
        if p < c {
            return bad("mpc.prediction_horizon", format!("{p} samples is shorter than mpc.control_horizon {c}"));
        }
        if self.mpc.footsteps == 0 {
            return bad("mpc.footsteps", "must be at least 1".into());
        }
        Ok(())
    }
}

impl Scenario {
    /// `[terrain]`, `[plant]`, `[sensing]` and `gait.min_step_time`.
    fn validate_robust(&self) -> Result<(), ScenarioError> {
        let bad = |key: &str, reason: String| {
            Err(ScenarioError::Invalid { file: self.source.clone(), key: key.to_string(), reason })
        };
        let t = &self.terrain;
        let finite_non_negative: [(&str, f64); 14] = [
            ("terrain.slope_deg", t.slope_deg),
            ("terrain.foothold_shift", t.foothold_shift),
            ("terrain.edge_margin", t.edge_margin),
            ("terrain.step_height", t.step_height),
            ("terrain.block_height", t.block_height),
            ("plant.payload_mass", self.plant.payload_mass),
            ("plant.joint_damping", self.plant.joint_damping),
            ("sensing.base_position_noise", self.sensing.base_position_noise),
            ("sensing.base_orientation_noise", self.sensing.base_orientation_noise),
            ("sensing.base_velocity_noise", self.sensing.base_velocity_noise),
            ("sensing.joint_angle_noise", self.sensing.joint_angle_noise),
            ("sensing.joint_velocity_noise", self.sensing.joint_velocity_noise),
            ("terrain.step_start", t.step_start),
            ("gait.min_step_time", self.gait.min_step_time()),
        ];
        for (key, v) in finite_non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, format!("must be a finite number >= 0, got {v}"));
            }
        }
        for (key, v) in [
            ("terrain.step_depth", t.step_depth),
            ("terrain.block_size", t.block_size),
            ("plant.mass_scale", self.plant.mass_scale),
            ("plant.torque_scale", self.plant.torque_scale),
            ("gait.min_step_time", self.gait.min_step_time()),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, format!("must be a finite number > 0, got {v}"));
            }
        }
        if let Some(a) = self.gait.max_acceleration.filter(|a| !(a.is_finite() && *a > 0.0)) {
            return bad("gait.max_acceleration", format!("must be a finite number > 0, got {a}"));
        }
        if !(t.base_follow.is_finite() && (0.0..=1.0).contains(&t.base_follow)) {
            return bad("terrain.base_follow", format!("must be a number in [0, 1], got {}", t.base_follow));
        }
        if !t.slope_heading_deg.is_finite() {
            return bad("terrain.slope_heading_deg", format!("must be finite, got {}", t.slope_heading_deg));
        }
        if self.plant.payload_offset.iter().any(|v| !v.is_finite() || v.abs() > 1.0) {
            return bad("plant.payload_offset", "must be three finite numbers within 1 m of the base (m)".into());
        }
        if self.plant.mass_scale > 3.0 {
            return bad(
                "plant.mass_scale",
                format!("{} is beyond 3 (the robot could not stand)", self.plant.mass_scale),
            );
        }
        if self.plant.torque_scale > 10.0 {
            return bad("plant.torque_scale", format!("{} is beyond 10", self.plant.torque_scale));
        }
        if self.plant.payload_mass > 100.0 {
            return bad("plant.payload_mass", format!("{} kg is beyond 100 kg", self.plant.payload_mass));
        }
        if self.sensing.delay_steps > 1000 {
            return bad("sensing.delay_steps", format!("{} is more than 1000 physics steps", self.sensing.delay_steps));
        }
        if t.kind == TerrainKind::Slope {
            if t.slope_deg > MAX_SLOPE_DEG {
                return bad(
                    "terrain.slope_deg",
                    format!("{} deg is steeper than {MAX_SLOPE_DEG} deg: the stance cannot stand on it", t.slope_deg),
                );
            }
            let need = t.slope_deg.to_radians().tan();
            if need >= self.trial.friction {
                return bad(
                    "terrain.slope_deg",
                    format!(
                        "{} deg needs friction above tan(slope) = {need:.2}, trial.friction is {}: the stance would slide",
                        t.slope_deg, self.trial.friction
                    ),
                );
            }
        }
        if t.kind == TerrainKind::Steps {
            if t.step_height > 0.15 {
                return bad("terrain.step_height", format!("{} m is higher than 0.15 m", t.step_height));
            }
            if t.step_count == 0 || t.step_count > 100 {
                return bad("terrain.step_count", format!("must be in 1..=100, got {}", t.step_count));
            }
        }
        if t.kind == TerrainKind::Blocks && t.block_height > 0.1 {
            return bad("terrain.block_height", format!("{} m is higher than 0.1 m", t.block_height));
        }
        if self.gait.min_step_time() > self.gait.step_time() {
            return bad(
                "gait.min_step_time",
                format!("{} s is longer than gait.step_time {} s", self.gait.min_step_time(), self.gait.step_time()),
            );
        }
        Ok(())
    }
}

fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset).map(|s| s.matches('\n').count() + 1).unwrap_or(1)
}

/// Splits `a.b.c=VALUE`; VALUE is read as a TOML value, or as a string when it is not one (`gait.kind=trot`).
fn parse_assignment(assignment: &str) -> Result<(String, toml::Value), String> {
    let (key, raw) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err("empty key".into());
    }
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").ok_or("no value")?,
        Err(_) if !raw.is_empty() => toml::Value::String(raw.to_string()),
        Err(_) => return Err("empty value".into()),
    };
    Ok((key.to_string(), value))
}

/// `name[i]` → (`name`, Some(i)); `name` → (`name`, None).
fn indexed(part: &str) -> Result<(&str, Option<usize>), String> {
    match part.strip_suffix(']').and_then(|p| p.split_once('[')) {
        Some((name, i)) => Ok((name.trim(), Some(i.trim().parse().map_err(|_| format!("`{part}`: not an index"))?))),
        None => Ok((part, None)),
    }
}

/// Sets `a.b.c` (or `list[i].c`, an entry of an array of tables such as `[[command]]`) in `table`.
fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    let (last, sections) = parts.split_last().ok_or("empty key")?;
    let mut current = table;
    for (i, part) in sections.iter().enumerate() {
        let (name, index) = indexed(part)?;
        let here = || parts[..=i].join(".");
        current = match index {
            None => current
                .entry(name.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| format!("`{}` is not a section", here()))?,
            Some(k) => current
                .get_mut(name)
                .and_then(toml::Value::as_array_mut)
                .ok_or_else(|| format!("`{name}` is not a list of tables in the file"))?
                .get_mut(k)
                .ok_or_else(|| format!("`{}`: the file has no entry {k}", here()))?
                .as_table_mut()
                .ok_or_else(|| format!("`{}` is not a table", here()))?,
        };
    }
    // An integer given for a float key (`--set gait.heading_deg=30`) is meant as that float.
    let value = match (current.get(*last), value) {
        (Some(toml::Value::Float(_)), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (_, v) => v,
    };
    current.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests;
