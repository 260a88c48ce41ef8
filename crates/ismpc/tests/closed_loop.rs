//! Closed-loop and constraint checks of the IS-MPC against independent computations.

use quadgait_ismpc::{
    integrate, square_center, FictitiousFoot, Mpc, MpcConfig, MpcError, MpcInput, QpLayout, SolverStatus, Tail,
};

mod common;
use common::straight_plan;

/// Worst ZMP excursion outside its square over the predicted samples, m
/// (the plan already carries the decision footsteps).
fn square_violation(plan: &[FictitiousFoot], t: f64, dt: f64, pred: &[Vec<f64>; 2], half: f64) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for (i, (zx, zy)) in pred[0].iter().zip(&pred[1]).enumerate() {
        let c = square_center(plan, t + (i + 1) as f64 * dt);
        worst = worst.max((zx - c[0]).abs() - half).max((zy - c[1]).abs() - half);
    }
    worst
}

struct Run {
    /// max |CoM - ZMP| over the run, m (per tick, both axes).
    max_com_zmp: f64,
    /// max violation of the ZMP square over every prediction, m.
    max_violation: f64,
    /// max |footstep - original plan|, m.
    max_dev: f64,
    /// max lateral footstep deviation (signed, largest), m.
    max_dev_y: f64,
    ticks: usize,
}

/// Simulates `seconds` of closed loop with the exact LIP; the decision footsteps are written
/// back into the plan. Stops early when |CoM - ZMP| exceeds 1 m (divergence).
/// `consistent`: start with the CoM
/// velocity that puts the DCM on the plan's bounded solution (else at rest).
fn run(cfg: MpcConfig, t_step: f64, seconds: f64, dist: [f64; 2], consistent: bool) -> Result<Run, MpcError> {
    let original = straight_plan(60, 0.075, t_step);
    let mut plan = original.clone();
    let mut mpc = Mpc::new(cfg)?;
    let eta = mpc.eta();
    let mut com = [[0.0, 0.0], [0.0, 0.0]];
    if consistent {
        // x_u = eta ∫_0^30s e^{-eta τ} c(τ) dτ by Simpson, x = 0 so xd = eta x_u.
        let h = 1e-3;
        let f = |x: f64| (-eta * x).exp() * square_center(&plan, x)[0];
        let xu: f64 = (0..30_000)
            .map(|i| {
                let a = i as f64 * h;
                h / 6.0 * (f(a) + 4.0 * f(a + h / 2.0) + f(a + h))
            })
            .sum::<f64>()
            * eta;
        com[0][1] = eta * xu;
    }
    let mut zmp = [0.0, 0.0];
    let mut out = Run { max_com_zmp: 0.0, max_violation: f64::NEG_INFINITY, max_dev: 0.0, max_dev_y: 0.0, ticks: 0 };
    let n = (seconds / cfg.dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * cfg.dt;
        let sol = mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: dist })?;
        for &(j, f) in &sol.footsteps {
            plan[j].center = f;
            out.max_dev = out.max_dev.max((f[0] - original[j].center[0]).abs());
            out.max_dev = out.max_dev.max((f[1] - original[j].center[1]).abs());
            out.max_dev_y = out.max_dev_y.max(f[1] - original[j].center[1]);
        }
        out.max_violation =
            out.max_violation.max(square_violation(&plan, t, cfg.dt, &sol.zmp_pred, 0.5 * cfg.foot_size));
        for a in 0..2 {
            let zd = sol.zmp_vel[a][0];
            let (x, xd) = integrate(eta, com[a][0], com[a][1], zmp[a], zd, dist[a], cfg.dt);
            com[a] = [x, xd];
            zmp[a] += zd * cfg.dt;
            out.max_com_zmp = out.max_com_zmp.max((com[a][0] - zmp[a]).abs());
        }
        out.ticks = k + 1;
        if out.max_com_zmp > 1.0 {
            break;
        }
    }
    Ok(out)
}

#[test]
fn stability_constraint_keeps_com_bounded_for_20_s_and_removing_it_diverges() {
    let on = run(MpcConfig::trot(), 0.8, 20.0, [0.0; 2], false).unwrap();
    assert_eq!(on.ticks, 2000);
    assert!(on.max_com_zmp < 0.05, "CoM-ZMP {} m", on.max_com_zmp);
    let off = run(MpcConfig { stability_constraint: false, ..MpcConfig::trot() }, 0.8, 20.0, [0.0; 2], false).unwrap();
    assert!(off.max_com_zmp > 1.0, "without the constraint CoM-ZMP only {} m", off.max_com_zmp);
    assert!(off.ticks < 2000);
    eprintln!(
        "stable: max |CoM-ZMP| = {:.4} m over 20 s; unconstrained: > 1 m after {:.2} s",
        on.max_com_zmp,
        off.ticks as f64 * 0.01
    );
}

#[test]
fn zmp_stays_inside_its_square_at_every_sample() {
    for (cfg, t_step) in [(MpcConfig::trot(), 0.8), (MpcConfig::walk(), 0.5)] {
        let r = run(cfg, t_step, 6.0, [0.0; 2], false).unwrap();
        assert!(r.max_violation < 1e-6, "ZMP outside square by {} m", r.max_violation);
        assert!(r.max_com_zmp < 0.05);
    }
}

#[test]
fn footstep_deviation_without_disturbance_is_only_the_beta_tradeoff() {
    // Started on the plan's bounded trajectory (x_u(0) = eta ∫ e^{-eta τ} c(τ) dτ), nothing
    // forces the feet off the plan; what is left is the O(1/beta) pull of the ZMP-velocity cost
    // (shorter steps, less ZMP motion). Check it is tiny and scales as 1/beta: a deviation
    // forced by a constraint would not. (Window 5..15 because near 1e-6 m the solver's
    // accuracy shows.)
    for (cfg, t_step) in [(MpcConfig::trot(), 0.8), (MpcConfig::walk(), 0.5)] {
        let r = run(cfg, t_step, 6.0, [0.0; 2], true).unwrap();
        assert!(r.max_dev < 2e-4, "footstep deviation {} m", r.max_dev);
        assert!(r.max_violation < 1e-6);
        let softer = MpcConfig { beta: 0.1 * cfg.beta, ..cfg };
        let r10 = run(softer, t_step, 6.0, [0.0; 2], true).unwrap();
        let ratio = r10.max_dev / r.max_dev;
        assert!((5.0..15.0).contains(&ratio), "dev {} m with beta, {} m with beta/10", r.max_dev, r10.max_dev);
    }
}

#[test]
fn known_lateral_disturbance_moves_footsteps_outward_and_stays_bounded() {
    // 0.5 m/s^2 along y (the seed's 8.4): the ZMP must sit d/eta^2 ~ 2.9 cm beside the CoM,
    // beyond the 1 cm half square, so the footsteps have to move to +y.
    let r = run(MpcConfig::trot(), 0.8, 8.0, [0.0, 0.5], false).unwrap();
    assert_eq!(r.ticks, 800);
    let eta2 = 9.81 / 0.56;
    assert!(r.max_dev_y > 0.5 / eta2 - 0.01 - 1e-3, "footsteps moved only {} m", r.max_dev_y);
    assert!(r.max_com_zmp < 0.1, "CoM-ZMP {}", r.max_com_zmp);
    assert!(r.max_violation < 1e-6);
}

#[test]
fn stability_constraint_holds_on_the_continuous_trajectory() {
    // Independent check of the discrete stability constraint: rebuild z(t) piecewise linear from
    // the solution (zmp_pred over C, then the plan's square-centre velocities, then constant),
    // and integrate eta ∫ e^{-eta τ} z(t+τ) dτ by composite Simpson; it must equal x + xd/eta.
    for tail in [Tail::Truncated, Tail::Periodic] {
        let cfg = MpcConfig { tail, ..MpcConfig::trot() };
        let mut plan = straight_plan(30, 0.075, 0.8);
        let mut mpc = Mpc::new(cfg).unwrap();
        let eta = mpc.eta();
        let t = 1.13;
        let com = [[0.11, 0.12], [0.004, -0.01]];
        let zmp = [0.09, 0.0];
        let sol = mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] }).unwrap();
        for &(j, f) in &sol.footsteps {
            plan[j].center = f;
        }
        let (c, p, dt) = (cfg.control_horizon, cfg.prediction_horizon, cfg.dt);
        for a in 0..2 {
            // Node values z_0..z_P.
            let mut nodes = vec![zmp[a]];
            nodes.extend_from_slice(&sol.zmp_pred[a]);
            for i in c..p {
                let d = square_center(&plan, t + (i + 1) as f64 * dt)[a] - square_center(&plan, t + i as f64 * dt)[a];
                let last = nodes[nodes.len() - 1];
                nodes.push(last + d);
            }
            let z_at = |tau: f64| {
                let s = tau / dt;
                let i = (s.floor() as usize).min(p - 1);
                let f = s - i as f64;
                nodes[i] + f * (nodes[i + 1] - nodes[i])
            };
            // Simpson on each sample interval (exact breakpoints), 8 sub-steps.
            let mut integral = 0.0;
            for i in 0..p {
                let m = 8;
                let h = dt / m as f64;
                for s in 0..m {
                    let a0 = i as f64 * dt + s as f64 * h;
                    let f = |x: f64| (-eta * x).exp() * z_at(x);
                    integral += h / 6.0 * (f(a0) + 4.0 * f(a0 + h / 2.0) + f(a0 + h));
                }
            }
            let tp = p as f64 * dt;
            let rhs = match tail {
                // constant z_P after P
                Tail::Truncated => eta * integral + (-eta * tp).exp() * nodes[p],
                // velocities repeat with period P: z(τ + T) = z(τ) + (z_P - z_0)
                // velocities repeat with period T = P dt: z(τ + T) = z(τ) + (z_P - z_0), so
                // I = J + q (I + z_P - z_0), q = e^{-eta T}
                Tail::Periodic => {
                    let q = (-eta * tp).exp();
                    (eta * integral + q * (nodes[p] - nodes[0])) / (1.0 - q)
                }
            };
            let xu = com[a][0] + com[a][1] / eta;
            assert!((rhs - xu).abs() < 1e-6, "{tail:?} axis {a}: {rhs} vs x_u {xu}");
        }
    }
}

#[test]
fn far_away_com_is_reported_infeasible_with_a_readable_message() {
    let plan = straight_plan(30, 0.075, 0.8);
    let mut mpc = Mpc::new(MpcConfig::trot()).unwrap();
    let err = mpc
        .solve(&MpcInput {
            t: 0.0,
            com: [[0.0, 10.0], [0.0, 0.0]],
            zmp: [0.0, 0.0],
            plan: &plan,
            extra_accel: [0.0; 2],
        })
        .unwrap_err();
    match &err {
        MpcError::Solver { status, t } => {
            assert!(matches!(status, SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible));
            assert_eq!(*t, 0.0);
        }
        other => panic!("expected Solver error, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("PrimalInfeasible") && msg.contains("t = 0 s"), "{msg}");
    // The same Mpc recovers on a feasible tick afterwards.
    mpc.solve(&MpcInput { t: 0.0, com: [[0.0, 0.0], [0.0, 0.0]], zmp: [0.0, 0.0], plan: &plan, extra_accel: [0.0; 2] })
        .unwrap();
}

#[test]
fn bad_input_is_an_error_not_a_nan() {
    let plan = straight_plan(10, 0.075, 0.8);
    let mut mpc = Mpc::new(MpcConfig::walk()).unwrap();
    let base = MpcInput { t: 0.0, com: [[0.0, 0.0], [0.0, 0.0]], zmp: [0.0, 0.0], plan: &plan, extra_accel: [0.0; 2] };
    let e = mpc.solve(&MpcInput { com: [[f64::NAN, 0.0], [0.0, 0.0]], ..base }).unwrap_err();
    assert!(matches!(e, MpcError::InvalidInput { field: "com", .. }));
    let e = mpc.solve(&MpcInput { plan: &[], ..base }).unwrap_err();
    assert!(matches!(e, MpcError::PlanTooShort { got: 0, .. }));
    let e = mpc.solve(&MpcInput { extra_accel: [0.0, f64::INFINITY], ..base }).unwrap_err();
    assert!(matches!(e, MpcError::InvalidInput { field: "extra_accel", .. }));
}

#[test]
fn layouts_and_solver_reuse_give_the_same_tick() {
    let plan = straight_plan(30, 0.075, 0.8);
    let input = MpcInput {
        t: 0.37,
        com: [[0.01, 0.05], [0.003, -0.02]],
        zmp: [0.0, 0.001],
        plan: &plan,
        extra_accel: [0.0, 0.1],
    };
    let mut reference = None;
    for layout in [QpLayout::Block, QpLayout::PerAxis, QpLayout::PerAxisParallel] {
        for reuse in [true, false] {
            let mut cfg = MpcConfig::trot();
            cfg.layout = layout;
            cfg.solver.reuse_solver = reuse;
            cfg.solver.tol_gap = 1e-8;
            cfg.solver.tol_feas = 1e-8;
            cfg.solver.refine_max_iter = 10;
            let mut mpc = Mpc::new(cfg).unwrap();
            // Two ticks so that the reused solver goes through the update path.
            mpc.solve(&MpcInput { t: 0.36, ..input }).unwrap();
            let s = mpc.solve(&input).unwrap();
            match &reference {
                None => reference = Some(s),
                Some(r) => {
                    for a in 0..2 {
                        for (x, y) in r.zmp_pred[a].iter().zip(&s.zmp_pred[a]) {
                            assert!((x - y).abs() < 1e-5, "{layout:?} reuse={reuse}: {x} vs {y}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn regression_linear_cost_scaled_like_hessian_keeps_zmp_still_when_unconstrained() {
    // Bug: q lacked the 1/dt^2 of P, so the ZMP lagged its square. With the square huge and no
    // stability constraint the QP is min sum zd^2 with z_0 fixed: the ZMP must not move at all.
    let plan = straight_plan(30, 0.075, 0.8);
    let cfg = MpcConfig { foot_size: 20.0, stability_constraint: false, ..MpcConfig::trot() };
    let mut mpc = Mpc::new(cfg).unwrap();
    let s = mpc
        .solve(&MpcInput {
            t: 0.5,
            com: [[0.03, 0.1], [0.0, 0.0]],
            zmp: [0.02, -0.01],
            plan: &plan,
            extra_accel: [0.0; 2],
        })
        .unwrap();
    for a in 0..2 {
        let z0 = [0.02, -0.01][a];
        assert!(s.zmp_vel[a].iter().all(|v| v.abs() < 1e-4), "{:?}", &s.zmp_vel[a][..5]);
        assert!(s.zmp_pred[a].iter().all(|z| (z - z0).abs() < 1e-5));
    }
}

/// A CoM at `x = (0, 0)` whose DCM is `xu` per axis.
fn com_with_dcm(eta: f64, xu: [f64; 2]) -> [[f64; 2]; 2] {
    [[0.0, eta * xu[0]], [0.0, eta * xu[1]]]
}

#[test]
fn feasible_dcm_interval_is_where_clarabel_finds_the_qp_feasible() {
    feasible_dcm_interval_matches_the_solver(MpcConfig::trot());
}

/// With a larger square while it is held at a foot (`hold_size`), the interval is still exact
/// and wider than with the point foot's square alone.
#[test]
fn a_larger_held_square_widens_the_feasible_dcm_interval_exactly() {
    let held = MpcConfig { hold_size: Some(0.1), ..MpcConfig::trot() };
    let (small, large) =
        (feasible_dcm_interval_matches_the_solver(MpcConfig::trot()), feasible_dcm_interval_matches_the_solver(held));
    for (s, l) in small.iter().zip(&large) {
        for a in 0..2 {
            let (ws, wl) = (s[a][1] - s[a][0], l[a][1] - l[a][0]);
            assert!(wl > ws + 0.005, "axis {a}: {wl} m not wider than {ws} m");
        }
    }
}

/// Checks the tick's feasible DCM interval against clarabel at t = 0.1 and 0.5 s; returns them.
fn feasible_dcm_interval_matches_the_solver(cfg: MpcConfig) -> Vec<[[f64; 2]; 2]> {
    let plan = straight_plan(60, 0.075, 0.8);
    let mut mpc = Mpc::new(cfg).unwrap();
    let eta = mpc.eta();
    let mut out = Vec::new();
    // t = 0.1: quad support, decision feet ahead; t = 0.5: a foot moving (its square sliding).
    for t in [0.1, 0.5] {
        let probe =
            MpcInput { t, com: com_with_dcm(eta, [0.0; 2]), zmp: [0.01, 0.0], plan: &plan, extra_accel: [0.0; 2] };
        let iv = mpc.feasible_dcm(&probe).unwrap();
        for a in 0..2 {
            let [lo, hi] = iv[a];
            let width = hi - lo;
            assert!(width > 0.019 && width < 1.0, "t {t} axis {a}: interval {lo}..{hi}");
            for (xu, feasible) in [
                (lo + 0.1 * width, true),
                (hi - 0.1 * width, true),
                (lo - 0.05 * width, false),
                (hi + 0.05 * width, false),
            ] {
                let mut d = [0.5 * (iv[0][0] + iv[0][1]), 0.5 * (iv[1][0] + iv[1][1])];
                d[a] = xu;
                let res = mpc.solve(&MpcInput { com: com_with_dcm(eta, d), ..probe });
                assert_eq!(res.is_ok(), feasible, "t {t} axis {a} xu {xu} in {lo}..{hi}: {res:?}");
                if !feasible {
                    assert!(matches!(res, Err(MpcError::Solver { .. })), "{res:?}");
                }
            }
        }
        out.push(iv);
    }
    out
}

#[test]
fn dcm_projection_solves_an_uncapturable_state_at_the_interval_edge() {
    let plan = straight_plan(60, 0.075, 0.8);
    let margin = 0.002;
    let cfg = MpcConfig { project_dcm: Some(margin), ..MpcConfig::trot() };
    let mut mpc = Mpc::new(cfg).unwrap();
    let eta = mpc.eta();
    let t = 0.1;
    let probe = MpcInput { t, com: com_with_dcm(eta, [0.0; 2]), zmp: [0.01, 0.0], plan: &plan, extra_accel: [0.0; 2] };
    let iv = mpc.feasible_dcm(&probe).unwrap();
    // 5 cm beyond the front edge in x, 5 cm beyond the right edge in y.
    let xu = [iv[0][1] + 0.05, iv[1][0] - 0.05];
    let sol = mpc.solve(&MpcInput { com: com_with_dcm(eta, xu), ..probe }).unwrap();
    assert!((sol.dcm_shift[0] - (iv[0][1] - margin - xu[0])).abs() < 1e-12, "{:?}", sol.dcm_shift);
    assert!((sol.dcm_shift[1] - (iv[1][0] + margin - xu[1])).abs() < 1e-12, "{:?}", sol.dcm_shift);
    let mut planned = plan.clone();
    for &(j, f) in &sol.footsteps {
        planned[j].center = f;
    }
    assert!(square_violation(&planned, t, cfg.dt, &sol.zmp_pred, 0.5 * cfg.foot_size) < 1e-6);
    // A state inside the interval is left alone.
    let inside = [0.5 * (iv[0][0] + iv[0][1]), 0.5 * (iv[1][0] + iv[1][1])];
    let sol = mpc.solve(&MpcInput { com: com_with_dcm(eta, inside), ..probe }).unwrap();
    assert_eq!(sol.dcm_shift, [0.0; 2]);
}

/// Regression: the walk's QP (beta = 1e9) after sideways velocity kicks made clarabel's tuned
/// settings (no equilibration, no refinement) stop with `InsufficientProgress` (a trial's planner
/// then halted); those QPs are solved again with equilibration and refinement, and every tick
/// keeps its ZMP in the square. The active-set path is off: it solves these ticks without
/// clarabel, and the clarabel path is what this pins.
#[test]
fn qps_the_tuned_settings_fail_numerically_are_solved_again() {
    let mut cfg = MpcConfig::walk();
    cfg.solver.active_set = false;
    let mut plan = straight_plan(80, 0.075, 0.5);
    let mut mpc = Mpc::new(cfg).expect("valid config");
    let eta = mpc.eta();
    let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
    let mut worst = f64::NEG_INFINITY;
    for k in 0..800 {
        let t = k as f64 * cfg.dt;
        if k % 100 == 50 {
            com[1][1] += 0.05; // a 0.05 m/s sideways kick every second
        }
        let sol = mpc
            .solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] })
            .unwrap_or_else(|e| panic!("tick {k}: {e}"));
        sol.advance(eta, cfg.dt, [0.0; 2], &mut plan, &mut com, &mut zmp);
        worst = worst.max(square_violation(&plan, t, cfg.dt, &sol.zmp_pred, 0.5 * cfg.foot_size));
    }
    assert!(mpc.robust_solves() > 0, "no QP needed the robust re-solve: the check would not see the bug");
    assert!(worst < 1e-4, "ZMP out of its square by {worst} m");
}

/// `plan` delayed by `ticks` samples of `dt` with `extra` zero-length steps to the start foot
/// in front (same squares at `t + ticks dt`, decision feet `extra` indices later).
fn delayed(plan: &[FictitiousFoot], ticks: usize, dt: f64, extra: usize) -> Vec<FictitiousFoot> {
    let shift = ticks as f64 * dt;
    let mut out = vec![plan[0]; extra + 1];
    out.extend(plan[1..].iter().map(|f| FictitiousFoot {
        move_start: f.move_start + shift,
        move_end: f.move_end + shift,
        ..*f
    }));
    out
}

#[test]
fn ring_order_gives_the_same_tick_at_every_offset() {
    // The QP's columns are a ring indexed by the absolute sample and the foot index; the same
    // logical QP met at other ring offsets must give the same solution.
    // clarabel's ring order: the active-set path (which may skip clarabel) is off.
    let plan = straight_plan(30, 0.075, 0.8);
    let mut cfg = MpcConfig::trot();
    cfg.solver.tol_gap = 1e-8;
    cfg.solver.tol_feas = 1e-8;
    cfg.solver.active_set = false;
    let (dt, t) = (cfg.dt, 0.37);
    let com = [[0.01, 0.05], [0.003, -0.02]];
    let mut reference = None;
    for (ticks, extra) in [(0, 0), (1, 1), (37, 2), (158, 0), (159, 1), (160, 2), (413, 0)] {
        let p = delayed(&plan, ticks, dt, extra);
        let t = t + ticks as f64 * dt;
        let mut mpc = Mpc::new(cfg).unwrap();
        // A tick before, so that the second goes through the reused solver's update path.
        mpc.solve(&MpcInput { t: t - dt, com, zmp: [0.0, 0.001], plan: &p, extra_accel: [0.0; 2] }).unwrap();
        let s = mpc.solve(&MpcInput { t, com, zmp: [0.0, 0.001], plan: &p, extra_accel: [0.0, 0.1] }).unwrap();
        let steps: Vec<(usize, [f64; 2])> = s.footsteps.iter().map(|&(j, f)| (j - extra, f)).collect();
        match &reference {
            None => reference = Some((s.zmp_pred, steps)),
            Some((pred, ref_steps)) => {
                for (pa, sa) in pred.iter().zip(&s.zmp_pred) {
                    for (x, y) in pa.iter().zip(sa) {
                        assert!((x - y).abs() < 1e-6, "offset {ticks}/{extra}: ZMP {x} vs {y}");
                    }
                }
                assert_eq!(ref_steps.len(), steps.len(), "offset {ticks}/{extra}");
                for (r, q) in ref_steps.iter().zip(&steps) {
                    assert_eq!(r.0, q.0, "offset {ticks}/{extra}");
                    assert!((r.1[0] - q.1[0]).abs() < 1e-6 && (r.1[1] - q.1[1]).abs() < 1e-6, "{r:?} vs {q:?}");
                }
            }
        }
    }
}

#[test]
fn a_periodic_gait_stops_widening_the_qp_pattern() {
    // The cost couples footsteps with ZMP offsets only where the square's centre has a kink;
    // in ring order those stay in their columns, so after a few steps no tick adds an entry.
    // clarabel's pattern: the active-set path (which would skip clarabel) is off.
    let mut plan = straight_plan(60, 0.075, 0.8);
    let mut cfg = MpcConfig::trot();
    cfg.solver.active_set = false;
    let mut mpc = Mpc::new(cfg).unwrap();
    let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
    let mut at_10s = 0;
    for k in 0..2000 {
        if k == 1000 {
            at_10s = mpc.pattern_rebuilds();
        }
        let s = mpc.solve(&MpcInput { t: k as f64 * cfg.dt, com, zmp, plan: &plan, extra_accel: [0.0; 2] }).unwrap();
        s.advance(mpc.eta(), cfg.dt, [0.0; 2], &mut plan, &mut com, &mut zmp);
    }
    assert!(at_10s > 0, "the coupling never entered the pattern");
    assert_eq!(mpc.pattern_rebuilds(), at_10s, "entries added after 10 s of a periodic gait");
    // A fixed pattern holding every coupling entry: C + (C - 1) + F' C + F'(F' + 1)/2 in P.
    let (c, nf) = (cfg.control_horizon, cfg.footsteps);
    let dense_p = c + (c - 1) + nf * c + nf * (nf + 1) / 2;
    let a_and_diag = (c + nf) + 2 * c + 2 * nf + 2 * (nf - 1) + (1 + 2 * c + 2 * nf);
    for (nnz, _) in mpc.kkt_nnz() {
        assert!(nnz + nf * c / 2 < dense_p + a_and_diag, "KKT nnz {nnz}: most of the coupling is still stored");
    }
}

/// The active-set path ([`quadgait_ismpc::SolverOptions::active_set`]) gives clarabel's
/// solution on trot and walk runs with sideways kicks (the active set changing), at the same
/// inputs each tick, and solves most ticks without clarabel.
#[test]
fn active_set_ticks_equal_clarabel_ticks() {
    for (name, cfg, t_step) in [("trot", MpcConfig::trot(), 0.8), ("walk", MpcConfig::walk(), 0.5)] {
        // clarabel tight on both (the fast one falls back to it at the start and after kicks).
        let mut cfg = cfg;
        (cfg.solver.tol_gap, cfg.solver.tol_feas, cfg.solver.refine_max_iter) = (1e-10, 1e-10, 10);
        let mut plan = straight_plan(60, 0.075, t_step);
        let mut fast = Mpc::new(cfg).unwrap();
        let mut reference = {
            let mut c = cfg;
            c.solver.active_set = false;
            Mpc::new(c).unwrap()
        };
        let eta = fast.eta();
        let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
        let ticks = 600;
        let mut worst = 0.0f64;
        for k in 0..ticks {
            if k % 100 == 50 {
                com[1][1] += if k % 200 == 50 { 0.03 } else { -0.03 };
            }
            let input = MpcInput { t: k as f64 * cfg.dt, com, zmp, plan: &plan, extra_accel: [0.0; 2] };
            let s = fast.solve(&input).unwrap_or_else(|e| panic!("{name} tick {k}: {e}"));
            let r = reference.solve(&input).unwrap_or_else(|e| panic!("{name} tick {k}: {e}"));
            for a in 0..2 {
                for (x, y) in s.zmp_pred[a].iter().zip(&r.zmp_pred[a]) {
                    worst = worst.max((x - y).abs());
                }
            }
            for ((j, f), (jr, fr)) in s.footsteps.iter().zip(&r.footsteps) {
                assert_eq!(j, jr);
                worst = worst.max((f[0] - fr[0]).abs()).max((f[1] - fr[1]).abs());
            }
            s.advance(eta, cfg.dt, [0.0; 2], &mut plan, &mut com, &mut zmp);
        }
        assert!(worst < 1e-6, "{name}: active-set and clarabel ticks differ by {worst} m");
        let n = fast.qp_counts();
        assert_eq!(n.active_set + n.clarabel, 2 * ticks, "{name}: {n:?}");
        assert!(n.active_set >= 2 * ticks * 9 / 10, "{name}: {n:?}");
        assert_eq!(reference.qp_counts().active_set, 0);
    }
}
