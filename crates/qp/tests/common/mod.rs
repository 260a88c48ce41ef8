//! Shared by the integration tests: a deterministic PRNG and random QP generators.

#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use quadgait_qp::{ClarabelSolver, QpProblem, QpResult, QpSolution, QpStatus};

/// 64-bit linear congruential generator (Knuth's MMIX constants); the high bits are used.
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Lcg {
        let mut l = Lcg(seed ^ 0x9E37_79B9_7F4A_7C15);
        l.next_u64();
        l
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.range(-1.0, 1.0))
    }

    pub fn vector(&mut self, n: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.range(-scale, scale))
    }
}

/// `MᵀM / n + reg I`: symmetric positive definite (semidefinite of rank `rank` when `reg = 0`).
pub fn hessian(rng: &mut Lcg, n: usize, rank: usize, reg: f64) -> DMatrix<f64> {
    let m = rng.matrix(rank, n);
    let mut h = m.tr_mul(&m) / n as f64 + DMatrix::identity(n, n) * reg;
    h = (&h + h.transpose()) * 0.5;
    h
}

/// A random feasible QP: `x0` in [-1, 1]ⁿ satisfies every row, about a third of the
/// inequality rows hold with equality at `x0`, the others with a slack up to 1; the linear
/// term pushes the optimum into the rows.
pub fn feasible(rng: &mut Lcg, n: usize, me: usize, mi: usize) -> QpProblem {
    let h = hessian(rng, n, n, 0.05);
    feasible_with_h(rng, h, me, mi)
}

pub fn feasible_with_h(rng: &mut Lcg, h: DMatrix<f64>, me: usize, mi: usize) -> QpProblem {
    Drifting::new(rng, h, me, mi).problem()
}

/// The ingredients of a random feasible QP, moved a little at a time the way consecutive
/// control steps move: the point `x0` that satisfies every row drifts, the rows' slacks at
/// `x0` stay (so each step stays feasible), `H`, `g` and the row normals drift.
pub struct Drifting {
    pub x0: DVector<f64>,
    pub slack: DVector<f64>,
    pub h: DMatrix<f64>,
    pub g: DVector<f64>,
    pub a_eq: DMatrix<f64>,
    pub a_in: DMatrix<f64>,
}

impl Drifting {
    pub fn new(rng: &mut Lcg, h: DMatrix<f64>, me: usize, mi: usize) -> Drifting {
        let n = h.nrows();
        let x0 = rng.vector(n, 1.0);
        let a_eq = rng.matrix(me, n);
        let a_in = rng.matrix(mi, n);
        let slack = DVector::from_fn(mi, |_, _| if rng.unit() < 0.3 { 0.0 } else { rng.unit() });
        let g = rng.vector(n, 3.0);
        Drifting { x0, slack, h, g, a_eq, a_in }
    }

    pub fn random(rng: &mut Lcg, n: usize, me: usize, mi: usize) -> Drifting {
        let h = hessian(rng, n, n, 0.05);
        Drifting::new(rng, h, me, mi)
    }

    pub fn problem(&self) -> QpProblem {
        let b_eq = &self.a_eq * &self.x0;
        let b_in = &self.a_in * &self.x0 + &self.slack;
        QpProblem::new(self.h.clone(), self.g.clone(), self.a_eq.clone(), b_eq, self.a_in.clone(), b_in)
            .expect("valid random problem")
    }

    /// Moves every ingredient by about `eps` (relative).
    pub fn drift(&mut self, rng: &mut Lcg, eps: f64) {
        let n = self.x0.len();
        let dh = rng.matrix(n, n);
        let dh = dh.tr_mul(&dh) * (eps * self.h.amax() / n as f64);
        self.h += dh;
        self.g += rng.vector(n, eps * (1.0 + self.g.amax()));
        self.x0 += rng.vector(n, eps);
        self.a_eq += rng.matrix(self.a_eq.nrows(), n) * eps;
        self.a_in += rng.matrix(self.a_in.nrows(), n) * eps;
    }

    /// The problem with the data moved in place through the `update_*` methods.
    pub fn update(&self, p: &mut QpProblem) {
        let q = self.problem();
        p.update_h(q.h()).unwrap();
        p.update_g(q.g()).unwrap();
        p.update_a_eq(q.a_eq()).unwrap();
        p.update_b_eq(q.b_eq()).unwrap();
        p.update_a_in(q.a_in()).unwrap();
        p.update_b_in(q.b_in()).unwrap();
    }
}

/// clarabel with tight tolerances, the reference solution.
pub fn reference() -> ClarabelSolver {
    let mut c = ClarabelSolver::default();
    c.settings.tol_gap_abs = 1e-10;
    c.settings.tol_gap_rel = 1e-10;
    c.settings.tol_feas = 1e-10;
    c.settings.tol_ktratio = 1e-8;
    c
}

pub fn solved(r: &QpResult) -> &QpSolution {
    assert!(r.status.is_solved(), "expected a solution, got {:?} ({:?})", r.status, r.info);
    r.solution.as_ref().expect("solved result carries a solution")
}

/// Largest relative difference `|a - b|∞ / (1 + |b|∞)`.
pub fn rel_diff(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

/// KKT residuals relative to the data scale, asserted below `tol`.
pub fn assert_kkt(p: &QpProblem, s: &QpSolution, tol: f64) {
    let r = p.kkt_residuals(&s.x, &s.eq_multipliers, &s.in_multipliers);
    let scale = 1.0 + p.g().amax() + p.b_in().amax() + p.b_eq().amax() + s.in_multipliers.amax();
    for (name, v) in [
        ("equality", r.equality),
        ("inequality", r.inequality),
        ("dual_sign", r.dual_sign),
        ("stationarity", r.stationarity),
        ("complementarity", r.complementarity),
    ] {
        assert!(v <= tol * scale, "KKT residual {name} = {v:e} above {tol:e} * {scale}");
    }
}

/// Asserts that `status` is `Infeasible` and no point is attached.
pub fn assert_infeasible(r: &QpResult) {
    assert_eq!(r.status, QpStatus::Infeasible, "info: {:?}", r.info);
    assert!(r.solution.is_none());
    assert!(r.x().is_none());
}
