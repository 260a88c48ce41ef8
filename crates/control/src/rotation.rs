//! Rotations: the logarithm of a rotation matrix, shared by the IK's and the whole-body
//! controller's orientation errors.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// `log(R)`: the rotation vector (axis times angle, rad) of the rotation matrix `r`. Below 90 deg
/// from `θ = atan2(|w|, (tr R - 1) / 2)` with `w` the axial vector of `(R - Rᵀ) / 2`, which
/// stays finite where `acos` of a trace rounded past 3 does not (an error of about 1e-15 rad);
/// beyond, nalgebra's axis and angle.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = 0.5 * Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let c = 0.5 * (r.trace() - 1.0);
    if c < 0.0 {
        return Rotation3::from_matrix_unchecked(*r).scaled_axis();
    }
    let s = w.norm();
    if s < 1e-12 {
        // θ / sin θ = 1 + θ²/6 + ...: w itself to rounding.
        return w;
    }
    w * (s.atan2(c) / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: the base-orientation error of a base within about 1e-15 rad of its target went
    /// NaN (nalgebra's `acos` of a trace rounded past 3, with a skew part above its epsilon), and
    /// the IK stopped at iteration 0: the controller's IK on the Rust model then drifted off over
    /// some ticks and the trot fell.
    #[test]
    fn the_rotation_error_of_a_base_next_to_its_target_is_small_not_nan() {
        let mut nan = 0;
        for i in 0..2000 {
            let a = i as f64 * 0.37;
            let r = Rotation3::from_euler_angles(a.sin(), 0.5 * (1.3 * a).cos(), 0.11 * a).into_inner();
            let v = Vector3::new((2.1 * a).sin(), (0.7 * a).cos(), (1.9 * a).sin()) * (1e-15 * (1 + i % 50) as f64);
            let error = r * Rotation3::new(v).into_inner() * r.transpose();
            if !Rotation3::from_matrix_unchecked(error).scaled_axis().iter().all(|x| x.is_finite()) {
                nan += 1;
            }
            let e = rotation_log(&error);
            assert!((e - r * v).norm() < 1e-15, "case {i}: {e} vs {}", r * v);
        }
        assert!(nan > 0, "no case went NaN with nalgebra's log: the test no longer pins the bug");
    }

    #[test]
    fn the_rotation_log_is_the_axis_times_the_angle() {
        for (axis, angle) in
            [([0.0, 0.0, 1.0], 0.3), ([1.0, 2.0, -1.0], 1.2), ([0.3, -1.0, 0.2], 2.5), ([1.0, 0.0, 0.0], 3.1)]
        {
            let u = nalgebra::Unit::new_normalize(Vector3::from(axis));
            let r = Rotation3::from_axis_angle(&u, angle).into_inner();
            let e = rotation_log(&r);
            assert!((e - u.into_inner() * angle).norm() < 1e-12, "{axis:?} {angle}: {e}");
        }
    }
}
