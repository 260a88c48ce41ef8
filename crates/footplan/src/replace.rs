//! Disturbance check and foot replacement (seed section 7), as one small QP solved by clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{Matrix2, Vector2};

use crate::biped::{centroid, cross, diagonal_crossing, support_point, walk_swing_point};
use crate::error::{finite, finite_point, FootplanError};
use crate::leg::{GaitKind, Leg};
use crate::params::KinematicBox;

/// Weight `w` of the support-point error against the foot displacement in [`replace_feet`]
/// (dimensionless, both terms in m^2). Large, so the target is reached first when the boxes allow:
/// a reachable offset is left short by the fraction `n / (n + w sigma^2)`, with `sigma` the gain
/// of `u` on the support point (1/4 for walk, `1 / sin(angle between diagonals)` >= 1 for trot),
/// i.e. at most 1.6e-5.
pub const SUPPORT_WEIGHT: f64 = 1e6;

/// Disturbance check (seed section 7): true when the support point of `planned_after`
/// ([`support_point`]) is farther than `tol` (m) from `target` (the predicted ZMP, m).
pub fn needs_replacement(
    kind: GaitKind,
    planned_after: &[Vector2<f64>; 4],
    target: Vector2<f64>,
    tol: f64,
) -> Result<bool, FootplanError> {
    finite_point("target", &target)?;
    finite("tol", tol)?;
    let s =
        support_point(kind, planned_after).ok_or(FootplanError::DegenerateSupport { context: "needs_replacement" })?;
    Ok((s - target).norm() > tol)
}

/// Re-places the moving feet so that the support point of the new stance is at `target` (the ZMP
/// the MPC predicts, m), or as close as the kinematic boxes allow, moving them as little as
/// possible from `planned_after`.
///
/// Both gaits translate the moving feet by one common `u` (m): `p_i = P_i + u`, which keeps the
/// moving diagonal's direction in trot. The support point is then affine in `u`,
/// `s(u) = s0 + M u`:
/// - trot: `s` is the crossing of the moving diagonal with the standing one (point `f1`,
///   direction `b`); with `a` the moving diagonal, `M = b (a_perp)^T / (a x b)`,
///   `a_perp = (-a.y, a.x)`; `s` stays on the standing diagonal, so the reachable target is its
///   projection on that line;
/// - walk: `s` is the centroid, `M = I / 4`.
///
/// The QP is `min_u  n |u|^2 + w |s0 + M u - target|^2` (n = moving feet, `w` =
/// [`SUPPORT_WEIGHT`]) subject to `lo_i <= P_i + u - B_i <= hi_i` for every moving foot (its box
/// around its foothold `B_i` in `feet_before`, [`KinematicBox::bounds`]).
///
/// Standing legs are taken from `feet_before` (their entries in `planned_after` are not used).
/// Errors: non-finite input, invalid box, legs that do not fit the gait (trot: one diagonal pair,
/// walk: one leg), degenerate stance, and any solver status but Solved / AlmostSolved.
pub fn replace_feet(
    kind: GaitKind,
    feet_before: &[Vector2<f64>; 4],
    planned_after: &[Vector2<f64>; 4],
    moving: &[Leg],
    kin: &KinematicBox,
    target: Vector2<f64>,
) -> Result<[Vector2<f64>; 4], FootplanError> {
    replace_feet_yawed(kind, feet_before, planned_after, moving, kin, 0.0, target)
}

/// [`replace_feet`] for a body yawed by `yaw` (rad): each moving foot's kinematic box is read in
/// the body frame, `lo <= R(yaw)^T (P_i + u - B_i) <= hi`.
pub fn replace_feet_yawed(
    kind: GaitKind,
    feet_before: &[Vector2<f64>; 4],
    planned_after: &[Vector2<f64>; 4],
    moving: &[Leg],
    kin: &KinematicBox,
    yaw: f64,
    target: Vector2<f64>,
) -> Result<[Vector2<f64>; 4], FootplanError> {
    kin.validate()?;
    finite_point("target", &target)?;
    for p in feet_before {
        finite_point("feet_before", p)?;
    }
    for p in planned_after {
        finite_point("planned_after", p)?;
    }
    check_moving(kind, moving)?;

    let mut base = *feet_before;
    for leg in moving {
        base[leg.index()] = planned_after[leg.index()];
    }
    let degenerate = FootplanError::DegenerateSupport { context: "replace_feet" };
    let (s0, m) = match kind {
        GaitKind::Trot => {
            let (m1, m2) = (moving[0], moving[1]);
            let fixed: Vec<Leg> = Leg::ALL.iter().copied().filter(|l| !moving.contains(l)).collect();
            let (f1, f2) = (fixed[0], fixed[1]);
            let a = base[m2.index()] - base[m1.index()];
            let b = base[f2.index()] - base[f1.index()];
            let den = cross(&a, &b);
            let s0 = diagonal_crossing(&base).ok_or(degenerate)?;
            let a_perp = Vector2::new(-a.y, a.x);
            (s0, b * a_perp.transpose() / den)
        }
        GaitKind::Walk => (centroid(&base), Matrix2::identity() * 0.25),
    };

    shift_moving_feet(feet_before, base, moving, kin, yaw, s0, m, target)
}

/// Re-places the one foot `moving` of a walk step so that the [`WalkZmp::Triangle`] point of the
/// next step's swing ([`walk_swing_point`]: the four feet after this step, the triangle
/// without `next_moving`) comes to `target`. The QP is [`replace_feet`]'s with the four-feet
/// centroid's sensitivity `M = I / 4` about the current point (exact while that point is the
/// centroid itself, first order when it is pulled onto the inset triangle).
///
/// [`WalkZmp::Triangle`]: crate::WalkZmp::Triangle
pub fn replace_for_triangle(
    feet_before: &[Vector2<f64>; 4],
    planned_after: &[Vector2<f64>; 4],
    moving: &[Leg],
    next_moving: &[Leg],
    margin: f64,
    kin: &KinematicBox,
    target: Vector2<f64>,
) -> Result<[Vector2<f64>; 4], FootplanError> {
    replace_for_triangle_yawed(feet_before, planned_after, moving, next_moving, margin, kin, 0.0, target)
}

/// [`replace_for_triangle`] for a body yawed by `yaw` (rad), the box read in the body frame.
#[allow(clippy::too_many_arguments)]
pub fn replace_for_triangle_yawed(
    feet_before: &[Vector2<f64>; 4],
    planned_after: &[Vector2<f64>; 4],
    moving: &[Leg],
    next_moving: &[Leg],
    margin: f64,
    kin: &KinematicBox,
    yaw: f64,
    target: Vector2<f64>,
) -> Result<[Vector2<f64>; 4], FootplanError> {
    kin.validate()?;
    finite_point("target", &target)?;
    for p in feet_before.iter().chain(planned_after.iter()) {
        finite_point("feet", p)?;
    }
    check_moving(GaitKind::Walk, moving)?;
    check_moving(GaitKind::Walk, next_moving)?;
    if moving == next_moving {
        return Err(FootplanError::InvalidMovingLegs {
            kind: GaitKind::Walk,
            legs: moving.to_vec(),
            reason: "the foot that lands must stand in the next triangle",
        });
    }
    let mut base = *feet_before;
    base[moving[0].index()] = planned_after[moving[0].index()];
    let s0 = walk_swing_point(&base, next_moving, margin);
    shift_moving_feet(feet_before, base, moving, kin, yaw, s0, Matrix2::identity() * 0.25, target)
}

/// The replacement QP: `min_u n |u|^2 + w |s0 + M u - target|^2` over one shift `u` of every moving
/// foot of `base`, each kept in its kinematic box around its foothold in `feet_before`, the box read
/// in the frame of a body yawed by `yaw` (rad).
#[allow(clippy::too_many_arguments)]
fn shift_moving_feet(
    feet_before: &[Vector2<f64>; 4],
    base: [Vector2<f64>; 4],
    moving: &[Leg],
    kin: &KinematicBox,
    yaw: f64,
    s0: Vector2<f64>,
    m: Matrix2<f64>,
    target: Vector2<f64>,
) -> Result<[Vector2<f64>; 4], FootplanError> {
    let n = moving.len() as f64;
    let w = SUPPORT_WEIGHT;
    let p = (Matrix2::identity() * n + m.transpose() * m * w) * 2.0;
    let q = m.transpose() * (s0 - target) * (2.0 * w);

    // rows: u <= hi + B - P (x, y), -u <= -(lo + B - P) (x, y), per moving foot
    let mut a_rows: Vec<[f64; 2]> = Vec::with_capacity(4 * moving.len());
    let mut b_vec: Vec<f64> = Vec::with_capacity(4 * moving.len());
    for leg in moving {
        let i = leg.index();
        let (lo, hi) = kin.bounds(*leg);
        if yaw == 0.0 {
            let up = hi + feet_before[i] - base[i];
            let down = lo + feet_before[i] - base[i];
            a_rows.extend([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]);
            b_vec.extend([up.x, up.y, -down.x, -down.y]);
        } else {
            // Body-frame rows r_x = (c, s), r_y = (-s, c): lo <= R^T (P + u - B) <= hi.
            let (sn, cs) = yaw.sin_cos();
            let off = base[i] - feet_before[i];
            let (ox, oy) = (cs * off.x + sn * off.y, -sn * off.x + cs * off.y);
            a_rows.extend([[cs, sn], [-sn, cs], [-cs, -sn], [sn, -cs]]);
            b_vec.extend([hi.x - ox, hi.y - oy, ox - lo.x, oy - lo.y]);
        }
    }
    let u = solve_qp(&p, &q, &a_rows, &b_vec)?;
    let mut out = base;
    for leg in moving {
        out[leg.index()] += u;
    }
    Ok(out)
}

/// Checks that `moving` is one diagonal pair (trot) or one leg (walk).
fn check_moving(kind: GaitKind, moving: &[Leg]) -> Result<(), FootplanError> {
    let bad = |reason| FootplanError::InvalidMovingLegs { kind, legs: moving.to_vec(), reason };
    match kind {
        GaitKind::Trot => {
            if moving.len() != 2 {
                return Err(bad("a trot step moves exactly two legs"));
            }
            if moving[1] != moving[0].diagonal_partner() {
                return Err(bad("a trot step moves one diagonal pair (LH+RF or RH+LF)"));
            }
        }
        GaitKind::Walk => {
            if moving.len() != 1 {
                return Err(bad("a walk step moves exactly one leg"));
            }
        }
    }
    Ok(())
}

/// Solves `min 1/2 u^T P u + q^T u  s.t.  A u <= b` for `u` in R^2 with clarabel.
fn solve_qp(p: &Matrix2<f64>, q: &Vector2<f64>, a_rows: &[[f64; 2]], b: &[f64]) -> Result<Vector2<f64>, FootplanError> {
    // clarabel takes the upper triangle of P
    let p_upper = CscMatrix::from(&[[p[(0, 0)], p[(0, 1)]], [0.0, p[(1, 1)]]]);
    let a = CscMatrix::from(a_rows);
    let cones = [NonnegativeConeT(b.len())];
    let settings = DefaultSettings { verbose: false, ..DefaultSettings::default() };
    let mut solver = DefaultSolver::new(&p_upper, q.as_slice(), &a, b, &cones, settings)
        .map_err(|e| FootplanError::QpSetup { reason: e.to_string() })?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(FootplanError::Qp { status: format!("{status:?}") });
    }
    let x = &solver.solution.x;
    match (x.first(), x.get(1)) {
        (Some(&ux), Some(&uy)) if ux.is_finite() && uy.is_finite() => Ok(Vector2::new(ux, uy)),
        _ => Err(FootplanError::Qp { status: format!("{status:?} with a non-finite solution") }),
    }
}
