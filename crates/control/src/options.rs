//! The controller's options (validated once), kept apart from its state.

use quadgait_planner::Gait;
use serde::Serialize;

/// A setting with one value per stepping gait (a schedule may change gait).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerGait<T> {
    pub trot: T,
    pub walk: T,
}

impl<T: Copy> PerGait<T> {
    /// The same value for both gaits.
    pub fn both(v: T) -> PerGait<T> {
        PerGait { trot: v, walk: v }
    }

    /// The value of `gait` (a stand takes the trot's).
    pub fn of(&self, gait: Gait) -> T {
        match gait {
            Gait::Walk => self.walk,
            _ => self.trot,
        }
    }
}

/// An option out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    #[error("control option `{name}` = {value}: {reason}")]
    Invalid { name: &'static str, value: f64, reason: &'static str },
}

/// The walking controller's settings; every field is a scenario key of `[control]` (or
/// `mpc.feedback`), and summary.json's `options` records them as they ran.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControlOptions {
    /// Feed the measured CoM back into the planner (`mpc.feedback`, default: on for `ik_pd`, off for
    /// `wbc`); off, the planner runs open loop on its own LIP and only the tracking sees the robot.
    pub feedback: bool,
    /// Weight α of the position error fed back: the planner gets
    /// `c_fb = c_own + α · dz(c_measured − c_own)` per axis (`control.feedback_gain`, default 1).
    pub feedback_gain: f64,
    /// The same weight for the velocity error, with the tick's mean CoM velocity as the measurement
    /// (`control.feedback_velocity_gain`, default 0: the trot's sway within a step is larger than
    /// the velocity the planner should react to).
    pub feedback_velocity_gain: f64,
    /// Half width d of the position deadband dz(e) = sign(e) max(|e| − d, 0), m
    /// (`control.feedback_deadband`, default 0.002): errors within d are left to the tracking.
    pub feedback_deadband: f64,
    /// Deadband of the velocity error, m/s (`control.feedback_velocity_deadband`, default 0).
    pub feedback_velocity_deadband: f64,
    /// Feed back only when the plan and the robot both have the four feet down and the plan's last
    /// contact change is [`ControlOptions::feedback_settle`] old (`control.feedback_gate`, default
    /// true); the state of a two-feet phase carries the roll about the support diagonal.
    pub feedback_gate: bool,
    /// s, the settle time of the gate per gait (`control.feedback_settle` for both; default
    /// [`crate::settle_time`] of each gait's four-feet phase).
    pub feedback_settle: PerGait<f64>,
    /// Damped least-squares IK: Newton iterations per MPC tick, warm-started from the last tick's
    /// solution (`control.ik_iterations`, default 3 under IK + PD, 1 under the WBC, which takes the
    /// angles only as its posture target). More cost IK time, fewer leave a miss.
    pub ik_iterations: usize,
    /// IK damping λ, m² (`control.ik_damping`, default 3e-4): larger keeps straight legs away
    /// from their singularity, smaller tracks more exactly.
    pub ik_damping: f64,
    /// The stance contacts also push the base for the planner's CoM acceleration, per gait
    /// (`control.accel_feedforward` for both; default walk on, trot off).
    pub accel_feedforward: PerGait<bool>,
    /// Each swing starts where the foot stood at lift-off, the offset fading with the profile's
    /// blend (`control.swing_from_measured`, default false).
    pub swing_from_measured: bool,
    /// A swing foot found on the ground in the second half of its swing stops where it landed and
    /// stands there (`control.early_touchdown`, default true); off, it is dragged along the rest of
    /// its swing path.
    pub early_touchdown: bool,
    /// Torque-level whole-body control (a QP every `wbc_steps_per_solve` steps) instead of the
    /// joint PD law (`control.kind = "wbc"`, with the `[wbc]` settings; default `"ik_pd"`: None).
    pub wbc: Option<crate::wbc::WbcOptions>,
    /// Physics steps per whole-body QP solve, the torques held in between; a tick's new targets
    /// solve at once (`wbc.steps_per_solve`, default 2: 500 Hz with 1 ms steps).
    pub wbc_steps_per_solve: u32,
    /// Joint stiffness, N m/rad (`control.kp`, default 300).
    pub kp: f64,
    /// Joint damping, N m s/rad (`control.kd`, default 10).
    pub kd: f64,
}

/// IK + PD's options (`wbc` None) with the MPC fed back, at the scenario keys' defaults; the
/// application builds the options from the scenario (`quadgait::setup::control_options`).
impl Default for ControlOptions {
    fn default() -> Self {
        ControlOptions {
            feedback: true,
            feedback_gain: 1.0,
            feedback_velocity_gain: 0.0,
            feedback_deadband: 0.002,
            feedback_velocity_deadband: 0.0,
            feedback_gate: true,
            feedback_settle: PerGait { trot: 0.1, walk: 0.0 },
            ik_iterations: 3,
            ik_damping: 3e-4,
            accel_feedforward: PerGait { trot: false, walk: true },
            swing_from_measured: false,
            early_touchdown: true,
            wbc: None,
            wbc_steps_per_solve: 2,
            kp: 300.0,
            kd: 10.0,
        }
    }
}

impl ControlOptions {
    /// Checks every value's domain; the first failure names its field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |name, value, reason| Err(ControlError::Invalid { name, value, reason });
        for (name, v) in
            [("feedback_gain", self.feedback_gain), ("feedback_velocity_gain", self.feedback_velocity_gain)]
        {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return bad(name, v, "must be in [0, 1]");
            }
        }
        for (name, v) in [
            ("feedback_deadband", self.feedback_deadband),
            ("feedback_velocity_deadband", self.feedback_velocity_deadband),
            ("feedback_settle", self.feedback_settle.trot),
            ("feedback_settle", self.feedback_settle.walk),
            ("ik_damping", self.ik_damping),
            ("kp", self.kp),
            ("kd", self.kd),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be finite and >= 0");
            }
        }
        if self.ik_iterations == 0 {
            return bad("ik_iterations", 0.0, "must be at least 1");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert_eq!(ControlOptions::default().validate(), Ok(()));
        let e = ControlOptions { feedback_gain: 1.5, ..Default::default() }.validate().unwrap_err();
        assert!(e.to_string().contains("feedback_gain"), "{e}");
        let e = ControlOptions { ik_iterations: 0, ..Default::default() }.validate().unwrap_err();
        assert!(e.to_string().contains("ik_iterations"), "{e}");
        let e = ControlOptions { feedback_deadband: f64::NAN, ..Default::default() }.validate().unwrap_err();
        assert!(e.to_string().contains("feedback_deadband"), "{e}");
    }
}
