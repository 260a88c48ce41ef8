//! Kinematic box of a foot and the footplan parameters (seed sections 3 and 8).

use nalgebra::Vector2;

use crate::error::{finite, positive, FootplanError};
use crate::leg::{GaitKind, Leg};

/// Where a foot may land relative to its previous foothold (seed Figure 3: F, B, I, O), in m.
///
/// Feet do not rotate, so the axes are the world x (forward) and y (left). `inside` is toward the
/// body's sagittal plane, `outside` away from it: a left foot may move by
/// `dx in [-backward, forward]`, `dy in [-inside, outside]`; a right foot by
/// `dx in [-backward, forward]`, `dy in [-outside, inside]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicBox {
    /// F: largest forward (+x) move, m.
    pub forward: f64,
    /// B: largest backward (-x) move, m.
    pub backward: f64,
    /// I: largest move toward the sagittal plane, m.
    pub inside: f64,
    /// O: largest move away from the sagittal plane, m.
    pub outside: f64,
}

impl KinematicBox {
    /// Errors unless all four limits are finite and > 0.
    pub fn validate(&self) -> Result<(), FootplanError> {
        positive("kin.forward", self.forward)?;
        positive("kin.backward", self.backward)?;
        positive("kin.inside", self.inside)?;
        positive("kin.outside", self.outside)?;
        Ok(())
    }

    /// Bounds `(lo, hi)` of the displacement of `leg` from its previous foothold, m:
    /// `lo <= delta <= hi` component-wise.
    pub fn bounds(&self, leg: Leg) -> (Vector2<f64>, Vector2<f64>) {
        let (y_lo, y_hi) = if leg.is_left() { (-self.inside, self.outside) } else { (-self.outside, self.inside) };
        (Vector2::new(-self.backward, y_lo), Vector2::new(self.forward, y_hi))
    }

    /// True when displacement `delta` (m) of `leg` is inside its box, with slack `tol` (m).
    pub fn contains(&self, leg: Leg, delta: &Vector2<f64>, tol: f64) -> bool {
        let (lo, hi) = self.bounds(leg);
        (0..2).all(|i| delta[i] >= lo[i] - tol && delta[i] <= hi[i] + tol)
    }

    /// Largest `s` in (0, 1] with `s * delta` inside the box of `leg`:
    /// `s = min(1, hi_i / delta_i for delta_i > 0, lo_i / delta_i for delta_i < 0)`.
    /// A non-finite component is ignored, so the result is never NaN.
    pub fn max_scale(&self, leg: Leg, delta: &Vector2<f64>) -> f64 {
        let (lo, hi) = self.bounds(leg);
        let mut s: f64 = 1.0;
        for i in 0..2 {
            let d = delta[i];
            if d > 0.0 && d.is_finite() {
                s = s.min(hi[i] / d);
            } else if d < 0.0 && d.is_finite() {
                s = s.min(lo[i] / d);
            }
        }
        s
    }
}

/// Largest number of steps a plan may have (a 20 s trial needs well under 100).
pub const MAX_STEPS: usize = 100_000;

/// Everything that defines a nominal footplan (seed sections 3-5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootplanParams {
    /// Trot or walk.
    pub kind: GaitKind,
    /// disp_A: nominal step length along `heading_rad`, m (> 0).
    pub step_length: f64,
    /// phi: gait heading from the world x axis, rad (any finite value).
    pub heading_rad: f64,
    /// disp_C: distance between the front and hind feet of one side at rest, m (> 0).
    pub length: f64,
    /// disp_B: lateral distance from the body's middle to a foot centre, m (> 0).
    pub half_width: f64,
    /// Kinematic box of every foot.
    pub kin: KinematicBox,
    /// Number of steps (swing events) in the plan, at most [`MAX_STEPS`]; 0 gives a plan that
    /// holds the initial stance.
    pub steps: usize,
}

impl FootplanParams {
    /// Errors on a non-finite heading, or a non-finite or non-positive length
    /// (`step_length`, `length`, `half_width`, the four box limits), or more than [`MAX_STEPS`] steps.
    pub fn validate(&self) -> Result<(), FootplanError> {
        if self.steps > MAX_STEPS {
            return Err(FootplanError::InvalidParam {
                name: "steps",
                value: self.steps as f64,
                reason: "must be <= MAX_STEPS (100000)",
            });
        }
        positive("step_length", self.step_length)?;
        finite("heading_rad", self.heading_rad)?;
        positive("length", self.length)?;
        positive("half_width", self.half_width)?;
        self.kin.validate()?;
        Ok(())
    }

    /// Initial feet (seed section 4 table), indexed by [`Leg::index`]:
    /// LF = (C, +B), LH = (0, +B), RF = (C, -B), RH = (0, -B).
    pub fn initial_feet(&self) -> [Vector2<f64>; 4] {
        let (b, c) = (self.half_width, self.length);
        [Vector2::new(c, b), Vector2::new(0.0, b), Vector2::new(c, -b), Vector2::new(0.0, -b)]
    }

    /// Initial CoM ground projection (seed section 3): (C/2, 0), m.
    pub fn initial_com(&self) -> Vector2<f64> {
        Vector2::new(self.length / 2.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kin() -> KinematicBox {
        KinematicBox { forward: 0.2, backward: 0.1, inside: 0.03, outside: 0.07 }
    }

    #[test]
    fn outside_is_plus_y_for_left_and_minus_y_for_right() {
        let k = kin();
        let out_left = Vector2::new(0.0, 0.07);
        let out_right = Vector2::new(0.0, -0.07);
        assert!(k.contains(Leg::LF, &out_left, 0.0));
        assert!(!k.contains(Leg::RF, &out_left, 0.0)); // +0.07 is inside for a right foot (> I)
        assert!(k.contains(Leg::RH, &out_right, 0.0));
        assert!(!k.contains(Leg::LH, &out_right, 0.0));
    }

    #[test]
    fn max_scale_hits_the_binding_side() {
        let k = kin();
        // left foot, moving +y by 0.14: outside 0.07 binds -> 0.5
        assert!((k.max_scale(Leg::LH, &Vector2::new(0.0, 0.14)) - 0.5).abs() < 1e-15);
        // right foot, same move: inside 0.03 binds -> 0.03/0.14
        assert!((k.max_scale(Leg::RH, &Vector2::new(0.0, 0.14)) - 0.03 / 0.14).abs() < 1e-15);
        // backward 0.4 -> 0.25
        assert!((k.max_scale(Leg::LF, &Vector2::new(-0.4, 0.0)) - 0.25).abs() < 1e-15);
        // small moves are not scaled
        assert_eq!(k.max_scale(Leg::LF, &Vector2::new(0.01, -0.01)), 1.0);
    }

    #[test]
    fn validate_rejects_bad_values() {
        let good = FootplanParams {
            kind: GaitKind::Trot,
            step_length: 0.1,
            heading_rad: -2.0,
            length: 0.74,
            half_width: 0.2,
            kin: kin(),
            steps: 3,
        };
        assert!(good.validate().is_ok());
        let mut p = good;
        p.step_length = f64::NAN;
        assert!(p.validate().is_err());
        let mut p = good;
        p.heading_rad = f64::INFINITY;
        assert!(p.validate().is_err());
        let mut p = good;
        p.length = 0.0;
        assert!(p.validate().is_err());
        let mut p = good;
        p.half_width = -0.1;
        assert!(p.validate().is_err());
        let mut p = good;
        p.kin.inside = 0.0;
        assert!(p.validate().is_err());
        let mut p = good;
        p.kin.forward = -0.2;
        assert!(matches!(p.validate(), Err(FootplanError::InvalidParam { name: "kin.forward", .. })));
        let mut p = good;
        p.steps = 0; // a standing plan is allowed
        assert!(p.validate().is_ok());
        p.steps = usize::MAX;
        assert!(matches!(p.validate(), Err(FootplanError::InvalidParam { name: "steps", .. })));
    }
}
