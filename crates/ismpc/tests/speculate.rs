//! `Mpc::speculate`: a QP solved ahead for a predicted CoM and moved to the measured one must
//! be the QP's solution at the measured state (checked against a fresh solver).

use quadgait_ismpc::{integrate, FictitiousFoot, Mpc, MpcConfig, MpcInput, QpLayout, SolverOptions};

mod common;
use common::straight_plan;

struct Outcome {
    ticks: usize,
    speculative: usize,
    /// max |ZMP velocity to apply, speculative − fresh|, m/s.
    max_zd_diff: f64,
    /// max |decision footstep, speculative − fresh|, m.
    max_step_diff: f64,
}

/// Closed loop where each tick's CoM position is the LIP prediction plus `noise(k)` (m): the
/// QP is speculated at the prediction and solved at the noisy state, next to a fresh solver.
fn run(cfg: MpcConfig, t_step: f64, ticks: usize, noise: impl Fn(usize) -> [f64; 2]) -> Outcome {
    let mut plan = straight_plan(60, 0.075, t_step);
    let mut mpc = Mpc::new(cfg).expect("config");
    // The reference is clarabel alone (no speculation, no active-set path).
    let mut fresh =
        Mpc::new(MpcConfig { solver: SolverOptions { active_set: false, ..cfg.solver }, ..cfg }).expect("config");
    let eta = mpc.eta();
    let (mut pred, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
    let mut out = Outcome { ticks, speculative: 0, max_zd_diff: 0.0, max_step_diff: 0.0 };
    for k in 0..ticks {
        let t = k as f64 * cfg.dt;
        let n = noise(k);
        let com = [[pred[0][0] + n[0], pred[0][1]], [pred[1][0] + n[1], pred[1][1]]];
        let input = MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] };
        let s = mpc.solve(&input).expect("tick solves");
        let f = fresh.solve(&input).expect("fresh tick solves");
        out.speculative += usize::from(s.speculative);
        assert!(!f.speculative, "a solver that never speculated moved a solution");
        for a in 0..2 {
            out.max_zd_diff = out.max_zd_diff.max((s.zmp_vel[a][0] - f.zmp_vel[a][0]).abs());
        }
        assert_eq!(s.footsteps.len(), f.footsteps.len());
        for (&(j, p), &(jf, pf)) in s.footsteps.iter().zip(&f.footsteps) {
            assert_eq!(j, jf);
            out.max_step_diff = out.max_step_diff.max((p[0] - pf[0]).abs()).max((p[1] - pf[1]).abs());
        }
        for &(j, p) in &s.footsteps {
            plan[j].center = p;
        }
        for a in 0..2 {
            let zd = s.zmp_vel[a][0];
            let (x, xd) = integrate(eta, com[a][0], com[a][1], zmp[a], zd, 0.0, cfg.dt);
            pred[a] = [x, xd];
            zmp[a] += zd * cfg.dt;
        }
        let next = MpcInput { t: (k + 1) as f64 * cfg.dt, com: pred, zmp, plan: &plan, extra_accel: [0.0; 2] };
        mpc.speculate(&next);
    }
    out
}

fn per_axis(mut cfg: MpcConfig) -> MpcConfig {
    cfg.layout = QpLayout::PerAxis;
    cfg
}

/// Tight clarabel tolerances: the interior-point solution then sits on its active set, and
/// the comparison checks the sensitivity, not the solver's accuracy.
fn tight(mut cfg: MpcConfig) -> MpcConfig {
    cfg.solver.tol_gap = 1e-11;
    cfg.solver.tol_feas = 1e-11;
    cfg
}

#[test]
fn speculation_at_the_exact_state_is_used_every_tick_and_matches_a_fresh_solve() {
    let o = run(tight(per_axis(MpcConfig::trot())), 0.8, 300, |_| [0.0; 2]);
    // tick 0 has no speculation before it
    assert_eq!(o.speculative, o.ticks - 1);
    assert!(o.max_zd_diff < 1e-8, "zd diff {:e}", o.max_zd_diff);
    assert!(o.max_step_diff < 1e-10, "step diff {:e}", o.max_step_diff);
}

#[test]
fn speculation_moved_to_a_measured_state_is_the_qp_solution_there() {
    // millimetre measurement noise changing every tick (the trial's CoM tracking error is of
    // this order but drifts slowly): it moves zd by ~0.1 m/s and often changes the active set
    let noise = |k: usize| [0.002 * (0.7 * k as f64).sin(), 0.0015 * (1.3 * k as f64).cos()];
    for (name, cfg, t_step) in [("trot", MpcConfig::trot(), 0.8), ("walk", MpcConfig::walk(), 0.5)] {
        let o = run(tight(per_axis(cfg)), t_step, 400, noise);
        eprintln!(
            "{name}: {}/{} ticks speculative, max zd diff {:.2e} m/s, max step diff {:.2e} m",
            o.speculative, o.ticks, o.max_zd_diff, o.max_step_diff
        );
        assert!(o.max_zd_diff < 1e-8, "{name}: zd diff {:e}", o.max_zd_diff);
        assert!(o.max_step_diff < 1e-10, "{name}: step diff {:e}", o.max_step_diff);
        assert!(o.speculative * 5 >= o.ticks, "{name}: only {}/{} speculative", o.speculative, o.ticks);
    }
}

#[test]
fn a_slowly_drifting_measurement_keeps_the_active_set_on_most_ticks() {
    // a tracking error e(t) of 2 mm drifting over 2 s, at the default tolerances (1e-5): the
    // state fed back moves by e(t_k) - e(t_{k-1}) off the prediction. Measured: trot 388, walk
    // 372 of 400 ticks speculative (the solutions ahead are exact, from the active set; with
    // clarabel's interior-point solutions, which sit less clearly on their active set, 322
    // and 307)
    let e = |k: usize| {
        let t = k as f64 * 0.01;
        [0.002 * (std::f64::consts::PI * t).sin(), 0.002 * (std::f64::consts::PI * t).cos()]
    };
    let noise = |k: usize| {
        let (now, before) = (e(k), e(k.saturating_sub(1)));
        [now[0] - before[0], now[1] - before[1]]
    };
    for (name, cfg, t_step) in [("trot", MpcConfig::trot(), 0.8), ("walk", MpcConfig::walk(), 0.5)] {
        let o = run(per_axis(cfg), t_step, 400, noise);
        eprintln!(
            "{name}: {}/{} ticks speculative, max zd diff {:.2e} m/s, max step diff {:.2e} m",
            o.speculative, o.ticks, o.max_zd_diff, o.max_step_diff
        );
        // clarabel's accuracy at these tolerances (~1e-4 m on the smooth modes of the ZMP
        // trajectory) is the difference; the exactness is checked at tight tolerances above
        assert!(o.max_zd_diff < 1e-2, "{name}: zd diff {:e}", o.max_zd_diff);
        assert!(o.speculative * 100 >= o.ticks * 85, "{name}: only {}/{} speculative", o.speculative, o.ticks);
    }
}

#[test]
fn speculation_for_other_plan_data_is_not_used() {
    let cfg = per_axis(MpcConfig::trot());
    let plan = straight_plan(60, 0.075, 0.8);
    let mut other = plan.clone();
    other[2].center[1] += 0.01;
    let mut mpc = Mpc::new(cfg).expect("config");
    fn at(t: f64, plan: &[FictitiousFoot]) -> MpcInput<'_> {
        MpcInput { t, com: [[0.0; 2]; 2], zmp: [0.0; 2], plan, extra_accel: [0.0; 2] }
    }
    let cases: [(&str, MpcInput, MpcInput); 3] = [
        ("time", at(0.0, &plan), at(0.01, &plan)),
        ("plan", at(0.0, &plan), at(0.0, &other)),
        ("zmp", at(0.0, &plan), MpcInput { zmp: [0.001, 0.0], ..at(0.0, &plan) }),
    ];
    for (what, ahead, now) in cases {
        assert!(mpc.speculate(&ahead), "{what}: speculation kept");
        assert!(!mpc.solve(&now).expect("solves").speculative, "{what}: a speculation for other data was used");
    }
    // and it is used once only
    assert!(mpc.speculate(&at(0.0, &plan)));
    assert!(mpc.solve(&at(0.0, &plan)).expect("solves").speculative);
    assert!(!mpc.solve(&at(0.0, &plan)).expect("solves").speculative);
}

#[test]
fn the_block_layout_does_not_speculate() {
    let mut cfg = MpcConfig::trot();
    cfg.layout = QpLayout::Block;
    let plan = straight_plan(60, 0.075, 0.8);
    let mut mpc = Mpc::new(cfg).expect("config");
    let input = MpcInput { t: 0.0, com: [[0.0; 2]; 2], zmp: [0.0; 2], plan: &plan, extra_accel: [0.0; 2] };
    assert!(!mpc.speculate(&input));
    assert!(!mpc.solve(&input).expect("solves").speculative);
}
