//! The DART trial loop: the IK stance, a physics loop at the scenario's physics rate with a
//! [`Controller`] called every MPC tick, joint torques every physics step ([`joint_torques`]),
//! pushes, fall detection and the slip meter. It knows no gait: a controller hands it references
//! and, per tick, what the tick's trial.csv row records ([`TickOut`]).

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use quadgait_control::{joint_torques as torque_law, Gains, Reference};
use quadgait_dart::ik::{self, IkOptions, IkSolution, IkTargets};
use quadgait_dart::kinematics::KinematicModel;
use quadgait_dart::{
    joint_names, rpy_to_rotation, BaseState, BodyPose, ControlTerms, Robot, RobotState, Sim, SimConfig, SimState,
};

use crate::error::AppError;
use crate::sensing::Sensor;
use quadgait_scenario::{Plant, Sensing};
use quadgait_terrain::Ground;

/// Upstream standing pose (ANYmal B SRDF "standing"), quadgait order: front
/// knees negative, hind knees positive (the "><" configuration).
pub const STANDING_POSE: [f64; 12] = [
    -0.1, 0.7, -1.0, // LF
    -0.1, -0.7, 1.0, // LH
    0.1, 0.7, -1.0, // RF
    0.1, -0.7, 1.0, // RH
];
/// Base height of the upstream standing pose, m.
pub const STANDING_BASE_Z: f64 = 0.4792;
/// Largest IK miss accepted for a stance, m.
pub const STANCE_TOLERANCE: f64 = 1e-4;

/// What a controller's tick gives the loop: the joint references until the next tick, and what
/// trial.csv's row of this tick records of the controller (None: no columns of its own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOut {
    pub reference: Reference,
    pub record: Option<RowReference>,
}

/// A controller, called once per MPC tick (every `mpc_timestep`); the loop turns its
/// [`Reference`] into torques every physics step ([`joint_torques`]). A controller that needs IK
/// runs it on its own kinematic body ([`ik::KinematicBody`]): [`ik::solve`] moves the body it is
/// given.
pub trait Controller {
    /// References for the interval starting at `state.time`.
    fn tick(&mut self, state: &SimState) -> Result<TickOut, AppError>;

    /// Joint torques of this physics step computed by the controller itself (a torque-level
    /// controller reading the simulator's dynamics), or None for the loop's PD law on the
    /// references (the default).
    fn step_torques(&mut self, _state: &SimState, _sim: &Sim) -> Result<Option<[f64; 12]>, AppError> {
        Ok(None)
    }

    /// Whether [`Controller::step_torques`] computes the torques (else the loop's PD law does, on
    /// the Rust model's terms). Only such a controller gets a model Sim kept at the sensed state
    /// when the plant or the sensing differ from the model. False by default.
    fn computes_torques(&self) -> bool {
        false
    }

    /// Whether [`Controller::step_torques`] needs the CoM every physics step (the loop then reads
    /// the full state each step instead of only at the ticks). False by default.
    fn needs_com_every_step(&self) -> bool {
        false
    }

    /// Why the controller cannot go on (e.g. its planner failed); the loop then stops at the
    /// tick and reports it in [`Summary::halted`]. None by default.
    fn halted(&self) -> Option<String> {
        None
    }
}

/// Issue 2's controller: hold the IK stance on all four feet.
#[derive(Debug, Clone)]
pub struct StandController {
    pub reference: Reference,
}

impl StandController {
    pub fn new(joint_q: [f64; 12]) -> Self {
        StandController { reference: Reference::hold(joint_q) }
    }
}

impl Controller for StandController {
    fn tick(&mut self, _state: &SimState) -> Result<TickOut, AppError> {
        Ok(TickOut { reference: self.reference, record: None })
    }
}

/// The torque law of `quadgait-control` at the simulated state with DART's h and foot Jacobians.
pub fn joint_torques(reference: &Reference, state: &SimState, d: &ControlTerms, g: &Gains) -> [f64; 12] {
    torque_law(reference, &state.joint_q(), &state.joint_dq(), &d.coriolis_gravity, &d.foot_jacobians, g)
}

/// An external force on the base, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PushSpec {
    /// s.
    pub start: f64,
    /// s; 0 = none.
    pub duration: f64,
    /// N.
    pub force: [f64; 3],
}

impl PushSpec {
    /// Force at time `t` (s): `force` on [start, start + duration), else 0.
    pub fn at(&self, t: f64) -> [f64; 3] {
        if self.duration > 0.0 && t >= self.start - 1e-12 && t < self.start + self.duration - 1e-12 {
            self.force
        } else {
            [0.0; 3]
        }
    }
}

/// Fall thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallLimits {
    /// Base origin below this height over the ground under it, m.
    pub min_base_height: f64,
    /// |roll| or |pitch| beyond this, degrees.
    pub max_tilt_deg: f64,
}

/// Everything the loop needs.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialConfig {
    /// Simulated time, s.
    pub duration: f64,
    /// Controller period, s (a whole number of physics steps).
    pub mpc_timestep: f64,
    pub sim: SimConfig,
    pub gains: Gains,
    pub push: PushSpec,
    pub fall: FallLimits,
    /// What the controller reads of the state (`[sensing]`).
    pub sensing: Sensing,
    /// The ground (`[terrain]`): the fall check measures the base height over it.
    pub ground: Ground,
    /// How the simulated robot differs from the controller's model (`[plant]`).
    pub plant: Plant,
}

impl TrialConfig {
    /// The model Sim [`run`] keeps for a controller computing its own torques, when it needs one:
    /// when the simulated robot differs from the model or the state is not read exactly. None
    /// otherwise.
    pub fn model_sim(&self, robot: &Robot) -> Result<Option<Sim>, AppError> {
        if self.plant.is_model() && self.sensing.is_exact() {
            return Ok(None);
        }
        Ok(Some(Sim::from_robot(robot.clone(), &self.sim)?))
    }
}

/// Stance-foot slip ([`Summary::max_foot_slip_m`]) and travel ([`Summary::max_foot_travel_m`])
/// over each stance the reference plans for a foot, from where it first touched the ground in
/// that stance.
///
/// The feet are spheres of radius `r` on flat ground: the material point at the bottom of a
/// foot moves at `v_c = v + ω × (0, 0, -r) = (v_x - r ω_y, v_y + r ω_x)` (`v` the centre's
/// velocity, `ω` the foot body's angular velocity), zero when the foot rolls. The slide is that
/// point's horizontal displacement, `Δc - r ∫ (ω_y, -ω_x) dt` (`Δc` the centre's, the roll
/// integrated by the trapezoid rule over the steps in contact); the travel is `|Δc|`, rolling
/// included (a shank pitching 0.3 rad over a stance moves a 31 mm foot's centre 9 mm).
#[derive(Debug, Clone)]
pub struct SlipMeter {
    radius: f64,
    legs: [SlipLeg; 4],
}

#[derive(Debug, Clone, Copy, Default)]
struct SlipLeg {
    /// Centre at the stance's first touchdown, m.
    anchor: Option<[f64; 2]>,
    /// `r ∫ (ω_y, -ω_x) dt` since then, m.
    rolled: [f64; 2],
    /// `ω` at the last step in contact, rad/s.
    last_w: Option<[f64; 3]>,
}

impl SlipMeter {
    /// A meter for feet of radius `radius` (m).
    pub fn new(radius: f64) -> SlipMeter {
        SlipMeter { radius, legs: [SlipLeg::default(); 4] }
    }

    /// One physics step of `dt` (s): foot centres (m, world), the foot bodies' angular
    /// velocities (rad/s, world), DART's contacts and the reference's stance set; returns the
    /// largest slide and the largest travel of a stance foot now, m. A planned stance (a swing
    /// foot's scuff is not slip) is measured from its first touchdown on, and the anchor is kept
    /// while the foot chatters on and off the ground, so a slide in small hops counts in full
    /// (the roll only accrues in contact).
    pub fn update(
        &mut self,
        feet: &[[f64; 3]; 4],
        feet_w: &[[f64; 3]; 4],
        contact: &[bool; 4],
        stance: &[bool; 4],
        dt: f64,
    ) -> (f64, f64) {
        let (mut slide, mut travel): (f64, f64) = (0.0, 0.0);
        for (leg, m) in self.legs.iter_mut().enumerate() {
            let xy = [feet[leg][0], feet[leg][1]];
            if !stance[leg] {
                *m = SlipLeg::default();
                continue;
            }
            if m.anchor.is_none() && contact[leg] {
                m.anchor = Some(xy);
            }
            let Some(a) = m.anchor else { continue };
            let w = feet_w[leg];
            if contact[leg] {
                if let Some(w0) = m.last_w {
                    let h = 0.5 * self.radius * dt;
                    m.rolled[0] += h * (w0[1] + w[1]);
                    m.rolled[1] -= h * (w0[0] + w[0]);
                }
                m.last_w = Some(w);
            } else {
                m.last_w = None;
            }
            let d = [xy[0] - a[0], xy[1] - a[1]];
            travel = travel.max(d[0].hypot(d[1]));
            slide = slide.max((d[0] - m.rolled[0]).hypot(d[1] - m.rolled[1]));
        }
        (slide, travel)
    }
}

/// Why a trial stopped early; heights are over the `ground` under the base.
pub fn fall_reason(state: &SimState, limits: &FallLimits, ground: &Ground) -> Option<String> {
    let p = state.base.position;
    let z = p[2] - ground.height_at(p[0], p[1]);
    if z < limits.min_base_height {
        return Some(format!("base height {z:.3} m below fall.min_base_height {} m", limits.min_base_height));
    }
    let [roll, pitch, _] = state.base.rpy();
    let tilt = roll.abs().max(pitch.abs()).to_degrees();
    if tilt > limits.max_tilt_deg {
        return Some(format!(
            "tilt {tilt:.1} deg (roll {:.1}, pitch {:.1}) beyond fall.max_tilt_deg {}",
            roll.to_degrees(),
            pitch.to_degrees(),
            limits.max_tilt_deg
        ));
    }
    if !state.other_contacts.is_empty() {
        return Some(format!("{} touching the ground", state.other_contacts.join(", ")));
    }
    None
}

/// The loop's own figures of a trial (summary.json's physical part).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopFigures {
    pub fell: bool,
    pub fall_time_s: Option<f64>,
    pub fall_reason: Option<String>,
    /// Simulated time reached, s.
    pub duration_s: f64,
    pub com_start: [f64; 3],
    pub com_end: [f64; 3],
    /// Lowest height of the base origin over the ground under it, m.
    pub min_base_height_m: f64,
    /// Largest |roll| or |pitch|, degrees.
    pub max_tilt_deg: f64,
    /// Largest horizontal slide of a stance foot's contact point, m ([`SlipMeter`]): over each
    /// stance the reference plans for a foot, the displacement since its first touchdown of the
    /// material point at the bottom of the foot sphere (the centre's less the rolling), at every
    /// step (a foot that chatters on and off the ground while it slides is still measured).
    pub max_foot_slip_m: f64,
    /// Largest horizontal distance of a stance foot's centre from where it first touched the
    /// ground in that stance, m: the slide plus the sphere's rolling.
    pub max_foot_travel_m: f64,
    /// Largest |τ| applied (after the clamp), N m.
    pub peak_joint_torque_nm: f64,
    /// When the peak torque was applied, s.
    pub peak_joint_torque_time_s: f64,
    /// The joint that applied it (e.g. "RF_KFE").
    pub peak_joint_torque_joint: String,
    /// Wall time of the whole loop, s.
    pub wall_s: f64,
    /// Wall time inside DART's World::step, s.
    pub physics_wall_s: f64,
    /// The loop thread's CPU time inside DART's World::step, s, estimated from every 7th step (the
    /// wall time less its waits for a core: what a sweep's throughput is measured against).
    pub physics_cpu_s: f64,
    /// Simulated time / wall time.
    pub realtime_factor: f64,
    pub physics_steps: u64,
    pub collision: String,
    /// The controller stopped the trial early without a fall (e.g. "planner failed at 10.170 s: ...").
    pub halted: Option<String>,
}

/// One trial.csv row (every MPC tick).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub time: f64,
    pub base_pos: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub base_rpy: [f64; 3],
    pub com: [f64; 3],
    pub feet: [[f64; 3]; 4],
    pub contact: [bool; 4],
    /// What a gait controller asked at this tick (None for a stand or after the last tick).
    pub reference: Option<RowReference>,
    /// Per joint ([`joint_names`] order), the applied torque of largest magnitude over the
    /// physics steps from this row to the next, N m, signed (None on the final row).
    pub tau_peak: Option<[f64; 12]>,
}

/// A gait tick's planner side, world frame: trial.csv's last columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowReference {
    /// Measured CoM velocity (x, y), m/s.
    pub com_vel: [f64; 2],
    /// The planner's CoM reference, m.
    pub com_ref: [f64; 3],
    /// Its velocity (x, y), m/s.
    pub com_vel_ref: [f64; 2],
    /// The planner's ZMP, m.
    pub zmp: [f64; 2],
    /// The planner re-placed feet at this tick.
    pub changed: bool,
}

/// trial.csv's columns after the contacts when a gait controller ran.
pub const REFERENCE_COLUMNS: &str =
    ",com_vx,com_vy,com_ref_x,com_ref_y,com_ref_z,com_vel_ref_x,com_vel_ref_y,zmp_x,zmp_y,changed";

/// Body poses at one instant (for a 3D replay).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// s.
    pub time: f64,
    /// Whole-body CoM, m, world.
    pub com: [f64; 3],
    /// Every robot body's world transform, DART body order (= URDF link
    /// names; shapes per link in [`Robot::links`]).
    pub poses: Vec<BodyPose>,
}

/// A foothold of the trial, world frame of the trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialFoothold {
    /// Leg index in LEGS order: 0 LF, 1 LH, 2 RF, 3 RH.
    pub leg: usize,
    /// Foot centre on the ground, m.
    pub xy: [f64; 2],
    /// Planned touchdown time, s; `None` for a foot already down at the start.
    pub t_touchdown: Option<f64>,
    /// The body's planned yaw when the foot lands, rad.
    pub yaw: f64,
}

/// What the loop produced.
#[derive(Debug, Clone)]
pub struct LoopOutcome {
    pub figures: LoopFigures,
    /// One row per tick, and the final state.
    pub rows: Vec<Row>,
    /// Body poses every MPC tick and at the end; after a fall they go on for [`FALL_SETTLE_S`] more
    /// (the rows and the figures stop at the fall).
    pub frames: Vec<Frame>,
}

fn row(st: &SimState) -> Row {
    Row {
        time: st.time,
        base_pos: st.base.position,
        base_rpy: st.base.rpy(),
        com: st.com,
        feet: st.feet,
        contact: st.foot_contact,
        reference: None,
        tau_peak: None,
    }
}

/// Give the last row the torque peaks gathered since it was written, and start a new gather.
fn close_row_torques(rows: &mut [Row], tick_tau: &mut [f64; 12]) {
    if let Some(last) = rows.last_mut() {
        last.tau_peak = Some(*tick_tau);
    }
    *tick_tau = [0.0; 12];
}

/// Run the loop from the sim's current state: every physics step reads the
/// state, computes torques from the current [`Reference`], applies the push,
/// steps DART once and checks for a fall; the controller is called every
/// `mpc_timestep`. Stops at `duration` or at the first fall.
///
/// The controller sees the state through the [`Sensor`] of `cfg.sensing`, and its dynamics are
/// the model's at the sensed state: the PD law's h and foot Jacobians from the Rust model; a
/// torque-level controller's ([`Controller::computes_torques`]) from a model Sim set to the sensed
/// state when the simulated robot differs from the model or the state is not read exactly
/// ([`TrialConfig::model_sim`]), else from the simulator itself (the same numbers).
pub fn run(sim: &mut Sim, controller: &mut dyn Controller, cfg: &TrialConfig) -> Result<LoopOutcome, AppError> {
    let dt = sim.timestep();
    let per_tick = (cfg.mpc_timestep / dt).round().max(1.0) as u64;
    let n_steps = (cfg.duration / dt).round() as u64;
    let wall0 = Instant::now();
    let phys0 = sim.physics_wall_s();
    let phys_cpu0 = sim.physics_cpu_s();
    let steps0 = sim.step_count();
    // The torque law's h and foot Jacobians: the URDF's, in Rust, at the state the controller
    // sees (the plant's own terms when plant and sensing are the model's, to rounding).
    let terms_model = KinematicModel::from_robot(sim.robot())?;
    let mut model = if controller.computes_torques() { cfg.model_sim(sim.robot())? } else { None };
    let mut st = sim.state()?;
    let com_start = st.com;
    let mut rows = Vec::with_capacity((n_steps / per_tick + 2) as usize);
    let mut frames = Vec::with_capacity(rows.capacity());
    let mut sensor = Sensor::new(cfg.sensing);
    let exact = sensor.is_exact();
    let mut seen = if exact { None } else { Some(sensor.sense(&st)) };
    let first = controller.tick(seen.as_ref().unwrap_or(&st))?;
    let mut reference = first.reference;
    let mut record = first.record;
    let mut t_tick = st.time;
    let mut min_z = st.base.position[2] - cfg.ground.height_at(st.base.position[0], st.base.position[1]);
    let mut max_tilt: f64 = 0.0;
    let (mut max_slip, mut max_travel): (f64, f64) = (0.0, 0.0);
    let mut peak_tau: f64 = 0.0;
    let mut peak_tau_time = st.time;
    let mut peak_tau_joint = 0;
    let mut slip = SlipMeter::new(sim.robot().foot_radius);
    let mut fall: Option<(f64, String)> = None;
    let mut halted: Option<String> = None;
    // The push held by the Sim: set only when it changes (a body lookup by name in the shim).
    let mut push_now: Option<[f64; 3]> = None;
    // A delayed or noisy state may reach a tick from any step: then every step reads the CoM.
    let every_step_com = controller.needs_com_every_step() || !exact;
    // Signed torque of largest magnitude per joint since the last row.
    let mut tick_tau = [0.0_f64; 12];
    for k in 0..n_steps {
        let view = seen.as_ref().unwrap_or(&st);
        if k % per_tick == 0 {
            if k > 0 {
                let out = controller.tick(view)?;
                (reference, record) = (out.reference, out.record);
                t_tick = st.time;
            }
            if let Some(why) = controller.halted() {
                halted = Some(why);
                break;
            }
            close_row_torques(&mut rows, &mut tick_tau);
            rows.push(Row { reference: record, ..row(&st) });
            frames.push(Frame { time: st.time, com: st.com, poses: sim.body_poses() });
        }
        // A torque-level controller computes its own (on DART's dynamics of the model); else the
        // PD law on the Rust model's h and foot Jacobians.
        let terms: &Sim = match model.as_mut() {
            None => sim,
            Some(m) => {
                m.set_qv(&view.q, &view.v)?;
                m
            }
        };
        let tau = match controller.step_torques(view, terms)? {
            Some(tau) => tau,
            None => joint_torques(&reference.at(st.time - t_tick), view, &terms_model.control_terms(view), &cfg.gains),
        };
        let applied = sim.set_joint_torques(&tau)?;
        for (j, t) in applied.iter().enumerate() {
            if t.abs() > peak_tau {
                (peak_tau, peak_tau_time, peak_tau_joint) = (t.abs(), st.time, j);
            }
            if let Some(slot) = tick_tau.get_mut(j).filter(|s| t.abs() > s.abs()) {
                *slot = *t;
            }
        }
        let push = cfg.push.at(st.time);
        if push_now != Some(push) {
            sim.set_base_force(push)?;
            push_now = Some(push);
        }
        sim.step(1)?;
        // The CoM is read where a tick (or the trial's end) uses it; the steps in between need
        // only the base, joints, feet and contacts.
        st = if (k + 1) % per_tick == 0 || every_step_com { sim.state()? } else { sim.state_without_com()? };
        if !exact {
            seen = Some(sensor.sense(&st));
        }
        min_z = min_z.min(st.base.position[2] - cfg.ground.height_at(st.base.position[0], st.base.position[1]));
        let [roll, pitch, _] = st.base.rpy();
        max_tilt = max_tilt.max(roll.abs().max(pitch.abs()).to_degrees());
        let (s, tr) = slip.update(&st.feet, &st.feet_ang_vel, &st.foot_contact, &reference.stance, dt);
        (max_slip, max_travel) = (max_slip.max(s), max_travel.max(tr));
        if let Some(reason) = fall_reason(&st, &cfg.fall, &cfg.ground) {
            fall = Some((st.time, reason));
            break;
        }
    }
    // After a fall or a halt the last read may lack the CoM: read the full state once more.
    let st = sim.state()?;
    close_row_torques(&mut rows, &mut tick_tau);
    rows.push(row(&st));
    frames.push(Frame { time: st.time, com: st.com, poses: sim.body_poses() });
    sim.set_base_force([0.0; 3])?;
    let wall_s = wall0.elapsed().as_secs_f64();
    let duration_s = st.time;
    let figures = LoopFigures {
        fell: fall.is_some(),
        fall_time_s: fall.as_ref().map(|f| f.0),
        fall_reason: fall.map(|f| f.1),
        duration_s,
        com_start,
        com_end: st.com,
        min_base_height_m: min_z,
        max_tilt_deg: max_tilt,
        max_foot_slip_m: max_slip,
        max_foot_travel_m: max_travel,
        peak_joint_torque_nm: peak_tau,
        peak_joint_torque_time_s: peak_tau_time,
        peak_joint_torque_joint: joint_names().get(peak_tau_joint).cloned().unwrap_or_default(),
        wall_s,
        physics_wall_s: sim.physics_wall_s() - phys0,
        physics_cpu_s: sim.physics_cpu_s() - phys_cpu0,
        realtime_factor: if wall_s > 0.0 { duration_s / wall_s } else { 0.0 },
        physics_steps: sim.step_count() - steps0,
        collision: cfg.sim.collision.name().to_string(),
        halted,
    };
    if figures.fell {
        // Frames only: a failure here just ends the replay at the fall.
        let _ = settle_after_fall(sim, &reference, &cfg.gains, per_tick, &mut frames);
    }
    Ok(LoopOutcome { figures, rows, frames })
}

/// Simulated time logged after a fall for the replay (frames only, not rows or summary), s.
pub const FALL_SETTLE_S: f64 = 1.0;

/// After a fall: step [`FALL_SETTLE_S`] more with the last reference held and no push, logging a frame
/// every `per_tick` steps, so that a replay shows where the robot ends up.
fn settle_after_fall(
    sim: &mut Sim,
    reference: &Reference,
    gains: &Gains,
    per_tick: u64,
    frames: &mut Vec<Frame>,
) -> Result<(), AppError> {
    let n = (FALL_SETTLE_S / sim.timestep()).round() as u64;
    for k in 1..=n {
        let st = sim.state()?;
        let d = sim.control_terms()?;
        sim.set_joint_torques(&joint_torques(reference, &st, &d, gains))?;
        sim.step(1)?;
        if k % per_tick == 0 {
            let st = sim.state()?;
            frames.push(Frame { time: st.time, com: st.com, poses: sim.body_poses() });
        }
    }
    Ok(())
}

/// Stance from the scenario: feet at (±length/2, ±half_width) around the
/// CoM's ground projection (the origin), sphere centres at z = foot radius,
/// base level with yaw 0, CoM at (0, 0, com_height). All in m.
pub fn stance_targets(robot: &Robot, com_height: f64, length: f64, half_width: f64) -> IkTargets {
    stance_targets_on(robot, com_height, length, half_width, &Ground::flat(), 0.0)
}

/// [`stance_targets`] on `ground`: each sphere centre `r` over the ground under it, the CoM
/// `com_height` over the feet's mean ground height, the base following `follow` (in [0, 1]) of
/// the feet's plane as the planner's reference does (`quadgait_planner::Reference::attitude`).
pub fn stance_targets_on(
    robot: &Robot,
    com_height: f64,
    length: f64,
    half_width: f64,
    ground: &Ground,
    follow: f64,
) -> IkTargets {
    let r = robot.foot_radius;
    let feet: [[f64; 3]; 4] = std::array::from_fn(|leg| {
        let fx = if leg % 2 == 0 { 1.0 } else { -1.0 }; // LF, RF front
        let sy = if leg < 2 { 1.0 } else { -1.0 }; // LF, LH left
        let (x, y) = (fx * length / 2.0, sy * half_width);
        [x, y, r + ground.footprint_height(x, y, crate::setup::FOOTPRINT_RADIUS)]
    });
    let h: [f64; 4] = std::array::from_fn(|leg| feet[leg][2] - r);
    let support = h.iter().sum::<f64>() / 4.0;
    let [roll, pitch] = quadgait_terrain::feet_plane_attitude(h, length, half_width, follow);
    IkTargets { com: [0.0, 0.0, com_height + support], base_rotation: rpy_to_rotation([roll, pitch, 0.0]), feet }
}

/// Knee joints whose sign differs from [`STANDING_POSE`] (a flipped knee).
pub fn flipped_knees(joint_q: &[f64; 12]) -> Vec<String> {
    let names = joint_names();
    (0..4)
        .map(|leg| 3 * leg + 2)
        .filter(|&i| joint_q[i] * STANDING_POSE[i] <= 0.0)
        .map(|i| format!("{} = {:+.3} rad", names[i], joint_q[i]))
        .collect()
}

/// The stance the robot holds: IK from the upstream standing pose; a miss
/// above [`STANCE_TOLERANCE`] or a flipped knee is [`AppError::Ik`].
pub fn solve_stance(
    sim: &mut Sim,
    source: &Path,
    com_height: f64,
    length: f64,
    half_width: f64,
    damping: f64,
) -> Result<IkSolution, AppError> {
    solve_stance_on(sim, source, (com_height, length, half_width), damping, (&Ground::flat(), 0.0))
}

/// [`solve_stance`] on `ground`, the base following `follow` of its inclination
/// ([`stance_targets_on`]); `dims` = (com_height, length, half_width), m.
pub fn solve_stance_on(
    sim: &mut Sim,
    source: &Path,
    (com_height, length, half_width): (f64, f64, f64),
    damping: f64,
    (ground, follow): (&Ground, f64),
) -> Result<IkSolution, AppError> {
    let targets = stance_targets_on(sim.robot(), com_height, length, half_width, ground, follow);
    let start = RobotState {
        base: BaseState {
            position: [0.0, 0.0, STANDING_BASE_Z + (com_height - 0.46) + (targets.com[2] - com_height)],
            ..BaseState::default()
        },
        joint_q: STANDING_POSE,
        joint_dq: [0.0; 12],
    };
    let opt = IkOptions { damping: damping.max(1e-9), ..IkOptions::default() };
    let sol = ik::solve(sim, &start, &targets, &opt)?;
    let context = format!("robot.length {length} m, robot.half_width {half_width} m, robot.com_height {com_height} m");
    let flipped = flipped_knees(&sol.state.joint_q);
    if sol.position_miss > STANCE_TOLERANCE || sol.orientation_miss > STANCE_TOLERANCE {
        return Err(AppError::Ik {
            path: source.to_path_buf(),
            miss_mm: sol.position_miss * 1e3,
            context,
            reason: format!(
                "{} out of reach with the base attitude asked (level unless terrain.base_follow > 0 on known terrain){}",
                sol.worst_task,
                if flipped.is_empty() { String::new() } else { format!(" (knees flip: {})", flipped.join(", ")) }
            ),
        });
    }
    if !flipped.is_empty() {
        return Err(AppError::Ik {
            path: source.to_path_buf(),
            miss_mm: sol.position_miss * 1e3,
            context,
            reason: format!("the solution flips a knee: {}", flipped.join(", ")),
        });
    }
    Ok(sol)
}

#[cfg(test)]
mod tests {
    use super::SlipMeter;

    const R: f64 = 0.031;
    const DT: f64 = 1e-3;
    const STILL: [[f64; 3]; 4] = [[0.0; 3]; 4];

    /// The slip bug: a stance foot that lost contact every other step while it slid kept being
    /// re-anchored, so a 5 cm slide in 1 mm hops read as 1 mm (seen: a trot's stance foot sliding
    /// 5.5 cm over 0.3 s, chattering, under a 12.8 mm reported slip).
    #[test]
    fn chattering_stance_foot_slides_in_full() {
        let mut m = SlipMeter::new(R);
        let stance = [true; 4];
        let mut worst: f64 = 0.0;
        for k in 0..=50 {
            let mut feet = [[0.0, 0.0, 0.03]; 4];
            feet[3][1] = -0.001 * k as f64;
            let contact = [true, true, true, k % 2 == 0];
            worst = worst.max(m.update(&feet, &STILL, &contact, &stance, DT).0);
        }
        assert!((worst - 0.05).abs() < 1e-12, "{worst}");
    }

    /// A swing (the reference lifts the foot) ends the stance: the next touchdown is a new anchor,
    /// and a foot planned in stance but not yet down (late touchdown) is not measured in the air.
    #[test]
    fn a_new_stance_starts_at_its_touchdown() {
        let mut m = SlipMeter::new(R);
        let feet = |x: f64| [[0.0, 0.0, 0.03], [x, 0.0, 0.03], [0.0, 0.0, 0.03], [0.0, 0.0, 0.03]];
        let mut up = |x: f64, c: [bool; 4], s: [bool; 4]| m.update(&feet(x), &STILL, &c, &s, DT).0;
        assert_eq!(up(0.0, [true; 4], [true; 4]), 0.0);
        // Swing 0.15 m forward: not slip.
        assert_eq!(up(0.15, [true, false, true, true], [true, false, true, true]), 0.0);
        // Planned down, still in the air and moving: not measured yet.
        assert_eq!(up(0.16, [true, false, true, true], [true; 4]), 0.0);
        // Touchdown at 0.16, then a 3 mm slide.
        assert_eq!(up(0.16, [true; 4], [true; 4]), 0.0);
        let s = up(0.163, [true; 4], [true; 4]);
        assert!((s - 0.003).abs() < 1e-12, "{s}");
    }

    /// A foot rolling without slipping (centre at `r θ(t)`, `ω_y = θ'`, here over 0.3 rad along
    /// a diagonal) travels `r θ` and slides nothing; the same centre motion without the rotation
    /// is all slide.
    #[test]
    fn a_rolling_foot_travels_but_does_not_slide() {
        let (dir, n) = ([0.6, -0.8], 300);
        let theta = |k: usize| 0.3 * (k as f64 / n as f64).powi(2);
        let rate = |k: usize| 0.6 * k as f64 / (n as f64).powi(2) / DT;
        let (mut rolling, mut skidding) = (SlipMeter::new(R), SlipMeter::new(R));
        let (mut worst_roll, mut worst_skid) = ((0.0f64, 0.0f64), 0.0f64);
        for k in 0..=n {
            let d = R * theta(k);
            let mut feet = [[0.0, 0.0, R]; 4];
            feet[2] = [d * dir[0], d * dir[1], R];
            // Rolling along dir: ω = θ' (ẑ × dir) = θ' (-dir_y, dir_x, 0).
            let mut w = STILL;
            w[2] = [-rate(k) * dir[1], rate(k) * dir[0], 0.0];
            let r = rolling.update(&feet, &w, &[true; 4], &[true; 4], DT);
            worst_roll = (worst_roll.0.max(r.0), worst_roll.1.max(r.1));
            worst_skid = worst_skid.max(skidding.update(&feet, &STILL, &[true; 4], &[true; 4], DT).0);
        }
        assert!(worst_roll.0 < 1e-6, "a rolling foot slid {} m", worst_roll.0);
        assert!((worst_roll.1 - 0.3 * R).abs() < 1e-12, "travel {}", worst_roll.1);
        assert!((worst_skid - 0.3 * R).abs() < 1e-12, "slide {worst_skid}");
    }
}
