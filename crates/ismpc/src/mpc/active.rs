//! One axis's QP as a bordered-tridiagonal QP of `quadgait-qp`, solved exactly from the last
//! tick's active set by its active-set steps ([`BorderedQp::solve`]).
//!
//! The axis QP (see [`super`]) has that structure: the banded variables are the ZMP offsets
//! `u_1..u_C`, whose cost `||Zd||^2` is tridiagonal (`T = P_uu`: `2 wz` on the diagonal, `wz`
//! at the last sample, `-wz` off it, `wz = 2 / dt^2`); the border variables are the deviations
//! `e_0..e_{m-1}` of the `m` decision footsteps (`B = P_ue`, `D = P_ee`); the equality row is
//! the stability constraint (`g`, `h`, its right-hand side `r`); the box rows are the ZMP
//! squares `|u_i| <= h_i` (half sides, [`crate::square_half`]); the border rows are the kinematic rows
//! `lo - Δf̂_k <= e_k - e_{k-1} <= hi - Δf̂_k` (`K` the first difference). The idle footstep
//! slots (`k >= m`) are left out: they are zero at the optimum and enter no other row.
//!
//! What is the MPC's and stays here: building that QP from the prepared tick
//! ([`Mpc::axis_qp`]), and the guess, the last tick's active set moved by the samples the
//! horizon slid and matched to this tick's footsteps ([`Mpc::guess`]). From one tick to the next
//! the set barely moves, so the shifted one is usually already the answer.

use nalgebra::DMatrix;
use quadgait_qp::{BorderedQp, BorderedSet};

use super::Mpc;

/// An active set with the tick it held at: the guess for the next ticks.
#[derive(Debug, Clone)]
pub(super) struct Warm {
    /// Absolute sample index `round(t / dt)` of the tick.
    n: i64,
    /// Plan indices of its decision footsteps.
    dec: Vec<usize>,
    set: BorderedSet,
}

impl Mpc {
    /// Whether the active set is tried ([`BorderedQp::solve`]): per-axis QPs with the stability
    /// row, and [`crate::config::SolverOptions::active_set`] on.
    pub(super) fn active_set_applies(&self) -> bool {
        self.cfg.solver.active_set && self.cfg.layout != crate::config::QpLayout::Block && self.cfg.stability_constraint
    }

    /// Axis `a`'s QP of the prepared tick in the bordered form (module docs), variables
    /// `[u_1..u_C, e_0..e_{m-1}]` (the logical order without the idle slots).
    pub(super) fn axis_qp(&self, a: usize) -> BorderedQp {
        let c = self.cfg.control_horizon;
        let tk = &self.tick;
        let m = tk.dec.len();
        let mut q = self.q_axis(a);
        q.truncate(c + m);
        BorderedQp {
            t_diag: (0..c).map(|j| self.p_uu(j)).collect(),
            t_off: vec![-self.wz(); c.saturating_sub(1)],
            b: DMatrix::from_fn(c, m, |j, k| self.p_ue(j, k)),
            d: DMatrix::from_fn(m, m, |k, k2| self.p_ee(k.min(k2), k.max(k2))),
            q,
            g: self.g.clone(),
            h: tk.h[..m].to_vec(),
            r: tk.stab_rhs[a],
            u_bounds: tk.half.iter().map(|&h| [-h, h]).collect(),
            k: DMatrix::from_fn(m, m, |k, j| {
                if j == k {
                    1.0
                } else if j + 1 == k {
                    -1.0
                } else {
                    0.0
                }
            }),
            k_bounds: tk.kin[a].clone(),
        }
    }

    /// The guess for axis `a` of the prepared tick: the remembered set moved to this tick's
    /// samples (the last sample repeated past its end) and footsteps (new ones free); all free
    /// when nothing is remembered.
    pub(super) fn guess(&self, a: usize) -> BorderedSet {
        let (c, tk) = (self.cfg.control_horizon, &self.tick);
        match &self.warm[a] {
            Some(w) if w.set.boxes.len() == c => {
                let shift = tk.n - w.n;
                BorderedSet {
                    boxes: (0..c).map(|i| w.set.boxes[(i as i64 + shift).clamp(0, c as i64 - 1) as usize]).collect(),
                    border: tk
                        .dec
                        .iter()
                        .map(|j| w.dec.iter().position(|d| d == j).and_then(|p| w.set.border.get(p).copied().flatten()))
                        .collect(),
                }
            }
            _ => BorderedSet::free(c, tk.dec.len()),
        }
    }

    /// Remembers `set` as axis `a`'s active set at the prepared tick.
    pub(super) fn remember(&mut self, a: usize, set: BorderedSet) {
        self.warm[a] = Some(Warm { n: self.tick.n, dec: self.tick.dec.clone(), set });
    }
}
