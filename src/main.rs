//! `quadgait` command line. Exit codes: 0 ran to the end without falling,
//! 1 fell, 2 bad input or setup failure (one line on stderr).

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
        _ => println!("stood {:.2} s without falling", s.duration_s),
    }
    println!(
        "min base height {:.3} m, max tilt {:.2} deg, max foot slip {:.1} mm, peak torque {:.1} N m",
        s.min_base_height_m,
        s.max_tilt_deg,
        s.max_foot_slip_m * 1e3,
        s.peak_joint_torque_nm
    );
    println!(
        "wall {:.2} s (physics {:.2} s), real-time factor {:.2}; outputs in {}",
        s.wall_s,
        s.physics_wall_s,
        s.realtime_factor,
        out.display()
    );
    Ok(s.fell)
}

fn run_bench(scenario: Option<PathBuf>, runs: usize, set: &[String]) -> Result<(), AppError> {
    let path = scenario.unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stand.toml"));
    let sc = quadgait_scenario::Scenario::load(&path, set)?;
    let runs = runs.max(1);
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
    Ok(())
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
        Command::Bench { scenario, runs, set } => run_bench(scenario, runs, &set).map(|()| false),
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
