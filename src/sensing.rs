//! What the controller reads of the simulated state (`[sensing]`): the true [`SimState`] with
//! zero-mean Gaussian noise and a delay. The loop keeps the true state for the physics, the fall
//! check and the figures; only the controller (its ticks and the per-step torques) sees the
//! sensed one.
//!
//! Noise model, per physics step, each component independent:
//! - base position `p + n_p`, orientation `exp([n_o]×) R`, linear and angular velocity `+ n_v`
//!   (σ = `base_position_noise` m, `base_orientation_noise` rad, `base_velocity_noise` m/s and
//!   rad/s);
//! - joint angles and rates `+ n_q`, `+ n_dq` (σ = `joint_angle_noise` rad,
//!   `joint_velocity_noise` rad/s);
//! - the CoM and the foot centres, which an estimator computes from the base pose, move with
//!   the base pose error: `x' = p + n_p + exp([n_o]×) (x - p)`; their velocities get `+ n_v`
//!   (the joint noise's effect on them through the kinematics is left out).
//!
//! Delay: the controller at step k reads the sensed state of step `k - delay_steps` (the first
//! state until there are enough), stamped with the current time.
//!
//! The random stream is SplitMix64 with Box-Muller normals from `seed`: the same scenario gives
//! the same noise on every machine.

use std::collections::VecDeque;

use nalgebra::{Matrix3, Rotation3, Vector3};
use quadgait_dart::SimState;
use quadgait_scenario::Sensing;
use quadgait_terrain::SplitMix64;

/// A deterministic normal-distribution source (the project's SplitMix64 stream + Box-Muller).
#[derive(Debug, Clone)]
pub struct Gaussian {
    rng: SplitMix64,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Gaussian {
        Gaussian { rng: SplitMix64::new(seed), spare: None }
    }

    /// A standard normal draw.
    pub fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.rng.uniform(), self.rng.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    fn vec3(&mut self, sigma: f64) -> Vector3<f64> {
        if sigma == 0.0 {
            return Vector3::zeros();
        }
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// The sensor model of a trial.
#[derive(Debug, Clone)]
pub struct Sensor {
    opts: Sensing,
    rng: Gaussian,
    /// Sensed states of the last `delay_steps + 1` physics steps, oldest first.
    past: VecDeque<SimState>,
}

impl Sensor {
    pub fn new(opts: Sensing) -> Sensor {
        Sensor { opts, rng: Gaussian::new(opts.seed), past: VecDeque::with_capacity(opts.delay_steps as usize + 1) }
    }

    /// Whether the controller reads the true, current state (no noise, no delay): the loop then
    /// skips the copy.
    pub fn is_exact(&self) -> bool {
        self.opts.is_exact()
    }

    /// The state the controller reads at this step, from the true `state`.
    pub fn sense(&mut self, state: &SimState) -> SimState {
        if self.is_exact() {
            return state.clone();
        }
        let noisy = self.noisy(state);
        self.past.push_back(noisy);
        while self.past.len() > self.opts.delay_steps as usize + 1 {
            self.past.pop_front();
        }
        let mut out = self.past.front().cloned().unwrap_or_else(|| state.clone());
        out.time = state.time;
        out
    }

    fn noisy(&mut self, s: &SimState) -> SimState {
        let o = self.opts;
        let mut out = s.clone();
        let n_p = self.rng.vec3(o.base_position_noise);
        let n_o = self.rng.vec3(o.base_orientation_noise);
        let n_v = self.rng.vec3(o.base_velocity_noise);
        let n_w = self.rng.vec3(o.base_velocity_noise);
        let d_rot = Rotation3::new(n_o);
        let p = Vector3::from(s.base.position);
        let r = Matrix3::from_fn(|i, j| s.base.rotation[i][j]);
        let r_noisy = d_rot.matrix() * r;
        let moved = |x: [f64; 3]| -> [f64; 3] { (p + n_p + d_rot * (Vector3::from(x) - p)).into() };
        out.base.position = (p + n_p).into();
        out.base.rotation = std::array::from_fn(|i| std::array::from_fn(|j| r_noisy[(i, j)]));
        let lin = Vector3::from(s.base.lin_vel) + n_v;
        let ang = Vector3::from(s.base.ang_vel) + n_w;
        out.base.lin_vel = lin.into();
        out.base.ang_vel = ang.into();
        out.com = moved(s.com);
        out.com_vel = (Vector3::from(s.com_vel) + n_v).into();
        for leg in 0..4 {
            out.feet[leg] = moved(s.feet[leg]);
            out.feet_vel[leg] = (Vector3::from(s.feet_vel[leg]) + n_v).into();
        }
        // The generalized coordinates: base rotation as exponential coordinates, base twist in the
        // base frame (the layout of quadgait_dart), joints with their own noise.
        let log = Rotation3::from_matrix_unchecked(r_noisy).scaled_axis();
        let (w_b, v_b) = (r_noisy.transpose() * ang, r_noisy.transpose() * lin);
        for k in 0..3 {
            out.q[k] = log[k];
            out.q[3 + k] = out.base.position[k];
            out.v[k] = w_b[k];
            out.v[3 + k] = v_b[k];
        }
        for k in 6..out.q.len() {
            if o.joint_angle_noise > 0.0 {
                out.q[k] += o.joint_angle_noise * self.rng.normal();
            }
            if o.joint_velocity_noise > 0.0 {
                out.v[k] += o.joint_velocity_noise * self.rng.normal();
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(time: f64) -> SimState {
        SimState {
            time,
            base: quadgait_dart::BaseState { position: [0.1, 0.2, 0.5], ..Default::default() },
            q: std::array::from_fn(|k| if k == 5 { 0.5 } else { 0.0 }),
            v: [0.0; quadgait_dart::NDOF],
            com: [0.1, 0.2, 0.5],
            com_vel: [0.0; 3],
            feet: [[0.5, 0.3, 0.03]; 4],
            feet_vel: [[0.0; 3]; 4],
            feet_ang_vel: [[0.0; 3]; 4],
            foot_contact: [true; 4],
            other_contacts: Vec::new(),
        }
    }

    /// The normals have mean 0 and variance 1 (10^5 draws: 4 standard errors).
    #[test]
    fn the_normal_source_is_standard() {
        let mut g = Gaussian::new(7);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| g.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 4.0 / (n as f64).sqrt(), "{mean}");
        assert!((var - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(), "{var}");
    }

    /// Without noise or delay the sensed state is the true one, bit for bit.
    #[test]
    fn an_exact_sensor_passes_the_state_through() {
        let mut s = Sensor::new(Sensing::default());
        assert!(s.is_exact());
        assert_eq!(s.sense(&state(0.0)), state(0.0));
    }

    /// Joint noise has the sigma asked for; the base noise moves the CoM and the feet rigidly.
    #[test]
    fn noise_has_its_sigma_and_moves_the_body_rigidly() {
        let opts = Sensing { joint_angle_noise: 0.01, base_position_noise: 0.002, seed: 3, ..Default::default() };
        let mut s = Sensor::new(opts);
        let n = 2000;
        let mut sq = 0.0;
        for k in 0..n {
            let out = s.sense(&state(k as f64));
            sq += (out.q[6] - 0.0).powi(2);
            let d_com = Vector3::from(out.com) - Vector3::from(state(0.0).com);
            let d_base = Vector3::from(out.base.position) - Vector3::from(state(0.0).base.position);
            assert!((d_com - d_base).norm() < 1e-12, "no orientation noise: a pure shift");
            assert!((out.q[3] - out.base.position[0]).abs() < 1e-15);
        }
        let sigma = (sq / n as f64).sqrt();
        assert!((sigma - 0.01).abs() < 0.001, "{sigma}");
    }

    /// A delay of 2 steps hands the controller the state of two steps ago, stamped now.
    #[test]
    fn a_delay_hands_over_an_old_state() {
        let mut s = Sensor::new(Sensing { delay_steps: 2, ..Default::default() });
        assert!(!s.is_exact());
        let at = |k: usize| {
            let mut st = state(k as f64 * 1e-3);
            st.com[0] = k as f64;
            st
        };
        let seen: Vec<f64> = (0..5).map(|k| s.sense(&at(k)).com[0]).collect();
        assert_eq!(seen, vec![0.0, 0.0, 0.0, 1.0, 2.0]);
        assert_eq!(s.sense(&at(5)).time, 5e-3);
    }

    /// The same seed gives the same noise; another seed another.
    #[test]
    fn noise_is_reproducible_from_its_seed() {
        let opts = Sensing { base_velocity_noise: 0.05, seed: 11, ..Default::default() };
        let (mut a, mut b) = (Sensor::new(opts), Sensor::new(opts));
        let mut c = Sensor::new(Sensing { seed: 12, ..opts });
        let (x, y, z) = (a.sense(&state(0.0)), b.sense(&state(0.0)), c.sense(&state(0.0)));
        assert_eq!(x, y);
        assert_ne!(x.base.lin_vel, z.base.lin_vel);
    }
}
