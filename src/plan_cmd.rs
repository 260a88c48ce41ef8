//! `quadgait plan`: the planner alone (no robot, no URDF, no IK) for `trial.duration`, with its outputs.
//!
//! Outputs in the chosen folder:
//! - `plan.csv`: one row per MPC tick, the references at the tick's start (m, m/s): `t, com_x, com_y,
//!   com_z, com_vx, com_vy, com_vz, zmp_x, zmp_y, center_x, center_y` (the admissible square's centre),
//!   then `LF_x, LF_y, LF_z, LH_.., RF_.., RH_..`, `LF_contact, ..` (1 on the ground) and `changed` (1
//!   when the disturbance check re-placed feet at that tick);
//! - `footsteps.csv`: `step, leg, x, y, replaced`, every foothold touched before the end (step -1: the
//!   initial stance);
//! - `summary.json` ([`PlanSummary`]);
//! - `plan_xy.png` and `plan_time.png` (the seed's Figures 8-15).
//!
//! Exit codes of [`cli`]: 0 planned to the end, 1 the planner failed on the way (the summary is still
//! written, with `error`), 2 bad input.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use quadgait_planner::{Planner, PlannerError, Reference};
use quadgait_scenario::Scenario;
use quadgait_viz as viz;
use serde::Serialize;

use quadgait_robot::LEGS;

use crate::error::AppError;
use crate::metrics::{solve_stats, SolveStats};

/// summary.json of `quadgait plan`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSummary {
    pub scenario: String,
    pub gait: String,
    /// Planned time, s (ticks × mpc.timestep).
    pub duration_s: f64,
    /// CoM at t = 0 and at the end of the last tick, m.
    pub com_start: [f64; 3],
    pub com_end: [f64; 3],
    /// |com_end − com_start| in the ground plane, m.
    pub distance_m: f64,
    /// atan2(Δy, Δx) of the CoM, degrees.
    pub heading_deg: f64,
    /// Largest distance of the ZMP outside its admissible square, m, checked at each tick's start, middle
    /// and end.
    pub max_zmp_violation_m: f64,
    /// Ticks at which the disturbance check re-placed feet.
    pub changed_count: usize,
    /// Steps the recovery cut short (`[recovery]`).
    pub steps_cut: usize,
    /// Times of those ticks, s.
    pub changed_at_s: Vec<f64>,
    pub mpc_solve_us: SolveStats,
    /// Largest number of solver iterations in one tick.
    pub max_iterations: u32,
    /// 1 when an MPC solve failed (the run stopped there), else 0.
    pub qp_failures: usize,
    /// Ticks completed.
    pub ticks: usize,
    /// Footholds placed (initial stance included).
    pub footholds: usize,
    /// Wall time of the planning loop, s.
    pub wall_s: f64,
    /// Why the run stopped early.
    pub error: Option<String>,
    /// The body's yaw at the end of the plan, unwrapped, degrees (0 without a command schedule);
    /// `plan_yaw_deg` is the same figure (the planner's own run is the plan).
    pub yaw_deg: f64,
    pub plan_yaw_deg: f64,
    /// Segments and path error of a command schedule (flattened; absent without one).
    #[serde(flatten)]
    pub steer: Option<crate::metrics::SteerMetrics>,
}

/// One tick of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanTick {
    pub reference: Reference,
    pub changed: bool,
}

/// What a planning run produced.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    pub summary: PlanSummary,
    pub ticks: Vec<PlanTick>,
    /// Footholds of the final plan touched before the end.
    pub footholds: Vec<quadgait_planner::Foothold>,
    /// Fictitious ZMP squares reached before the end: centre (m), yaw (rad) and the side the square
    /// has while it is held there (m: the trot's four-feet square where the plan holds it, else the
    /// sliding side).
    pub squares: Vec<([f64; 2], f64, f64)>,
    /// The commanded path (x, y; m) of a command schedule, empty without one.
    pub command_path: Vec<[f64; 2]>,
    /// Side of a drawn foothold, m (`robot.foot_size`).
    pub foothold_side: f64,
    /// CoM, ZMP and the admissible square (min, max) sampled every half tick, for the plots.
    pub samples: Vec<viz::PlanSample>,
}

fn gait_name(s: &Scenario) -> String {
    format!("{:?}", s.gait.kind).to_lowercase()
}

/// Run the planner of a loaded scenario for `trial.duration` (round(duration / mpc.timestep) ticks,
/// open loop on its own LIP). Bad settings are [`AppError`]; a failing tick stops the run and is
/// reported in the outcome's `summary.error` (`qp_failures` = 1 for an MPC failure; the scenario's
/// `mpc.max_failed_ticks` is not used here).
pub fn run_plan(s: &Scenario) -> Result<PlanOutcome, AppError> {
    let mut cfg = crate::setup::planner_config(s)?;
    // Open loop there is nothing to bridge towards: a failed QP means the plan itself is infeasible,
    // so the first one stops the run (mpc.max_failed_ticks is for DART trials).
    cfg.max_failed_ticks = 0;
    let dt = cfg.mpc.dt;
    let n_ticks = (s.trial.duration / dt).round() as usize;
    if n_ticks == 0 {
        return Err(AppError::Setup {
            file: s.source.clone(),
            key: "trial.duration".into(),
            reason: format!("{} s is shorter than one MPC tick (mpc.timestep = {dt} s)", s.trial.duration),
        });
    }
    let mut planner = Planner::new(cfg).map_err(planner_input(s))?;
    // The seed's LIP disturbance (section 8.4): an input of each tick on its window.
    let d = &s.disturbance;
    let disturbed = d.duration > 0.0 && d.accel != [0.0; 2];
    let first = planner.sample(0.0).map_err(planner_input(s))?;
    let mut ticks = Vec::with_capacity(n_ticks);
    let mut samples = Vec::with_capacity(2 * n_ticks + 1);
    let mut solve_us = Vec::with_capacity(n_ticks);
    let mut changed_at = Vec::new();
    let mut max_violation: f64 = 0.0;
    let mut max_iter = 0;
    let mut error = None;
    let mut qp_failures = 0;
    let mut last = first;
    let wall0 = Instant::now();
    let sample_of = |r: &Reference, half: f64| {
        let c = r.zmp_center;
        viz::PlanSample {
            t: r.t,
            com: [r.com[0], r.com[1]],
            zmp: r.zmp,
            zmp_min: Some([c[0] - half, c[1] - half]),
            zmp_max: Some([c[0] + half, c[1] + half]),
        }
    };
    for _ in 0..n_ticks {
        if disturbed {
            let t = planner.time();
            planner.set_external_accel(if t >= d.start && t < d.start + d.duration { d.accel } else { [0.0; 2] });
        }
        let rep = match planner.tick(None) {
            Ok(r) => r,
            Err(e) => {
                if matches!(e, PlannerError::Mpc(_)) {
                    qp_failures = planner.qp_failures().max(1);
                }
                error = Some(format!("t = {:.3} s: {e}", planner.time()));
                break;
            }
        };
        let t = rep.reference.t;
        if rep.qp_failure.is_none() {
            solve_us.push(rep.solve_us);
        }
        max_iter = max_iter.max(rep.iterations);
        max_violation = max_violation.max(rep.zmp_violation);
        if rep.changed {
            changed_at.push(t);
        }
        samples.push(sample_of(&rep.reference, planner.zmp_half(rep.reference.t)));
        // Between ticks the ZMP and the square's centre are linear in time: check the middle and the end.
        for tau in [0.5 * dt, dt] {
            let r = planner.sample(t + tau).map_err(planner_input(s))?;
            max_violation = max_violation.max(planner.zmp_violation(r.t, r.zmp));
            if tau < dt {
                samples.push(sample_of(&r, planner.zmp_half(r.t)));
            } else {
                last = r;
            }
        }
        ticks.push(PlanTick { reference: rep.reference, changed: rep.changed });
    }
    let wall_s = wall0.elapsed().as_secs_f64();
    if error.is_none() {
        samples.push(sample_of(&last, planner.zmp_half(last.t)));
    }
    let end_t = ticks.len() as f64 * dt;
    let footholds = planner.footholds(end_t);
    let fict = planner.fictitious_feet();
    let squares = fict
        .iter()
        .enumerate()
        .filter(|(_, f)| f.move_end <= end_t + 1e-9)
        .map(|(j, f)| {
            // The middle of the hold: from reaching this centre to the next square's departure.
            let leave = fict.get(j + 1).map_or(f.move_end, |n| n.move_start);
            let held = 2.0 * planner.zmp_half(0.5 * (f.move_end + leave.max(f.move_end)));
            (f.center, planner.yaw_at(f.move_end), held)
        })
        .collect();
    let (dx, dy) = (last.com[0] - first.com[0], last.com[1] - first.com[1]);
    let yaw_deg = last.yaw.to_degrees();
    let steer = planner.steering().map(|st| {
        let mut t: Vec<f64> = ticks.iter().map(|k| k.reference.t).collect();
        let mut xy: Vec<[f64; 2]> = ticks.iter().map(|k| [k.reference.com[0], k.reference.com[1]]).collect();
        let mut yaw: Vec<f64> = ticks.iter().map(|k| k.reference.yaw).collect();
        t.push(last.t);
        xy.push([last.com[0], last.com[1]]);
        yaw.push(last.yaw);
        let track = crate::metrics::Track { t: &t, xy: &xy, yaw: &yaw };
        crate::metrics::steer_metrics(&track, st, &s.commands, &s.verdict)
    });
    let summary = PlanSummary {
        scenario: s.source.display().to_string(),
        gait: gait_name(s),
        duration_s: end_t,
        com_start: first.com,
        com_end: last.com,
        distance_m: dx.hypot(dy),
        heading_deg: if dx.hypot(dy) > 1e-9 { dy.atan2(dx).to_degrees() } else { 0.0 },
        max_zmp_violation_m: max_violation,
        changed_count: planner.changed_count(),
        steps_cut: planner.steps_cut(),
        changed_at_s: changed_at,
        mpc_solve_us: solve_stats(&solve_us),
        max_iterations: max_iter,
        qp_failures,
        ticks: ticks.len(),
        footholds: footholds.len(),
        wall_s,
        error,
        yaw_deg,
        plan_yaw_deg: yaw_deg,
        steer,
    };
    let command_path = planner
        .steering()
        .map(|st| {
            crate::metrics::command_path(st, [first.com[0], first.com[1]], end_t, 0.05)
                .iter()
                .map(|p| [p[0], p[1]])
                .collect()
        })
        .unwrap_or_default();
    let foothold_side = s.robot.foot_size;
    Ok(PlanOutcome { summary, ticks, footholds, squares, foothold_side, samples, command_path })
}

fn planner_input(s: &Scenario) -> impl Fn(PlannerError) -> AppError + '_ {
    move |source| AppError::Planner { file: s.source.clone(), source }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> AppError + '_ {
    move |source| AppError::Io { path: path.to_path_buf(), source }
}

fn viz_err(path: &Path) -> impl FnOnce(viz::VizError) -> AppError + '_ {
    move |e| AppError::Io { path: path.to_path_buf(), source: std::io::Error::other(e.to_string()) }
}

/// Text of plan.csv (header and one row per tick).
pub fn plan_csv(ticks: &[PlanTick]) -> String {
    let mut out = String::from("t,com_x,com_y,com_z,com_vx,com_vy,com_vz,zmp_x,zmp_y,center_x,center_y");
    for leg in LEGS {
        out.push_str(&format!(",{leg}_x,{leg}_y,{leg}_z"));
    }
    for leg in LEGS {
        out.push_str(&format!(",{leg}_contact"));
    }
    out.push_str(",changed\n");
    for k in ticks {
        let r = &k.reference;
        out.push_str(&format!("{:.4}", r.t));
        for v in r.com.iter().chain(&r.com_vel).chain(&r.zmp).chain(&r.zmp_center).chain(r.feet.iter().flatten()) {
            out.push_str(&format!(",{v:.6}"));
        }
        for c in r.contact {
            out.push_str(if c { ",1" } else { ",0" });
        }
        out.push_str(if k.changed { ",1\n" } else { ",0\n" });
    }
    out
}

/// Text of footsteps.csv.
pub fn footsteps_csv(footholds: &[quadgait_planner::Foothold]) -> String {
    let mut out = String::from("step,leg,x,y,replaced\n");
    for f in footholds {
        let step = f.step.map_or(-1, |k| k as i64);
        out.push_str(&format!("{step},{},{:.6},{:.6},{}\n", f.leg.name(), f.pos[0], f.pos[1], u8::from(f.replaced)));
    }
    out
}

/// The plot data of a run.
pub fn plan_plot(o: &PlanOutcome, title: &str) -> viz::PlanPlot {
    let footholds: Vec<viz::Foothold> = o
        .footholds
        .iter()
        .map(|f| viz::Foothold { leg: f.leg.index(), xy: f.pos, side: o.foothold_side, t_touchdown: None, yaw: f.yaw })
        .collect();
    viz::PlanPlot {
        title: title.to_string(),
        footholds: footholds.clone(),
        zmp_squares: o.squares.iter().map(|&(c, yaw, side)| viz::ZmpBox { center: c, side, theta: yaw }).collect(),
        command_path: o.command_path.clone(),
        samples: o.samples.clone(),
        replaced: footholds.iter().zip(&o.footholds).filter(|(_, f)| f.replaced).map(|(v, _)| v.clone()).collect(),
    }
}

/// Write summary.json, plan.csv, footsteps.csv and (when there is at least one sample) the two PNGs.
pub fn write_plan_outputs(o: &PlanOutcome, dir: &Path, title: &str) -> Result<(), AppError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let sp = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&o.summary)
        .map_err(|e| AppError::Io { path: sp.clone(), source: std::io::Error::other(e) })?;
    std::fs::write(&sp, json + "\n").map_err(io_err(&sp))?;
    let cp = dir.join("plan.csv");
    std::fs::write(&cp, plan_csv(&o.ticks)).map_err(io_err(&cp))?;
    let fp = dir.join("footsteps.csv");
    std::fs::write(&fp, footsteps_csv(&o.footholds)).map_err(io_err(&fp))?;
    if !o.samples.is_empty() {
        let plot = plan_plot(o, title);
        let xy = dir.join("plan_xy.png");
        viz::plot_plan_xy(&xy, &plot).map_err(viz_err(&xy))?;
        let tp = dir.join("plan_time.png");
        viz::plot_plan_time(&tp, &plot).map_err(viz_err(&tp))?;
    }
    Ok(())
}

fn default_out(scenario: &Path) -> PathBuf {
    let stem = scenario.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "scenario".into());
    Path::new("out").join(format!("plan_{stem}"))
}

/// Caption of the plots: gait, heading and step length.
fn title_of(s: &Scenario, path: &Path) -> String {
    let name = path.file_stem().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    format!(
        "{name}: {}, phi = {} deg, step {} m, {} s",
        gait_name(s),
        s.gait.heading_deg,
        s.gait.planned_step_length(),
        s.trial.duration
    )
}

/// `quadgait plan SCENARIO [--set K=V].. [--out DIR]`: plan, write, print a short summary.
pub fn cli(scenario: &Path, set: &[String], out: Option<&Path>) -> ExitCode {
    let out = out.map_or_else(|| default_out(scenario), Path::to_path_buf);
    let run = || -> Result<PlanSummary, AppError> {
        let s = Scenario::load(scenario, set)?;
        if let Some(note) = crate::setup::step_cut_note(s.gait.planned_step_length(), s.gait.step_length) {
            let _ = writeln!(std::io::stdout().lock(), "{note}");
        }
        let o = run_plan(&s)?;
        for (i, seg) in o.summary.steer.iter().flat_map(|st| st.segments.iter()).enumerate() {
            if let Some(why) = &seg.cut {
                eprintln!("{}", crate::metrics::cut_note(scenario, i, seg, why));
            }
        }
        write_plan_outputs(&o, &out, &title_of(&s, scenario))?;
        Ok(o.summary)
    };
    match run() {
        Err(e) => {
            eprintln!("quadgait: {e}");
            ExitCode::from(e.exit_code())
        }
        Ok(sum) => {
            // writeln, not println: a closed stdout (`| head`) must not panic; the files are written already
            let mut stdout = std::io::stdout().lock();
            let _ = writeln!(
                stdout,
                "{} ticks ({:.2} s): CoM moved {:.3} m along {:.1} deg; max ZMP violation {:.1e} m; {} replacement tick(s)",
                sum.ticks, sum.duration_s, sum.distance_m, sum.heading_deg, sum.max_zmp_violation_m, sum.changed_count
            );
            let _ = writeln!(
                stdout,
                "MPC solve median {:.0} us, p99 {:.0} us, max {:.0} us; wall {:.2} s; outputs in {}",
                sum.mpc_solve_us.median,
                sum.mpc_solve_us.p99,
                sum.mpc_solve_us.max,
                sum.wall_s,
                out.display()
            );
            match sum.error {
                Some(e) => {
                    eprintln!("quadgait: planner failed at {e}");
                    ExitCode::from(1)
                }
                None => ExitCode::SUCCESS,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    fn squares(text: &str) -> Vec<f64> {
        let s = quadgait_scenario::Scenario::from_str_with(text, Path::new("t.toml"), &[]).expect("scenario");
        let o = super::run_plan(&s).expect("plan");
        assert!(o.summary.error.is_none(), "{:?}", o.summary.error);
        o.squares.iter().map(|q| q.2).collect()
    }

    /// plan_xy.png draws each square at the side it has while held: the trot's four-feet square
    /// where its four feet stand, the sliding side where no four-feet phase holds it.
    #[test]
    fn drawn_squares_take_the_side_they_are_held_at() {
        let trot = squares("[gait]\nkind = \"trot\"\ntrot_four_feet_square = 0.08\n[trial]\nduration = 3.0");
        assert!(trot.len() >= 4, "{trot:?}");
        // Steps of 0.8 s with 0.5 s swings hold every square for 0.3 s, the first for the start's stand.
        assert!(trot.iter().all(|&side| (side - 0.08).abs() < 1e-12), "{trot:?}");
        let no_hold = squares(
            "[gait]\nkind = \"trot\"\nstep_time = 0.5\nswing_time = 0.5\ntrot_four_feet_square = 0.08\n[trial]\nduration = 3.0",
        );
        let small = no_hold.iter().filter(|&&side| (side - 0.02).abs() < 1e-12).count();
        assert!(small >= 3, "squares reached and left at once keep the sliding side: {no_hold:?}");
    }
}
