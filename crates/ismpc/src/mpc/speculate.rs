//! Solving the next tick's QP ahead of time.
//!
//! Between two ticks the planner knows everything the next QP depends on except the measured
//! CoM, which enters only through the DCM `x_u` in the stability row's right-hand side `r`
//! (affine in `x_u`). [`Mpc::speculate`] solves the QP for a predicted state (on another thread
//! while the robot moves) and, per axis, the sensitivity of the solution to `r` with the active
//! set of that solution held (the KKT conditions `P dx + A' dz = 0`, `A_act dx = 0`,
//! `g' du + h' de = dr`, reduced as in [`super::active`]). The next
//! [`Mpc::solve`] with the same prepared data but another `r` takes `x = x̂ + (r - r̂) dx`
//! when that point is still optimal: the free rows stay inside their bounds and the active
//! rows' multipliers `ẑ + (r - r̂) dz` stay non-negative. Otherwise it solves afresh, so the
//! result is the QP's solution either way (to clarabel's tolerance).

use super::active::{ActiveSet, Row};
use super::{Mpc, MpcInput, SolverStatus, Tick};
use crate::config::QpLayout;

/// One axis solved ahead.
#[derive(Debug, Clone)]
pub(super) struct AxisSpec {
    /// Solution `[u_1..u_C, e_0..e_{F'-1}]` at the predicted right-hand side.
    x: Vec<f64>,
    /// `dx / dr` with the active set held.
    dx: Vec<f64>,
    /// Predicted stability right-hand side `r̂`.
    r: f64,
    /// Held inequality rows: `(row, multiplier ẑ, dz/dr)`.
    held: Vec<(Row, f64, f64)>,
    /// The active set.
    pub(super) set: ActiveSet,
}

/// A tick solved ahead (see the module docs).
#[derive(Debug, Clone)]
pub(super) struct Spec {
    /// The prepared data it was solved for (`stab_rhs`, `xu` aside).
    pub(super) tick: Tick,
    pub(super) axes: [AxisSpec; 2],
    pub(super) iterations: u32,
    pub(super) status: SolverStatus,
    /// Wall time of the speculation, µs.
    pub(super) solve_us: f64,
}

impl Mpc {
    /// Solves the QP of `input` now, to be used by the next [`Mpc::solve`] if that call's input
    /// differs from this one only in the CoM state (e.g. the prediction of the next tick's
    /// state; call it while the robot moves to that tick). Returns whether a solution was
    /// kept: not when the input is invalid, the QP fails, the DCM needs projection, the
    /// layout is [`QpLayout::Block`] or the sensitivity system is singular. A later
    /// [`Mpc::solve`] gives the QP's solution whether or not the speculation applies.
    pub fn speculate(&mut self, input: &MpcInput<'_>) -> bool {
        let start = std::time::Instant::now();
        self.spec = None;
        if self.cfg.layout == QpLayout::Block || !self.cfg.stability_constraint || Self::check_input(input).is_err() {
            return false;
        }
        self.prepare(input);
        if let Some(margin) = self.cfg.project_dcm {
            if self.project(margin) != [0.0; 2] {
                return false;
            }
        }
        let mut axes: [Option<AxisSpec>; 2] = [None, None];
        let mut need = [true; 2];
        if self.active_set_applies() {
            for (a, ax) in axes.iter_mut().enumerate() {
                *ax = self.solve_active(a, self.guess(a)).map(|(sol, set)| self.axis_spec(a, sol, set));
                need[a] = ax.is_none();
                self.counts.active_set += usize::from(ax.is_some());
            }
        }
        let (mut iterations, mut status) = (0, SolverStatus::Solved);
        if need.contains(&true) {
            let Ok((it, st, _)) = self.solve_blocks(input.t, need) else {
                return false;
            };
            (iterations, status) = (it, st);
            for (a, ax) in axes.iter_mut().enumerate().filter(|(a, _)| need[*a]) {
                // clarabel's active set, polished to the exact optimum of that set.
                let Some(set) = self.clarabel_set(a) else { return false };
                let Some((sol, set)) = self.solve_active(a, set) else { return false };
                *ax = Some(self.axis_spec(a, sol, set));
            }
        }
        let [Some(x), Some(y)] = axes else { return false };
        let solve_us = start.elapsed().as_secs_f64() * 1e6;
        self.spec = Some(Spec { tick: self.tick.clone(), axes: [x, y], iterations, status, solve_us });
        true
    }

    fn axis_spec(&self, a: usize, sol: super::active::EqSolution, set: ActiveSet) -> AxisSpec {
        AxisSpec { x: sol.x, dx: sol.dx, r: self.tick.stab_rhs[a], held: sol.held, set }
    }

    /// The variables of the prepared tick moved from `spec` to its right-hand sides, or None
    /// when the spec was solved for other data or the move changes the active set.
    pub(super) fn apply_spec(&self, spec: &Spec, dcm_shift: [f64; 2]) -> Option<[Vec<f64>; 2]> {
        let (tk, sp) = (&self.tick, &spec.tick);
        let m = tk.dec.len();
        let same = dcm_shift == [0.0; 2]
            && tk.n == sp.n
            && tk.dec == sp.dec
            && tk.pc == sp.pc
            && tk.kin == sp.kin
            && tk.z0 == sp.z0
            && tk.stab_gain == sp.stab_gain
            && tk.w[..m] == sp.w[..m];
        if !same {
            return None;
        }
        let mut out: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (a, ax) in spec.axes.iter().enumerate() {
            let d = tk.stab_rhs[a] - ax.r;
            let x: Vec<f64> = ax.x.iter().zip(&ax.dx).map(|(x, dx)| x + d * dx).collect();
            let held = ax.held.iter().map(|&(row, z, dz)| (row, z + d * dz));
            if self.repair(a, &ax.set, &x, held).is_some() {
                return None;
            }
            out[a] = x;
        }
        Some(out)
    }
}
