//! `quadgait` command line. Exit codes: 0 ran to the end without falling, 1 fell (or the
//! controller halted: summary.json `halted`), 2 bad input or setup failure, 3 internal error (a
//! panic, a thread that died); 1-3 with one line on stderr.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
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
        /// Also write the controller's per-tick log (CSV) to this file (gait trials).
        #[arg(long, value_name = "FILE")]
        tick_log: Option<PathBuf>,
        /// Leave out snapshots.png (replay.html is still written): a sweep's trials run so, as the
        /// strip's software rendering is a fixed cost every trial would pay.
        #[arg(long)]
        no_snapshots: bool,
    },
    /// Run many trials of one scenario (a sweep file: base, set, [grid] or [[case]]); or list them
    /// as shell commands (--list), or gather the results of runs elsewhere (--collect).
    Sweep {
        /// Sweep TOML file (put it before --collect's folders).
        sweep: PathBuf,
        /// Trials at the same time (default: available cores). With --list, 1 leaves
        /// `--set runtime.spin_wait=false` off the lines (they will run one at a time).
        #[arg(long, conflicts_with = "collect")]
        jobs: Option<usize>,
        /// Output folder (default: out/sweep_<name>). With --list: the folder the printed lines
        /// write into (trials/NNN); with --collect: where results.csv and results.png go.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only the trials with index % N == K-1 (K from 1 to N): run N shards, one per machine
        /// or array task, each with its own --out, then --collect their folders.
        #[arg(long, value_name = "K/N", conflicts_with = "collect", allow_hyphen_values = true)]
        shard: Option<String>,
        /// Print each trial (or the shard's) as one self-contained shell command line (absolute
        /// paths, quoted values) and run nothing: feed them to GNU parallel, sh or a scheduler.
        #[arg(long, conflicts_with = "collect")]
        list: bool,
        /// Run nothing: write results.csv and results.png into --out from the trials/NNN folders
        /// under these folders (shards' --out folders), as a direct run would; exit 1 when a trial
        /// is in none of them.
        #[arg(long, value_name = "DIR", num_args = 1..)]
        collect: Vec<PathBuf>,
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
    /// Time the standing trial per collision detector (ode, bullet), then a gait trial.
    Bench {
        /// Scenario TOML file (default: scenarios/stand.toml, from the working folder).
        scenario: Option<PathBuf>,
        /// Runs per detector.
        #[arg(long, default_value_t = 5)]
        runs: usize,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Gait scenario timed after the detector table (default: scenarios/trot_phi0.toml, from the
        /// working folder).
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

fn run_trial(
    scenario: &Path,
    set: &[String],
    out: Option<PathBuf>,
    tick_log: Option<&Path>,
    snapshots: bool,
) -> Result<bool, AppError> {
    let out = out.unwrap_or_else(|| default_out(scenario));
    let hook: quadgait::run::ReplayHook =
        if snapshots { &quadgait::replay::write_visuals } else { &quadgait::replay::write_replay };
    let outcome = quadgait::run::run_scenario(scenario, set, &out, tick_log, Some(hook))?;
    let s = &outcome.summary.trial;
    match (&s.fall_time_s, &s.fall_reason) {
        (Some(t), Some(why)) => {
            println!("fell at {t:.3} s: {why}");
            eprintln!("quadgait: {}: fell at {t:.3} s: {why}", scenario.display());
        }
        _ if s.halted.is_some() => {
            let why = s.halted.as_deref().unwrap_or("");
            println!("stopped at {:.3} s: {why}", s.duration_s);
            eprintln!("quadgait: {}: stopped at {:.3} s: {why}", scenario.display(), s.duration_s);
        }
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
    if let Some(g) = &outcome.summary.gait {
        for (i, seg) in g.steer.iter().flat_map(|st| st.segments.iter()).enumerate() {
            if let Some(why) = &seg.cut {
                eprintln!("{}", quadgait::metrics::cut_note(scenario, i, seg, why));
            }
        }
        let c = &g.criteria;
        if let Some(note) = quadgait::setup::step_cut_note(g.step_length_m, g.requested_step_length_m) {
            println!("{note}");
        }
        println!(
            "verdict: {} (distance {:.3} m vs plan {:.3} m, error {:.1} % <= {:.0} %; heading {:.1} vs {:.1} deg, error {:.2} <= {}; \
             slip {:.1} mm < {}; peak torque {:.1} < {:.0} N m; CoM tracking RMSE {:.1} mm; {} MPC ticks, solve median {:.0} us, \
             {} foot replacements; support lost on {} of the ticks)",
            if g.passed { "PASSED" } else { "FAILED" },
            g.distance_m,
            g.plan_distance_m,
            c.distance_error.value * 100.0,
            c.distance_error.limit * 100.0,
            g.heading_deg,
            g.plan_heading_deg,
            c.heading_error_deg.value,
            c.heading_error_deg.limit,
            s.max_foot_slip_m * 1e3,
            c.foot_slip_m.limit * 1e3,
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

fn main() -> ExitCode {
    // A panic anywhere is a bug: one line on stderr and exit 3, not Rust's multi-line report.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".to_string());
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!("quadgait: internal error: {}{at}", msg.replace('\n', " "));
    }));
    match std::panic::catch_unwind(run_cli) {
        Ok(code) => code,
        Err(_) => ExitCode::from(3),
    }
}

fn run_cli() -> ExitCode {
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
        Command::Trial { scenario, set, out, tick_log, no_snapshots } => {
            run_trial(&scenario, &set, out, tick_log.as_deref(), !no_snapshots)
        }
        Command::Plan { scenario, set, out } => return quadgait::plan_cmd::cli(&scenario, &set, out.as_deref()),
        Command::Bench { scenario, runs, set, gait, gait_only } => {
            quadgait::bench::run_bench(scenario, runs, &set, gait, gait_only).map(|()| false)
        }
        Command::Sweep { sweep, jobs, out, shard, list, collect } => {
            return quadgait::sweep::cli(&quadgait::sweep::SweepCommand { sweep, jobs, out, shard, list, collect })
        }
    };
    match result {
        Ok(false) => ExitCode::SUCCESS,
        Ok(true) => ExitCode::from(1),
        Err(e) => {
            eprintln!("quadgait: {}", e.to_string().replace('\n', " "));
            ExitCode::from(e.exit_code())
        }
    }
}
