//! The planner tick with and without turning: a 20 s open-loop trot, straight (the seed's plan)
//! and on a circle (a command schedule turning at the gait's largest realizable rate with
//! 0.06 m/s forward). Criterion times the whole run of 2000 ticks; before it, one pass of each
//! prints the median and p99 of the ticks' MPC solve time and the ratio of the medians.
//!
//! `cargo bench -p quadgait-planner --bench planner_tick`

use criterion::{criterion_group, criterion_main, Criterion};
use quadgait_planner::{CommandSegment, Gait, Planner, PlannerConfig, QpLayout};

fn straight() -> PlannerConfig {
    let mut cfg = PlannerConfig::seed(Gait::Trot, 0.0, 0.15);
    cfg.mpc.layout = QpLayout::PerAxis;
    cfg
}

fn circle() -> PlannerConfig {
    let mut cfg = straight();
    cfg.commands = vec![CommandSegment { at: 0.0, gait: Gait::Trot, vx: 0.06, vy: 0.0, yaw_rate: 9.2f64.to_radians() }];
    cfg
}

/// Per-tick MPC solve times of one 20 s run, µs.
fn solve_times(cfg: &PlannerConfig) -> Vec<f64> {
    let mut p = Planner::new(cfg.clone()).expect("planner");
    (0..2000).map(|_| p.tick(None).expect("tick").solve_us).collect()
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

fn bench(c: &mut Criterion) {
    let (mut a, mut b) = (solve_times(&straight()), solve_times(&circle()));
    let (ma, mb) = (quantile(&mut a, 0.5), quantile(&mut b, 0.5));
    println!(
        "MPC solve per tick, one pass: straight median {ma:.0} us (p99 {:.0}), circle median {mb:.0} us (p99 {:.0}), circle/straight {:.2}",
        quantile(&mut a, 0.99),
        quantile(&mut b, 0.99),
        mb / ma
    );
    let mut g = c.benchmark_group("planner_20s");
    g.sample_size(10);
    for (name, cfg) in [("trot_straight", straight()), ("trot_circle", circle())] {
        g.bench_function(name, |bch| {
            bch.iter(|| {
                let mut p = Planner::new(cfg.clone()).expect("planner");
                for _ in 0..2000 {
                    std::hint::black_box(p.tick(None).expect("tick"));
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
