//! Solving the next tick's QP ahead of time.
//!
//! Between two ticks the planner knows everything the next QP depends on except the measured
//! CoM, which enters only through the DCM `x_u` in the stability row's right-hand side `r`
//! (affine in `x_u`). [`Mpc::speculate`] solves the QP for a predicted state (on another thread
//! while the robot moves) and, per axis, the sensitivity of the solution to `r` with the active
//! set of that solution held: with `F` the free ZMP offsets, `T = P_FF` (tridiagonal),
//! `B = P_Fe`, `E = P_ee`, `K` the active kinematic rows and `γ = g_F' T⁻¹ g_F`,
//! ```text
//! [ E - B'T⁻¹B   K'   h - B'T⁻¹g_F ] [de]   [0]
//! [ K            0    0            ] [dμ] = [0]     du_F = -T⁻¹ (B de + g_F dλ)
//! [ (h - B'T⁻¹g_F)'  0   -γ        ] [dλ]   [1]
//! ```
//! (the KKT conditions `P dx + A' dz = 0`, `A_act dx = 0`, `g' du + h' de = dr`). The next
//! [`Mpc::solve`] with the same prepared data but another `r` takes `x = x̂ + (r - r̂) dx`
//! when that point is still optimal: the free rows stay inside their bounds and the active
//! rows' multipliers `ẑ + (r - r̂) dz` stay non-negative. Otherwise it solves afresh, so the
//! result is the QP's solution either way (to clarabel's tolerance).

use nalgebra::{DMatrix, DVector};

use super::{Mpc, MpcInput, SolverStatus, Tick};
use crate::config::QpLayout;

/// Slack on the primal bounds and the multipliers' signs when a speculative solution is moved
/// (m for the bounds; the multipliers are compared relative to their largest value).
const PRIMAL_TOL: f64 = 1e-9;
const DUAL_TOL: f64 = 1e-9;

/// One axis solved ahead.
#[derive(Debug, Clone)]
pub(super) struct AxisSpec {
    /// Solution `[u_1..u_C, e_0..e_{F'-1}]` at the predicted right-hand side.
    x: Vec<f64>,
    /// `dx / dr` with the active set held.
    dx: Vec<f64>,
    /// Predicted stability right-hand side `r̂`.
    r: f64,
    /// Active inequality rows: `(variable or kinematic slot, multiplier ẑ, dz/dr)`.
    active: Vec<(Row, f64, f64)>,
    /// Inactive rows to check after the move.
    inactive: Vec<Row>,
}

/// An inequality row of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Row {
    /// `±u_i <= foot_size / 2` (`upper`: the `+` row).
    Zmp { i: usize, upper: bool },
    /// `lo_k <= e_k - e_{k-1} <= hi_k` (`upper`: the `<= hi` row).
    Kin { k: usize, upper: bool },
}

/// A tick solved ahead (see the module docs).
#[derive(Debug, Clone)]
pub(super) struct Spec {
    /// The prepared data it was solved for (`stab_rhs`, `xu` aside).
    tick: Tick,
    axes: [AxisSpec; 2],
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
        let Ok((iterations, status, x_all)) = self.solve_blocks(input.t) else {
            return false;
        };
        let mut axes = Vec::with_capacity(2);
        for (a, x) in x_all.into_iter().enumerate() {
            let Some(blk) = self.blocks.iter().find(|b| b.axes == [a]) else { return false };
            let Some(sol) = blk.solver.as_ref().map(|s| &s.solution) else { return false };
            let (s, z) = (super::gather(&sol.s, &blk.rowmap), super::gather(&sol.z, &blk.rowmap));
            match self.sensitivity(a, x, &s, &z) {
                Some(ax) => axes.push(ax),
                None => return false,
            }
        }
        let Ok(axes) = <[AxisSpec; 2]>::try_from(axes) else { return false };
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
            && tk.dec == sp.dec
            && tk.pc == sp.pc
            && tk.kin == sp.kin
            && tk.z0 == sp.z0
            && tk.stab_gain == sp.stab_gain
            && tk.w[..m] == sp.w[..m];
        if !same {
            return None;
        }
        let c = self.cfg.control_horizon;
        let half = 0.5 * self.cfg.foot_size;
        let mut out: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (a, ax) in spec.axes.iter().enumerate() {
            let d = tk.stab_rhs[a] - ax.r;
            let x: Vec<f64> = ax.x.iter().zip(&ax.dx).map(|(x, dx)| x + d * dx).collect();
            let zmax = ax.active.iter().fold(0.0f64, |acc, r| acc.max(r.1.abs()));
            if ax.active.iter().any(|&(_, z, dz)| z + d * dz < -DUAL_TOL * zmax.max(1.0)) {
                return None;
            }
            let e = |k: usize| x[c + k];
            for row in &ax.inactive {
                let ok = match *row {
                    Row::Zmp { i, upper } => (if upper { x[i] } else { -x[i] }) <= half + PRIMAL_TOL,
                    Row::Kin { k, upper } => {
                        let v = e(k) - if k > 0 { e(k - 1) } else { 0.0 };
                        let [lo, hi] = tk.kin[a][k];
                        if upper {
                            v <= hi + PRIMAL_TOL
                        } else {
                            v >= lo - PRIMAL_TOL
                        }
                    }
                };
                if !ok {
                    return None;
                }
            }
            out[a] = x;
        }
        Some(out)
    }

    /// The sensitivity of axis `a`'s solution `x` (clarabel slacks `s`, multipliers `z`; row 0
    /// the stability row, then the `2C` ZMP rows and `2F'` kinematic rows).
    fn sensitivity(&self, a: usize, x: Vec<f64>, s: &[f64], z: &[f64]) -> Option<AxisSpec> {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let m = self.tick.dec.len();
        if s.len() != 1 + 2 * c + 2 * nf || z.len() != s.len() {
            return None;
        }
        let act = |row: usize| z[row] > s[row];
        let mut active = Vec::new();
        let mut inactive = Vec::new();
        let mut free = Vec::with_capacity(c);
        for i in 0..c {
            let (up, lo) = (1 + 2 * i, 2 + 2 * i);
            // Both rows of a sample cannot be active (the square is foot_size > 0 wide): when an
            // inactive row's multiplier has not decayed below its slack yet, the row with the
            // smaller slack is the active one.
            match (act(up), act(lo)) {
                (false, false) => {
                    free.push(i);
                    inactive.push(Row::Zmp { i, upper: true });
                    inactive.push(Row::Zmp { i, upper: false });
                }
                (true, false) => active.push((Row::Zmp { i, upper: true }, z[up])),
                (false, true) => active.push((Row::Zmp { i, upper: false }, z[lo])),
                (true, true) if s[up] <= s[lo] => active.push((Row::Zmp { i, upper: true }, z[up])),
                (true, true) => active.push((Row::Zmp { i, upper: false }, z[lo])),
            }
        }
        for k in 0..m {
            let (up, lo) = (1 + 2 * c + 2 * k, 2 + 2 * c + 2 * k);
            for (row, upper) in [(up, true), (lo, false)] {
                if act(row) {
                    active.push((Row::Kin { k, upper }, z[row]));
                } else {
                    inactive.push(Row::Kin { k, upper });
                }
            }
        }
        // T = P_FF: P_uu is tridiagonal (diagonal `p_uu`, off-diagonal -wz).
        let wz = self.wz();
        let nfr = free.len();
        let diag: Vec<f64> = free.iter().map(|&j| self.p_uu(j)).collect();
        let off: Vec<f64> = (1..nfr).map(|l| if free[l] == free[l - 1] + 1 { -wz } else { 0.0 }).collect();
        // Right-hand sides: columns B_k = P_Fe_k and g_F.
        let mut cols: Vec<Vec<f64>> = (0..m).map(|k| free.iter().map(|&j| self.p_ue(j, k)).collect()).collect();
        cols.push(free.iter().map(|&j| self.g[j]).collect());
        let sol = thomas(&diag, &off, &cols)?;
        let (y, yg) = (&sol[..m], &sol[m]);
        let gf = &cols[m];
        let dot = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(a, b)| a * b).sum::<f64>();
        let kin: Vec<(usize, bool)> = active
            .iter()
            .filter_map(|(r, _)| match *r {
                Row::Kin { k, upper } => Some((k, upper)),
                Row::Zmp { .. } => None,
            })
            .collect();
        let nk = kin.len();
        let n = m + nk + 1;
        let mut mat = DMatrix::<f64>::zeros(n, n);
        for k in 0..m {
            for k2 in 0..m {
                mat[(k, k2)] = self.p_ee(k.min(k2), k.max(k2)) - dot(&cols[k], &y[k2]);
            }
            let v = self.tick.h[k] - dot(&cols[k], yg);
            mat[(k, n - 1)] = v;
            mat[(n - 1, k)] = v;
        }
        for (r, &(k, upper)) in kin.iter().enumerate() {
            let sgn = if upper { 1.0 } else { -1.0 };
            mat[(m + r, k)] = sgn;
            mat[(k, m + r)] = sgn;
            if k > 0 {
                mat[(m + r, k - 1)] = -sgn;
                mat[(k - 1, m + r)] = -sgn;
            }
        }
        mat[(n - 1, n - 1)] = -dot(gf, yg);
        let mut rhs = DVector::<f64>::zeros(n);
        rhs[n - 1] = 1.0;
        let w = mat.clone().lu().solve(&rhs)?;
        if w.iter().any(|v| !v.is_finite()) || (&mat * &w - &rhs).amax() > 1e-8 * (1.0 + mat.amax() * w.amax()) {
            return None;
        }
        let de = &w.as_slice()[..m];
        let dlam = w[n - 1];
        let mut dx = vec![0.0; c + nf];
        for (l, &j) in free.iter().enumerate() {
            dx[j] = -(de.iter().zip(y).map(|(d, yk)| d * yk[l]).sum::<f64>() + yg[l] * dlam);
        }
        dx[c..c + m].copy_from_slice(de);
        // Multiplier rates: ZMP rows from stationarity of their (fixed) variable,
        // (P dx)_i + g_i dλ ± dz_i = 0; kinematic rows are the system's dμ.
        let pdx = |i: usize| {
            let mut v = self.p_uu(i) * dx[i];
            if i > 0 {
                v -= wz * dx[i - 1];
            }
            if i + 1 < c {
                v -= wz * dx[i + 1];
            }
            v + (0..m).map(|k| self.p_ue(i, k) * de[k]).sum::<f64>()
        };
        let mut r_kin = 0;
        let active = active
            .into_iter()
            .map(|(row, zv)| {
                let dz = match row {
                    Row::Zmp { i, upper } => {
                        let s = -(pdx(i) + self.g[i] * dlam);
                        if upper {
                            s
                        } else {
                            -s
                        }
                    }
                    Row::Kin { .. } => {
                        r_kin += 1;
                        w[m + r_kin - 1]
                    }
                };
                (row, zv, dz)
            })
            .collect();
        Some(AxisSpec { x, dx, r: self.tick.stab_rhs[a], active, inactive })
    }
}

/// Solves `T y = b` for every column `b` of `cols`, `T` symmetric tridiagonal (`diag`, `off`
/// the sub/super-diagonal) and positive definite; None on a non-positive pivot.
fn thomas(diag: &[f64], off: &[f64], cols: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = diag.len();
    // LDL': l_i = off_{i-1} / d_{i-1}, d_i = diag_i - l_i off_{i-1}.
    let mut d = vec![0.0; n];
    let mut l = vec![0.0; n];
    for i in 0..n {
        d[i] = diag[i];
        if i > 0 {
            l[i] = off[i - 1] / d[i - 1];
            d[i] -= l[i] * off[i - 1];
        }
        if d[i] <= 0.0 || !d[i].is_finite() {
            return None;
        }
    }
    Some(
        cols.iter()
            .map(|b| {
                let mut y = b.clone();
                for i in 1..n {
                    y[i] -= l[i] * y[i - 1];
                }
                for i in 0..n {
                    y[i] /= d[i];
                }
                for i in (0..n.saturating_sub(1)).rev() {
                    y[i] -= l[i + 1] * y[i + 1];
                }
                y
            })
            .collect(),
    )
}
