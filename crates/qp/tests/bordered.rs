//! The bordered-tridiagonal active set (`BorderedQp`, the IS-MPC's) against clarabel on
//! random seeded QPs: feasible ones must give clarabel's optimum, from clarabel's own set, from
//! a warm start and (when the steps get there) from cold; infeasible ones must never give a
//! point while clarabel says `Infeasible`. The sensitivity to `r` is checked by re-solving.

mod common;

use common::{reference, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{
    ActiveSetExit, BorderedQp, BorderedRow, BorderedSet, BorderedSettings, BorderedSolution, QpError, QpProblem,
    QpStatus, Side, Solver,
};

/// How the border rows `K` are drawn.
#[derive(Debug, Clone, Copy)]
enum Rows {
    /// `K = I`: bounds on the border variables.
    Identity,
    /// `(K v)_k = v_k - v_{k-1}`: the IS-MPC's kinematic rows.
    Chain,
    /// Dense random `p x m`.
    Dense(usize),
}

/// The ingredients of a random bordered QP and the point `x0` that satisfies every row.
struct Case {
    qp: BorderedQp,
    x0: Vec<f64>,
}

/// A random feasible bordered QP: `T` tridiagonal with dominant diagonal (or the IS-MPC's
/// `w [2 -1; -1 2 ..; -1 1]`), `B` random, `D = BᵀT⁻¹B + S` with `S` positive definite (so `P`
/// is); `x0 = (u0, v0)` satisfies every row, about a third of them with equality; the linear
/// term pushes the optimum into the rows.
fn feasible(rng: &mut Lcg, n: usize, m: usize, rows: Rows, mpc_like: bool) -> Case {
    let (t_diag, t_off): (Vec<f64>, Vec<f64>) = if mpc_like {
        let w = rng.range(0.5, 2.0);
        ((0..n).map(|i| if i + 1 < n { 2.0 * w } else { w }).collect(), vec![-w; n.saturating_sub(1)])
    } else {
        let off: Vec<f64> = (0..n.saturating_sub(1)).map(|_| rng.range(-1.0, 1.0)).collect();
        let diag = (0..n)
            .map(|i| {
                let left = if i > 0 { off[i - 1].abs() } else { 0.0 };
                let right = if i + 1 < n { off[i].abs() } else { 0.0 };
                left + right + rng.range(0.1, 2.0)
            })
            .collect();
        (diag, off)
    };
    let mut t = DMatrix::zeros(n, n);
    for i in 0..n {
        t[(i, i)] = t_diag[i];
        if i + 1 < n {
            t[(i, i + 1)] = t_off[i];
            t[(i + 1, i)] = t_off[i];
        }
    }
    let b = rng.matrix(n, m) * 0.5;
    let tib = t.clone().cholesky().expect("T positive definite").solve(&b);
    let s = rng.matrix(m, m);
    let mut d = b.tr_mul(&tib) + s.tr_mul(&s) / m.max(1) as f64 + DMatrix::identity(m, m) * 0.1;
    d = (&d + d.transpose()) * 0.5;
    let k = match rows {
        Rows::Identity => DMatrix::identity(m, m),
        Rows::Chain => DMatrix::from_fn(m, m, |r, j| {
            if j == r {
                1.0
            } else if j + 1 == r {
                -1.0
            } else {
                0.0
            }
        }),
        Rows::Dense(p) => rng.matrix(p, m),
    };
    let slack = |rng: &mut Lcg| if rng.unit() < 0.3 { 0.0 } else { rng.unit() };
    let mut u0 = Vec::with_capacity(n);
    let mut u_bounds = Vec::with_capacity(n);
    for _ in 0..n {
        let u = rng.range(-1.0, 1.0);
        u_bounds.push([u - slack(rng), u + slack(rng)]);
        u0.push(u);
    }
    let v0: Vec<f64> = (0..m).map(|_| rng.range(-1.0, 1.0)).collect();
    let kv = &k * DVector::from_column_slice(&v0);
    let k_bounds = kv.iter().map(|&v| [v - slack(rng), v + slack(rng)]).collect();
    let g: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let h: Vec<f64> = (0..m).map(|_| rng.range(-1.0, 1.0)).collect();
    let r = g.iter().zip(&u0).map(|(a, b)| a * b).sum::<f64>() + h.iter().zip(&v0).map(|(a, b)| a * b).sum::<f64>();
    let q = (0..n + m).map(|_| rng.range(-3.0, 3.0)).collect();
    let x0 = u0.into_iter().chain(v0).collect();
    Case { qp: BorderedQp { t_diag, t_off, b, d, q, g, h, r, u_bounds, k, k_bounds }, x0 }
}

/// The problem sizes and row kinds the tests sweep: the IS-MPC's own (`n = 160`, three
/// footsteps) among them.
fn sizes() -> Vec<(usize, usize, Rows, bool)> {
    vec![
        (1, 0, Rows::Identity, false),
        (1, 1, Rows::Identity, false),
        (5, 1, Rows::Chain, false),
        (12, 2, Rows::Dense(3), false),
        (30, 3, Rows::Chain, true),
        (40, 3, Rows::Dense(2), false),
        (80, 4, Rows::Identity, false),
        (160, 3, Rows::Chain, true),
    ]
}

/// Whether clarabel's point is primally degenerate: the equality row and the rows active at
/// `x` (slack below `1e-7`) outnumber the variables, so no working set of independent rows
/// holds them all and the active set (which needs independent held rows) cannot stop there.
fn degenerate(dense: &QpProblem, x: &DVector<f64>) -> bool {
    let slack = dense.b_in() - dense.a_in() * x;
    1 + slack.iter().filter(|s| s.abs() < 1e-7).count() > dense.n()
}

/// clarabel's (tight) solution of the dense form, and the set its multipliers and slacks
/// point at.
fn clarabel(qp: &BorderedQp) -> (QpProblem, DVector<f64>, f64, BorderedSet) {
    let dense = qp.to_dense().expect("consistent sizes");
    let r = reference().solve(&dense);
    assert_eq!(r.status, QpStatus::Solved, "clarabel on a feasible QP: {:?}", r.info);
    let sol = r.solution.expect("solved");
    let slack: Vec<f64> = (dense.b_in() - dense.a_in() * &sol.x).iter().copied().collect();
    let mu: Vec<f64> = sol.in_multipliers.iter().copied().collect();
    let set = BorderedSet::from_multipliers_and_slacks(qp.n(), qp.p(), &mu, &slack).expect("sizes");
    (dense, sol.x, sol.objective, set)
}

/// Asserts that `sol` is clarabel's optimum: the point within `1e-6` (relative to `1 + |x|∞`),
/// the objective within `1e-8` (relative), the rows held to `1e-8` and the KKT check passed.
fn assert_matches(qp: &BorderedQp, sol: &BorderedSolution, x_ref: &DVector<f64>, obj_ref: f64, what: &str) {
    let x = DVector::from_column_slice(&sol.x);
    let dx = (&x - x_ref).amax() / (1.0 + x_ref.amax());
    assert!(dx < 1e-6, "{what}: x differs from clarabel's by {dx:e}");
    let obj = qp.objective(&sol.x);
    assert!((obj - obj_ref).abs() <= 1e-8 * (1.0 + obj_ref.abs()), "{what}: objective {obj} vs clarabel's {obj_ref}");
    assert!(qp.violation(&sol.x) <= 1e-8, "{what}: violation {:e}", qp.violation(&sol.x));
    assert!(qp.kkt_holds(sol, 1e-8), "{what}: KKT check");
    for h in &sol.held {
        assert!(h.multiplier >= -1e-9 * (1.0 + h.multiplier.abs()), "{what}: negative multiplier {h:?}");
    }
}

#[test]
fn feasible_qps_give_clarabels_optimum_from_clarabels_set_and_warm() {
    let mut rng = Lcg::new(160);
    let s = BorderedSettings::default();
    let (mut cases, mut degenerate_cases) = (0, 0);
    for (n, m, rows, mpc_like) in sizes() {
        for trial in 0..6 {
            let what = format!("n={n} m={m} {rows:?} trial {trial}");
            let case = feasible(&mut rng, n, m, rows, mpc_like);
            let qp = &case.qp;
            qp.validate().expect("valid");
            assert!(qp.violation(&case.x0) < 1e-12, "{what}: x0 infeasible");
            let (dense, x_ref, obj_ref, set) = clarabel(qp);
            // The dense form is the same QP.
            assert!((dense.objective(&x_ref) - qp.objective(x_ref.as_slice())).abs() < 1e-9 * (1.0 + obj_ref.abs()));
            // From clarabel's set: the IS-MPC's fallback path (polish to the exact vertex).
            let (sol, held) = match qp.solve(set.clone(), &s) {
                Ok(found) => found,
                Err(e) => {
                    // Only where no independent working set can hold the optimum's rows (then
                    // the IS-MPC keeps clarabel's point).
                    assert!(degenerate(&dense, &x_ref), "{what}: from clarabel's set: {e:?}");
                    degenerate_cases += 1;
                    continue;
                }
            };
            assert_matches(qp, &sol, &x_ref, obj_ref, &what);
            // The dense active set agrees.
            let dense_sol = Solver::default().solve(&dense).into_solution().expect("dense solve");
            assert!((DVector::from_column_slice(&sol.x) - &dense_sol.x).amax() < 1e-8 * (1.0 + dense_sol.x.amax()));
            // From the optimal set: one working set, the same point.
            let (again, same) = qp.solve(held.clone(), &BorderedSettings { max_steps: 1, ..s }).expect("optimal set");
            assert_eq!(same, held, "{what}");
            assert_eq!(again.x, sol.x, "{what}");
            // Warm: a slightly moved QP (x0 kept feasible by moving r with it) from the last set,
            // within two working sets.
            let mut moved = qp.clone();
            moved.q.iter_mut().for_each(|v| *v += rng.range(-1e-4, 1e-4));
            moved.r += 1e-5;
            let (_, x_mv, obj_mv, _) = clarabel(&moved);
            let (warm, _) = moved
                .solve(held, &BorderedSettings { max_steps: 2, ..s })
                .unwrap_or_else(|e| panic!("{what}: warm: {e:?}"));
            assert_matches(&moved, &warm, &x_mv, obj_mv, &format!("{what} warm"));
            cases += 1;
        }
    }
    eprintln!("{cases} QPs solved from clarabel's set, {degenerate_cases} degenerate ones left to clarabel");
    assert_eq!(cases + degenerate_cases, 48);
    assert!(degenerate_cases <= 4, "{degenerate_cases} degenerate QPs: the generator is too degenerate to test");
}

#[test]
fn cold_starts_that_converge_give_clarabels_optimum() {
    let mut rng = Lcg::new(161);
    let s = BorderedSettings { max_steps: 200, ..BorderedSettings::default() };
    let (mut total, mut reached) = (0, 0);
    for (n, m, rows, mpc_like) in sizes() {
        for _ in 0..6 {
            let qp = feasible(&mut rng, n, m, rows, mpc_like).qp;
            let (_, x_ref, obj_ref, _) = clarabel(&qp);
            total += 1;
            match qp.solve(BorderedSet::free(qp.n(), qp.p()), &s) {
                Ok((sol, _)) => {
                    assert_matches(&qp, &sol, &x_ref, obj_ref, &format!("cold n={n} m={m} {rows:?}"));
                    reached += 1;
                }
                // No convergence guarantee from cold; never a wrong point.
                Err(e) => assert!(
                    matches!(
                        e,
                        ActiveSetExit::IterationLimit
                            | ActiveSetExit::KktCheckFailed
                            | ActiveSetExit::NotPositiveDefinite
                    ),
                    "{e:?}"
                ),
            }
        }
    }
    eprintln!("cold starts reaching the optimum: {reached}/{total}");
    assert!(reached * 4 >= total * 3, "only {reached}/{total} cold starts converged");
}

/// `case` with the equality row's right-hand side moved out of the interval the rows allow
/// (`K = I` or the chain: `v` in a box, or its differences in one).
fn unreachable_r(case: &mut Case, rows: Rows) {
    let qp = &mut case.qp;
    let (mut lo, mut hi) = (0.0, 0.0);
    for (g, [l, u]) in qp.g.iter().zip(&qp.u_bounds) {
        lo += (g * l).min(g * u);
        hi += (g * l).max(g * u);
    }
    // hᵀv over the border rows' box: with the chain, v_k = Σ_{l<=k} d_l, so hᵀv = Σ_l H_l d_l.
    let coef: Vec<f64> = match rows {
        Rows::Chain => (0..qp.m()).map(|l| qp.h[l..].iter().sum()).collect(),
        _ => qp.h.clone(),
    };
    for (c, [l, u]) in coef.iter().zip(&qp.k_bounds) {
        lo += (c * l).min(c * u);
        hi += (c * l).max(c * u);
    }
    qp.r = if case.x0[0] > 0.0 { hi + 0.1 } else { lo - 0.1 };
}

#[test]
fn infeasible_qps_never_give_a_point_and_clarabel_says_infeasible() {
    let mut rng = Lcg::new(162);
    let s = BorderedSettings { max_steps: 50, ..BorderedSettings::default() };
    let mut cases = 0;
    for (n, m, rows, mpc_like) in sizes() {
        if matches!(rows, Rows::Dense(_)) {
            continue;
        }
        for kind in 0..3 {
            let mut case = feasible(&mut rng, n, m, rows, mpc_like);
            match kind {
                // The stability-like row out of reach (the IS-MPC's uncapturable state).
                0 => unreachable_r(&mut case, rows),
                // An empty box.
                1 => case.qp.u_bounds[n / 2] = [0.5, -0.5],
                // An empty border row (or, without border rows, an empty box).
                _ => match case.qp.k_bounds.first_mut() {
                    Some(b) => *b = [b[1] + 0.2, b[1] + 0.1],
                    None => case.qp.u_bounds[0] = [1.0, 0.9],
                },
            }
            let what = format!("n={n} m={m} {rows:?} kind {kind}");
            let qp = &case.qp;
            let dense = qp.to_dense().expect("sizes");
            let r = reference().solve(&dense);
            assert_eq!(r.status, QpStatus::Infeasible, "{what}: clarabel {:?}", r.info);
            assert!(r.solution.is_none());
            // The whole discipline: the dense solver's fallback says Infeasible too.
            assert_eq!(Solver::default().solve(&dense).status, QpStatus::Infeasible, "{what}");
            // The bordered active set: from cold, from x0's own set, from random sets.
            let mut guesses = vec![BorderedSet::free(qp.n(), qp.p())];
            for _ in 0..4 {
                let pick = |rng: &mut Lcg| match rng.unit() {
                    v if v < 0.6 => None,
                    v if v < 0.8 => Some(Side::Lower),
                    _ => Some(Side::Upper),
                };
                guesses.push(BorderedSet {
                    boxes: (0..qp.n()).map(|_| pick(&mut rng)).collect(),
                    border: (0..qp.p()).map(|_| pick(&mut rng)).collect(),
                });
            }
            for g in guesses {
                if let Ok((sol, _)) = qp.solve(g, &s) {
                    panic!("{what}: an infeasible QP gave a point, violation {:e}", qp.violation(&sol.x));
                }
            }
            cases += 1;
        }
    }
    assert_eq!(cases, 18);
}

#[test]
fn the_solution_moves_along_its_sensitivity_while_the_set_holds() {
    let mut rng = Lcg::new(163);
    let s = BorderedSettings::default();
    for (n, m, rows, mpc_like) in sizes().into_iter().filter(|&(n, m, _, _)| n + m > 2) {
        let qp = feasible(&mut rng, n, m, rows, mpc_like).qp;
        let (_, _, _, set) = clarabel(&qp);
        let (sol, held) = qp.solve(set, &s).expect("from clarabel's set");
        let delta = 1e-3;
        let mut moved = qp.clone();
        moved.r += delta;
        let at = moved.solve_set(&held).expect("same set");
        let scale = 1.0 + sol.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for j in 0..sol.x.len() {
            let predicted = sol.x[j] + delta * sol.dx[j];
            assert!((at.x[j] - predicted).abs() < 1e-9 * scale, "n={n}: x[{j}] {} vs {predicted}", at.x[j]);
        }
        assert!((at.lambda - (sol.lambda + delta * sol.d_lambda)).abs() < 1e-7 * (1.0 + sol.lambda.abs()));
        assert_eq!(at.held.len(), sol.held.len());
        for (a, b) in at.held.iter().zip(&sol.held) {
            assert_eq!(a.row, b.row);
            let predicted = b.multiplier + delta * b.d_multiplier;
            assert!((a.multiplier - predicted).abs() < 1e-7 * (1.0 + b.multiplier.abs()), "n={n}: {a:?} vs {b:?}");
        }
        // The moved point is judged by `next_set` as the IS-MPC's speculation does.
        let x: Vec<f64> = sol.x.iter().zip(&sol.dx).map(|(x, dx)| x + delta * dx).collect();
        let held_moved = sol.held.iter().map(|h| (h.row, h.multiplier + delta * h.d_multiplier));
        if moved.next_set(&held, &x, held_moved, &s).is_none() {
            assert!(moved.violation(&x) < 1e-8);
        }
    }
}

#[test]
fn next_set_adds_violated_rows_and_releases_negative_ones() {
    // min ½ Σ u_i² - 2 u_0 + 2 u_1 with |u_i| <= 1, u_0 + u_1 + u_2 + u_3 = 0 (no border).
    let qp = BorderedQp {
        t_diag: vec![1.0; 4],
        t_off: vec![0.0; 3],
        b: DMatrix::zeros(4, 0),
        d: DMatrix::zeros(0, 0),
        q: vec![-2.0, 2.0, 0.0, 0.0],
        g: vec![1.0; 4],
        h: Vec::new(),
        r: 0.0,
        u_bounds: vec![[-1.0, 1.0]; 4],
        k: DMatrix::zeros(0, 0),
        k_bounds: Vec::new(),
    };
    let s = BorderedSettings::default();
    let free = BorderedSet::free(4, 0);
    let sol = qp.solve_set(&free).expect("regular");
    // Unconstrained in the boxes: u = (2, -2, 0, 0), both boxes crossed.
    assert!((sol.x[0] - 2.0).abs() < 1e-12 && (sol.x[1] + 2.0).abs() < 1e-12);
    let next = qp.next_set(&free, &sol.x, std::iter::empty(), &s).expect("violated");
    assert_eq!(next.boxes, vec![Some(Side::Upper), Some(Side::Lower), None, None]);
    let (opt, set) = qp.solve(free, &s).expect("solves");
    assert_eq!(set, next);
    assert_eq!(opt.x, vec![1.0, -1.0, 0.0, 0.0]);
    assert!(opt.held.iter().all(|h| h.multiplier > 0.0));
    // Holding u_2 at its upper bound is wrong (u_3 = -1 and λ = 1 follow, so μ_2 = -2): its
    // multiplier is negative and the row is released.
    let wrong =
        BorderedSet { boxes: vec![Some(Side::Upper), Some(Side::Lower), Some(Side::Upper), None], border: vec![] };
    let w = qp.solve_set(&wrong).expect("regular");
    assert!((w.lambda - 1.0).abs() < 1e-12 && (w.x[3] + 1.0).abs() < 1e-12, "{w:?}");
    let mu2 = w.held.iter().find(|h| h.row == BorderedRow::Box { i: 2, side: Side::Upper }).expect("held");
    assert!((mu2.multiplier + 2.0).abs() < 1e-12, "{mu2:?}");
    let released = qp.next_set(&wrong, &w.x, w.held.iter().map(|h| (h.row, h.multiplier)), &s).expect("negative");
    assert_eq!(released.boxes, vec![Some(Side::Upper), Some(Side::Lower), None, None]);
    // Every variable held and the equality row: dependent rows, no working-set solution.
    let all = BorderedSet { boxes: vec![Some(Side::Upper); 4], border: vec![] };
    assert!(qp.solve_set(&all).is_none());
}

#[test]
fn sets_from_clarabel_pair_the_rows_and_sizes_are_checked() {
    // Rows: box 0 (upper, lower), box 1 (upper, lower), border 0 (upper, lower).
    let mu = [1.0, 0.0, 0.5, 0.4, 0.0, 0.0];
    let slack = [0.0, 2.0, 0.1, 0.3, 1.0, 1.0];
    let set = BorderedSet::from_multipliers_and_slacks(2, 1, &mu, &slack).expect("sizes");
    // Box 1: both multipliers above their slacks, the smaller slack (upper) holds.
    assert_eq!(set.boxes, vec![Some(Side::Upper), Some(Side::Upper)]);
    assert_eq!(set.border, vec![None]);
    assert!(matches!(
        BorderedSet::from_multipliers_and_slacks(2, 1, &mu[..4], &slack[..4]),
        Err(QpError::DimensionMismatch { .. })
    ));
    let mut qp = feasible(&mut Lcg::new(1), 4, 2, Rows::Identity, false).qp;
    qp.g.pop();
    assert!(matches!(qp.check_sizes(), Err(QpError::DimensionMismatch { matrix: "g", .. })));
    assert_eq!(qp.solve(BorderedSet::free(4, 2), &BorderedSettings::default()).err(), Some(ActiveSetExit::InvalidData));
    qp.g.push(f64::NAN);
    assert!(matches!(qp.validate(), Err(QpError::NonFinite { matrix: "g", row: 3, .. })));
    assert!(BorderedSettings { max_steps: 0, ..BorderedSettings::default() }.validate().is_err());
    assert!(BorderedSettings { dual_tolerance: 1.0, ..BorderedSettings::default() }.validate().is_err());
}

/// Regression: once a gait period the IS-MPC's guess holds a run of 20-30 ZMP rows at one bound
/// that must all leave. Each step releases only the run's ends (their neighbours' multipliers
/// turn negative one at a time), so the run takes about half its length in steps: more than the
/// 16 the settings once allowed, after which every such tick went to clarabel.
#[test]
fn a_long_run_of_held_rows_that_must_all_leave_is_solved_within_the_default_steps() {
    let (n, w) = (160, 2.0 / 0.01f64.powi(2));
    let qp = BorderedQp {
        t_diag: (0..n).map(|i| if i + 1 < n { 2.0 * w } else { w }).collect(),
        t_off: vec![-w; n - 1],
        b: DMatrix::zeros(n, 2),
        d: DMatrix::identity(2, 2),
        q: vec![0.0; n + 2],
        g: vec![0.0; n],
        h: vec![1.0, 0.0],
        r: 0.0,
        u_bounds: vec![[-0.1, 0.1]; n],
        k: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 1.0]),
        k_bounds: vec![[-0.3, 0.3]; 2],
    };
    let mut guess = BorderedSet::free(n, 2);
    for held in &mut guess.boxes[60..100] {
        *held = Some(Side::Lower);
    }
    let (_, x_ref, obj_ref, _) = clarabel(&qp);
    let old = BorderedSettings { max_steps: 16, ..BorderedSettings::default() };
    assert_eq!(qp.solve(guess.clone(), &old).err(), Some(ActiveSetExit::IterationLimit), "the run needs more than 16");
    let (sol, set) = qp.solve(guess, &BorderedSettings::default()).expect("solved within the default steps");
    assert_matches(&qp, &sol, &x_ref, obj_ref, "a run of 40 held rows");
    assert!(set.boxes.iter().all(Option::is_none), "every row of the run left");
}
