//! `ClarabelQp`, the clarabel path both solvers share: values written into a fixed pattern,
//! the pattern widened for entries outside it, the solver kept and updated, the status typed,
//! a failure retried with other settings, infeasibility reported and never retried.

mod common;

use common::{feasible, reference, Drifting, Lcg};
use nalgebra::{DMatrix, DVector};
use quadgait_qp::{default_clarabel_settings, ClarabelQp, ClarabelSolver, QpError, QpProblem, QpStatus, SolverStatus};

/// Writes `p`'s values into `qp` (`P`'s upper triangle, `A = [A_eq; A_in]`, `q`, `b`).
fn write(qp: &mut ClarabelQp, p: &QpProblem) {
    qp.clear_values();
    let n = p.n();
    for c in 0..n {
        for r in 0..=c {
            qp.set_p(r, c, p.h()[(r, c)]);
        }
    }
    let a = stacked(p);
    for c in 0..n {
        for r in 0..a.nrows() {
            qp.set_a(r, c, a[(r, c)]);
        }
    }
    qp.q_mut().copy_from_slice(p.g().as_slice());
    let b: Vec<f64> = p.b_eq().iter().chain(p.b_in().iter()).copied().collect();
    qp.b_mut().copy_from_slice(&b);
}

fn stacked(p: &QpProblem) -> DMatrix<f64> {
    let (me, mi, n) = (p.n_eq(), p.n_in(), p.n());
    let mut a = DMatrix::zeros(me + mi, n);
    a.rows_mut(0, me).copy_from(p.a_eq());
    a.rows_mut(me, mi).copy_from(p.a_in());
    a
}

/// A `ClarabelQp` of `p`'s shape with full dense patterns, its values written.
fn dense_pattern(p: &QpProblem) -> ClarabelQp {
    let n = p.n();
    let m = p.n_eq() + p.n_in();
    let pp = (0..n).flat_map(|c| (0..=c).map(move |r| (r, c))).collect();
    let ap = (0..n).flat_map(|c| (0..m).map(move |r| (r, c))).collect();
    let mut qp = ClarabelQp::new(n, p.n_eq(), p.n_in(), pp, ap, default_clarabel_settings()).expect("in range");
    write(&mut qp, p);
    assert!(!qp.widen().expect("in range"), "the dense pattern holds every entry");
    qp
}

fn rel(a: &[f64], b: &DVector<f64>) -> f64 {
    (DVector::from_column_slice(a) - b).amax() / (1.0 + b.amax())
}

#[test]
fn a_qp_written_into_its_pattern_solves_like_the_dense_fallback() {
    let mut rng = Lcg::new(70);
    for &(n, me, mi) in &[(3, 1, 4), (10, 3, 20), (30, 10, 60)] {
        let p = feasible(&mut rng, n, me, mi);
        let mut qp = dense_pattern(&p);
        let out = qp.solve().expect("set up");
        assert_eq!(out.status, QpStatus::Solved);
        assert!(matches!(out.clarabel_status, SolverStatus::Solved | SolverStatus::AlmostSolved));
        assert!(!out.retried && out.iterations > 0);
        let fallback = ClarabelSolver::default().solve(&p);
        let x = &fallback.solution.as_ref().expect("solved").x;
        assert!(rel(&out.x, x) < 1e-12, "n={n}: {:e}", rel(&out.x, x));
        let tight = reference().solve(&p);
        assert!(rel(&out.x, &tight.solution.expect("solved").x) < 1e-6);
        // The kept solver's slacks and multipliers: s = b - A x, and stationarity.
        let (s, z) = (qp.slacks().expect("kept"), qp.multipliers().expect("kept"));
        let a = stacked(&p);
        let b: DVector<f64> = DVector::from_iterator(me + mi, p.b_eq().iter().chain(p.b_in().iter()).copied());
        let xv = DVector::from_column_slice(&out.x);
        assert!((DVector::from_column_slice(s) - (&b - &a * &xv)).amax() < 1e-6);
        let grad = p.h() * &xv + p.g() + a.tr_mul(&DVector::from_column_slice(z));
        assert!(grad.amax() < 1e-5 * (1.0 + p.g().amax()), "stationarity {:e}", grad.amax());
        assert!(qp.kkt_nnz().is_some());
    }
}

#[test]
fn the_kept_solver_is_updated_in_place_and_agrees_with_a_fresh_one() {
    let mut rng = Lcg::new(71);
    let mut d = Drifting::random(&mut rng, 20, 5, 30);
    let mut kept = dense_pattern(&d.problem());
    for step in 0..5 {
        let p = d.problem();
        write(&mut kept, &p);
        assert!(!kept.widen().expect("in range"));
        let out = kept.solve().expect("updates");
        assert_eq!(out.status, QpStatus::Solved, "step {step}");
        assert!(kept.slacks().is_some(), "the solver is kept after a success");
        let fresh = dense_pattern(&p).solve().expect("set up");
        let xf = DVector::from_column_slice(&fresh.x);
        assert!(rel(&out.x, &xf) < 1e-7, "step {step}: {:e}", rel(&out.x, &xf));
        d.drift(&mut rng, 1e-3);
    }
    assert_eq!(kept.rebuilds(), 0);
}

#[test]
fn entries_outside_the_pattern_widen_it_and_rebuild_the_solver() {
    let mut rng = Lcg::new(72);
    let p = feasible(&mut rng, 8, 2, 10);
    let (n, m) = (p.n(), p.n_eq() + p.n_in());
    // P's diagonal only: the off-diagonal entries are new.
    let pp = (0..n).map(|i| (i, i)).collect();
    let ap = (0..n).flat_map(|c| (0..m).map(move |r| (r, c))).collect();
    let mut qp = ClarabelQp::new(n, p.n_eq(), p.n_in(), pp, ap, default_clarabel_settings()).expect("in range");
    assert!(qp.solve().is_ok(), "a zero QP on the diagonal pattern");
    assert!(qp.slacks().is_some());
    write(&mut qp, &p);
    assert!(qp.widen().expect("in range"), "off-diagonal entries of P were outside");
    assert_eq!(qp.rebuilds(), 1);
    assert!(qp.slacks().is_none(), "widening drops the solver");
    write(&mut qp, &p);
    assert!(!qp.widen().expect("in range"), "the widened pattern holds them");
    let out = qp.solve().expect("set up");
    let x = reference().solve(&p).solution.expect("solved").x;
    assert!(rel(&out.x, &x) < 1e-6);
    // Entries outside the matrices.
    qp.clear_values();
    qp.set_a(m, 0, 1.0);
    assert!(matches!(qp.widen(), Err(QpError::EntryOutOfRange { matrix: "A", row, .. }) if row == m));
    assert!(matches!(
        ClarabelQp::new(2, 0, 1, vec![(0, 2)], Vec::new(), default_clarabel_settings()),
        Err(QpError::EntryOutOfRange { matrix: "P", .. })
    ));
}

/// `min ½ |x|²` over `x_0 <= -1`, `-x_0 <= -1` (and a free second variable): infeasible.
fn contradiction() -> QpProblem {
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
    QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::zeros(2))
        .and_then(|p| p.with_inequalities(a, DVector::from_vec(vec![-1.0, -1.0])))
        .expect("valid")
}

#[test]
fn infeasibility_is_reported_typed_not_retried_and_drops_the_solver() {
    let p = contradiction();
    let mut qp = dense_pattern(&p).with_retry(default_clarabel_settings());
    let out = qp.solve().expect("set up");
    assert_eq!(out.status, QpStatus::Infeasible);
    assert!(out.status.is_proven_unsolvable());
    assert!(matches!(out.clarabel_status, SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible));
    assert!(out.x.is_empty() && !out.retried);
    assert_eq!(qp.retries(), 0);
    assert!(qp.slacks().is_none() && qp.multipliers().is_none());
    // The dense fallback reads the same verdict.
    assert_eq!(ClarabelSolver::default().solve(&p).status, QpStatus::Infeasible);
}

#[test]
fn a_failure_that_proves_nothing_is_retried_with_the_retry_settings() {
    let mut rng = Lcg::new(73);
    let p = feasible(&mut rng, 20, 5, 30);
    let starved = clarabel::solver::DefaultSettings { max_iter: 1, ..default_clarabel_settings() };
    let mut plain = dense_pattern(&p);
    // The iteration limit alone: typed, no point, solver dropped.
    let (n, m) = (p.n(), p.n_eq() + p.n_in());
    let pp = (0..n).flat_map(|c| (0..=c).map(move |r| (r, c))).collect();
    let ap = (0..n).flat_map(|c| (0..m).map(move |r| (r, c))).collect();
    let mut qp = ClarabelQp::new(n, p.n_eq(), p.n_in(), pp, ap, starved).expect("in range");
    write(&mut qp, &p);
    let out = qp.solve().expect("set up");
    assert_eq!((out.status, out.clarabel_status), (QpStatus::IterationLimit, SolverStatus::MaxIterations));
    assert!(out.x.is_empty() && qp.slacks().is_none());
    // With a retry: solved by a fresh solver with the retry's settings, not kept.
    let mut qp = qp.with_retry(default_clarabel_settings());
    let out = qp.solve().expect("set up");
    assert_eq!(out.status, QpStatus::Solved);
    assert!(out.retried);
    assert_eq!(qp.retries(), 1);
    assert!(qp.slacks().is_none(), "the retry's solver is not kept");
    let x = DVector::from_column_slice(&plain.solve().expect("set up").x);
    assert!(rel(&out.x, &x) < 1e-7);
}

#[test]
fn without_reuse_every_solve_sets_clarabel_up_anew() {
    let mut rng = Lcg::new(74);
    let p = feasible(&mut rng, 6, 1, 8);
    let mut qp = dense_pattern(&p).with_reuse(false);
    let first = qp.solve().expect("set up");
    assert_eq!(first.status, QpStatus::Solved);
    assert!(qp.slacks().is_none() && qp.kkt_nnz().is_none());
    let second = qp.solve().expect("set up");
    assert_eq!(first, second, "the same data set up anew gives the same solve");
    let bad = ClarabelQp::from_csc(
        clarabel::algebra::CscMatrix::new(2, 2, vec![0, 0, 0], Vec::new(), Vec::new()),
        vec![0.0; 3],
        clarabel::algebra::CscMatrix::new(0, 3, vec![0; 4], Vec::new(), Vec::new()),
        Vec::new(),
        0,
        default_clarabel_settings(),
    );
    assert!(matches!(bad, Err(QpError::DimensionMismatch { matrix: "P", .. })));
}
