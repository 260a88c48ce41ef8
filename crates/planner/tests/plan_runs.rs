//! Whole planner runs on the LIP alone (the seed's MATLAB simulations, section 8).
use quadgait_planner::{Gait, Planner, PlannerConfig};

/// A CoM acceleration on the planner's LIP during `[start, start + duration)`, s (seed section 8.4),
/// as the `plan` command applies a scenario's `[disturbance]`.
#[derive(Debug, Clone, Copy)]
struct Disturbance {
    start: f64,
    duration: f64,
    /// m/s², [x, y].
    accel: [f64; 2],
}

impl Disturbance {
    /// The acceleration at the tick time `t`, s.
    fn at(&self, t: f64) -> [f64; 2] {
        if t >= self.start && t < self.start + self.duration {
            self.accel
        } else {
            [0.0; 2]
        }
    }
}

/// Sets the disturbance's acceleration for the planner's next tick ([`Planner::set_external_accel`]).
fn disturb(p: &mut Planner, d: Option<Disturbance>) {
    if let Some(d) = d {
        p.set_external_accel(d.at(p.time()));
    }
}

struct Run {
    com_start: [f64; 3],
    com_end: [f64; 3],
    max_violation: f64,
    changed: usize,
    max_com_zmp: f64,
}

fn run(cfg: PlannerConfig) -> Run {
    run_disturbed(cfg, None)
}

fn run_disturbed(cfg: PlannerConfig, disturbance: Option<Disturbance>) -> Run {
    let ticks = (cfg.duration / cfg.mpc.dt).round() as usize;
    let mut p = Planner::new(cfg).unwrap();
    let first = p.sample(0.0).unwrap();
    let mut last = first;
    let mut max_violation: f64 = 0.0;
    let mut max_com_zmp: f64 = 0.0;
    for _ in 0..ticks {
        disturb(&mut p, disturbance);
        let r = p.tick(None).unwrap();
        max_violation = max_violation.max(r.zmp_violation);
        let d = (r.reference.com[0] - r.reference.zmp[0]).hypot(r.reference.com[1] - r.reference.zmp[1]);
        max_com_zmp = max_com_zmp.max(d);
        last = r.reference;
    }
    Run { com_start: first.com, com_end: last.com, max_violation, changed: p.changed_count(), max_com_zmp }
}

fn heading_of(r: &Run) -> f64 {
    (r.com_end[1] - r.com_start[1]).atan2(r.com_end[0] - r.com_start[0]).to_degrees()
}

#[test]
fn seed_gaits_keep_the_zmp_in_its_square_and_go_where_they_head() {
    for (gait, heading, step) in [
        (Gait::Trot, 0.0, 0.15),
        (Gait::Trot, 90.0, 0.15),
        (Gait::Trot, 45.0, 0.10),
        (Gait::Walk, 0.0, 0.10),
        (Gait::Walk, 90.0, 0.10),
        (Gait::Walk, 45.0, 0.10),
        (Gait::Trot, -135.0, 0.10),
    ] {
        let r = run(PlannerConfig::seed(gait, heading, step));
        let dist = (r.com_end[0] - r.com_start[0]).hypot(r.com_end[1] - r.com_start[1]);
        assert!(r.max_violation < 1e-5, "{gait:?} {heading}: ZMP {} m outside its square", r.max_violation);
        assert_eq!(r.changed, 0, "{gait:?} {heading}: no disturbance, nothing to re-place");
        assert!(dist > 0.5, "{gait:?} {heading}: CoM moved only {dist} m");
        let err = (heading_of(&r) - heading + 540.0).rem_euclid(360.0) - 180.0;
        assert!(err.abs() < 3.0, "{gait:?} {heading}: went along {} deg", heading_of(&r));
        assert!(r.max_com_zmp < 0.15, "{gait:?} {heading}: CoM strayed {} m from the ZMP", r.max_com_zmp);
    }
}

#[test]
fn standing_holds_the_com_still() {
    let r = run(PlannerConfig { duration: 3.0, ..PlannerConfig::seed(Gait::Stand, 0.0, 0.15) });
    for i in 0..3 {
        assert!((r.com_end[i] - r.com_start[i]).abs() < 1e-9, "{:?} -> {:?}", r.com_start, r.com_end);
    }
}

fn disturbed(accel_y: f64) -> Run {
    let mut cfg = PlannerConfig::seed(Gait::Trot, 0.0, 0.15);
    cfg.mpc.com_height = 0.56;
    cfg.length = 0.9303;
    cfg.half_width = 0.259394;
    // The fifth step starts at 0.5 + 4 * 0.8 = 3.7 s.
    run_disturbed(cfg, Some(Disturbance { start: 3.8, duration: 0.14, accel: [0.0, accel_y] }))
}

#[test]
fn seed_disturbance_finding_holds() {
    // Seed section 8.4: 0.4 m/s² along y during the fifth step needs no replacement, 0.5 m/s² does.
    let small = disturbed(0.4);
    let large = disturbed(0.5);
    assert_eq!(small.changed, 0, "0.4 m/s² re-placed feet");
    assert!(large.changed > 0, "0.5 m/s² re-placed no foot");
    assert!(small.max_violation < 1e-5 && large.max_violation < 1e-5);
    // Both keep trotting forward afterwards (each 0.8 s step moves a pair by 0.15 m, the body by 0.075 m:
    // about 1.8 m in 20 s).
    for (name, r) in [("0.4", &small), ("0.5", &large)] {
        assert!(r.com_end[0] - r.com_start[0] > 1.5, "{name}: {:?} -> {:?}", r.com_start, r.com_end);
        assert!(r.com_end[1].abs() < 0.3, "{name}: {:?}", r.com_end);
    }
}

/// Regression: footsteps the MPC had moved slightly were reset to the plan when their move started,
/// and 0.8 s later the DCM had amplified the 3 mm into an 8 cm footstep change (seen at t = 1.31 s
/// with the seed's stance and no disturbance at all).
#[test]
fn chosen_footsteps_are_kept_when_their_move_starts() {
    let mut r = disturbed(0.0);
    assert_eq!(r.changed, 0);
    r = run(PlannerConfig { duration: 6.0, ..PlannerConfig::seed(Gait::Walk, 0.0, 0.10) });
    assert_eq!(r.changed, 0);
}

#[test]
fn sampling_between_ticks_meets_the_next_tick() {
    let mut p = Planner::new(PlannerConfig { duration: 3.0, ..PlannerConfig::seed(Gait::Trot, 30.0, 0.15) }).unwrap();
    let dt = p.config().mpc.dt;
    for _ in 0..150 {
        p.tick(None).unwrap();
    }
    let end_of_tick = p.sample(p.time()).unwrap();
    let next = p.tick(None).unwrap().reference;
    for i in 0..3 {
        assert!((end_of_tick.com[i] - next.com[i]).abs() < 1e-12, "com {i}");
        assert!((end_of_tick.com_vel[i] - next.com_vel[i]).abs() < 1e-12, "com_vel {i}");
    }
    assert!((end_of_tick.zmp[0] - next.zmp[0]).abs() < 1e-12);
    assert!((p.time() - end_of_tick.t - dt).abs() < 1e-12);
}

fn shoved(max_failed_ticks: usize) -> (Planner, Result<quadgait_planner::TickReport, quadgait_planner::PlannerError>) {
    let cfg = PlannerConfig { duration: 4.0, max_failed_ticks, ..PlannerConfig::seed(Gait::Trot, 0.0, 0.15) };
    let mut p = Planner::new(cfg).unwrap();
    for _ in 0..100 {
        p.tick(None).unwrap();
    }
    // A CoM measured 0.3 m aside and running away: no ZMP in the squares can capture it.
    let far = quadgait_planner::ComState { pos: [0.5, 0.3, 0.5], vel: [0.0, 1.0, 0.0] };
    let r = p.tick(Some(&far));
    (p, r)
}

#[test]
fn an_infeasible_qp_is_reported_and_bridged_by_the_previous_solution() {
    let (p, r) = shoved(20);
    let r = r.expect("bridged by the previous solution");
    let msg = r.qp_failure.expect("the failure is reported");
    assert!(msg.contains("not solved") && msg.contains("t = 1 s"), "{msg}");
    assert_eq!(p.qp_failures(), 1);
    assert!(r.reference.com[1].is_finite());
}

#[test]
fn an_infeasible_qp_is_an_error_when_no_failure_is_allowed() {
    let (p, r) = shoved(0);
    let e = r.expect_err("error").to_string();
    assert!(e.contains("IS-MPC") && e.contains("clarabel status"), "{e}");
    assert_eq!(p.qp_failures(), 1);
}

#[test]
fn dcm_projection_plans_from_the_nearest_capturable_state_and_carries_on_from_it() {
    let run = |project: Option<f64>| {
        let mut cfg =
            PlannerConfig { duration: 4.0, max_failed_ticks: 0, ..PlannerConfig::seed(Gait::Trot, 0.0, 0.15) };
        cfg.mpc.project_dcm = project;
        let mut p = Planner::new(cfg).unwrap();
        for _ in 0..100 {
            p.tick(None).unwrap();
        }
        // 0.3 m aside and running away at 3 m/s: DCM y = 0.3 + 3 / eta ≈ 0.98 m.
        let far = quadgait_planner::ComState { pos: [0.5, 0.3, 0.5], vel: [0.0, 3.0, 0.0] };
        let r = p.tick(Some(&far));
        (p, r)
    };
    assert!(run(None).1.is_err(), "the plain QP cannot capture that state");
    let (mut p, r) = run(Some(0.005));
    let r = r.expect("projected, so solvable");
    assert!(r.qp_failure.is_none());
    assert_eq!(r.dcm_shift[0], 0.0, "x was capturable");
    assert!(r.dcm_shift[1] < -0.1, "{:?}", r.dcm_shift);
    let eta = p.eta();
    // The tick planned from the measured position and the moved velocity.
    assert!((r.reference.com[1] - 0.3).abs() < 1e-12);
    assert!((r.reference.com_vel[1] - (3.0 + eta * r.dcm_shift[1])).abs() < 1e-9);
    // The next ticks, open loop, stay feasible: at most moved back out of the margin band.
    for _ in 0..50 {
        let r = p.tick(None).unwrap();
        assert!(r.qp_failure.is_none());
        assert!(r.dcm_shift[1].abs() < 0.005 && r.zmp_violation < 1e-6, "{:?} {}", r.dcm_shift, r.zmp_violation);
    }
}

/// Solving every tick's QP ahead for the planner's own state changes nothing when the tick then
/// plans from that state (the open-loop run): the moved solution is the same QP's solution, so
/// the runs agree to rounding (both exact solutions of their active set, reached by other
/// steps), with and without a disturbance that re-places feet.
#[test]
fn solving_ahead_for_the_own_state_reproduces_the_open_loop_run() {
    for accel_y in [0.0, 0.5] {
        let mut cfg = PlannerConfig::seed(Gait::Trot, 0.0, 0.15);
        cfg.duration = 6.0;
        let disturbance = (accel_y > 0.0).then_some(Disturbance { start: 3.8, duration: 0.14, accel: [0.0, accel_y] });
        cfg.mpc.layout = quadgait_planner::QpLayout::PerAxis;
        // clarabel tight: the ticks it solves (the first, after the disturbance) agree too.
        (cfg.mpc.solver.tol_gap, cfg.mpc.solver.tol_feas) = (1e-11, 1e-11);
        let ticks = (cfg.duration / cfg.mpc.dt).round() as usize;
        let (mut plain, mut ahead) = (Planner::new(cfg.clone()).unwrap(), Planner::new(cfg).unwrap());
        let mut used = 0;
        for k in 0..ticks {
            disturb(&mut plain, disturbance);
            disturb(&mut ahead, disturbance);
            let a = plain.tick(None).unwrap();
            let b = ahead.tick(None).unwrap();
            assert!(!a.speculative);
            used += usize::from(b.speculative);
            let (ra, rb) = (&a.reference, &b.reference);
            let diff = [(&ra.com[..], &rb.com[..]), (&ra.com_vel, &rb.com_vel), (&ra.zmp, &rb.zmp)]
                .into_iter()
                .chain(ra.feet.iter().zip(&rb.feet).map(|(x, y)| (&x[..], &y[..])))
                .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
                .fold(0.0f64, f64::max);
            assert!(diff < 1e-10, "tick {k}, disturbance {accel_y}: references differ by {diff:e}");
            assert_eq!(ra.contact, rb.contact, "tick {k}");
            assert_eq!(a.changed, b.changed, "tick {k}");
            ahead.speculate();
        }
        assert!(used + 1 >= ticks, "{used} of {ticks} ticks used the QP solved ahead");
        assert_eq!(plain.changed_count(), ahead.changed_count());
        assert!(accel_y == 0.0 || ahead.changed_count() > 0, "the disturbance re-placed no feet");
    }
}

#[test]
fn seed_timing_is_the_published_constants() {
    use quadgait_planner::{TROT_STEP_TIME, TROT_SWING_TIME, WALK_STEP_TIME, WALK_SWING_TIME};
    let walk = PlannerConfig::seed(Gait::Walk, 0.0, 0.10).timing;
    assert_eq!((walk.step_time, walk.swing_time), (WALK_STEP_TIME, WALK_SWING_TIME));
    let trot = PlannerConfig::seed(Gait::Trot, 0.0, 0.15).timing;
    assert_eq!((trot.step_time, trot.swing_time), (TROT_STEP_TIME, TROT_SWING_TIME));
}

#[test]
fn external_accel_holds_until_changed_and_must_be_finite() {
    let cfg = PlannerConfig { duration: 1.0, ..PlannerConfig::seed(Gait::Stand, 0.0, 0.15) };
    let mut p = Planner::new(cfg).unwrap();
    assert_eq!(p.external_accel(), [0.0; 2]);
    p.set_external_accel([0.0, 0.5]);
    for _ in 0..3 {
        p.tick(None).unwrap();
    }
    assert_eq!(p.external_accel(), [0.0, 0.5], "kept by the ticks");
    let pushed = p.sample(p.time()).unwrap();
    assert!(pushed.com_vel[1] > 0.0, "the LIP felt the acceleration: {:?}", pushed.com_vel);
    p.set_external_accel([f64::NAN, 0.0]);
    let t = p.time();
    let e = p.tick(None).expect_err("a non-finite acceleration is refused").to_string();
    assert!(e.contains("external_accel"), "{e}");
    assert_eq!(p.time(), t, "nothing advanced");
}

/// A solver that refuses validated data is a bug (the application exits 3); an infeasible QP is
/// the plan's own failure (a trial halts, exit 1).
#[test]
fn only_solver_setup_failures_are_internal() {
    use quadgait_planner::PlannerError;
    let setup = PlannerError::Mpc(quadgait_ismpc::MpcError::Setup { reason: "bad data".into(), t: 1.0 });
    assert!(setup.is_internal());
    let infeasible = PlannerError::Mpc(quadgait_ismpc::MpcError::Solver {
        status: clarabel::solver::SolverStatus::PrimalInfeasible,
        t: 1.0,
    });
    assert!(!infeasible.is_internal());
    assert!(!PlannerError::NonFiniteMeasurement { t: 0.5 }.is_internal());
}

/// [`quadgait_planner::Recovery`] with the scenario's defaults.
fn recovery() -> quadgait_planner::Recovery {
    quadgait_planner::Recovery { dcm_error: 0.15, landing_time: 0.25, min_swing: 0.2, min_stance: 0.05 }
}

/// The seed trot pushed sideways in the LF+RH swing (6.1-6.6 s): 1 m/s² for 0.1 s on its own LIP,
/// no DCM projection, no failed tick allowed (with its 2 cm ZMP square and the next footstep
/// 0.6 s away the plan cannot capture even this). Returns the first error, the steps cut and the
/// CoM's end.
fn pushed_trot(recovery: Option<quadgait_planner::Recovery>) -> (Option<String>, usize, [f64; 3]) {
    let cfg =
        PlannerConfig { duration: 10.0, max_failed_ticks: 0, recovery, ..PlannerConfig::seed(Gait::Trot, 0.0, 0.15) };
    assert_eq!(cfg.mpc.project_dcm, None);
    let ticks = (cfg.duration / cfg.mpc.dt).round() as usize;
    let d = Disturbance { start: 6.3, duration: 0.1, accel: [0.0, 0.6] };
    let mut p = Planner::new(cfg).unwrap();
    for _ in 0..ticks {
        disturb(&mut p, Some(d));
        if let Err(e) = p.tick(None) {
            return (Some(e.to_string()), p.steps_cut(), [f64::NAN; 3]);
        }
    }
    (None, p.steps_cut(), p.sample(p.time()).unwrap().com)
}

/// Without step timing the push leaves the LIP out of the plan's reach (the QP is infeasible);
/// with it the planner cuts the step in progress, steps sooner and walks on to the end.
#[test]
fn step_timing_recovers_a_push_the_plan_cannot_capture_otherwise() {
    let (err, cut, _) = pushed_trot(None);
    let err = err.expect("the push is out of reach without step timing");
    assert!(err.contains("not solved"), "{err}");
    assert_eq!(cut, 0);
    let (err, cut, end) = pushed_trot(Some(recovery()));
    assert_eq!(err, None, "recovered");
    assert!(cut >= 1, "a step was cut");
    assert!(end[0] > 1.0 && end[1].abs() < 0.3, "walked on: {end:?}");
}

/// The measured DCM ([`Planner::observe`]) cuts the step in progress once it leaves the planned
/// one by more than `dcm_error`, and only once until the error has come back below half of it;
/// below the threshold nothing changes.
#[test]
fn a_measured_dcm_error_beyond_the_threshold_cuts_the_step_once() {
    let cfg = PlannerConfig { duration: 6.0, recovery: Some(recovery()), ..PlannerConfig::seed(Gait::Trot, 0.0, 0.15) };
    let mut plain = Planner::new(PlannerConfig { recovery: None, ..cfg.clone() }).unwrap();
    let mut p = Planner::new(cfg).unwrap();
    let eta = p.eta();
    // Up to 1.4 s (step 1 swings 1.3-1.8 s) the error is 0.1 m: no cut, the same references as
    // without recovery.
    let offset = |p: &Planner, e: f64| {
        let r = p.sample(p.time()).unwrap();
        quadgait_planner::ComState { pos: r.com, vel: [r.com_vel[0], r.com_vel[1] + eta * e, r.com_vel[2]] }
    };
    while p.time() < 1.4 - 1e-9 {
        let m = offset(&p, 0.1);
        p.observe(m);
        assert_eq!(p.tick(None).unwrap().reference, plain.tick(None).unwrap().reference);
    }
    assert_eq!(p.steps_cut(), 0);
    let before = p.footholds(10.0);
    // At 1.4 s (step 1 in its swing since 1.3 s) the error jumps to 0.2 m: cut.
    for _ in 0..20 {
        let m = offset(&p, 0.2);
        p.observe(m);
        p.tick(None).unwrap();
    }
    assert_eq!(p.steps_cut(), 1, "one cut while the error stays high");
    let after = p.footholds(10.0);
    let touchdown =
        |f: &[quadgait_planner::Foothold], step| f.iter().find(|h| h.step == Some(step)).unwrap().t_touchdown.unwrap();
    assert!((touchdown(&after, 1) - 1.65).abs() < 1e-9, "lands 0.25 s after the cut: {}", touchdown(&after, 1));
    let saved = touchdown(&before, 2) - touchdown(&after, 2);
    assert!((saved - (1.8 + 0.3 - 1.7)).abs() < 1e-9, "later steps earlier by the time saved: {saved}");
    // Back below half the threshold, then high again: a second cut.
    for e in [0.0, 0.2] {
        for _ in 0..30 {
            let m = offset(&p, e);
            p.observe(m);
            p.tick(None).unwrap();
        }
    }
    assert_eq!(p.steps_cut(), 2);
}

/// Bad recovery settings are refused, naming the setting.
#[test]
fn bad_recovery_settings_are_errors() {
    let bad = [
        quadgait_planner::Recovery { dcm_error: 0.0, ..recovery() },
        quadgait_planner::Recovery { landing_time: f64::NAN, ..recovery() },
        quadgait_planner::Recovery { min_swing: -0.1, ..recovery() },
        quadgait_planner::Recovery { min_stance: f64::INFINITY, ..recovery() },
    ];
    for (r, name) in bad.into_iter().zip(["dcm_error", "landing_time", "min_swing", "min_stance"]) {
        let cfg = PlannerConfig { recovery: Some(r), ..PlannerConfig::seed(Gait::Trot, 0.0, 0.15) };
        let e = Planner::new(cfg).err().expect("refused").to_string();
        assert!(e.contains(&format!("recovery.{name}")), "{e}");
    }
}

/// Largest distance of the plan's ZMP from the line of the two standing feet while exactly two
/// are down, over 6 s of the seed trot along `heading_deg` (the LIP alone, optionally pushed), m,
/// beyond the ZMP's own reported distance from its square, and the number of ticks whose
/// footsteps the MPC moved.
fn zmp_off_the_standing_diagonal(band: Option<f64>, heading_deg: f64, push: Option<Disturbance>) -> (f64, usize) {
    let mut cfg =
        PlannerConfig { duration: 6.0, trot_zmp_band: band, ..PlannerConfig::seed(Gait::Trot, heading_deg, 0.15) };
    // As a scenario's default `mpc.project_dcm`: a pushed LIP's DCM is moved into the feasible interval.
    cfg.mpc.project_dcm = Some(0.005);
    let ticks = (cfg.duration / cfg.mpc.dt).round() as usize;
    let mut p = Planner::new(cfg).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..ticks {
        disturb(&mut p, push);
        let report = p.tick(None).unwrap();
        let r = report.reference;
        let down: Vec<[f64; 3]> = (0..4).filter(|&l| r.contact[l]).map(|l| r.feet[l]).collect();
        if let [a, b] = down[..] {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let off = ((r.zmp[0] - a[0]) * dy - (r.zmp[1] - a[1]) * dx).abs() / dx.hypot(dy);
            // Less the ZMP's own distance from its square (a tick whose QP failed applies the
            // previous solution, which the planner reports as a violation).
            worst = worst.max(off - report.zmp_violation);
        }
    }
    (worst, p.changed_count())
}

#[test]
fn the_trot_zmp_band_keeps_the_planned_zmp_on_the_standing_feet_line() {
    for heading in [0.0, 45.0, 90.0] {
        let (seed, _) = zmp_off_the_standing_diagonal(None, heading, None);
        let (banded, _) = zmp_off_the_standing_diagonal(Some(0.003), heading, None);
        assert!(banded <= 0.003 + 1e-6, "heading {heading}: ZMP {banded} m off the diagonal with a 3 mm band");
        assert!(seed > 0.003, "heading {heading}: the seed's square alone keeps the ZMP {seed} m off, inside 3 mm");
    }
}

/// A push the MPC answers by moving its footsteps: with the band each footstep is fixed where the
/// feet put the diagonals' crossing, so the ZMP stays on the standing feet's line; the MPC's own
/// choice (the seed's rule) is up to `replace_tolerance` off it.
#[test]
fn the_trot_zmp_band_holds_when_a_push_moves_the_footsteps() {
    let push = Disturbance { start: 2.1, duration: 0.2, accel: [0.0, 0.6] };
    let (seed, seed_moved) = zmp_off_the_standing_diagonal(None, 0.0, Some(push));
    let (banded, moved) = zmp_off_the_standing_diagonal(Some(0.003), 0.0, Some(push));
    assert!(moved > 0 && seed_moved > 0, "the push must move footsteps: {moved}, {seed_moved}");
    assert!(
        banded <= 0.003 + 1e-6,
        "pushed: ZMP {banded} m off the diagonal with a 3 mm band (seed {seed}, moved {moved})"
    );
    assert!(seed > banded, "{seed} {banded}");
}

#[test]
fn the_trot_zmp_band_shrinks_the_square_by_the_diagonals_spread() {
    let seed = PlannerConfig::seed(Gait::Trot, 0.0, 0.15);
    let p = Planner::new(PlannerConfig { trot_zmp_band: Some(0.003), ..seed.clone() }).unwrap();
    // ANYmal's stance: 0.88 m long, 0.518 m wide; the diagonal's |cos| + |sin| is (0.88 + 0.518) / its length.
    let spread = (0.88 + 0.518) / 0.88f64.hypot(0.518);
    let half = 0.003 / spread;
    let c = p.zmp_center(1.0);
    assert!(p.zmp_violation(1.0, [c[0] + 0.999 * half, c[1] + 0.999 * half]) == 0.0);
    assert!(p.zmp_violation(1.0, [c[0] + 1.001 * half, c[1]]) > 0.0);
    // A band wider than the square's reach changes nothing.
    let wide = Planner::new(PlannerConfig { trot_zmp_band: Some(0.1), ..seed.clone() }).unwrap();
    assert!(wide.zmp_violation(1.0, [c[0] + 0.0099, c[1] + 0.0099]) == 0.0);
    for bad in [0.0, -0.01, f64::NAN] {
        assert!(Planner::new(PlannerConfig { trot_zmp_band: Some(bad), ..seed.clone() }).is_err(), "band {bad}");
    }
}

/// A commanded 0.25 m/s walk to the left or to the right (0.3 s steps, 0.3 m at most, ramped at
/// 0.1 m/s²), in the walk order `order` (None: by its direction).
fn lateral_walk(vy: f64, order: Option<quadgait_planner::WalkOrder>) -> Run {
    let mut cfg = PlannerConfig::seed(Gait::Walk, 0.0, 0.10);
    cfg.duration = 10.0;
    // A plan that only walks holds the walk's 0.1 m ZMP square (`gait.walk_zmp_square`).
    cfg.mpc.foot_size = 0.1;
    cfg.replace_tolerance = 0.05;
    cfg.commands = vec![quadgait_planner::CommandSegment { at: 0.0, gait: Gait::Walk, vx: 0.0, vy, yaw_rate: 0.0 }];
    cfg.gait_timing.max_step.1 = 0.3;
    cfg.gait_timing.min_step.1 = 0.3;
    cfg.max_acceleration = 0.1;
    cfg.walk_order = order;
    run(cfg)
}

/// Regression: the seed's walk order is chiral, so a fast walk to the right was not the mirror
/// image of the same walk to the left: on its own LIP the right one re-placed feet (the left one
/// none), and in DART it fell at 0.25 m/s where the left one passes. A walk to the right
/// now steps the mirrored order, and the two plans are mirror images.
#[test]
fn a_walk_to_the_right_is_the_mirror_image_of_the_walk_to_the_left() {
    let (left, right) = (lateral_walk(0.25, None), lateral_walk(-0.25, None));
    assert_eq!((left.changed, right.changed), (0, 0));
    for i in 0..2 {
        let sign = if i == 1 { -1.0 } else { 1.0 };
        assert!((right.com_end[i] - right.com_start[i] - sign * (left.com_end[i] - left.com_start[i])).abs() < 1e-9);
    }
    assert!((heading_of(&right) + 90.0).abs() < 1.0, "went along {} deg", heading_of(&right));
    // In the seed's order the right walk is another plan: it re-places feet.
    let seed = lateral_walk(-0.25, Some(quadgait_planner::WalkOrder::Seed));
    assert!(seed.changed > 0, "the seed's order to the right re-placed no foot");
}
