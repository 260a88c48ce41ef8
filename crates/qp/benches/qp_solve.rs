//! A WBC-sized QP (30 variables, 18 equalities, 60 inequalities, random but feasible) re-solved
//! over 1000 consecutive "control steps": every step moves `H`, `g`, the row normals and the
//! point the rows pass through by about `DRIFT` (relative), the way a whole-body controller's
//! QP moves from one 1 ms physics step to the next; the rows keep their slacks at that point,
//! so every step stays feasible.
//!
//! First a timed pass over the steps for each drift (1e-4, 1e-2, then 1e-3) prints the medians
//! of the warm-started [`Solver`] (active set from the last step's set, clarabel if it fails),
//! of a cold active set, and of clarabel alone (default settings, set up anew each solve), their
//! ratio, the iteration counts and the fallbacks; then criterion measures the same three at
//! drift 1e-3, cycling through the steps. Last, warm-started at drift 1e-3, the shapes of the
//! whole-body controller's QP on a trot's two stance feet: `warm_wbc_full` as it was built first
//! (24 variables: accelerations and forces, 12 equalities: base and stance rows, 34
//! inequalities) and `warm_wbc_reduced` as the controller hands it over since it eliminates the
//! equalities (12 variables, the same 34 inequalities).
//!
//! `cargo bench -p quadgait-qp --bench qp_solve`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::{Drifting, Lcg};
use criterion::{criterion_group, criterion_main, Criterion};
use quadgait_qp::{ActiveSetSolver, ClarabelSolver, QpProblem, Solver};

const N: usize = 30;
const M_EQ: usize = 18;
const M_IN: usize = 60;
const STEPS: usize = 1000;
const DRIFT: f64 = 1e-3;

fn steps(drift: f64) -> Vec<QpProblem> {
    steps_of(drift, N, M_EQ, M_IN)
}

fn steps_of(drift: f64, n: usize, m_eq: usize, m_in: usize) -> Vec<QpProblem> {
    let mut rng = Lcg::new(2024);
    let mut d = Drifting::random(&mut rng, n, m_eq, m_in);
    (0..STEPS)
        .map(|_| {
            let p = d.problem();
            d.drift(&mut rng, drift);
            p
        })
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One timed pass: (median warm µs, median cold µs, median clarabel µs).
fn one_pass(problems: &[QpProblem], drift: f64) -> (f64, f64, f64) {
    let mut warm = Solver::default();
    let clarabel = ClarabelSolver::default();
    let (mut tw, mut tc, mut tl) = (Vec::new(), Vec::new(), Vec::new());
    let (mut iters_warm, mut one, mut iters_cold) = (0usize, 0usize, 0usize);
    for p in problems {
        let t = Instant::now();
        let r = warm.solve(p);
        tw.push(t.elapsed().as_secs_f64() * 1e6);
        assert!(r.is_solved(), "{:?}", r.status);
        iters_warm += r.iterations.active_set;
        one += usize::from(r.iterations.active_set == 1);
        let mut cold = ActiveSetSolver::default();
        let t = Instant::now();
        let r = cold.solve(p);
        tc.push(t.elapsed().as_secs_f64() * 1e6);
        iters_cold += r.iterations.active_set;
        let t = Instant::now();
        let r = clarabel.solve(p);
        tl.push(t.elapsed().as_secs_f64() * 1e6);
        assert!(r.is_solved(), "{:?}", r.status);
    }
    let c = warm.counters();
    let (mw, mc, ml) = (median(&mut tw), median(&mut tc), median(&mut tl));
    let k = problems.len() as f64;
    eprintln!(
        "drift {drift:.0e}: {} steps of n={N}, m_eq={M_EQ}, m_in={M_IN}: warm {:.2} it/step ({} of {} in 1), \
         cold {:.1} it/step; active set solved {}, clarabel fallbacks {}",
        problems.len(),
        iters_warm as f64 / k,
        one,
        problems.len(),
        iters_cold as f64 / k,
        c.active_set_solved,
        c.clarabel_runs
    );
    eprintln!(
        "drift {drift:.0e}: median warm {mw:.1} us, cold active set {mc:.1} us, clarabel {ml:.1} us; \
         clarabel / warm = {:.1}x",
        ml / mw
    );
    (mw, mc, ml)
}

fn bench(c: &mut Criterion) {
    for drift in [1e-4, 1e-2] {
        one_pass(&steps(drift), drift);
    }
    let problems = steps(DRIFT);
    one_pass(&problems, DRIFT);

    let mut warm = Solver::default();
    let mut k = 0;
    c.bench_function("warm_active_set", |b| {
        b.iter(|| {
            let r = warm.solve(&problems[k % STEPS]);
            k += 1;
            r.iterations.active_set
        })
    });
    let mut k = 0;
    c.bench_function("cold_active_set", |b| {
        b.iter(|| {
            let mut s = ActiveSetSolver::default();
            let r = s.solve(&problems[k % STEPS]);
            k += 1;
            r.iterations.active_set
        })
    });
    let clarabel = ClarabelSolver::default();
    let mut k = 0;
    c.bench_function("clarabel", |b| {
        b.iter(|| {
            let r = clarabel.solve(&problems[k % STEPS]);
            k += 1;
            r.iterations.clarabel
        })
    });
    let full = steps_of(DRIFT, 24, 12, 34);
    let mut warm = Solver::default();
    let mut k = 0;
    c.bench_function("warm_wbc_full", |b| {
        b.iter(|| {
            let r = warm.solve(&full[k % STEPS]);
            k += 1;
            r.iterations.active_set
        })
    });
    let reduced = steps_of(DRIFT, 12, 0, 34);
    let mut warm = Solver::default();
    let mut k = 0;
    c.bench_function("warm_wbc_reduced", |b| {
        b.iter(|| {
            let r = warm.solve(&reduced[k % STEPS]);
            k += 1;
            r.iterations.active_set
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
