//! Whole-body inverse kinematics by damped least squares, iterated on a
//! [`KinematicBody`]: the Rust model ([`ModelBody`], the controller's) or a
//! DART world ([`Sim`], the reference it is checked against).
//!
//! Tasks (18 rows, world frame): CoM position (3), base orientation (3),
//! four foot sphere centres (12). One iteration:
//! `e = [c* − c; log(R* Rᵀ); p*_i − p_i]`, `J = [J_com; J_ω; J_feet]`,
//! `Δv = Jᵀ (J Jᵀ + λ I)⁻¹ e` with λ = [`IkOptions::damping`] (m², rad²),
//! then `q ← q ⊕ Δv` with DART's free-joint integrator. Each iteration makes
//! one kinematics read ([`KinematicBody::kinematics`]).

use nalgebra::{Matrix3, SMatrix, SVector};

use crate::error::DartError;
use crate::kinematics::KinematicModel;
use crate::LEGS;
use crate::{v3, BaseState, Kinematics, RobotState, Sim, TaskJacobian, NDOF};
use quadgait_control::rotation_log;

/// What the IK iterates on: a configuration it can set, read and move.
pub trait KinematicBody {
    /// Moves to `s`'s base pose and joint angles.
    fn set_configuration(&mut self, s: &RobotState) -> Result<(), DartError>;
    /// The kinematics at the current configuration.
    fn kinematics(&self) -> Result<Kinematics, DartError>;
    /// Moves by `dq` ([`Sim::integrate_positions`]).
    fn integrate_positions(&mut self, dq: &[f64; NDOF]) -> Result<(), DartError>;
}

impl KinematicBody for Sim {
    fn set_configuration(&mut self, s: &RobotState) -> Result<(), DartError> {
        self.set_state(s)
    }

    fn kinematics(&self) -> Result<Kinematics, DartError> {
        Sim::kinematics(self)
    }

    fn integrate_positions(&mut self, dq: &[f64; NDOF]) -> Result<(), DartError> {
        Sim::integrate_positions(self, dq)
    }
}

/// A [`KinematicModel`] at a configuration: the IK's body without a DART world.
#[derive(Debug, Clone)]
pub struct ModelBody {
    pub model: KinematicModel,
    /// The configuration (rates ignored).
    pub state: RobotState,
}

impl KinematicBody for ModelBody {
    fn set_configuration(&mut self, s: &RobotState) -> Result<(), DartError> {
        self.state = *s;
        Ok(())
    }

    fn kinematics(&self) -> Result<Kinematics, DartError> {
        Ok(self.model.kinematics(&self.state))
    }

    fn integrate_positions(&mut self, dq: &[f64; NDOF]) -> Result<(), DartError> {
        if !dq.iter().all(|x| x.is_finite()) {
            return Err(DartError::Input { key: "integrate_positions".into(), reason: "non-finite step".into() });
        }
        self.state = KinematicModel::integrate(&self.state, dq);
        Ok(())
    }
}

/// Targets of the whole-body IK, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkTargets {
    /// CoM position, m.
    pub com: [f64; 3],
    /// Base rotation (base to world), row-major.
    pub base_rotation: [[f64; 3]; 3],
    /// Foot sphere centres, m, [`LEGS`] order.
    pub feet: [[f64; 3]; 4],
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// λ added to the diagonal of J Jᵀ (m² for position rows, rad² for orientation).
    pub damping: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Converged when every position error is below this (m) and the
    /// orientation error below this (rad).
    pub tolerance: f64,
    /// Largest |Δv| component per iteration (rad or m); the step is scaled down to it.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions { damping: 1e-6, max_iterations: 200, tolerance: 1e-6, max_step: 0.2 }
    }
}

/// Result of [`solve`]: the reached configuration and what is left of the error.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Configuration reached (zero velocities).
    pub state: RobotState,
    /// Largest position miss among the CoM and the feet, m.
    pub position_miss: f64,
    /// Orientation miss, rad (angle of R* Rᵀ).
    pub orientation_miss: f64,
    /// Name of the task with the largest position miss ("com", "LF_FOOT", ...).
    pub worst_task: String,
    pub iterations: usize,
    pub converged: bool,
    /// Task Jacobian `J = [J_com; J_ω; J_feet]` at `state` (18 x 18, world frame, quadgait's
    /// velocity columns; see [`TaskJacobian`]): task velocities `ẋ = J v`.
    pub task_jacobian: TaskJacobian,
}

fn rotation(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

/// Solve the IK starting from `start`. Leaves `body` in the solution with
/// zero velocities. Fails only on DART errors or non-finite input; a target
/// out of reach is a solution with `converged == false` and its miss.
pub fn solve(
    body: &mut impl KinematicBody,
    start: &RobotState,
    targets: &IkTargets,
    opt: &IkOptions,
) -> Result<IkSolution, DartError> {
    let finite = targets.com.iter().all(|x| x.is_finite())
        && targets.feet.iter().flatten().all(|x| x.is_finite())
        && targets.base_rotation.iter().flatten().all(|x| x.is_finite());
    if !finite {
        return Err(DartError::Input { key: "ik targets".into(), reason: "non-finite value".into() });
    }
    if !(opt.damping.is_finite() && opt.damping >= 0.0) {
        return Err(DartError::Input { key: "ik damping".into(), reason: format!("{} is not >= 0", opt.damping) });
    }
    let mut rest = *start;
    rest.base.lin_vel = [0.0; 3];
    rest.base.ang_vel = [0.0; 3];
    rest.joint_dq = [0.0; 12];
    body.set_configuration(&rest)?;
    let r_target = rotation(&targets.base_rotation);
    let mut iterations = 0;
    loop {
        let k = body.kinematics()?;
        let mut e = SVector::<f64, NDOF>::zeros();
        let ec = v3(targets.com) - v3(k.com);
        e.fixed_rows_mut::<3>(0).copy_from(&ec);
        let eo = rotation_log(&(r_target * rotation(&k.base_rotation).transpose()));
        e.fixed_rows_mut::<3>(3).copy_from(&eo);
        // (miss, None = CoM or Some(leg)): the name is only built for the answer.
        let mut worst: (f64, Option<usize>) = (ec.norm(), None);
        for leg in 0..LEGS.len() {
            let ef = v3(targets.feet[leg]) - v3(k.feet[leg]);
            e.fixed_rows_mut::<3>(6 + 3 * leg).copy_from(&ef);
            if ef.norm() > worst.0 {
                worst = (ef.norm(), Some(leg));
            }
        }
        let converged = worst.0 < opt.tolerance && eo.norm() < opt.tolerance;
        if converged || iterations >= opt.max_iterations || !e.iter().all(|x| x.is_finite()) {
            let base = BaseState {
                position: k.base_position,
                rotation: k.base_rotation,
                lin_vel: [0.0; 3],
                ang_vel: [0.0; 3],
            };
            return Ok(IkSolution {
                state: RobotState { base, joint_q: k.joint_q(), joint_dq: [0.0; 12] },
                position_miss: worst.0,
                orientation_miss: eo.norm(),
                worst_task: match worst.1 {
                    Some(leg) => format!("{}_FOOT", LEGS[leg]),
                    None => "com".to_string(),
                },
                iterations,
                converged,
                task_jacobian: k.task_jacobian,
            });
        }
        let j = &k.task_jacobian;
        let a = j * j.transpose() + SMatrix::<f64, NDOF, NDOF>::identity() * opt.damping;
        let Some(y) = a.lu().solve(&e) else {
            return Err(DartError::Input {
                key: "ik".into(),
                reason: "singular task matrix (set a positive damping)".into(),
            });
        };
        let mut dv = j.transpose() * y;
        let big = dv.amax();
        if big > opt.max_step {
            dv *= opt.max_step / big;
        }
        let step: [f64; NDOF] = std::array::from_fn(|i| dv[i]);
        body.integrate_positions(&step)?;
        iterations += 1;
    }
}
