//! The walking controller: the IS-MPC planner ([`quadgait_planner::Planner`]) closed on DART's
//! measured CoM, a whole-body IK per MPC tick, and the trial's gait figures.
//!
//! # Frames
//! The planner works in the seed's frame: the initial CoM ground projection at (length/2, 0),
//! feet as ground points (z = 0 standing). The trial's stance puts the CoM over the world origin
//! and the foot sphere centres at z = r (foot radius). One map, used both ways:
//! `world = planner − (length/2, 0, 0)` for the CoM and ZMP, and `world = planner − (length/2, 0, −r)`
//! for the feet (a ground point lifted by r is the sphere centre). Velocities are the same in both.
//!
//! # One tick (every `mpc.timestep`)
//! 1. planner tick ([`PlanStage`], on a planner thread: the loop hands it this tick's state and
//!    waits for this tick's output; while the IK and the physics run the thread solves the next
//!    QP ahead, [`WalkOptions::solve_ahead`]; [`WalkOptions::pipeline`] instead runs it one tick
//!    behind) from a CoM state: with `mpc.feedback` (default) the planner's own LIP state
//!    corrected by the measured CoM position, `c_fb = c_own + α·dz(c_measured − c_own)` with a
//!    2 mm per-axis deadband dz and α = 1, applied only when the plan and DART both have the four
//!    feet down, in the last 0.2 s of the four-feet phase ([`settle_time`]; from 0.1 s into the
//!    default trot's); the velocity stays the planner's (α_v = 0). A fed state the QP
//!    cannot capture is moved into the QP's feasible DCM interval (`mpc.project_dcm`, velocity
//!    only). Measured (figures in the report): full position + velocity feedback every tick makes
//!    the trots fall within 3.3-5.7 s and the walks' QPs fail (clarabel: insufficient progress)
//!    within 3.5-4.1 s (touchdown spikes of 0.1–0.2 m/s in the measured CoM velocity,
//!    ±2 cm roll about the support diagonal during two-feet swings, against a ±1 cm ZMP square;
//!    without the projection the QP turned infeasible within 1.4 s), and so does the velocity
//!    error beyond a 0.05 m/s deadband in quad support (3 of the 9 regression trials fail); a gain
//!    of 0.3 on the walk headings sweep passed 27 of 36 (5 fell). The planner alone shows why the
//!    trot cannot take it: 0.01 m/s sideways kicks every 0.5 s, fed as measured velocity, drift a
//!    phi = 0 trot 1.0 m sideways in 20 s through 22 foot replacements (0.10 m with the
//!    replacement off; 0.02 m/s kicks halt its QP; `cargo run --release -p quadgait-planner
//!    --example kick_response`): the re-placed pair moves the crossing along the standing
//!    diagonal, so a sideways correction is also a 1.7x longer fore-aft one, and later steps keep
//!    their displacements. Without
//!    feedback the planner runs open loop on its LIP; a QP that still fails from the fed state
//!    falls back to the own state for that tick;
//! 2. IK targets: CoM = planner's CoM; base level with yaw 0; stance feet (the planner's contact
//!    flags) where they last stood on the ground in this stance ([`StanceFeet::Measured`]; a
//!    planned stance foot not yet down goes to its foothold) or at their planned footholds;
//!    swing feet on the planner's swing profile (shifted to start where the foot stood with
//!    [`WalkOptions::blend_liftoff`]), except that one DART finds on the ground in the
//!    second half of its swing stays where it landed ([`WalkOptions::early_touchdown`]). The IK
//!    ([`ik::solve`]) runs a few Newton iterations on a kinematic [`Sim`], warm-started from the
//!    previous tick's solution;
//! 3. joint rates: `v* = Jᵀ (J Jᵀ + λ I)⁻¹ ẋ*` (damped J⁺ ẋ*) with `ẋ* = [ċ*, ω* = 0, ṗ*_feet]`
//!    (stance feet 0) and J the IK's 18 × 18 task Jacobian at the solution;
//! 4. joint angles clamped to the URDF limits. The loop ([`crate::trial::run`]) interpolates
//!    `q*(t) = q* + q̇* (t − t_tick)` every physics step and adds PD and the stance-contact
//!    feedforward with the planner's contact flags as the stance set; with
//!    [`WalkOptions::accel_feedforward`] the contacts also carry `J_com,baseᵀ m c̈*`
//!    ([`trial::accel_base_force`], c̈* the planner's LIP acceleration at the tick, held over it).

use std::sync::mpsc::{Receiver, Sender};
use std::time::Instant;

use nalgebra::{SMatrix, SVector};
use quadgait_planner::{ComState, Planner, PlannerConfig};
use serde::Serialize;

use crate::dart::{rpy_to_rotation, RobotState, Sim, SimConfig, SimState, NDOF};
use crate::error::AppError;
use crate::ik::{self, IkOptions, IkTargets};
use crate::robot::Robot;
use crate::trial::{self, Controller, PushSpec, Reference, TrialConfig, TrialFoothold, TrialOutcome};

/// Where the IK puts the stance feet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StanceFeet {
    /// At their measured sphere centres (the IK then commands the body relative to where the
    /// feet really are: base position and yaw feedback).
    Measured,
    /// At the planned footholds (+ r).
    Planned,
}

/// Controller settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkOptions {
    /// Give the planner the measured CoM (state feedback, gated: module docs) (`mpc.feedback`).
    pub feedback: bool,
    pub stance_feet: StanceFeet,
    /// Newton iterations of the IK per tick (warm start).
    pub ik_iterations: usize,
    /// IK damping λ, m² (`control.ik_damping`).
    pub ik_damping: f64,
    /// State given to the planner: `c_fb = c_own + α (c_measured − c_own)` for the position
    /// (α = this) and the velocity ([`WalkOptions::feedback_gain_vel`]), c_own the planner's own
    /// LIP state at the tick. 1 = plain state feedback.
    pub feedback_gain: f64,
    pub feedback_gain_vel: f64,
    /// Velocity fed back: the mean over the last tick `(c_k − c_{k−1}) / (t_k − t_{k−1})`
    /// (true) or DART's instantaneous CoM velocity (false).
    pub velocity_tick_mean: bool,
    /// Feed the measured state back only when the plan and DART both have the four feet down
    /// and the last contact change is `settle_s` old (else the tick plans from its own state).
    pub quad_gate: bool,
    /// s. From a scenario: [`settle_time`] of its four-feet phase.
    pub settle_s: f64,
    /// Position deadband d (m): the planner gets `c_own + α·sign(e)·max(|e| − d, 0)` per axis,
    /// e = c_measured − c_own; errors within d are left to the whole-body tracking. Default 2 mm:
    /// with 5 mm the trot at 0.10 m steps tipped about its support diagonals at 30, 60, 135 and
    /// −135 deg (slip and 80 N m), the whole-body tracking does not remove a CoM error there.
    pub deadband_m: f64,
    /// Velocity deadband (m/s), as [`WalkOptions::deadband_m`] for the velocity error.
    pub deadband_vel: f64,
    /// With the pipeline: the CoM reference of tick k starts from tick k's measurement,
    /// `c_own(k) + α·dz(c_meas(k) − c_own(k))` (the reference a same-tick planner would start
    /// from), while the QP's ZMP and footsteps come from the state of tick k − 1.
    pub late_feedback: bool,
    /// With the pipeline: carry the position error one tick on with the measured velocity
    /// error, `e(k) = e(k−1) + δ (v_meas − v_own)(k−1)`, before the deadband (else held).
    pub lag_predict: bool,
    /// Physics steps between reads of DART's dynamics terms for the feedforward (held in
    /// between). Default 1: the read (h and the foot Jacobians) costs about 10 % of DART's
    /// step (callgrind), and holding it over 5 steps (`QUADGAIT_DYN_PERIOD=5`) made the headings
    /// sweep pass 31 of 36 (2 fell, 0.15 m steps at 120 and 300 deg; 80 N m peaks) against 36.
    pub dynamics_period: u64,
    /// Start each swing where the foot stood (`control.swing_from_measured`): with
    /// o = p_measured − p_planned at lift-off, the swing target is `p(s) + (1 − h(s)) o` and its
    /// velocity `ṗ(s) − h'(s) o / T`, `h(s) = 3 s² − 2 s³` the profile's horizontal blend (the
    /// planned profile from the measured foot to the planned foothold). Off, a foot that landed
    /// early (up to half a step short, [`WalkOptions::early_touchdown`]) jumps to its planned
    /// foothold at lift-off: the trot at 90 deg with 0.25 m steps jumped 17 cm, put 80 N m on the
    /// lifting legs, flung the foot 3 cm above its apex and fell at 5.4 s. Default off: the planner
    /// does not learn where an early foot stands, and a jump back to the plan at lift-off is what
    /// brings the trot's stance back to the plan's shape after a push (in
    /// `a_push_that_raises_changed_re_places_the_feet_and_the_trot_walks_on` a hind foot held down
    /// by the rolled body scuffed through its swing and stopped 24 cm short of its foothold).
    pub blend_liftoff: bool,
    /// Run the planner on its own thread as a one-tick pipeline ([`PlanStage`]): tick k's
    /// reference comes from the measured state of tick k − 1. Default off (`QUADGAIT_PIPELINE=1`
    /// turns it on): with the 2 mm deadband the one-tick latency made trot_phi90 fall (9.4 s) and
    /// trot_phi45 and the trot at -135 deg meet an infeasible QP, while the same-tick planner
    /// passes them all; on this 2-core machine it also gave no speed (20 s trot 9.15 s vs 8.91 s).
    pub pipeline: bool,
    /// Run the open-loop reference planner (plan figures) on its own thread during the trial
    /// instead of after it; same function, same inputs, same figures. Default off: on the 2-core
    /// machine, with the planner thread busy too, it slowed the loop (`wall_s` 9.2 → 13.1 s) for no
    /// gain in the whole run (13.3 → 13.2 s); `QUADGAIT_REF_THREAD=1` turns it on.
    pub reference_thread: bool,
    /// Run the planner on a second thread, same tick: the controller hands it the state and
    /// waits for this tick's output; while the controller runs the IK and the physics steps the
    /// thread solves the next tick's QP ahead for the planner's own predicted state
    /// ([`Planner::speculate`]), and the next tick moves that solution to the measured state
    /// along its exact sensitivity when the active set holds, else solves afresh. No latency:
    /// only where and when the QP is solved changes. `QUADGAIT_SOLVE_AHEAD=0` turns it off.
    pub solve_ahead: bool,
    /// With [`WalkOptions::solve_ahead`]: both threads poll for their hand-over for up to
    /// 2 ms before they block (`recv_spinning`). Off (`QUADGAIT_SPIN=0`, what `quadgait
    /// sweep` sets for its trials when it runs several at once) when more threads than cores
    /// run: the headings sweep with 2 jobs took 3 min 58 s polling against 2 min 25 s blocking.
    pub spin_wait: bool,
    /// The stance contacts also push the base for the planner's CoM acceleration c̈* = η²(c* − z*):
    /// [`Reference::base_force`] = `J_com,baseᵀ m c̈*` (J_com at the tick's IK solution, m the
    /// robot's mass) (`control.accel_feedforward`).
    pub accel_feedforward: bool,
    /// A swing foot DART finds on the ground in the second half of its swing (the body rolled
    /// toward it about the support diagonal) stops where it landed instead of being dragged
    /// along the rest of its swing path, and stands there when its stance begins
    /// (`QUADGAIT_EARLY=0` turns it off). Measured (headings sweep, 36 trots): off, 9 feet slid
    /// 2.1-2.7 cm after such scuffs (27 of 36 passed); on, the largest slide is 7.5 mm (36 of 36).
    pub early_touchdown: bool,
}

impl Default for WalkOptions {
    fn default() -> Self {
        WalkOptions {
            feedback: true,
            stance_feet: StanceFeet::Measured,
            ik_iterations: 3,
            ik_damping: 3e-4,
            feedback_gain: 1.0,
            feedback_gain_vel: 0.0,
            velocity_tick_mean: true,
            quad_gate: true,
            settle_s: 0.1,
            blend_liftoff: false,
            deadband_m: 0.002,
            deadband_vel: 0.0,
            lag_predict: false,
            late_feedback: true,
            dynamics_period: 1,
            pipeline: false,
            reference_thread: false,
            solve_ahead: true,
            spin_wait: true,
            accel_feedforward: false,
            early_touchdown: true,
        }
    }
}

/// What one tick saw and asked, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickLog {
    /// s.
    pub t: f64,
    /// Measured CoM, m.
    pub com_measured: [f64; 3],
    /// Measured CoM velocity, m/s.
    pub com_vel_measured: [f64; 3],
    /// Planner's CoM reference at `t`, m.
    pub com_ref: [f64; 3],
    /// m/s.
    pub com_vel_ref: [f64; 3],
    /// Planner's CoM reference at the next tick's time from this tick's segment, m.
    pub com_predicted: [f64; 3],
    /// Planner's ZMP at `t`, m (ground).
    pub zmp: [f64; 2],
    /// Signed distance of the planner's ZMP to the planned support polygon (feet in contact), m:
    /// positive inside; a two-feet support is a segment (margin = −distance to it).
    pub zmp_margin: f64,
    /// MPC solve wall time, µs.
    pub solve_us: f64,
    pub changed: bool,
    /// Largest IK position miss after the tick's iterations, m.
    pub ik_miss: f64,
    /// The plan had three or four feet in stance and DART measured at most two on the ground.
    pub support_lost: bool,
}

/// A walk's (or a trot's four-feet phase's) support lost: the plan has at least three feet in
/// stance, DART measures at most two on the ground (the robot stands on a diagonal or less).
pub fn support_lost(plan_contact: &[bool; 4], measured: &[bool; 4]) -> bool {
    let count = |c: &[bool; 4]| c.iter().filter(|&&x| x).count();
    count(plan_contact) >= 3 && count(measured) <= 2
}

/// Map from the planner's frame to the world (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMap {
    /// Planner x of the world origin: length/2, m.
    pub x0: f64,
    /// Foot sphere radius, m.
    pub foot_radius: f64,
}

impl FrameMap {
    /// CoM or ZMP point: `world = planner − (x0, 0, 0)`, m.
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] - self.x0, p[1], p[2]]
    }
    /// Foot ground point to sphere centre: `world = planner − (x0, 0, −r)`, m.
    pub fn foot(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] - self.x0, p[1], p[2] + self.foot_radius]
    }
    /// World CoM to the planner's frame: `planner = world + (x0, 0, 0)`, m.
    pub fn to_planner(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] + self.x0, p[1], p[2]]
    }
}

/// The planner + IK controller of a gait trial.
pub struct WalkController {
    planner: PlanSlot,
    opts: WalkOptions,
    map: FrameMap,
    ik_sim: Sim,
    last: RobotState,
    limits: [(f64, f64); 12],
    /// One entry per tick.
    pub log: Vec<TickLog>,
    /// Wall time in the IK and the rate solve, s.
    pub ik_wall_s: f64,
    /// Wall time the controller's thread spent on the planner: the ticks themselves without
    /// the pipeline, waiting for the planner thread with it, s.
    pub planner_wait_s: f64,
    /// Wall time in the planner ticks (on whichever thread they ran), s; set by [`run_gait`].
    pub planner_wall_s: f64,
    /// Wall time solving ahead on the second thread ([`WalkOptions::solve_ahead`]), s; set by [`run_gait`].
    pub planner_ahead_wall_s: f64,
    /// The planner's counters after the last tick the controller used.
    pub stats: PlanStats,
    swing_time: f64,
    prev_contact: [bool; 4],
    last_reference: Reference,
    halted: Option<String>,
    /// Per leg: lift-off time (s) and offset measured − planned foot (m).
    liftoff: [(f64, [f64; 3]); 4],
    /// Per leg: where the foot last stood in its current planned stance (world, m); None before
    /// its touchdown.
    stood: [Option<[f64; 3]>; 4],
    /// Per leg: where a swing foot touched the ground early (second half of its swing), m.
    early: [Option<[f64; 3]>; 4],
    /// The contact gate of [`WalkOptions::late_feedback`].
    late_gate: Gate,
    /// kg.
    total_mass: f64,
}

/// The planner thread has ended (its channel closed).
fn planner_stopped() -> AppError {
    AppError::Input { key: "planner".into(), reason: "the planner thread stopped".into() }
}

fn planner_err(e: quadgait_planner::PlannerError) -> AppError {
    AppError::Input { key: "planner".into(), reason: e.to_string() }
}

/// What the planner stage takes from one measured state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanInput {
    /// s.
    pub time: f64,
    /// Measured CoM, m, world.
    pub com: [f64; 3],
    /// m/s, world.
    pub com_vel: [f64; 3],
    /// DART's foot contacts, LEGS order.
    pub foot_contact: [bool; 4],
}

impl PlanInput {
    pub fn of(st: &SimState) -> PlanInput {
        PlanInput { time: st.time, com: st.com, com_vel: st.com_vel, foot_contact: st.foot_contact }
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
    /// Ticks where the planner re-placed feet ([`Planner::changed_count`]).
    pub changed_count: usize,
    /// Ticks whose fed state the MPC moved into its feasible DCM interval (`mpc.project_dcm`).
    pub dcm_projected_ticks: usize,
    /// Largest such DCM move, m.
    pub max_dcm_shift_m: f64,
    /// Ticks whose QP was solved ahead and moved to the measured state ([`WalkOptions::solve_ahead`]).
    pub speculative_ticks: usize,
    /// QPs solved again with clarabel's robust settings ([`Planner::robust_solves`]).
    pub robust_solves: usize,
    /// Axis QPs by method, the solves ahead included ([`Planner::qp_counts`]).
    pub qp_counts: quadgait_planner::QpCounts,
}

/// What one planner tick gives the controller.
#[derive(Debug, Clone)]
pub struct PlanOutput {
    /// The tick's report, or why the planner failed ("planner failed at t s: ...").
    pub report: Result<quadgait_planner::TickReport, String>,
    /// The stage's counters after this tick.
    pub stats: PlanStats,
    /// The planner's CoM at the next tick's time from this tick's segment (planner frame), m.
    pub next_com: [f64; 3],
    /// The planner's own state at this tick's time before the feedback (planner frame).
    pub own: Option<quadgait_planner::Reference>,
}

/// The contact gate of the feedback (module docs): open when the plan and DART both have the
/// four feet down and the plan's last contact change is `settle_s` old (always open without
/// [`WalkOptions::quad_gate`]).
#[derive(Debug, Clone, Copy)]
struct Gate {
    last_contact: [bool; 4],
    last_switch: f64,
}

impl Gate {
    fn new() -> Gate {
        Gate { last_contact: [true; 4], last_switch: 0.0 }
    }

    /// Updates with the plan's contacts at the measurement `m`; whether the gate is open.
    fn update(&mut self, plan_contact: [bool; 4], m: &PlanInput, opts: &WalkOptions) -> bool {
        if plan_contact != self.last_contact {
            self.last_switch = m.time;
            self.last_contact = plan_contact;
        }
        !opts.quad_gate
            || (plan_contact == [true; 4]
                && m.foot_contact == [true; 4]
                && m.time - self.last_switch >= opts.settle_s - 1e-9)
    }
}

/// [`WalkOptions::settle_s`] for a four-feet phase of `four_feet` s (step time − swing time):
/// `max(four_feet − 0.2, 0)`, s, so the gate is open for the last 0.2 s of the phase (all of a
/// shorter one). 0.1 s for the default trot (0.3 s phase). Measured against the fixed 0.1 s it
/// replaces: with 1 s steps (0.3 s) the measured sway re-placed feet 27-70 times and turned the
/// trot 5-6 deg off its heading at 30, 150, 210 and 330 deg; with 0.6 s steps (0) the gate had
/// opened on one tick a step and the trot saturated a knee at 60, 120, 240 and 300 deg (0.033 s
/// and 0.05 s still saturated it at 90 and 270 deg).
pub fn settle_time(four_feet: f64) -> f64 {
    (four_feet - 0.2).max(0.0)
}

/// `sign(e) · max(|e| − d, 0)`.
fn deadband(e: f64, d: f64) -> f64 {
    e.signum() * (e.abs() - d).max(0.0)
}

/// The lift-off offset's weight `1 − h(s)` in a swing target, `elapsed` s into a swing of
/// `swing_time` s (`s = elapsed / swing_time` clamped to [0, 1]), and its rate `−h'(s) / T`,
/// 1/s ([`WalkOptions::blend_liftoff`]; (0, 0) when off).
pub fn liftoff_weight(on: bool, elapsed: f64, swing_time: f64) -> (f64, f64) {
    if !on {
        return (0.0, 0.0);
    }
    let s = (elapsed / swing_time).clamp(0.0, 1.0);
    (1.0 - s * s * (3.0 - 2.0 * s), -6.0 * s * (1.0 - s) / swing_time)
}

/// The pure-Rust half of the walking controller: the IS-MPC planner with the gated measured-CoM
/// feedback (module docs, step 1). No DART inside, so it can run on its own thread.
///
/// # Which state a tick sees
/// Without the pipeline tick k plans from the state measured at tick k:
/// `c_fb(k) = c_own(k) + α·dz(c_meas(k) − c_own(k))`. With the pipeline ([`WalkOptions::pipeline`])
/// tick k is computed during the physics steps between ticks k − 1 and k from the state measured
/// at tick k − 1: its error against the planner's own state *at that tick* is carried onto the
/// own state at tick k, `c_fb(k) = c_own(k) + α·dz(c_meas(k−1) − c_own(k−1))`, and the contact
/// gate looks at tick k − 1 (a one-tick-old measurement, as on a robot whose planner finishes one
/// period late). Tick 0 is planned from the state at t = 0 either way.
pub struct PlanStage {
    planner: Planner,
    opts: WalkOptions,
    map: FrameMap,
    /// The planner's own state at the previous call (the pipeline's reference for the error).
    own_prev: Option<quadgait_planner::Reference>,
    gate: Gate,
    /// The previous measurement's time and CoM (world), for the tick-mean velocity.
    prev_meas: Option<(f64, [f64; 3])>,
    /// Wall time in the planner ticks, s.
    pub wall_s: f64,
    /// Ticks whose QP from the measured state was infeasible (planned from the own LIP state).
    pub fallback_ticks: usize,
    /// When and why the first fallback happened.
    pub first_fallback: Option<String>,
    /// Ticks that fed the measured state back.
    pub feedback_ticks: usize,
    /// [`PlanStats::dcm_projected_ticks`].
    pub dcm_projected_ticks: usize,
    /// [`PlanStats::max_dcm_shift_m`], m.
    pub max_dcm_shift_m: f64,
    /// [`PlanStats::speculative_ticks`].
    pub speculative_ticks: usize,
    /// Wall time solving ahead ([`WalkOptions::solve_ahead`], on the second thread), s.
    pub ahead_wall_s: f64,
}

impl PlanStage {
    pub fn new(planner: Planner, opts: WalkOptions, map: FrameMap) -> PlanStage {
        PlanStage {
            planner,
            opts,
            map,
            own_prev: None,
            gate: Gate::new(),
            prev_meas: None,
            wall_s: 0.0,
            fallback_ticks: 0,
            first_fallback: None,
            feedback_ticks: 0,
            dcm_projected_ticks: 0,
            max_dcm_shift_m: 0.0,
            speculative_ticks: 0,
            ahead_wall_s: 0.0,
        }
    }

    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// One planner tick from the measured state `m` (its time: see the type's docs). With
    /// `lagged` the error is taken against the own state of the previous call.
    pub fn step(&mut self, m: &PlanInput, lagged: bool) -> PlanOutput {
        let w0 = Instant::now();
        let out = self.step_inner(m, lagged);
        self.wall_s += w0.elapsed().as_secs_f64();
        out
    }

    /// Solves the next tick's QP ahead ([`Planner::speculate`]), timed in `ahead_wall_s`.
    pub fn solve_ahead(&mut self) {
        let w0 = Instant::now();
        self.planner.speculate();
        self.ahead_wall_s += w0.elapsed().as_secs_f64();
    }

    fn stats(&self) -> PlanStats {
        PlanStats {
            fallback_ticks: self.fallback_ticks,
            first_fallback: self.first_fallback.clone(),
            feedback_ticks: self.feedback_ticks,
            changed_count: self.planner.changed_count(),
            dcm_projected_ticks: self.dcm_projected_ticks,
            max_dcm_shift_m: self.max_dcm_shift_m,
            speculative_ticks: self.speculative_ticks,
            robust_solves: self.planner.robust_solves(),
            qp_counts: self.planner.qp_counts(),
        }
    }

    fn step_inner(&mut self, m: &PlanInput, lagged: bool) -> PlanOutput {
        let t = self.planner.time();
        let fail = |stage: &Self, e: quadgait_planner::PlannerError| PlanOutput {
            report: Err(format!("planner failed at {t:.3} s: {e}")),
            stats: stage.stats(),
            next_com: [f64::NAN; 3],
            own: None,
        };
        // The planner's own LIP state now (its last segment's end): the open-loop fallback.
        let own = match self.planner.sample(t) {
            Ok(o) => o,
            Err(e) => return fail(self, e),
        };
        // The own state the measurement is compared with: at the measurement's tick.
        let base = if lagged { self.own_prev.unwrap_or(own) } else { own };
        self.own_prev = Some(own);
        let gate = self.gate.update(base.contact, m, &self.opts);
        let (a, b) = if gate { (self.opts.feedback_gain, self.opts.feedback_gain_vel) } else { (0.0, 0.0) };
        self.feedback_ticks += usize::from(gate && self.opts.feedback);
        let mp = self.map.to_planner(m.com);
        let vel = match self.prev_meas {
            Some((t0, c0)) if self.opts.velocity_tick_mean && m.time > t0 => {
                std::array::from_fn(|i| (m.com[i] - c0[i]) / (m.time - t0))
            }
            _ => m.com_vel,
        };
        self.prev_meas = Some((m.time, m.com));
        let (d, dv) = (self.opts.deadband_m, self.opts.deadband_vel);
        let dead = |e: f64| deadband(e, d);
        let dead_v = |e: f64| deadband(e, dv);
        // Error of the measurement against the own state at its time; with the pipeline and
        // velocity feedback it is carried one tick on by the LIP's free motion
        // (e' = cosh(ηδ) e + sinh(ηδ)/η ė, ė' = η sinh(ηδ) e + cosh(ηδ) ė), else held.
        let h = if lagged && self.opts.lag_predict { self.planner.config().mpc.dt } else { 0.0 };
        let mut err: [[f64; 2]; 3] = std::array::from_fn(|i| {
            let ev = vel[i] - base.com_vel[i];
            [a * dead(mp[i] - base.com[i] + h * ev), b * dead_v(ev)]
        });
        if lagged && b > 0.0 {
            let eta = self.planner.eta();
            let x = eta * self.planner.config().mpc.dt;
            let (ch, sh) = (x.cosh(), x.sinh());
            for e in &mut err {
                *e = [ch * e[0] + sh / eta * e[1], eta * sh * e[0] + ch * e[1]];
            }
        }
        let measured = ComState {
            pos: std::array::from_fn(|i| own.com[i] + err[i][0]),
            vel: std::array::from_fn(|i| own.com_vel[i] + err[i][1]),
        };
        let rep = match self.planner.tick(self.opts.feedback.then_some(&measured)) {
            Ok(rep) => rep,
            Err(quadgait_planner::PlannerError::Mpc(e)) if self.opts.feedback => {
                // An infeasible QP from the measured state: this tick plans from the planner's own
                // state instead (counted in `fallback_ticks`).
                self.fallback_ticks += 1;
                if self.first_fallback.is_none() {
                    self.first_fallback = Some(format!("t = {t:.3} s: {e}"));
                }
                match self.planner.tick(Some(&ComState { pos: own.com, vel: own.com_vel })) {
                    Ok(rep) => rep,
                    Err(e) => return fail(self, e),
                }
            }
            Err(e) => return fail(self, e),
        };
        self.speculative_ticks += usize::from(rep.speculative);
        let shift = rep.dcm_shift[0].hypot(rep.dcm_shift[1]);
        if shift > 0.0 {
            self.dcm_projected_ticks += 1;
            self.max_dcm_shift_m = self.max_dcm_shift_m.max(shift);
        }
        match self.planner.sample(rep.reference.t + self.planner.config().mpc.dt) {
            Ok(next) => PlanOutput { report: Ok(rep), stats: self.stats(), next_com: next.com, own: Some(own) },
            Err(e) => fail(self, e),
        }
    }
}

/// Where the controller's planner runs.
enum PlanSlot {
    /// On the controller's thread, one tick from the current state.
    Local(Box<PlanStage>),
    /// On a planner thread ([`run_gait`]), one tick behind: the output of the state sent last
    /// tick is waiting in `rx`; `first` holds tick 0's output (planned locally).
    Remote { tx: Option<Sender<PlanInput>>, rx: Receiver<PlanOutput>, first: Option<Box<PlanOutput>> },
    /// On a planner thread ([`WalkOptions::solve_ahead`]), same tick: the state goes out and
    /// this tick's output comes back; between ticks the thread solves the next QP ahead.
    Ahead { tx: Option<Sender<PlanInput>>, rx: Receiver<PlanOutput>, spin: bool },
    /// Moved out (after the trial).
    Gone,
}

impl WalkController {
    /// A controller starting from the solved stance `start` (the robot is there at t = 0).
    /// `length` is the scenario's robot.length (planner frame offset, m).
    fn new(
        planner: PlanSlot,
        robot: &Robot,
        sim_cfg: &SimConfig,
        start: RobotState,
        length: f64,
        swing_time: f64,
        opts: WalkOptions,
    ) -> Result<WalkController, AppError> {
        if opts.ik_iterations == 0 {
            return Err(AppError::Input { key: "ik_iterations".into(), reason: "must be >= 1".into() });
        }
        if !(length.is_finite() && length > 0.0) {
            return Err(AppError::Input { key: "robot.length".into(), reason: format!("{length} m is not > 0") });
        }
        let ik_sim = Sim::from_robot(robot.clone(), sim_cfg)?;
        let limits = std::array::from_fn(|i| robot.joints.get(i).map_or((-f64::MAX, f64::MAX), |j| (j.lower, j.upper)));
        Ok(WalkController {
            planner,
            opts,
            map: FrameMap { x0: length / 2.0, foot_radius: robot.foot_radius },
            ik_sim,
            last: start,
            limits,
            log: Vec::new(),
            ik_wall_s: 0.0,
            planner_wait_s: 0.0,
            planner_wall_s: 0.0,
            planner_ahead_wall_s: 0.0,
            stats: PlanStats::default(),
            swing_time,
            prev_contact: [true; 4],
            last_reference: Reference {
                joint_q: start.joint_q,
                joint_dq: [0.0; 12],
                stance: [true; 4],
                base_force: [0.0; 6],
            },
            halted: None,
            liftoff: [(0.0, [0.0; 3]); 4],
            stood: [None; 4],
            early: [None; 4],
            late_gate: Gate::new(),
            total_mass: robot.total_mass,
        })
    }

    /// The planner failed at `t`: remember why (the loop stops, [`Controller::halted`]) and hold
    /// the last reference for the step the loop still takes.
    fn halt(&mut self, why: String) -> Reference {
        self.halted = Some(why);
        self.last_reference
    }

    /// The planner output for the tick at state `st`: computed now (local) or the one the
    /// planner thread computed from the previous tick's state, after handing it `st`.
    fn plan(&mut self, st: &SimState) -> Result<PlanOutput, AppError> {
        let w0 = Instant::now();
        let out = match &mut self.planner {
            PlanSlot::Local(stage) => stage.step(&PlanInput::of(st), false),
            PlanSlot::Remote { tx, rx, first } => {
                let out = match first.take() {
                    Some(o) => *o,
                    None => rx.recv().map_err(|_| planner_stopped())?,
                };
                // Hand over this tick's state for the next tick (a closed channel only means
                // the planner thread has stopped; the next recv reports it).
                if let Some(tx) = tx {
                    let _ = tx.send(PlanInput::of(st));
                }
                out
            }
            PlanSlot::Ahead { tx, rx, spin } => {
                tx.as_ref().ok_or_else(planner_stopped)?.send(PlanInput::of(st)).map_err(|_| planner_stopped())?;
                if *spin { recv_spinning(rx) } else { rx.recv() }.map_err(|_| planner_stopped())?
            }
            PlanSlot::Gone => {
                return Err(AppError::Input { key: "planner".into(), reason: "planner already taken".into() })
            }
        };
        self.planner_wait_s += w0.elapsed().as_secs_f64();
        Ok(out)
    }

    pub fn frame_map(&self) -> FrameMap {
        self.map
    }

    /// [`WalkOptions::late_feedback`] applies: feedback on, the planner one tick behind.
    fn late_feedback(&self) -> bool {
        self.opts.feedback && self.opts.late_feedback && matches!(self.planner, PlanSlot::Remote { .. })
    }

    /// Stop handing states to the planner thread (it then ends).
    fn close(&mut self) {
        if let PlanSlot::Remote { tx, .. } | PlanSlot::Ahead { tx, .. } = &mut self.planner {
            *tx = None;
        }
    }

    /// The local planner stage, moved out (None with the pipeline).
    fn take_stage(&mut self) -> Option<PlanStage> {
        match std::mem::replace(&mut self.planner, PlanSlot::Gone) {
            PlanSlot::Local(stage) => Some(*stage),
            other => {
                self.planner = other;
                None
            }
        }
    }
}

impl Controller for WalkController {
    fn dynamics_period(&self) -> u64 {
        self.opts.dynamics_period
    }

    fn tick(&mut self, st: &SimState) -> Result<Reference, AppError> {
        let out = self.plan(st)?;
        self.stats = out.stats.clone();
        let rep = match out.report {
            Ok(rep) => rep,
            Err(why) => return Ok(self.halt(why)),
        };
        let mut r = rep.reference;
        // Pipeline: the QP saw the state of the previous tick; the CoM reference starts from
        // this tick's measurement instead (same gate and deadband, velocity kept).
        if let (true, Some(own)) = (self.late_feedback(), out.own) {
            let m = PlanInput::of(st);
            let a = if self.late_gate.update(own.contact, &m, &self.opts) { self.opts.feedback_gain } else { 0.0 };
            let mp = self.map.to_planner(st.com);
            for ((c, o), p) in r.com.iter_mut().zip(own.com).zip(mp).take(2) {
                *c = o + a * deadband(p - o, self.opts.deadband_m);
            }
        }
        let w1 = Instant::now();

        // At lift-off the offset o = p_measured − p_planned is recorded; with
        // [`WalkOptions::blend_liftoff`] the swing target is p_planned(s) + (1 − h(s)) o.
        let swing_time = self.swing_time;
        for leg in 0..4 {
            if !r.contact[leg] && self.prev_contact[leg] {
                let p = self.map.foot(r.feet[leg]);
                self.liftoff[leg] = (st.time, std::array::from_fn(|k| st.feet[leg][k] - p[k]));
            }
        }
        self.prev_contact = r.contact;
        // Where each foot stands, or landed early in its swing (module docs, step 2).
        for leg in 0..4 {
            if r.contact[leg] {
                if st.foot_contact[leg] {
                    self.stood[leg] = Some(st.feet[leg]);
                } else if self.stood[leg].is_none() {
                    // Landed early in its swing: it stands there (not at its foothold) from the start.
                    self.stood[leg] = self.early[leg];
                }
                self.early[leg] = None;
            } else {
                self.stood[leg] = None;
                let s = (st.time - self.liftoff[leg].0) / swing_time;
                if self.opts.early_touchdown && self.early[leg].is_none() && st.foot_contact[leg] && s >= 0.5 {
                    self.early[leg] = Some(st.feet[leg]);
                }
            }
        }
        let early = self.early;
        let stood = self.stood;
        // Per leg: the lift-off offset's weight in the swing target and its rate.
        let blend: [(f64, f64); 4] = std::array::from_fn(|leg| {
            liftoff_weight(self.opts.blend_liftoff, st.time - self.liftoff[leg].0, swing_time)
        });
        let feet: [[f64; 3]; 4] = std::array::from_fn(|leg| {
            if r.contact[leg] {
                // A planned stance foot not yet down (late touchdown) goes to its foothold: held
                // at its measured position it would stay in the air. Once down, a foot that
                // bounces off the ground is held where it last stood: sent to its foothold it
                // was pulled toward it at every bounce and slid the landing error (2-3 cm).
                match (self.opts.stance_feet, stood[leg]) {
                    (StanceFeet::Measured, Some(p)) => p,
                    _ => self.map.foot(r.feet[leg]),
                }
            } else {
                let p = self.map.foot(r.feet[leg]);
                let (o, w) = (self.liftoff[leg].1, blend[leg].0);
                match early[leg] {
                    Some(e) => [e[0], e[1], p[2]],
                    None => std::array::from_fn(|k| p[k] + w * o[k]),
                }
            }
        });
        let targets = IkTargets { com: self.map.point(r.com), base_rotation: rpy_to_rotation([0.0; 3]), feet };
        let opt = IkOptions {
            damping: self.opts.ik_damping,
            max_iterations: self.opts.ik_iterations,
            tolerance: 1e-7,
            max_step: 0.2,
        };
        let sol = ik::solve(&mut self.ik_sim, &self.last, &targets, &opt)?;
        // Rates from the task velocities at the solution (ik::solve leaves the Sim there).
        let j = sol.task_jacobian;
        let mut xd = SVector::<f64, NDOF>::zeros();
        xd[0] = r.com_vel[0];
        xd[1] = r.com_vel[1];
        for leg in 0..4 {
            if !r.contact[leg] {
                let (o, dw) = (self.liftoff[leg].1, blend[leg].1);
                for k in 0..3 {
                    xd[6 + 3 * leg + k] =
                        if early[leg].is_some() && k < 2 { 0.0 } else { r.feet_vel[leg][k] + dw * o[k] };
                }
            }
        }
        let a = j * j.transpose() + SMatrix::<f64, NDOF, NDOF>::identity() * self.opts.ik_damping;
        let v = match a.lu().solve(&xd) {
            Some(y) => j.transpose() * y,
            None => SVector::<f64, NDOF>::zeros(),
        };
        let mut joint_q = sol.state.joint_q;
        for (q, (lo, hi)) in joint_q.iter_mut().zip(self.limits) {
            *q = q.clamp(lo, hi);
        }
        let joint_dq: [f64; 12] = std::array::from_fn(|i| if v[6 + i].is_finite() { v[6 + i] } else { 0.0 });
        self.last = RobotState { joint_q, ..sol.state };
        self.ik_wall_s += w1.elapsed().as_secs_f64();
        let z = self.map.point([r.zmp[0], r.zmp[1], 0.0]);
        let feet2: [nalgebra::Vector2<f64>; 4] =
            std::array::from_fn(|l| nalgebra::Vector2::new(r.feet[l][0], r.feet[l][1]));
        let airborne: Vec<quadgait_planner::Leg> =
            quadgait_planner::Leg::ALL.into_iter().filter(|l| !r.contact[l.index()]).collect();
        let zmp_margin =
            quadgait_footplan::support_margin(&feet2, &airborne, nalgebra::Vector2::new(r.zmp[0], r.zmp[1]))
                .unwrap_or(f64::NAN);
        self.log.push(TickLog {
            zmp_margin,
            com_predicted: self.map.point(out.next_com),
            t: st.time,
            com_measured: st.com,
            com_ref: self.map.point(r.com),
            com_vel_measured: st.com_vel,
            com_vel_ref: r.com_vel,
            zmp: [z[0], z[1]],
            solve_us: rep.solve_us,
            changed: rep.changed,
            ik_miss: sol.position_miss,
            support_lost: support_lost(&r.contact, &st.foot_contact),
        });
        let base_force = if self.opts.accel_feedforward {
            trial::accel_base_force(&j, self.total_mass, r.com_acc)
        } else {
            [0.0; 6]
        };
        self.last_reference = Reference { joint_q, joint_dq, stance: r.contact, base_force };
        Ok(self.last_reference)
    }

    fn halted(&self) -> Option<String> {
        self.halted.clone()
    }
}

/// Median, 99th percentile (nearest rank) and maximum, µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolveStats {
    pub median: f64,
    pub p99: f64,
    pub max: f64,
}

/// Median, p99 (nearest rank: the ⌈0.99 n⌉-th smallest) and max of finite samples; zeros when none.
pub fn solve_stats(v: &[f64]) -> SolveStats {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return SolveStats { median: 0.0, p99: 0.0, max: 0.0 };
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
    SolveStats { median: trial::median(&s), p99: s[rank - 1], max: s[n - 1] }
}

/// One pass/fail figure: `ok = value <= limit`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criterion {
    pub value: f64,
    pub limit: f64,
    pub ok: bool,
}

impl Criterion {
    /// `ok` when `value <= limit` (a NaN value fails).
    pub fn at_most(value: f64, limit: f64) -> Criterion {
        Criterion { value, limit, ok: value <= limit }
    }
    /// `ok` when `value < limit` (a NaN value fails).
    pub fn below(value: f64, limit: f64) -> Criterion {
        Criterion { value, limit, ok: value < limit }
    }
}

/// The dynamic-realizability criteria of a gait trial (issue 4 point 4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criteria {
    /// Seconds short of the duration after a fall or a planner failure (0 = ran to the end), limit 0.
    pub fell_s: Criterion,
    /// |distance / plan_distance − 1|, limit 0.20.
    pub distance_error: Criterion,
    /// |heading − plan_heading|, degrees (wrapped to [0, 180]), limit 5.
    pub heading_error_deg: Criterion,
    /// Largest stance-foot slide, m, limit 0.02.
    pub foot_slip_m: Criterion,
    /// Largest applied |τ|, N m, must stay below the URDF effort limit (saturation fails).
    pub peak_joint_torque_nm: Criterion,
}

impl Criteria {
    pub fn all_ok(&self) -> bool {
        [self.fell_s, self.distance_error, self.heading_error_deg, self.foot_slip_m, self.peak_joint_torque_nm]
            .iter()
            .all(|c| c.ok)
    }
}

/// Gait figures added to summary.json (flattened into it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitMetrics {
    /// |CoM_end − CoM_start| in the ground plane, m.
    pub distance_m: f64,
    /// atan2 of that displacement, degrees.
    pub heading_deg: f64,
    /// Displacement of the planner's own CoM (open loop on its LIP, same plan, same time), m.
    pub plan_distance_m: f64,
    pub plan_heading_deg: f64,
    /// RMS over the ticks of |measured CoM − planned CoM| (xy, the open-loop plan), m.
    pub com_tracking_rmse_m: f64,
    /// RMS over the ticks of |measured CoM − the CoM the previous tick predicted| (xy), m.
    pub com_tick_error_rmse_m: f64,
    pub mpc_ticks: usize,
    pub mpc_solve_us: SolveStats,
    pub changed_count: usize,
    /// Ticks planned from the planner's own state after an infeasible QP from the measured one.
    pub mpc_fallback_ticks: usize,
    /// Ticks that fed the measured CoM state to the planner.
    pub mpc_feedback_ticks: usize,
    /// Ticks whose fed CoM state was moved into the QP's feasible DCM interval (`mpc.project_dcm`).
    pub mpc_dcm_projected_ticks: usize,
    /// Largest of those DCM moves, m.
    pub mpc_max_dcm_shift_m: f64,
    /// Ticks whose QP was solved ahead and moved to the measured state ([`WalkOptions::solve_ahead`]).
    pub mpc_speculative_ticks: usize,
    /// QPs that clarabel's tuned settings failed numerically, solved again with equilibration
    /// and iterative refinement.
    pub mpc_robust_solves: usize,
    /// Axis QPs (two a tick, plus those solved ahead) solved from the last tick's active set
    /// without clarabel (`SolverOptions::active_set`).
    pub mpc_active_set_qps: usize,
    /// Axis QPs solved by clarabel.
    pub mpc_clarabel_qps: usize,
    pub mpc_first_fallback: Option<String>,
    /// Largest IK position miss after a tick's iterations, m.
    pub max_ik_miss_m: f64,
    /// Smallest signed ZMP support margin over the ticks (see [`TickLog::zmp_margin`]), m.
    pub min_zmp_support_margin_m: f64,
    /// Ticks with the support lost ([`support_lost`]).
    pub support_lost_ticks: usize,
    /// Wall time in the planner ticks / in the IK, s.
    pub planner_wall_s: f64,
    pub ik_wall_s: f64,
    /// Wall time the loop's thread spent on the planner, s: = planner_wall_s without the
    /// pipeline; with it the waits for the planner thread.
    pub planner_wait_s: f64,
    /// The planner ran on its own thread one tick behind ([`WalkOptions::pipeline`]).
    pub planner_pipeline: bool,
    /// Wall time solving QPs ahead on the second thread, s (not in `planner_wall_s`).
    pub planner_ahead_wall_s: f64,
    /// Wall time of the open-loop reference run, s: after the trial by default, on its own
    /// thread during it with [`WalkOptions::reference_thread`]; not in `wall_s` either way.
    pub reference_run_wall_s: f64,
    /// The step length the plan took (`gait.step_length` cut to `gait.max_step_length`), m.
    pub step_length_m: f64,
    /// `gait.step_length` as given, m.
    pub requested_step_length_m: f64,
    pub passed: bool,
    pub criteria: Criteria,
}

/// Planar displacement `b − a`: (distance m, heading degrees).
pub fn displacement(a: [f64; 3], b: [f64; 3]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    (dx.hypot(dy), dy.atan2(dx).to_degrees())
}

/// |a − b| wrapped to [0, 180] degrees.
pub fn heading_error_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The planner run open loop (its own LIP) for `ticks` MPC ticks: the CoM reference at each
/// tick time, world frame (one entry per tick). Stops early, with what it has, at the first
/// planner failure (the trial's figures then compare over the shorter span).
pub fn open_loop_com(cfg: &PlannerConfig, map: FrameMap, ticks: usize) -> Result<Vec<[f64; 3]>, AppError> {
    let mut p = Planner::new(cfg.clone()).map_err(planner_err)?;
    let mut out = Vec::with_capacity(ticks + 1);
    for _ in 0..ticks {
        match p.tick(None) {
            Ok(rep) => out.push(map.point(rep.reference.com)),
            Err(_) => break,
        }
    }
    Ok(out)
}

/// Gait figures of a finished trial. `plan_com[k]` is the open-loop plan at tick k, `end` the
/// trial's final state (CoM measured at `summary.duration_s`).
pub fn gait_metrics(
    summary: &trial::Summary,
    ctrl: &WalkController,
    plan_com: &[[f64; 3]],
    plan_end: [f64; 3],
    effort_limit: f64,
    duration: f64,
) -> GaitMetrics {
    let (distance_m, heading_deg) = displacement(summary.com_start, summary.com_end);
    let plan_start = plan_com.first().copied().unwrap_or(summary.com_start);
    let (plan_distance_m, plan_heading_deg) = displacement(plan_start, plan_end);
    let xy_err = |a: [f64; 3], b: [f64; 3]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let rms = |sum: f64, n: usize| if n > 0 { (sum / n as f64).sqrt() } else { 0.0 };
    let n = ctrl.log.len().min(plan_com.len());
    let sum: f64 = (0..n).map(|k| xy_err(ctrl.log[k].com_measured, plan_com[k])).sum();
    let com_tracking_rmse_m = rms(sum, n);
    // With feedback the reference at tick k+1 is the measured CoM itself; compare the measured CoM
    // there with what tick k's reference segment predicted for that time.
    let mut tick_sum = 0.0;
    let mut tick_n = 0;
    for w in ctrl.log.windows(2) {
        tick_sum += xy_err(w[1].com_measured, w[0].com_predicted);
        tick_n += 1;
    }
    let solve: Vec<f64> = ctrl.log.iter().map(|l| l.solve_us).collect();
    let criteria = Criteria {
        fell_s: Criterion::at_most(
            if summary.fell || summary.halted.is_some() { (duration - summary.duration_s).max(1e-3) } else { 0.0 },
            0.0,
        ),
        distance_error: Criterion::at_most(
            if plan_distance_m > 1e-9 { (distance_m / plan_distance_m - 1.0).abs() } else { distance_m },
            0.20,
        ),
        heading_error_deg: Criterion::at_most(heading_error_deg(heading_deg, plan_heading_deg), 5.0),
        foot_slip_m: Criterion::below(summary.max_foot_slip_m, 0.02),
        peak_joint_torque_nm: Criterion::below(summary.peak_joint_torque_nm, effort_limit),
    };
    GaitMetrics {
        distance_m,
        heading_deg,
        plan_distance_m,
        plan_heading_deg,
        com_tracking_rmse_m,
        com_tick_error_rmse_m: rms(tick_sum, tick_n),
        mpc_ticks: ctrl.log.len(),
        mpc_solve_us: solve_stats(&solve),
        changed_count: ctrl.stats.changed_count,
        mpc_fallback_ticks: ctrl.stats.fallback_ticks,
        mpc_feedback_ticks: ctrl.stats.feedback_ticks,
        mpc_dcm_projected_ticks: ctrl.stats.dcm_projected_ticks,
        mpc_max_dcm_shift_m: ctrl.stats.max_dcm_shift_m,
        mpc_speculative_ticks: ctrl.stats.speculative_ticks,
        mpc_robust_solves: ctrl.stats.robust_solves,
        mpc_active_set_qps: ctrl.stats.qp_counts.active_set,
        mpc_clarabel_qps: ctrl.stats.qp_counts.clarabel,
        mpc_first_fallback: ctrl.stats.first_fallback.clone(),
        max_ik_miss_m: ctrl.log.iter().fold(0.0, |m, l| m.max(l.ik_miss)),
        min_zmp_support_margin_m: ctrl
            .log
            .iter()
            .map(|l| l.zmp_margin)
            .filter(|m| m.is_finite())
            .fold(f64::INFINITY, f64::min),
        support_lost_ticks: ctrl.log.iter().filter(|l| l.support_lost).count(),
        planner_wall_s: ctrl.planner_wall_s,
        planner_wait_s: ctrl.planner_wait_s,
        planner_pipeline: matches!(ctrl.planner, PlanSlot::Remote { .. }),
        planner_ahead_wall_s: ctrl.planner_ahead_wall_s,
        ik_wall_s: ctrl.ik_wall_s,
        reference_run_wall_s: 0.0,
        step_length_m: 0.0,
        requested_step_length_m: 0.0,
        passed: criteria.all_ok(),
        criteria,
    }
}

impl WalkOptions {
    /// `mpc.feedback`, `control.ik_damping`, `control.accel_feedforward` and
    /// `control.swing_from_measured` of a scenario, other settings default.
    pub fn of_scenario(s: &quadgait_scenario::Scenario) -> WalkOptions {
        let mut o = WalkOptions {
            feedback: s.mpc.feedback,
            ik_damping: s.control.ik_damping,
            accel_feedforward: s.control.accel_feedforward(s.gait.kind),
            blend_liftoff: s.control.swing_from_measured,
            settle_s: settle_time(s.gait.step_time() - s.gait.swing_time()),
            ..WalkOptions::default()
        };
        // Development knobs (measured in the report), not scenario keys.
        let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite());
        if let Some(v) = env("QUADGAIT_FB_POS") {
            o.feedback_gain = v.clamp(0.0, 1.0);
        }
        if let Some(v) = env("QUADGAIT_FB_VEL") {
            o.feedback_gain_vel = v.clamp(0.0, 1.0);
        }
        if std::env::var("QUADGAIT_VEL_INSTANT").is_ok() {
            o.velocity_tick_mean = false;
        }
        if let Some(v) = env("QUADGAIT_IK_ITERS") {
            o.ik_iterations = (v as usize).max(1);
        }
        if let Some(v) = env("QUADGAIT_SETTLE") {
            o.settle_s = v.max(0.0);
        }
        if let Some(v) = env("QUADGAIT_DYN_PERIOD") {
            o.dynamics_period = (v as u64).max(1);
        }
        if let Ok(v) = std::env::var("QUADGAIT_LATE_FEEDBACK") {
            o.late_feedback = v != "0";
        }
        if let Ok(v) = std::env::var("QUADGAIT_LAG_PREDICT") {
            o.lag_predict = v != "0";
        }
        if let Some(v) = env("QUADGAIT_VEL_DEADBAND") {
            o.deadband_vel = v.max(0.0);
        }
        if let Some(v) = env("QUADGAIT_DEADBAND") {
            o.deadband_m = v.max(0.0);
        }
        if std::env::var("QUADGAIT_NO_GATE").is_ok() {
            o.quad_gate = false;
        }
        if let Ok(v) = std::env::var("QUADGAIT_PIPELINE") {
            o.pipeline = v != "0";
        }
        if let Ok(v) = std::env::var("QUADGAIT_SPIN") {
            o.spin_wait = v != "0";
        }
        if let Ok(v) = std::env::var("QUADGAIT_SOLVE_AHEAD") {
            o.solve_ahead = v != "0";
        }
        if let Ok(v) = std::env::var("QUADGAIT_REF_THREAD") {
            o.reference_thread = v != "0";
        }
        if let Ok(v) = std::env::var("QUADGAIT_EARLY") {
            o.early_touchdown = v != "0";
        }
        if std::env::var("QUADGAIT_STANCE_PLANNED").is_ok() {
            o.stance_feet = StanceFeet::Planned;
        }
        o
    }
}

/// `disturbance.*` as the physically equivalent force on the base: `F = m_total · a` (N, world
/// x/y) on the disturbance window. The planner's LIP then gets no disturbance of its own: with
/// feedback it sees the push through the measured CoM. Both a push and a disturbance set is an error.
pub fn disturbance_push(
    s: &quadgait_scenario::Scenario,
    total_mass: f64,
    push: PushSpec,
) -> Result<PushSpec, AppError> {
    let d = &s.disturbance;
    if !(d.duration > 0.0 && d.accel != [0.0; 2]) {
        return Ok(push);
    }
    if push.duration > 0.0 {
        return Err(AppError::Input {
            key: "disturbance".into(),
            reason: format!("{}: push.* and disturbance.* together are not supported in a trial", s.source.display()),
        });
    }
    Ok(PushSpec {
        start: d.start,
        duration: d.duration,
        force: [total_mass * d.accel[0], total_mass * d.accel[1], 0.0],
    })
}

/// The trial loop with the planner on a second thread: one tick behind with
/// [`WalkOptions::pipeline`] ([`PlanStage`] docs: tick k plans from the state of tick k − 1; tick
/// 0 is planned here from the initial state), else same tick with [`WalkOptions::solve_ahead`].
/// Deterministic: the controller always waits for tick k's output before it hands over the
/// state of tick k (lagged) or k + 1 (same tick), so the planner sees the same inputs in the
/// same order on every run. The lagged thread computes one tick more than the trial uses; the
/// reported counters are those of the last tick used.
#[allow(clippy::too_many_arguments)]
fn run_threaded(
    sim: &mut Sim,
    mut stage: PlanStage,
    robot: &Robot,
    cfg: &TrialConfig,
    start: RobotState,
    length: f64,
    swing_time: f64,
    opts: &WalkOptions,
) -> Result<(TrialOutcome, WalkController, PlanStage), AppError> {
    let lagged = opts.pipeline;
    let spin = !lagged && opts.spin_wait;
    let (first, first_wait) = if lagged {
        let st0 = sim.state()?;
        let w0 = Instant::now();
        let first = stage.step(&PlanInput::of(&st0), false);
        (Some(Box::new(first)), w0.elapsed().as_secs_f64())
    } else {
        (None, 0.0)
    };
    let (tx_in, rx_in) = std::sync::mpsc::channel::<PlanInput>();
    let (tx_out, rx_out) = std::sync::mpsc::channel::<PlanOutput>();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            while let Ok(m) = if spin { recv_spinning(&rx_in) } else { rx_in.recv() } {
                if tx_out.send(stage.step(&m, lagged)).is_err() {
                    break;
                }
                if !lagged {
                    // The next QP, while the controller runs the IK and the physics steps.
                    stage.solve_ahead();
                }
            }
            stage
        });
        let slot = if lagged {
            PlanSlot::Remote { tx: Some(tx_in), rx: rx_out, first }
        } else {
            PlanSlot::Ahead { tx: Some(tx_in), rx: rx_out, spin }
        };
        // On an error the controller (and with it the sender) is dropped: the worker then ends.
        let run = WalkController::new(slot, robot, &cfg.sim, start, length, swing_time, *opts).and_then(|mut ctrl| {
            ctrl.planner_wait_s = first_wait;
            let outcome = trial::run(sim, &mut ctrl, cfg);
            ctrl.close();
            outcome.map(|o| (o, ctrl))
        });
        let stage = worker
            .join()
            .map_err(|_| AppError::Input { key: "planner".into(), reason: "the planner thread panicked".into() });
        let (outcome, ctrl) = run?;
        Ok((outcome, ctrl, stage?))
    })
}

/// The trial loop with the planner local or on a second thread ([`WalkOptions::pipeline`],
/// [`WalkOptions::solve_ahead`]); returns the planner stage back with the outcome.
#[allow(clippy::too_many_arguments)]
fn run_loop(
    sim: &mut Sim,
    stage: PlanStage,
    robot: &Robot,
    cfg: &TrialConfig,
    start: RobotState,
    length: f64,
    swing_time: f64,
    opts: &WalkOptions,
) -> Result<(TrialOutcome, WalkController, PlanStage), AppError> {
    if opts.pipeline || opts.solve_ahead {
        return run_threaded(sim, stage, robot, cfg, start, length, swing_time, opts);
    }
    let slot = PlanSlot::Local(Box::new(stage));
    let mut ctrl = WalkController::new(slot, robot, &cfg.sim, start, length, swing_time, *opts)?;
    let outcome = trial::run(sim, &mut ctrl, cfg)?;
    let stage = ctrl
        .take_stage()
        .ok_or_else(|| AppError::Input { key: "planner".into(), reason: "the planner stage is gone".into() })?;
    Ok((outcome, ctrl, stage))
}

/// `rx.recv()`, polling for up to [`SPIN_S`] first: a planner hand-over is due within about a
/// tick, and waking a blocked thread cost about 0.1 ms per tick here (20 s walk: the loop's
/// thread spent 0.22-0.28 s on the planner blocking, 0.04 s polling; overhead 41 → 31 %).
fn recv_spinning<T>(rx: &Receiver<T>) -> Result<T, std::sync::mpsc::RecvError> {
    let t0 = Instant::now();
    loop {
        match rx.try_recv() {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::TryRecvError::Disconnected) => return Err(std::sync::mpsc::RecvError),
            Err(std::sync::mpsc::TryRecvError::Empty) if t0.elapsed().as_secs_f64() < SPIN_S => std::hint::spin_loop(),
            Err(std::sync::mpsc::TryRecvError::Empty) => return rx.recv(),
        }
    }
}

/// Longest poll of [`recv_spinning`], s.
const SPIN_S: f64 = 2e-3;

/// Moves the calling thread to Linux's `SCHED_IDLE` policy: it then runs only when a core has
/// nothing else to run, so it takes no time from the trial loop's threads. Returns whether the
/// policy was set (always false off Linux); a failure only leaves the thread at normal priority.
fn idle_priority() -> bool {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: plain syscall on the calling thread (pid 0) with a valid parameter struct.
        unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

/// A gait trial of a loaded scenario with the walking controller: stance IK, planner, the loop,
/// then the open-loop reference run for the plan figures, the footholds and the per-frame ZMP.
pub fn run_gait(
    scenario: &quadgait_scenario::Scenario,
    mut cfg: TrialConfig,
    opts: &WalkOptions,
) -> Result<(TrialOutcome, Robot), AppError> {
    let mut sim = Sim::load(&scenario.robot.urdf, &cfg.sim)?;
    let r = &scenario.robot;
    let stance = trial::solve_stance(
        &mut sim,
        &scenario.source,
        r.com_height,
        r.length,
        r.half_width,
        scenario.control.ik_damping,
    )?;
    sim.set_state(&stance.state)?;
    let robot = sim.robot().clone();
    cfg.push = disturbance_push(scenario, robot.total_mass, cfg.push)?;
    let mut pcfg = crate::setup::planner_config(scenario)?;
    pcfg.disturbance = None;
    // The open-loop reference run after the trial solves with the scenario's layout.
    let ref_cfg = pcfg.clone();
    if opts.pipeline || opts.solve_ahead {
        // The planner's second thread is the second core's work already: its two QPs run one
        // after the other (the same figures either way).
        pcfg.mpc.layout = quadgait_planner::QpLayout::PerAxis;
    }
    let planner = Planner::new(pcfg.clone()).map_err(planner_err)?;
    let map = FrameMap { x0: r.length / 2.0, foot_radius: robot.foot_radius };
    let swing_time = pcfg.timing.swing_time;
    let stage = PlanStage::new(planner, *opts, map);
    // The open-loop reference run needs only the plan and the tick count; a trial never runs
    // more than ⌈duration / mpc.timestep⌉ ticks, and the run is a sequence of ticks, so its first
    // ticks + 1 entries are those of a run of ticks + 1 (the same figures either way).
    let max_ticks = (cfg.duration / cfg.mpc_timestep).ceil().max(0.0) as usize;
    let (loop_result, reference) = std::thread::scope(|scope| {
        let reference = opts.reference_thread.then(|| {
            scope.spawn(|| {
                // On the core the loop leaves idle: SCHED_IDLE, and both axes on this thread.
                idle_priority();
                let mut serial = pcfg.clone();
                serial.mpc.layout = quadgait_planner::QpLayout::PerAxis;
                let w0 = Instant::now();
                (open_loop_com(&serial, map, max_ticks + 1), w0.elapsed().as_secs_f64())
            })
        });
        let run = run_loop(&mut sim, stage, &robot, &cfg, stance.state, r.length, swing_time, opts);
        (run, reference.map(|h| h.join()))
    });
    let (mut outcome, mut ctrl, stage) = loop_result?;
    // Each tick's row was logged at the state the controller ticked on (same time).
    for (row, l) in outcome.rows.iter_mut().zip(&ctrl.log) {
        if row.time == l.t {
            row.reference = Some(trial::RowReference {
                com_vel: [l.com_vel_measured[0], l.com_vel_measured[1]],
                com_ref: l.com_ref,
                com_vel_ref: [l.com_vel_ref[0], l.com_vel_ref[1]],
                zmp: l.zmp,
                changed: l.changed,
            });
        }
    }
    ctrl.planner_wall_s = stage.wall_s;
    ctrl.planner_ahead_wall_s = stage.ahead_wall_s;
    let w0 = Instant::now();
    let ticks = ctrl.log.len();
    let (mut plan_com, ref_wall) = match reference {
        Some(Ok((com, wall))) => (com?, wall),
        Some(Err(_)) => {
            return Err(AppError::Input { key: "planner".into(), reason: "the reference thread panicked".into() })
        }
        None => (open_loop_com(&ref_cfg, map, ticks + 1)?, 0.0),
    };
    plan_com.truncate(ticks + 1);
    // The plan's CoM at the trial's final time: the open-loop reference at that tick (the loop
    // ends on a tick boundary when it runs to the end).
    let end_tick =
        ((outcome.summary.duration_s / cfg.mpc_timestep).round() as usize).min(plan_com.len().saturating_sub(1));
    let plan_end = plan_com.get(end_tick).copied().unwrap_or(outcome.summary.com_start);
    let effort = robot.effort_limits().iter().copied().fold(f64::INFINITY, f64::min);
    let mut m = gait_metrics(&outcome.summary, &ctrl, &plan_com, plan_end, effort, cfg.duration);
    m.reference_run_wall_s = if opts.reference_thread { ref_wall } else { w0.elapsed().as_secs_f64() };
    (m.step_length_m, m.requested_step_length_m) = (scenario.gait.planned_step_length(), scenario.gait.step_length);
    outcome.summary.gait = Some(m);
    let timing = stage.planner().config().timing;
    outcome.footholds = stage
        .planner()
        .footholds(outcome.summary.duration_s)
        .iter()
        .map(|f| {
            let p = map.point([f.pos[0], f.pos[1], 0.0]);
            TrialFoothold {
                leg: f.leg.index(),
                xy: [p[0], p[1]],
                t_touchdown: f.step.map(|k| timing.step_start(k) + timing.swing_time),
            }
        })
        .collect();
    if let Ok(path) = std::env::var("QUADGAIT_WALK_LOG") {
        let mut text = String::from("t,cx,cy,cz,rx,ry,vx,vy,rvx,rvy,zx,zy,solve_us,changed,ik_miss,zmp_margin\n");
        for l in &ctrl.log {
            text.push_str(&format!(
                "{:.3},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.0},{},{:.2e},{:.5}\n",
                l.t,
                l.com_measured[0],
                l.com_measured[1],
                l.com_measured[2],
                l.com_ref[0],
                l.com_ref[1],
                l.com_vel_measured[0],
                l.com_vel_measured[1],
                l.com_vel_ref[0],
                l.com_vel_ref[1],
                l.zmp[0],
                l.zmp[1],
                l.solve_us,
                u8::from(l.changed),
                l.ik_miss,
                l.zmp_margin
            ));
        }
        std::fs::write(&path, text).map_err(|source| AppError::Io { path: path.into(), source })?;
    }
    outcome.zmp = (0..outcome.frames.len()).map(|k| ctrl.log.get(k).map(|l| l.zmp)).collect();
    Ok((outcome, robot))
}
