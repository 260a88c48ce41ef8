//! The clarabel fallback: the active set hitting its iteration limit, a Hessian outside the
//! active set's class, and what the status, method and counters say.

mod common;

use common::{assert_kkt, feasible, reference, rel_diff, solved, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{
    ActiveSetExit, ActiveSetSettings, ActiveSetSolver, Method, QpProblem, QpStatus, Solver, SolverSettings,
};

fn limited(max_iterations: usize, polish: bool) -> Solver {
    let mut s = SolverSettings::default();
    s.active_set.max_iterations = max_iterations;
    s.polish = polish;
    Solver::new(s).unwrap()
}

#[test]
fn iteration_limit_falls_back_to_clarabel() {
    let mut rng = Lcg::new(50);
    let p = feasible(&mut rng, 30, 18, 60);
    let exact = ActiveSetSolver::default().solve(&p);
    let need = exact.iterations.active_set;
    assert!(need > 3, "the cold solve needs {need} iterations");
    // The active set alone reports the limit.
    let alone = ActiveSetSolver::new(ActiveSetSettings { max_iterations: 3, ..ActiveSetSettings::default() })
        .unwrap()
        .solve(&p);
    assert_eq!(alone.status, QpStatus::IterationLimit);
    assert!(alone.solution.is_none());
    // The solver falls back, and polishes clarabel's set in one iteration.
    let mut solver = limited(3, true);
    let r = solver.solve(&p);
    assert_eq!(r.status, QpStatus::SolvedByFallback);
    assert!(r.status.is_solved() && r.status.used_fallback());
    assert_eq!(r.method, Method::ClarabelPolished);
    assert_eq!(r.info.active_set_exit, Some(ActiveSetExit::IterationLimit));
    assert_eq!(r.info.polish_exit, Some(ActiveSetExit::Optimal));
    assert!(r.info.clarabel_status.is_some() && r.iterations.clarabel > 0);
    assert_eq!(r.iterations.active_set, 3 + 1);
    assert!(rel_diff(&solved(&r).x, &solved(&exact).x) < 1e-10);
    assert_kkt(&p, solved(&r), 1e-9);
    let c = *solver.counters();
    assert_eq!((c.solves, c.active_set_solved, c.clarabel_runs, c.clarabel_solved, c.polished), (1, 0, 1, 1, 1));
    assert_eq!(c.active_set_iterations, 4);
    assert!(c.clarabel_iterations > 0);
    assert!(r.info.clarabel_time > std::time::Duration::ZERO);
}

#[test]
fn unpolished_fallback_returns_clarabels_point() {
    let mut rng = Lcg::new(51);
    let p = feasible(&mut rng, 20, 8, 40);
    let mut solver = limited(1, false);
    let r = solver.solve(&p);
    assert_eq!(r.status, QpStatus::SolvedByFallback);
    assert_eq!(r.method, Method::Clarabel);
    assert_eq!(r.iterations.active_set, 1);
    assert!(r.info.polish_exit.is_none());
    let exact = ActiveSetSolver::default().solve(&p);
    assert!(rel_diff(&solved(&r).x, &solved(&exact).x) < 1e-5);
    // The next warm start is the set of clarabel's point.
    assert_eq!(solver.active_set(), Some(&solved(&exact).active_set));
}

#[test]
fn hessian_singular_on_the_null_space_goes_to_clarabel() {
    // An LP-like QP: H = 0 on x1 (the active set's reduced Hessian is singular), bounded by rows.
    // min x0² - x1  s.t.  x1 <= 2,  -x1 <= 0.
    let h = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.0]);
    let p = QpProblem::unconstrained(h, DVector::from_vec(vec![0.0, -1.0]))
        .and_then(|p| {
            p.with_inequalities(
                DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -1.0]),
                DVector::from_vec(vec![2.0, 0.0]),
            )
        })
        .unwrap();
    let r = Solver::default().solve(&p);
    assert_eq!(r.status, QpStatus::SolvedByFallback, "{:?}", r.info);
    assert_eq!(r.info.active_set_exit, Some(ActiveSetExit::NotPositiveDefinite));
    let x = r.x().unwrap();
    assert!(x[0].abs() < 1e-6 && (x[1] - 2.0).abs() < 1e-6);
}

#[test]
fn unbounded_is_reported_unbounded() {
    // min -x0 with x0 free of rows from above.
    let h = DMatrix::zeros(2, 2);
    let p = QpProblem::unconstrained(h, DVector::from_vec(vec![-1.0, 0.0]))
        .and_then(|p| p.with_inequalities(DMatrix::from_row_slice(1, 2, &[-1.0, 0.0]), DVector::from_vec(vec![0.0])))
        .unwrap();
    let r = Solver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Unbounded, "{:?}", r.info);
    assert!(r.solution.is_none());
}

#[test]
fn fallback_agrees_with_the_reference_on_random_problems() {
    let mut rng = Lcg::new(52);
    let mut solver = limited(2, true);
    for &(n, me, mi) in &[(6, 2, 12), (20, 6, 40), (30, 18, 60), (50, 20, 100)] {
        let p = feasible(&mut rng, n, me, mi);
        solver.clear_warm_start();
        let r = solver.solve(&p);
        assert!(r.status.is_solved(), "{:?}", r.info);
        let c = reference().solve(&p);
        assert!(rel_diff(&solved(&r).x, &solved(&c).x) < 1e-6);
    }
}
