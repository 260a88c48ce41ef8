//! `quadgait` command line. Exit codes: 0 ran to the end without falling,
//! 1 fell (or the walking controller's planner failed mid-trial: summary.json `halted`),
//! 2 bad input or setup failure (one line on stderr).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use quadgait::dart::Collision;
use quadgait::trial;
use quadgait::AppError;

#[derive(Parser)]
#[command(name = "quadgait", about = "IS-MPC quadruped gaits checked on ANYmal B in DART")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a DART trial of a scenario.
    Trial {
        /// Scenario TOML file.
        scenario: PathBuf,
        /// Override a scenario key, e.g. --set push.force=[0,900,0].
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run many trials of one scenario (a sweep file: base, set, [grid] or [[case]]).
    Sweep {
        /// Sweep TOML file.
        sweep: PathBuf,
        /// Trials at the same time (default: available cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder (default: out/sweep_<name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run the planner alone (no robot) for trial.duration and plot the plan.
    Plan {
        /// Scenario TOML file.
        scenario: PathBuf,
        /// Override a scenario key, e.g. --set robot.com_height=0.56.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default: out/plan_<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Time the standing trial per collision detector (ode, bullet).
    Bench {
        /// Scenario TOML file (default: scenarios/stand.toml).
        scenario: Option<PathBuf>,
        /// Runs per detector.
        #[arg(long, default_value_t = 5)]
        runs: usize,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Gait scenario timed after the detector table (default: scenarios/trot_phi0.toml).
        #[arg(long)]
        gait: Option<PathBuf>,
        /// Skip the standing detector table (time the gait trial only).
        #[arg(long)]
        gait_only: bool,
    },
}

fn default_out(scenario: &Path) -> PathBuf {
    let stem = scenario.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "trial".to_string());
    Path::new("out").join(stem)
}

fn run_trial(scenario: &Path, set: &[String], out: Option<PathBuf>) -> Result<bool, AppError> {
    let out = out.unwrap_or_else(|| default_out(scenario));
    let outcome = trial::run_scenario(scenario, set, &out, Some(&quadgait::replay::write_visuals))?;
    let s = &outcome.summary;
    match (&s.fall_time_s, &s.fall_reason) {
        (Some(t), Some(why)) => println!("fell at {t:.3} s: {why}"),
        _ if s.halted.is_some() => println!("stopped at {:.3} s: {}", s.duration_s, s.halted.as_deref().unwrap_or("")),
        _ => println!("ran {:.2} s without falling", s.duration_s),
    }
    println!(
        "min base height {:.3} m, max tilt {:.2} deg, max foot slip {:.1} mm (centre travel with rolling {:.1} mm), peak torque {:.1} N m ({} at {:.2} s)",
        s.min_base_height_m,
        s.max_tilt_deg,
        s.max_foot_slip_m * 1e3,
        s.max_foot_travel_m * 1e3,
        s.peak_joint_torque_nm,
        s.peak_joint_torque_joint,
        s.peak_joint_torque_time_s
    );
    println!(
        "wall {:.2} s (physics {:.2} s), real-time factor {:.2}; outputs in {}",
        s.wall_s,
        s.physics_wall_s,
        s.realtime_factor,
        out.display()
    );
    if let Some(g) = &s.gait {
        let c = &g.criteria;
        if let Some(note) = quadgait::setup::step_cut_note(g.step_length_m, g.requested_step_length_m) {
            println!("{note}");
        }
        println!(
            "verdict: {} (distance {:.3} m vs plan {:.3} m, error {:.1} % <= 20 %; heading {:.1} vs {:.1} deg, error {:.2} <= 5; \
             slip {:.1} mm < 20; peak torque {:.1} < {:.0} N m; CoM tracking RMSE {:.1} mm; {} MPC ticks, solve median {:.0} us, \
             {} foot replacements; support lost on {} of the ticks)",
            if g.passed { "PASSED" } else { "FAILED" },
            g.distance_m,
            g.plan_distance_m,
            c.distance_error.value * 100.0,
            g.heading_deg,
            g.plan_heading_deg,
            c.heading_error_deg.value,
            s.max_foot_slip_m * 1e3,
            s.peak_joint_torque_nm,
            c.peak_joint_torque_nm.limit,
            g.com_tracking_rmse_m * 1e3,
            g.mpc_ticks,
            g.mpc_solve_us.median,
            g.changed_count,
            g.support_lost_ticks
        );
    }
    Ok(s.fell || s.halted.is_some())
}

/// `quadgait bench`, gait part: median over `runs` trials of the wall time, the time inside
/// DART's step, their ratio, the real-time factor and where the rest goes; a re-run must end
/// on the same CoM bit for bit.
fn bench_gait(path: &Path, runs: usize, set: &[String]) -> Result<(), AppError> {
    let sc = quadgait_scenario::Scenario::load(path, set)?;
    println!("{}: {} s gait trial, {} run(s), medians", path.display(), sc.trial.duration, runs);
    let (mut wall, mut phys, mut plan, mut ik, mut mpc) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut whole, mut wait, mut refw) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ahead, mut spec, mut active) = (Vec::new(), Vec::new(), Vec::new());
    let mut ends: Vec<[f64; 3]> = Vec::new();
    let mut fell = 0;
    for _ in 0..runs {
        let t0 = std::time::Instant::now();
        let (o, _) = trial::run_loaded(&sc, None)?;
        whole.push(t0.elapsed().as_secs_f64());
        let s = o.summary;
        wall.push(s.wall_s);
        phys.push(s.physics_wall_s);
        if let Some(g) = &s.gait {
            plan.push(g.planner_wall_s);
            ik.push(g.ik_wall_s);
            mpc.push(g.mpc_solve_us.median);
            wait.push(g.planner_wait_s);
            refw.push(g.reference_run_wall_s);
            ahead.push(g.planner_ahead_wall_s);
            spec.push(g.mpc_speculative_ticks as f64 / g.mpc_ticks.max(1) as f64);
            active.push(g.mpc_active_set_qps as f64 / (g.mpc_active_set_qps + g.mpc_clarabel_qps).max(1) as f64);
        }
        ends.push(s.com_end);
        fell += usize::from(s.fell);
    }
    let (w, p) = (trial::median(&wall), trial::median(&phys));
    let (pl, k) = (trial::median(&plan), trial::median(&ik));
    println!(
        "wall {w:.3} s, physics (inside DART step) {p:.3} s, wall/physics {:.2}, real-time factor {:.2}",
        if p > 0.0 { w / p } else { 0.0 },
        if w > 0.0 { sc.trial.duration / w } else { 0.0 }
    );
    let wt = trial::median(&wait);
    println!(
        "outside DART's step: planner {pl:.3} s (MPC solve median {:.0} us/tick; the loop's thread spent {wt:.3} s on it), IK {k:.3} s, rest (dynamics, state, torques, logging) {:.3} s; overhead {:.0} % of physics",
        trial::median(&mpc),
        (w - p - wt - k).max(0.0),
        if p > 0.0 { 100.0 * (w - p) / p } else { 0.0 }
    );
    println!(
        "second thread: QPs solved ahead {:.3} s, {:.0} % of the ticks used them; {:.1} % of the axis QPs solved from the last active set, the rest by clarabel",
        trial::median(&ahead),
        100.0 * trial::median(&spec),
        100.0 * trial::median(&active)
    );
    println!(
        "whole trial (setup, loop, open-loop reference run {:.3} s, figures) {:.3} s",
        trial::median(&refw),
        trial::median(&whole)
    );
    let same = ends.windows(2).all(|e| e[0].iter().zip(&e[1]).all(|(a, b)| a.to_bits() == b.to_bits()));
    println!("fell {fell}/{runs}; re-runs bit-identical (final CoM): {}", if same { "yes" } else { "NO" });
    Ok(())
}

fn run_bench(
    scenario: Option<PathBuf>,
    runs: usize,
    set: &[String],
    gait: Option<PathBuf>,
    gait_only: bool,
) -> Result<(), AppError> {
    let runs = runs.max(1);
    let gait = gait.unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/trot_phi0.toml"));
    if gait_only {
        return bench_gait(&gait, runs, set);
    }
    let path = scenario.unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stand.toml"));
    let sc = quadgait_scenario::Scenario::load(&path, set)?;
    println!("{}: {} s standing trial, {} run(s) per detector, medians", path.display(), sc.trial.duration, runs);
    println!("detector  us/step  realtime(wall)  realtime(physics)  fell");
    for c in [Collision::Ode, Collision::Bullet] {
        let (mut us, mut rt, mut rtp, mut fell) = (Vec::new(), Vec::new(), Vec::new(), 0);
        for _ in 0..runs {
            let (o, _) = trial::run_loaded(&sc, Some(c))?;
            let s = o.summary;
            let steps = s.physics_steps.max(1) as f64;
            us.push(s.physics_wall_s * 1e6 / steps);
            rt.push(s.realtime_factor);
            rtp.push(if s.physics_wall_s > 0.0 { s.duration_s / s.physics_wall_s } else { 0.0 });
            fell += usize::from(s.fell);
        }
        println!(
            "{:<8}  {:>7.1}  {:>14.2}  {:>17.2}  {fell}/{runs}",
            c.name(),
            trial::median(&us),
            trial::median(&rt),
            trial::median(&rtp)
        );
    }
    bench_gait(&gait, runs, set)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // A usage error is bad input: one line, exit 2 (clap's own text spans several lines).
        Err(e) if e.use_stderr() => {
            let text = e.to_string();
            let head: Vec<&str> = text.lines().map(str::trim).take_while(|l| !l.is_empty()).collect();
            eprintln!("quadgait: {} (see --help)", head.join(" ").trim_start_matches("error: "));
            return ExitCode::from(2);
        }
        // --help and --version
        Err(e) => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    let result = match cli.command {
        Command::Trial { scenario, set, out } => run_trial(&scenario, &set, out),
        Command::Plan { scenario, set, out } => return quadgait::plan_cmd::cli(&scenario, &set, out.as_deref()),
        Command::Bench { scenario, runs, set, gait, gait_only } => {
            run_bench(scenario, runs, &set, gait, gait_only).map(|()| false)
        }
        Command::Sweep { sweep, jobs, out } => return quadgait::sweep::cli(&sweep, jobs, out.as_deref()),
    };
    match result {
        Ok(false) => ExitCode::SUCCESS,
        Ok(true) => ExitCode::from(1),
        Err(e) => {
            eprintln!("quadgait: {e}");
            ExitCode::from(2)
        }
    }
}
