//! A torque-level weighted whole-body controller (WBC): one small QP per physics step that
//! chooses the generalized accelerations and the stance feet's contact forces, and returns the
//! joint torques they imply.
//!
//! # Variables and dynamics
//!
//! With the DOF layout of [`crate::torque`] (18 velocities `v`: base angular (base frame), base
//! linear (base frame), 12 joints LF LH RF RH × HAA HFE KFE), DART's mass matrix `M`, Coriolis +
//! gravity `h`, and `J_c` the stacked linear Jacobians (world frame) of the `k` stance feet,
//!
//! ```text
//! M q̈ + h = Sᵀ τ + J_cᵀ f
//! ```
//!
//! The problem's unknowns are `q̈ (18)` and `f (3 per stance foot, N, world frame, LEGS order)`;
//! torques are not unknowns, the 12 joint rows give them:
//! `τ = M_j q̈ + h_j − J_c,jᵀ f` (`_b` are rows/columns 0..6, `_j` rows/columns 6..18).
//!
//! # Constraints
//!
//! The problem, over `(q̈, f)`: equalities (`6 + 3k` rows)
//!
//! ```text
//! M_b q̈ − J_c,bᵀ f = −h_b              (the 6 unactuated base rows)
//! J_c q̈            = −J̇_c v            (stance feet do not accelerate)
//! ```
//!
//! and inequalities (`5k + n_knee + 24` rows), on flat ground with the world `z` axis as its normal:
//!
//! ```text
//! ±f_x − μ/√2 f_z <= 0,  ±f_y − μ/√2 f_z <= 0     (4-face friction pyramid inside the cone)
//! −f_z <= −f_min                                   (minimum normal force)
//! −s q̈_knee <= −b̈_min                              (knee bound, each bounded knee)
//! ±(M_j q̈ − J_c,jᵀ f) <= τ_max ∓ h_j               (torque limits, 12 joints × 2)
//! ```
//!
//! The knee bound ([`knee_acceleration_bound`]) keeps each knee's bend `b = s q` (`s` the side it
//! bends on) from coming within `b_min` of straight within the horizon `T`:
//! `b̈ >= 2 (b_min − b − ḃ T) / T²`. The swing task is Cartesian; when its target lies beyond the
//! leg's reach it would otherwise straighten the knee through its singularity and invert it.
//!
//! # The base rows eliminated
//!
//! `M_bb` (the whole robot's composite inertia seen from the base, 6 × 6) is symmetric positive
//! definite, so the base rows give the base accelerations outright:
//!
//! ```text
//! q̈_b = −X q̈_j + Y f + y₀,   X = M_bb⁻¹ M_bj,  Y = M_bb⁻¹ J_c,bᵀ,  y₀ = −M_bb⁻¹ h_b
//! ```
//!
//! (one 6 × 6 Cholesky factor), and the problem is one over `z = [q̈_j (12), f (3k)]`,
//! `q̈ = P z + p₀`: every row `A q̈` above becomes `[A_j − A_b X, A_b Y] z + A_b y₀`, and only
//! the `3k` stance rows `E z = r` remain equalities.
//!
//! # The stance rows eliminated
//!
//! Gauss–Jordan elimination with complete pivoting solves the stance rows for `3k` of the
//! variables (normally the stance legs' joint accelerations): `z = Z w + ẑ₀` over the other 12,
//! `w`. The QP the solver sees has those 12 variables and inequality rows
//! only: `H_w = Zᵀ H Z`, `g_w = Zᵀ (H ẑ₀ + g)`, `A_w = A_in Z`, `b_w = b_in − A_in ẑ₀`. Both
//! eliminations are exact substitutions, so it is the same problem with the same optimum (unit
//! tests solve both forms), without the solver's null-space reduction (a QR of the equality rows
//! and products with its orthonormal basis, most of a warm-started solve). Stance rows that do
//! not eliminate (a pivot below 1e-6 of the largest entry: nearly dependent rows)
//! go to the solver as equalities, whose rank-revealing QR handles them.
//!
//! # Cost
//!
//! `½ Σ_t w_t ‖A_t q̈ − b_t‖² + ½ w_posture ‖q̈_j − q̈_j*‖² + ½ w_force ‖f‖²`, so that
//! `H = Σ w_t A_tᵀ A_t + …` and `g = −Σ w_t A_tᵀ b_t − …`. The tasks ([`Task`], one function each):
//!
//! - CoM ([`com_task`]): `J_com q̈ + J̇_com v = c̈* + Kp_com (c* − c) + Kd_com (ċ* − ċ)`, `c̈*` the
//!   feed-forward (the LIP's `η² (c − z)`);
//! - base orientation ([`base_task`]): `J_ω q̈ + J̇_ω v = Kp_base e_R + Kd_base (ω* − ω)`, with
//!   `e_R` the rotation vector of `R* Rᵀ` ([`orientation_error`]), `R* = R_z(yaw*)` (level base,
//!   commanded yaw) and `ω* = (0, 0, yaw_rate*)`, all in the world frame;
//! - each swing foot ([`swing_task`]): `J_i q̈ + J̇_i v = p̈* + Kp_swing (p* − p) + Kd_swing (ṗ* − ṗ)`;
//! - posture ([`posture_acceleration`]): `q̈_j* = Kp_posture (q_nom − q) − Kd_posture q̇`, a small
//!   pull that fills the tasks' null space and keeps `H` positive definite in `q̈_j`;
//! - force regularization: `f → 0` with a small weight, which picks the least-norm forces among
//!   those that balance the base and keeps `H` positive definite in `f`.
//!
//! A weighted sum trades the tasks against each other: the regularizations bias the tasks a
//! little. E.g. standing, the force term sags the CoM by `w_force α m² g / (w_com + w_force α m²)`
//! with `α = Σ|f|² / (m g)²` of the least-norm balancing forces (`1/k` for an even split on `k`
//! feet); the CoM task's PD then holds it at an offset of that acceleration over `Kp_com`.
//!
//! # Solver and workspace
//!
//! [`Wbc`] keeps a [`quadgait_qp::Solver`] warm-started across calls and the QP's matrices as
//! workspace, filled in place every call and passed through the problem's `update_*`. The
//! stance set fixes the QP's size and the meaning of its rows: when it changes, the problem is
//! rebuilt (new matrices) and the warm start is dropped (a diagonal trot swaps two stance feet
//! for two others at the same size, so a set of the old rows would be a wrong guess).

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SMatrix, SVector, Vector3};
pub use quadgait_qp::QpStatus;
use quadgait_qp::{QpError, QpProblem, Solver, SolverSettings};
use quadgait_robot::NDOF;
use serde::Serialize;

use crate::torque::Jac;

/// Number of joints (actuated DOFs, rows/columns 6..18).
const NJ: usize = 12;
/// Number of unactuated base DOFs (rows/columns 0..6).
const NB: usize = 6;

/// Model data of one physics step, read from the physics engine (DART) at the measured state.
#[derive(Debug, Clone, PartialEq)]
pub struct WbcTerms {
    /// Joint-space mass matrix `M` (18 × 18, kg, kg m, kg m² by block), symmetric positive definite.
    pub mass_matrix: SMatrix<f64, NDOF, NDOF>,
    /// Coriolis + gravity `h` (N, N m), in `M q̈ + h = Sᵀτ + J_cᵀ f`.
    pub coriolis_gravity: SVector<f64, NDOF>,
    /// Linear Jacobians of the foot sphere centres (world frame, m/s per DOF velocity), LEGS order.
    pub feet: [Jac; 4],
    /// `J̇ v` of each foot (m/s²): the foot's acceleration at `q̈ = 0`.
    pub feet_bias: [Vector3<f64>; 4],
    /// Linear Jacobian of the whole-body CoM (world frame).
    pub com: Jac,
    /// `J̇_com v` (m/s²).
    pub com_bias: Vector3<f64>,
    /// Angular Jacobian of the base body (world frame, rad/s per DOF velocity).
    pub base_angular: Jac,
    /// `J̇_ω v` of the base (rad/s²).
    pub base_angular_bias: Vector3<f64>,
}

/// The measured state the tasks' feedback needs (world frame unless said).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WbcState {
    /// CoM position, m.
    pub com: [f64; 3],
    /// CoM velocity, m/s.
    pub com_vel: [f64; 3],
    /// Base orientation, world from base (a rotation matrix).
    pub base_rotation: Matrix3<f64>,
    /// Base angular velocity, rad/s, world frame.
    pub base_angular_velocity: [f64; 3],
    /// Foot sphere centres, m, LEGS order.
    pub feet: [[f64; 3]; 4],
    /// Foot sphere centre velocities, m/s, LEGS order.
    pub feet_vel: [[f64; 3]; 4],
    /// Joint angles, rad, quadgait order.
    pub joint_q: [f64; 12],
    /// Joint rates, rad/s, quadgait order.
    pub joint_dq: [f64; 12],
}

/// What the controller asks of this physics step (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WbcTargets {
    /// Feet that carry the body (contact constraints and forces), LEGS order; the others track
    /// the swing targets.
    pub stance: [bool; 4],
    /// CoM position reference `c*`, m.
    pub com: [f64; 3],
    /// CoM velocity reference `ċ*`, m/s.
    pub com_vel: [f64; 3],
    /// CoM acceleration feed-forward `c̈*`, m/s² (the LIP's `η² (c − z)`).
    pub com_acc: [f64; 3],
    /// Base yaw reference, rad.
    pub yaw: f64,
    /// Base yaw rate reference, rad/s.
    pub yaw_rate: f64,
    /// Base (roll, pitch) reference, rad (0: level); `R* = R_z(yaw) R_y(pitch) R_x(roll)`.
    pub attitude: [f64; 2],
    /// Swing feet position references `p*`, m (stance entries ignored).
    pub feet: [[f64; 3]; 4],
    /// Swing feet velocity references `ṗ*`, m/s (stance entries ignored).
    pub feet_vel: [[f64; 3]; 4],
    /// Swing feet acceleration feed-forward `p̈*`, m/s² (stance entries ignored).
    pub feet_acc: [[f64; 3]; 4],
    /// Nominal joint posture `q_nom` the posture task pulls toward, rad.
    pub posture: [f64; 12],
}

/// The WBC's settings, validated by [`WbcOptions::validate`] (and by [`Wbc::new`]).
///
/// Gains are per task acceleration (`Kp` in 1/s², `Kd` in 1/s; `Kd = 2√Kp` is critical damping).
/// Weights multiply squared task errors in the cost ([module docs](self)); only their ratios
/// matter. Raising a task's weight makes it win over the others when they conflict; raising a
/// regularization weight biases every task more.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WbcOptions {
    /// CoM position gain, 1/s², `>= 0`. Default 200.
    pub kp_com: f64,
    /// CoM velocity gain, 1/s, `>= 0`. Default 28 (about critical, `2 sqrt(kp_com)`).
    pub kd_com: f64,
    /// Base orientation gain, 1/s², `>= 0`. Default 100.
    pub kp_base: f64,
    /// Base angular velocity gain, 1/s, `>= 0`. Default 20 (critical).
    pub kd_base: f64,
    /// Swing foot position gain, 1/s², `>= 0`. Default 400.
    pub kp_swing: f64,
    /// Swing foot velocity gain, 1/s, `>= 0`. Default 40 (critical).
    pub kd_swing: f64,
    /// Posture gain toward [`WbcTargets::posture`], 1/s², `>= 0`. Default 25.
    pub kp_posture: f64,
    /// Posture (joint rate) damping, 1/s, `>= 0`. Default 10 (critical).
    pub kd_posture: f64,
    /// Weight of the CoM task, per (m/s²)², `>= 0`. Default 1.
    pub w_com: f64,
    /// Weight of the base orientation task, per (rad/s²)², `>= 0`. Default 1.
    pub w_base: f64,
    /// Weight of each swing foot task, per (m/s²)², `>= 0`. Default 1.
    pub w_swing: f64,
    /// Weight of the posture task, per (rad/s²)², `> 0` (keeps `H` positive definite in the joint
    /// accelerations). Default 1e-4: small, so it mostly fills the tasks' null space.
    pub w_posture: f64,
    /// Weight of the force regularization, per N², `> 0` (keeps `H` positive definite in the
    /// forces). Default 1e-6: the CoM sag it costs is about `w_force α m² g / w_com` (module docs).
    pub w_force: f64,
    /// Friction coefficient μ of the pyramid `|f_x|, |f_y| <= μ/√2 f_z`, `> 0`. Default 0.6
    /// (below the simulation's Coulomb coefficient, a margin against slipping).
    pub friction: f64,
    /// Minimum normal force of a stance foot `f_min`, N, `>= 0`. Default 5: a stance foot keeps
    /// pressing, so the contact the QP assumes stays closed.
    pub min_normal_force: f64,
    /// Joint torque limits `τ_max`, N m, each `> 0`, quadgait order. Default 80 (ANYmal B's
    /// URDF effort, the peak limit; see `quadgait_robot::Robot::effort_limits`).
    pub torque_limits: [f64; 12],
    /// Keep each knee bent ([`knee_acceleration_bound`]): one inequality row per bounded knee.
    /// Default true.
    pub knee_limit: bool,
    /// Smallest knee bend `b_min` the bound keeps, rad, in `[0, π/2)`: the knee's angle from
    /// straight, on the side given by [`WbcOptions::knee_signs`]. Default 0.1.
    pub min_knee_bend: f64,
    /// Look-ahead `T` of the knee bound, s, `> 0`: the knee's acceleration must keep
    /// `b + ḃ T + ½ b̈ T²` at or above `b_min`. Default 0.1.
    pub knee_horizon: f64,
    /// Per leg (LEGS order), the sign of its knee angle (`KFE`, joint `3 leg + 2`) when bent:
    /// `b = sign q`; 0 leaves the knee unbounded. Default ANYmal B's `[−1, 1, −1, 1]` (front knees
    /// bend backward, hind knees forward); the controller sets it from the robot's start stance.
    pub knee_signs: [f64; 4],
}

impl Default for WbcOptions {
    fn default() -> Self {
        WbcOptions {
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
            torque_limits: [80.0; 12],
            knee_limit: true,
            min_knee_bend: 0.1,
            knee_horizon: 0.1,
            knee_signs: [-1.0, 1.0, -1.0, 1.0],
        }
    }
}

impl WbcOptions {
    /// Checks every value's domain; the first failure names its field.
    pub fn validate(&self) -> Result<(), WbcError> {
        let bad = |name, value, reason| Err(WbcError::Invalid { name, value, reason });
        let nonneg = [
            ("kp_com", self.kp_com),
            ("kd_com", self.kd_com),
            ("kp_base", self.kp_base),
            ("kd_base", self.kd_base),
            ("kp_swing", self.kp_swing),
            ("kd_swing", self.kd_swing),
            ("kp_posture", self.kp_posture),
            ("kd_posture", self.kd_posture),
            ("w_com", self.w_com),
            ("w_base", self.w_base),
            ("w_swing", self.w_swing),
            ("min_normal_force", self.min_normal_force),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and >= 0");
            }
        }
        let positive = [("w_posture", self.w_posture), ("w_force", self.w_force), ("friction", self.friction)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "must be finite and > 0");
            }
        }
        for &v in &self.torque_limits {
            if !(v.is_finite() && v > 0.0) {
                return bad("torque_limits", v, "each limit must be finite and > 0");
            }
        }
        if !(self.min_knee_bend.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&self.min_knee_bend)) {
            return bad("min_knee_bend", self.min_knee_bend, "must be in [0, pi/2) rad");
        }
        if !(self.knee_horizon.is_finite() && self.knee_horizon > 0.0) {
            return bad("knee_horizon", self.knee_horizon, "must be finite and > 0");
        }
        for &v in &self.knee_signs {
            if ![-1.0, 0.0, 1.0].contains(&v) {
                return bad("knee_signs", v, "each sign must be -1, 0 or 1");
            }
        }
        Ok(())
    }
}

/// What the WBC refuses or fails at.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WbcError {
    /// An option out of its domain.
    #[error("wbc option `{name}` = {value}: {reason}")]
    Invalid {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The domain it misses.
        reason: &'static str,
    },
    /// The QP ended without a solution (infeasible constraints, e.g. torque limits that cannot
    /// hold the base up with the given forces; non-finite inputs show as `InvalidData`).
    #[error("wbc QP not solved: {status:?} (stance {stance:?}, warm started: {warm_started})")]
    NotSolved {
        /// The solver's status.
        status: QpStatus,
        /// The stance set of the call.
        stance: [bool; 4],
        /// Whether the solve started from the previous call's active set.
        warm_started: bool,
    },
    /// The QP solver refused its settings or the problem's shape.
    #[error("wbc QP setup: {source}")]
    Qp {
        /// The solver's error.
        #[from]
        source: QpError,
    },
}

/// One acceleration task `J q̈ = b` (3 rows): `b` is the desired acceleration minus the bias
/// `J̇ v`, so `J q̈ + J̇ v` equals the desired acceleration when the task holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    /// The task Jacobian (world frame).
    pub jacobian: Jac,
    /// Right-hand side `a_des − J̇ v` (m/s² or rad/s²).
    pub target: Vector3<f64>,
    /// The desired acceleration `a_des` (before the bias is subtracted).
    pub desired: Vector3<f64>,
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::from(*a)
}

/// The CoM task: `a_des = c̈* + Kp_com (c* − c) + Kd_com (ċ* − ċ)`, `J_com q̈ = a_des − J̇_com v`.
pub fn com_task(opt: &WbcOptions, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets) -> Task {
    let desired = v3(&targets.com_acc)
        + opt.kp_com * (v3(&targets.com) - v3(&state.com))
        + opt.kd_com * (v3(&targets.com_vel) - v3(&state.com_vel));
    Task { jacobian: terms.com, target: desired - terms.com_bias, desired }
}

/// Rotation vector (rad, world frame) of `R* Rᵀ` with `R* = R_z(yaw) R_y(pitch) R_x(roll)`
/// (`attitude` = (roll, pitch)): the rotation that takes the measured orientation `base_rotation`
/// (world from base) to the reference, so that turning about it at a positive rate reduces the
/// error (`Ṙ = [ω]× R`). Its norm is the geodesic angle (in `[0, π]`); the yaw wraps with the
/// rotation matrices.
pub fn orientation_error(base_rotation: &Matrix3<f64>, yaw: f64, attitude: [f64; 2]) -> Vector3<f64> {
    let r_ref = Rotation3::from_euler_angles(attitude[0], attitude[1], yaw);
    // `base_rotation` is orthonormal to rounding (DART's): its transpose is its inverse.
    crate::rotation_log(&(r_ref.matrix() * base_rotation.transpose()))
}

/// The base orientation task: `a_des = Kp_base e_R + Kd_base (ω* − ω)` with `e_R` the
/// [`orientation_error`] and `ω* = (0, 0, yaw_rate*)`; `J_ω q̈ = a_des − J̇_ω v`.
pub fn base_task(opt: &WbcOptions, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets) -> Task {
    let e = orientation_error(&state.base_rotation, targets.yaw, targets.attitude);
    let w_ref = Vector3::new(0.0, 0.0, targets.yaw_rate);
    let desired = opt.kp_base * e + opt.kd_base * (w_ref - v3(&state.base_angular_velocity));
    Task { jacobian: terms.base_angular, target: desired - terms.base_angular_bias, desired }
}

/// The swing task of foot `leg` (0..4, LEGS order): `a_des = p̈* + Kp_swing (p* − p) +
/// Kd_swing (ṗ* − ṗ)`, `J_leg q̈ = a_des − J̇_leg v`.
pub fn swing_task(opt: &WbcOptions, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets, leg: usize) -> Task {
    let desired = v3(&targets.feet_acc[leg])
        + opt.kp_swing * (v3(&targets.feet[leg]) - v3(&state.feet[leg]))
        + opt.kd_swing * (v3(&targets.feet_vel[leg]) - v3(&state.feet_vel[leg]));
    Task { jacobian: terms.feet[leg], target: desired - terms.feet_bias[leg], desired }
}

/// The posture task's joint accelerations `q̈_j* = Kp_posture (q_nom − q) − Kd_posture q̇`, rad/s².
pub fn posture_acceleration(opt: &WbcOptions, state: &WbcState, targets: &WbcTargets) -> [f64; 12] {
    std::array::from_fn(|i| {
        opt.kp_posture * (targets.posture[i] - state.joint_q[i]) - opt.kd_posture * state.joint_dq[i]
    })
}

/// The knee bound's smallest admissible bend acceleration `b̈_min = 2 (b_min − b − ḃ T) / T²`,
/// rad/s², of a knee at angle `q` and rate `dq` (rad, rad/s) bending on the side `sign`
/// (`b = sign q`): the acceleration that brings `b + ḃ T + ½ b̈ T²` to `b_min`. The QP keeps
/// `sign q̈ >= b̈_min`, so a knee that would straighten within the horizon is braked and one
/// already past `b_min` is bent back. A Cartesian swing task whose target lies beyond the leg's
/// reach (the body lagging its plan) otherwise drives the knee through its singularity, where
/// the foot's Jacobian loses rank and the joint accelerations grow without bound, and out on
/// the other side: the leg then lands with its knee inverted.
pub fn knee_acceleration_bound(opt: &WbcOptions, sign: f64, q: f64, dq: f64) -> f64 {
    let t = opt.knee_horizon;
    2.0 * (opt.min_knee_bend - sign * q - sign * dq * t) / (t * t)
}

/// The legs whose knee the QP bounds (LEGS order): all with a nonzero sign, when the bound is on.
fn bounded_knees(opt: &WbcOptions) -> Vec<usize> {
    (0..4).filter(|&l| opt.knee_limit && opt.knee_signs[l] != 0.0).collect()
}

/// One call's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WbcOutput {
    /// Joint torques `τ = M_j q̈ + h_j − J_c,jᵀ f`, N m, quadgait order, clamped to `±τ_max` (the
    /// clamp only removes the solver's rounding: the QP's rows already bound them).
    pub tau: [f64; 12],
    /// Generalized accelerations `q̈` (DOF layout of [`crate::torque`]).
    pub qdd: SVector<f64, NDOF>,
    /// Contact forces, N, world frame, LEGS order (zero for swing feet).
    pub forces: [[f64; 3]; 4],
    /// The QP's status (`Solved` or `SolvedByFallback`).
    pub status: QpStatus,
    /// The solve started from the previous call's active set.
    pub warm_started: bool,
    /// Active-set iterations of the solve.
    pub iterations: usize,
}

/// The base rows solved for the base accelerations ([module docs](self)):
/// `q̈_b = −X q̈_j + Σ_i Y_i f_i + y₀` with `X = M_bb⁻¹ M_bj`, `Y_i = M_bb⁻¹ J_i,bᵀ` (stance foot
/// `i`, in the order of [`Workspace::legs`]) and `y₀ = −M_bb⁻¹ h_b`.
#[derive(Debug, Clone, Default)]
struct Elimination {
    x: SMatrix<f64, NB, NJ>,
    y: [SMatrix<f64, NB, 3>; 4],
    y0: SVector<f64, NB>,
}

impl Elimination {
    /// From `M` and `h` (`None` when `M_bb` is not numerically positive definite, e.g. NaN data).
    fn new(terms: &WbcTerms, legs: &[usize]) -> Option<Elimination> {
        let m = &terms.mass_matrix;
        let chol = m.fixed_view::<NB, NB>(0, 0).into_owned().cholesky()?;
        let mut e = Elimination {
            x: chol.solve(&m.fixed_view::<NB, NJ>(0, NB).into_owned()),
            y0: -chol.solve(&terms.coriolis_gravity.fixed_rows::<NB>(0).into_owned()),
            ..Elimination::default()
        };
        for (i, &leg) in legs.iter().enumerate() {
            e.y[i] = chol.solve(&terms.feet[leg].fixed_columns::<NB>(0).transpose());
        }
        Some(e)
    }

    /// `A P` of a block `A = [A_b, A_j]` of rows over `q̈` (`q̈ = P z + p₀`, `z = [q̈_j, f]`):
    /// `[A_j − A_b X, A_b Y_0, …]`, written into `out` from row `row`.
    fn rows<const R: usize>(
        &self,
        a_b: &SMatrix<f64, R, NB>,
        a_j: &SMatrix<f64, R, NJ>,
        k: usize,
        out: &mut DMatrix<f64>,
        row: usize,
    ) {
        out.fixed_view_mut::<R, NJ>(row, 0).copy_from(&(a_j - a_b * self.x));
        for i in 0..k {
            out.fixed_view_mut::<R, 3>(row, NJ + 3 * i).copy_from(&(a_b * self.y[i]));
        }
    }

    /// `q̈ = P z + p₀` of a solution `z = [q̈_j, f]`.
    fn qdd(&self, z: &DVector<f64>, k: usize) -> SVector<f64, NDOF> {
        let qj = SVector::<f64, NJ>::from_fn(|r, _| z[r]);
        let mut qb = self.y0 - self.x * qj;
        for i in 0..k {
            qb += self.y[i] * Vector3::new(z[NJ + 3 * i], z[NJ + 3 * i + 1], z[NJ + 3 * i + 2]);
        }
        SVector::<f64, NDOF>::from_fn(|r, _| if r < NB { qb[r] } else { qj[r - NB] })
    }
}

/// Smallest pivot of [`StanceElimination::factor`], relative to the largest `|E_ij|`: a smaller
/// one means the stance rows are (nearly) dependent, and the QP solver gets them as equalities
/// instead (its rank-revealing QR handles that case).
const PIVOT_TOLERANCE: f64 = 1e-6;

/// The map `z = Z w + ẑ₀` from the solver's variables `w` to `z = [q̈_j, f]`: the stance rows
/// `E z = r` (`3k` rows over `n = 12 + 3k` variables) solved for `3k` of the variables by
/// Gauss–Jordan elimination with complete pivoting ([`StanceElimination::factor`]): with `d` the
/// pivot (dependent) variables and `w` the other 12, `z_d = M w + z₀`, so `Z` holds the identity
/// in the free rows and `M` in the dependent ones. Every `z` on the rows is `Z w + ẑ₀` for
/// exactly one `w`, so the QP over `w` with inequalities only is the same problem. Or `Z = I`,
/// `ẑ₀ = 0` ([`StanceElimination::identity`]): the solver gets `z` and the rows as equalities.
#[derive(Debug, Clone, Default)]
struct StanceElimination {
    /// `[E | r]`, row-major, overwritten by the elimination.
    work: Vec<f64>,
    /// Dependent variable of each eliminated row.
    dep: Vec<usize>,
    /// Whether each variable is dependent.
    is_dep: Vec<bool>,
    /// The free variables (the solver's), increasing.
    free: Vec<usize>,
    /// `M`, column-major, `dep.len() x free.len()`.
    m: Vec<f64>,
    /// `z₀` of the dependent variables.
    z0: Vec<f64>,
}

impl StanceElimination {
    /// `Z = I`, `ẑ₀ = 0` over `n` variables.
    fn identity(&mut self, n: usize) {
        self.dep.clear();
        self.free.clear();
        self.free.extend(0..n);
        self.m.clear();
        self.z0.clear();
    }

    /// Solves `a_eq z = b_eq` for the pivot variables; false (and `Z` left unusable) when a pivot
    /// falls below [`PIVOT_TOLERANCE`] or the data is not finite.
    fn factor(&mut self, a_eq: &DMatrix<f64>, b_eq: &DVector<f64>) -> bool {
        let (me, n) = a_eq.shape();
        let w = n + 1;
        self.work.resize(me * w, 0.0);
        let (mut largest, mut finite) = (0f64, true);
        for r in 0..me {
            let row = &mut self.work[r * w..(r + 1) * w];
            for (c, v) in row[..n].iter_mut().enumerate() {
                *v = a_eq[(r, c)];
                largest = largest.max(v.abs());
                finite &= v.is_finite();
            }
            row[n] = b_eq[r];
            finite &= row[n].is_finite();
        }
        if !finite || largest == 0.0 {
            return false;
        }
        self.is_dep.clear();
        self.is_dep.resize(n, false);
        self.dep.clear();
        for p in 0..me {
            // The largest remaining entry (rows p.., columns not yet pivots).
            let (mut best, mut at) = (0f64, (p, 0));
            for (r, row) in self.work.chunks_exact(w).enumerate().skip(p) {
                for (c, (v, &d)) in row[..n].iter().zip(&self.is_dep).enumerate() {
                    if !d && v.abs() > best {
                        (best, at) = (v.abs(), (r, c));
                    }
                }
            }
            if best <= PIVOT_TOLERANCE * largest {
                return false;
            }
            let (r, c) = at;
            if r != p {
                let (low, high) = self.work.split_at_mut(r * w);
                low[p * w..(p + 1) * w].swap_with_slice(&mut high[..w]);
            }
            let (before, rest) = self.work.split_at_mut(p * w);
            let (prow, after) = rest.split_at_mut(w);
            let inv = 1.0 / prow[c];
            prow.iter_mut().for_each(|v| *v *= inv);
            for row in before.chunks_exact_mut(w).chain(after.chunks_exact_mut(w)) {
                let f = row[c];
                if f != 0.0 {
                    row.iter_mut().zip(prow.iter()).for_each(|(a, b)| *a -= f * b);
                }
            }
            self.is_dep[c] = true;
            self.dep.push(c);
        }
        self.free.clear();
        self.free.extend((0..n).filter(|&c| !self.is_dep[c]));
        self.m.clear();
        for &c in &self.free {
            self.m.extend(self.work.chunks_exact(w).map(|row| -row[c]));
        }
        self.z0.clear();
        self.z0.extend(self.work.chunks_exact(w).map(|row| row[n]));
        true
    }

    /// `B Z` for a column-major `B` (`rows` rows, `z`'s columns), its first `used` rows, into the
    /// column-major `out` (`out_rows` rows, `w`'s columns): `B[:, free f] + Σ_r M[r, f] B[:, dep r]`.
    /// `zero_above(d)`: rows of column `d` above it are zero in `B` (structure), and skipped.
    fn times_z(
        &self,
        b: &[f64],
        rows: usize,
        used: usize,
        out: &mut [f64],
        out_rows: usize,
        zero_above: impl Fn(usize) -> usize,
    ) {
        let me = self.dep.len();
        for (f, &c) in self.free.iter().enumerate() {
            let o = &mut out[f * out_rows..f * out_rows + used];
            o.copy_from_slice(&b[c * rows..c * rows + used]);
            for (&k, &d) in self.m[f * me..(f + 1) * me].iter().zip(&self.dep) {
                let from = zero_above(d).min(used);
                if k != 0.0 {
                    o[from..].iter_mut().zip(&b[d * rows + from..d * rows + used]).for_each(|(o, v)| *o += k * v);
                }
            }
        }
    }

    /// `B ẑ₀` (`rows` values) for a column-major `B` over `z`, subtracted from `out`
    /// (`zero_above` as in [`StanceElimination::times_z`]).
    fn sub_times_z0(&self, b: &[f64], rows: usize, out: &mut [f64], zero_above: impl Fn(usize) -> usize) {
        for (&z, &d) in self.z0.iter().zip(&self.dep) {
            let from = zero_above(d).min(rows);
            out[from..].iter_mut().zip(&b[d * rows + from..(d + 1) * rows]).for_each(|(o, v)| *o -= z * v);
        }
    }

    /// `(Zᵀ v)[f] = v[free f] + Σ_r M[r, f] v[dep r]`.
    fn tr_z(&self, v: &[f64], f: usize) -> f64 {
        let me = self.dep.len();
        v[self.free[f]] + self.m[f * me..(f + 1) * me].iter().zip(&self.dep).map(|(k, &d)| k * v[d]).sum::<f64>()
    }

    /// `z = Z w + ẑ₀` of the solver's solution `w`.
    fn expand(&self, w: &DVector<f64>, n: usize) -> DVector<f64> {
        let me = self.dep.len();
        let mut z = DVector::zeros(n);
        for (f, &c) in self.free.iter().enumerate() {
            z[c] = w[f];
        }
        for (r, &d) in self.dep.iter().enumerate() {
            z[d] = self.z0[r] + (0..self.free.len()).map(|f| self.m[f * me + r] * w[f]).sum::<f64>();
        }
        z
    }
}

/// The QP handed to the solver over its variables `w` (`z = Z w + ẑ₀`), and the problem it was
/// handed in (built on the first step of a stance set, overwritten in place after).
#[derive(Debug, Clone)]
struct SolverData {
    h: DMatrix<f64>,
    g: DVector<f64>,
    a_eq: DMatrix<f64>,
    b_eq: DVector<f64>,
    a_in: DMatrix<f64>,
    b_in: DVector<f64>,
    /// The task rows times `Z`, column-major.
    rows: DMatrix<f64>,
    problem: Option<QpProblem>,
}

impl SolverData {
    fn new(nw: usize, m_eq: usize, m_in: usize, task_rows: usize) -> SolverData {
        SolverData {
            h: DMatrix::zeros(nw, nw),
            g: DVector::zeros(nw),
            a_eq: DMatrix::zeros(m_eq, nw),
            b_eq: DVector::zeros(m_eq),
            a_in: DMatrix::zeros(m_in, nw),
            b_in: DVector::zeros(m_in),
            rows: DMatrix::zeros(task_rows, nw),
            problem: None,
        }
    }

    /// The problem with this data: overwritten in place, or built (and validated) the first time.
    fn problem(&mut self) -> Result<&QpProblem, QpError> {
        match &mut self.problem {
            Some(p) => {
                p.update_h(&self.h)?;
                p.update_g(&self.g)?;
                p.update_a_eq(&self.a_eq)?;
                p.update_b_eq(&self.b_eq)?;
                p.update_a_in(&self.a_in)?;
                p.update_b_in(&self.b_in)?;
            }
            None => {
                // `new` validates (non-finite data is refused here on a first build); the
                // in-place updates above do not, and the solve reports it as `InvalidData`.
                let p = QpProblem::new(
                    self.h.clone(),
                    self.g.clone(),
                    self.a_eq.clone(),
                    self.b_eq.clone(),
                    self.a_in.clone(),
                    self.b_in.clone(),
                )?;
                self.problem = Some(p);
            }
        }
        Ok(self.problem.as_ref().expect("problem built above"))
    }
}

/// The QP's rows for one stance set (see the module docs for the row layout) over
/// `z = [q̈_j (12), f (3 per stance foot)]`, and the solver's QP made from them.
#[derive(Debug, Clone)]
struct Workspace {
    stance: [bool; 4],
    /// The stance legs, in LEGS order; force of `legs[i]` at columns `12 + 3i ..`.
    legs: Vec<usize>,
    /// The legs whose knee bound is a row (rows `5k ..` of the inequalities), LEGS order.
    knees: Vec<usize>,
    /// The tasks' rows `A P` (3 a task, column-major), their weights and right-hand sides
    /// `b − A p₀`; `task_count` rows are used.
    tasks: DMatrix<f64>,
    task_weight: Vec<f64>,
    task_rhs: Vec<f64>,
    task_count: usize,
    /// The regularizations `½ Σ_i d_i (z_i − t_i)²`: posture on the joints, force on `f`.
    diag_weight: Vec<f64>,
    diag_target: Vec<f64>,
    a_eq: DMatrix<f64>,
    b_eq: DVector<f64>,
    a_in: DMatrix<f64>,
    b_in: DVector<f64>,
    /// The base rows solved for `q̈_b` at this step's data.
    elim: Elimination,
    /// `z = Z w + ẑ₀` of this step.
    stance_rows: StanceElimination,
    /// The solver's QP over the 12 free variables (stance rows eliminated).
    reduced_qp: SolverData,
    /// The solver's QP over `z` with the stance rows as equalities, when they do not eliminate.
    full_qp: SolverData,
    /// This step's QP is `reduced_qp`.
    reduced: bool,
}

impl Workspace {
    fn new(stance: [bool; 4], knees: Vec<usize>) -> Workspace {
        let legs: Vec<usize> = (0..4).filter(|&l| stance[l]).collect();
        let k = legs.len();
        let n = NJ + 3 * k;
        let (m_eq, m_in) = (3 * k, 5 * k + knees.len() + 2 * NJ);
        let task_rows = 3 * (2 + 4 - k);
        Workspace {
            stance,
            legs,
            knees,
            tasks: DMatrix::zeros(task_rows, n),
            task_weight: vec![0.0; task_rows],
            task_rhs: vec![0.0; task_rows],
            task_count: 0,
            diag_weight: vec![0.0; n],
            diag_target: vec![0.0; n],
            a_eq: DMatrix::zeros(m_eq, n),
            b_eq: DVector::zeros(m_eq),
            a_in: DMatrix::zeros(m_in, n),
            b_in: DVector::zeros(m_in),
            elim: Elimination::default(),
            stance_rows: StanceElimination::default(),
            reduced_qp: SolverData::new(n - m_eq, 0, m_in, task_rows),
            full_qp: SolverData::new(n, m_eq, m_in, task_rows),
            reduced: false,
        }
    }

    /// Adds `½ w ‖J q̈ − b‖² = ½ w ‖J P z − (b − J p₀)‖²` to the cost (its 3 rows).
    fn add_task(&mut self, task: &Task, w: f64) {
        let a_b = task.jacobian.fixed_columns::<NB>(0).into_owned();
        let a_j = task.jacobian.fixed_columns::<NJ>(NB).into_owned();
        let row = self.task_count;
        self.elim.rows(&a_b, &a_j, self.legs.len(), &mut self.tasks, row);
        let rhs = task.target - a_b * self.elim.y0;
        for a in 0..3 {
            self.task_weight[row + a] = w;
            self.task_rhs[row + a] = rhs[a];
        }
        self.task_count += 3;
    }

    /// Fills the rows over `z` in place; false when `M_bb` does not factor.
    fn fill(&mut self, opt: &WbcOptions, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets) -> bool {
        let Some(elim) = Elimination::new(terms, &self.legs) else { return false };
        self.elim = elim;
        let m = &terms.mass_matrix;
        let hv = &terms.coriolis_gravity;
        let k = self.legs.len();

        // Cost.
        self.task_count = 0;
        self.add_task(&com_task(opt, terms, state, targets), opt.w_com);
        self.add_task(&base_task(opt, terms, state, targets), opt.w_base);
        for leg in 0..4 {
            if !self.stance[leg] {
                self.add_task(&swing_task(opt, terms, state, targets, leg), opt.w_swing);
            }
        }
        let qdd_post = posture_acceleration(opt, state, targets);
        for (i, a) in qdd_post.iter().enumerate() {
            self.diag_weight[i] = opt.w_posture;
            self.diag_target[i] = *a;
        }
        for c in NJ..NJ + 3 * k {
            self.diag_weight[c] = opt.w_force;
            self.diag_target[c] = 0.0;
        }

        // Equalities: 3 no-acceleration rows per stance foot, J_i P z = −J̇_i v − J_i p₀.
        for (i, &leg) in self.legs.iter().enumerate() {
            let j = &terms.feet[leg];
            let j_b = j.fixed_columns::<NB>(0).into_owned();
            self.elim.rows(&j_b, &j.fixed_columns::<NJ>(NB).into_owned(), k, &mut self.a_eq, 3 * i);
            let rhs = -terms.feet_bias[leg] - j_b * self.elim.y0;
            self.b_eq.fixed_rows_mut::<3>(3 * i).copy_from(&rhs);
        }

        // Inequalities: 5 friction / normal-force rows per stance foot, one knee row per bounded
        // knee (`−sign q̈_knee <= −b̈_min`), then the torque rows
        // ±(T z + t₀) <= τ_max with T z + t₀ = M_j (P z + p₀) + h_j − J_c,jᵀ f (the lower 12
        // rows are the upper ones negated; the solver's rows are mirrored the same way).
        // Every entry of the friction and knee rows is written below (zeros included); the
        // torque rows are overwritten in full.
        let t0 = 5 * k + self.knees.len();
        for col in self.a_in.as_mut_slice().chunks_exact_mut(self.b_in.len()) {
            col[..t0].fill(0.0);
        }
        for (i, &leg) in self.knees.iter().enumerate() {
            let (sign, joint) = (opt.knee_signs[leg], 3 * leg + 2);
            self.a_in[(5 * k + i, joint)] = -sign;
            self.b_in[5 * k + i] = -knee_acceleration_bound(opt, sign, state.joint_q[joint], state.joint_dq[joint]);
        }
        let c = opt.friction / std::f64::consts::SQRT_2;
        for i in 0..k {
            let (row, col) = (5 * i, NJ + 3 * i);
            for (face, (axis, sign)) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)].into_iter().enumerate() {
                self.a_in[(row + face, col + axis)] = sign;
                self.a_in[(row + face, col + 2)] = -c;
            }
            self.a_in[(row + 4, col + 2)] = -1.0;
            self.b_in[row + 4] = -opt.min_normal_force;
        }
        let m_jb = m.fixed_view::<NJ, NB>(NB, 0).into_owned();
        self.elim.rows(&m_jb, &m.fixed_view::<NJ, NJ>(NB, NB).into_owned(), k, &mut self.a_in, t0);
        for (i, &leg) in self.legs.iter().enumerate() {
            let mut block = self.a_in.fixed_view_mut::<NJ, 3>(t0, NJ + 3 * i);
            block -= terms.feet[leg].fixed_columns::<NJ>(NB).transpose();
        }
        let offset = m_jb * self.elim.y0 + hv.fixed_rows::<NJ>(NB);
        let m_in = self.b_in.len();
        for col in self.a_in.as_mut_slice().chunks_exact_mut(m_in) {
            let (up, lo) = col[t0..].split_at_mut(NJ);
            lo.iter_mut().zip(up.iter()).for_each(|(l, u)| *l = -*u);
        }
        for jt in 0..NJ {
            self.b_in[t0 + jt] = opt.torque_limits[jt] - offset[jt];
            self.b_in[t0 + NJ + jt] = opt.torque_limits[jt] + offset[jt];
        }
        true
    }

    /// The solver's QP of this step: over the 12 free variables when the stance rows eliminate
    /// (the usual case), else over `z` with them as equalities. With `z = Z w + ẑ₀`:
    /// `H = Σ_rows w (A Z)ᵀ (A Z) + Zᵀ D Z`, `g = −Σ_rows w (A Z)ᵀ (b − A ẑ₀) + Zᵀ D (ẑ₀ − t)`,
    /// `A_w = A_in Z`, `b_w = b_in − A_in ẑ₀`.
    fn sync(&mut self) -> Result<&QpProblem, QpError> {
        let n = self.diag_weight.len();
        self.reduced = self.stance_rows.factor(&self.a_eq, &self.b_eq);
        if !self.reduced {
            self.stance_rows.identity(n);
        }
        let e = &self.stance_rows;
        let qp = if self.reduced { &mut self.reduced_qp } else { &mut self.full_qp };
        if !self.reduced {
            qp.a_eq.copy_from(&self.a_eq);
            qp.b_eq.copy_from(&self.b_eq);
        }
        let nw = e.free.len();
        let (nt, tr) = (self.task_count, self.tasks.nrows());
        // The tasks' rows: A Z and the right-hand sides b − A ẑ₀.
        e.times_z(self.tasks.as_slice(), tr, nt, qp.rows.as_mut_slice(), tr, |_| 0);
        let mut rhs = [0.0; 18];
        let rhs = &mut rhs[..nt];
        rhs.copy_from_slice(&self.task_rhs[..nt]);
        for (&z, &d) in e.z0.iter().zip(&e.dep) {
            rhs.iter_mut().zip(&self.tasks.as_slice()[d * tr..d * tr + nt]).for_each(|(o, v)| *o -= z * v);
        }
        // H's lower triangle and g from the task rows (column-major, `tr` values a column).
        let rows = qp.rows.as_slice();
        let mut weighted = [0.0; 18];
        for c in 0..nw {
            let col = &rows[c * tr..c * tr + nt];
            for ((wt, v), w) in weighted.iter_mut().zip(col).zip(&self.task_weight) {
                *wt = w * v;
            }
            for r in c..nw {
                let other = &rows[r * tr..r * tr + nt];
                qp.h[(r, c)] = weighted[..nt].iter().zip(other).map(|(a, b)| a * b).sum::<f64>();
            }
            qp.g[c] = -weighted[..nt].iter().zip(rhs.iter()).map(|(a, b)| a * b).sum::<f64>();
        }
        // + Zᵀ D Z (D diagonal) and Zᵀ D (ẑ₀ − t).
        let me = e.dep.len();
        let mut dz = [0.0; 30];
        let dz = &mut dz[..n];
        for ((v, w), t) in dz.iter_mut().zip(&self.diag_weight).zip(&self.diag_target) {
            *v = -w * t;
        }
        for (&z, &d) in e.z0.iter().zip(&e.dep) {
            dz[d] += self.diag_weight[d] * z;
        }
        for c in 0..nw {
            qp.h[(c, c)] += self.diag_weight[e.free[c]];
            let mc = &e.m[c * me..(c + 1) * me];
            for r in c..nw {
                let mr = &e.m[r * me..(r + 1) * me];
                let v: f64 = mc.iter().zip(mr).zip(&e.dep).map(|((a, b), &d)| a * self.diag_weight[d] * b).sum();
                qp.h[(r, c)] += v;
            }
            qp.g[c] += e.tr_z(dz, c);
        }
        qp.h.fill_upper_triangle_with_lower_triangle();
        // The rows: friction, knees and the upper torque rows through Z, the lower ones mirrored.
        let m_in = self.b_in.len();
        let f0 = 5 * self.legs.len();
        let t0 = f0 + self.knees.len();
        // The friction rows hold forces only, the knee rows joints only.
        let zero_above = |d: usize| if d < NJ { f0 } else { 0 };
        e.times_z(self.a_in.as_slice(), m_in, t0 + NJ, qp.a_in.as_mut_slice(), m_in, zero_above);
        for col in qp.a_in.as_mut_slice().chunks_exact_mut(m_in) {
            let (up, lo) = col[t0..].split_at_mut(NJ);
            lo.iter_mut().zip(up.iter()).for_each(|(l, u)| *l = -*u);
        }
        qp.b_in.copy_from(&self.b_in);
        e.sub_times_z0(self.a_in.as_slice(), m_in, qp.b_in.as_mut_slice(), zero_above);
        qp.problem()
    }

    /// `z = [q̈_j, f]` of the solver's solution.
    fn z(&self, x: &DVector<f64>) -> DVector<f64> {
        self.stance_rows.expand(x, self.diag_weight.len())
    }
}

/// The weighted whole-body controller: options (`&`), and as workspace the QP solver (warm
/// started across calls) and the QP's matrices for the current stance set ([module docs](self)).
#[derive(Debug, Clone)]
pub struct Wbc {
    options: WbcOptions,
    solver: Solver,
    workspace: Option<Workspace>,
}

impl Wbc {
    /// A controller with validated `options` and the QP solver's default settings.
    pub fn new(options: WbcOptions) -> Result<Wbc, WbcError> {
        Wbc::with_solver(options, SolverSettings::default())
    }

    /// A controller with validated `options` and QP solver `settings`.
    pub fn with_solver(options: WbcOptions, settings: SolverSettings) -> Result<Wbc, WbcError> {
        options.validate()?;
        Ok(Wbc { options, solver: Solver::new(settings)?, workspace: None })
    }

    /// The options.
    pub fn options(&self) -> &WbcOptions {
        &self.options
    }

    /// The QP solver (its counters are the WBC's instrumentation).
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// Forgets the warm start and the workspace: the next call builds and solves cold.
    pub fn reset(&mut self) {
        self.solver.clear_warm_start();
        self.workspace = None;
    }

    /// Solves one physics step's QP ([module docs](self)) and returns the torques, accelerations
    /// and forces; [`WbcError::NotSolved`] when the QP has no verified solution (the caller keeps
    /// its last torques or falls back to its joint PD).
    ///
    /// A call with the stance set of the previous one overwrites the QP's data in place and
    /// solves from the last active set; a new stance set rebuilds the QP and solves cold.
    pub fn step(&mut self, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets) -> Result<WbcOutput, WbcError> {
        let stance = targets.stance;
        if self.workspace.as_ref().is_none_or(|w| w.stance != stance) {
            self.workspace = Some(Workspace::new(stance, bounded_knees(&self.options)));
            self.solver.clear_warm_start();
        }
        let ws = self.workspace.as_mut().expect("workspace set above");
        if !ws.fill(&self.options, terms, state, targets) {
            let m_bb = terms.mass_matrix.fixed_view::<NB, NB>(0, 0);
            let status =
                if m_bb.iter().all(|v| v.is_finite()) { QpStatus::NumericalError } else { QpStatus::InvalidData };
            return Err(WbcError::NotSolved { status, stance, warm_started: false });
        }
        let result = match ws.sync() {
            Ok(problem) => self.solver.solve(problem),
            Err(QpError::NonFinite { .. }) => {
                // Non-finite data on a first build: no problem exists to solve.
                ws.reduced_qp.problem = None;
                ws.full_qp.problem = None;
                return Err(WbcError::NotSolved { status: QpStatus::InvalidData, stance, warm_started: false });
            }
            Err(e) => return Err(e.into()),
        };
        let warm_started = result.info.warm_started;
        let Some(sol) = result.solution else {
            return Err(WbcError::NotSolved { status: result.status, stance, warm_started });
        };
        let z = &ws.z(&sol.x);
        let qdd = ws.elim.qdd(z, ws.legs.len());
        let mut forces = [[0.0; 3]; 4];
        for (i, &leg) in ws.legs.iter().enumerate() {
            forces[leg] = [z[NJ + 3 * i], z[NJ + 3 * i + 1], z[NJ + 3 * i + 2]];
        }
        let tau = joint_torques(terms, &qdd, &forces, &stance, &self.options.torque_limits);
        Ok(WbcOutput {
            tau,
            qdd,
            forces,
            status: result.status,
            warm_started,
            iterations: result.iterations.active_set,
        })
    }
}

/// `τ = M_j q̈ + h_j − J_c,jᵀ f` (N m) over the `stance` feet, clamped to `±limits`.
fn joint_torques(
    terms: &WbcTerms,
    qdd: &SVector<f64, NDOF>,
    forces: &[[f64; 3]; 4],
    stance: &[bool; 4],
    limits: &[f64; 12],
) -> [f64; 12] {
    let mut gen = terms.mass_matrix * qdd + terms.coriolis_gravity;
    for leg in (0..4).filter(|&l| stance[l]) {
        gen -= terms.feet[leg].transpose() * Vector3::from(forces[leg]);
    }
    std::array::from_fn(|j| gen[NB + j].clamp(-limits[j], limits[j]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadgait_qp::QpStatus;

    /// The QP before the elimination, over `x = [q̈ (18), f (3k)]`, with the 6 base rows and the
    /// stance feet's no-acceleration rows as equalities and the torque rows on `(q̈, f)`: the
    /// reference the eliminated QP must reproduce (same optimum).
    fn full_problem(opt: &WbcOptions, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets) -> QpProblem {
        let legs: Vec<usize> = (0..4).filter(|&l| targets.stance[l]).collect();
        let k = legs.len();
        let n = NDOF + 3 * k;
        let (m, hv) = (&terms.mass_matrix, &terms.coriolis_gravity);
        let mut h = DMatrix::zeros(n, n);
        let mut g = DVector::zeros(n);
        let mut tasks = vec![(com_task(opt, terms, state, targets), opt.w_com)];
        tasks.push((base_task(opt, terms, state, targets), opt.w_base));
        for leg in (0..4).filter(|&l| !targets.stance[l]) {
            tasks.push((swing_task(opt, terms, state, targets, leg), opt.w_swing));
        }
        for (t, w) in &tasks {
            let mut hq = h.fixed_view_mut::<NDOF, NDOF>(0, 0);
            hq += *w * t.jacobian.transpose() * t.jacobian;
            let mut gq = g.fixed_rows_mut::<NDOF>(0);
            gq -= *w * t.jacobian.transpose() * t.target;
        }
        for (i, a) in posture_acceleration(opt, state, targets).iter().enumerate() {
            h[(NB + i, NB + i)] += opt.w_posture;
            g[NB + i] -= opt.w_posture * a;
        }
        for c in NDOF..n {
            h[(c, c)] += opt.w_force;
        }
        let mut a_eq = DMatrix::zeros(NB + 3 * k, n);
        let mut b_eq = DVector::zeros(NB + 3 * k);
        a_eq.view_mut((0, 0), (NB, NDOF)).copy_from(&m.fixed_rows::<NB>(0));
        for r in 0..NB {
            b_eq[r] = -hv[r];
        }
        for (i, &leg) in legs.iter().enumerate() {
            let j = &terms.feet[leg];
            for r in 0..NB {
                for a in 0..3 {
                    a_eq[(r, NDOF + 3 * i + a)] = -j[(a, r)];
                }
            }
            a_eq.view_mut((NB + 3 * i, 0), (3, NDOF)).copy_from(j);
            for a in 0..3 {
                b_eq[NB + 3 * i + a] = -terms.feet_bias[leg][a];
            }
        }
        let knees = bounded_knees(opt);
        let nk = knees.len();
        let mut a_in = DMatrix::zeros(5 * k + 2 * NJ + nk, n);
        let mut b_in = DVector::zeros(5 * k + 2 * NJ + nk);
        for (i, &leg) in knees.iter().enumerate() {
            let (row, joint, sign) = (5 * k + 2 * NJ + i, 3 * leg + 2, opt.knee_signs[leg]);
            a_in[(row, NB + joint)] = -sign;
            b_in[row] = -knee_acceleration_bound(opt, sign, state.joint_q[joint], state.joint_dq[joint]);
        }
        let c = opt.friction / std::f64::consts::SQRT_2;
        for i in 0..k {
            let (row, col) = (5 * i, NDOF + 3 * i);
            for (face, (axis, sign)) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)].into_iter().enumerate() {
                a_in[(row + face, col + axis)] = sign;
                a_in[(row + face, col + 2)] = -c;
            }
            a_in[(row + 4, col + 2)] = -1.0;
            b_in[row + 4] = -opt.min_normal_force;
        }
        for jt in 0..NJ {
            let (up, lo) = (5 * k + jt, 5 * k + NJ + jt);
            for cq in 0..NDOF {
                a_in[(up, cq)] = m[(NB + jt, cq)];
                a_in[(lo, cq)] = -m[(NB + jt, cq)];
            }
            for (i, &leg) in legs.iter().enumerate() {
                for a in 0..3 {
                    a_in[(up, NDOF + 3 * i + a)] = -terms.feet[leg][(a, NB + jt)];
                    a_in[(lo, NDOF + 3 * i + a)] = terms.feet[leg][(a, NB + jt)];
                }
            }
            b_in[up] = opt.torque_limits[jt] - hv[NB + jt];
            b_in[lo] = opt.torque_limits[jt] + hv[NB + jt];
        }
        QpProblem::new(h, g, a_eq, b_eq, a_in, b_in).expect("valid full problem")
    }

    /// A pseudo-random number in [-1, 1) (LCG).
    fn rand(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// A random robot-like instance: a 30 kg base with feet under its corners (base Jacobian
    /// columns `[−[r]×, I]`), random well-conditioned leg blocks, a random symmetric positive
    /// definite mass matrix coupling everything, gravity and random biases.
    fn instance(seed: u64) -> (WbcTerms, WbcState, WbcTargets) {
        let mut s = seed;
        let mut r = || rand(&mut s);
        let mass = 30.0;
        let coupling = SMatrix::<f64, NDOF, NDOF>::from_fn(|_, _| 0.3 * r());
        let mut mass_matrix = coupling * coupling.transpose();
        for i in 0..NDOF {
            mass_matrix[(i, i)] += match i {
                0..3 => 1.0 + 0.5 * r(),
                3..6 => mass,
                _ => 0.05 + 0.02 * r(),
            };
        }
        let feet_at = [[0.35, 0.2, -0.45], [-0.35, 0.2, -0.45], [0.35, -0.2, -0.45], [-0.35, -0.2, -0.45]];
        let feet = std::array::from_fn(|leg| {
            let p: [f64; 3] = feet_at[leg];
            let mut j = Jac::zeros();
            let skew = Matrix3::new(0.0, -p[2], p[1], p[2], 0.0, -p[0], -p[1], p[0], 0.0);
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew));
            j.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
            for a in 0..3 {
                for b in 0..3 {
                    j[(a, NB + 3 * leg + b)] = if a == b { 0.4 } else { 0.0 } + 0.1 * r();
                }
            }
            j
        });
        let com_off = Vector3::new(0.05 * r(), 0.05 * r(), 0.0);
        let weight = Vector3::new(0.0, 0.0, mass * 9.81);
        let mut coriolis_gravity = SVector::<f64, NDOF>::from_fn(|i, _| if i >= NB { 0.5 * r() } else { 0.0 });
        coriolis_gravity.fixed_rows_mut::<3>(0).copy_from(&com_off.cross(&weight));
        coriolis_gravity.fixed_rows_mut::<3>(3).copy_from(&weight);
        let mut com = Jac::zeros();
        com.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
        for a in 0..3 {
            for c in 0..NDOF {
                com[(a, c)] += 0.02 * r();
            }
        }
        let mut base_angular = Jac::zeros();
        base_angular.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        let bias = |r: &mut dyn FnMut() -> f64| Vector3::new(0.05 * r(), 0.05 * r(), 0.05 * r());
        let terms = WbcTerms {
            mass_matrix,
            coriolis_gravity,
            feet,
            feet_bias: std::array::from_fn(|_| bias(&mut r)),
            com,
            com_bias: bias(&mut r),
            base_angular,
            base_angular_bias: bias(&mut r),
        };
        let state = WbcState {
            com: [0.01 * r(), 0.01 * r(), 0.45 + 0.01 * r()],
            com_vel: [0.1 * r(), 0.1 * r(), 0.02 * r()],
            base_rotation: *Rotation3::from_euler_angles(0.02 * r(), 0.02 * r(), 0.1 * r()).matrix(),
            base_angular_velocity: [0.1 * r(), 0.1 * r(), 0.1 * r()],
            feet: std::array::from_fn(|leg| [feet_at[leg][0], feet_at[leg][1], 0.0]),
            feet_vel: std::array::from_fn(|_| [0.1 * r(), 0.1 * r(), 0.1 * r()]),
            // Knees bent on the side of the default knee signs (0.15 to 0.5 rad), the other
            // joints anywhere in ±0.5 rad.
            joint_q: std::array::from_fn(|i| {
                let v = r();
                if i % 3 == 2 {
                    WbcOptions::default().knee_signs[i / 3] * (0.15 + 0.35 * v.abs())
                } else {
                    0.5 * v
                }
            }),
            joint_dq: std::array::from_fn(|_| r()),
        };
        let targets = WbcTargets {
            stance: [true; 4],
            com: [0.0, 0.0, 0.45],
            com_vel: [0.2, 0.0, 0.0],
            com_acc: [0.5 * r(), 0.5 * r(), 0.0],
            yaw: 0.05 * r(),
            yaw_rate: 0.1 * r(),
            attitude: [0.0; 2],
            feet: std::array::from_fn(|leg| [feet_at[leg][0] + 0.02 * r(), feet_at[leg][1], 0.03]),
            feet_vel: std::array::from_fn(|_| [0.3 * r(), 0.0, 0.2 * r()]),
            feet_acc: [[0.0; 3]; 4],
            posture: std::array::from_fn(|_| 0.5 * r()),
        };
        (terms, state, targets)
    }

    /// Solves `(terms, state, targets)` with the WBC and the full form; false when neither solves
    /// (a random instance may be infeasible), else asserts they agree (accelerations, forces,
    /// torques) and returns whether a torque limit binds and whether a knee bound does.
    /// `reduced`: the path the WBC must take.
    fn same_optimum(
        opt: &WbcOptions,
        terms: &WbcTerms,
        state: &WbcState,
        targets: &WbcTargets,
        reduced: bool,
    ) -> Option<(bool, bool)> {
        let stance = targets.stance;
        let full = Solver::default().solve(&full_problem(opt, terms, state, targets));
        let mut wbc = Wbc::new(*opt).expect("options");
        let Ok(out) = wbc.step(terms, state, targets) else {
            assert!(!full.status.is_solved(), "{stance:?}: only the full QP solved");
            return None;
        };
        assert_eq!(wbc.workspace.as_ref().map(|w| w.reduced), Some(reduced), "{stance:?}: the other path ran");
        assert_eq!(full.status, QpStatus::Solved, "{stance:?}");
        let x = full.x().expect("solved");
        let qdd = SVector::<f64, NDOF>::from_fn(|r, _| x[r]);
        let scale = 1.0 + qdd.amax();
        assert!((out.qdd - qdd).amax() < 1e-7 * scale, "{stance:?}: q̈ {}", (out.qdd - qdd).amax());
        let legs: Vec<usize> = (0..4).filter(|&l| stance[l]).collect();
        let mut forces = [[0.0; 3]; 4];
        for (i, &leg) in legs.iter().enumerate() {
            forces[leg] = [x[NDOF + 3 * i], x[NDOF + 3 * i + 1], x[NDOF + 3 * i + 2]];
        }
        for (leg, (got, want)) in out.forces.iter().zip(&forces).enumerate() {
            for (a, b) in got.iter().zip(want) {
                assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{stance:?} foot {leg}: {a} vs {b}");
            }
        }
        let tau = joint_torques(terms, &qdd, &forces, &stance, &opt.torque_limits);
        assert!(out.tau.iter().zip(tau).all(|(a, b)| (a - b).abs() < 1e-6), "{stance:?}: {:?} vs {tau:?}", out.tau);
        let knee = bounded_knees(opt).into_iter().any(|leg| {
            let (sign, joint) = (opt.knee_signs[leg], 3 * leg + 2);
            let bound = knee_acceleration_bound(opt, sign, state.joint_q[joint], state.joint_dq[joint]);
            (sign * qdd[NB + joint] - bound).abs() < 1e-6 * (1.0 + bound.abs())
        });
        Some((tau.iter().zip(&opt.torque_limits).any(|(t, l)| (t.abs() - l).abs() < 1e-6), knee))
    }

    /// The QP the solver gets (base rows solved for `q̈_b`, stance rows for `3k` variables) has
    /// the optimum of the full one: the same accelerations, forces and torques on random
    /// instances, for four, two (a trot's diagonals) and three stance feet, with the torque
    /// limits loose and binding, and knee bounds binding in some.
    #[test]
    fn eliminated_qp_has_the_full_qps_optimum() {
        let stances = [[true; 4], [true, false, false, true], [false, true, true, false], [true, true, true, false]];
        let (mut binding, mut knees, mut solved) = (0, 0, 0);
        for seed in 1..=6u64 {
            for stance in stances {
                for limit in [80.0, 12.0] {
                    let (terms, state, targets) = instance(seed);
                    let targets = WbcTargets { stance, ..targets };
                    let opt = WbcOptions { torque_limits: [limit; 12], ..WbcOptions::default() };
                    if let Some((b, knee)) = same_optimum(&opt, &terms, &state, &targets, true) {
                        solved += 1;
                        binding += usize::from(b);
                        knees += usize::from(knee);
                    }
                }
            }
        }
        assert!(
            solved >= 40 && binding >= 4 && knees >= 4,
            "{solved} of 48 cases solved, {binding} with a binding torque limit, {knees} with a binding knee bound"
        );
    }

    /// Stance rows that do not eliminate (two stance feet with the same rows: rank 3 of 6) go to
    /// the solver as equalities, whose QR drops the repeated rows: still the full form's optimum.
    #[test]
    fn dependent_stance_rows_go_to_the_solver_as_equalities() {
        let (mut terms, state, targets) = instance(3);
        let stance = [true, false, false, true];
        for leg in [0, 3] {
            terms.feet[leg].fixed_columns_mut::<NJ>(NB).fill(0.0);
        }
        terms.feet[3] = terms.feet[0];
        terms.feet_bias[3] = terms.feet_bias[0];
        let targets = WbcTargets { stance, ..targets };
        let solved = same_optimum(&WbcOptions::default(), &terms, &state, &targets, false);
        assert!(solved.is_some(), "the degenerate instance did not solve");
    }
}
