//! The joint torque law applied every physics step, and the contact feedforward it adds.
//!
//! `τ = Kp (q* − q) + Kd (q̇* − q̇) + τ_ff`, with the joint references q*, q̇* of the last tick
//! interpolated ([`Reference::at`]) and τ_ff the stance contacts' balance: with h = Coriolis +
//! gravity and J_c the stacked linear Jacobians of the stance feet (DOF layout
//! `[rot(3), pos(3), 12 joints]`), the base rows of `h = Sᵀτ + J_cᵀ f` give `J_c,baseᵀ f = h_base`,
//! solved for the least-norm contact forces; then `τ_ff = h_joints − J_c,jointsᵀ f`.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use quadgait_robot::NDOF;

/// 3 × 18 linear Jacobian in the DOF layout of the module docs.
pub type Jac = SMatrix<f64, 3, NDOF>;

/// What the controller asks of the joints until its next tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Joint angles, rad, quadgait order.
    pub joint_q: [f64; 12],
    /// Joint rates, rad/s.
    pub joint_dq: [f64; 12],
    /// Feet meant to be on the ground (carry the body), LEGS order.
    pub stance: [bool; 4],
    /// Generalized force the stance contacts add on the base DOFs beyond `h_base`, N m and N
    /// (free-joint order [rot(3), pos(3)]): `J_com,baseᵀ m c̈*` for a CoM meant to accelerate at
    /// c̈* (zero: static balance).
    pub base_force: [f64; 6],
}

impl Reference {
    /// Hold the joint angles `joint_q` on four feet.
    pub fn hold(joint_q: [f64; 12]) -> Reference {
        Reference { joint_q, joint_dq: [0.0; 12], stance: [true; 4], base_force: [0.0; 6] }
    }

    /// The reference `elapsed` s after its tick: `q*(t) = q* + q̇* · elapsed` (rad), rates held.
    pub fn at(&self, elapsed: f64) -> Reference {
        Reference { joint_q: std::array::from_fn(|i| self.joint_q[i] + self.joint_dq[i] * elapsed), ..*self }
    }
}

/// Joint PD gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// N m/rad.
    pub kp: f64,
    /// N m s/rad.
    pub kd: f64,
}

/// Stance-contact balance feedforward (module docs), N m, quadgait order; no stance foot:
/// `τ_ff = h_joints`.
pub fn balance_feedforward(h: &SVector<f64, NDOF>, feet: &[Jac; 4], stance: &[bool; 4]) -> [f64; 12] {
    accelerating_feedforward(h, feet, stance, &[0.0; 6])
}

/// [`balance_feedforward`] for a base that must also receive `base_force` (N m, N; see
/// [`Reference::base_force`]): `J_c,baseᵀ f = h_base + base_force`.
pub fn accelerating_feedforward(
    h: &SVector<f64, NDOF>,
    feet: &[Jac; 4],
    stance: &[bool; 4],
    base_force: &[f64; 6],
) -> [f64; 12] {
    let mut tau: [f64; 12] = std::array::from_fn(|i| h[6 + i]);
    for (leg, f) in accelerating_contact_forces(h, feet, stance, base_force).iter().enumerate() {
        let f = nalgebra::Vector3::from(*f);
        let jt_f = feet[leg].transpose() * f; // 18
        for (i, t) in tau.iter_mut().enumerate() {
            *t -= jt_f[6 + i];
        }
    }
    tau
}

/// Least-norm contact forces (N, world frame, LEGS order; zero for swing feet) solving the base
/// rows `J_c,baseᵀ f = h_base`: `f = Aᵀ (A Aᵀ)⁻¹ h_base` with A = J_c,baseᵀ (a 1e-9 ridge keeps a
/// lone foot's singular A Aᵀ solvable).
pub fn contact_forces(h: &SVector<f64, NDOF>, feet: &[Jac; 4], stance: &[bool; 4]) -> [[f64; 3]; 4] {
    accelerating_contact_forces(h, feet, stance, &[0.0; 6])
}

/// [`contact_forces`] solving `J_c,baseᵀ f = h_base + base_force`.
pub fn accelerating_contact_forces(
    h: &SVector<f64, NDOF>,
    feet: &[Jac; 4],
    stance: &[bool; 4],
    base_force: &[f64; 6],
) -> [[f64; 3]; 4] {
    let legs: Vec<usize> = (0..4).filter(|&l| stance[l]).collect();
    let mut out = [[0.0; 3]; 4];
    if legs.is_empty() {
        return out;
    }
    let k = 3 * legs.len();
    let a = DMatrix::from_fn(6, k, |r, c| feet[legs[c / 3]][(c % 3, r)]);
    let hb = DVector::from_fn(6, |r, _| h[r] + base_force[r]);
    let aat = &a * a.transpose() + DMatrix::identity(6, 6) * 1e-9;
    let Some(y) = aat.lu().solve(&hb) else {
        return out;
    };
    let f = a.transpose() * y;
    for (i, &leg) in legs.iter().enumerate() {
        out[leg] = [f[3 * i], f[3 * i + 1], f[3 * i + 2]];
    }
    out
}

/// `J_com,baseᵀ m a`, N m and N: the generalized force on the base DOFs that accelerates a robot
/// of `mass` kg at `accel` (m/s², world) through its CoM ([`Reference::base_force`]); rows 0..3 of
/// `task_jacobian` are J_com.
pub fn accel_base_force(task_jacobian: &SMatrix<f64, NDOF, NDOF>, mass: f64, accel: [f64; 3]) -> [f64; 6] {
    std::array::from_fn(|c| (0..3).map(|k| task_jacobian[(k, c)] * mass * accel[k]).sum())
}

/// Joint torques `τ = Kp (q* − q) + Kd (q̇* − q̇) + τ_ff` (module docs) at joint angles `q` and rates
/// `dq`, N m, before the effort clamp.
pub fn joint_torques(
    reference: &Reference,
    q: &[f64; 12],
    dq: &[f64; 12],
    h: &SVector<f64, NDOF>,
    feet: &[Jac; 4],
    g: &Gains,
) -> [f64; 12] {
    let ff = accelerating_feedforward(h, feet, &reference.stance, &reference.base_force);
    std::array::from_fn(|i| g.kp * (reference.joint_q[i] - q[i]) + g.kd * (reference.joint_dq[i] - dq[i]) + ff[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_interpolates_joint_angles_linearly_between_ticks() {
        let mut r = Reference::hold([0.1; 12]);
        r.joint_dq = [2.0; 12];
        let later = r.at(0.005);
        assert!(later.joint_q.iter().all(|q| (q - 0.11).abs() < 1e-15));
        assert_eq!(later.joint_dq, r.joint_dq);
        assert_eq!(r.at(0.0), r);
    }

    /// A point mass on four legs: with J_c,base = [skew; I] rows the forces carry h_base, and
    /// each joint torque is h_joint less the force's share.
    #[test]
    fn contact_forces_balance_the_base_rows() {
        let mut h = SVector::<f64, NDOF>::zeros();
        h[5] = 300.0; // gravity on the base's z translation
        let feet: [Jac; 4] = std::array::from_fn(|leg| {
            let mut j = Jac::zeros();
            for k in 0..3 {
                j[(k, 3 + k)] = 1.0; // base translation moves the foot
                j[(k, 6 + 3 * leg + k)] = 0.5; // its own leg's joints
            }
            j
        });
        let f = contact_forces(&h, &feet, &[true; 4]);
        let fz: f64 = f.iter().map(|x| x[2]).sum();
        assert!((fz - 300.0).abs() < 1e-6, "{f:?}");
        let tau = balance_feedforward(&h, &feet, &[true; 4]);
        for leg in 0..4 {
            assert!((tau[3 * leg + 2] + 0.5 * f[leg][2]).abs() < 1e-9, "{tau:?}");
        }
        assert_eq!(contact_forces(&h, &feet, &[false; 4]), [[0.0; 3]; 4]);
    }

    #[test]
    fn torque_is_pd_plus_feedforward() {
        let h = SVector::<f64, NDOF>::zeros();
        let feet = [Jac::zeros(); 4];
        let r = Reference::hold([0.2; 12]);
        let tau = joint_torques(&r, &[0.1; 12], &[1.0; 12], &h, &feet, &Gains { kp: 300.0, kd: 10.0 });
        assert!(tau.iter().all(|t| (t - (30.0 - 10.0)).abs() < 1e-12), "{tau:?}");
    }
}
