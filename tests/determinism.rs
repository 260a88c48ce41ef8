//! The planner thread must not make a trial depend on thread timing, and the two thread layouts
//! (`runtime.solve_ahead`) plan alike.

use std::path::Path;

/// Summary of a 1.5 s trot with a shove under `control.kind` (wall-clock figures removed) and its
/// expected tick count.
fn short_trot(kind: &str, solve_ahead: bool) -> (serde_json::Value, u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/trot_phi0.toml");
    // A 100 N sideways shove early on makes IK + PD's gated CoM feedback act within 1.5 s.
    let sets: Vec<String> = [
        &format!("control.kind={kind}"),
        "trial.duration=1.5",
        "push.start=0.2",
        "push.duration=0.2",
        "push.force=[0.0, 100.0, 0.0]",
        &format!("runtime.solve_ahead={solve_ahead}"),
        "runtime.spin_wait=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let sc = quadgait_scenario::Scenario::load(&path, &sets).expect("scenario");
    let ticks = (sc.trial.duration / sc.mpc.timestep).round() as u64;
    let (o, _) = quadgait::run::run_loaded(&sc, None).expect("trial");
    let mut v = serde_json::to_value(&o.summary).expect("json");
    // Wall-clock figures are the only ones allowed to differ between runs, and the layout itself.
    let obj = v.as_object_mut().expect("object");
    for k in [
        "wall_s",
        "physics_wall_s",
        "physics_cpu_s",
        "realtime_factor",
        "planner_wall_s",
        "planner_wait_s",
        "planner_ahead_wall_s",
        "ik_wall_s",
        "reference_run_wall_s",
        "mpc_solve_us",
        "options",
    ] {
        assert!(obj.remove(k).is_some(), "summary has no {k}");
    }
    if let Some(w) = obj.get_mut("wbc").and_then(|w| w.as_object_mut()) {
        for k in ["solve_us", "dynamics_us"] {
            assert!(w.remove(k).is_some(), "summary's wbc has no {k}");
        }
    }
    (v, ticks)
}

/// Solving ahead on the planner thread: re-runs are bit-identical, most ticks use the QP solved
/// ahead, most QPs are solved from the last tick's active set without clarabel, and the trial is
/// the same-tick planner's to the QP solver's accuracy (no latency).
#[test]
fn solve_ahead_is_deterministic_and_plans_like_the_same_tick_planner() {
    same_with_and_without_solving_ahead("ik_pd");
}

/// The same for the default whole-body controller, whose MPC runs open loop: its own timers are
/// the only figures that differ between runs.
#[test]
fn the_whole_body_controller_is_deterministic_with_the_planner_solving_ahead() {
    same_with_and_without_solving_ahead("wbc");
}

fn same_with_and_without_solving_ahead(kind: &str) {
    let (a, ticks) = short_trot(kind, true);
    let (b, _) = short_trot(kind, true);
    assert_eq!(a, b);
    assert_eq!(a["mpc_ticks"].as_u64(), Some(ticks));
    assert_eq!(a["fell"], serde_json::Value::Bool(false));
    let spec = a["mpc_speculative_ticks"].as_u64().expect("mpc_speculative_ticks");
    assert!(spec * 10 >= ticks * 7, "{spec} of {ticks} ticks used the QP solved ahead");
    let qps = |k: &str| a[k].as_u64().unwrap_or_else(|| panic!("{k}"));
    let (act, clar) = (qps("mpc_active_set_qps"), qps("mpc_clarabel_qps"));
    assert!(act >= 9 * clar, "{act} axis QPs from the last active set, {clar} by clarabel");
    let (local, _) = short_trot(kind, false);
    assert_eq!(local["mpc_speculative_ticks"].as_u64(), Some(0));
    let end = |v: &serde_json::Value| -> Vec<f64> {
        v["com_end"].as_array().expect("com_end").iter().map(|x| x.as_f64().expect("number")).collect()
    };
    let d = end(&a).iter().zip(end(&local)).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    eprintln!("{kind}: solve ahead vs local: {spec}/{ticks} speculative ticks, CoM end differs by {d:.2e} m");
    assert!(d < 1e-6, "CoM end differs by {d} m");
}
