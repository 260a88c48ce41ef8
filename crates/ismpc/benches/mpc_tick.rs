//! One IS-MPC tick (both axes) on a straight plan of fictitious feet advancing 0.075 m per
//! step along x: `trot_tick` (C = 160, P = 320, 0.8 s steps) and `walk_tick` (C = 100,
//! P = 200, 0.5 s steps). The states come from a closed loop recorded beforehand; the bench
//! cycles through them so every sample is a realistic, different tick.
//!
//! It also prints, from one pass, the solve ahead ([`Mpc::speculate`]) and the move of that
//! solution to the same state and to one 1 mm off (the part left on a trial loop's critical path).
//!
//! `cargo bench -p quadgait-ismpc --bench mpc_tick`

use criterion::{criterion_group, criterion_main, Criterion};
use quadgait_ismpc::{FictitiousFoot, Mpc, MpcConfig, MpcInput};

/// Feet `j * 0.075` m along x; each period `t_step` is half support, half moving phase.
fn straight_plan(n: usize, t_step: f64) -> Vec<FictitiousFoot> {
    (0..n)
        .map(|j| FictitiousFoot {
            center: [j as f64 * 0.075, 0.0],
            move_start: if j == 0 { 0.0 } else { (j as f64 - 0.5) * t_step },
            move_end: if j == 0 { 0.0 } else { j as f64 * t_step },
        })
        .collect()
}

/// `(t, com, zmp)` of `ticks` closed-loop ticks from rest (exact LIP), and the plan with the
/// decision footsteps written back.
type Tick = (f64, [[f64; 2]; 2], [f64; 2]);

fn record(cfg: MpcConfig, t_step: f64, ticks: usize) -> (Vec<FictitiousFoot>, Vec<Tick>) {
    let mut plan = straight_plan(80, t_step);
    let Ok(mut mpc) = Mpc::new(cfg) else {
        return (plan, Vec::new());
    };
    let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
    let mut out = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t = k as f64 * cfg.dt;
        out.push((t, com, zmp));
        let Ok(s) = mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] }) else {
            break;
        };
        s.advance(mpc.eta(), cfg.dt, [0.0; 2], &mut plan, &mut com, &mut zmp);
    }
    (plan, out)
}

fn bench_one(c: &mut Criterion, name: &str, cfg: MpcConfig, t_step: f64) {
    // Skip the first step (start from rest), keep 8 s of walking.
    let (plan, ticks) = record(cfg, t_step, 1000);
    let ticks: Vec<Tick> = ticks.into_iter().skip(100).collect();
    assert!(!ticks.is_empty(), "closed loop failed while recording");
    let mut mpc = Mpc::new(cfg).expect("valid config");
    // One pass first: report the iteration count of the replayed ticks.
    let mut iters = 0u64;
    let mut times = Vec::with_capacity(ticks.len());
    for &(t, com, zmp) in &ticks {
        let s = mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] }).expect("tick solves");
        iters += u64::from(s.iterations);
        times.push(s.solve_time_us);
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "{name}: {} recorded ticks, {:.1} clarabel iterations/tick, one-pass median {:.0} us",
        ticks.len(),
        iters as f64 / ticks.len() as f64,
        times[times.len() / 2]
    );
    // Solved ahead (`Mpc::speculate`) for the recorded state, then moved to that state and to
    // one 1 mm off in x: a tick's critical path is the move when the active set holds.
    for off_m in [0.0, 1e-3] {
        let mut ahead = Vec::with_capacity(ticks.len());
        let mut moved = Vec::with_capacity(ticks.len());
        for &(t, com, zmp) in &ticks {
            let t0 = std::time::Instant::now();
            mpc.speculate(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] });
            ahead.push(t0.elapsed().as_secs_f64() * 1e6);
            let off = [[com[0][0] + off_m, com[0][1]], com[1]];
            let s = mpc.solve(&MpcInput { t, com: off, zmp, plan: &plan, extra_accel: [0.0; 2] }).expect("tick solves");
            if s.speculative {
                moved.push(s.solve_time_us);
            }
        }
        ahead.sort_by(f64::total_cmp);
        moved.sort_by(f64::total_cmp);
        eprintln!(
            "{name}: solved ahead median {:.0} us; moved {:.0} mm: {}/{} ticks, median {:.1} us",
            ahead[ahead.len() / 2],
            off_m * 1e3,
            moved.len(),
            ticks.len(),
            moved.get(moved.len() / 2).copied().unwrap_or(f64::NAN)
        );
    }
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (t, com, zmp) = ticks[k % ticks.len()];
            k += 1;
            mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] }).expect("tick solves").iterations
        })
    });
}

fn ticks(c: &mut Criterion) {
    bench_one(c, "trot_tick", MpcConfig::trot(), 0.8);
    bench_one(c, "walk_tick", MpcConfig::walk(), 0.5);
}

criterion_group!(benches, ticks);
criterion_main!(benches);
