//! The feedback law between the robot and the IS-MPC planner, and the planner stage that applies it.
//!
//! Each tick the planner plans from its own LIP state corrected by the measured CoM:
//! `c_fb = c_own + α · dz(c_measured − c_own)` per axis (position; the velocity likewise with its
//! own gain and deadband), where `dz(e) = sign(e) max(|e| − d, 0)`. The correction is applied only
//! when the [`Gate`] is open: the plan and the robot have the four feet down, in the last part of
//! the four-feet phase ([`settle_time`]). A two-feet phase's measured CoM carries the roll about
//! the support diagonal, which is larger than the ZMP square the MPC can use to correct it; the
//! settled four-feet phase is where the measurement is the CoM the plan means. A fed state the QP
//! cannot capture is moved into its feasible DCM interval by the MPC (`mpc.project_dcm`); a QP that
//! still fails from the fed state plans that tick from the own state (counted).

use quadgait_planner::{ComState, Planner, PlannerError, TickReport};

use crate::frame::FrameMap;
use crate::options::ControlOptions;

/// What the controller measured at a tick, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// s.
    pub time: f64,
    /// Whole-body CoM, m.
    pub com: [f64; 3],
    /// CoM velocity, m/s.
    pub com_vel: [f64; 3],
    /// Foot sphere centres, m, LEGS order.
    pub feet: [[f64; 3]; 4],
    /// Feet touching the ground, LEGS order.
    pub foot_contact: [bool; 4],
}

/// `sign(e) · max(|e| − d, 0)`.
pub fn deadband(e: f64, d: f64) -> f64 {
    e.signum() * (e.abs() - d).max(0.0)
}

/// The gate's settle time for a four-feet phase of `four_feet` s (step time − swing time):
/// `max(four_feet − 0.2, 0)`, s, so the gate is open for the last 0.2 s of the phase (all of a
/// shorter one): 0.1 s for the default trot's 0.3 s phase.
pub fn settle_time(four_feet: f64) -> f64 {
    (four_feet - 0.2).max(0.0)
}

/// The contact gate of the feedback: open when the plan and the robot both have the four feet
/// down and the plan's last contact change is `settle` s old (always open when the gate is off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    last_contact: [bool; 4],
    last_switch: f64,
}

impl Default for Gate {
    fn default() -> Self {
        Gate { last_contact: [true; 4], last_switch: 0.0 }
    }
}

impl Gate {
    /// Updates with the plan's contacts at the measurement `m`; whether the gate is open.
    pub fn update(&mut self, plan_contact: [bool; 4], m: &Measurement, on: bool, settle: f64) -> bool {
        if plan_contact != self.last_contact {
            self.last_switch = m.time;
            self.last_contact = plan_contact;
        }
        !on || (plan_contact == [true; 4] && m.foot_contact == [true; 4] && m.time - self.last_switch >= settle - 1e-9)
    }
}

/// Counters of a [`PlanStage`] after a tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanStats {
    /// Ticks whose QP from the measured state was infeasible (planned from the own LIP state).
    pub fallback_ticks: usize,
    /// When and why the first fallback happened.
    pub first_fallback: Option<String>,
    /// Ticks that fed the measured state back.
    pub feedback_ticks: usize,
    /// Ticks where the planner re-placed feet.
    pub changed_count: usize,
    /// Steps the planner's recovery cut short ([`quadgait_planner::Recovery`]).
    pub steps_cut: usize,
    /// Ticks whose fed state the MPC moved into its feasible DCM interval (`mpc.project_dcm`).
    pub dcm_projected_ticks: usize,
    /// Largest such DCM move, m.
    pub max_dcm_shift_m: f64,
    /// Ticks whose QP was solved ahead and moved to the measured state (`runtime.solve_ahead`).
    pub speculative_ticks: usize,
    /// QPs solved again with clarabel's robust settings.
    pub robust_solves: usize,
    /// Axis QPs by method, the solves ahead included.
    pub qp_counts: quadgait_planner::QpCounts,
    /// Wall time in the planner ticks, s.
    pub wall_s: f64,
    /// Wall time solving ahead, s.
    pub ahead_wall_s: f64,
}

/// The planner could not go on: the controller halts the trial (exit 1, `halted` in the summary).
#[derive(Debug, thiserror::Error)]
#[error("planner failed at {time:.3} s: {error}")]
pub struct Halt {
    /// Planner time of the failed tick, s.
    pub time: f64,
    pub error: PlannerError,
}

/// What one planner tick gives the controller.
#[derive(Debug)]
pub struct PlanOutput {
    /// The tick's report, or why the planner stopped.
    pub report: Result<TickReport, Halt>,
    /// The stage's counters after this tick.
    pub stats: PlanStats,
    /// The planner's CoM at the next tick's time from this tick's segment (planner frame), m.
    pub next_com: [f64; 3],
}

/// The IS-MPC planner with the feedback law of the module docs. No DART inside, so it can run on
/// its own thread.
pub struct PlanStage {
    planner: Planner,
    opts: ControlOptions,
    map: FrameMap,
    gate: Gate,
    /// The previous measurement's time and CoM (world), for the tick-mean velocity.
    prev_meas: Option<(f64, [f64; 3])>,
    stats: PlanStats,
}

impl PlanStage {
    pub fn new(planner: Planner, opts: ControlOptions, map: FrameMap) -> PlanStage {
        PlanStage { planner, opts, map, gate: Gate::default(), prev_meas: None, stats: PlanStats::default() }
    }

    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The counters so far (wall times included).
    pub fn stats(&self) -> PlanStats {
        PlanStats {
            changed_count: self.planner.changed_count(),
            steps_cut: self.planner.steps_cut(),
            robust_solves: self.planner.robust_solves(),
            qp_counts: self.planner.qp_counts(),
            ..self.stats.clone()
        }
    }

    /// One planner tick from the measurement `m`, timed in the stats' `wall_s`.
    pub fn step(&mut self, m: &Measurement) -> PlanOutput {
        let w0 = std::time::Instant::now();
        let time = self.planner.time();
        let (report, next_com) = match self.step_inner(m) {
            Ok((rep, next)) => (Ok(rep), next),
            Err(error) => (Err(Halt { time, error }), [f64::NAN; 3]),
        };
        self.stats.wall_s += w0.elapsed().as_secs_f64();
        PlanOutput { report, stats: self.stats(), next_com }
    }

    /// Solves the next tick's QP ahead for the planner's own predicted state, timed in the stats'
    /// `ahead_wall_s`.
    pub fn solve_ahead(&mut self) {
        let w0 = std::time::Instant::now();
        self.planner.speculate();
        self.stats.ahead_wall_s += w0.elapsed().as_secs_f64();
    }

    /// The state the planner is given at `m`: its own state `own` corrected by the gated,
    /// dead-banded error (module docs). Returns it and whether the gate was open.
    pub fn fed_state(&mut self, own: &quadgait_planner::Reference, m: &Measurement) -> (ComState, bool) {
        let raw = self.measured(m);
        self.corrected(own, m, &raw)
    }

    /// The measured CoM state in the planner's frame: the position, and the mean velocity since
    /// the previous measurement (the sensed one at the first).
    fn measured(&mut self, m: &Measurement) -> ComState {
        let vel = match self.prev_meas {
            Some((t0, c0)) if m.time > t0 => std::array::from_fn(|i| (m.com[i] - c0[i]) / (m.time - t0)),
            _ => m.com_vel,
        };
        self.prev_meas = Some((m.time, m.com));
        ComState { pos: self.map.to_planner(m.com), vel }
    }

    /// [`PlanStage::fed_state`] from the measured state `raw`.
    fn corrected(&mut self, own: &quadgait_planner::Reference, m: &Measurement, raw: &ComState) -> (ComState, bool) {
        let o = &self.opts;
        let gate = self.gate.update(own.contact, m, o.feedback_gate, o.feedback_settle.of(own.gait));
        let (a, b) = if gate { (o.feedback_gain, o.feedback_velocity_gain) } else { (0.0, 0.0) };
        let err: [[f64; 2]; 3] = std::array::from_fn(|i| {
            [
                a * deadband(raw.pos[i] - own.com[i], o.feedback_deadband),
                b * deadband(raw.vel[i] - own.com_vel[i], o.feedback_velocity_deadband),
            ]
        });
        let state = ComState {
            pos: std::array::from_fn(|i| own.com[i] + err[i][0]),
            vel: std::array::from_fn(|i| own.com_vel[i] + err[i][1]),
        };
        (state, gate)
    }

    fn step_inner(&mut self, m: &Measurement) -> Result<(TickReport, [f64; 3]), PlannerError> {
        let t = self.planner.time();
        // The planner's own LIP state now (its last segment's end): the open-loop fallback.
        let own = self.planner.sample(t)?;
        let raw = self.measured(m);
        let (measured, gate) = self.corrected(&own, m, &raw);
        self.stats.feedback_ticks += usize::from(gate && self.opts.feedback);
        if self.opts.feedback {
            // The measurement as it is, for the planner's step timing (not fed to the MPC).
            self.planner.observe(raw);
        }
        let rep = match self.planner.tick(self.opts.feedback.then_some(&measured)) {
            Ok(rep) => rep,
            Err(PlannerError::Mpc(e)) if self.opts.feedback => {
                self.stats.fallback_ticks += 1;
                if self.stats.first_fallback.is_none() {
                    self.stats.first_fallback = Some(format!("t = {t:.3} s: {e}"));
                }
                self.planner.tick(Some(&ComState { pos: own.com, vel: own.com_vel }))?
            }
            Err(e) => return Err(e),
        };
        self.stats.speculative_ticks += usize::from(rep.speculative);
        let shift = rep.dcm_shift[0].hypot(rep.dcm_shift[1]);
        if shift > 0.0 {
            self.stats.dcm_projected_ticks += 1;
            self.stats.max_dcm_shift_m = self.stats.max_dcm_shift_m.max(shift);
        }
        let next = self.planner.sample(rep.reference.t + self.planner.config().mpc.dt)?;
        Ok((rep, next.com))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meas(time: f64, contact: [bool; 4]) -> Measurement {
        Measurement { time, com: [0.0; 3], com_vel: [0.0; 3], feet: [[0.0; 3]; 4], foot_contact: contact }
    }

    #[test]
    fn deadband_removes_the_band_and_keeps_the_sign() {
        assert_eq!(deadband(0.001, 0.002), 0.0);
        assert_eq!(deadband(-0.0015, 0.002), 0.0);
        assert!((deadband(0.005, 0.002) - 0.003).abs() < 1e-15);
        assert!((deadband(-0.005, 0.002) + 0.003).abs() < 1e-15);
        assert_eq!(deadband(0.3, 0.0), 0.3);
    }

    #[test]
    fn settle_time_leaves_the_last_fifth_of_a_second_open() {
        assert!((settle_time(0.3) - 0.1).abs() < 1e-15);
        assert_eq!(settle_time(0.1), 0.0);
        assert_eq!(settle_time(0.0), 0.0);
        assert!((settle_time(0.5) - 0.3).abs() < 1e-15);
    }

    /// The gate opens `settle` s after the plan's four feet came down, only while the robot has
    /// them down too, and closes at the next lift-off.
    #[test]
    fn gate_opens_after_the_settle_time_of_a_measured_four_feet_phase() {
        let mut g = Gate::default();
        let all = [true; 4];
        let two = [true, false, false, true];
        // Plan lifts two feet at 0.5 s: closed.
        assert!(!g.update(two, &meas(0.5, two), true, 0.1));
        // Four feet planned again at 1.0 s: closed until 1.1 s.
        assert!(!g.update(all, &meas(1.0, all), true, 0.1));
        assert!(!g.update(all, &meas(1.09, all), true, 0.1));
        assert!(g.update(all, &meas(1.1, all), true, 0.1));
        // The robot lost a foot: closed.
        assert!(!g.update(all, &meas(1.2, two), true, 0.1));
        assert!(g.update(all, &meas(1.21, all), true, 0.1));
        // Off: always open, even in a two-feet phase.
        assert!(g.update(two, &meas(1.3, two), false, 0.1));
    }

    fn stage(opts: ControlOptions) -> PlanStage {
        let cfg = quadgait_planner::PlannerConfig::seed(quadgait_planner::Gait::Trot, 0.0, 0.15);
        let planner = Planner::new(cfg).expect("seed trot");
        PlanStage::new(planner, opts, FrameMap { x0: 0.44, foot_radius: 0.031 })
    }

    /// A 5 mm CoM error in the settled four-feet phase is fed back less the 2 mm deadband; in a
    /// two-feet phase, or inside the band, the planner keeps its own state.
    #[test]
    fn fed_state_is_the_own_state_plus_the_gated_deadbanded_error() {
        let mut s = stage(ControlOptions::default());
        let own = s.planner().sample(0.0).expect("own state");
        let mut m = meas(0.2, [true; 4]);
        m.com = [own.com[0] - 0.44 + 0.005, own.com[1] - 0.001, own.com[2]];
        let (fed, gate) = s.fed_state(&own, &m);
        assert!(gate);
        assert!((fed.pos[0] - (own.com[0] + 0.003)).abs() < 1e-12, "{fed:?}");
        assert_eq!(fed.pos[1], own.com[1]);
        assert_eq!(fed.vel, own.com_vel);
        // Same error while the robot stands on a diagonal: not fed.
        let mut two = m;
        two.time = 0.3;
        two.foot_contact = [true, false, false, true];
        let (fed, gate) = s.fed_state(&own, &two);
        assert!(!gate);
        assert_eq!(fed.pos, own.com);
    }

    /// With the velocity gain, the tick's mean velocity (not the instantaneous one) is fed back.
    #[test]
    fn velocity_feedback_uses_the_tick_mean() {
        let opts = ControlOptions { feedback_velocity_gain: 1.0, feedback_gate: false, ..Default::default() };
        let mut s = stage(opts);
        let own = s.planner().sample(0.0).expect("own state");
        let mut m = meas(0.0, [true; 4]);
        m.com = [own.com[0] - 0.44, own.com[1], own.com[2]];
        m.com_vel = [9.0, 9.0, 0.0];
        let _ = s.fed_state(&own, &m);
        m.time = 0.01;
        m.com[1] += 0.001; // 0.1 m/s over the tick
        let (fed, _) = s.fed_state(&own, &m);
        assert!((fed.vel[1] - (own.com_vel[1] + 0.1)).abs() < 1e-9, "{fed:?}");
    }

    /// Without feedback the stage is the planner open loop: the same references tick by tick.
    #[test]
    fn without_feedback_the_stage_plans_open_loop() {
        let mut s = stage(ControlOptions { feedback: false, ..Default::default() });
        let mut p = Planner::new(quadgait_planner::PlannerConfig::seed(quadgait_planner::Gait::Trot, 0.0, 0.15))
            .expect("seed trot");
        let mut m = meas(0.0, [true; 4]);
        m.com = [0.3, 0.2, 0.5]; // far off: ignored
        for k in 0..50 {
            m.time = 0.01 * k as f64;
            let out = s.step(&m);
            let a = out.report.expect("tick").reference;
            let b = p.tick(None).expect("tick").reference;
            assert_eq!(a.com, b.com, "tick {k}");
            assert_eq!(out.stats.feedback_ticks, 0);
        }
    }
}
