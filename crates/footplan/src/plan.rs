//! The nominal footplan (seed sections 3-5): the sequence of steps, with the dummy first step and
//! kinematic shortening that keeps the heading.

use nalgebra::Vector2;

use crate::error::FootplanError;
use crate::leg::{GaitKind, Leg};
use crate::params::FootplanParams;

/// One swing event: the legs in `moving` go from `feet_before` to `feet_after` (all other legs
/// stand still). Arrays are indexed by [`Leg::index`]; positions in m.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// 0-based step number.
    pub index: usize,
    /// Legs in the air during this step (two in trot, one in walk).
    pub moving: Vec<Leg>,
    /// Footholds before the step.
    pub feet_before: [Vector2<f64>; 4],
    /// Footholds after the step.
    pub feet_after: [Vector2<f64>; 4],
    /// Nominal displacement of every moving foot, m: `scale * a * (cos phi, sin phi)` with
    /// `a = disp_A / 2` for the dummy step and `a = disp_A` otherwise. After
    /// [`Footplan::replace_landing`] of this step, `feet_after - feet_before` may differ from it.
    pub displacement: Vector2<f64>,
    /// Factor in (0, 1] applied to the nominal displacement (1 = not shortened).
    pub scale: f64,
    /// True for the half-length first step.
    pub dummy: bool,
    /// True when the landing was changed by [`Footplan::replace_landing`].
    pub replaced: bool,
    /// Direction the step travels, rad: the foot replacement slides its support point along it
    /// (phi for the seed's plans; the body's direction of travel for a steered plan).
    pub heading: f64,
    /// The body's yaw during the step, rad: its kinematic boxes are read in that frame (0 for the
    /// seed's plans).
    pub yaw: f64,
    /// The step's gait: which feet move (two in a trot, one in a walk) and which rule gives its
    /// fictitious ZMP foot.
    pub kind: GaitKind,
    /// Start of the swing, s.
    pub start: f64,
    /// Swing duration, s (> 0).
    pub swing: f64,
    /// The gait's step period, s (>= `swing`): four feet stand on `[start + swing, start + period)`;
    /// a later step may start after that (a stand between steps), never before.
    pub period: f64,
    /// Set when the swing was cut short while the feet were in the air ([`crate::Timeline::cut_step`]):
    /// the swing profile is time-warped so the feet stay where they were at the cut and reach the
    /// landing at the new `start + swing`. None for a swing that runs as planned.
    pub cut: Option<SwingCut>,
}

/// A swing cut short in the air: at time `at` (s) the profile was at `fraction` of its way (in (0, 1)).
/// Before `at` the fraction runs at its planned rate, `s = fraction (t - start) / (at - start)`;
/// after it at the rate that ends the swing at `start + swing`,
/// `s = fraction + (1 - fraction) (t - at) / (start + swing - at)`, so the foot's position is
/// continuous at the cut (its velocity changes by the ratio of the two rates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingCut {
    /// Time of the cut, s.
    pub at: f64,
    /// Swing fraction at `at`, in (0, 1).
    pub fraction: f64,
}

impl Step {
    /// The swing fraction at `t` (s), clamped to [0, 1], and the profile's time scale `T` (s):
    /// the fraction's rate is `1 / T`, so the foot's velocity is `(d/ds) / T` and its acceleration
    /// `(d²/ds²) / T²` ([`crate::swing_point`]). Uncut: `((t - start) / swing, swing)`; cut: the
    /// warp of [`SwingCut`].
    pub fn swing_fraction(&self, t: f64) -> (f64, f64) {
        let local = (t - self.start).max(0.0);
        match self.cut {
            Some(c) if t < c.at => {
                let scale = (c.at - self.start) / c.fraction;
                ((local / scale).clamp(0.0, 1.0), scale)
            }
            Some(c) => {
                let scale = (self.start + self.swing - c.at) / (1.0 - c.fraction);
                ((c.fraction + (t - c.at) / scale).clamp(0.0, 1.0), scale)
            }
            None => ((local / self.swing).clamp(0.0, 1.0), self.swing),
        }
    }
}

/// A nominal quadruped footplan. Its steps carry their own times (uniform for the seed's plans,
/// [`Footplan::with_timing`]; per step for a steered plan, [`Footplan::from_steps`]).
///
/// Rules (seed sections 3-5, table of section 4):
/// - feet start at [`FootplanParams::initial_feet`];
/// - step `k` moves [`GaitKind::moving_legs`]`(k)`;
/// - step 0 is the "dummy" step: half the full step. As in the seed's trot table, only the very
///   first swing event is halved (for the trot both feet of {LH, RF}; {RH, LF} then take a full
///   step), so the stance never returns to the rest rectangle;
/// - the full step is `s * disp_A * (cos phi, sin phi)` where `s` is the largest value in (0, 1]
///   that keeps it inside the kinematic box of every leg (all four legs take this step, so one `s`
///   keeps the formation); the dummy step is exactly half the (possibly shortened) full step.
///   No `tan(phi)` is used, so every heading works.
#[derive(Debug, Clone, PartialEq)]
pub struct Footplan {
    params: FootplanParams,
    initial: [Vector2<f64>; 4],
    scale: f64,
    steps: Vec<Step>,
    /// The steps carry their times (else a [`crate::Timeline`] gives them its uniform timing).
    timed: bool,
}

impl Footplan {
    /// Builds the plan; errors if `params` does not validate.
    pub fn new(params: &FootplanParams) -> Result<Footplan, FootplanError> {
        params.validate()?;
        let dir = Vector2::new(params.heading_rad.cos(), params.heading_rad.sin());
        let nominal = dir * params.step_length;
        let scale = Leg::ALL.iter().map(|&leg| params.kin.max_scale(leg, &nominal)).fold(1.0_f64, f64::min);
        let full = nominal * scale;
        let initial = params.initial_feet();
        let mut feet = initial;
        let mut steps = Vec::with_capacity(params.steps);
        for k in 0..params.steps {
            let dummy = k == 0;
            let displacement = if dummy { full * 0.5 } else { full };
            let moving = params.kind.moving_legs(k).to_vec();
            let before = feet;
            for leg in &moving {
                feet[leg.index()] += displacement;
            }
            steps.push(Step {
                index: k,
                moving,
                feet_before: before,
                feet_after: feet,
                displacement,
                scale,
                dummy,
                replaced: false,
                heading: params.heading_rad,
                yaw: 0.0,
                kind: params.kind,
                start: k as f64,
                swing: 0.0,
                period: 1.0,
                cut: None,
            });
        }
        Ok(Footplan { params: *params, initial, scale, steps, timed: false })
    }

    /// Whether the steps carry their own times ([`Footplan::from_steps`], [`Footplan::with_timing`]).
    pub fn timed(&self) -> bool {
        self.timed
    }

    /// The plan with uniform step times: step `k` starts at `timing.step_start(k)`, swings
    /// `timing.swing_time` and lasts `timing.step_time`.
    pub fn with_timing(mut self, timing: &crate::Timing) -> Footplan {
        for s in &mut self.steps {
            s.start = timing.step_start(s.index);
            s.swing = timing.swing_time;
            s.period = timing.step_time;
        }
        self.timed = true;
        self
    }

    /// A plan of given steps (a steered plan, its footholds and times planned step by step
    /// elsewhere): step `k` has index `k`, moves the number of legs of its gait from the previous
    /// step's `feet_after` (the first from `initial`), standing legs unmoved, and starts no earlier
    /// than the previous step's period ends. `params.steps` and `params.heading_rad` are not used;
    /// `params.kind` is the plan's first gait.
    pub fn from_steps(
        params: &FootplanParams,
        initial: [Vector2<f64>; 4],
        steps: Vec<Step>,
    ) -> Result<Footplan, FootplanError> {
        let mut feet = initial;
        let mut free = f64::NEG_INFINITY;
        for (k, s) in steps.iter().enumerate() {
            if s.index != k || s.moving.len() != s.kind.legs_per_step() {
                return Err(FootplanError::InvalidMovingLegs {
                    kind: s.kind,
                    legs: s.moving.clone(),
                    reason: "a step must move its gait's number of legs",
                });
            }
            let timed = s.start.is_finite() && s.swing > 0.0 && s.period >= s.swing && s.start >= free - 1e-9;
            if !timed {
                return Err(FootplanError::InvalidParam {
                    name: "start",
                    value: s.start,
                    reason: "a step needs a finite start after the previous period, swing > 0 and period >= swing",
                });
            }
            free = s.start + s.period;
            for leg in Leg::ALL {
                let i = leg.index();
                crate::error::finite_point("feet_after", &s.feet_after[i])?;
                let moved = (s.feet_before[i] - feet[i]).norm() > 1e-12
                    || (!s.moving.contains(&leg) && (s.feet_after[i] - feet[i]).norm() > 1e-12);
                if moved {
                    return Err(FootplanError::InvalidMovingLegs {
                        kind: params.kind,
                        legs: vec![leg],
                        reason: "a step must start where the previous one ended and move only its legs",
                    });
                }
            }
            feet = s.feet_after;
        }
        Ok(Footplan { params: *params, initial, scale: 1.0, steps, timed: true })
    }

    /// Changes the landing of step `k` to `feet_after` (e.g. from [`crate::replace_feet`]) and
    /// re-chains the later steps so that the stance takes its planned shape again, translated by
    /// the move `m` of the four feet's centroid that the re-placement made (the sum of the re-placed
    /// feet's moves / 4; about the move of the support point the MPC asked for): each later step
    /// puts its moving feet at their planned landing plus `m`, its displacement cut to the leg's
    /// kinematic box (keeping its direction; what is left is made up by the leg's next steps). The
    /// standing feet of step `k` thus follow, and a re-placed foot gives back its move beyond `m`.
    ///
    /// Why the centroid shift: keeping each later step's displacement instead leaves the two
    /// diagonals offset for good after repeated re-placements (docs/measurements.md, Pushes).
    ///
    /// Errors if `k` is past the end, a point is not finite, or a leg that stands during step `k`
    /// would move (more than 1e-12 m).
    pub fn replace_landing(&mut self, k: usize, feet_after: [Vector2<f64>; 4]) -> Result<(), FootplanError> {
        let Some(step) = self.steps.get_mut(k) else {
            return Err(FootplanError::InvalidParam {
                name: "k",
                value: k as f64,
                reason: "must be a step index of the plan",
            });
        };
        for p in &feet_after {
            crate::error::finite_point("feet_after", p)?;
        }
        for leg in Leg::ALL {
            let i = leg.index();
            if !step.moving.contains(&leg) && (feet_after[i] - step.feet_before[i]).norm() > 1e-12 {
                return Err(FootplanError::InvalidMovingLegs {
                    kind: self.params.kind,
                    legs: vec![leg],
                    reason: "a leg that stands during the step cannot be re-placed",
                });
            }
        }
        let mean =
            step.moving.iter().map(|l| feet_after[l.index()] - step.feet_after[l.index()]).sum::<Vector2<f64>>() / 4.0;
        let planned: Vec<[Vector2<f64>; 4]> = self.steps[k + 1..].iter().map(|s| s.feet_after).collect();
        let step = &mut self.steps[k];
        step.feet_after = feet_after;
        step.replaced = true;
        let kin = self.params.kin;
        let mut feet = feet_after;
        for (s, planned) in self.steps[k + 1..].iter_mut().zip(planned) {
            s.feet_before = feet;
            let (sn, cs) = s.yaw.sin_cos();
            for &leg in &s.moving {
                let i = leg.index();
                let d = planned[i] + mean - feet[i];
                // The box is the body's at the step (its yaw; the world's for the seed's plans).
                let body = if s.yaw == 0.0 { d } else { Vector2::new(cs * d.x + sn * d.y, -sn * d.x + cs * d.y) };
                feet[i] += d * kin.max_scale(leg, &body);
            }
            s.feet_after = feet;
        }
        Ok(())
    }

    /// Moves the landing of `leg` in step `k` to `to` (m), and the foot's later standing
    /// positions with it until its next step, which then starts there and keeps its landing (e.g.
    /// a foothold moved clear of a terrain edge). No kinematic box is checked: the caller keeps
    /// the move small. Errors if `k` is past the end, `leg` does not move in step `k`, or `to` is
    /// not finite.
    pub fn move_foothold(&mut self, k: usize, leg: Leg, to: Vector2<f64>) -> Result<(), FootplanError> {
        crate::error::finite_point("to", &to)?;
        match self.steps.get(k) {
            None => {
                return Err(FootplanError::InvalidParam {
                    name: "k",
                    value: k as f64,
                    reason: "must be a step index of the plan",
                })
            }
            Some(step) if !step.moving.contains(&leg) => {
                return Err(FootplanError::InvalidMovingLegs {
                    kind: step.kind,
                    legs: vec![leg],
                    reason: "only a leg that moves in the step has a landing to move",
                })
            }
            Some(_) => {}
        }
        let i = leg.index();
        self.steps[k].feet_after[i] = to;
        for s in &mut self.steps[k + 1..] {
            s.feet_before[i] = to;
            if s.moving.contains(&leg) {
                break;
            }
            s.feet_after[i] = to;
        }
        Ok(())
    }

    /// The parameters the plan was built from.
    pub fn params(&self) -> &FootplanParams {
        &self.params
    }

    /// Trot or walk.
    pub fn kind(&self) -> GaitKind {
        self.params.kind
    }

    /// Initial footholds, m, indexed by [`Leg::index`].
    pub fn initial_feet(&self) -> [Vector2<f64>; 4] {
        self.initial
    }

    /// The steps in order.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// The steps, to re-time them ([`crate::Timeline::cut_step`], which keeps them in order).
    pub(crate) fn steps_mut(&mut self) -> &mut [Step] {
        &mut self.steps
    }

    /// Footholds after the last step, m.
    pub fn final_feet(&self) -> [Vector2<f64>; 4] {
        self.steps.last().map_or(self.initial, |s| s.feet_after)
    }

    /// Footholds of the stance after `n` steps (`n = 0`: initial); `None` past the end.
    pub fn stance(&self, n: usize) -> Option<[Vector2<f64>; 4]> {
        if n == 0 {
            Some(self.initial)
        } else {
            self.steps.get(n - 1).map(|s| s.feet_after)
        }
    }

    /// Scale applied to every step, in (0, 1].
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// True when the nominal step had to be shortened to fit the kinematic boxes.
    pub fn truncated(&self) -> bool {
        self.scale < 1.0
    }

    /// The full (non-dummy) step displacement after shortening, m.
    pub fn full_step(&self) -> Vector2<f64> {
        let p = &self.params;
        Vector2::new(p.heading_rad.cos(), p.heading_rad.sin()) * (p.step_length * self.scale)
    }
}
