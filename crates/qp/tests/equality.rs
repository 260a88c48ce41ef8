//! Equality-constrained QPs: against the dense KKT solve, against clarabel, redundant rows,
//! a semidefinite `H` that is positive definite on the null space of `A_eq`.

mod common;

use common::{assert_kkt, feasible, feasible_with_h, hessian, reference, rel_diff, solved, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{ActiveSetSolver, Method, QpProblem, QpStatus, Solver};

/// `[H A'; A 0] [x; λ] = [-g; b]` by LU, the textbook solution.
fn kkt_lu(p: &QpProblem) -> (DVector<f64>, DVector<f64>) {
    let (n, m) = (p.n(), p.n_eq());
    let mut k = DMatrix::zeros(n + m, n + m);
    k.view_mut((0, 0), (n, n)).copy_from(p.h());
    k.view_mut((0, n), (n, m)).copy_from(&p.a_eq().transpose());
    k.view_mut((n, 0), (m, n)).copy_from(p.a_eq());
    let mut rhs = DVector::zeros(n + m);
    rhs.rows_mut(0, n).copy_from(&(-p.g()));
    rhs.rows_mut(n, m).copy_from(p.b_eq());
    let sol = k.lu().solve(&rhs).expect("nonsingular KKT matrix");
    (sol.rows(0, n).into_owned(), sol.rows(n, m).into_owned())
}

#[test]
fn random_equality_qps_match_the_kkt_solve() {
    let mut rng = Lcg::new(1);
    for &(n, me) in &[(1, 0), (2, 1), (5, 2), (12, 6), (30, 18), (60, 30)] {
        for _ in 0..5 {
            let p = feasible(&mut rng, n, me, 0);
            let r = ActiveSetSolver::default().solve(&p);
            assert_eq!(r.status, QpStatus::Solved);
            assert_eq!(r.iterations.active_set, 1, "no inequality rows: one KKT solve");
            let s = solved(&r);
            let (x, lam) = kkt_lu(&p);
            assert!(rel_diff(&s.x, &x) < 1e-9, "n={n} me={me}: x off by {:e}", rel_diff(&s.x, &x));
            assert!(rel_diff(&s.eq_multipliers, &lam) < 1e-8);
            assert_kkt(&p, s, 1e-10);
        }
    }
}

#[test]
fn random_equality_qps_match_clarabel() {
    let mut rng = Lcg::new(2);
    for &(n, me) in &[(4, 2), (20, 10), (40, 25)] {
        for _ in 0..3 {
            let p = feasible(&mut rng, n, me, 0);
            let a = ActiveSetSolver::default().solve(&p);
            let c = reference().solve(&p);
            assert_eq!(c.method, Method::Clarabel);
            assert!(rel_diff(&solved(&a).x, &solved(&c).x) < 1e-6);
        }
    }
}

#[test]
fn redundant_equality_rows_are_detected() {
    let mut rng = Lcg::new(3);
    let p0 = feasible(&mut rng, 8, 3, 0);
    // Append the sum of the first two rows, and a copy of the third scaled by 10.
    let a = p0.a_eq();
    let mut a2 = DMatrix::zeros(5, 8);
    a2.rows_mut(0, 3).copy_from(a);
    a2.row_mut(3).copy_from(&(a.row(0) + a.row(1)));
    a2.row_mut(4).copy_from(&(a.row(2) * 10.0));
    let b = p0.b_eq();
    let b2 = DVector::from_vec(vec![b[0], b[1], b[2], b[0] + b[1], 10.0 * b[2]]);
    let p = p0.clone().with_equalities(a2, b2).expect("valid");
    let r = ActiveSetSolver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Solved);
    let s = solved(&r);
    assert!(rel_diff(&s.x, &solved(&ActiveSetSolver::default().solve(&p0)).x) < 1e-10);
    assert_kkt(&p, s, 1e-10);
}

#[test]
fn inconsistent_redundant_rows_are_infeasible() {
    // x0 + x1 = 1 and 2 x0 + 2 x1 = 3.
    let p = QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::zeros(2))
        .and_then(|p| {
            p.with_equalities(DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 2.0, 2.0]), DVector::from_vec(vec![1.0, 3.0]))
        })
        .expect("valid");
    let r = Solver::default().solve(&p);
    common::assert_infeasible(&r);
    assert_eq!(r.info.active_set_exit, Some(quadgait_qp::ActiveSetExit::InconsistentEqualities));
}

#[test]
fn semidefinite_h_positive_definite_on_the_null_space() {
    let mut rng = Lcg::new(4);
    for &(n, me) in &[(6, 3), (20, 8), (30, 18)] {
        // Rank n - me: singular, but generically definite on the null space of A_eq.
        let h = hessian(&mut rng, n, n - me, 0.0);
        let p = feasible_with_h(&mut rng, h, me, 2 * n);
        let mut solver = Solver::default();
        let r = solver.solve(&p);
        assert_eq!(r.status, QpStatus::Solved, "{:?}", r.info);
        let c = reference().solve(&p);
        assert!(rel_diff(&solved(&r).x, &solved(&c).x) < 1e-6);
        assert_kkt(&p, solved(&r), 1e-9);
    }
}

#[test]
fn fully_determined_by_equalities() {
    let mut rng = Lcg::new(5);
    let p = feasible(&mut rng, 6, 6, 4);
    let r = Solver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Solved);
    let x = solved(&r).x.clone();
    assert!((p.a_eq() * &x - p.b_eq()).amax() < 1e-12);
}

#[test]
fn zero_equality_rows() {
    // 0·x = 0 is redundant; 0·x = 1 is infeasible.
    let base = QpProblem::unconstrained(DMatrix::identity(3, 3), DVector::from_vec(vec![1.0, -1.0, 0.5])).unwrap();
    let p = base.clone().with_equalities(DMatrix::zeros(1, 3), DVector::zeros(1)).unwrap();
    let r = ActiveSetSolver::default().solve(&p);
    assert_eq!(r.status, QpStatus::Solved);
    assert!((solved(&r).x.clone() + p.g()).amax() < 1e-15);
    assert_eq!(solved(&r).eq_multipliers[0], 0.0);
    let p = base.with_equalities(DMatrix::zeros(1, 3), DVector::from_vec(vec![1.0])).unwrap();
    common::assert_infeasible(&Solver::default().solve(&p));
}
