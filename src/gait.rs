//! The walking controller's DART half and its trial: the planner stage of `quadgait-control` on
//! the loop's thread or on a planner thread (`runtime.solve_ahead`), the whole-body IK on its own
//! kinematic DART world, and the open-loop reference run for the plan figures.
//!
//! # One tick (every `mpc.timestep`)
//! 1. the planner stage ticks from the measured CoM ([`quadgait_control::feedback`]);
//! 2. the leg tracker turns its references into foot targets ([`quadgait_control::legs`]);
//! 3. the IK ([`ik::solve`]) runs `control.ik_iterations` Newton iterations toward the CoM, a level
//!    base with the planned yaw (0 without a command schedule) and the feet, warm-started from the
//!    previous tick's solution;
//! 4. joint rates: `v* = Jᵀ (J Jᵀ + λ I)⁻¹ ẋ*` (damped J⁺ ẋ*) with `ẋ* = [ċ*, ω* = (0, 0, ψ̇*), ṗ*_feet]`
//!    and J the IK's 18 × 18 task Jacobian at the solution; angles clamped to the URDF limits.
//!    With `control.accel_feedforward` the contacts also carry `J_com,baseᵀ m c̈*`.
//!
//! The loop ([`crate::trial::run`]) interpolates the references every physics step and applies
//! the torque law. The hand-over between the threads is deterministic: the loop always waits for
//! tick k's output before it hands over the state of tick k + 1, so re-runs are bit-identical.

use std::sync::mpsc::{Receiver, Sender};
use std::time::Instant;

use nalgebra::{SMatrix, SVector};
use quadgait_control::wbc::{Wbc, WbcOptions, WbcState, WbcTargets, WbcTerms};
use quadgait_control::{
    accel_base_force, support_lost, zmp_support_margin, ControlOptions, FrameMap, Halt, LegTracker, Measurement,
    PlanOutput, PlanStage, PlanStats, Reference, TickLog,
};
use quadgait_dart::ik::{self, IkOptions, IkTargets, ModelBody};
use quadgait_dart::kinematics::KinematicModel;
use quadgait_dart::{rpy_to_rotation, Robot, RobotState, Sim, SimState, NDOF};
use quadgait_planner::{Planner, PlannerConfig, QpLayout};
use quadgait_scenario::Runtime;

use crate::error::AppError;
use crate::trial::{self, Controller, LoopOutcome, RowReference, TickOut, TrialConfig, TrialFoothold};

/// What a gait trial hands the runner: the loop's outcome and the controller's log and figures.
#[derive(Debug, Clone)]
pub struct GaitRun {
    pub outcome: LoopOutcome,
    /// One entry per tick the controller ran.
    pub log: Vec<TickLog>,
    /// The planner stage's counters after the last tick used.
    pub stats: PlanStats,
    /// Wall time in the IK and the rate solve, s.
    pub ik_wall_s: f64,
    /// Wall time the loop's thread spent on the planner, s.
    pub planner_wait_s: f64,
    /// The open-loop plan's CoM at every tick, world frame (the plan figures).
    pub plan_com: Vec<[f64; 3]>,
    /// Wall time of the open-loop reference run, s (about 0 when the loop's planner ran open loop
    /// and its own references are the plan's).
    pub reference_run_wall_s: f64,
    /// The planned footholds until the trial's end, world frame.
    pub footholds: Vec<TrialFoothold>,
    /// s.
    pub mpc_timestep: f64,
    /// The command schedule as the gait realizes it (None without one).
    pub steering: Option<quadgait_planner::Steering>,
    /// The whole-body controller's log (None with `ik_pd`).
    pub wbc: Option<WbcLog>,
}

fn measurement(st: &SimState) -> Measurement {
    Measurement { time: st.time, com: st.com, com_vel: st.com_vel, feet: st.feet, foot_contact: st.foot_contact }
}

fn planner_stopped() -> AppError {
    AppError::Internal { what: "the planner thread stopped".into() }
}

/// Where the controller's planner runs.
enum PlanSlot {
    /// On the controller's thread.
    /// (Taken out after the trial: None.)
    Local(Option<Box<PlanStage>>),
    /// On a planner thread, same tick: the state goes out and this tick's output comes back;
    /// between ticks the thread solves the next QP ahead.
    Ahead { tx: Option<Sender<Measurement>>, rx: Receiver<PlanOutput>, spin: bool },
}

/// The planner + IK controller of a gait trial.
struct WalkController {
    planner: PlanSlot,
    opts: ControlOptions,
    map: FrameMap,
    legs: LegTracker,
    /// The IK's body: the URDF's kinematics in Rust (no plant changes, no DART world).
    ik_body: ModelBody,
    last: RobotState,
    limits: [(f64, f64); 12],
    total_mass: f64,
    last_reference: Reference,
    halted: Option<Halt>,
    /// One entry per tick.
    log: Vec<TickLog>,
    stats: PlanStats,
    ik_wall_s: f64,
    planner_wait_s: f64,
    /// The torque-level controller (`control.kind = "wbc"`) and the targets of the last tick.
    wbc: Option<(Wbc, Option<(WbcTargets, f64)>)>,
    /// The whole-body controller's instrumentation.
    wbc_log: WbcLog,
    /// The last whole-body torques and the steps they are still held for (`wbc.steps_per_solve`).
    wbc_hold: Option<([f64; 12], u32)>,
}

/// What the torque-level whole-body controller did (instrumentation, summary.json's `wbc`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WbcLog {
    /// Wall time of each physics step's build-and-solve (`Wbc::step`), µs.
    pub solve_us: Vec<f64>,
    /// Wall time reading the simulator's (or the model's) dynamics per step, µs.
    pub dynamics_us: Vec<f64>,
    /// Steps whose QP clarabel solved (the warm-started active set did not).
    pub fallback_steps: usize,
    /// Steps whose QP failed (the PD law on the references ran instead).
    pub failures: usize,
    /// Active-set iterations summed over the steps.
    pub iterations: usize,
    /// The first failed step: time (s) and the error.
    pub first_failure: Option<(f64, String)>,
}

impl WalkController {
    fn new(
        planner: PlanSlot,
        robot: &Robot,
        start: RobotState,
        map: FrameMap,
        opts: ControlOptions,
    ) -> Result<WalkController, AppError> {
        let model = KinematicModel::from_robot(robot)?;
        let limits = std::array::from_fn(|i| robot.joints.get(i).map_or((-f64::MAX, f64::MAX), |j| (j.lower, j.upper)));
        Ok(WalkController {
            planner,
            opts,
            map,
            legs: LegTracker::new(),
            ik_body: ModelBody { model, state: start },
            last: start,
            limits,
            total_mass: robot.total_mass,
            last_reference: Reference::hold(start.joint_q),
            halted: None,
            log: Vec::new(),
            stats: PlanStats::default(),
            ik_wall_s: 0.0,
            planner_wait_s: 0.0,
            wbc: if let Some(o) = opts.wbc {
                let w =
                    Wbc::new(o).map_err(|e| AppError::Input { key: "control.kind".into(), reason: e.to_string() })?;
                Some((w, None))
            } else {
                None
            },
            wbc_log: WbcLog::default(),
            wbc_hold: None,
        })
    }

    /// This tick's planner output: computed here, or by the planner thread after handing it `m`.
    fn plan(&mut self, m: &Measurement) -> Result<PlanOutput, AppError> {
        let w0 = Instant::now();
        let out = match &mut self.planner {
            PlanSlot::Local(stage) => stage.as_mut().ok_or_else(planner_stopped)?.step(m),
            PlanSlot::Ahead { tx, rx, spin } => {
                tx.as_ref().ok_or_else(planner_stopped)?.send(*m).map_err(|_| planner_stopped())?;
                if *spin { recv_spinning(rx) } else { rx.recv() }.map_err(|_| planner_stopped())?
            }
        };
        self.planner_wait_s += w0.elapsed().as_secs_f64();
        Ok(out)
    }

    /// Stop handing states to the planner thread (it then ends).
    fn close(&mut self) {
        if let PlanSlot::Ahead { tx, .. } = &mut self.planner {
            *tx = None;
        }
    }
}

impl Controller for WalkController {
    fn tick(&mut self, st: &SimState) -> Result<TickOut, AppError> {
        let m = measurement(st);
        let out = self.plan(&m)?;
        self.stats = out.stats;
        let rep = match out.report {
            Ok(rep) => rep,
            Err(halt) if halt.error.is_internal() => {
                return Err(AppError::Internal { what: halt.to_string() });
            }
            Err(halt) => {
                // The loop stops at this tick (Controller::halted); the last reference is held for
                // the step it still takes.
                self.halted = Some(halt);
                return Ok(TickOut { reference: self.last_reference, record: None });
            }
        };
        let r = rep.reference;
        let w1 = Instant::now();
        let feet = self.legs.update(&r, &m, &self.map, &self.opts);
        let targets = IkTargets {
            com: self.map.point(r.com),
            base_rotation: rpy_to_rotation([r.attitude[0], r.attitude[1], r.yaw]),
            feet: feet.pos,
        };
        let opt = IkOptions {
            damping: self.opts.ik_damping,
            max_iterations: self.opts.ik_iterations,
            tolerance: 1e-7,
            max_step: 0.2,
        };
        let sol = ik::solve(&mut self.ik_body, &self.last, &targets, &opt)?;
        // Rates from the task velocities at the solution.
        let j = sol.task_jacobian;
        let mut xd = SVector::<f64, NDOF>::zeros();
        xd[0] = r.com_vel[0];
        xd[1] = r.com_vel[1];
        xd[5] = r.yaw_rate;
        for leg in 0..4 {
            for k in 0..3 {
                xd[6 + 3 * leg + k] = feet.vel[leg][k];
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
        let log = TickLog {
            zmp_margin: zmp_support_margin(&r),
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
        };
        self.log.push(log);
        let base_force = if self.opts.accel_feedforward.of(r.gait) {
            accel_base_force(&j, self.total_mass, r.com_acc)
        } else {
            [0.0; 6]
        };
        self.last_reference = Reference { joint_q, joint_dq, stance: r.contact, base_force };
        if let Some((_, targets)) = &mut self.wbc {
            let mut feet_vel = feet.vel;
            for (leg, v) in feet_vel.iter_mut().enumerate() {
                if r.contact[leg] {
                    *v = [0.0; 3];
                }
            }
            *targets = Some((
                WbcTargets {
                    stance: r.contact,
                    com: self.map.point(r.com),
                    com_vel: r.com_vel,
                    com_acc: [r.com_acc[0], r.com_acc[1], 0.0],
                    yaw: r.yaw,
                    yaw_rate: r.yaw_rate,
                    attitude: r.attitude,
                    feet: feet.pos,
                    feet_vel,
                    feet_acc: feet.acc,
                    posture: joint_q,
                },
                st.time,
            ));
            self.wbc_hold = None;
        }
        let record = RowReference {
            com_vel: [log.com_vel_measured[0], log.com_vel_measured[1]],
            com_ref: log.com_ref,
            com_vel_ref: [log.com_vel_ref[0], log.com_vel_ref[1]],
            zmp: log.zmp,
            changed: log.changed,
        };
        Ok(TickOut { reference: self.last_reference, record: Some(record) })
    }

    fn halted(&self) -> Option<String> {
        self.halted.as_ref().map(|h| h.to_string())
    }

    fn needs_com_every_step(&self) -> bool {
        self.wbc.is_some()
    }

    fn computes_torques(&self) -> bool {
        self.wbc.is_some()
    }

    fn step_torques(&mut self, st: &SimState, sim: &Sim) -> Result<Option<[f64; 12]>, AppError> {
        let Some((wbc, Some((targets, t_tick)))) = &mut self.wbc else { return Ok(None) };
        if let Some((tau, left @ 1..)) = &mut self.wbc_hold {
            *left -= 1;
            return Ok(Some(*tau));
        }
        // The tick's targets carried on by their velocities to this step.
        let dt = st.time - *t_tick;
        let mut t = *targets;
        for k in 0..3 {
            t.com[k] += t.com_vel[k] * dt;
            for leg in 0..4 {
                t.feet[leg][k] += t.feet_vel[leg][k] * dt;
            }
        }
        t.yaw += t.yaw_rate * dt;
        let w0 = Instant::now();
        let d = sim.dynamics()?;
        let w1 = Instant::now();
        self.wbc_log.dynamics_us.push((w1 - w0).as_secs_f64() * 1e6);
        let terms = WbcTerms {
            mass_matrix: d.mass_matrix,
            coriolis_gravity: d.coriolis_gravity,
            feet: d.foot_jacobians,
            feet_bias: d.feet_bias,
            com: d.com_jacobian,
            com_bias: d.com_bias,
            base_angular: d.base_angular_jacobian,
            base_angular_bias: d.base_angular_bias,
        };
        let state = WbcState {
            com: st.com,
            com_vel: st.com_vel,
            base_rotation: nalgebra::Matrix3::from_fn(|i, j| st.base.rotation[i][j]),
            base_angular_velocity: st.base.ang_vel,
            feet: st.feet,
            feet_vel: st.feet_vel,
            joint_q: st.joint_q(),
            joint_dq: st.joint_dq(),
        };
        let out = wbc.step(&terms, &state, &t);
        self.wbc_log.solve_us.push(w1.elapsed().as_secs_f64() * 1e6);
        match out {
            Ok(out) => {
                self.wbc_log.iterations += out.iterations;
                if out.status != quadgait_control::wbc::QpStatus::Solved {
                    self.wbc_log.fallback_steps += 1;
                }
                self.wbc_hold = Some((out.tau, self.opts.wbc_steps_per_solve.saturating_sub(1)));
                Ok(Some(out.tau))
            }
            Err(e) => {
                self.wbc_hold = None;
                self.wbc_log.failures += 1;
                if self.wbc_log.first_failure.is_none() {
                    self.wbc_log.first_failure = Some((st.time, e.to_string()));
                }
                Ok(None)
            }
        }
    }
}

/// `opts` for a robot that starts at `start`: the whole-body controller's torque limits are the
/// URDF's and its knees bend on the side the start stance bends them (what summary.json's
/// `options` records and the controller uses).
pub fn at_stance(opts: ControlOptions, robot: &Robot, start: &RobotState) -> ControlOptions {
    let wbc = opts.wbc.map(|o| WbcOptions {
        torque_limits: robot.effort_limits(),
        knee_signs: std::array::from_fn(|leg| knee_sign(start.joint_q[3 * leg + 2])),
        ..o
    });
    ControlOptions { wbc, ..opts }
}

/// The side a knee at `q` rad bends on: its sign, or 0 (left unbounded) within 1e-3 rad of straight.
fn knee_sign(q: f64) -> f64 {
    if q.abs() < 1e-3 {
        0.0
    } else {
        q.signum()
    }
}

/// `rx.recv()`, polling for up to [`SPIN_S`] first: a planner hand-over is due within about a
/// tick, and waking a blocked thread costs about 0.1 ms per tick (`runtime.spin_wait`).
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

/// Everything a gait trial needs, from [`crate::setup::Setup`].
pub struct GaitInputs<'a> {
    pub robot: &'a Robot,
    pub trial: &'a TrialConfig,
    /// The open-loop planner's settings (the reference run).
    pub planner: &'a PlannerConfig,
    pub control: &'a ControlOptions,
    pub runtime: &'a Runtime,
    /// robot.length, m (the planner frame's offset).
    pub length: f64,
}

/// The QP layout of the trial's own planner: on its planner thread (`runtime.solve_ahead`) the
/// two axes are solved one after the other (that thread is the second core's work already), else
/// as the open-loop runs solve them (`runtime.parallel_axes`).
pub fn loop_layout(runtime: &Runtime, open_loop: QpLayout) -> QpLayout {
    if runtime.solve_ahead {
        QpLayout::PerAxis
    } else {
        open_loop
    }
}

/// A gait trial from the solved stance `start` (the sim is there): the loop with the walking
/// controller, then the open-loop reference run and the planned footholds.
pub fn run_gait(sim: &mut Sim, start: RobotState, inp: &GaitInputs<'_>) -> Result<GaitRun, AppError> {
    let mut pcfg = inp.planner.clone();
    pcfg.mpc.layout = loop_layout(inp.runtime, inp.planner.mpc.layout);
    let file = || inp.robot.path.clone();
    let planner = Planner::new(pcfg).map_err(|source| AppError::Planner { file: file(), source })?;
    let map = FrameMap { x0: inp.length / 2.0, foot_radius: inp.robot.foot_radius };
    let stage = PlanStage::new(planner, *inp.control, map);
    let (outcome, ctrl, stage) = if inp.runtime.solve_ahead {
        run_threaded(sim, stage, inp, start, map)?
    } else {
        let mut ctrl =
            WalkController::new(PlanSlot::Local(Some(Box::new(stage))), inp.robot, start, map, *inp.control)?;
        let outcome = trial::run(sim, &mut ctrl, inp.trial)?;
        let PlanSlot::Local(Some(stage)) = std::mem::replace(&mut ctrl.planner, PlanSlot::Local(None)) else {
            return Err(AppError::Internal { what: "the local planner stage is gone".into() });
        };
        (outcome, ctrl, *stage)
    };
    let w0 = Instant::now();
    let plan_com = if inp.control.feedback {
        let ticks = ctrl.log.len();
        let mut plan_com = open_loop_com(inp.planner, map, ticks + 1)?;
        plan_com.truncate(ticks + 1);
        plan_com
    } else {
        loop_plan_com(&ctrl.log)
    };
    let reference_run_wall_s = w0.elapsed().as_secs_f64();
    let footholds = stage
        .planner()
        .footholds(outcome.figures.duration_s)
        .iter()
        .map(|f| {
            let p = map.point([f.pos[0], f.pos[1], 0.0]);
            TrialFoothold { leg: f.leg.index(), xy: [p[0], p[1]], t_touchdown: f.t_touchdown, yaw: f.yaw }
        })
        .collect();
    // The counters of the last tick used; the wall times with the last solve ahead.
    let mut stats = ctrl.stats;
    let done = stage.stats();
    (stats.wall_s, stats.ahead_wall_s) = (done.wall_s, done.ahead_wall_s);
    Ok(GaitRun {
        outcome,
        log: ctrl.log,
        stats,
        ik_wall_s: ctrl.ik_wall_s,
        planner_wait_s: ctrl.planner_wait_s,
        plan_com,
        reference_run_wall_s,
        footholds,
        mpc_timestep: inp.trial.mpc_timestep,
        steering: stage.planner().steering().cloned(),
        wbc: ctrl.wbc.is_some().then(|| ctrl.wbc_log.clone()),
    })
}

/// The loop with the planner on a second thread (same tick, solving ahead between ticks).
fn run_threaded(
    sim: &mut Sim,
    mut stage: PlanStage,
    inp: &GaitInputs<'_>,
    start: RobotState,
    map: FrameMap,
) -> Result<(LoopOutcome, WalkController, PlanStage), AppError> {
    let spin = inp.runtime.spin_wait;
    let (tx_in, rx_in) = std::sync::mpsc::channel::<Measurement>();
    let (tx_out, rx_out) = std::sync::mpsc::channel::<PlanOutput>();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            while let Ok(m) = if spin { recv_spinning(&rx_in) } else { rx_in.recv() } {
                if tx_out.send(stage.step(&m)).is_err() {
                    break;
                }
                // The next QP, while the controller runs the IK and the physics steps.
                stage.solve_ahead();
            }
            stage
        });
        let slot = PlanSlot::Ahead { tx: Some(tx_in), rx: rx_out, spin };
        // On an error the controller (and with it the sender) is dropped: the worker then ends.
        let run = WalkController::new(slot, inp.robot, start, map, *inp.control).and_then(|mut ctrl| {
            let outcome = trial::run(sim, &mut ctrl, inp.trial);
            ctrl.close();
            outcome.map(|o| (o, ctrl))
        });
        let stage = worker.join().map_err(|_| AppError::Internal { what: "the planner thread panicked".into() });
        let (outcome, ctrl) = run?;
        Ok((outcome, ctrl, stage?))
    })
}

/// The open-loop plan's CoM at every tick from the loop's own log, when the loop's planner ran open
/// loop (`mpc.feedback` off): then it is the reference run, tick for tick (its QPs solved ahead on
/// the planner thread agree with a fresh solve to the solver's tolerance), so a second run would
/// only repeat it. Each tick's reference, then the last tick's prediction for the next tick.
fn loop_plan_com(log: &[TickLog]) -> Vec<[f64; 3]> {
    log.iter().map(|l| l.com_ref).chain(log.last().map(|l| l.com_predicted)).collect()
}

/// The planner run open loop (its own LIP) for `ticks` MPC ticks: the CoM reference at each tick
/// time, world frame (one entry per tick). Stops early, with what it has, at the first planner
/// failure (the trial's figures then compare over the shorter span).
pub fn open_loop_com(cfg: &PlannerConfig, map: FrameMap, ticks: usize) -> Result<Vec<[f64; 3]>, AppError> {
    let mut p = Planner::new(cfg.clone()).map_err(|source| AppError::Planner { file: "planner".into(), source })?;
    let mut out = Vec::with_capacity(ticks + 1);
    for _ in 0..ticks {
        match p.tick(None) {
            Ok(rep) => out.push(map.point(rep.reference.com)),
            Err(_) => break,
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// summary.json's `options` and the controller read the same knee sides: the start stance's.
    #[test]
    fn the_wbc_options_take_the_knee_sides_of_the_start_stance_and_the_urdf_limits() {
        let robot = Robot::builtin().unwrap();
        let mut start = RobotState::default();
        start.joint_q[2] = 0.6; // LF bent forward, unlike ANYmal B's stance
        start.joint_q[5] = -0.5;
        start.joint_q[8] = 0.0005; // RF straight: left unbounded
        start.joint_q[11] = 0.4;
        let opts = ControlOptions { wbc: Some(WbcOptions::default()), ..ControlOptions::default() };
        let w = at_stance(opts, &robot, &start).wbc.unwrap();
        assert_eq!(w.knee_signs, [1.0, -1.0, 0.0, 1.0]);
        assert_eq!(w.torque_limits, robot.effort_limits());
        assert_eq!(at_stance(ControlOptions::default(), &robot, &start).wbc, None);
    }
}
