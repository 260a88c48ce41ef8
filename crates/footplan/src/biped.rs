//! The ideal biped (seed sections 3-5): the fictitious ZMP foot of each four-feet stance and its
//! kinematic limits.

use nalgebra::Vector2;

use crate::leg::{GaitKind, Leg};
use crate::params::KinematicBox;

/// 2-D cross product `a.x * b.y - a.y * b.x`.
pub(crate) fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Relative threshold under which two diagonals count as parallel: `|a x b| <= EPS |a| |b|`.
const PARALLEL_EPS: f64 = 1e-9;

/// Crossing of the diagonals LH-RF and RH-LF (seed Figure 2), m; feet indexed by [`Leg::index`].
///
/// Solves `LH + t (RF - LH) = RH + u (LF - RH)`:
/// `t = ((RH - LH) x (LF - RH)) / ((RF - LH) x (LF - RH))`.
/// `None` when a diagonal has zero length, the diagonals are parallel
/// (`|a x b| <= 1e-9 |a| |b|`), or an input is not finite. The lines, not the segments, are
/// crossed.
pub fn diagonal_crossing(feet: &[Vector2<f64>; 4]) -> Option<Vector2<f64>> {
    if feet.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
        return None;
    }
    let lh = feet[Leg::LH.index()];
    let rf = feet[Leg::RF.index()];
    let rh = feet[Leg::RH.index()];
    let lf = feet[Leg::LF.index()];
    let a = rf - lh;
    let b = lf - rh;
    let (na, nb) = (a.norm(), b.norm());
    let den = cross(&a, &b);
    if na == 0.0 || nb == 0.0 || den.abs() <= PARALLEL_EPS * na * nb {
        return None;
    }
    let t = cross(&(rh - lh), &b) / den;
    let p = lh + a * t;
    (p.x.is_finite() && p.y.is_finite()).then_some(p)
}

/// Support centroid, the mean of the four feet, m: `(LF + LH + RF + RH) / 4`.
pub fn centroid(feet: &[Vector2<f64>; 4]) -> Vector2<f64> {
    feet.iter().fold(Vector2::zeros(), |acc, p| acc + p) / 4.0
}

/// Centre of the fictitious ZMP foot of a four-feet stance, m.
///
/// Trot: the crossing of the diagonals ([`diagonal_crossing`], seed section 4); it lies on both
/// two-feet support lines, so the ZMP can slide along the standing diagonal during a swing.
/// Walk: the centroid ([`centroid`]); the seed (section 5) allows any point of the support polygon
/// and takes a centred one for a smooth ZMP, and the mean of the feet is the choice here because it
/// is linear in each foot (which the walk foot replacement uses). `None` only for a degenerate trot
/// stance.
pub fn support_point(kind: GaitKind, feet: &[Vector2<f64>; 4]) -> Option<Vector2<f64>> {
    match kind {
        GaitKind::Trot => diagonal_crossing(feet),
        GaitKind::Walk => {
            let c = centroid(feet);
            (c.x.is_finite() && c.y.is_finite()).then_some(c)
        }
    }
}

/// Kinematic limits of the fictitious foot relative to the previous one, m (seed Figure 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BipedLimits {
    /// Largest forward move: the feet's F.
    pub forward: f64,
    /// Largest backward move: the feet's B.
    pub backward: f64,
    /// Lateral range L = (I + O) / 2 (seed section 3).
    pub lateral: f64,
}

/// Translates a foot box to the ideal biped: forward and backward are kept, `L = (I + O) / 2`.
pub fn biped_limits(kin: &KinematicBox) -> BipedLimits {
    BipedLimits { forward: kin.forward, backward: kin.backward, lateral: 0.5 * (kin.inside + kin.outside) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(c: f64, b: f64) -> [Vector2<f64>; 4] {
        [Vector2::new(c, b), Vector2::new(0.0, b), Vector2::new(c, -b), Vector2::new(0.0, -b)]
    }

    #[test]
    fn crossing_of_a_rectangle_is_its_centre() {
        for (c, b, ox, oy) in [(0.9303, 0.259394, 0.0, 0.0), (0.74, 0.2, 3.0, -1.5)] {
            let mut f = rect(c, b);
            for p in f.iter_mut() {
                *p += Vector2::new(ox, oy);
            }
            let x = diagonal_crossing(&f).expect("rectangle diagonals cross");
            assert!((x - Vector2::new(ox + c / 2.0, oy)).norm() < 1e-14);
            assert!((centroid(&f) - x).norm() < 1e-14);
        }
    }

    #[test]
    fn crossing_of_a_sheared_stance_matches_the_line_equations() {
        // LH and RF moved by d: the crossing lies on the RH-LF line (y = -b + 2b x / c) and on the
        // moved LH-RF line (y - b = -2b (x - d) / c). Solving by hand: x = (c + d) / 2,
        // y = -b + b (c + d) / c = b d / c.
        let (c, b, d) = (0.8, 0.2, 0.1);
        let mut f = rect(c, b);
        f[Leg::LH.index()].x += d;
        f[Leg::RF.index()].x += d;
        let x = diagonal_crossing(&f).expect("crossing");
        assert!((x.x - (c + d) / 2.0).abs() < 1e-14);
        assert!((x.y - b * d / c).abs() < 1e-14);
    }

    #[test]
    fn parallel_or_degenerate_diagonals_give_none() {
        let z = Vector2::zeros();
        assert_eq!(diagonal_crossing(&[z; 4]), None);
        // all feet on one line: diagonals parallel
        let line = [Vector2::new(3.0, 0.0), Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.0), Vector2::new(1.0, 0.0)];
        assert_eq!(diagonal_crossing(&line), None);
        let mut nan = rect(1.0, 0.2);
        nan[0].x = f64::NAN;
        assert_eq!(diagonal_crossing(&nan), None);
        assert_eq!(support_point(GaitKind::Walk, &nan), None);
    }

    #[test]
    fn biped_lateral_limit_is_mean_of_inside_and_outside() {
        let l = biped_limits(&KinematicBox { forward: 0.2, backward: 0.1, inside: 0.02, outside: 0.08 });
        assert_eq!(l.forward, 0.2);
        assert_eq!(l.backward, 0.1);
        assert!((l.lateral - 0.05).abs() < 1e-15);
    }
}
