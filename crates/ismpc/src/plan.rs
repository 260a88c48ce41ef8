//! Fictitious feet of the "ideal biped" and the moving ZMP square they define.

use crate::MpcError;

/// One fictitious foot (the ZMP square of one quad-support phase).
///
/// Index 0 of a plan is the initial support. The square (side `foot_size`, axis-aligned) is
/// centred at foot `j-1` until `move_start` of foot `j`, slides linearly to foot `j` during
/// `[move_start, move_end]`, then stays at foot `j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FictitiousFoot {
    /// Centre (x, y), m.
    pub center: [f64; 2],
    /// Absolute time the square starts sliding towards this foot, s.
    pub move_start: f64,
    /// Absolute time the square reaches this foot, s (`>= move_start`).
    pub move_end: f64,
}

/// Checks a plan: non-empty, finite, `move_end >= move_start` and, for `j >= 2`,
/// `move_start_j >= move_end_{j-1}` (moving phases sorted and not overlapping).
pub fn validate_plan(plan: &[FictitiousFoot]) -> Result<(), MpcError> {
    if plan.is_empty() {
        return Err(MpcError::PlanTooShort { needed: 1, got: 0 });
    }
    for (index, f) in plan.iter().enumerate() {
        let bad = |reason: String| Err(MpcError::InvalidPlan { index, reason });
        if !(f.center.iter().all(|c| c.is_finite()) && f.move_start.is_finite() && f.move_end.is_finite()) {
            return bad(format!("non-finite field in {f:?}"));
        }
        if index == 0 {
            continue;
        }
        if f.move_end < f.move_start {
            return bad(format!("move_end {} s before move_start {} s", f.move_end, f.move_start));
        }
        if index >= 2 && f.move_start < plan[index - 1].move_end - 1e-9 {
            return bad(format!(
                "move_start {} s before the previous foot's move_end {} s",
                f.move_start,
                plan[index - 1].move_end
            ));
        }
    }
    Ok(())
}

/// Progress `alpha_j(t) in [0, 1]` of the slide towards foot `j >= 1`:
/// `clamp((t - move_start) / (move_end - move_start), 0, 1)` (a step at `move_start` if the
/// phase has zero length). `alpha_0 = 1`, and `alpha_j = 0` for `j` past the plan's end.
pub fn alpha(plan: &[FictitiousFoot], j: usize, t: f64) -> f64 {
    if j == 0 {
        return 1.0;
    }
    let Some(f) = plan.get(j) else { return 0.0 };
    if t < f.move_start {
        0.0
    } else if t >= f.move_end {
        1.0
    } else {
        ((t - f.move_start) / (f.move_end - f.move_start)).clamp(0.0, 1.0)
    }
}

/// Weight of foot `j` in the square centre: `c(t) = sum_j w_j(t) c_j`, `w_j = alpha_j - alpha_{j+1}`.
pub fn weight(plan: &[FictitiousFoot], j: usize, t: f64) -> f64 {
    alpha(plan, j, t) - alpha(plan, j + 1, t)
}

/// Half side of the admissible ZMP square at time `t` (s), m: `foot_size / 2` while the square
/// slides towards a foot (`move_start_j <= t <= move_end_j` for some `j >= 1`; both ends small,
/// so that the ZMP, linear between samples, stays in the small square over the whole slide),
/// `hold_size / 2` while it is held at one (`hold_size` `None`: `foot_size`).
pub fn square_half(plan: &[FictitiousFoot], t: f64, foot_size: f64, hold_size: Option<f64>) -> f64 {
    let Some(hold) = hold_size else { return 0.5 * foot_size };
    // Samples are `t + i dt` in floating point: a sample meant to fall on a slide's end counts as on it.
    const EPS: f64 = 1e-9;
    // Slides are sorted and do not overlap (plan validated): only the last one started can be on.
    let rest = plan.get(1..).unwrap_or(&[]);
    let started = rest.partition_point(|f| f.move_start - EPS <= t);
    let sliding = started > 0 && t <= rest[started - 1].move_end + EPS;
    0.5 * if sliding { foot_size } else { hold }
}

/// Centre of the admissible ZMP square at time `t` (s), m: `c_{j-1} + alpha_j(t) (c_j - c_{j-1})`
/// with `j` the last foot whose move has started (plan validated, so at most one is in progress).
pub fn square_center(plan: &[FictitiousFoot], t: f64) -> [f64; 2] {
    // Feet 1.. are sorted by move_start; count those already started.
    let started = plan.get(1..).map_or(0, |rest| rest.partition_point(|f| f.move_start <= t));
    if started == 0 {
        return plan.first().map_or([0.0; 2], |f| f.center);
    }
    let j = started;
    let a = alpha(plan, j, t);
    let (p, c) = (plan[j - 1].center, plan[j].center);
    [p[0] + a * (c[0] - p[0]), p[1] + a * (c[1] - p[1])]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Vec<FictitiousFoot> {
        vec![
            FictitiousFoot { center: [0.0, 0.0], move_start: 0.0, move_end: 0.0 },
            FictitiousFoot { center: [0.1, 0.02], move_start: 1.0, move_end: 1.5 },
            FictitiousFoot { center: [0.2, 0.0], move_start: 2.0, move_end: 2.0 },
        ]
    }

    #[test]
    fn centre_follows_the_hand_worked_table() {
        let p = plan();
        // t, expected centre (hand-worked from the definition)
        let table = [
            (0.5, [0.0, 0.0]),
            (1.0, [0.0, 0.0]),
            (1.25, [0.05, 0.01]),
            (1.5, [0.1, 0.02]),
            (1.99, [0.1, 0.02]),
            (2.0, [0.2, 0.0]),
            (9.0, [0.2, 0.0]),
        ];
        for (t, want) in table {
            let c = square_center(&p, t);
            assert!((c[0] - want[0]).abs() < 1e-12 && (c[1] - want[1]).abs() < 1e-12, "t={t}: {c:?}");
            // The weights reproduce the same centre.
            let mut s = [0.0; 2];
            let mut wsum = 0.0;
            for (j, f) in p.iter().enumerate() {
                let w = weight(&p, j, t);
                wsum += w;
                s[0] += w * f.center[0];
                s[1] += w * f.center[1];
            }
            assert!((wsum - 1.0).abs() < 1e-12);
            assert!((s[0] - c[0]).abs() < 1e-12 && (s[1] - c[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_held_square_is_large_and_the_sliding_one_small_to_both_ends() {
        let p = plan();
        let h = |t: f64| square_half(&p, t, 0.02, Some(0.2));
        // held at foot 0, sliding over [1.0, 1.5] (ends included), held at foot 1, a zero-length
        // slide to foot 2 at 2.0, held there
        for (t, want) in [(0.5, 0.1), (1.0, 0.01), (1.25, 0.01), (1.5, 0.01), (1.51, 0.1), (2.0, 0.01), (2.5, 0.1)] {
            assert_eq!(h(t), want, "t = {t}");
        }
        // a sample computed as 0.99 + 0.01 lands on the slide's start
        assert_eq!(h(0.99 + 0.01), 0.01);
        assert_eq!(square_half(&p, 0.5, 0.02, None), 0.01);
    }

    #[test]
    fn rejects_bad_plans() {
        assert!(matches!(validate_plan(&[]), Err(MpcError::PlanTooShort { .. })));
        let mut p = plan();
        p[1].move_end = 0.5;
        assert!(matches!(validate_plan(&p), Err(MpcError::InvalidPlan { index: 1, .. })));
        let mut p = plan();
        p[2].move_start = 1.2;
        p[2].move_end = 1.3;
        assert!(matches!(validate_plan(&p), Err(MpcError::InvalidPlan { index: 2, .. })));
        let mut p = plan();
        p[0].center[1] = f64::NAN;
        assert!(matches!(validate_plan(&p), Err(MpcError::InvalidPlan { index: 0, .. })));
        validate_plan(&plan()).unwrap();
    }
}
