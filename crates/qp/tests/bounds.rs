//! Box constraints `lo <= x <= hi` (as `2n` inequality rows) and general random inequality
//! QPs: the active set against clarabel and against hand-solved cases.

mod common;

use common::{assert_kkt, feasible, reference, rel_diff, solved, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{ActiveSetSolver, Method, QpProblem, QpStatus, Solver};

/// `[I; -I] x <= [hi; -lo]`.
fn box_rows(lo: &DVector<f64>, hi: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = lo.len();
    let mut a = DMatrix::zeros(2 * n, n);
    let mut b = DVector::zeros(2 * n);
    for i in 0..n {
        a[(i, i)] = 1.0;
        b[i] = hi[i];
        a[(n + i, i)] = -1.0;
        b[n + i] = -lo[i];
    }
    (a, b)
}

#[test]
fn projection_onto_a_box_with_identity_hessian() {
    // min ½|x - c|²: x = clamp(c, lo, hi), multipliers |c - x|.
    let mut rng = Lcg::new(10);
    for n in [1, 3, 10, 40] {
        let c = rng.vector(n, 3.0);
        let lo = DVector::from_element(n, -1.0);
        let hi = DVector::from_element(n, 1.0);
        let (a, b) = box_rows(&lo, &hi);
        let p = QpProblem::unconstrained(DMatrix::identity(n, n), -&c).and_then(|p| p.with_inequalities(a, b)).unwrap();
        let r = ActiveSetSolver::default().solve(&p);
        let s = solved(&r);
        for i in 0..n {
            let want = c[i].clamp(-1.0, 1.0);
            assert!((s.x[i] - want).abs() < 1e-12);
            let (up, dn) = (s.in_multipliers[i], s.in_multipliers[n + i]);
            assert!((up - (c[i] - 1.0).max(0.0)).abs() < 1e-12 && (dn - (-1.0 - c[i]).max(0.0)).abs() < 1e-12);
        }
        let outside = c.iter().filter(|v| v.abs() > 1.0).count();
        assert_eq!(s.active_set.len(), outside);
        assert_eq!(r.iterations.active_set, 1 + outside, "one iteration per bound reached");
    }
}

#[test]
fn random_boxed_qps_match_clarabel() {
    let mut rng = Lcg::new(11);
    for &n in &[2, 8, 20, 30, 60] {
        for _ in 0..4 {
            let h = common::hessian(&mut rng, n, n, 0.05);
            let g = rng.vector(n, 5.0);
            let lo = DVector::from_fn(n, |_, _| rng.range(-1.0, 0.0));
            let hi = DVector::from_fn(n, |_, _| rng.range(0.0, 1.0));
            let (a, b) = box_rows(&lo, &hi);
            let p = QpProblem::unconstrained(h, g).and_then(|p| p.with_inequalities(a, b)).unwrap();
            let r = ActiveSetSolver::default().solve(&p);
            assert_eq!(r.status, QpStatus::Solved);
            let c = reference().solve(&p);
            assert!(rel_diff(&solved(&r).x, &solved(&c).x) < 1e-6, "n={n}");
            assert!((solved(&r).objective - solved(&c).objective).abs() < 1e-7 * (1.0 + solved(&c).objective.abs()));
            assert_kkt(&p, solved(&r), 1e-10);
        }
    }
}

/// Random QPs with equality and inequality rows, several sizes up to the WBC's: the active set
/// alone (cold) and clarabel agree to 1e-6 relative in x, 1e-7 in the objective; the active
/// set's KKT residuals are below 1e-9 of the data scale.
#[test]
fn random_mixed_qps_match_clarabel() {
    let mut rng = Lcg::new(12);
    let mut solved_alone = 0;
    let mut total = 0;
    for &(n, me, mi) in &[(3, 1, 4), (6, 2, 10), (12, 4, 24), (20, 8, 40), (30, 18, 60), (40, 12, 80), (60, 30, 100)] {
        for _ in 0..6 {
            let p = feasible(&mut rng, n, me, mi);
            let r = ActiveSetSolver::default().solve(&p);
            total += 1;
            assert_eq!(r.status, QpStatus::Solved, "n={n} me={me} mi={mi}: {:?}", r.info);
            assert_eq!(r.method, Method::ActiveSet);
            solved_alone += 1;
            let c = reference().solve(&p);
            let (sa, sc) = (solved(&r), solved(&c));
            let dx = rel_diff(&sa.x, &sc.x);
            assert!(dx < 1e-6, "n={n} me={me} mi={mi}: x differs by {dx:e}");
            assert!((sa.objective - sc.objective).abs() < 1e-7 * (1.0 + sc.objective.abs()));
            assert_kkt(&p, sa, 1e-9);
            // Every row the active set holds is tight at clarabel's point too (the sets
            // themselves may differ: about a third of the rows pass through x0, so the optimum
            // is often a degenerate vertex where the multipliers are not unique).
            let slack = p.b_in() - p.a_in() * &sc.x;
            assert!(sa.active_set.rows().iter().all(|&i| slack[i] < 1e-6), "n={n} me={me} mi={mi}");
        }
    }
    assert_eq!(solved_alone, total);
}

#[test]
fn solver_entry_point_uses_the_active_set() {
    let mut rng = Lcg::new(13);
    let mut solver = Solver::default();
    for _ in 0..10 {
        let p = feasible(&mut rng, 15, 5, 30);
        let r = solver.solve(&p);
        assert_eq!(r.status, QpStatus::Solved);
        assert_eq!(r.method, Method::ActiveSet);
        assert!(r.info.clarabel_status.is_none());
    }
    let c = solver.counters();
    assert_eq!((c.solves, c.active_set_solved, c.clarabel_runs), (10, 10, 0));
}

#[test]
fn duplicated_and_parallel_rows_are_held_once() {
    // min ½|x - (3, 2)|²  s.t.  x0 <= 1 (three times, one scaled by 5), x0 + x1 <= 2 (twice).
    let a = DMatrix::from_row_slice(5, 2, &[1.0, 0.0, 1.0, 0.0, 5.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
    let b = DVector::from_vec(vec![1.0, 1.0, 5.0, 2.0, 2.0]);
    let p = QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::from_vec(vec![-3.0, -2.0]))
        .and_then(|p| p.with_inequalities(a, b))
        .unwrap();
    // Optimum (1, 1), both directions pulling (multiplier 1 each), the copies dependent.
    let mut solver = Solver::default();
    let r = solver.solve(&p);
    assert_eq!(r.status, QpStatus::Solved, "{:?}", r.info);
    let s = solved(&r);
    assert!((s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 1.0).abs() < 1e-12);
    assert_eq!(s.active_set.len(), 2, "one row of each parallel group");
    let mu = &s.in_multipliers;
    assert!(((mu[0] + mu[1] + 5.0 * mu[2]) - 1.0).abs() < 1e-12 && ((mu[3] + mu[4]) - 1.0).abs() < 1e-12);
    assert_kkt(&p, s, 1e-12);
    // Warm start from a set holding every copy: the dependent ones are left out.
    solver.warm_start(&quadgait_qp::ActiveSet::new(5, 0..5).unwrap());
    let r = solver.solve(&p);
    assert_eq!(r.status, QpStatus::Solved);
    assert!(r.info.warm_started);
    assert_eq!(r.iterations.active_set, 1);
}

#[test]
fn degenerate_vertex_with_more_active_rows_than_dimensions() {
    // The optimum (1, 1) lies on four rows: x0 <= 1, x1 <= 1, x0 + x1 <= 2, x0 - x1 <= 0.
    let a = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, -1.0]);
    let b = DVector::from_vec(vec![1.0, 1.0, 2.0, 0.0]);
    let p = QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::from_vec(vec![-3.0, -3.0]))
        .and_then(|p| p.with_inequalities(a, b))
        .unwrap();
    for warm in [vec![], vec![0, 1, 2, 3], vec![3], vec![2, 3]] {
        let mut solver = Solver::default();
        solver.warm_start(&quadgait_qp::ActiveSet::new(4, warm.clone()).unwrap());
        let r = solver.solve(&p);
        assert_eq!(r.status, QpStatus::Solved, "warm {warm:?}: {:?}", r.info);
        let s = solved(&r);
        assert!((s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 1.0).abs() < 1e-12, "warm {warm:?}: {}", s.x);
        assert_kkt(&p, s, 1e-12);
    }
}

#[test]
fn zero_rows_are_harmless_when_satisfied() {
    // 0·x <= 1 never binds.
    let a = DMatrix::zeros(1, 3);
    let b = DVector::from_vec(vec![1.0]);
    let p = QpProblem::unconstrained(DMatrix::identity(3, 3), DVector::from_vec(vec![1.0, 2.0, 3.0]))
        .and_then(|p| p.with_inequalities(a, b))
        .unwrap();
    let r = Solver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Solved);
    assert!((solved(&r).x.clone() + DVector::from_vec(vec![1.0, 2.0, 3.0])).amax() < 1e-14);
}

/// 500 random feasible QPs of random sizes (n up to 60, m_eq up to 30, m_in up to 100), a third
/// with a singular H (rank n - m_eq, positive definite on the null space of A_eq only): the
/// solver's point and clarabel's (tight tolerances) agree to 1e-4 relative in x (the singular
/// ones are ill-conditioned: clarabel's own complementarity residual reaches 1e-6 there), the
/// objective to 1e-6, and the active set alone solves at least 99 % of them.
#[test]
fn random_sizes_agree_with_clarabel() {
    let mut rng = Lcg::new(14);
    let mut by_active_set = 0;
    let total = 500;
    for k in 0..total {
        let n = 1 + (rng.unit() * 60.0) as usize;
        let me = (rng.unit() * (n as f64).min(30.0)) as usize;
        let mi = (rng.unit() * 100.0) as usize;
        let h =
            if k % 3 == 0 { common::hessian(&mut rng, n, n - me, 0.0) } else { common::hessian(&mut rng, n, n, 0.05) };
        let p = common::feasible_with_h(&mut rng, h, me, mi);
        let r = Solver::default().solve(&p);
        assert!(r.status.is_solved(), "k={k} n={n} me={me} mi={mi}: {:?}", r.info);
        by_active_set += usize::from(r.status == QpStatus::Solved);
        let c = reference().solve(&p);
        if let Some(sc) = c.solution.as_ref() {
            let sa = solved(&r);
            assert!(rel_diff(&sa.x, &sc.x) < 1e-4, "k={k}: x differs by {:e}", rel_diff(&sa.x, &sc.x));
            assert!((sa.objective - sc.objective).abs() < 1e-6 * (1.0 + sc.objective.abs()));
        }
    }
    assert!(by_active_set * 100 >= total * 99, "{by_active_set}/{total} by the active set");
}
