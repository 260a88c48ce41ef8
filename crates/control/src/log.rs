//! What the controller saw and asked at each tick (instrumentation, apart from its state).

use nalgebra::Vector2;

/// One tick's record, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickLog {
    /// s.
    pub t: f64,
    /// Measured CoM, m.
    pub com_measured: [f64; 3],
    /// Measured CoM velocity, m/s.
    pub com_vel_measured: [f64; 3],
    /// Planner's CoM reference at `t`, m.
    pub com_ref: [f64; 3],
    /// m/s.
    pub com_vel_ref: [f64; 3],
    /// Planner's CoM reference at the next tick's time from this tick's segment, m.
    pub com_predicted: [f64; 3],
    /// Planner's ZMP at `t`, m (ground).
    pub zmp: [f64; 2],
    /// Signed distance of the planner's ZMP to the planned support polygon, m ([`zmp_support_margin`]).
    pub zmp_margin: f64,
    /// MPC solve wall time, µs.
    pub solve_us: f64,
    /// The planner re-placed feet at this tick.
    pub changed: bool,
    /// Largest IK position miss after the tick's iterations, m.
    pub ik_miss: f64,
    /// [`support_lost`] at this tick.
    pub support_lost: bool,
}

/// A walk's (or a trot's four-feet phase's) support lost: the plan has at least three feet in
/// stance, the robot has at most two on the ground (it stands on a diagonal or less).
pub fn support_lost(plan_contact: &[bool; 4], measured: &[bool; 4]) -> bool {
    let count = |c: &[bool; 4]| c.iter().filter(|&&x| x).count();
    count(plan_contact) >= 3 && count(measured) <= 2
}

/// Signed distance of the planner's ZMP to the support polygon of its planned stance feet, m:
/// positive inside; a two-feet support is a segment (margin = −distance to it). NaN when the
/// support is degenerate (no stance foot).
pub fn zmp_support_margin(r: &quadgait_planner::Reference) -> f64 {
    let feet: [Vector2<f64>; 4] = std::array::from_fn(|l| Vector2::new(r.feet[l][0], r.feet[l][1]));
    let airborne: Vec<quadgait_planner::Leg> =
        quadgait_planner::Leg::ALL.into_iter().filter(|l| !r.contact[l.index()]).collect();
    quadgait_footplan::support_margin(&feet, &airborne, Vector2::new(r.zmp[0], r.zmp[1])).unwrap_or(f64::NAN)
}

/// The tick log as CSV (`quadgait trial --tick-log`): one row per tick.
pub fn tick_log_csv(log: &[TickLog]) -> String {
    let mut text = String::from("t,cx,cy,cz,rx,ry,vx,vy,rvx,rvy,zx,zy,solve_us,changed,ik_miss,zmp_margin\n");
    for l in log {
        text.push_str(&format!(
            "{:.3},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.0},{},{:.2e},{:.5}\n",
            l.t,
            l.com_measured[0],
            l.com_measured[1],
            l.com_measured[2],
            l.com_ref[0],
            l.com_ref[1],
            l.com_vel_measured[0],
            l.com_vel_measured[1],
            l.com_vel_ref[0],
            l.com_vel_ref[1],
            l.zmp[0],
            l.zmp[1],
            l.solve_us,
            u8::from(l.changed),
            l.ik_miss,
            l.zmp_margin
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn support_is_lost_when_a_planned_three_feet_stance_stands_on_two() {
        assert!(support_lost(&[true; 4], &[true, false, false, true]));
        assert!(support_lost(&[true, true, true, false], &[true, false, true, false]));
        assert!(!support_lost(&[true, false, false, true], &[true, false, false, true]));
        assert!(!support_lost(&[true; 4], &[true, true, true, false]));
    }

    #[test]
    fn tick_log_csv_has_a_header_and_a_row_per_tick() {
        let l = TickLog {
            t: 0.01,
            com_measured: [0.1, 0.0, 0.5],
            com_vel_measured: [0.0; 3],
            com_ref: [0.1, 0.0, 0.5],
            com_vel_ref: [0.0; 3],
            com_predicted: [0.1, 0.0, 0.5],
            zmp: [0.1, 0.0],
            zmp_margin: 0.01,
            solve_us: 60.0,
            changed: true,
            ik_miss: 1e-6,
            support_lost: false,
        };
        let text = tick_log_csv(&[l, l]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0].split(',').count(), lines[1].split(',').count());
        assert!(lines[1].starts_with("0.010,0.10000,"), "{}", lines[1]);
        assert_eq!(lines[1].split(',').nth(13), Some("1"));
    }
}
