//! `quadgait bench`: medians over repeated trials of the wall time, the time inside DART's step,
//! their ratio, the real-time factor and where the rest goes; per collision detector for the
//! standing trial. Speed is measured here, never asserted in a test.

use std::path::{Path, PathBuf};

use quadgait_dart::Collision;

use crate::error::AppError;
use crate::metrics::median;
use crate::run::run_loaded;

/// `quadgait bench`, gait part: median over `runs` trials of the wall time, the time inside
/// DART's step, their ratio, the real-time factor and where the rest goes; a re-run must end
/// on the same CoM bit for bit.
pub fn bench_gait(path: &Path, runs: usize, set: &[String]) -> Result<(), AppError> {
    let sc = quadgait_scenario::Scenario::load(path, set)?;
    println!("{}: {} s gait trial, {} run(s), medians", path.display(), sc.trial.duration, runs);
    let (mut wall, mut phys, mut plan, mut ik, mut mpc) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut whole, mut wait, mut refw) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ahead, mut spec, mut active) = (Vec::new(), Vec::new(), Vec::new());
    let (mut wbc_solve, mut wbc_read) = (Vec::new(), Vec::new());
    let mut ends: Vec<[f64; 3]> = Vec::new();
    let mut fell = 0;
    for _ in 0..runs {
        let t0 = std::time::Instant::now();
        let (o, _) = run_loaded(&sc, None)?;
        whole.push(t0.elapsed().as_secs_f64());
        let (s, gait) = (o.summary.trial, o.summary.gait);
        wall.push(s.wall_s);
        phys.push(s.physics_wall_s);
        if let Some(g) = &gait {
            plan.push(g.planner_wall_s);
            ik.push(g.ik_wall_s);
            mpc.push(g.mpc_solve_us.median);
            wait.push(g.planner_wait_s);
            refw.push(g.reference_run_wall_s);
            ahead.push(g.planner_ahead_wall_s);
            spec.push(g.mpc_speculative_ticks as f64 / g.mpc_ticks.max(1) as f64);
            active.push(g.mpc_active_set_qps as f64 / (g.mpc_active_set_qps + g.mpc_clarabel_qps).max(1) as f64);
            if let Some(w) = &g.wbc {
                wbc_solve.push(w.solve_us.median);
                wbc_read.push(w.dynamics_us.median);
            }
        }
        ends.push(s.com_end);
        fell += usize::from(s.fell);
    }
    let (w, p) = (median(&wall), median(&phys));
    let (pl, k) = (median(&plan), median(&ik));
    println!(
        "wall {w:.3} s, physics (inside DART step) {p:.3} s, wall/physics {:.2}, real-time factor {:.2}",
        if p > 0.0 { w / p } else { 0.0 },
        if w > 0.0 { sc.trial.duration / w } else { 0.0 }
    );
    let wt = median(&wait);
    println!(
        "outside DART's step: planner {pl:.3} s (MPC solve median {:.0} us/tick; the loop's thread spent {wt:.3} s on it), IK {k:.3} s, rest (dynamics, state, torques, logging) {:.3} s; overhead {:.0} % of physics",
        median(&mpc),
        (w - p - wt - k).max(0.0),
        if p > 0.0 { 100.0 * (w - p) / p } else { 0.0 }
    );
    println!(
        "second thread: QPs solved ahead {:.3} s, {:.0} % of the ticks used them; {:.1} % of the axis QPs solved from the last active set, the rest by clarabel",
        median(&ahead),
        100.0 * median(&spec),
        100.0 * median(&active)
    );
    if !wbc_solve.is_empty() {
        println!(
            "whole-body QP: build-and-solve median {:.1} us, dynamics read median {:.1} us (per solve)",
            median(&wbc_solve),
            median(&wbc_read)
        );
    }
    println!(
        "whole trial (setup, loop, open-loop reference run {:.3} s, figures) {:.3} s",
        median(&refw),
        median(&whole)
    );
    let same = ends.windows(2).all(|e| e[0].iter().zip(&e[1]).all(|(a, b)| a.to_bits() == b.to_bits()));
    println!("fell {fell}/{runs}; re-runs bit-identical (final CoM): {}", if same { "yes" } else { "NO" });
    Ok(())
}

pub fn run_bench(
    scenario: Option<PathBuf>,
    runs: usize,
    set: &[String],
    gait: Option<PathBuf>,
    gait_only: bool,
) -> Result<(), AppError> {
    let runs = runs.max(1);
    let gait = gait.unwrap_or_else(|| Path::new("scenarios/trot_phi0.toml").to_path_buf());
    if gait_only {
        return bench_gait(&gait, runs, set);
    }
    let path = scenario.unwrap_or_else(|| Path::new("scenarios/stand.toml").to_path_buf());
    let sc = quadgait_scenario::Scenario::load(&path, set)?;
    println!("{}: {} s standing trial, {} run(s) per detector, medians", path.display(), sc.trial.duration, runs);
    println!("detector  us/step  realtime(wall)  realtime(physics)  fell");
    for c in [Collision::Ode, Collision::Bullet] {
        let (mut us, mut rt, mut rtp, mut fell) = (Vec::new(), Vec::new(), Vec::new(), 0);
        for _ in 0..runs {
            let (o, _) = run_loaded(&sc, Some(c))?;
            let s = o.summary.trial;
            let steps = s.physics_steps.max(1) as f64;
            us.push(s.physics_wall_s * 1e6 / steps);
            rt.push(s.realtime_factor);
            rtp.push(if s.physics_wall_s > 0.0 { s.duration_s / s.physics_wall_s } else { 0.0 });
            fell += usize::from(s.fell);
        }
        println!("{:<8}  {:>7.1}  {:>14.2}  {:>17.2}  {fell}/{runs}", c.name(), median(&us), median(&rt), median(&rtp));
    }
    bench_gait(&gait, runs, set)
}
