//! The application's trial runner: scenario -> setup -> stance -> loop (stand or gait) -> metrics
//! and verdict -> summary.json, trial.csv, the tick log and the replay.

use std::io::Write;
use std::path::{Path, PathBuf};

use quadgait_control::{tick_log_csv, ControlOptions, TickLog};
use quadgait_dart::{joint_names, Collision, Robot, Sim, LEGS};
use quadgait_scenario::{GaitKind, Plant, Runtime, Scenario, Sensing, Terrain};
use serde::Serialize;

use crate::error::AppError;
use crate::gait::{self, GaitInputs};
use crate::metrics::{gait_metrics, GaitMetrics};
use crate::setup::{self, Setup};
use crate::trial::{self, Frame, LoopFigures, Row, StandController, TrialFoothold};

/// Every effective controller and runtime setting of a run (summary.json's `options`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Options {
    pub control: ControlOptions,
    pub runtime: Runtime,
    pub terrain: Terrain,
    pub plant: Plant,
    pub sensing: Sensing,
    pub recovery: quadgait_scenario::Recovery,
    /// `mpc.trot_zmp_band`, m (null: unset).
    pub trot_zmp_band: Option<f64>,
    /// Side of the IS-MPC's ZMP square, m: `gait.walk_zmp_square` for a plan that only walks,
    /// else `robot.foot_size`.
    pub zmp_square: f64,
    /// Side of the ZMP square while a trot's four feet stand, m: `gait.trot_four_feet_square`
    /// for a plan that only trots, else null.
    pub four_feet_square: Option<f64>,
    /// `gait.walk_order`: the order a command schedule's walks step in (`auto`: by direction).
    pub walk_order: quadgait_scenario::WalkOrder,
}

/// summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The loop's figures (flattened).
    #[serde(flatten)]
    pub trial: LoopFigures,
    /// Gait figures and verdict (gait trials only; flattened).
    #[serde(flatten)]
    pub gait: Option<GaitMetrics>,
    pub options: Options,
}

/// What a trial produced.
#[derive(Debug, Clone)]
pub struct TrialOutcome {
    pub summary: Summary,
    pub rows: Vec<Row>,
    /// Body poses every MPC tick and at the end; after a fall they go on for
    /// [`trial::FALL_SETTLE_S`] more (the rows and the summary stop at the fall).
    pub frames: Vec<Frame>,
    /// Footholds (planned for a gait; the four stance feet for a stand).
    pub footholds: Vec<TrialFoothold>,
    /// The gait controller's log, one entry per tick (empty for a stand).
    pub tick_log: Vec<TickLog>,
    /// The commanded pose (x, y m; yaw rad) every 0.1 s, world frame; empty without a command schedule.
    pub command_path: Vec<[f64; 3]>,
}

impl TrialOutcome {
    /// ZMP on the ground per frame (same length as `frames`), m; `None` where not known (a stand,
    /// the final state, the frames after a fall).
    pub fn zmp(&self) -> Vec<Option<[f64; 2]>> {
        (0..self.frames.len()).map(|k| self.tick_log.get(k).map(|l| l.zmp)).collect()
    }
}

/// Hook for a replay writer (quadgait-viz): called after the outputs are written with the
/// outcome (body pose frames), the robot model (collision shapes per link) and the output folder.
pub type ReplayHook<'a> = &'a dyn Fn(&TrialOutcome, &Robot, &Path) -> Result<(), AppError>;

/// Load a scenario, run the trial, write `out/summary.json` and `out/trial.csv` (and the tick log
/// to `tick_log` when given), then call `replay` if given.
pub fn run_scenario(
    path: &Path,
    overrides: &[String],
    out: &Path,
    tick_log: Option<&Path>,
    replay: Option<ReplayHook<'_>>,
) -> Result<TrialOutcome, AppError> {
    let scenario = Scenario::load(path, overrides)?;
    let (outcome, robot) = run_loaded(&scenario, None)?;
    write_outputs(&outcome, out)?;
    if let Some(p) = tick_log {
        write_file(p, &tick_log_csv(&outcome.tick_log))?;
    }
    if let Some(hook) = replay {
        hook(&outcome, &robot, out)?;
    }
    Ok(outcome)
}

/// Run an already loaded scenario (`collision` overrides its detector). Returns the outcome and
/// the robot model.
pub fn run_loaded(scenario: &Scenario, collision: Option<Collision>) -> Result<(TrialOutcome, Robot), AppError> {
    let mut su: Setup = setup::setup(scenario)?;
    if let Some(c) = collision {
        su.trial.sim.collision = c;
    }
    let mut sim = Sim::from_robot(su.robot.clone(), &su.trial.sim)?;
    let r = &scenario.robot;
    let dims = (r.com_height, r.length, r.half_width);
    let ground = &su.trial.ground;
    let follow = if scenario.terrain.known { scenario.terrain.base_follow } else { 0.0 };
    let stance = trial::solve_stance_on(&mut sim, &scenario.source, dims, su.control.ik_damping, (ground, follow))?;
    // The world differs from the model only after the stance is solved on the model.
    if !ground.is_flat() {
        sim.set_ground_height(ground.plane_z())?;
        sim.add_ground_boxes(&ground.boxes())?;
    }
    let p = &su.trial.plant;
    if !p.is_model() {
        sim.apply_plant(p)?;
    }
    sim.set_state(&stance.state)?;
    let control = gait::at_stance(su.control, &su.robot, &stance.state);
    let options = Options {
        control,
        runtime: su.runtime,
        terrain: scenario.terrain,
        plant: scenario.plant,
        sensing: scenario.sensing,
        recovery: scenario.recovery.resolved(scenario.gait.kind),
        trot_zmp_band: scenario.mpc.trot_zmp_band,
        zmp_square: scenario.zmp_square(),
        four_feet_square: scenario.hold_square(),
        walk_order: scenario.gait.walk_order,
    };
    if scenario.gait.kind == GaitKind::Stand {
        let mut controller = StandController::new(stance.state.joint_q);
        let lo = trial::run(&mut sim, &mut controller, &su.trial)?;
        let footholds = lo.rows.first().map_or_else(Vec::new, |r0| {
            (0..4)
                .map(|leg| TrialFoothold { leg, xy: [r0.feet[leg][0], r0.feet[leg][1]], t_touchdown: None, yaw: 0.0 })
                .collect()
        });
        let summary = Summary { trial: lo.figures, gait: None, options };
        let outcome = TrialOutcome {
            summary,
            rows: lo.rows,
            frames: lo.frames,
            footholds,
            tick_log: Vec::new(),
            command_path: Vec::new(),
        };
        return Ok((outcome, su.robot));
    }
    let inputs = GaitInputs {
        robot: &su.robot,
        trial: &su.trial,
        planner: &su.planner,
        control: &control,
        runtime: &su.runtime,
        length: r.length,
    };
    let run = gait::run_gait(&mut sim, stance.state, &inputs)?;
    let effort = su.robot.effort_limits().iter().copied().fold(f64::INFINITY, f64::min);
    let steps = (scenario.gait.planned_step_length(), scenario.gait.step_length);
    let metrics =
        gait_metrics(&run.outcome.figures, &run, &su.verdict, effort, su.trial.duration, steps, &scenario.commands);
    let command_path = run.steering.as_ref().map_or_else(Vec::new, |st| {
        let c = run.outcome.figures.com_start;
        crate::metrics::command_path(st, [c[0], c[1]], run.outcome.figures.duration_s, 0.1)
    });
    let summary = Summary { trial: run.outcome.figures, gait: Some(metrics), options };
    let outcome = TrialOutcome {
        summary,
        rows: run.outcome.rows,
        frames: run.outcome.frames,
        footholds: run.footholds,
        tick_log: run.log,
        command_path,
    };
    Ok((outcome, su.robot))
}

fn io_err(path: PathBuf) -> impl FnOnce(std::io::Error) -> AppError {
    move |source| AppError::Io { path, source }
}

/// Write `text` to `path`, creating its folder.
fn write_file(path: &Path, text: &str) -> Result<(), AppError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir.to_path_buf()))?;
    }
    std::fs::write(path, text).map_err(io_err(path.to_path_buf()))
}

/// Write `dir/summary.json` and `dir/trial.csv` (creating `dir`).
pub fn write_outputs(outcome: &TrialOutcome, dir: &Path) -> Result<(), AppError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir.to_path_buf()))?;
    let sp = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&outcome.summary)
        .map_err(|e| AppError::Io { path: sp.clone(), source: std::io::Error::other(e) })?;
    std::fs::write(&sp, json + "\n").map_err(io_err(sp.clone()))?;
    let cp = dir.join("trial.csv");
    let mut text = String::from("time_s,base_x,base_y,base_z,roll,pitch,yaw,com_x,com_y,com_z");
    for leg in LEGS {
        text.push_str(&format!(",{leg}_x,{leg}_y,{leg}_z"));
    }
    for leg in LEGS {
        text.push_str(&format!(",{leg}_contact"));
    }
    let with_ref = outcome.rows.iter().any(|r| r.reference.is_some());
    if with_ref {
        text.push_str(trial::REFERENCE_COLUMNS);
    }
    for j in joint_names() {
        text.push_str(&format!(",tau_{j}"));
    }
    text.push('\n');
    for r in &outcome.rows {
        let mut line = format!("{:.3}", r.time);
        for v in r.base_pos.iter().chain(&r.base_rpy).chain(&r.com).chain(r.feet.iter().flatten()) {
            line.push_str(&format!(",{v:.6}"));
        }
        for c in r.contact {
            line.push_str(if c { ",1" } else { ",0" });
        }
        match (with_ref, r.reference) {
            (true, Some(g)) => {
                for v in g.com_vel.iter().chain(&g.com_ref).chain(&g.com_vel_ref).chain(&g.zmp) {
                    line.push_str(&format!(",{v:.6}"));
                }
                line.push_str(if g.changed { ",1" } else { ",0" });
            }
            // the final state has no tick: empty cells
            (true, None) => line.push_str(&",".repeat(trial::REFERENCE_COLUMNS.matches(',').count())),
            (false, _) => {}
        }
        match r.tau_peak {
            Some(tau) => tau.iter().for_each(|t| line.push_str(&format!(",{t:.3}"))),
            None => line.push_str(&",".repeat(12)),
        }
        line.push('\n');
        text.push_str(&line);
    }
    let mut f = std::fs::File::create(&cp).map_err(io_err(cp.clone()))?;
    f.write_all(text.as_bytes()).map_err(io_err(cp))?;
    Ok(())
}
