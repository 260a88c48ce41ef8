//! Gait timing: when each step swings, the fictitious ZMP feet of the ideal biped and their moving
//! constraint (seed sections 4-6), and a phase query for the planner and the trial.

use nalgebra::{Vector2, Vector3};

use crate::biped::{cross, support_point, walk_swing_point};
use crate::error::{finite, positive, FootplanError};
use crate::leg::{GaitKind, Leg};
use crate::plan::Footplan;
use crate::swing::{swing_acceleration, swing_point};

/// Tolerance (s) with which [`Timeline::phase_at`] snaps times to phase boundaries.
pub const TIME_EPS: f64 = 1e-9;

/// Step timing, s. Step `k` starts at `t_k = initial_stance + k * step_time`; its moving feet
/// swing during `[t_k, t_k + swing_time)`, then all four feet stand until `t_k + step_time`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Quad support before the first step, s (>= 0).
    pub initial_stance: f64,
    /// Period of one step, s (> 0).
    pub step_time: f64,
    /// Swing duration, s (0 < swing_time <= step_time).
    pub swing_time: f64,
}

impl Timing {
    /// Errors unless `initial_stance >= 0`, `step_time > 0`, `0 < swing_time <= step_time`,
    /// all finite.
    pub fn validate(&self) -> Result<(), FootplanError> {
        finite("initial_stance", self.initial_stance)?;
        if self.initial_stance < 0.0 {
            return Err(FootplanError::InvalidParam {
                name: "initial_stance",
                value: self.initial_stance,
                reason: "must be >= 0",
            });
        }
        positive("step_time", self.step_time)?;
        positive("swing_time", self.swing_time)?;
        if self.swing_time > self.step_time {
            return Err(FootplanError::InvalidParam {
                name: "swing_time",
                value: self.swing_time,
                reason: "must be <= step_time",
            });
        }
        Ok(())
    }

    /// Start of step `k`, s: `initial_stance + k * step_time`.
    pub fn step_start(&self, k: usize) -> f64 {
        self.initial_stance + k as f64 * self.step_time
    }
}

/// A fictitious ZMP foot of the ideal biped: the ZMP box centre of one four-feet stance (m) and the
/// interval (s) during which the box slides to it from the previous fictitious foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FictitiousFoot {
    /// Centre, m ([`support_point`] of the stance).
    pub center: Vector2<f64>,
    /// Time the box starts moving toward this centre, s.
    pub move_start: f64,
    /// Time the box reaches this centre, s.
    pub move_end: f64,
}

/// Where the walk keeps the ZMP square while one foot swings (three-feet support).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WalkZmp {
    /// Seed section 5: held at the previous four-feet centroid. That point lies on the edge of the
    /// three-feet triangle at the first lift-off and 6-12 mm outside it later
    /// ([`crate::support_margin`]), so half the square is out of the support polygon.
    #[default]
    Seed,
    /// At the seed's four-feet centroid pulled into the triangle of the three standing feet, by
    /// the least distance that puts the whole square inside it ([`crate::pull_inside`] with the square's
    /// half-diagonal as margin); the square moves there during the quad support before the swing.
    Triangle,
}

/// The fictitious ZMP feet of a plan (walk with the seed's rule, [`WalkZmp::Seed`]; see
/// [`fictitious_feet_with`]).
///
/// Index 0 is the initial stance (`move_start = move_end = 0`); index `j >= 1` is the stance after
/// step `j - 1`. The box moves from foot `j - 1` to foot `j` during:
/// - trot: the swing `[t_{j-1}, t_{j-1} + swing_time]` (two-feet support: both centres lie on the
///   standing diagonal, so the box slides along it);
/// - walk: the quad support `[t_{j-1} + swing_time, t_{j-1} + step_time]` that follows the swing
///   (during the three-feet swing the ZMP is held at the previous centre, seed section 5); this
///   needs `swing_time < step_time`.
///
/// `kind` must be the plan's gait (else [`FootplanError::KindMismatch`]).
pub fn fictitious_feet(plan: &Footplan, kind: GaitKind, timing: &Timing) -> Result<Vec<FictitiousFoot>, FootplanError> {
    fictitious_feet_with(plan, kind, timing, WalkZmp::Seed, 0.0)
}

/// [`fictitious_feet`] with a choice of the walk's three-feet rule. With [`WalkZmp::Triangle`] a
/// walk has `steps + 2` feet: index 0 the initial four-feet centroid; index `k + 1` the point of
/// [`WalkZmp::Triangle`] for step `k`'s swing (`margin`, m: [`walk_swing_point`]), reached during the quad support before it
/// (`[t_k - (step_time - swing_time), t_k]`, inside the initial stance for `k = 0`, which must be at
/// least that long); the last the final four-feet centroid, reached in the quad support after the
/// last swing. Trot ignores `walk`.
///
/// Each step follows the rule of its own gait ([`crate::Step::kind`]) and times, so a plan may change
/// gait: a triangle walk's run of steps ends on its four-feet centroid, reached in the quad support
/// after its last swing, before a trot step (or the end) moves on from there. Without step times
/// of its own (`plan.timed()` false) the plan takes `timing`'s uniform ones.
pub fn fictitious_feet_with(
    plan: &Footplan,
    kind: GaitKind,
    timing: &Timing,
    walk: WalkZmp,
    margin: f64,
) -> Result<Vec<FictitiousFoot>, FootplanError> {
    if kind != plan.kind() {
        return Err(FootplanError::KindMismatch { plan: plan.kind(), requested: kind });
    }
    timing.validate()?;
    let timed;
    let plan = if plan.timed() {
        plan
    } else {
        timed = plan.clone().with_timing(timing);
        &timed
    };
    let steps = plan.steps();
    if let Some(s) = steps.iter().find(|s| s.kind == GaitKind::Walk && s.swing >= s.period) {
        return Err(FootplanError::InvalidParam {
            name: "swing_time",
            value: s.swing,
            reason: "walk needs swing_time < step_time: the ZMP moves in the quad support after a swing",
        });
    }
    let degenerate = || FootplanError::DegenerateSupport { context: "fictitious_feet" };
    let mut out = Vec::with_capacity(steps.len() + 2);
    out.push(FictitiousFoot {
        center: support_point(kind, &plan.initial_feet()).ok_or_else(degenerate)?,
        move_start: 0.0,
        move_end: 0.0,
    });
    let triangle = |s: &crate::Step| s.kind == GaitKind::Walk && walk == WalkZmp::Triangle;
    if let Some(first) = steps.first().filter(|s| triangle(s)) {
        if first.start < first.period - first.swing {
            return Err(FootplanError::InvalidParam {
                name: "initial_stance",
                value: first.start,
                reason: "the triangle walk needs an initial stance of at least step_time - swing_time",
            });
        }
    }
    for (k, step) in steps.iter().enumerate() {
        let t = step.start;
        if triangle(step) {
            // The point of this swing, reached in the quad support before it (the previous
            // step's, or the last `period - swing` of a stand before it).
            let mut move_start = t - (step.period - step.swing);
            if let Some(prev) = k.checked_sub(1).map(|p| &steps[p]) {
                // After a step of another gait the quad support before this swing may be shorter.
                if prev.start + prev.swing > move_start + 1e-9 {
                    move_start = prev.start + prev.swing;
                }
            }
            out.push(FictitiousFoot {
                center: walk_swing_point(&step.feet_before, &step.moving, margin),
                move_start,
                move_end: t,
            });
            // The run of walk steps ends (a trot step or the plan's end follows): the four-feet
            // centroid after it, reached in the quad support after its swing.
            if steps.get(k + 1).is_none_or(|n| !triangle(n)) {
                out.push(FictitiousFoot {
                    center: support_point(GaitKind::Walk, &step.feet_after).ok_or_else(degenerate)?,
                    move_start: t + step.swing,
                    move_end: t + step.period,
                });
            }
            continue;
        }
        let (move_start, move_end) = match step.kind {
            GaitKind::Trot => (t, t + step.swing),
            GaitKind::Walk => (t + step.swing, t + step.period),
        };
        out.push(FictitiousFoot {
            center: support_point(step.kind, &step.feet_after).ok_or_else(degenerate)?,
            move_start,
            move_end,
        });
    }
    Ok(out)
}

/// A step index and the new `feet_after` of that step ([`Timeline::replacement_for`]).
pub type Replacement = (usize, [Vector2<f64>; 4]);

/// Where a trot step can put its support point for a wanted `target`: the crossing always lies on
/// the diagonal of the two feet that stand during the step, so the target is slid along the gait
/// heading `phi` onto that line (seed section 7: the feet move "just along the gait direction", the
/// component across the heading is met exactly). When the heading runs within ~11 deg of the
/// diagonal, the target is projected orthogonally instead (no singular intersection).
fn along_heading_onto_diagonal(step: &crate::Step, phi: f64, target: Vector2<f64>) -> Vector2<f64> {
    let standing: Vec<Vector2<f64>> =
        Leg::ALL.iter().filter(|l| !step.moving.contains(l)).map(|l| step.feet_before[l.index()]).collect();
    let [p, q] = standing[..] else { return target };
    let b = q - p;
    let u = Vector2::new(phi.cos(), phi.sin());
    let den = cross(&u, &b);
    if b.norm() <= 0.0 || den.abs() < 0.2 * b.norm() {
        return p + b * ((target - p).dot(&b) / b.norm_squared().max(f64::MIN_POSITIVE));
    }
    // target + lambda u on the line p + mu b: cross(u, b) lambda = cross(p - target, b).
    target + u * (cross(&(p - target), &b) / den)
}

/// Which part of the gait a time falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhaseKind {
    /// Before the first step: four feet on the ground.
    InitialStance,
    /// Some feet are in the air.
    Swing,
    /// Four feet on the ground after a swing, before the next step.
    QuadSupport,
    /// After the last step's period: four feet on the ground for good.
    Finished,
}

/// Gait phase at one time (see [`Timeline::phase_at`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Part of the gait.
    pub kind: PhaseKind,
    /// Step whose period contains the time (`None` before the first and after the last).
    pub step: Option<usize>,
    /// Legs in the air (empty unless `kind == Swing`).
    pub airborne: Vec<Leg>,
    /// Swing fraction of `step` in [0, 1]: `(t - t_k) / swing_time` during the swing, 1 in the
    /// quad support after it, 0 when no step is active.
    pub swing_fraction: f64,
    /// Number of steps whose swing is over (index of the current stance in
    /// [`Footplan::stance`]; the stance the airborne feet left during a swing).
    pub completed: usize,
}

impl Phase {
    /// True when `leg` is in the air.
    pub fn in_air(&self, leg: Leg) -> bool {
        self.airborne.contains(&leg)
    }
}

/// Reference of one foot: position (m) and velocity (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootState {
    /// Position, m.
    pub pos: Vector3<f64>,
    /// Velocity, m/s.
    pub vel: Vector3<f64>,
    /// Acceleration, m/s² ([`crate::swing::swing_acceleration`]; 0 standing).
    pub acc: Vector3<f64>,
}

/// A footplan with its timing: the phase, ZMP box centre and foot trajectories at any time.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    plan: Footplan,
    timing: Timing,
    walk: WalkZmp,
    /// Distance of the triangle walk's point from the triangle's edges, m ([`walk_swing_point`]).
    margin: f64,
    feet: Vec<FictitiousFoot>,
}

impl Timeline {
    /// Validates `timing` and computes the fictitious feet ([`fictitious_feet`]).
    pub fn new(plan: Footplan, timing: Timing) -> Result<Timeline, FootplanError> {
        Self::with_walk_zmp(plan, timing, WalkZmp::Seed, 0.0)
    }

    /// As [`Timeline::new`] with the walk's three-feet rule and, for [`WalkZmp::Triangle`], the
    /// point's distance from the triangle's edges, m ([`fictitious_feet_with`]).
    pub fn with_walk_zmp(
        plan: Footplan,
        timing: Timing,
        walk: WalkZmp,
        margin: f64,
    ) -> Result<Timeline, FootplanError> {
        finite("margin", margin)?;
        let feet = fictitious_feet_with(&plan, plan.kind(), &timing, walk, margin)?;
        let plan = if plan.timed() { plan } else { plan.with_timing(&timing) };
        Ok(Timeline { plan, timing, walk, margin, feet })
    }

    /// [`Footplan::replace_landing`] on the timeline's plan, then recomputes the fictitious feet.
    /// On error nothing changes.
    pub fn replace_landing(&mut self, k: usize, feet_after: [Vector2<f64>; 4]) -> Result<(), FootplanError> {
        let mut plan = self.plan.clone();
        plan.replace_landing(k, feet_after)?;
        let feet = fictitious_feet_with(&plan, plan.kind(), &self.timing, self.walk, self.margin)?;
        self.plan = plan;
        self.feet = feet;
        Ok(())
    }

    /// Cuts the step in progress at `t` (s) short, for a disturbance the plan's timing cannot
    /// absorb (step timing): its swing ends at `max(start + min_swing, earliest)` if that is sooner
    /// than planned (the feet land early, the profile warped as [`crate::SwingCut`] says so the
    /// feet do not jump), its four-feet phase after the swing lasts at most `min_stance`, and that
    /// phase never ends before `earliest`; every later step starts earlier by the time saved, so
    /// the steps keep their order, their own swings and periods, and no two overlap. `earliest`
    /// is the first time the change may take effect (the next tick), > `t`.
    ///
    /// Returns the time saved (s) and recomputes the fictitious feet, or `None` (nothing changed)
    /// when `t` is in no step, the step was already cut, or less than 1 µs would be saved.
    /// Errors on non-finite times or `min_swing <= 0`, `min_stance < 0`, `earliest <= t`.
    pub fn cut_step(
        &mut self,
        t: f64,
        earliest: f64,
        min_swing: f64,
        min_stance: f64,
    ) -> Result<Option<f64>, FootplanError> {
        finite("t", t)?;
        finite("earliest", earliest)?;
        positive("min_swing", min_swing)?;
        finite("min_stance", min_stance)?;
        if min_stance < 0.0 {
            return Err(FootplanError::InvalidParam { name: "min_stance", value: min_stance, reason: "must be >= 0" });
        }
        if earliest <= t {
            return Err(FootplanError::InvalidParam { name: "earliest", value: earliest, reason: "must be after t" });
        }
        let phase = self.phase_at(t)?;
        let Some(k) = phase.step else { return Ok(None) };
        let step = &self.plan.steps()[k];
        if step.cut.is_some() {
            return Ok(None);
        }
        let (start, swing, period) = (step.start, step.swing, step.period);
        let old_end = start + period;
        let in_air = phase.kind == PhaseKind::Swing;
        // The new touchdown: sooner only while the feet are in the air.
        let touchdown = if in_air { (start + min_swing).max(earliest).min(start + swing) } else { start + swing };
        let stance = (period - swing).min(min_stance);
        let new_end = (touchdown + stance).max(earliest).min(old_end);
        let saved = old_end - new_end;
        if saved < 1e-6 {
            return Ok(None);
        }
        let mut plan = self.plan.clone();
        let steps = plan.steps_mut();
        let s = &mut steps[k];
        if in_air && touchdown < start + swing {
            let (fraction, _) = s.swing_fraction(t);
            s.cut = (fraction > 0.0).then_some(crate::SwingCut { at: t, fraction });
            s.swing = touchdown - start;
        }
        s.period = new_end - start;
        for later in &mut steps[k + 1..] {
            later.start -= saved;
        }
        let feet = fictitious_feet_with(&plan, plan.kind(), &self.timing, self.walk, self.margin)?;
        self.plan = plan;
        self.feet = feet;
        Ok(Some(saved))
    }

    /// The step whose moving feet shape fictitious foot `j` and can still be re-placed at `t` (they
    /// have not lifted off), with the new `feet_after` of that step that brings foot `j`'s centre
    /// to `target` (as near as the kinematic boxes allow: [`crate::replace_feet`]). `None` when no
    /// step can move foot `j` any more.
    pub fn replacement_for(
        &self,
        j: usize,
        t: f64,
        kin: &crate::KinematicBox,
        target: Vector2<f64>,
    ) -> Result<Option<Replacement>, FootplanError> {
        let kind = self.plan.kind();
        // Which step shapes foot j depends on the triangle walk's extra feet: only plans of one
        // gait are re-placed (a steered plan that changes gait keeps its footholds).
        if self.plan.steps().iter().any(|s| s.kind != kind) {
            return Ok(None);
        }
        let triangle = kind == GaitKind::Walk && self.walk == WalkZmp::Triangle;
        // Trot and the seed's walk: foot j is the stance after step j - 1. Triangle walk: foot j
        // is the triangle of step j - 1, whose newest foot is the one step j - 2 puts down.
        let shaping = if triangle { j.checked_sub(2) } else { j.checked_sub(1) };
        let Some(k) = shaping else { return Ok(None) };
        let steps = self.plan.steps();
        let Some(step) = steps.get(k) else { return Ok(None) };
        if t >= step.start {
            return Ok(None);
        }
        let after = if triangle {
            let Some(next) = steps.get(k + 1) else { return Ok(None) };
            crate::replace::replace_for_triangle_yawed(
                &step.feet_before,
                &step.feet_after,
                &step.moving,
                &next.moving,
                self.margin,
                kin,
                step.yaw,
                target,
            )?
        } else if kind == GaitKind::Trot {
            let target = along_heading_onto_diagonal(step, step.heading, target);
            crate::replace_feet_yawed(kind, &step.feet_before, &step.feet_after, &step.moving, kin, step.yaw, target)?
        } else {
            crate::replace_feet_yawed(kind, &step.feet_before, &step.feet_after, &step.moving, kin, step.yaw, target)?
        };
        Ok(Some((k, after)))
    }

    /// The footplan.
    pub fn plan(&self) -> &Footplan {
        &self.plan
    }

    /// The uniform timing the timeline was built with (a steered plan's steps carry their own).
    pub fn timing(&self) -> &Timing {
        &self.timing
    }

    /// Fictitious ZMP feet (`steps + 1` of them; `steps + 2` for the triangle walk).
    pub fn fictitious_feet(&self) -> &[FictitiousFoot] {
        &self.feet
    }

    /// End of the last step's period, s (`initial_stance + steps * step_time` for uniform steps;
    /// the initial stance when there is none).
    pub fn end_time(&self) -> f64 {
        match self.plan.steps().last() {
            None => self.timing.initial_stance,
            // The uniform plan's end as the seed computes it, bit for bit.
            Some(_) if self.uniform() => self.timing.step_start(self.plan.steps().len()),
            Some(s) => s.start + s.period,
        }
    }

    /// Whether the steps are the timing's uniform ones (the seed's plans).
    fn uniform(&self) -> bool {
        let tm = &self.timing;
        self.plan
            .steps()
            .iter()
            .all(|s| s.start == tm.step_start(s.index) && s.swing == tm.swing_time && s.period == tm.step_time)
    }

    /// Phase at time `t` (s). Intervals are half-open: step `k` swings on
    /// `[t_k, t_k + swing_time)` and stands on `[t_k + swing_time, t_k + step_time)`. Boundaries are
    /// snapped within [`TIME_EPS`], so a sampled time such as `i * 0.01` that lands on a boundary up
    /// to rounding falls in the phase that starts there. Errors on a non-finite `t`.
    pub fn phase_at(&self, t: f64) -> Result<Phase, FootplanError> {
        finite("t", t)?;
        let steps = self.plan.steps();
        let n = steps.len();
        let still = |kind, completed| Phase { kind, step: None, airborne: Vec::new(), swing_fraction: 0.0, completed };
        let first = steps.first().map_or(self.timing.initial_stance, |s| s.start);
        if t < first - TIME_EPS {
            return Ok(still(PhaseKind::InitialStance, 0));
        }
        if n == 0 || t >= self.end_time() - TIME_EPS {
            return Ok(still(PhaseKind::Finished, n));
        }
        // The last step started by t (snapped within TIME_EPS).
        let k = steps.partition_point(|s| s.start <= t + TIME_EPS).saturating_sub(1).min(n - 1);
        let step = &steps[k];
        let local = (t - step.start).max(0.0);
        if local < step.swing - TIME_EPS {
            Ok(Phase {
                kind: PhaseKind::Swing,
                step: Some(k),
                airborne: step.moving.clone(),
                swing_fraction: step.swing_fraction(t).0,
                completed: k,
            })
        } else {
            Ok(Phase {
                kind: PhaseKind::QuadSupport,
                step: Some(k),
                airborne: Vec::new(),
                swing_fraction: 1.0,
                completed: k + 1,
            })
        }
    }

    /// Centre of the ZMP box at time `t` (s), m: the fictitious foot `j - 1` moved linearly in
    /// time to foot `j` over `[move_start_j, move_end_j]`, held in between (moving constraint).
    /// Errors on a non-finite `t`.
    pub fn zmp_center_at(&self, t: f64) -> Result<Vector2<f64>, FootplanError> {
        finite("t", t)?;
        let mut center = self.feet[0].center;
        for f in &self.feet[1..] {
            if t >= f.move_end {
                center = f.center;
            } else {
                if t > f.move_start {
                    let a = (t - f.move_start) / (f.move_end - f.move_start);
                    center += (f.center - center) * a;
                }
                break;
            }
        }
        Ok(center)
    }

    /// Position (m) and velocity (m/s) of every foot at time `t`, indexed by [`Leg::index`]:
    /// footholds at height `ground_z`, swinging feet on [`swing_point`] with height `apex`.
    pub fn feet_at(&self, t: f64, apex: f64, ground_z: f64) -> Result<[FootState; 4], FootplanError> {
        finite("ground_z", ground_z)?;
        self.feet_at_on(t, apex, &|_, _| ground_z)
    }

    /// The ground height under each foot at `t` (LEGS order), m: a standing foot's ground, a
    /// swinging foot's blended from its liftoff point's to its foothold's by the swing fraction
    /// (continuous in time, so a CoM height or a base attitude kept over them has no jump at a
    /// touchdown).
    pub fn support_heights(&self, t: f64, ground: &dyn Fn(f64, f64) -> f64) -> Result<[f64; 4], FootplanError> {
        let phase = self.phase_at(t)?;
        let stance = self.plan.stance(phase.completed).unwrap_or_else(|| self.plan.final_feet());
        let mut h: [f64; 4] = std::array::from_fn(|i| ground(stance[i].x, stance[i].y));
        if let (PhaseKind::Swing, Some(k)) = (phase.kind, phase.step) {
            let step = &self.plan.steps()[k];
            let s = phase.swing_fraction.clamp(0.0, 1.0);
            for leg in &step.moving {
                let i = leg.index();
                let (a, b) = (step.feet_before[i], step.feet_after[i]);
                h[i] = (1.0 - s) * ground(a.x, a.y) + s * ground(b.x, b.y);
            }
        }
        for v in h {
            finite("ground_z", v)?;
        }
        Ok(h)
    }

    /// As [`Timeline::feet_at`] over uneven ground, `ground(x, y)` its height (m): a standing
    /// foot at the ground under it; a swing from the ground under its liftoff point to the ground
    /// under its foothold, its apex raised by the highest ground on the way over the lower end
    /// (`apex + max z_path - min(z_from, z_to)` over the straight line) so a step up or down and a
    /// block in between are cleared.
    pub fn feet_at_on(
        &self,
        t: f64,
        apex: f64,
        ground: &dyn Fn(f64, f64) -> f64,
    ) -> Result<[FootState; 4], FootplanError> {
        let phase = self.phase_at(t)?;
        let stance = self.plan.stance(phase.completed).unwrap_or_else(|| self.plan.final_feet());
        let lift = |p: &Vector2<f64>| Vector3::new(p.x, p.y, ground(p.x, p.y));
        let mut out = [FootState { pos: Vector3::zeros(), vel: Vector3::zeros(), acc: Vector3::zeros() }; 4];
        for leg in Leg::ALL {
            let pos = lift(&stance[leg.index()]);
            finite("ground_z", pos.z)?;
            out[leg.index()] = FootState { pos, vel: Vector3::zeros(), acc: Vector3::zeros() };
        }
        if let (PhaseKind::Swing, Some(k)) = (phase.kind, phase.step) {
            let step = &self.plan.steps()[k];
            for leg in &step.moving {
                let i = leg.index();
                let (from, to) = (lift(&step.feet_before[i]), lift(&step.feet_after[i]));
                // The highest ground on the way (9 points along the straight path) over the lower end.
                let highest = (0..=8)
                    .map(|k| {
                        let p = step.feet_before[i] + (step.feet_after[i] - step.feet_before[i]) * (k as f64 / 8.0);
                        ground(p.x, p.y)
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                let raise = highest - from.z.min(to.z);
                let scale = step.swing_fraction(t).1;
                let (pos, vel) = swing_point(from, to, phase.swing_fraction, apex + raise, scale)?;
                let acc = swing_acceleration(from, to, phase.swing_fraction, apex + raise, scale);
                out[i] = FootState { pos, vel, acc };
            }
        }
        Ok(out)
    }
}
