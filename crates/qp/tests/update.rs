//! Problem data: validation, `update_*` in place, dimension changes refused with the typed error.

mod common;

use common::{feasible, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{
    ActiveSetExit, ActiveSetSettings, ActiveSetSolver, ClarabelSolver, QpError, QpProblem, QpStatus, Solver,
    SolverSettings,
};

#[test]
fn dimension_changes_are_refused() {
    let mut rng = Lcg::new(40);
    let mut p = feasible(&mut rng, 5, 2, 4);
    let before = p.clone();
    assert_eq!(
        p.update_h(&DMatrix::identity(6, 6)),
        Err(QpError::DimensionChanged { matrix: "H", rows: 5, cols: 5, new_rows: 6, new_cols: 6 })
    );
    assert_eq!(
        p.update_g(&DVector::zeros(4)),
        Err(QpError::DimensionChanged { matrix: "g", rows: 5, cols: 1, new_rows: 4, new_cols: 1 })
    );
    assert_eq!(
        p.update_a_eq(&DMatrix::zeros(3, 5)),
        Err(QpError::DimensionChanged { matrix: "A_eq", rows: 2, cols: 5, new_rows: 3, new_cols: 5 })
    );
    assert_eq!(
        p.update_b_eq(&DVector::zeros(1)),
        Err(QpError::DimensionChanged { matrix: "b_eq", rows: 2, cols: 1, new_rows: 1, new_cols: 1 })
    );
    assert_eq!(
        p.update_a_in(&DMatrix::zeros(4, 4)),
        Err(QpError::DimensionChanged { matrix: "A_in", rows: 4, cols: 5, new_rows: 4, new_cols: 4 })
    );
    assert_eq!(
        p.update_b_in(&DVector::zeros(5)),
        Err(QpError::DimensionChanged { matrix: "b_in", rows: 4, cols: 1, new_rows: 5, new_cols: 1 })
    );
    assert_eq!(p, before, "refused updates leave the problem unchanged");
    let msg = p.update_h(&DMatrix::identity(6, 6)).unwrap_err().to_string();
    assert!(msg.contains("H") && msg.contains("5x5") && msg.contains("6x6"), "{msg}");
}

#[test]
fn updates_of_the_same_size_are_taken() {
    let mut rng = Lcg::new(41);
    let mut p = feasible(&mut rng, 5, 2, 4);
    let q = feasible(&mut rng, 5, 2, 4);
    p.update_h(q.h()).unwrap();
    p.update_g(q.g()).unwrap();
    p.update_a_eq(q.a_eq()).unwrap();
    p.update_b_eq(q.b_eq()).unwrap();
    p.update_a_in(q.a_in()).unwrap();
    p.update_b_in(q.b_in()).unwrap();
    assert_eq!(p, q);
}

#[test]
fn construction_checks_sizes_and_names_the_matrix() {
    let h = DMatrix::identity(3, 3);
    let g = DVector::zeros(3);
    let err = QpProblem::new(
        h.clone(),
        g.clone(),
        DMatrix::zeros(2, 4),
        DVector::zeros(2),
        DMatrix::zeros(0, 3),
        DVector::zeros(0),
    );
    assert_eq!(
        err,
        Err(QpError::DimensionMismatch { matrix: "A_eq", expected_rows: 2, expected_cols: 3, rows: 2, cols: 4 })
    );
    let err = QpProblem::unconstrained(DMatrix::identity(2, 2), g.clone());
    assert_eq!(
        err,
        Err(QpError::DimensionMismatch { matrix: "H", expected_rows: 3, expected_cols: 3, rows: 2, cols: 2 })
    );
    let err = QpProblem::unconstrained(h.clone(), g.clone())
        .and_then(|p| p.with_inequalities(DMatrix::zeros(3, 3), DVector::zeros(2)));
    assert_eq!(
        err,
        Err(QpError::DimensionMismatch { matrix: "A_in", expected_rows: 2, expected_cols: 3, rows: 3, cols: 3 })
    );
    let mut asym = h.clone();
    asym[(0, 2)] = 1.0;
    assert!(matches!(QpProblem::unconstrained(asym, g.clone()), Err(QpError::NotSymmetric { row: 2, col: 0, .. })));
    let mut nan = g.clone();
    nan[1] = f64::NAN;
    assert!(matches!(QpProblem::unconstrained(h, nan), Err(QpError::NonFinite { matrix: "g", row: 1, col: 0, .. })));
}

#[test]
fn non_finite_updates_are_caught_at_solve() {
    let mut rng = Lcg::new(42);
    let mut p = feasible(&mut rng, 5, 2, 4);
    let mut b = p.b_in().clone();
    b[3] = f64::INFINITY;
    p.update_b_in(&b).unwrap();
    assert!(matches!(p.validate(), Err(QpError::NonFinite { matrix: "b_in", row: 3, .. })));
    let mut solver = Solver::default();
    let r = solver.solve(&p);
    assert_eq!(r.status, QpStatus::InvalidData);
    assert!(r.solution.is_none());
    assert!(matches!(r.info.error, Some(QpError::NonFinite { matrix: "b_in", .. })));
    assert_eq!(solver.counters().clarabel_runs, 0, "invalid data is not handed to clarabel");
    assert_eq!(ActiveSetSolver::default().solve(&p).info.active_set_exit, Some(ActiveSetExit::InvalidData));
    assert_eq!(ClarabelSolver::default().solve(&p).status, QpStatus::InvalidData);
    assert!(matches!(r.into_solution(), Err(QpError::NotSolved { status: QpStatus::InvalidData })));
}

#[test]
fn settings_are_validated() {
    let bad = ActiveSetSettings { max_iterations: 0, ..ActiveSetSettings::default() };
    assert!(matches!(ActiveSetSolver::new(bad), Err(QpError::InvalidSettings { name: "max_iterations", .. })));
    let bad = ActiveSetSettings { primal_tolerance: -1.0, ..ActiveSetSettings::default() };
    assert!(matches!(ActiveSetSolver::new(bad), Err(QpError::InvalidSettings { name: "primal_tolerance", .. })));
    let bad = SolverSettings { fallback_tolerance: f64::NAN, ..SolverSettings::default() };
    assert!(matches!(Solver::new(bad), Err(QpError::InvalidSettings { name: "fallback_tolerance", .. })));
}
