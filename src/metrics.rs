//! Metrics and verdict of a trial: the gait figures from the loop's figures and the controller's
//! tick log, and the criteria against the limits of `[verdict]`. The one definition of the solve
//! time statistics (trials and plans) and of the median.

use quadgait_planner::Steering;
use quadgait_scenario::{Command, Verdict};
use serde::Serialize;

use crate::gait::GaitRun;
use crate::trial::LoopFigures;

/// Median of the finite values (the mean of the two middle ones for an even count), 0 when none.
pub fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Median, 99th percentile (nearest rank) and maximum, µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolveStats {
    pub median: f64,
    pub p99: f64,
    pub max: f64,
}

/// Median, p99 (nearest rank: the ⌈0.99 n⌉-th smallest) and max of finite samples; zeros when none.
pub fn solve_stats(v: &[f64]) -> SolveStats {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return SolveStats { median: 0.0, p99: 0.0, max: 0.0 };
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
    SolveStats { median: median(&s), p99: s[rank - 1], max: s[n - 1] }
}

/// One pass/fail figure: `ok = value <= limit`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criterion {
    pub value: f64,
    pub limit: f64,
    pub ok: bool,
}

impl Criterion {
    /// `ok` when `value <= limit` (a NaN value fails).
    pub fn at_most(value: f64, limit: f64) -> Criterion {
        Criterion { value, limit, ok: value <= limit }
    }
    /// `ok` when `value < limit` (a NaN value fails).
    pub fn below(value: f64, limit: f64) -> Criterion {
        Criterion { value, limit, ok: value < limit }
    }
}

/// The dynamic-realizability criteria of a gait trial, with the limits of `[verdict]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criteria {
    /// Seconds short of the duration after a fall or a planner failure (0 = ran to the end), limit 0.
    pub fell_s: Criterion,
    /// |distance / plan_distance − 1|, limit `verdict.max_distance_error`.
    pub distance_error: Criterion,
    /// |heading − plan_heading|, degrees (wrapped to [0, 180]), limit `verdict.max_heading_error_deg`.
    pub heading_error_deg: Criterion,
    /// Largest stance-foot slide, m, below `verdict.max_foot_slip`.
    pub foot_slip_m: Criterion,
    /// Largest applied |τ|, N m, must stay below the URDF effort limit (saturation fails).
    pub peak_joint_torque_nm: Criterion,
    /// With a command schedule: |yaw − plan_yaw|, degrees, limit `verdict.max_yaw_error_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yaw_error_deg: Option<Criterion>,
    /// With a command schedule: segments whose means miss their command, limit 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segments_off: Option<Criterion>,
}

impl Criteria {
    pub fn all_ok(&self) -> bool {
        [self.fell_s, self.distance_error, self.heading_error_deg, self.foot_slip_m, self.peak_joint_torque_nm]
            .iter()
            .chain(self.yaw_error_deg.iter())
            .chain(self.segments_off.iter())
            .all(|c| c.ok)
    }
}

/// One command segment against what the robot did in it (summary.json `segments`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentMetrics {
    /// s.
    pub at: f64,
    /// s, the next segment's start or the end of the run.
    pub until: f64,
    pub gait: String,
    /// As commanded: m/s, m/s, deg/s (body frame).
    pub vx: f64,
    pub vy: f64,
    pub yaw_rate_deg: f64,
    /// As the gait realizes it (after any cut).
    pub realized_vx: f64,
    pub realized_vy: f64,
    pub realized_yaw_rate_deg: f64,
    /// Why the command was cut, if it was.
    pub cut: Option<String>,
    /// s left out at the segment's start.
    pub settle_s: f64,
    /// Measured means over `[at + settle_s, until)`: body-frame CoM velocity (m/s), yaw rate (deg/s).
    pub mean_vx: f64,
    pub mean_vy: f64,
    pub mean_yaw_rate_deg: f64,
    /// The means are within the verdict's tolerances of the realized command.
    pub ok: bool,
}

/// The steering figures of a run (summary.json, flattened).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteerMetrics {
    pub segments: Vec<SegmentMetrics>,
    /// Distance between the final CoM and where the commanded twist (after any cut), integrated from
    /// the start as a unicycle with lateral speed, puts it, m.
    pub path_error_m: f64,
}

/// The one line that says a command segment was cut (stderr of `trial` and `plan`).
pub fn cut_note(scenario: &std::path::Path, i: usize, s: &SegmentMetrics, why: &str) -> String {
    format!(
        "quadgait: {}: command[{i}] (vx {} m/s, vy {} m/s, yaw_rate_deg {}) cut to vx {:.3}, vy {:.3}, {:.2} deg/s: {why}",
        scenario.display(),
        s.vx,
        s.vy,
        s.yaw_rate_deg,
        s.realized_vx,
        s.realized_vy,
        s.realized_yaw_rate_deg
    )
}

/// Angles (rad) made continuous: each step of more than π is taken the short way.
pub fn unwrap_angles(a: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for x in a {
        let y = match out.last() {
            Some(&p) => p + (x - p + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI,
            None => x,
        };
        out.push(y);
    }
    out
}

/// A run's CoM ground track and body yaw, sampled: times (s), positions (m), unwrapped yaw (rad).
#[derive(Debug, Clone, Copy)]
pub struct Track<'a> {
    pub t: &'a [f64],
    pub xy: &'a [[f64; 2]],
    pub yaw: &'a [f64],
}

/// The commanded pose `(x, y, yaw)` from `start` (m) every `step` s until `end`: the realized
/// twist of each segment integrated from t = 0 (yaw from 0), exact per step for a constant twist.
pub fn command_path(steering: &Steering, start: [f64; 2], end: f64, step: f64) -> Vec<[f64; 3]> {
    let (mut x, mut y, mut th) = (start[0], start[1], 0.0_f64);
    let mut out = vec![[x, y, th]];
    let n = (end / step).ceil().max(0.0) as usize;
    for k in 0..n {
        let t = k as f64 * step;
        let h = step.min(end - t);
        let s = steering.segment_at(t + 0.5 * h);
        let v = steering.body_velocity(t + 0.5 * h, 0.0);
        // Midpoint heading of the step: exact for a constant twist to O(h^3).
        let mid = th + 0.5 * s.yaw_rate * h;
        let (sn, cs) = mid.sin_cos();
        x += (cs * v.x - sn * v.y) * h;
        y += (sn * v.x + cs * v.y) * h;
        th += s.yaw_rate * h;
        out.push([x, y, th]);
    }
    out
}

/// Segment means and the path error of a steered run against its schedule.
pub fn steer_metrics(track: &Track<'_>, steering: &Steering, commanded: &[Command], verdict: &Verdict) -> SteerMetrics {
    let end = track.t.last().copied().unwrap_or(0.0);
    let mut segments = Vec::new();
    for (i, (c, r)) in commanded.iter().zip(&steering.segments).enumerate() {
        let until = commanded.get(i + 1).map_or(end, |n| n.at).min(end);
        // Measured from the end of the segment's ramp, which starts at the first step at the earliest.
        let ramp = steering.ramp_time(i);
        let settle = verdict.settle_s + if ramp > 0.0 { ramp + (steering.start - c.at).max(0.0) } else { 0.0 };
        let from = c.at + settle;
        let idx: Vec<usize> =
            (0..track.t.len()).filter(|&k| track.t[k] >= from - 1e-9 && track.t[k] <= until + 1e-9).collect();
        let (mut bx, mut by, mut span) = (0.0, 0.0, 0.0);
        for w in idx.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (track.xy[b][0] - track.xy[a][0], track.xy[b][1] - track.xy[a][1]);
            let (sn, cs) = (0.5 * (track.yaw[a] + track.yaw[b])).sin_cos();
            bx += cs * dx + sn * dy;
            by += -sn * dx + cs * dy;
            span += track.t[b] - track.t[a];
        }
        let yaw_rate = match (idx.first(), idx.last()) {
            (Some(&a), Some(&b)) if span > 0.0 => (track.yaw[b] - track.yaw[a]) / span,
            _ => f64::NAN,
        };
        let (mean_vx, mean_vy) = if span > 0.0 { (bx / span, by / span) } else { (f64::NAN, f64::NAN) };
        let tol = |want: f64, floor: f64| (verdict.speed_tolerance * want.abs()).max(floor);
        let ok = (mean_vx - r.vx).abs() <= tol(r.vx, verdict.min_speed_tolerance)
            && (mean_vy - r.vy).abs() <= tol(r.vy, verdict.min_speed_tolerance)
            && (yaw_rate - r.yaw_rate).abs().to_degrees()
                <= tol(r.yaw_rate.to_degrees(), verdict.min_yaw_rate_tolerance_deg);
        let cut =
            steering.cuts.iter().find(|x| x.segment == i).map(|x| format!("scaled by {:.3}: {}", x.scale, x.reason));
        segments.push(SegmentMetrics {
            at: c.at,
            until,
            gait: format!("{:?}", c.gait).to_lowercase(),
            vx: c.vx,
            vy: c.vy,
            yaw_rate_deg: c.yaw_rate_deg,
            realized_vx: r.vx,
            realized_vy: r.vy,
            realized_yaw_rate_deg: r.yaw_rate.to_degrees(),
            cut,
            settle_s: settle,
            mean_vx,
            mean_vy,
            mean_yaw_rate_deg: yaw_rate.to_degrees(),
            ok,
        });
    }
    let start = track.xy.first().copied().unwrap_or([0.0; 2]);
    let goal = command_path(steering, start, end, 0.01).last().copied().unwrap_or([start[0], start[1], 0.0]);
    let fin = track.xy.last().copied().unwrap_or(start);
    SteerMetrics { segments, path_error_m: (fin[0] - goal[0]).hypot(fin[1] - goal[1]) }
}

/// Gait figures added to summary.json (flattened into it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitMetrics {
    /// |CoM_end − CoM_start| in the ground plane, m.
    pub distance_m: f64,
    /// atan2 of that displacement, degrees.
    pub heading_deg: f64,
    /// Displacement of the planner's own CoM (open loop on its LIP, same plan, same time), m.
    pub plan_distance_m: f64,
    pub plan_heading_deg: f64,
    /// RMS over the ticks of |measured CoM − planned CoM| (xy, the open-loop plan), m.
    pub com_tracking_rmse_m: f64,
    /// RMS over the ticks of |measured CoM − the CoM the previous tick predicted| (xy), m.
    pub com_tick_error_rmse_m: f64,
    pub mpc_ticks: usize,
    pub mpc_solve_us: SolveStats,
    pub changed_count: usize,
    /// Steps the planner's recovery cut short (`[recovery]`).
    pub steps_cut: usize,
    /// Ticks planned from the planner's own state after an infeasible QP from the measured one.
    pub mpc_fallback_ticks: usize,
    /// Ticks that fed the measured CoM state to the planner.
    pub mpc_feedback_ticks: usize,
    /// Ticks whose fed CoM state was moved into the QP's feasible DCM interval (`mpc.project_dcm`).
    pub mpc_dcm_projected_ticks: usize,
    /// Largest of those DCM moves, m.
    pub mpc_max_dcm_shift_m: f64,
    /// Ticks whose QP was solved ahead and moved to the measured state (`runtime.solve_ahead`).
    pub mpc_speculative_ticks: usize,
    /// QPs that clarabel's tuned settings failed numerically, solved again with equilibration
    /// and iterative refinement.
    pub mpc_robust_solves: usize,
    /// Axis QPs (two a tick, plus those solved ahead) solved from the last tick's active set
    /// without clarabel (`SolverOptions::active_set`).
    pub mpc_active_set_qps: usize,
    /// Axis QPs solved by clarabel.
    pub mpc_clarabel_qps: usize,
    pub mpc_first_fallback: Option<String>,
    /// Largest IK position miss after a tick's iterations, m.
    pub max_ik_miss_m: f64,
    /// Smallest signed ZMP support margin over the ticks (see [`quadgait_control::TickLog::zmp_margin`]), m.
    pub min_zmp_support_margin_m: f64,
    /// Ticks with the support lost ([`quadgait_control::support_lost`]).
    pub support_lost_ticks: usize,
    /// Wall time in the planner ticks / in the IK, s.
    pub planner_wall_s: f64,
    pub ik_wall_s: f64,
    /// Wall time the loop's thread spent on the planner, s: the ticks themselves on the loop's
    /// thread, or the waits for the planner thread (`runtime.solve_ahead`).
    pub planner_wait_s: f64,
    /// Wall time solving QPs ahead on the second thread, s (not in `planner_wall_s`).
    pub planner_ahead_wall_s: f64,
    /// Wall time of the open-loop reference run after the trial, s (not in `wall_s`).
    pub reference_run_wall_s: f64,
    /// The step length the plan took (`gait.step_length` cut to `gait.max_step_length`), m.
    pub step_length_m: f64,
    /// `gait.step_length` as given, m.
    pub requested_step_length_m: f64,
    /// The base's final yaw, unwrapped (a full counter-clockwise turn is 360), degrees.
    pub yaw_deg: f64,
    /// The same of the planner's own run (0 without a command schedule), degrees.
    pub plan_yaw_deg: f64,
    /// Segments and path error of a command schedule (flattened; absent without one).
    #[serde(flatten)]
    pub steer: Option<SteerMetrics>,
    /// The whole-body controller's figures (`control.kind = "wbc"` only).
    pub wbc: Option<WbcMetrics>,
    pub passed: bool,
    pub criteria: Criteria,
}

/// summary.json's `wbc`: the torque-level controller's solves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WbcMetrics {
    /// QP solves: one every `wbc.steps_per_solve` physics steps and one at each MPC tick (the
    /// torques held in between).
    pub solves: usize,
    /// Build-and-solve wall time per step, µs.
    pub solve_us: SolveStats,
    /// Reading the dynamics per step, µs.
    pub dynamics_us: SolveStats,
    /// Steps clarabel solved after the warm-started active set did not.
    pub fallback_steps: usize,
    /// Steps whose QP failed (the joint PD law ran instead).
    pub failures: usize,

    /// Mean active-set iterations per solve.
    pub mean_iterations: f64,
    /// The first failed step, "at T s: error".
    pub first_failure: Option<String>,
}

impl WbcMetrics {
    pub fn of(l: &crate::gait::WbcLog) -> WbcMetrics {
        let steps = l.solve_us.len();
        WbcMetrics {
            solves: steps,
            solve_us: solve_stats(&l.solve_us),
            dynamics_us: solve_stats(&l.dynamics_us),
            fallback_steps: l.fallback_steps,
            failures: l.failures,
            mean_iterations: if steps > 0 { l.iterations as f64 / steps as f64 } else { 0.0 },
            first_failure: l.first_failure.as_ref().map(|(t, e)| format!("at {t:.3} s: {e}")),
        }
    }
}

/// Shortest plan displacement whose heading the verdict checks, m: below it the heading of the
/// plan (a turn in place, a stand) is not defined.
pub const MIN_HEADING_DISTANCE: f64 = 0.05;

/// Planar displacement `b − a`: (distance m, heading degrees).
pub fn displacement(a: [f64; 3], b: [f64; 3]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    (dx.hypot(dy), dy.atan2(dx).to_degrees())
}

/// |a − b| wrapped to [0, 180] degrees.
pub fn heading_error_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Gait figures of a finished trial: the loop's figures `summary`, the controller's run `g`
/// (`g.plan_com[k]` the open-loop plan at tick k), the verdict's limits, the smallest URDF effort
/// limit (N m), the scenario's duration (s) and its step lengths (planned, requested; m).
pub fn gait_metrics(
    summary: &LoopFigures,
    g: &GaitRun,
    verdict: &Verdict,
    effort_limit: f64,
    duration: f64,
    steps: (f64, f64),
    commands: &[Command],
) -> GaitMetrics {
    let rows = &g.outcome.rows;
    let t: Vec<f64> = rows.iter().map(|r| r.time).collect();
    let xy: Vec<[f64; 2]> = rows.iter().map(|r| [r.com[0], r.com[1]]).collect();
    let yaw = unwrap_angles(rows.iter().map(|r| r.base_rpy[2]));
    let yaw_deg = yaw.last().copied().unwrap_or(0.0).to_degrees();
    let plan_yaw_deg = g.steering.as_ref().map_or(0.0, |s| s.yaw_at(summary.duration_s)).to_degrees();
    let steer = g.steering.as_ref().map(|s| steer_metrics(&Track { t: &t, xy: &xy, yaw: &yaw }, s, commands, verdict));
    let plan_com = &g.plan_com;
    // The plan's CoM at the trial's final time: the open-loop reference at that tick (the loop
    // ends on a tick boundary when it runs to the end).
    let end_tick = ((summary.duration_s / g.mpc_timestep).round() as usize).min(plan_com.len().saturating_sub(1));
    let plan_end = plan_com.get(end_tick).copied().unwrap_or(summary.com_start);
    let log = &g.log;
    let (distance_m, heading_deg) = displacement(summary.com_start, summary.com_end);
    let plan_start = plan_com.first().copied().unwrap_or(summary.com_start);
    let (plan_distance_m, plan_heading_deg) = displacement(plan_start, plan_end);
    let xy_err = |a: [f64; 3], b: [f64; 3]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let rms = |sum: f64, n: usize| if n > 0 { (sum / n as f64).sqrt() } else { 0.0 };
    let n = log.len().min(plan_com.len());
    let sum: f64 = (0..n).map(|k| xy_err(log[k].com_measured, plan_com[k])).sum();
    let com_tracking_rmse_m = rms(sum, n);
    // With feedback the reference at tick k+1 is the measured CoM itself; compare the measured CoM
    // there with what tick k's reference segment predicted for that time.
    let mut tick_sum = 0.0;
    let mut tick_n = 0;
    for w in log.windows(2) {
        tick_sum += xy_err(w[1].com_measured, w[0].com_predicted);
        tick_n += 1;
    }
    let solve: Vec<f64> = log.iter().map(|l| l.solve_us).collect();
    let criteria = Criteria {
        fell_s: Criterion::at_most(
            if summary.fell || summary.halted.is_some() { (duration - summary.duration_s).max(1e-3) } else { 0.0 },
            0.0,
        ),
        distance_error: Criterion::at_most(
            if plan_distance_m > 1e-9 { (distance_m / plan_distance_m - 1.0).abs() } else { distance_m },
            verdict.max_distance_error,
        ),
        // A plan that goes nowhere (a turn in place) has no heading to keep.
        heading_error_deg: Criterion::at_most(
            if plan_distance_m < MIN_HEADING_DISTANCE { 0.0 } else { heading_error_deg(heading_deg, plan_heading_deg) },
            verdict.max_heading_error_deg,
        ),
        yaw_error_deg: g
            .steering
            .as_ref()
            .map(|_| Criterion::at_most((yaw_deg - plan_yaw_deg).abs(), verdict.max_yaw_error_deg)),
        segments_off: steer
            .as_ref()
            .map(|s| Criterion::at_most(s.segments.iter().filter(|x| !x.ok).count() as f64, 0.0)),
        foot_slip_m: Criterion::below(summary.max_foot_slip_m, verdict.max_foot_slip),
        peak_joint_torque_nm: Criterion::below(summary.peak_joint_torque_nm, effort_limit),
    };
    GaitMetrics {
        distance_m,
        heading_deg,
        plan_distance_m,
        plan_heading_deg,
        com_tracking_rmse_m,
        com_tick_error_rmse_m: rms(tick_sum, tick_n),
        mpc_ticks: log.len(),
        mpc_solve_us: solve_stats(&solve),
        changed_count: g.stats.changed_count,
        steps_cut: g.stats.steps_cut,
        mpc_fallback_ticks: g.stats.fallback_ticks,
        mpc_feedback_ticks: g.stats.feedback_ticks,
        mpc_dcm_projected_ticks: g.stats.dcm_projected_ticks,
        mpc_max_dcm_shift_m: g.stats.max_dcm_shift_m,
        mpc_speculative_ticks: g.stats.speculative_ticks,
        mpc_robust_solves: g.stats.robust_solves,
        mpc_active_set_qps: g.stats.qp_counts.active_set,
        mpc_clarabel_qps: g.stats.qp_counts.clarabel,
        mpc_first_fallback: g.stats.first_fallback.clone(),
        max_ik_miss_m: log.iter().fold(0.0, |m, l| m.max(l.ik_miss)),
        min_zmp_support_margin_m: log
            .iter()
            .map(|l| l.zmp_margin)
            .filter(|m| m.is_finite())
            .fold(f64::INFINITY, f64::min),
        support_lost_ticks: log.iter().filter(|l| l.support_lost).count(),
        planner_wall_s: g.stats.wall_s,
        planner_wait_s: g.planner_wait_s,
        planner_ahead_wall_s: g.stats.ahead_wall_s,
        ik_wall_s: g.ik_wall_s,
        reference_run_wall_s: g.reference_run_wall_s,
        step_length_m: steps.0,
        requested_step_length_m: steps.1,
        yaw_deg,
        plan_yaw_deg,
        steer,
        wbc: g.wbc.as_ref().map(WbcMetrics::of),
        passed: criteria.all_ok(),
        criteria,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_and_heading_error_by_hand() {
        let (d, h) = displacement([1.0, 1.0, 0.5], [4.0, 5.0, 0.4]);
        assert!((d - 5.0).abs() < 1e-12 && (h - 53.130_102_354_155_98).abs() < 1e-9, "{d} {h}");
        assert!((heading_error_deg(179.0, -179.0) - 2.0).abs() < 1e-12);
        assert!((heading_error_deg(10.0, 350.0) - 20.0).abs() < 1e-12);
        assert_eq!(heading_error_deg(90.0, 90.0), 0.0);
    }

    #[test]
    fn solve_stats_nearest_rank_p99_and_nan_ignored() {
        let mut v: Vec<f64> = (1..=100).map(f64::from).collect();
        v.push(f64::NAN);
        let s = solve_stats(&v);
        assert_eq!((s.median, s.p99, s.max), (50.5, 99.0, 100.0));
        assert_eq!(solve_stats(&[]), SolveStats { median: 0.0, p99: 0.0, max: 0.0 });
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    }

    #[test]
    fn criterion_nan_fails_and_saturation_at_the_limit_fails() {
        assert!(!Criterion::at_most(f64::NAN, 1.0).ok);
        assert!(Criterion::at_most(1.0, 1.0).ok);
        assert!(!Criterion::below(80.0, 80.0).ok);
        assert!(Criterion::below(79.9, 80.0).ok);
    }
}
