//! Warm starts: a re-solve of a slightly perturbed problem from the last set takes fewer
//! iterations than a cold solve and returns the cold solve's solution.

mod common;

use common::{assert_kkt, feasible, rel_diff, solved, Drifting, Lcg};
use quadgait_qp::{ActiveSet, ActiveSetSolver, QpStatus, Solver};

#[test]
fn warm_equals_cold_with_fewer_iterations() {
    let mut rng = Lcg::new(30);
    for &(n, me, mi) in &[(8, 2, 16), (20, 8, 40), (30, 18, 60), (60, 30, 100)] {
        for _ in 0..5 {
            let mut d = Drifting::random(&mut rng, n, me, mi);
            let mut warm = Solver::default();
            let first = warm.solve(&d.problem());
            assert_eq!(first.status, QpStatus::Solved);
            d.drift(&mut rng, 1e-4);
            let q = d.problem();
            let w = warm.solve(&q);
            let c = Solver::default().solve(&q);
            assert_eq!((w.status, c.status), (QpStatus::Solved, QpStatus::Solved));
            assert!(w.info.warm_started && !c.info.warm_started);
            let (sw, sc) = (solved(&w), solved(&c));
            assert!(
                w.iterations.active_set < c.iterations.active_set,
                "n={n}: warm {} vs cold {}",
                w.iterations.active_set,
                c.iterations.active_set
            );
            assert!(rel_diff(&sw.x, &sc.x) < 1e-10, "n={n}: warm and cold differ by {:e}", rel_diff(&sw.x, &sc.x));
            eprintln!(
                "n={n} me={me} mi={mi}: warm {} iterations, cold {}",
                w.iterations.active_set, c.iterations.active_set
            );
            assert_kkt(&q, sw, 1e-9);
        }
    }
}

#[test]
fn consecutive_control_steps_mostly_take_one_iteration() {
    // 200 steps of a slowly drifting WBC-sized problem.
    let mut rng = Lcg::new(31);
    let mut d = Drifting::random(&mut rng, 30, 18, 60);
    let mut p = d.problem();
    let mut solver = Solver::default();
    let mut cold_iters = 0;
    let mut one = 0;
    for step in 0..200 {
        let r = solver.solve(&p);
        assert_eq!(r.status, QpStatus::Solved, "step {step}: {:?}", r.info);
        if step == 0 {
            cold_iters = r.iterations.active_set;
        } else {
            one += usize::from(r.iterations.active_set == 1);
        }
        d.drift(&mut rng, 1e-4);
        d.update(&mut p);
    }
    assert!(cold_iters > 1);
    assert!(one >= 150, "{one}/199 steps in one iteration");
    let c = solver.counters();
    assert_eq!((c.solves, c.active_set_solved, c.warm_started), (200, 200, 199));
}

#[test]
fn explicit_warm_start_accessors() {
    let mut rng = Lcg::new(32);
    let p = feasible(&mut rng, 12, 4, 24);
    let mut a = ActiveSetSolver::default();
    assert!(a.active_set().is_none());
    let cold = a.solve(&p);
    let set = a.active_set().cloned().expect("remembered");
    assert_eq!(&set, &solved(&cold).active_set);
    // A fresh solver given the set solves in one iteration.
    let mut b = ActiveSetSolver::default();
    b.warm_start(&set);
    let r = b.solve(&p);
    assert_eq!(r.iterations.active_set, 1);
    assert!(rel_diff(r.x().unwrap(), cold.x().unwrap()) < 1e-12);
    // A wrong guess (every row) still ends at the same point.
    b.warm_start(&ActiveSet::new(24, 0..24).unwrap());
    let r = b.solve(&p);
    assert_eq!(r.status, QpStatus::Solved);
    assert!(rel_diff(r.x().unwrap(), cold.x().unwrap()) < 1e-10);
    // A set for another problem size is ignored.
    b.warm_start(&ActiveSet::new(5, [0, 1]).unwrap());
    let r = b.solve(&p);
    assert!(!r.info.warm_started);
    assert_eq!(r.iterations.active_set, cold.iterations.active_set);
    b.clear_warm_start();
    assert!(b.active_set().is_none());
    assert_eq!(ActiveSet::new(3, [5]), Err(quadgait_qp::QpError::ActiveSetOutOfRange { row: 5, rows: 3 }));
}

#[test]
fn fallback_set_warm_starts_the_next_step() {
    // The iteration limit forces clarabel on the cold step; its set makes the next step one
    // active-set iteration.
    let mut rng = Lcg::new(33);
    let mut d = Drifting::random(&mut rng, 30, 18, 60);
    let p = d.problem();
    let mut settings = quadgait_qp::SolverSettings::default();
    settings.active_set.max_iterations = 1;
    let mut solver = Solver::new(settings).unwrap();
    let r = solver.solve(&p);
    assert_eq!(r.status, QpStatus::SolvedByFallback);
    d.drift(&mut rng, 1e-5);
    let q = d.problem();
    let r2 = solver.solve(&q);
    assert_eq!(r2.status, QpStatus::Solved, "{:?}", r2.info);
    assert_eq!(r2.iterations.active_set, 1);
}
