//! Prints the seed trot's fictitious feet and times the foot-replacement QP.
//! Run: `cargo run -p quadgait-footplan --release --example footplan_figures`

use std::time::Instant;

use nalgebra::Vector2;
use quadgait_footplan::{
    replace_feet, Footplan, FootplanError, FootplanParams, GaitKind, KinematicBox, Timeline, Timing,
};

fn main() -> Result<(), FootplanError> {
    let kin = KinematicBox { forward: 0.2, backward: 0.1, inside: 0.05, outside: 0.08 };
    let params = FootplanParams {
        kind: GaitKind::Trot,
        step_length: 0.15,
        heading_rad: 0.0,
        length: 0.9303,
        half_width: 0.259394,
        kin,
        steps: 6,
    };
    let tl = Timeline::new(Footplan::new(&params)?, Timing { initial_stance: 0.5, step_time: 0.8, swing_time: 0.5 })?;
    println!("seed trot phi=0, disp_A=0.15: fictitious feet (x, y) m, move [start, end] s");
    for (j, f) in tl.fictitious_feet().iter().enumerate() {
        println!("  {j}: ({:.5}, {:+.5})  [{:.2}, {:.2}]", f.center.x, f.center.y, f.move_start, f.move_end);
    }
    for kind in [GaitKind::Trot, GaitKind::Walk] {
        let plan = Footplan::new(&FootplanParams { kind, steps: 8, ..params })?;
        let n = 2000;
        let t0 = Instant::now();
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let s = &plan.steps()[2 + i % 6];
            let base = quadgait_footplan::support_point(kind, &s.feet_after).unwrap_or_default();
            let target = base + Vector2::new(0.0, 0.002 * (i % 7) as f64);
            let out = replace_feet(kind, &s.feet_before, &s.feet_after, &s.moving, &kin, target)?;
            let got = quadgait_footplan::support_point(kind, &out).unwrap_or_default();
            worst = worst.max((got - base).norm());
        }
        let per = t0.elapsed().as_secs_f64() / n as f64;
        println!(
            "{kind:?}: replace_feet {:.1} us per call over {n} calls (targets up to 12 mm off; largest support shift {worst:.4} m)",
            per * 1e6
        );
    }
    Ok(())
}
