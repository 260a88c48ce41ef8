//! Per-leg stance and swing bookkeeping: where each foot is sent, world frame.
//!
//! - A planned stance foot stands where it last touched the ground in this stance (held there when
//!   it bounces off: sent to its foothold it would be pulled toward it at every bounce and slide
//!   the landing error); before its first touchdown it goes to its planned foothold.
//! - A swing foot follows the planner's profile. With `swing_from_measured` the offset
//!   `o = p_measured − p_planned` at lift-off is added with the weight `1 − h(s)` of the profile's
//!   horizontal blend `h(s) = 3 s² − 2 s³`, so the swing starts where the foot stood.
//! - With `early_touchdown`, a swing foot found on the ground in the second half of its swing stops
//!   where it landed (its height still follows the profile, its horizontal task velocity is 0) and
//!   stands there when its stance begins.

use crate::feedback::Measurement;
use crate::frame::FrameMap;
use crate::options::ControlOptions;

/// The lift-off offset's weight `1 − h(s)` in a swing target, `elapsed` s into a swing of
/// `swing_time` s (`s = elapsed / swing_time` clamped to [0, 1]), and its rate `−h'(s) / T`, 1/s;
/// (0, 0) when `on` is false.
pub fn liftoff_weight(on: bool, elapsed: f64, swing_time: f64) -> (f64, f64) {
    if !on {
        return (0.0, 0.0);
    }
    let s = (elapsed / swing_time).clamp(0.0, 1.0);
    (1.0 - s * s * (3.0 - 2.0 * s), -6.0 * s * (1.0 - s) / swing_time)
}

/// The feet's targets of one tick, world frame, LEGS order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootTargets {
    /// Foot sphere centres, m.
    pub pos: [[f64; 3]; 4],
    /// Task velocities, m/s (0 for a stance foot, and horizontally for a foot landed early).
    pub vel: [[f64; 3]; 4],
    /// Task accelerations, m/s²: the swing profile's (0 for a stance foot, and horizontally for
    /// a foot landed early; the lift-off offset's blend adds none).
    pub acc: [[f64; 3]; 4],
}

/// Per-leg state between ticks.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegTracker {
    prev_contact: [bool; 4],
    /// Per leg: lift-off time (s) and offset measured − planned foot (m).
    liftoff: [(f64, [f64; 3]); 4],
    /// Per leg: where the foot last stood in its current planned stance; None before touchdown.
    stood: [Option<[f64; 3]>; 4],
    /// Per leg: where a swing foot touched the ground early (second half of its swing).
    early: [Option<[f64; 3]>; 4],
}

impl LegTracker {
    /// All four feet down at the start (each swing's duration comes with the planner's references).
    pub fn new() -> LegTracker {
        LegTracker { prev_contact: [true; 4], liftoff: [(0.0, [0.0; 3]); 4], stood: [None; 4], early: [None; 4] }
    }

    /// Updates with the planner's references `r` (planner frame) and the measurement `m`;
    /// returns the feet's targets (module docs).
    pub fn update(
        &mut self,
        r: &quadgait_planner::Reference,
        m: &Measurement,
        map: &FrameMap,
        opts: &ControlOptions,
    ) -> FootTargets {
        for leg in 0..4 {
            if !r.contact[leg] && self.prev_contact[leg] {
                let p = map.foot(r.feet[leg]);
                self.liftoff[leg] = (m.time, std::array::from_fn(|k| m.feet[leg][k] - p[k]));
            }
        }
        self.prev_contact = r.contact;
        for leg in 0..4 {
            if r.contact[leg] {
                if m.foot_contact[leg] {
                    self.stood[leg] = Some(m.feet[leg]);
                } else if self.stood[leg].is_none() {
                    // Landed early in its swing: it stands there (not at its foothold) from the start.
                    self.stood[leg] = self.early[leg];
                }
                self.early[leg] = None;
            } else {
                self.stood[leg] = None;
                let s = (m.time - self.liftoff[leg].0) / r.swing_time;
                if opts.early_touchdown && self.early[leg].is_none() && m.foot_contact[leg] && s >= 0.5 {
                    self.early[leg] = Some(m.feet[leg]);
                }
            }
        }
        let blend: [(f64, f64); 4] = std::array::from_fn(|leg| {
            liftoff_weight(opts.swing_from_measured, m.time - self.liftoff[leg].0, r.swing_time)
        });
        let pos = std::array::from_fn(|leg| {
            let p = map.foot(r.feet[leg]);
            if r.contact[leg] {
                self.stood[leg].unwrap_or(p)
            } else {
                let (o, w) = (self.liftoff[leg].1, blend[leg].0);
                match self.early[leg] {
                    Some(e) => [e[0], e[1], p[2]],
                    None => std::array::from_fn(|k| p[k] + w * o[k]),
                }
            }
        });
        let vel = std::array::from_fn(|leg| {
            if r.contact[leg] {
                return [0.0; 3];
            }
            let (o, dw) = (self.liftoff[leg].1, blend[leg].1);
            std::array::from_fn(
                |k| if self.early[leg].is_some() && k < 2 { 0.0 } else { r.feet_vel[leg][k] + dw * o[k] },
            )
        });
        let acc = std::array::from_fn(|leg| {
            if r.contact[leg] {
                return [0.0; 3];
            }
            let a = r.feet_acc[leg];
            if self.early[leg].is_some() {
                [0.0, 0.0, a[2]]
            } else {
                a
            }
        });
        FootTargets { pos, vel, acc }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liftoff_offset_fades_smoothly_over_the_swing() {
        assert_eq!(liftoff_weight(false, 0.1, 0.5), (0.0, 0.0));
        assert_eq!(liftoff_weight(true, 0.0, 0.5), (1.0, 0.0));
        assert_eq!(liftoff_weight(true, 0.5, 0.5), (0.0, 0.0));
        let (w, dw) = liftoff_weight(true, 0.25, 0.5);
        assert!((w - 0.5).abs() < 1e-15 && (dw + 3.0).abs() < 1e-12, "{w} {dw}");
        // The rate is the derivative of the weight.
        let h = 1e-6;
        for t in [0.05, 0.2, 0.4] {
            let fd = (liftoff_weight(true, t + h, 0.5).0 - liftoff_weight(true, t - h, 0.5).0) / (2.0 * h);
            assert!((fd - liftoff_weight(true, t, 0.5).1).abs() < 1e-6, "t {t}");
        }
    }

    fn reference(contact: [bool; 4], feet: [[f64; 3]; 4]) -> quadgait_planner::Reference {
        quadgait_planner::Reference {
            t: 0.0,
            com: [0.44, 0.0, 0.5],
            com_vel: [0.0; 3],
            com_acc: [0.0; 3],
            zmp: [0.44, 0.0],
            zmp_center: [0.44, 0.0],
            feet,
            feet_vel: [[0.1, 0.0, 0.2]; 4],
            feet_acc: [[0.0, 0.0, -1.0]; 4],
            contact,
            swing_time: 0.5,
            gait: quadgait_planner::Gait::Trot,
            yaw: 0.0,
            yaw_rate: 0.0,
            attitude: [0.0; 2],
        }
    }

    const MAP: FrameMap = FrameMap { x0: 0.44, foot_radius: 0.03 };
    const FEET: [[f64; 3]; 4] = [[0.88, 0.26, 0.0], [0.0, 0.26, 0.0], [0.88, -0.26, 0.0], [0.0, -0.26, 0.0]];

    fn meas(time: f64, feet: [[f64; 3]; 4], contact: [bool; 4]) -> Measurement {
        Measurement { time, com: [0.0; 3], com_vel: [0.0; 3], feet, foot_contact: contact }
    }

    /// A stance foot is held where it stood, not at its planned foothold, even while it bounces.
    #[test]
    fn a_stance_foot_stays_where_it_stood() {
        let mut legs = LegTracker::new();
        let opts = ControlOptions::default();
        let r = reference([true; 4], FEET);
        let mut feet = FEET.map(|p| MAP.foot(p));
        feet[1][0] += 0.01; // stands 1 cm off its foothold
        let t = legs.update(&r, &meas(0.0, feet, [true; 4]), &MAP, &opts);
        assert_eq!(t.pos[1], feet[1]);
        assert_eq!(t.vel, [[0.0; 3]; 4]);
        // Bounces off the ground: held at the same place.
        let mut up = feet;
        up[1][2] += 0.002;
        let t = legs.update(&r, &meas(0.01, up, [true, false, true, true]), &MAP, &opts);
        assert_eq!(t.pos[1], feet[1]);
    }

    /// A swing foot that touches down in the second half of its swing stops there (horizontal
    /// velocity 0), and stands there when its stance begins; with the option off it is dragged on.
    #[test]
    fn an_early_touchdown_stops_the_swing_foot_where_it_landed() {
        for early_on in [true, false] {
            let opts = ControlOptions { early_touchdown: early_on, ..Default::default() };
            let mut legs = LegTracker::new();
            let feet = FEET.map(|p| MAP.foot(p));
            let _ = legs.update(&reference([true; 4], FEET), &meas(0.0, feet, [true; 4]), &MAP, &opts);
            let swing = [false, true, true, false];
            let mut planned = FEET;
            planned[0][0] += 0.05;
            let _ = legs.update(&reference(swing, planned), &meas(0.01, feet, swing), &MAP, &opts);
            // 0.3 s into the swing, LF is found on the ground 2 cm short.
            let mut landed = feet;
            landed[0][0] += 0.03;
            let t = legs.update(&reference(swing, planned), &meas(0.31, landed, [true; 4]), &MAP, &opts);
            if early_on {
                assert_eq!([t.pos[0][0], t.pos[0][1]], [landed[0][0], landed[0][1]]);
                assert_eq!([t.vel[0][0], t.vel[0][1]], [0.0, 0.0]);
                // Its stance begins in the air (bounced): it stands where it landed.
                let mut up = landed;
                up[0][2] += 0.003;
                let t =
                    legs.update(&reference([true; 4], planned), &meas(0.5, up, [false, true, true, true]), &MAP, &opts);
                assert_eq!(t.pos[0], landed[0]);
            } else {
                assert_eq!(t.pos[0][0], MAP.foot(planned[0])[0]);
                assert_eq!(t.vel[0][0], 0.1);
            }
        }
    }

    /// With `swing_from_measured` the swing starts at the measured foot and ends on the profile.
    #[test]
    fn swing_from_measured_starts_where_the_foot_stood() {
        let opts = ControlOptions { swing_from_measured: true, ..Default::default() };
        let mut legs = LegTracker::new();
        let mut feet = FEET.map(|p| MAP.foot(p));
        feet[0][0] -= 0.04;
        let _ = legs.update(&reference([true; 4], FEET), &meas(0.0, feet, [true; 4]), &MAP, &opts);
        let swing = [false, true, true, false];
        let t = legs.update(&reference(swing, FEET), &meas(0.01, feet, swing), &MAP, &opts);
        assert!((t.pos[0][0] - feet[0][0]).abs() < 1e-12, "{:?}", t.pos[0]);
        let t = legs.update(&reference(swing, FEET), &meas(0.51, feet, swing), &MAP, &opts);
        assert!((t.pos[0][0] - MAP.foot(FEET[0])[0]).abs() < 1e-12, "{:?}", t.pos[0]);
    }
}
