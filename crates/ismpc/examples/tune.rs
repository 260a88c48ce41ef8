//! Tuning sweep: median tick time of a closed-loop trot / walk for several solver settings.
//! `cargo run -p quadgait-ismpc --release --example tune`
use quadgait_ismpc::*;

fn plan(t_step: f64) -> Vec<FictitiousFoot> {
    (0..60)
        .map(|j| FictitiousFoot {
            center: [j as f64 * 0.075, 0.0],
            move_start: if j == 0 { 0.0 } else { (j as f64 - 0.5) * t_step },
            move_end: j as f64 * t_step,
        })
        .collect()
}

fn median_run(cfg: MpcConfig, t_step: f64, ticks: usize) -> Result<(f64, f64, f64), MpcError> {
    let mut plan = plan(t_step);
    let mut mpc = Mpc::new(cfg)?;
    let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
    let mut times = Vec::new();
    let mut iters = 0.0;
    let mut maxdiff: f64 = 0.0;
    for k in 0..ticks {
        let t = k as f64 * cfg.dt;
        let s = mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] })?;
        times.push(s.solve_time_us);
        for &(j, f) in &s.footsteps {
            plan[j].center = f;
        }
        iters += s.iterations as f64;
        for a in 0..2 {
            let zd = s.zmp_vel[a][0];
            let (x, xd) = integrate(mpc.eta(), com[a][0], com[a][1], zmp[a], zd, 0.0, cfg.dt);
            com[a] = [x, xd];
            zmp[a] += zd * cfg.dt;
            maxdiff = maxdiff.max((com[a][0] - zmp[a]).abs());
        }
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], iters / ticks as f64, maxdiff))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let ticks = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    if args.get(2).map(String::as_str) == Some("one") {
        let mut cfg = MpcConfig::trot();
        cfg.layout = QpLayout::PerAxis;
        cfg.solver.tol_gap = 1e-5;
        cfg.solver.tol_feas = 1e-5;
        cfg.solver.equilibrate = false;
        println!("{:?}", median_run(cfg, 0.8, ticks));
        return;
    }
    if let Some(which) = args.get(2).and_then(|s| s.strip_prefix("cpu-")) {
        // Default config only, for `perf stat -e task-clock` (CPU time is robust to load).
        let (cfg, ts) = if which == "walk" { (MpcConfig::walk(), 0.5) } else { (MpcConfig::trot(), 0.8) };
        println!("{which}: {:?}", median_run(cfg, ts, ticks));
        return;
    }
    if args.get(2).map(String::as_str) == Some("cmp") {
        for (name, base, ts) in [("trot", MpcConfig::trot(), 0.8), ("walk", MpcConfig::walk(), 0.5)] {
            for (layout, eq, gap) in [
                (QpLayout::PerAxis, true, 1e-6),
                (QpLayout::PerAxis, false, 1e-6),
                (QpLayout::PerAxis, true, 1e-5),
                (QpLayout::PerAxisParallel, true, 1e-6),
                (QpLayout::Block, true, 1e-6),
            ] {
                let mut cfg = MpcConfig { layout, ..base };
                cfg.solver.equilibrate = eq;
                cfg.solver.tol_gap = gap;
                let mut plan = plan(ts);
                let mut mpc = Mpc::new(cfg).unwrap();
                let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
                let (mut times, mut it) = (vec![], 0.0);
                for k in 0..ticks {
                    let t = k as f64 * cfg.dt;
                    let s = mpc.solve(&MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] }).unwrap();
                    times.push(s.solve_time_us);
                    it += s.iterations as f64;
                    s.advance(mpc.eta(), cfg.dt, [0.0; 2], &mut plan, &mut com, &mut zmp);
                }
                times.sort_by(f64::total_cmp);
                println!(
                    "{name} {layout:?}: min {:.0} median {:.0} us, {:.1} it/tick, kkt {:?}",
                    times[0],
                    times[times.len() / 2],
                    it / ticks as f64,
                    mpc.kkt_nnz()
                );
            }
        }
        return;
    }
    if args.get(2).map(String::as_str) == Some("tol") {
        // Accuracy vs a tight reference on the same closed-loop states.
        for (gap, feas) in [(1e-6, 1e-6), (1e-5, 1e-6), (1e-4, 1e-6), (1e-5, 1e-5), (1e-4, 1e-5), (1e-3, 1e-6)] {
            let mut cfg = MpcConfig::trot();
            cfg.solver.tol_gap = gap;
            cfg.solver.tol_feas = feas;
            let mut refc = MpcConfig::trot();
            refc.solver.tol_gap = 1e-9;
            refc.solver.tol_feas = 1e-9;
            refc.solver.refine_max_iter = 10;
            let mut plan = plan(0.8);
            let mut mpc = Mpc::new(cfg).unwrap();
            let mut reference = Mpc::new(refc).unwrap();
            let (mut com, mut zmp) = ([[0.0; 2]; 2], [0.0; 2]);
            let (mut times, mut it, mut err) = (vec![], 0.0, 0.0f64);
            let mut viol = 0.0f64;
            for k in 0..ticks {
                let t = k as f64 * 0.01;
                let inp = MpcInput { t, com, zmp, plan: &plan, extra_accel: [0.0; 2] };
                let s = mpc.solve(&inp).unwrap();
                if let Ok(r) = reference.solve(&inp) {
                    for a in 0..2 {
                        for i in 0..s.zmp_pred[a].len() {
                            err = err.max((s.zmp_pred[a][i] - r.zmp_pred[a][i]).abs());
                        }
                    }
                }
                for i in 0..s.zmp_pred[0].len() {
                    let c = square_center(&plan, t + (i + 1) as f64 * 0.01);
                    for (a, ca) in c.iter().enumerate() {
                        viol = viol.max((s.zmp_pred[a][i] - ca).abs() - 0.01);
                    }
                }
                times.push(s.solve_time_us);
                it += s.iterations as f64;
                s.advance(mpc.eta(), 0.01, [0.0; 2], &mut plan, &mut com, &mut zmp);
            }
            times.sort_by(f64::total_cmp);
            println!("gap {gap:e} feas {feas:e}: median {:.0} us, {:.1} it, max |z - z_ref| {err:.2e} m, square violation {viol:.1e}", times[times.len() / 2], it / ticks as f64);
        }
        return;
    }
    if args.get(2).map(String::as_str) == Some("fp") {
        for layout in [QpLayout::Block, QpLayout::PerAxis] {
            for f in [1, 3] {
                let cfg = MpcConfig { footsteps: f, layout, ..MpcConfig::trot() };
                println!("{layout:?} F'={f}: {:?}", median_run(cfg, 0.8, ticks));
            }
        }
        return;
    }
    if args.get(2).map(String::as_str) == Some("refine") {
        for layout in [QpLayout::Block, QpLayout::PerAxis] {
            for (rmax, rtol) in [(10, 1e-13), (3, 1e-13), (1, 1e-10), (0, 1e-13), (10, 1e-9)] {
                for tol in [1e-8, 1e-6, 1e-5] {
                    for eq in [true, false] {
                        let mut cfg = MpcConfig::trot();
                        cfg.layout = layout;
                        cfg.solver.tol_gap = tol;
                        cfg.solver.tol_feas = tol;
                        cfg.solver.equilibrate = eq;
                        cfg.solver.refine_max_iter = rmax;
                        cfg.solver.refine_tol = rtol;
                        let r = median_run(cfg, 0.8, ticks);
                        println!("{layout:?} refine {rmax}/{rtol:e} tol {tol:e} equil {eq}: {r:?}");
                    }
                }
            }
        }
        return;
    }
    for (name, base, ts) in [("trot", MpcConfig::trot(), 0.8), ("walk", MpcConfig::walk(), 0.5)] {
        for layout in [QpLayout::Block, QpLayout::PerAxis] {
            for reuse in [true, false] {
                for tol in [1e-8, 1e-6, 1e-5] {
                    for eq in [true, false] {
                        let mut cfg = base;
                        cfg.layout = layout;
                        cfg.solver.reuse_solver = reuse;
                        cfg.solver.tol_gap = tol;
                        cfg.solver.tol_feas = tol;
                        cfg.solver.equilibrate = eq;
                        match median_run(cfg, ts, ticks) {
                            Ok((m, it, d)) => println!(
                                "{name} {layout:?} reuse={reuse} tol={tol:e} equil={eq}: median {m:.0} us, {it:.1} it, max|c-z| {d:.4}"
                            ),
                            Err(e) => println!("{name} {layout:?} reuse={reuse} tol={tol:e} equil={eq}: {e}"),
                        }
                    }
                }
            }
        }
    }
}
