//! Swing-foot profile (seed section 9): quadratic height bump, smooth horizontal motion.

use nalgebra::Vector3;

use crate::error::{finite, positive, FootplanError};

/// Foot position (m) and velocity (m/s) at swing fraction `s` of a swing from `from` to `to`.
///
/// With `s` clamped to [0, 1] and `T = duration` (s):
/// - horizontal: `p_xy = from_xy + h(s) (to_xy - from_xy)`, `h(s) = 3 s^2 - 2 s^3`
///   (zero velocity at both ends);
/// - height: `z = from_z + s (to_z - from_z) + 4 apex s (1 - s)` (seed's quadratic profile,
///   `apex` m above the straight line at `s = 1/2`);
/// - velocity: `d/dt = (d/ds) / T`; it is zero outside (0, 1), where the foot stands.
///
/// Errors on non-finite inputs, `apex < 0`, `duration <= 0`, or a result that overflows.
pub fn swing_point(
    from: Vector3<f64>,
    to: Vector3<f64>,
    s: f64,
    apex: f64,
    duration: f64,
) -> Result<(Vector3<f64>, Vector3<f64>), FootplanError> {
    finite("s", s)?;
    finite("apex", apex)?;
    if apex < 0.0 {
        return Err(FootplanError::InvalidParam { name: "apex", value: apex, reason: "must be >= 0" });
    }
    positive("duration", duration)?;
    for (name, p) in [("from", &from), ("to", &to)] {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(FootplanError::NonFinitePoint { name, x: p.x, y: p.y });
        }
    }
    let inside = s > 0.0 && s < 1.0;
    let s = s.clamp(0.0, 1.0);
    let d = to - from;
    let h = s * s * (3.0 - 2.0 * s);
    let dh = 6.0 * s * (1.0 - s);
    let pos = Vector3::new(from.x + h * d.x, from.y + h * d.y, from.z + s * d.z + 4.0 * apex * s * (1.0 - s));
    let vel = if inside {
        Vector3::new(dh * d.x, dh * d.y, d.z + 4.0 * apex * (1.0 - 2.0 * s)) / duration
    } else {
        Vector3::zeros()
    };
    if pos.iter().chain(vel.iter()).any(|v| !v.is_finite()) {
        // only reachable with coordinates near f64::MAX, where differences overflow
        return Err(FootplanError::NonFinitePoint { name: "swing_point result", x: pos.x, y: pos.y });
    }
    Ok((pos, vel))
}

/// Foot acceleration (m/s²) at swing fraction `s` of [`swing_point`]'s profile: horizontally
/// `h''(s) (to_xy - from_xy) / T²` with `h''(s) = 6 - 12 s`, vertically the quadratic bump's
/// constant `-8 apex / T²`; zero outside (0, 1). The whole-body controller feeds it forward so
/// a swing foot does not lag its profile (and land late). Inputs as [`swing_point`], which
/// checks them; here non-finite inputs give non-finite output.
pub fn swing_acceleration(from: Vector3<f64>, to: Vector3<f64>, s: f64, apex: f64, duration: f64) -> Vector3<f64> {
    if !(s > 0.0 && s < 1.0) {
        return Vector3::zeros();
    }
    let d = to - from;
    let ddh = 6.0 - 12.0 * s;
    Vector3::new(ddh * d.x, ddh * d.y, -8.0 * apex) / (duration * duration)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn apex_at_half_and_ends_at_the_footholds() {
        let a = Vector3::new(0.1, -0.2, 0.0);
        let b = Vector3::new(0.25, -0.1, 0.0);
        let (p, v) = swing_point(a, b, 0.5, 0.02, 0.8).expect("valid");
        assert!((p.z - 0.02).abs() < 1e-15);
        assert!((p.x - 0.175).abs() < 1e-15 && (p.y + 0.15).abs() < 1e-15);
        assert!(v.z.abs() < 1e-15); // top of the bump
        let (p0, _) = swing_point(a, b, 0.0, 0.02, 0.8).expect("valid");
        let (p1, _) = swing_point(a, b, 1.0, 0.02, 0.8).expect("valid");
        assert_eq!(p0, a);
        assert!((p1 - b).norm() < 1e-15);
    }

    #[test]
    fn horizontal_velocity_vanishes_at_the_ends() {
        let a = Vector3::new(0.0, 0.0, 0.0);
        let b = Vector3::new(0.3, 0.1, 0.05);
        for s in [1e-9, 1.0 - 1e-9] {
            let (_, v) = swing_point(a, b, s, 0.02, 0.5).expect("valid");
            assert!(v.x.abs() < 1e-7 && v.y.abs() < 1e-7, "s = {s}: {v:?}");
        }
    }

    #[test]
    fn velocity_matches_central_difference() {
        let a = Vector3::new(0.1, 0.3, 0.01);
        let b = Vector3::new(0.3, 0.2, 0.04);
        let (apex, dur) = (0.02, 0.6);
        let h = 1e-6;
        for i in 1..20 {
            let s = i as f64 / 20.0;
            let (_, v) = swing_point(a, b, s, apex, dur).expect("valid");
            let (pp, _) = swing_point(a, b, s + h, apex, dur).expect("valid");
            let (pm, _) = swing_point(a, b, s - h, apex, dur).expect("valid");
            let fd = (pp - pm) / (2.0 * h * dur);
            assert!((fd - v).norm() < 1e-6, "s = {s}: {fd:?} vs {v:?}");
        }
    }

    #[test]
    fn acceleration_matches_central_difference_of_the_velocity() {
        let a = Vector3::new(0.1, 0.3, 0.01);
        let b = Vector3::new(0.3, 0.2, 0.04);
        let (apex, dur) = (0.05, 0.3);
        let h = 1e-6;
        for i in 1..20 {
            let s = i as f64 / 20.0;
            let acc = swing_acceleration(a, b, s, apex, dur);
            let (_, vp) = swing_point(a, b, s + h, apex, dur).expect("valid");
            let (_, vm) = swing_point(a, b, s - h, apex, dur).expect("valid");
            let fd = (vp - vm) / (2.0 * h * dur);
            assert!((fd - acc).norm() < 1e-5 * (1.0 + acc.norm()), "s = {s}: {fd:?} vs {acc:?}");
        }
        assert_eq!(swing_acceleration(a, b, 0.0, apex, dur), Vector3::zeros());
        assert_eq!(swing_acceleration(a, b, 1.0, apex, dur), Vector3::zeros());
    }

    #[test]
    fn s_outside_the_unit_interval_clamps() {
        let a = Vector3::new(0.0, 0.0, 0.0);
        let b = Vector3::new(0.2, 0.0, 0.0);
        let (p, v) = swing_point(a, b, -0.3, 0.02, 0.5).expect("valid");
        assert_eq!((p, v), (a, Vector3::zeros()));
        let (p, v) = swing_point(a, b, 1.7, 0.02, 0.5).expect("valid");
        assert!((p - b).norm() < 1e-15);
        assert_eq!(v, Vector3::zeros());
    }

    #[test]
    fn bad_inputs_are_errors_not_nans() {
        let a = Vector3::zeros();
        let b = Vector3::new(0.2, 0.0, 0.0);
        assert!(swing_point(a, b, f64::NAN, 0.02, 0.5).is_err());
        assert!(swing_point(a, b, 0.5, -0.01, 0.5).is_err());
        assert!(swing_point(a, b, 0.5, 0.02, 0.0).is_err());
        assert!(swing_point(a, b, 0.5, 0.02, f64::INFINITY).is_err());
        assert!(swing_point(Vector3::new(f64::NAN, 0.0, 0.0), b, 0.5, 0.02, 0.5).is_err());
        let huge = Vector3::new(f64::MAX, 0.0, 0.0);
        assert!(swing_point(huge, -huge, 0.5, 0.02, 0.5).is_err());
    }
}
