//! Steering: a velocity command schedule turned into body orientations first, then footholds.
//!
//! The command is piecewise constant in the body frame: forward `vx`, lateral `vy` (m/s) and yaw
//! rate `ω` (rad/s). Following the biped IS-MPC, orientations come first: the body's yaw is the
//! integral of the (cut) yaw rate while the gait steps, `θ(t) = ∫ ω`, so every step's orientation is
//! known before any position is chosen and the ZMP and kinematic constraints stay linear. Then each
//! step's footholds are planned from where the feet stand:
//! - each moving leg lands at `p + R(θ(t_mid)) h_leg`, `h_leg` its corner of the stance rectangle,
//!   where `p` is the body's position predicted to `t_mid = t_k + T_sw + (n − 1) T / 2` (`n` = 2 step
//!   groups in a trot, 4 in a walk): half a step period after the touchdown for a trot, which is
//!   where the seed's trot puts its feet around the stance's support point (a placement half a swing
//!   later, the middle of the feet's next stance, measured worse: the diagonal trot at 0.125 m/s
//!   then fell after 53 foot replacements, docs/measurements.md);
//! - the prediction starts from the feet the last step put down: the body stood at
//!   `p_{k−1} = foot − R(θ(t_mid,k−1)) h_leg` (their mean) at `t_mid,k−1`, so
//!   `p = p_{k−1} + ∫ R(θ) v dt` from there to `t_mid` (after a stand, from the stance's centroid
//!   at the step's start); a steady gait is then reached from the second step on;
//! - the move is cut (keeping its direction) to the leg's kinematic box read in the body frame of
//!   the step and to `max_step_length`.
//!
//! In a steady gait this puts the feet of consecutive steps half a cycle apart around the body, and
//! the first step after a stand comes out about half as long as the later ones (the seed's dummy
//! step). A turn in place only rotates the footholds about the anchor. A `stand` segment finishes
//! the cycle: the steps from its start bring every leg once to the rest rectangle of one pose, and
//! the four feet stand until the next moving segment starts the gait again from its first legs.
//! A change of gait (walk <-> trot) takes effect at the next step, after the four-feet phase that
//! ends the current one: no stop.
//!
//! A command the gait cannot realize is cut: the whole twist is scaled down so that no foot moves
//! more than `max_step_length` per cycle (the foot's travel `n T |v + ω ẑ × h_leg|`) and the body
//! yaws at most [`MAX_YAW_STEP`] per step.

use nalgebra::{Matrix2, Vector2};
use quadgait_footplan as fp;

use crate::{Gait, PlannerError};

/// Largest body yaw change per step, rad (π/8, the humanoid IS-MPC's bound).
pub const MAX_YAW_STEP: f64 = std::f64::consts::FRAC_PI_8;

/// Relative margin over `gait.max_step_length` within which a command is not cut (1e-6: a
/// command written at the cap to six decimals exceeds it by rounding alone; the step it gives is
/// then at most 1 ppm longer than the cap).
pub const CUT_TOLERANCE: f64 = 1e-6;

/// One segment of the command schedule, body frame, from `at` until the next segment's `at`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandSegment {
    /// s.
    pub at: f64,
    pub gait: Gait,
    /// m/s, forward.
    pub vx: f64,
    /// m/s, to the left.
    pub vy: f64,
    /// rad/s, counter-clockwise.
    pub yaw_rate: f64,
}

/// A segment whose command the gait could not realize, and what it was cut to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandCut {
    /// Index of the segment in the schedule.
    pub segment: usize,
    /// The segment as commanded.
    pub commanded: CommandSegment,
    /// The factor its twist was scaled by, in (0, 1).
    pub scale: f64,
    /// What limited it.
    pub reason: &'static str,
}

/// Step period and swing (s) and longest foot move (m) of each gait of a schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitTiming {
    /// Trot: step period, swing.
    pub trot: (f64, f64),
    /// Walk: step period, swing.
    pub walk: (f64, f64),
    /// Longest foot move of a step, m: trot, walk.
    pub max_step: (f64, f64),
    /// Shortest step period a segment may choose, s: trot, walk (equal to the step period: every
    /// segment steps at the gait's period).
    pub min_step: (f64, f64),
    /// The MPC's sampling period, s: a period the speed rule chooses, and its swing, are whole
    /// numbers of it (the ZMP constraints hold at the samples; a phase ending between two lets the
    /// ZMP leave its square there). 0: no rounding.
    pub tick: f64,
}

impl GaitTiming {
    /// (step period, swing) of `gait`, s.
    pub fn of(&self, gait: Gait) -> (f64, f64) {
        match gait {
            Gait::Walk => self.walk,
            _ => self.trot,
        }
    }

    /// Longest foot move of a step of `gait`, m.
    pub fn max_step_of(&self, gait: Gait) -> f64 {
        match gait {
            Gait::Walk => self.max_step.1,
            _ => self.max_step.0,
        }
    }

    /// Shortest step period of `gait`, s.
    pub fn min_step_of(&self, gait: Gait) -> f64 {
        match gait {
            Gait::Walk => self.min_step.1,
            _ => self.min_step.0,
        }
    }

    /// (step period, swing) of `gait` for a foot velocity of `foot_speed` m/s: the longest period
    /// `T` in [min step, step period] whose step `n T foot_speed` (`n` steps a cycle) stays within
    /// the longest step, and the swing scaled with it (`swing T / step period`), s; both on the
    /// [`GaitTiming::tick`] grid when it is set.
    pub fn for_speed(&self, gait: Gait, foot_speed: f64) -> (f64, f64) {
        let (step, swing) = self.of(gait);
        let reach = self.max_step_of(gait) / (group_count(gait) as f64 * foot_speed);
        let min = self.min_step_of(gait).min(step);
        let mut t = if reach.is_finite() && reach < step { reach.max(min) } else { step };
        if t == step {
            return (step, swing);
        }
        let q = self.tick;
        if q > 0.0 {
            // Down to the sample grid (the step stays within reach), not below the shortest period.
            t = ((t / q + 1e-9).floor() * q).max((min / q - 1e-9).ceil() * q).min(step);
            if t == step {
                return (step, swing);
            }
            return (t, ((swing * t / step / q).round() * q).clamp(q, t));
        }
        (t, swing * t / step)
    }
}

/// The schedule as the gait realizes it: cut segments and when the body starts to move.
#[derive(Debug, Clone, PartialEq)]
pub struct Steering {
    /// The segments after the cut (stand segments carry zero twist).
    pub segments: Vec<CommandSegment>,
    /// The cuts made (empty when the gait realizes every segment).
    pub cuts: Vec<CommandCut>,
    /// The first moving segment's gait (trot or walk).
    pub gait: Gait,
    /// When the first step starts (the first moving segment plus the initial stance), s: the body
    /// moves from then on, as the realized segments command.
    pub start: f64,
    /// The step timing of each gait.
    pub timing: GaitTiming,
    /// (step period, swing) of each segment, s ([`GaitTiming::for_speed`]; stand segments the
    /// trot's).
    pub segment_timing: Vec<(f64, f64)>,
    /// Largest change of the body-frame velocity (vx, vy), m/s²: a moving segment ramps to its
    /// velocity from the previous segment's at this rate (infinite: a step change). A stand
    /// segment stops at once (its closing steps go to the rest pose).
    pub max_acceleration: f64,
    /// The order every walk of the schedule steps in; None (the default): each walk picks it when
    /// it starts, [`fp::WalkOrder::Mirrored`] when its segment moves to the right (body-frame
    /// `vy < 0`), else the seed's ([`walk_order_for`]).
    pub walk_order: Option<fp::WalkOrder>,
}

/// The walk order a walk starting on `seg` steps in (with no order imposed): the seed's order is
/// chiral, so a walk to the right in it is not the mirror image of the walk to the left, and a
/// fast one realizes on one side what it does not on the other (docs/measurements.md, The walk's
/// order). A walk to the right steps the mirrored order: the mirror image of a walk to the left.
pub fn walk_order_for(seg: &CommandSegment) -> fp::WalkOrder {
    if seg.vy < 0.0 {
        fp::WalkOrder::Mirrored
    } else {
        fp::WalkOrder::Seed
    }
}

/// Hip offset of `leg` from the centre of the stance rectangle, m.
pub fn hip_offset(leg: fp::Leg, length: f64, half_width: f64) -> Vector2<f64> {
    let x = if leg.is_front() { length / 2.0 } else { -length / 2.0 };
    let y = if leg.is_left() { half_width } else { -half_width };
    Vector2::new(x, y)
}

fn rot(theta: f64) -> Matrix2<f64> {
    let (s, c) = theta.sin_cos();
    Matrix2::new(c, -s, s, c)
}

fn invalid(value: f64, reason: &'static str) -> PlannerError {
    PlannerError::InvalidConfig { name: "commands", value, reason }
}

impl Steering {
    /// The realized schedule of `segments` for gaits of `timing` (steps of at most its
    /// `max_step`) starting after `initial_stance` s of four-feet stance, a stance of `length` ×
    /// `2 half_width` m.
    pub fn new(
        segments: &[CommandSegment],
        initial_stance: f64,
        timing: GaitTiming,
        length: f64,
        half_width: f64,
    ) -> Result<Steering, PlannerError> {
        let first = segments.first().ok_or(invalid(0.0, "the schedule needs at least one segment"))?;
        if first.at != 0.0 {
            return Err(invalid(first.at, "the first segment must start at 0 s"));
        }
        for w in segments.windows(2) {
            if w[1].at <= w[0].at || !w[1].at.is_finite() {
                return Err(invalid(w[1].at, "segment times must increase strictly"));
            }
        }
        for s in segments {
            if ![s.at, s.vx, s.vy, s.yaw_rate].iter().all(|v| v.is_finite()) {
                return Err(invalid(s.at, "a segment has a non-finite value"));
            }
        }
        let Some(m0) = (0..segments.len()).find(|&i| segments[i].gait != Gait::Stand) else {
            return Err(invalid(0.0, "the schedule never steps (every segment is stand)"));
        };
        let gait = segments[m0].gait;
        for (step, swing) in [timing.trot, timing.walk] {
            if !(step.is_finite() && swing > 0.0 && step >= swing) {
                return Err(invalid(step, "a gait needs swing > 0 and step time >= swing"));
            }
        }
        let hips: Vec<Vector2<f64>> = fp::Leg::ALL.iter().map(|&l| hip_offset(l, length, half_width)).collect();
        let mut cuts = Vec::new();
        let mut segment_timing = Vec::with_capacity(segments.len());
        let realized = segments
            .iter()
            .enumerate()
            .map(|(i, s)| {
                if s.gait == Gait::Stand {
                    segment_timing.push(timing.of(Gait::Trot));
                    return CommandSegment { vx: 0.0, vy: 0.0, yaw_rate: 0.0, ..*s };
                }
                let foot_speed = hips
                    .iter()
                    .map(|h| Vector2::new(s.vx - s.yaw_rate * h.y, s.vy + s.yaw_rate * h.x).norm())
                    .fold(0.0, f64::max);
                let (step_time, swing) = timing.for_speed(s.gait, foot_speed);
                segment_timing.push((step_time, swing));
                let max_step_length = timing.max_step_of(s.gait);
                let travel = foot_speed * group_count(s.gait) as f64 * step_time;
                let mut scale: f64 = 1.0;
                let mut reason = "";
                // A command at the cap, written to a few decimals, may exceed it by rounding alone
                // (0.35, 0.606218 is 0.7000001 m/s): within CUT_TOLERANCE it is not cut.
                if travel > max_step_length * (1.0 + CUT_TOLERANCE) {
                    scale = max_step_length / travel;
                    reason = "a foot would step farther than gait.max_step_length per cycle";
                }
                let yaw_step = s.yaw_rate.abs() * step_time;
                if yaw_step * scale > MAX_YAW_STEP {
                    scale = MAX_YAW_STEP / yaw_step;
                    reason = "the body would yaw more than 22.5 deg per step";
                }
                if scale < 1.0 {
                    cuts.push(CommandCut { segment: i, commanded: *s, scale, reason });
                }
                CommandSegment { vx: s.vx * scale, vy: s.vy * scale, yaw_rate: s.yaw_rate * scale, ..*s }
            })
            .collect();
        let start = segments[m0].at + initial_stance;
        Ok(Steering {
            segments: realized,
            cuts,
            gait,
            start,
            timing,
            segment_timing,
            max_acceleration: f64::INFINITY,
            walk_order: None,
        })
    }

    /// This schedule with every walk in `order` (None: each walk by [`walk_order_for`]).
    pub fn with_walk_order(mut self, order: Option<fp::WalkOrder>) -> Steering {
        self.walk_order = order;
        self
    }

    /// This schedule with its moving segments ramped at `max_acceleration` m/s² (> 0; infinite:
    /// none).
    pub fn with_max_acceleration(mut self, max_acceleration: f64) -> Result<Steering, PlannerError> {
        if max_acceleration.is_nan() || max_acceleration <= 0.0 {
            return Err(invalid(max_acceleration, "max_acceleration must be > 0"));
        }
        self.max_acceleration = max_acceleration;
        Ok(self)
    }

    /// Index of the realized segment in force at `t` (s).
    pub fn index_at(&self, t: f64) -> usize {
        self.segments.iter().rposition(|s| s.at <= t).unwrap_or(0)
    }

    /// The realized segment in force at `t` (s).
    pub fn segment_at(&self, t: f64) -> &CommandSegment {
        &self.segments[self.index_at(t)]
    }

    /// Body yaw at `t`, rad: the realized yaw rate integrated from [`Steering::start`] (0 before;
    /// stand segments do not turn).
    pub fn yaw_at(&self, t: f64) -> f64 {
        let mut yaw = 0.0;
        for (i, s) in self.segments.iter().enumerate() {
            let end = self.segments.get(i + 1).map_or(f64::INFINITY, |n| n.at);
            let (lo, hi) = (s.at.max(self.start), end.min(t));
            if hi > lo {
                yaw += s.yaw_rate * (hi - lo);
            }
        }
        yaw
    }

    /// Body yaw rate at `t`, rad/s.
    pub fn yaw_rate_at(&self, t: f64) -> f64 {
        if t >= self.start {
            self.segment_at(t).yaw_rate
        } else {
            0.0
        }
    }

    /// Body velocity at `t` in the world frame, m/s: `R(θ(t)) v(t)` from the start on, else 0,
    /// `v` the body-frame velocity of [`Steering::body_velocity`] ramped from the start.
    pub fn velocity_at(&self, t: f64) -> Vector2<f64> {
        if t >= self.start {
            rot(self.yaw_at(t)) * self.body_velocity(t, self.start)
        } else {
            Vector2::zeros()
        }
    }

    /// Body-frame velocity (vx, vy) at `t`, m/s: segment `i`'s, reached from the previous
    /// segment's velocity (zero after a stand or before the first segment) at
    /// [`Steering::max_acceleration`] from `max(at_i, from)` on.
    pub fn body_velocity(&self, t: f64, from: f64) -> Vector2<f64> {
        let i = self.index_at(t);
        let seg = &self.segments[i];
        let target = Vector2::new(seg.vx, seg.vy);
        let Some(prev) = self.ramp_from(i) else { return target };
        let dv = target - prev;
        let elapsed = t - seg.at.max(from);
        let reach = dv.norm() / self.max_acceleration;
        if elapsed >= reach || reach == 0.0 {
            target
        } else {
            prev + dv * (elapsed.max(0.0) / reach)
        }
    }

    /// How long segment `i` ramps to its velocity, s (0 without a ramp).
    pub fn ramp_time(&self, i: usize) -> f64 {
        match (self.segments.get(i), self.ramp_from(i)) {
            (Some(seg), Some(prev)) => (Vector2::new(seg.vx, seg.vy) - prev).norm() / self.max_acceleration,
            _ => 0.0,
        }
    }

    /// `∫_{t0}^{t1} R(θ) v dt`, m (midpoint rule on 10 ms intervals).
    pub fn travel(&self, t0: f64, t1: f64) -> Vector2<f64> {
        if t1 <= t0 {
            return Vector2::zeros();
        }
        let n = ((t1 - t0) / 0.01).ceil().max(1.0) as usize;
        let h = (t1 - t0) / n as f64;
        (0..n).map(|i| self.velocity_at(t0 + (i as f64 + 0.5) * h) * h).sum()
    }

    /// The body-frame velocity segment `i` ramps from, m/s: the previous moving segment's, zero
    /// after a stand or at the start; None when it does not ramp (a stand, no acceleration limit).
    fn ramp_from(&self, i: usize) -> Option<Vector2<f64>> {
        let seg = self.segments.get(i)?;
        if seg.gait == Gait::Stand || self.max_acceleration.is_infinite() {
            return None;
        }
        Some(match i.checked_sub(1).map(|k| &self.segments[k]) {
            Some(p) if p.gait != Gait::Stand => Vector2::new(p.vx, p.vy),
            _ => Vector2::zeros(),
        })
    }

    /// (step period, swing) of a step of `gait` in segment `i`, s: the segment's own when it steps
    /// `gait`, else the gait's period.
    pub fn timing_in(&self, i: usize, gait: Gait) -> (f64, f64) {
        match self.segments.get(i) {
            Some(seg) if seg.gait == gait => self.segment_timing[i],
            _ => self.timing.of(gait),
        }
    }

    /// Whether the realized schedule ever turns.
    pub fn turns(&self) -> bool {
        self.segments.iter().any(|s| s.yaw_rate != 0.0)
    }
}

/// Step groups in a cycle: 2 in a trot (diagonal pairs), 4 in a walk.
pub fn group_count(gait: Gait) -> usize {
    match gait {
        Gait::Walk => 4,
        _ => 2,
    }
}

/// The steps of a steered plan from the `initial` stance (planner frame), from
/// [`Steering::start`] until `until` (s): moving segments step with their gait's legs and timing,
/// a stand segment gets one closing step per group of the gait that was stepping, to the rest
/// rectangle of the pose the body has when the stand begins, and the gait starts again (from its
/// first legs) with the next moving segment.
pub fn plan_steps(
    steering: &Steering,
    initial: [Vector2<f64>; 4],
    kin: &fp::KinematicBox,
    length: f64,
    half_width: f64,
    until: f64,
) -> Vec<fp::Step> {
    let mut stance = initial;
    let mut steps: Vec<fp::Step> = Vec::new();
    let mut t = steering.start;
    // The gait stepping, and how many steps it has taken since it started,
    // ... at which (step period, swing), and in which walk order.
    let mut current: Option<(Gait, usize, (f64, f64), fp::WalkOrder)> = None;
    // The stand segment whose closing steps are planned.
    let mut closed: Option<usize> = None;
    // Where and when the body stood by the feet of the last step (None: at the start, after a stand).
    let mut last: Option<(Vector2<f64>, f64)> = None;
    while t < until {
        let i = steering.index_at(t + 1e-9);
        let seg = &steering.segments[i];
        let stand = seg.gait == Gait::Stand;
        let (gait, count, order) = match (stand, current) {
            (true, Some((g, n, timing, order))) if closed != Some(i) && n >= 1 => {
                closed = Some(i);
                // One closing step per group, to the rest rectangle of the pose at the stand's start,
                // at the timing the gait stepped with.
                let (step_time, _) = timing;
                let groups = group_count(g);
                let (p0, t0) = last.unwrap_or((stance.iter().sum::<Vector2<f64>>() / 4.0, t));
                let p = p0 + steering.travel(t0, seg.at.max(t0));
                let yaw = steering.yaw_at(seg.at);
                for c in 0..groups {
                    let dims = (length, half_width);
                    push_step(&mut steps, &mut stance, (g, timing, order), n + c, t, (p, yaw), kin, dims, steering);
                    t += step_time;
                }
                current = None;
                last = None;
                continue;
            }
            (true, _) => {
                // Standing: wait for the next moving segment.
                match steering.segments[i + 1..].iter().find(|s| s.gait != Gait::Stand) {
                    Some(next) => {
                        t = t.max(next.at);
                        continue;
                    }
                    None => break,
                }
            }
            (false, Some((g, n, _, order))) if g == seg.gait => (g, n, order),
            (false, _) => (seg.gait, 0, steering.walk_order.unwrap_or_else(|| walk_order_for(seg))),
        };
        let timing = steering.timing_in(i, gait);
        let (step_time, swing) = timing;
        let groups = group_count(gait) as f64;
        let t_mid = t + swing + (groups - 1.0) / 2.0 * step_time;
        let (p0, t0) = last.unwrap_or((stance.iter().sum::<Vector2<f64>>() / 4.0, t));
        let pose = (p0 + steering.travel(t0, t_mid), steering.yaw_at(t_mid));
        push_step(&mut steps, &mut stance, (gait, timing, order), count, t, pose, kin, (length, half_width), steering);
        // Where the body stands by the feet just put down (their landing may have been cut).
        let moved = &steps[steps.len() - 1].moving;
        let r = rot(pose.1);
        let p = moved.iter().map(|l| stance[l.index()] - r * hip_offset(*l, length, half_width)).sum::<Vector2<f64>>()
            / moved.len() as f64;
        last = Some((p, t_mid));
        current = Some((gait, count + 1, timing, order));
        t += step_time;
    }
    steps
}

/// Appends the step that starts at `t`, the `count`-th of `gait` (a walk in `order`), its moving
/// legs landing on the rectangle of `pose` (centre m, yaw rad), cut to the kinematic box read in
/// the body frame at `t` and to the gait's longest step; `timing` is its (step period, swing), s.
#[allow(clippy::too_many_arguments)]
fn push_step(
    steps: &mut Vec<fp::Step>,
    stance: &mut [Vector2<f64>; 4],
    (gait, timing, order): (Gait, (f64, f64), fp::WalkOrder),
    count: usize,
    t: f64,
    pose: (Vector2<f64>, f64),
    kin: &fp::KinematicBox,
    (length, half_width): (f64, f64),
    steering: &Steering,
) {
    let max_step_length = steering.timing.max_step_of(gait);
    let kind = match gait {
        Gait::Walk => fp::GaitKind::Walk,
        _ => fp::GaitKind::Trot,
    };
    let (step_time, swing) = timing;
    let moving = match kind {
        fp::GaitKind::Walk => order.moving_legs(count),
        fp::GaitKind::Trot => kind.moving_legs(count),
    }
    .to_vec();
    let r_step = rot(steering.yaw_at(t));
    let before = *stance;
    let mut displacement = Vector2::zeros();
    for &leg in &moving {
        let i = leg.index();
        let target = pose.0 + rot(pose.1) * hip_offset(leg, length, half_width);
        let d = target - stance[i];
        let mut s = kin.max_scale(leg, &(r_step.transpose() * d)).min(1.0);
        if d.norm() * s > max_step_length {
            s = max_step_length / d.norm();
        }
        stance[i] += d * s;
        displacement = d * s;
    }
    let v = steering.velocity_at(t);
    let heading = if v.norm() > 1e-9 { v.y.atan2(v.x) } else { pose.1 };
    steps.push(fp::Step {
        index: steps.len(),
        moving,
        feet_before: before,
        feet_after: *stance,
        displacement,
        scale: 1.0,
        dummy: count == 0,
        replaced: false,
        heading,
        yaw: steering.yaw_at(t),
        kind,
        start: t,
        swing,
        period: step_time,
        cut: None,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    const TIMING: GaitTiming =
        GaitTiming { trot: (0.8, 0.5), walk: (0.5, 0.35), max_step: (0.2, 0.15), min_step: (0.8, 0.5), tick: 0.0 };
    const KIN: fp::KinematicBox = fp::KinematicBox { forward: 0.5, backward: 0.5, inside: 0.4, outside: 0.4 };

    fn seg(at: f64, gait: Gait, vx: f64, vy: f64, deg: f64) -> CommandSegment {
        CommandSegment { at, gait, vx, vy, yaw_rate: deg.to_radians() }
    }

    fn steering(segs: &[CommandSegment]) -> Steering {
        Steering::new(segs, 0.5, TIMING, 0.88, 0.259).expect("schedule")
    }

    fn initial() -> [Vector2<f64>; 4] {
        [Vector2::new(0.88, 0.259), Vector2::new(0.0, 0.259), Vector2::new(0.88, -0.259), Vector2::new(0.0, -0.259)]
    }

    fn centre(f: &[Vector2<f64>; 4]) -> Vector2<f64> {
        f.iter().sum::<Vector2<f64>>() / 4.0
    }

    #[test]
    fn yaw_is_the_yaw_rate_integrated_while_the_gait_steps() {
        let s = steering(&[seg(0.0, Gait::Trot, 0.0, 0.0, 10.0), seg(5.5, Gait::Stand, 0.0, 0.0, 0.0)]);
        assert_eq!(s.start, 0.5);
        assert_eq!(s.yaw_at(0.4), 0.0);
        assert!((s.yaw_at(3.0) - 2.5 * 10f64.to_radians()).abs() < 1e-12);
        assert!((s.yaw_at(9.0) - 5.0 * 10f64.to_radians()).abs() < 1e-12);
        assert_eq!(s.yaw_rate_at(6.0), 0.0);
    }

    /// A turn faster than the legs can step is scaled down, and the cut is reported.
    #[test]
    fn an_unrealizable_turn_is_cut_to_the_step_length() {
        let s = steering(&[seg(0.0, Gait::Trot, 0.0, 0.0, 20.0)]);
        assert_eq!(s.cuts.len(), 1);
        let r = 0.44f64.hypot(0.259);
        let travel = 2.0 * 0.8 * s.segments[0].yaw_rate * r;
        assert!((travel - 0.2).abs() < 1e-12, "{travel}");
        assert!(steering(&[seg(0.0, Gait::Trot, 0.05, 0.0, 5.0)]).cuts.is_empty());
        assert!(Steering::new(&[seg(0.0, Gait::Stand, 0.0, 0.0, 0.0)], 0.5, TIMING, 0.88, 0.259).is_err());
        assert!(Steering::new(&[seg(1.0, Gait::Trot, 0.0, 0.0, 0.0)], 0.5, TIMING, 0.88, 0.259).is_err());
    }

    /// Regression: a command written at the speed cap to six decimals was reported cut, "scaled by
    /// 1.000"; within `CUT_TOLERANCE` of the cap it is walked as given, beyond it cut.
    #[test]
    fn a_command_at_the_cap_but_for_rounding_is_not_cut() {
        let cap = 0.2 / (2.0 * 0.8);
        assert!(steering(&[seg(0.0, Gait::Trot, cap * (1.0 + 1e-7), 0.0, 0.0)]).cuts.is_empty());
        let over = steering(&[seg(0.0, Gait::Trot, cap * (1.0 + 1e-4), 0.0, 0.0)]);
        assert_eq!(over.cuts.len(), 1);
        assert!((over.segments[0].vx - cap).abs() < 1e-12, "{}", over.segments[0].vx);
    }

    /// Straight ahead, the steady trot steps a full `2 v T` per foot and the first step is shorter;
    /// a turn in place keeps the stance's centre and rotates the rectangle; a stop ends on the rest
    /// rectangle.
    #[test]
    fn footholds_follow_the_command_and_a_stop_ends_on_the_rest_rectangle() {
        let v = 0.1;
        let s = steering(&[seg(0.0, Gait::Trot, v, 0.0, 0.0)]);
        let steps = plan_steps(&s, initial(), &KIN, 0.88, 0.259, 10.0);
        let d0 = steps[0].displacement.norm();
        // Steady from the second step on.
        let d = steps[2].displacement;
        assert!((d.x - 2.0 * v * 0.8).abs() < 1e-9 && d.y.abs() < 1e-12, "{d:?}");
        assert!(d0 < 0.8 * d.norm(), "first step {d0} against {}", d.norm());
        let turn = steering(&[seg(0.0, Gait::Trot, 0.0, 0.0, 10.0), seg(8.5, Gait::Stand, 0.0, 0.0, 0.0)]);
        let steps = plan_steps(&turn, initial(), &KIN, 0.88, 0.259, 20.0);
        let last = steps.last().expect("steps").feet_after;
        let c = centre(&last);
        assert!((c - Vector2::new(0.44, 0.0)).norm() < 1e-9, "turned about its centre: {c:?}");
        let yaw = turn.yaw_at(20.0);
        assert!((yaw - 8.0 * 10f64.to_radians()).abs() < 1e-12);
        for leg in fp::Leg::ALL {
            let want = c + rot(yaw) * hip_offset(leg, 0.88, 0.259);
            assert!((last[leg.index()] - want).norm() < 1e-9, "{leg:?}: rest rectangle");
        }
        // The steps stop: the plan has a finite number of them.
        assert!(steps.len() < 14, "{}", steps.len());
    }

    /// Stand, walk, trot, stand: the walk starts after the stand with its first leg and its own
    /// timing, the trot follows the walk's last step with no stop, and the closing steps end on a
    /// rectangle; steps never overlap.
    #[test]
    fn a_schedule_starts_changes_gait_and_stops() {
        let s = steering(&[
            seg(0.0, Gait::Stand, 0.0, 0.0, 0.0),
            seg(2.0, Gait::Walk, 0.05, 0.0, 0.0),
            seg(8.0, Gait::Trot, 0.10, 0.0, 0.0),
            seg(14.0, Gait::Stand, 0.0, 0.0, 0.0),
        ]);
        assert_eq!(s.start, 2.5);
        let steps = plan_steps(&s, initial(), &KIN, 0.88, 0.259, 25.0);
        let first = &steps[0];
        assert_eq!((first.kind, first.start, first.moving.clone()), (fp::GaitKind::Walk, 2.5, vec![fp::Leg::LH]));
        for w in steps.windows(2) {
            assert!(w[1].start >= w[0].start + w[0].period - 1e-9, "overlap at step {}", w[1].index);
            let (t, p) = if w[1].kind == fp::GaitKind::Walk { (0.5, 0.35) } else { (0.8, 0.5) };
            assert_eq!((w[1].period, w[1].swing), (t, p));
        }
        let change = steps.iter().position(|x| x.kind == fp::GaitKind::Trot).expect("trot steps");
        assert!(steps[change].start >= 8.0 && steps[change].start < 8.5, "{}", steps[change].start);
        assert_eq!(steps[change].moving, fp::GaitKind::Trot.moving_legs(0).to_vec());
        let last = steps.last().expect("steps");
        assert!(last.start < 14.0 + 2.0 * 0.8 + 1e-9, "closing steps only: {}", last.start);
        let f = last.feet_after;
        let c = centre(&f);
        for leg in fp::Leg::ALL {
            let want = c + hip_offset(leg, 0.88, 0.259);
            assert!((f[leg.index()] - want).norm() < 1e-9, "{leg:?}: rest rectangle {:?}", f[leg.index()]);
        }
        // It walked forward, as the command integrates (within the start-up and stop transients).
        assert!(c.x - 0.44 > 0.5 && c.x - 0.44 < 0.05 * 5.5 + 0.1 * 6.0 + 0.1, "{c:?}");
    }

    /// The speed rule: the longest period whose step stays within the longest step, down to the
    /// shortest period; the swing keeps its share of the period; a slow command keeps the gait's.
    #[test]
    fn a_fast_command_shortens_the_steps_down_to_the_shortest_period() {
        let t =
            GaitTiming { trot: (0.6, 0.5), walk: (0.5, 0.35), max_step: (0.3, 0.15), min_step: (0.25, 0.5), tick: 0.0 };
        assert_eq!(t.for_speed(Gait::Trot, 0.1), (0.6, 0.5));
        let (step, swing) = t.for_speed(Gait::Trot, 0.5);
        assert!((step - 0.3).abs() < 1e-12 && (swing - 0.25).abs() < 1e-12, "{step} {swing}");
        // Faster than the shortest period allows: it stays at the shortest and the command is cut.
        assert_eq!(t.for_speed(Gait::Trot, 1.0).0, 0.25);
        let s = Steering::new(&[seg(0.0, Gait::Trot, 1.0, 0.0, 0.0)], 0.5, t, 0.88, 0.259).expect("schedule");
        assert_eq!(s.segment_timing[0].0, 0.25);
        assert!((s.segments[0].vx - 0.3 / (2.0 * 0.25)).abs() < 1e-12, "{:?}", s.segments[0]);
        // The walk's shortest period equals its period: unchanged, cut.
        assert_eq!(t.for_speed(Gait::Walk, 0.5), (0.5, 0.35));
        let steps = plan_steps(&s, initial(), &KIN, 0.88, 0.259, 5.0);
        assert!(steps.iter().all(|st| (st.period - 0.25).abs() < 1e-12 && st.swing > 0.0));
        // On a 10 ms grid: 0.3 / (2 * 0.4) = 0.375 s becomes 0.37 s with a 0.308 -> 0.31 s swing.
        let g = GaitTiming { tick: 0.01, ..t };
        let (step, swing) = g.for_speed(Gait::Trot, 0.4);
        assert!((step - 0.37).abs() < 1e-12 && (swing - 0.31).abs() < 1e-12, "{step} {swing}");
        assert_eq!(g.for_speed(Gait::Trot, 0.1), (0.6, 0.5));
    }

    /// The ramp: the body velocity climbs at the acceleration limit from the first step, and the
    /// realized travel is the ramp's integral.
    #[test]
    fn the_command_ramps_at_the_acceleration_limit() {
        let s = steering(&[seg(0.0, Gait::Trot, 0.1, 0.0, 0.0), seg(4.0, Gait::Trot, 0.1, 0.05, 0.0)])
            .with_max_acceleration(0.05)
            .expect("ramp");
        assert!(steering(&[seg(0.0, Gait::Trot, 0.1, 0.0, 0.0)]).with_max_acceleration(0.0).is_err());
        // From the start (0.5 s) the vx climbs 0.05 m/s per s: 0.1 is reached at 2.5 s.
        assert!((s.body_velocity(1.5, s.start).x - 0.05).abs() < 1e-12);
        assert!((s.body_velocity(3.0, s.start).x - 0.1).abs() < 1e-12);
        assert!((s.ramp_time(0) - 2.0).abs() < 1e-12 && (s.ramp_time(1) - 1.0).abs() < 1e-12);
        assert!((s.body_velocity(4.5, s.start).y - 0.025).abs() < 1e-12);
        let v = s.body_velocity(5.0, s.start);
        assert!((v.x - 0.1).abs() < 1e-12 && (v.y - 0.05).abs() < 1e-12, "{v:?}");
        // Travel to 2.5 s: the ramp's triangle, 0.5 * 2 s * 0.1 m/s.
        assert!((s.travel(0.0, 2.5).x - 0.1).abs() < 1e-3, "{:?}", s.travel(0.0, 2.5));
    }
}
