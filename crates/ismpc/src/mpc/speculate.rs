//! Solving the next tick's QP ahead of time.
//!
//! Between two ticks the planner knows everything the next QP depends on except the measured
//! CoM, which enters only through the DCM `x_u` in the stability row's right-hand side `r`
//! (affine in `x_u`). [`Mpc::speculate`] solves the QP for a predicted state (on another thread
//! while the robot moves) and, per axis, the sensitivity of the solution to `r` with the active
//! set of that solution held (the KKT conditions `P dx + A' dz = 0`, `A_act dx = 0`,
//! `g' du + h' de = dr`, reduced as in [`quadgait_qp::bordered`]: [`BorderedSolution::dx`]).
//! The next [`Mpc::solve`] with the same prepared data but another `r` takes `x = x̂ + (r - r̂) dx`
//! when that point is still optimal: the free rows stay inside their bounds and the active
//! rows' multipliers `ẑ + (r - r̂) dz` stay non-negative. Otherwise it solves afresh, so the
//! result is the QP's solution either way (to clarabel's tolerance).

use quadgait_qp::{BorderedQp, BorderedSet, BorderedSettings, BorderedSolution};

use super::{Mpc, MpcInput, SolverStatus, Tick};
use crate::config::QpLayout;

/// One axis solved ahead.
#[derive(Debug, Clone)]
pub(super) struct AxisSpec {
    /// The axis QP solved, its right-hand side `r̂` the predicted one ([`Mpc::axis_qp`]).
    qp: BorderedQp,
    /// Its solution `[u_1..u_C, e_0..e_{m-1}]`, `dx / dr` and the held rows' multipliers `ẑ`
    /// and `dz / dr`, the active set held.
    sol: BorderedSolution,
    /// The active set.
    pub(super) set: BorderedSet,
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
        let qps = [self.axis_qp(0), self.axis_qp(1)];
        let settings = BorderedSettings::default();
        let mut solved: [Option<(BorderedSolution, BorderedSet)>; 2] = [None, None];
        if self.active_set_applies() {
            for (a, s) in solved.iter_mut().enumerate() {
                *s = qps[a].solve(self.guess(a), &settings).ok();
                self.counts.active_set += usize::from(s.is_some());
            }
        }
        let need = [solved[0].is_none(), solved[1].is_none()];
        let (mut iterations, mut status) = (0, SolverStatus::Solved);
        if need.contains(&true) {
            let Ok((it, st, _)) = self.solve_blocks(input.t, need) else {
                return false;
            };
            (iterations, status) = (it, st);
            for (a, s) in solved.iter_mut().enumerate().filter(|(a, _)| need[*a]) {
                // clarabel's active set, polished to the exact optimum of that set.
                let Some(set) = self.clarabel_set(a) else { return false };
                let Ok(polished) = qps[a].solve(set, &settings) else { return false };
                *s = Some(polished);
            }
        }
        let ([qx, qy], [Some((sx, wx)), Some((sy, wy))]) = (qps, solved) else { return false };
        let axes = [AxisSpec { qp: qx, sol: sx, set: wx }, AxisSpec { qp: qy, sol: sy, set: wy }];
        let solve_us = start.elapsed().as_secs_f64() * 1e6;
        self.spec = Some(Spec { tick: self.tick.clone(), axes, iterations, status, solve_us });
        true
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
        let settings = BorderedSettings::default();
        let mut out: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (a, ax) in spec.axes.iter().enumerate() {
            let d = tk.stab_rhs[a] - ax.qp.r;
            let x: Vec<f64> = ax.sol.x.iter().zip(&ax.sol.dx).map(|(x, dx)| x + d * dx).collect();
            let held = ax.sol.held.iter().map(|h| (h.row, h.multiplier + d * h.d_multiplier));
            if ax.qp.next_set(&ax.set, &x, held, &settings).is_some() {
                return None;
            }
            out[a] = x;
        }
        Some(out)
    }
}
