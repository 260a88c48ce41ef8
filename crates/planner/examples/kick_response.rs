//! How the planner alone answers velocity errors fed back as measurements: every 0.5 s (from
//! t = 1 s) the CoM state it is given is its own one plus a velocity kick; the final CoM is
//! compared with the unkicked run, with the foot replacement on (`replace_tolerance` default)
//! and off (a 10 m tolerance never raises `changed`). 20 s, step length 0.10 m, heading 0.
//!
//! `cargo run --release -p quadgait-planner --example kick_response`

use quadgait_planner::{ComState, Gait, Planner, PlannerConfig};

/// Final CoM (m), ticks with `changed`, ticks whose QP failed.
fn run(gait: Gait, kick: [f64; 2], replace: bool) -> ([f64; 3], usize, usize) {
    let mut cfg = PlannerConfig::seed(gait, 0.0, 0.10);
    if !replace {
        cfg.replace_tolerance = 10.0;
    }
    let Ok(mut p) = Planner::new(cfg) else {
        return ([f64::NAN; 3], 0, 0);
    };
    let (mut changed, mut failed, mut last) = (0, 0, [f64::NAN; 3]);
    for k in 0..2000 {
        let Ok(own) = p.sample(p.time()) else { break };
        let mut vel = own.com_vel;
        if k >= 100 && k % 50 == 0 {
            vel[0] += kick[0];
            vel[1] += kick[1];
        }
        match p.tick(Some(&ComState { pos: own.com, vel })) {
            Ok(r) => {
                last = r.reference.com;
                changed += usize::from(r.changed);
                failed += usize::from(r.qp_failure.is_some());
            }
            Err(_) => {
                failed += 1;
                break;
            }
        }
    }
    (last, changed, failed)
}

fn main() {
    for gait in [Gait::Trot, Gait::Walk] {
        for replace in [true, false] {
            let (base, _, _) = run(gait, [0.0; 2], replace);
            for kick in [[0.01, 0.0], [0.0, 0.01], [0.0, 0.02]] {
                let (c, changed, failed) = run(gait, kick, replace);
                println!(
                    "{gait:?} replacement {}: kick {kick:?} m/s -> final CoM off by ({:.3}, {:.3}) m, {changed} changed ticks, {failed} failed",
                    if replace { "on " } else { "off" },
                    c[0] - base[0],
                    c[1] - base[1]
                );
            }
        }
    }
}
