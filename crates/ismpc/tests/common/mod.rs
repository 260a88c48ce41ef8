//! Shared by the IS-MPC integration tests.

use quadgait_ismpc::FictitiousFoot;

/// Straight plan: foot 0 at the origin, foot j at `j * step` along x; each period `t_step`
/// is half support, half moving phase.
pub fn straight_plan(n: usize, step: f64, t_step: f64) -> Vec<FictitiousFoot> {
    (0..n)
        .map(|j| FictitiousFoot {
            center: [j as f64 * step, 0.0],
            move_start: if j == 0 { 0.0 } else { (j as f64 - 0.5) * t_step },
            move_end: if j == 0 { 0.0 } else { j as f64 * t_step },
        })
        .collect()
}
