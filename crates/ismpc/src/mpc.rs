//! The IS-MPC tick: QP assembly (ZMP offsets and footstep deviations as variables) and its
//! solution, both solvers from `quadgait-qp`: exactly from the last tick's active set when that
//! (shifted by one sample, repaired by a few active-set steps of [`quadgait_qp::BorderedQp`])
//! meets the KKT conditions (module `active`), else with clarabel on the sparse problem of a
//! block of one or both axes ([`quadgait_qp::ClarabelQp`]: solver reused, status typed and
//! checked, one retry with robust settings), whose slacks and multipliers give the next tick's
//! active set.
//!
//! # Formulation (per axis; x and y are independent since feet never rotate)
//!
//! Samples `t_i = t + i dt`, `i = 0..=P`. `c_i` is the planned centre of the ZMP square at
//! `t_i` ([`crate::square_center`]); `z_0` is the current ZMP. Variables: the deviations
//! `e_k = f_k - f̂_k` of the `m <= F'` decision footsteps (feet `j >= 1` with
//! `t <= move_start_j < t + C dt`, the first `F'`; slots `k >= m` are idle) and the ZMP's
//! offsets from the centre of its moving square, `u_i = z_i - c_i - sum_k w_k(t_i) e_k`,
//! `i = 1..=C`, where `w_k = alpha_{j_k} - alpha_{j_k + 1}` is the weight of foot `j_k` in the
//! square's centre. The ZMP is piecewise linear, `zd_i = (z_{i+1} - z_i) / dt`. This makes the
//! ZMP constraints plain bounds (one entry per row) and moves the footsteps into the cost,
//! which measured faster with clarabel than coupling them into every ZMP row.
//!
//! * Cost: `||Zd||^2 + beta ||f - f̂||^2 = sum_{i=0}^{C-1} (z_{i+1} - z_i)^2 / dt^2
//!   + beta sum_k e_k^2` ((m/s)^2), with
//!   `z_{i+1} - z_i = u_{i+1} - u_i + (c_{i+1} - c_i) + sum_k (w_k(t_{i+1}) - w_k(t_i)) e_k`
//!   (`u_0 = 0`, `c_0 := z_0`, `w_k(t_0) := 0`): the Hessian couples every `u_i` with every `e_k`.
//! * ZMP: `|u_i| <= h_i`, `i = 1..=C`, `h_i` the square's half side at `t_i` ([`crate::square_half`]:
//!   `foot_size / 2`, or `hold_size / 2` while the square is held at a foot).
//! * Kinematics: `lo - Δf̂_k <= e_k - e_{k-1} <= hi - Δf̂_k` (`e_{-1} = 0` when the previous
//!   foot is fixed), `Δf̂_k = f̂_{j_k} - f̂_{j_k - 1}`; idle slots: `|e_k| <= 1`.
//! * Stability. With `x_u = x + xd / eta` and a constant disturbance `d`,
//!   `xu' = eta (xu - z) + d / eta`, whose bounded solution is
//!   `x_u(t) = eta ∫_0^∞ e^{-eta τ} z(t + τ) dτ - d / eta^2`. Integrating by parts with `z`
//!   piecewise linear and `λ = e^{-eta dt}`:
//!   ```text
//!   x_u + d/eta^2 - z_0 = (1 - λ)/(eta dt) · sum_{i>=0} λ^i (z_{i+1} - z_i)
//!   ```
//!   Over `[0, C)` the `z_i` come from the variables; over `[C, P)` the anticipative tail
//!   `a_i = c_i + sum_k w_k(t_i) e_k` (square centres, linear in the decision footsteps)
//!   contributes `sum_{i=C}^{P-1} λ^i (a_{i+1} - a_i)`; beyond `P` the tail is truncated
//!   (`zd = 0`, factor `s = 1`) or periodic with period `P` (sum over `[0, ∞)` =
//!   sum over `[0, P)` / (1 - λ^P), so `s = 1 - λ^P`):
//!   ```text
//!   sum_{i=0}^{C-1} λ^i (z_{i+1} - z_i) + sum_{i=C}^{P-1} λ^i (a_{i+1} - a_i)
//!       = s · eta dt / (1 - λ) · (x_u + d/eta^2 - z_0)
//!   ```
//!   i.e. `sum_{i=1}^{C} g_i u_i + sum_k h_k e_k = rhs` with `g_i = λ^{i-1} - λ^i`
//!   (`g_C = λ^{C-1}`) and `h_k` collecting `g_i w_k(t_i)` and the tail's `λ^i Δw_k`.

use std::time::Instant;

use clarabel::solver::{DefaultSettings, SolverStatus};
use quadgait_qp::{BorderedSet, BorderedSettings, ClarabelQp, QpError};

use crate::config::{MpcConfig, QpLayout, Tail};
use crate::plan::{square_center, square_half, validate_plan, weight, FictitiousFoot};
use crate::{Lip, MpcError};

mod active;
mod speculate;

/// State and plan handed to one MPC tick.
#[derive(Debug, Clone, Copy)]
pub struct MpcInput<'a> {
    /// Current time, s (same clock as the plan's `move_start`/`move_end`).
    pub t: f64,
    /// CoM state: `com[0] = [x, xd]`, `com[1] = [y, yd]` (m, m/s).
    pub com: [[f64; 2]; 2],
    /// Current ZMP `[x, y]`, m.
    pub zmp: [f64; 2],
    /// Fictitious feet; index 0 is the initial support.
    pub plan: &'a [FictitiousFoot],
    /// Known constant extra CoM acceleration `[dx, dy]`, m/s^2 (usually 0).
    pub extra_accel: [f64; 2],
}

/// Result of one MPC tick.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcSolution {
    /// ZMP velocities over the control horizon, m/s, per axis; element 0 is the one to apply.
    pub zmp_vel: [Vec<f64>; 2],
    /// Predicted ZMP positions `z_1..z_C`, m, per axis.
    pub zmp_pred: [Vec<f64>; 2],
    /// Decision footsteps `(plan index, [x, y])`, m: feet whose move starts in `[t, t + C dt)`,
    /// at most `F'`. Write them back into the plan (see [`Mpc::solve`]).
    pub footsteps: Vec<(usize, [f64; 2])>,
    /// clarabel iterations (summed over the QPs of the tick).
    pub iterations: u32,
    /// Wall time of the tick (assembly + solve), µs.
    pub solve_time_us: f64,
    /// Worst clarabel status of the tick: `Solved` or `AlmostSolved`.
    pub status: SolverStatus,
    /// Change of the DCM `x_u` made by [`MpcConfig::project_dcm`] per axis, m (0 when the
    /// given state was inside the feasible interval or projection is off). The QP was solved
    /// for the CoM velocity `xd + eta · dcm_shift`; the caller's LIP should carry on from it.
    pub dcm_shift: [f64; 2],
    /// The QPs were solved ahead by [`Mpc::speculate`] for a predicted CoM state and the
    /// solution moved to this input's state along its exact sensitivity (same active set);
    /// `solve_time_us` is then the time of this call only and `ahead_us` that of the solve ahead.
    pub speculative: bool,
    /// Wall time of [`Mpc::speculate`] for this solution, µs (0 when not speculative).
    pub ahead_us: f64,
}

impl MpcSolution {
    /// One tick of the exact LIP the MPC plans for: writes [`MpcSolution::footsteps`] into
    /// `plan` and moves `com` (`[x, xd]` per axis, m, m/s) and `zmp` (m) over `dt` (s) with the
    /// first ZMP velocity and a constant extra CoM acceleration `accel` (m/s^2), by
    /// [`crate::integrate`].
    pub fn advance(
        &self,
        eta: f64,
        dt: f64,
        accel: [f64; 2],
        plan: &mut [FictitiousFoot],
        com: &mut [[f64; 2]; 2],
        zmp: &mut [f64; 2],
    ) {
        for &(j, f) in &self.footsteps {
            if let Some(foot) = plan.get_mut(j) {
                foot.center = f;
            }
        }
        for a in 0..2 {
            let zd = self.zmp_vel[a].first().copied().unwrap_or(0.0);
            let (x, xd) = crate::integrate(eta, com[a][0], com[a][1], zmp[a], zd, accel[a], dt);
            com[a] = [x, xd];
            zmp[a] += zd * dt;
        }
    }
}

/// Per-tick data shared by the QP blocks.
#[derive(Debug, Default, Clone)]
struct Tick {
    /// Planned square centre per axis at samples `0..=P`, m.
    pc: [Vec<f64>; 2],
    /// Half side of the square at samples `1..=C` ([`crate::square_half`]), m.
    half: Vec<f64>,
    /// Plan indices of the decision footsteps.
    dec: Vec<usize>,
    /// `w[k][i]`: weight of decision foot `k` at sample `i` (`0..=P`).
    w: Vec<Vec<f64>>,
    /// Coefficient `h_k` of `e_k` in the stability row (control part and tail).
    h: Vec<f64>,
    /// `wd[k][i]`: coefficient of `e_k` in `z_{i+1} - z_i`, `i = 0..C`.
    wd: Vec<Vec<f64>>,
    /// Right-hand side of the stability row per axis (constants moved over), m.
    stab_rhs: [f64; 2],
    /// `d stab_rhs / d x_u = s · eta dt / (1 - λ)` (> 0).
    stab_gain: f64,
    /// DCM of the input per axis, m.
    xu: [f64; 2],
    /// Kinematic bounds `[lo - Δf̂, hi - Δf̂]` per axis and decision foot, m.
    kin: [Vec<[f64; 2]>; 2],
    /// Current ZMP per axis, m.
    z0: [f64; 2],
    /// Absolute sample index of the tick, `round(t / dt)`.
    n: i64,
}

/// `(status, iterations, x)` of one solved block.
type BlockResult = Result<(SolverStatus, u32, Vec<f64>), MpcError>;

/// One clarabel problem holding one or two axes.
///
/// Its columns and rows are the logical variables and constraints (`u_1..u_C`, `e_0..`;
/// stability, ZMP and kinematic rows) in a *ring* order. Per axis: a ring of `C` columns holds
/// `u_i`, `i < C`, in column `(n + i - 1) mod C` (`n` the tick's absolute sample index
/// `round(t / dt)`) and a padding variable (cost `wz d^2`, bounds `|d| <= foot_size / 2`, so
/// `d = 0`) in the one left; `u_C` keeps column `C`, since the horizon's end crosses the
/// centre's ramps and its coupling with `e` would otherwise walk through every column; the slot
/// of decision foot `j` is `e`-column `j mod F'`. Rows follow their variable. A kink of the
/// moving square's centre (a ramp's start or end, fixed in time) then keeps its column while it
/// crosses the horizon, so the cost's `u`-`e` coupling, nonzero only at kinks, has a sparsity
/// that changes only when a kink enters the horizon at a column it never used. Such an entry
/// widens the pattern (union of all seen) and rebuilds the solver ([`ClarabelQp::widen`]); a
/// periodic gait stops adding entries after a few steps if its step period divides `C dt` (the
/// seed's `C` is two steps; see [`Mpc::pattern_rebuilds`]).
struct Block {
    axes: Vec<usize>,
    /// The problem in the ring order and its clarabel solver (kept when
    /// [`crate::config::SolverOptions::reuse_solver`]).
    qp: ClarabelQp,
    maps: RingMaps,
}

/// Where a block's logical variables and constraints sit in its clarabel problem this tick.
#[derive(Debug, Default)]
struct RingMaps {
    /// Physical column of each logical variable, and row of each logical constraint.
    colmap: Vec<usize>,
    rowmap: Vec<usize>,
    /// Ring column of each axis's padding variable.
    pad: Vec<usize>,
}

/// The IS-MPC: holds the QP structure of one configuration; call [`Mpc::solve`] every `dt`.
pub struct Mpc {
    cfg: MpcConfig,
    eta: f64,
    lambda: f64,
    /// `g_i` of `u_i` (i = 1..=C) in the stability row.
    g: Vec<f64>,
    tick: Tick,
    blocks: Vec<Block>,
    /// The QP solved ahead by [`Mpc::speculate`], used by the next [`Mpc::solve`] if it applies.
    spec: Option<speculate::Spec>,
    /// Per axis, the last active set found (the next tick's guess).
    warm: [Option<active::Warm>; 2],
    /// Axis QPs solved so far.
    counts: QpCounts,
}

/// Axis QPs solved by an [`Mpc`] (one per axis a tick, plus the ticks solved ahead), by method.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QpCounts {
    /// By active-set steps from the last tick's active set ([`crate::config::SolverOptions::active_set`]).
    pub active_set: usize,
    /// By clarabel.
    pub clarabel: usize,
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc").field("cfg", &self.cfg).field("eta", &self.eta).finish()
    }
}

impl Mpc {
    /// Validates `config` and builds the (time-invariant) QP sparsity.
    pub fn new(config: MpcConfig) -> Result<Self, MpcError> {
        config.validate()?;
        let eta = Lip::new(config.com_height)?.eta();
        let lambda = (-eta * config.dt).exp();
        let c = config.control_horizon;
        let mut g = Vec::with_capacity(c);
        for i in 1..=c {
            let li1 = lambda.powi(i as i32 - 1);
            g.push(if i < c { li1 - li1 * lambda } else { li1 });
        }
        let mut mpc = Self {
            cfg: config,
            eta,
            lambda,
            g,
            tick: Tick::default(),
            blocks: Vec::new(),
            spec: None,
            warm: [None, None],
            counts: QpCounts::default(),
        };
        let groups: Vec<Vec<usize>> = match config.layout {
            QpLayout::Block => vec![vec![0, 1]],
            QpLayout::PerAxis | QpLayout::PerAxisParallel => vec![vec![0], vec![1]],
        };
        mpc.tick.w = vec![vec![0.0; config.prediction_horizon + 1]; config.footsteps];
        mpc.tick.h = vec![0.0; config.footsteps];
        mpc.tick.wd = vec![vec![0.0; config.control_horizon]; config.footsteps];
        for axes in groups {
            let block = mpc.new_block(axes).map_err(|e| setup_error(e, 0.0))?;
            mpc.blocks.push(block);
        }
        Ok(mpc)
    }

    /// QPs (one per axis block) that clarabel's tuned settings failed numerically and a second
    /// solve with equilibration and iterative refinement on solved,
    /// since [`Mpc::new`].
    pub fn robust_solves(&self) -> usize {
        self.blocks.iter().map(|b| b.qp.retries()).sum()
    }

    /// Axis QPs solved since [`Mpc::new`], by method.
    pub fn qp_counts(&self) -> QpCounts {
        self.counts
    }

    /// The configuration.
    pub fn config(&self) -> &MpcConfig {
        &self.cfg
    }

    /// Diagnostics: `(nnz of the KKT matrix, nnz of its LDL factor)` of each clarabel problem
    /// (empty before the first [`Mpc::solve`] or when the solver is not reused).
    pub fn kkt_nnz(&self) -> Vec<(usize, usize)> {
        self.blocks.iter().filter_map(|b| b.qp.kkt_nnz()).collect()
    }

    /// LIP natural frequency `eta = sqrt(g / h_c)`, 1/s.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    fn n_axis(&self) -> usize {
        self.cfg.control_horizon + self.cfg.footsteps
    }

    fn n_eq(&self, axes: usize) -> usize {
        if self.cfg.stability_constraint {
            axes
        } else {
            0
        }
    }

    /// The clarabel problem of the `axes`, its pattern every entry of the logical pattern except
    /// the data-dependent `u`-`e` coupling, at every ring offset (the `u` and `e` rings are
    /// independent: offsets `(n0, 0)` and `(0, j0)` cover all).
    fn new_block(&self, axes: Vec<usize>) -> Result<Block, QpError> {
        let n = axes.len() * self.n_phys_axis();
        let n_eq = self.n_eq(axes.len());
        let n_in = axes.len() * self.n_ineq_phys_axis();
        let mut maps = RingMaps::default();
        let (mut pe, mut ae) = (Vec::new(), Vec::new());
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let offsets = (0..c).map(|n0| (n0, 0)).chain((1..nf).map(|j0| (0, j0)));
        for (n0, j0) in offsets {
            self.set_maps(&mut maps, axes.len(), n0, j0);
            let (cm, rm) = (&maps.colmap, &maps.rowmap);
            self.p_entries(&axes, |r, c, _| {
                if self.is_u(r) == self.is_u(c) {
                    pe.push((cm[r], cm[c]));
                }
            });
            self.a_entries(&axes, |r, c, _| ae.push((rm[r], cm[c])));
            self.pad_entries(&maps.pad, |in_p, r, c, _| if in_p { pe.push((r, c)) } else { ae.push((r, c)) });
        }
        let qp = ClarabelQp::new(n, n_eq, n_in, pe, ae, self.settings())?
            .with_retry(self.robust_settings())
            .with_reuse(self.cfg.solver.reuse_solver);
        Ok(Block { axes, qp, maps })
    }

    /// Whether logical column `col` of a block is a ZMP offset `u` (else a footstep `e`).
    fn is_u(&self, col: usize) -> bool {
        col % self.n_axis() < self.cfg.control_horizon
    }

    /// Logical inequality rows per axis: `2C` ZMP rows, `2F'` kinematic rows.
    fn n_ineq_axis(&self) -> usize {
        2 * self.cfg.control_horizon + 2 * self.cfg.footsteps
    }

    /// Columns per axis of a block: ring of `C`, `u_C`, `F'` slots.
    fn n_phys_axis(&self) -> usize {
        self.n_axis() + 1
    }

    /// Inequality rows per axis of a block (the padding variable's two included).
    fn n_ineq_phys_axis(&self) -> usize {
        self.n_ineq_axis() + 2
    }

    /// `(column, first of its two bound rows)` of axis `l`'s padding variable at ring column `d`
    /// in a block of `axes` axes.
    fn pad_index(&self, axes: usize, l: usize, d: usize) -> (usize, usize) {
        (l * self.n_phys_axis() + d, self.n_eq(axes) + l * self.n_ineq_phys_axis() + 2 * d)
    }

    /// Emits the padding variables' entries `(in_p, row, col, value)` (physical indices): `(d, d)
    /// = wz` of `P` (`in_p`), their bound rows `±d` of `A`.
    fn pad_entries(&self, pad: &[usize], mut emit: impl FnMut(bool, usize, usize, f64)) {
        for (l, &d) in pad.iter().enumerate() {
            let (col, row) = self.pad_index(pad.len(), l, d);
            emit(true, col, col, self.wz());
            emit(false, row, col, 1.0);
            emit(false, row + 1, col, -1.0);
        }
    }

    /// The ring order (see [`Block`]) of a block of `axes` axes for absolute sample index `n0`
    /// and first decision foot `j0`.
    fn set_maps(&self, maps: &mut RingMaps, axes: usize, n0: usize, j0: usize) {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let (nax, nin) = (self.n_phys_axis(), self.n_ineq_phys_axis());
        let n_eq = self.n_eq(axes);
        let uc = |i: usize| if i + 1 == c { c } else { (n0 + i) % c };
        let ec = |k: usize| c + 1 + (j0 + k) % nf;
        maps.colmap.clear();
        maps.rowmap.clear();
        maps.pad.clear();
        maps.rowmap.extend(0..n_eq);
        for l in 0..axes {
            maps.colmap.extend((0..c).map(|i| l * nax + uc(i)));
            maps.colmap.extend((0..nf).map(|k| l * nax + ec(k)));
            maps.pad.push((n0 + c - 1) % c);
            let base = n_eq + l * nin;
            maps.rowmap.extend((0..2 * c).map(|r| base + 2 * uc(r / 2) + r % 2));
            maps.rowmap.extend((0..2 * nf).map(|r| base + 2 * ec(r / 2) + r % 2));
        }
    }

    /// Diagnostics: times a QP's sparsity pattern was widened and its solver rebuilt (a kink
    /// of the square's centre at a ring column not used before), since [`Mpc::new`].
    pub fn pattern_rebuilds(&self) -> usize {
        self.blocks.iter().map(|b| b.qp.rebuilds()).sum()
    }

    /// Emits `(row, col, value)` of the constraint matrix in a fixed order (same pattern every
    /// tick; idle slots give explicit zeros). Rows: stability (one per axis, equality), then per
    /// axis `2C` ZMP rows and `2F'` kinematic rows (`A x <= b` pairs).
    fn a_entries(&self, axes: &[usize], mut emit: impl FnMut(usize, usize, f64)) {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let n_eq = self.n_eq(axes.len());
        let m_dec = self.tick.dec.len();
        for l in 0..axes.len() {
            let co = l * self.n_axis();
            let base = n_eq + l * (2 * c + 2 * nf);
            if self.cfg.stability_constraint {
                for i in 0..c {
                    emit(l, co + i, self.g[i]);
                }
                for k in 0..nf {
                    emit(l, co + c + k, if k < m_dec { self.tick.h[k] } else { 0.0 });
                }
            }
            for i in 0..c {
                let (ru, rl) = (base + 2 * i, base + 2 * i + 1);
                emit(ru, co + i, 1.0);
                emit(rl, co + i, -1.0);
            }
            for k in 0..nf {
                let (ru, rl) = (base + 2 * c + 2 * k, base + 2 * c + 2 * k + 1);
                emit(ru, co + c + k, 1.0);
                emit(rl, co + c + k, -1.0);
                if k > 0 {
                    let v = if k < m_dec { 1.0 } else { 0.0 };
                    emit(ru, co + c + k - 1, -v);
                    emit(rl, co + c + k - 1, v);
                }
            }
        }
    }

    /// Emits the upper triangle of the cost Hessian in a fixed order: per axis the
    /// tridiagonal `2 D'D / dt^2` on `u`, then for each `e_k` its coupling `2 D'W / dt^2` with
    /// every `u_j` and `2 W'W / dt^2 + 2 beta I` among the `e` (`W[i][k] = wd[k][i]`).
    fn p_entries(&self, axes: &[usize], mut emit: impl FnMut(usize, usize, f64)) {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let wz = self.wz();
        for l in 0..axes.len() {
            let co = l * self.n_axis();
            for j in 0..c {
                if j > 0 {
                    emit(co + j - 1, co + j, -wz);
                }
                emit(co + j, co + j, self.p_uu(j));
            }
            for k in 0..nf {
                for j in 0..c {
                    emit(co + j, co + c + k, self.p_ue(j, k));
                }
                for k2 in 0..=k {
                    emit(co + c + k2, co + c + k, self.p_ee(k2, k));
                }
            }
        }
    }

    /// `2 / dt^2`: the weight of `(z_{i+1} - z_i)^2` in the cost's Hessian (`P_uu`'s off-diagonal is `-wz`).
    fn wz(&self) -> f64 {
        2.0 / (self.cfg.dt * self.cfg.dt)
    }

    /// `P[j][j]` of the ZMP offsets: `2 wz`, the last `wz`.
    fn p_uu(&self, j: usize) -> f64 {
        if j + 1 < self.cfg.control_horizon {
            2.0 * self.wz()
        } else {
            self.wz()
        }
    }

    /// `P[j][C + k]` = `wz (D'W)[j][k]`, `(D'W)[j][k] = W[j][k] - W[j+1][k]` (last row `W[C-1][k]`).
    /// Zero (exactly) where the square's centre moves at a constant rate over samples `j..j+2`:
    /// along a linear ramp the difference is rounding, `|v| <= 1e-9 (|W[j]| + |W[j+1]|)`.
    fn p_ue(&self, j: usize, k: usize) -> f64 {
        let wk = &self.tick.wd[k];
        let v = if j + 1 < self.cfg.control_horizon {
            let v = wk[j] - wk[j + 1];
            if v.abs() <= 1e-9 * (wk[j].abs() + wk[j + 1].abs()) {
                0.0
            } else {
                v
            }
        } else {
            wk[j]
        };
        self.wz() * v
    }

    /// `P[C + k2][C + k]` = `wz (W'W)[k2][k] + 2 beta [k2 = k]`.
    fn p_ee(&self, k2: usize, k: usize) -> f64 {
        let dot: f64 = self.tick.wd[k2].iter().zip(&self.tick.wd[k]).map(|(a, b)| a * b).sum();
        let diag = if k2 == k { 2.0 * self.cfg.beta } else { 0.0 };
        self.wz() * dot + diag
    }

    fn check_input(input: &MpcInput<'_>) -> Result<(), MpcError> {
        let bad = |field: &'static str, v: String| {
            Err(MpcError::InvalidInput { field, reason: format!("must be finite, got {v}") })
        };
        if !input.t.is_finite() {
            return bad("t", format!("{}", input.t));
        }
        if !input.com.iter().flatten().all(|v| v.is_finite()) {
            return bad("com", format!("{:?}", input.com));
        }
        if !input.zmp.iter().all(|v| v.is_finite()) {
            return bad("zmp", format!("{:?}", input.zmp));
        }
        if !input.extra_accel.iter().all(|v| v.is_finite()) {
            return bad("extra_accel", format!("{:?}", input.extra_accel));
        }
        validate_plan(input.plan)
    }

    /// Fills [`Tick`] from the input: planned centres, decision feet, weights, tail and
    /// stability right-hand side, kinematic bounds.
    fn prepare(&mut self, input: &MpcInput<'_>) {
        let cfg = self.cfg;
        let (c, p, dt) = (cfg.control_horizon, cfg.prediction_horizon, cfg.dt);
        let plan = input.plan;
        let tk = &mut self.tick;
        tk.z0 = input.zmp;
        tk.n = (input.t / dt).round() as i64;
        for a in 0..2 {
            tk.pc[a].clear();
        }
        for i in 0..=p {
            let ci = square_center(plan, input.t + i as f64 * dt);
            tk.pc[0].push(ci[0]);
            tk.pc[1].push(ci[1]);
        }
        tk.half.clear();
        tk.half.extend((1..=c).map(|i| square_half(plan, input.t + i as f64 * dt, cfg.foot_size, cfg.hold_size)));
        tk.dec.clear();
        for wdk in tk.wd.iter_mut() {
            wdk.iter_mut().for_each(|v| *v = 0.0);
        }
        let horizon_end = input.t + c as f64 * dt;
        for (j, f) in plan.iter().enumerate().skip(1) {
            if tk.dec.len() == cfg.footsteps || f.move_start >= horizon_end {
                break;
            }
            if f.move_start >= input.t {
                tk.dec.push(j);
            }
        }
        let lam = self.lambda;
        for (k, &j) in tk.dec.iter().enumerate() {
            let wk = &mut tk.w[k];
            for (i, w) in wk.iter_mut().enumerate() {
                // Snapped to 0 and 1 within 1e-12: a ramp's end on a sample is then a kink of
                // the centre there, not rounding noise spread over neighbouring samples.
                let v = weight(plan, j, input.t + i as f64 * dt);
                *w = if v.abs() < 1e-12 {
                    0.0
                } else if (1.0 - v).abs() < 1e-12 {
                    1.0
                } else {
                    v
                };
            }
            let mut h = 0.0;
            let mut li = lam.powi(c as i32);
            for i in c..p {
                h += li * (wk[i + 1] - wk[i]);
                li *= lam;
            }
            // Control part: z_i carries w_k(t_i) e_k with weight g_i.
            h += self.g.iter().zip(&wk[1..=c]).map(|(g, w)| g * w).sum::<f64>();
            tk.h[k] = h;
            let wdk = &mut tk.wd[k];
            wdk[0] = wk[1];
            for i in 1..c {
                wdk[i] = wk[i + 1] - wk[i];
            }
        }
        let s = match cfg.tail {
            Tail::Truncated => 1.0,
            Tail::Periodic => 1.0 - lam.powi(p as i32),
        };
        let kfac = self.eta * dt / (1.0 - lam);
        tk.stab_gain = s * kfac;
        let lim = cfg.limits;
        let bounds = [[-lim.backward, lim.forward], [-0.5 * lim.lateral, 0.5 * lim.lateral]];
        for (a, bounds_a) in bounds.iter().enumerate() {
            let pc = &tk.pc[a];
            let z0 = input.zmp[a];
            let xu = input.com[a][0] + input.com[a][1] / self.eta;
            let d = input.extra_accel[a] / (self.eta * self.eta);
            let const1 = -z0 + self.g.iter().zip(&pc[1..=c]).map(|(g, c)| g * c).sum::<f64>();
            let mut const2 = 0.0;
            let mut li = lam.powi(c as i32);
            for i in c..p {
                const2 += li * (pc[i + 1] - pc[i]);
                li *= lam;
            }
            tk.stab_rhs[a] = s * kfac * (xu + d - z0) - const1 - const2;
            tk.xu[a] = xu;
            tk.kin[a].clear();
            for &j in &tk.dec {
                let step = plan[j].center[a] - plan[j - 1].center[a];
                tk.kin[a].push([bounds_a[0] - step, bounds_a[1] - step]);
            }
        }
    }

    /// The DCM interval `[lo, hi]` per axis (m) for which the tick's QP is feasible, all else
    /// of `input` as given (`lo > hi`: no DCM is, the kinematic bounds are empty). With
    /// [`MpcConfig::stability_constraint`] off every DCM is: `[-inf, inf]`.
    ///
    /// The feasible set is a product: `|u_i| <= h_i` and the chain
    /// `e_k = sum_{l<=k} d_l`, `d_l in [lo_l, hi_l]` (kinematic rows). Over it the stability row
    /// `sum g_i u_i + sum h_k e_k = sum g_i u_i + sum_l H_l d_l` (`H_l = sum_{k>=l} h_k`, `g_i > 0`)
    /// spans `[-G + sum_l min(H_l lo_l, H_l hi_l), G + sum_l max(..)]`, `G = sum g_i h_i`; the
    /// row's right-hand side is affine in `x_u` with slope `s · eta dt / (1 - λ) > 0`, which maps
    /// that span to the DCM interval.
    pub fn feasible_dcm(&mut self, input: &MpcInput<'_>) -> Result<[[f64; 2]; 2], MpcError> {
        Self::check_input(input)?;
        self.prepare(input);
        Ok([self.dcm_interval(0), self.dcm_interval(1)])
    }

    /// [`Mpc::feasible_dcm`] of axis `a` from the prepared tick.
    fn dcm_interval(&self, a: usize) -> [f64; 2] {
        if !self.cfg.stability_constraint {
            return [f64::NEG_INFINITY, f64::INFINITY];
        }
        let tk = &self.tick;
        let zmp = self.g.iter().zip(&tk.half).map(|(g, h)| g * h).sum::<f64>();
        let (mut lo, mut hi) = (-zmp, zmp);
        let mut tail_h = 0.0;
        for l in (0..tk.dec.len()).rev() {
            tail_h += tk.h[l];
            let [dlo, dhi] = tk.kin[a][l];
            if dlo > dhi {
                return [f64::INFINITY, f64::NEG_INFINITY];
            }
            lo += (tail_h * dlo).min(tail_h * dhi);
            hi += (tail_h * dlo).max(tail_h * dhi);
        }
        let k = tk.stab_gain;
        [tk.xu[a] + (lo - tk.stab_rhs[a]) / k, tk.xu[a] + (hi - tk.stab_rhs[a]) / k]
    }

    /// [`MpcConfig::project_dcm`]: moves the prepared stability rows' DCM into the shrunk
    /// feasible interval; returns the shift per axis, m.
    fn project(&mut self, margin: f64) -> [f64; 2] {
        let mut shift = [0.0; 2];
        for (a, sh) in shift.iter_mut().enumerate() {
            let [lo, hi] = self.dcm_interval(a);
            if lo > hi || !lo.is_finite() || !hi.is_finite() {
                continue;
            }
            let (lo_m, hi_m) = (lo + margin, hi - margin);
            let xu = self.tick.xu[a];
            let target = if lo_m > hi_m { 0.5 * (lo + hi) } else { xu.clamp(lo_m, hi_m) };
            if target != xu {
                *sh = target - xu;
                self.tick.stab_rhs[a] += self.tick.stab_gain * *sh;
                self.tick.xu[a] = target;
            }
        }
        shift
    }

    /// One MPC tick: assembles the QP for `input` and solves it.
    ///
    /// A foot stops being a decision variable once its move has started, so the caller must
    /// write [`MpcSolution::footsteps`] back into its plan before the next tick (otherwise a
    /// deviation chosen earlier is lost and the next QP may be infeasible). Apply
    /// `zmp_vel[a][0]` over `[t, t + dt]`; [`crate::integrate`] gives the matching LIP motion.
    ///
    /// Errors: invalid input or plan, or any clarabel status other than `Solved`/`AlmostSolved`
    /// (`MpcError::Solver`, e.g. `PrimalInfeasible` for a CoM state the constraints cannot capture;
    /// with [`MpcConfig::project_dcm`] such a state is first moved into [`Mpc::feasible_dcm`]).
    pub fn solve(&mut self, input: &MpcInput<'_>) -> Result<MpcSolution, MpcError> {
        let start = Instant::now();
        Self::check_input(input)?;
        self.prepare(input);
        let dcm_shift = match self.cfg.project_dcm {
            Some(margin) if self.cfg.stability_constraint => self.project(margin),
            _ => [0.0; 2],
        };
        if let Some(spec) = self.spec.take() {
            let moved = self.apply_spec(&spec, dcm_shift);
            // Either way the spec's active sets are the best guess for this tick.
            let [sx, sy] = spec.axes;
            self.remember(0, sx.set);
            self.remember(1, sy.set);
            if let Some(x_all) = moved {
                let mut sol = self.finish(input, x_all, spec.iterations, spec.status, dcm_shift, start, true);
                sol.ahead_us = spec.solve_us;
                return Ok(sol);
            }
        }
        let mut x_all: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut need = [true; 2];
        if self.active_set_applies() {
            for (a, x) in x_all.iter_mut().enumerate() {
                if let Ok((sol, set)) = self.axis_qp(a).solve(self.guess(a), &BorderedSettings::default()) {
                    self.counts.active_set += 1;
                    self.remember(a, set);
                    *x = sol.x;
                    need[a] = false;
                }
            }
        }
        let (mut iterations, mut worst) = (0, SolverStatus::Solved);
        if need.contains(&true) {
            let (it, st, x_cl) = self.solve_blocks(input.t, need)?;
            (iterations, worst) = (it, st);
            for (a, x) in x_cl.into_iter().enumerate().filter(|(a, _)| need[*a]) {
                if let Some(set) = self.clarabel_set(a) {
                    self.remember(a, set);
                }
                x_all[a] = x;
            }
        }
        Ok(self.finish(input, x_all, iterations, worst, dcm_shift, start, false))
    }

    /// The active set of axis `a`'s last clarabel solution (None without one: a block holding
    /// both axes, a solver not kept): its slacks and multipliers in logical row order, read by
    /// [`BorderedSet::from_multipliers_and_slacks`] (the ZMP and kinematic rows are the axis
    /// QP's box and border rows in that function's order, see [`active`]).
    fn clarabel_set(&self, a: usize) -> Option<BorderedSet> {
        let blk = self.blocks.iter().find(|b| b.axes == [a])?;
        let rowmap = &blk.maps.rowmap;
        let (s, z) = (gather(blk.qp.slacks()?, rowmap), gather(blk.qp.multipliers()?, rowmap));
        let (c, m) = (self.cfg.control_horizon, self.tick.dec.len());
        // The stability row, then the ZMP pairs and the decision feet's kinematic pairs (the
        // idle slots' rows after them are not the axis QP's).
        let rows = self.n_eq(1)..self.n_eq(1) + 2 * (c + m);
        BorderedSet::from_multipliers_and_slacks(c, m, z.get(rows.clone())?, s.get(rows)?).ok()
    }

    /// Solves the prepared tick's blocks holding an axis of `need` with clarabel:
    /// `(iterations, worst status, x per axis)` (x empty for an axis not solved).
    fn solve_blocks(&mut self, t: f64, need: [bool; 2]) -> Result<(u32, SolverStatus, [Vec<f64>; 2]), MpcError> {
        let nax = self.n_axis();
        let mut x_all: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        let mut iterations = 0;
        let mut worst = SolverStatus::Solved;
        let mut blocks = std::mem::take(&mut self.blocks);
        let this = &*self;
        let wanted = |blk: &Block| blk.axes.iter().any(|&a| need[a]);
        let results: Vec<BlockResult> =
            if this.cfg.layout == QpLayout::PerAxisParallel && blocks.len() == 2 && blocks.iter().all(wanted) {
                let (first, rest) = blocks.split_at_mut(1);
                std::thread::scope(|scope| {
                    let handle = scope.spawn(|| this.process_block(&mut first[0], t));
                    let second = this.process_block(&mut rest[0], t);
                    let first = handle
                        .join()
                        .unwrap_or(Err(MpcError::Setup { reason: "solver thread panicked".to_string(), t }));
                    vec![first, second]
                })
            } else {
                blocks
                    .iter_mut()
                    .map(|blk| {
                        if wanted(blk) {
                            this.process_block(blk, t)
                        } else {
                            Ok((SolverStatus::Solved, 0, Vec::new()))
                        }
                    })
                    .collect()
            };
        self.counts.clarabel += blocks.iter().filter(|b| wanted(b)).map(|b| b.axes.len()).sum::<usize>();
        let mut failure = None;
        for (blk, res) in blocks.iter().zip(results).filter(|(b, _)| wanted(b)) {
            match res {
                Ok((status, iters, x)) => {
                    iterations += iters;
                    if status == SolverStatus::AlmostSolved {
                        worst = status;
                    }
                    for (l, &a) in blk.axes.iter().enumerate() {
                        x_all[a] = x[l * nax..(l + 1) * nax].to_vec();
                    }
                }
                Err(e) => {
                    failure.get_or_insert(e);
                }
            }
        }
        self.blocks = blocks;
        if let Some(e) = failure {
            return Err(e);
        }
        Ok((iterations, worst, x_all))
    }

    /// The solution of the prepared tick from the variables `x_all` (per axis `u_1..u_C`, `e`).
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        input: &MpcInput<'_>,
        x_all: [Vec<f64>; 2],
        iterations: u32,
        status: SolverStatus,
        dcm_shift: [f64; 2],
        start: Instant,
        speculative: bool,
    ) -> MpcSolution {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let tk = &self.tick;
        let dt = self.cfg.dt;
        let mut zmp_vel = [Vec::with_capacity(c), Vec::with_capacity(c)];
        let mut zmp_pred = [Vec::with_capacity(c), Vec::with_capacity(c)];
        for a in 0..2 {
            let mut prev = tk.z0[a];
            for i in 0..c {
                let mut z = tk.pc[a][i + 1] + x_all[a][i];
                for k in 0..tk.dec.len() {
                    z += tk.w[k][i + 1] * x_all[a][c + k];
                }
                zmp_vel[a].push((z - prev) / dt);
                zmp_pred[a].push(z);
                prev = z;
            }
        }
        let footsteps = tk
            .dec
            .iter()
            .enumerate()
            .map(|(k, &j)| {
                let f = input.plan[j].center;
                (j, [f[0] + x_all[0][c + k], f[1] + x_all[1][c + k]])
            })
            .collect();
        debug_assert!(tk.dec.len() <= nf);
        MpcSolution {
            zmp_vel,
            zmp_pred,
            footsteps,
            iterations,
            solve_time_us: start.elapsed().as_secs_f64() * 1e6,
            status,
            dcm_shift,
            speculative,
            ahead_us: 0.0,
        }
    }

    /// Fills, solves and reads back one block: `(status, iterations, x)`.
    fn process_block(&self, blk: &mut Block, t: f64) -> BlockResult {
        self.fill_block(blk).map_err(|e| setup_error(e, t))?;
        let out = blk.qp.solve().map_err(|e| setup_error(e, t))?;
        if !out.status.is_solved() {
            return Err(MpcError::Solver { status: out.clarabel_status, t });
        }
        let x = gather(&out.x, &blk.maps.colmap);
        if x.len() != blk.axes.len() * self.n_axis() {
            return Err(MpcError::Solver { status: SolverStatus::NumericalError, t });
        }
        Ok((out.clarabel_status, out.iterations, x))
    }

    /// Writes this tick's `P` and `A` values, `q` and `b` into the block in its ring order
    /// (widening the sparsity pattern, which drops the solver, if a nonzero falls outside it).
    fn fill_block(&self, blk: &mut Block) -> Result<(), QpError> {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let n0 = self.tick.n.rem_euclid(c as i64) as usize;
        let j0 = self.tick.dec.first().map_or(0, |&j| j % nf);
        self.set_maps(&mut blk.maps, blk.axes.len(), n0, j0);
        let (cm, rm, qp) = (&blk.maps.colmap, &blk.maps.rowmap, &mut blk.qp);
        for pass in 0..2 {
            qp.clear_values();
            self.p_entries(&blk.axes, |r, col, v| qp.set_p(cm[r], cm[col], v));
            self.a_entries(&blk.axes, |r, col, v| qp.set_a(rm[r], cm[col], v));
            self.pad_entries(
                &blk.maps.pad,
                |in_p, r, col, v| if in_p { qp.set_p(r, col, v) } else { qp.set_a(r, col, v) },
            );
            if pass == 1 || !qp.widen()? {
                break;
            }
        }
        let n_eq = self.n_eq(blk.axes.len());
        let half = 0.5 * self.cfg.foot_size;
        for (l, &a) in blk.axes.iter().enumerate() {
            let co = l * self.n_axis();
            let q = qp.q_mut();
            for (j, v) in self.q_axis(a).into_iter().enumerate() {
                q[cm[co + j]] = v;
            }
            let (col, row) = self.pad_index(blk.axes.len(), l, blk.maps.pad[l]);
            q[col] = 0.0;
            let [stab, ineq] = self.b_axis(a);
            let b = qp.b_mut();
            if n_eq > 0 {
                b[l] = stab[0];
            }
            let base = n_eq + l * self.n_ineq_axis();
            for (i, v) in ineq.into_iter().enumerate() {
                b[rm[base + i]] = v;
            }
            b[row] = half;
            b[row + 1] = half;
        }
        Ok(())
    }

    /// The cost's linear term of axis `a` in logical order `[u_1..u_C, e_0..e_{F'-1}]`: with
    /// `r_0 = c_1 - z_0`, `r_i = c_{i+1} - c_i`, `q_j = 2 (r_j - r_{j+1}) / dt^2`,
    /// `q_{C-1} = 2 r_{C-1} / dt^2` and `q_{C+k} = (2 / dt^2) (W'r)_k`.
    fn q_axis(&self, a: usize) -> Vec<f64> {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let tk = &self.tick;
        let wz = self.wz();
        let pc = &tk.pc[a];
        let r = |i: usize| {
            if i == 0 {
                pc[1] - tk.z0[a]
            } else {
                pc[i + 1] - pc[i]
            }
        };
        let mut q = Vec::with_capacity(c + nf);
        q.extend((0..c).map(|j| if j + 1 < c { wz * (r(j) - r(j + 1)) } else { wz * r(j) }));
        q.extend((0..nf).map(|k| wz * (0..c).map(|i| tk.wd[k][i] * r(i)).sum::<f64>()));
        q
    }

    /// The constraints' right-hand sides of axis `a` in logical order: `[stability]` (empty
    /// without the stability constraint) and `[±u_i <= h_i (2C), kinematic (2F')]`.
    fn b_axis(&self, a: usize) -> [Vec<f64>; 2] {
        let (c, nf) = (self.cfg.control_horizon, self.cfg.footsteps);
        let tk = &self.tick;
        let stab = if self.cfg.stability_constraint { vec![tk.stab_rhs[a]] } else { Vec::new() };
        let mut ineq: Vec<f64> = tk.half.iter().flat_map(|&h| [h, h]).collect();
        debug_assert_eq!(ineq.len(), 2 * c);
        for k in 0..nf {
            let [lo, hi] = if k < tk.dec.len() { tk.kin[a][k] } else { [-1.0, 1.0] };
            ineq.extend([hi, -lo]);
        }
        [stab, ineq]
    }

    fn settings(&self) -> DefaultSettings<f64> {
        let o = self.cfg.solver;
        DefaultSettings {
            verbose: false,
            max_iter: o.max_iter,
            tol_gap_abs: o.tol_gap,
            tol_gap_rel: o.tol_gap,
            tol_feas: o.tol_feas,
            equilibrate_enable: o.equilibrate,
            iterative_refinement_enable: o.refine_max_iter > 0,
            iterative_refinement_max_iter: o.refine_max_iter.max(1),
            iterative_refinement_reltol: o.refine_tol,
            iterative_refinement_abstol: 10.0 * o.refine_tol,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        }
    }

    /// The settings of a fresh solve after a numerical failure of the tuned ones (no
    /// equilibration, no refinement; e.g. `InsufficientProgress` on the walk's beta = 1e9 cost):
    /// clarabel's default equilibration and iterative refinement. The block's reused solver is
    /// rebuilt on the next tick ([`ClarabelQp::with_retry`]).
    fn robust_settings(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            equilibrate_enable: true,
            iterative_refinement_enable: true,
            iterative_refinement_max_iter: 10,
            ..self.settings()
        }
    }
}

/// The MPC's error for a failure of the QP crate: clarabel refused the data (its message), or
/// a pattern entry fell outside its matrix (a bug), at MPC time `t` (s; 0 before the first tick).
fn setup_error(e: QpError, t: f64) -> MpcError {
    let reason = match e {
        QpError::Clarabel { reason } => reason,
        other => other.to_string(),
    };
    MpcError::Setup { reason, t }
}

/// The logical vector of a physical one: `out[i] = v[map[i]]` (empty if `v` is too short).
fn gather(v: &[f64], map: &[usize]) -> Vec<f64> {
    if map.iter().any(|&p| p >= v.len()) {
        return Vec::new();
    }
    map.iter().map(|&p| v[p]).collect()
}
