//! Configuration of the IS-MPC.

use crate::MpcError;

/// Kinematic box of a fictitious foot relative to the previous one (m, axes of the world
/// frame since feet never rotate): `dx in [-backward, forward]`, `dy in [-lateral/2, lateral/2]`.
///
/// The fictitious feet of the quadruped lie on the body's midline, so the lateral box is
/// symmetric; `lateral` is the seed's `L = (I + O) / 2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BipedLimits {
    /// Largest forward step, m (>= 0).
    pub forward: f64,
    /// Largest backward step, m (>= 0).
    pub backward: f64,
    /// Full lateral range `L`, m (> 0); the step `dy` is kept in `[-L/2, L/2]`.
    pub lateral: f64,
}

impl BipedLimits {
    /// Translates a quadruped foot's kinematic box (seed Figure 3: each foot's next foothold
    /// within `forward` ahead, `backward` behind, `inside` towards the body's midline and
    /// `outside` away from it, m) to the ideal biped (seed section 3): `forward` and `backward`
    /// are kept, `lateral = L = (I + O) / 2`.
    pub fn of_foot_box(forward: f64, backward: f64, inside: f64, outside: f64) -> Self {
        Self { forward, backward, lateral: 0.5 * (inside + outside) }
    }
}

impl Default for BipedLimits {
    /// `forward = backward = 0.15` m (our choice: twice the 0.075 m fictitious step of the trot),
    /// `lateral = 0.4` m.
    fn default() -> Self {
        Self { forward: 0.15, backward: 0.15, lateral: 0.4 }
    }
}

/// ZMP velocity assumed beyond the prediction horizon `P` in the stability constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// Zero ZMP velocity after `P` (the ZMP stops where the plan puts it at `t + P dt`).
    Truncated,
    /// The velocity profile over `[0, P)` repeats with period `P dt`.
    Periodic,
}

/// How the x and y problems are handed to clarabel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpLayout {
    /// One QP holding both axes as two independent blocks (one clarabel call per tick).
    Block,
    /// One QP per axis (two clarabel calls per tick).
    PerAxis,
    /// One QP per axis, the two solved at the same time on two threads (scoped thread per tick).
    PerAxisParallel,
}

/// clarabel settings exposed for tuning (the rest are clarabel's defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Absolute and relative duality-gap tolerance. Default 1e-5: fewer clarabel iterations than
    /// 1e-6 for ZMP velocities within about 1e-5 m/s of its (docs/measurements.md, Speed).
    pub tol_gap: f64,
    /// Primal/dual feasibility tolerance (default 1e-5).
    pub tol_feas: f64,
    /// Iteration limit.
    pub max_iter: u32,
    /// Ruiz equilibration on/off.
    pub equilibrate: bool,
    /// Iterative refinement steps of each KKT solve (0 disables it; clarabel default 10).
    pub refine_max_iter: u32,
    /// Relative tolerance of the iterative refinement (absolute: 10x; clarabel default 1e-13).
    pub refine_tol: f64,
    /// `true`: build the clarabel solver once and overwrite its data every tick
    /// (`update_q/update_A/update_b`); `false`: build a new solver every tick.
    pub reuse_solver: bool,
    /// Try the last tick's active set first: hold its rows as equalities, solve the reduced
    /// KKT system exactly and, when the point is not optimal, move the violated rows in and
    /// the negative multipliers out (at most 16 times); a point is taken only when it meets the
    /// KKT conditions on the full matrices, else clarabel solves the tick. Default on: 99.3 % of
    /// a 20 s trot's axis QPs, 99.5 % of a walk's, come from it; the trot's MPC solve median fell
    /// from 1.0-1.3 ms to 64-104 us a tick, and an 8 s trot `quadgait plan` from 12.0 G to 1.0 G
    /// instructions (callgrind).
    pub active_set: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            tol_gap: 1e-5,
            tol_feas: 1e-5,
            max_iter: 100,
            equilibrate: false,
            refine_max_iter: 0,
            refine_tol: 1e-13,
            reuse_solver: true,
            active_set: true,
        }
    }
}

/// IS-MPC configuration (Scianca et al. 2020, seed section 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcConfig {
    /// Sampling time `delta`, s.
    pub dt: f64,
    /// Control horizon `C`, samples (ZMP velocities that are decision variables).
    pub control_horizon: usize,
    /// Prediction horizon `P >= C`, samples (anticipative tail over `[C, P)`).
    pub prediction_horizon: usize,
    /// `F'`: at most this many footsteps are decision variables.
    pub footsteps: usize,
    /// Weight `beta` of `||footstep - planned||^2` (m^-2 relative to `(m/s)^2` of the ZMP velocities).
    pub beta: f64,
    /// Side of the ZMP's admissible square, m (while it slides between two fictitious feet,
    /// and while it is held at one unless `hold_size` is set).
    pub foot_size: f64,
    /// Side of the square while it is held at a fictitious foot (not sliding), m; `None`:
    /// `foot_size`. A trot holds its square at a diagonals' crossing exactly while all four
    /// feet stand, whose support is far larger than the point foot's square
    /// ([`crate::square_half`]).
    pub hold_size: Option<f64>,
    /// LIP height `h_c`, m.
    pub com_height: f64,
    /// Kinematic box between consecutive fictitious feet.
    pub limits: BipedLimits,
    /// ZMP velocity beyond `P`.
    pub tail: Tail,
    /// Impose the stability (boundedness) constraint.
    pub stability_constraint: bool,
    /// One block QP or one QP per axis.
    pub layout: QpLayout,
    /// clarabel tuning.
    pub solver: SolverOptions,
    /// `Some(margin)` (m): a CoM state whose DCM `x_u = x + xd / eta` lies outside the interval
    /// for which the QP is feasible ([`crate::Mpc::feasible_dcm`]) has its velocity changed so
    /// that `x_u` is the nearest point of that interval shrunk by `margin` on each side (its
    /// midpoint when narrower than `2 margin`); `None`: the state is used as given (an
    /// uncapturable state is a `PrimalInfeasible` error).
    pub project_dcm: Option<f64>,
}

impl MpcConfig {
    /// Trot of the seed (Table 1): `dt = 0.01`, `C = 160`, `P = 320`, `F' = 3`, `beta = 1e7`,
    /// `foot_size = 0.02`, `h_c = 0.56`, truncated tail (meant for 0.8 s steps).
    pub fn trot() -> Self {
        Self {
            dt: 0.01,
            control_horizon: 160,
            prediction_horizon: 320,
            footsteps: 3,
            beta: 1e7,
            foot_size: 0.02,
            hold_size: None,
            com_height: 0.56,
            limits: BipedLimits::default(),
            tail: Tail::Truncated,
            stability_constraint: true,
            layout: QpLayout::PerAxis,
            solver: SolverOptions::default(),
            project_dcm: None,
        }
    }

    /// Walk of the seed: as [`MpcConfig::trot`] with `C = 100`, `P = 200`, `beta = 1e9`
    /// (meant for 0.5 s steps).
    pub fn walk() -> Self {
        Self { control_horizon: 100, prediction_horizon: 200, beta: 1e9, ..Self::trot() }
    }

    /// Checks every field: finite and positive where it must be, `1 <= C <= P <= 100_000`,
    /// `F' >= 1`, limits `>= 0` with `forward + backward > 0` and `lateral > 0`.
    pub fn validate(&self) -> Result<(), MpcError> {
        let bad = |field: &'static str, reason: String| Err(MpcError::InvalidConfig { field, reason });
        let positive = [
            ("dt", self.dt),
            ("beta", self.beta),
            ("foot_size", self.foot_size),
            ("com_height", self.com_height),
            ("limits.lateral", self.limits.lateral),
            ("solver.tol_gap", self.solver.tol_gap),
            ("solver.tol_feas", self.solver.tol_feas),
            ("solver.refine_tol", self.solver.refine_tol),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be finite and > 0, got {v}"));
            }
        }
        if let Some(v) = self.hold_size.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return bad("hold_size", format!("must be finite and > 0, got {v}"));
        }
        for (field, v) in [("limits.forward", self.limits.forward), ("limits.backward", self.limits.backward)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("must be finite and >= 0, got {v}"));
            }
        }
        if self.limits.forward + self.limits.backward <= 0.0 {
            return bad("limits.forward", "forward + backward must be > 0 m".to_string());
        }
        const MAX_SAMPLES: usize = 100_000;
        if self.control_horizon == 0 || self.control_horizon > MAX_SAMPLES {
            return bad("control_horizon", format!("must be in 1..={MAX_SAMPLES}, got {}", self.control_horizon));
        }
        if self.prediction_horizon < self.control_horizon || self.prediction_horizon > MAX_SAMPLES {
            return bad(
                "prediction_horizon",
                format!("must be in C..={MAX_SAMPLES} (C = {}), got {}", self.control_horizon, self.prediction_horizon),
            );
        }
        if self.footsteps == 0 || self.footsteps > 64 {
            return bad("footsteps", format!("must be in 1..=64, got {}", self.footsteps));
        }
        if let Some(m) = self.project_dcm {
            if !(m.is_finite() && m >= 0.0) {
                return bad("project_dcm", format!("margin must be finite and >= 0 m, got {m}"));
            }
        }
        if self.solver.max_iter == 0 {
            return bad("solver.max_iter", "must be >= 1".to_string());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_match_the_seed() {
        let t = MpcConfig::trot();
        t.validate().unwrap();
        assert_eq!((t.control_horizon, t.prediction_horizon, t.footsteps), (160, 320, 3));
        let w = MpcConfig::walk();
        w.validate().unwrap();
        assert_eq!((w.control_horizon, w.prediction_horizon, w.beta), (100, 200, 1e9));
    }

    #[test]
    fn biped_lateral_limit_is_mean_of_inside_and_outside() {
        let l = BipedLimits::of_foot_box(0.2, 0.1, 0.02, 0.08);
        assert_eq!(l.forward, 0.2);
        assert_eq!(l.backward, 0.1);
        assert!((l.lateral - 0.05).abs() < 1e-15);
    }

    #[test]
    fn rejects_each_bad_field() {
        let cases: Vec<(&str, MpcConfig)> = vec![
            ("dt", MpcConfig { dt: 0.0, ..MpcConfig::trot() }),
            ("dt", MpcConfig { dt: f64::NAN, ..MpcConfig::trot() }),
            ("beta", MpcConfig { beta: -1.0, ..MpcConfig::trot() }),
            ("foot_size", MpcConfig { foot_size: f64::INFINITY, ..MpcConfig::trot() }),
            ("hold_size", MpcConfig { hold_size: Some(0.0), ..MpcConfig::trot() }),
            ("control_horizon", MpcConfig { control_horizon: 0, ..MpcConfig::trot() }),
            ("prediction_horizon", MpcConfig { prediction_horizon: 100, ..MpcConfig::trot() }),
            ("footsteps", MpcConfig { footsteps: 0, ..MpcConfig::trot() }),
            ("project_dcm", MpcConfig { project_dcm: Some(-0.001), ..MpcConfig::trot() }),
            ("project_dcm", MpcConfig { project_dcm: Some(f64::NAN), ..MpcConfig::trot() }),
            (
                "limits.lateral",
                MpcConfig { limits: BipedLimits { lateral: 0.0, ..BipedLimits::default() }, ..MpcConfig::trot() },
            ),
            (
                "limits.forward",
                MpcConfig { limits: BipedLimits { forward: -0.1, ..BipedLimits::default() }, ..MpcConfig::trot() },
            ),
        ];
        for (want, cfg) in cases {
            match cfg.validate() {
                Err(MpcError::InvalidConfig { field, .. }) => assert_eq!(field, want),
                other => panic!("{want}: expected InvalidConfig, got {other:?}"),
            }
        }
    }
}
