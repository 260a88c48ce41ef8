//! Infeasible QPs come back `Infeasible` without a point, from clarabel's verdict.

mod common;

use common::{assert_infeasible, feasible, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{ActiveSetExit, ActiveSetSolver, QpProblem, QpStatus, Solver, SolverStatus};

/// `p` with the rows `x_k <= -1` and `-x_k <= -1` (x_k >= 1) appended.
fn with_contradiction(p: &QpProblem, k: usize) -> QpProblem {
    let (n, mi) = (p.n(), p.n_in());
    let mut a = DMatrix::zeros(mi + 2, n);
    a.rows_mut(0, mi).copy_from(p.a_in());
    a[(mi, k)] = 1.0;
    a[(mi + 1, k)] = -1.0;
    let mut b = DVector::zeros(mi + 2);
    b.rows_mut(0, mi).copy_from(p.b_in());
    b[mi] = -1.0;
    b[mi + 1] = -1.0;
    p.clone().with_inequalities(a, b).unwrap()
}

#[test]
fn random_qps_with_contradicting_bounds_are_infeasible() {
    let mut rng = Lcg::new(20);
    for &(n, me, mi) in &[(1, 0, 0), (3, 1, 4), (10, 3, 20), (30, 18, 60), (60, 20, 98)] {
        for trial in 0..3 {
            let p = with_contradiction(&feasible(&mut rng, n, me, mi), trial % n);
            let mut solver = Solver::default();
            let r = solver.solve(&p);
            assert_infeasible(&r);
            assert!(
                matches!(
                    r.info.clarabel_status,
                    Some(SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible)
                ),
                "{:?}",
                r.info
            );
            assert_eq!(solver.counters().infeasible, 1);
            assert_eq!(solver.counters().clarabel_runs, 1);
            // The active set alone: a checked certificate, or a failure; never a point.
            let a = ActiveSetSolver::default().solve(&p);
            assert!(a.solution.is_none());
            assert!(matches!(a.status, QpStatus::Infeasible | QpStatus::NumericalError | QpStatus::IterationLimit));
        }
    }
}

#[test]
fn active_set_certifies_simple_contradictions() {
    // x <= -1 and x >= 1, one variable.
    let p = QpProblem::unconstrained(DMatrix::identity(1, 1), DVector::zeros(1))
        .and_then(|p| {
            p.with_inequalities(DMatrix::from_row_slice(2, 1, &[1.0, -1.0]), DVector::from_vec(vec![-1.0, -1.0]))
        })
        .unwrap();
    let r = ActiveSetSolver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Infeasible);
    assert_eq!(r.info.active_set_exit, Some(ActiveSetExit::Infeasible));
    assert!(r.solution.is_none());
    assert_infeasible(&Solver::default().solve(&p));
}

#[test]
fn inequality_against_equality() {
    // x0 + x1 = 0 and x0 + x1 >= 1.
    let p = QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::zeros(2))
        .and_then(|p| p.with_equalities(DMatrix::from_row_slice(1, 2, &[1.0, 1.0]), DVector::from_vec(vec![0.0])))
        .and_then(|p| p.with_inequalities(DMatrix::from_row_slice(1, 2, &[-1.0, -1.0]), DVector::from_vec(vec![-1.0])))
        .unwrap();
    assert_eq!(ActiveSetSolver::default().solve(&p).status, QpStatus::Infeasible);
    assert_infeasible(&Solver::default().solve(&p));
}

#[test]
fn violated_zero_row() {
    // 0·x <= -1.
    let p = QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::zeros(2))
        .and_then(|p| p.with_inequalities(DMatrix::zeros(1, 2), DVector::from_vec(vec![-1.0])))
        .unwrap();
    assert_infeasible(&Solver::default().solve(&p));
}

#[test]
fn infeasible_triangle() {
    // x0 >= 1, x1 >= 1, x0 + x1 <= 1: every pair feasible, the three not.
    let a = DMatrix::from_row_slice(3, 2, &[-1.0, 0.0, 0.0, -1.0, 1.0, 1.0]);
    let p = QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::zeros(2))
        .and_then(|p| p.with_inequalities(a, DVector::from_vec(vec![-1.0, -1.0, 1.0])))
        .unwrap();
    let r = ActiveSetSolver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Infeasible, "{:?}", r.info);
    let mut s = Solver::default();
    assert_infeasible(&s.solve(&p));
    // The remembered set is untouched by a failed solve: still none.
    assert!(s.active_set().is_none());
}

#[test]
fn infeasible_then_feasible_again() {
    let mut rng = Lcg::new(21);
    let p = feasible(&mut rng, 10, 3, 20);
    let bad = with_contradiction(&p, 2);
    let mut solver = Solver::default();
    let ok = solver.solve(&p);
    assert_eq!(ok.status, QpStatus::Solved);
    assert_infeasible(&solver.solve(&bad));
    let again = solver.solve(&p);
    assert_eq!(again.status, QpStatus::Solved);
    assert!(common::rel_diff(again.x().unwrap(), ok.x().unwrap()) < 1e-12);
    assert_eq!(again.iterations.active_set, 1, "the set of the last solved step survived");
}

/// Random rows with random bounds (`b_in` uniform in `[-shift, 1]`, `shift` up to 1.5): about
/// half the problems infeasible. The active set alone never claims infeasibility where clarabel
/// finds a solution, and the solver's verdict is clarabel's.
#[test]
fn random_bounds_verdicts_agree_with_clarabel() {
    let mut rng = Lcg::new(22);
    let (mut infeasible, mut solved) = (0, 0);
    for _ in 0..400 {
        let n = 1 + (rng.unit() * 30.0) as usize;
        let me = (rng.unit() * (n as f64).min(10.0)) as usize;
        let mi = (rng.unit() * 60.0) as usize;
        let mut p = feasible(&mut rng, n, me, mi);
        let shift = rng.range(0.0, 1.5);
        p.update_b_in(&DVector::from_fn(mi, |_, _| rng.range(-shift, 1.0))).unwrap();
        let alone = ActiveSetSolver::default().solve(&p);
        let r = Solver::default().solve(&p);
        let c = common::reference().solve(&p);
        if c.status.is_solved() {
            assert_ne!(alone.status, QpStatus::Infeasible);
            assert!(r.status.is_solved());
            assert!(common::rel_diff(r.x().unwrap(), c.x().unwrap()) < 1e-6);
            solved += 1;
        } else {
            assert_eq!(c.status, QpStatus::Infeasible);
            assert_infeasible(&r);
            assert!(alone.solution.is_none());
            infeasible += 1;
        }
    }
    assert!(infeasible > 100 && solved > 100, "{infeasible} infeasible, {solved} solved");
}
