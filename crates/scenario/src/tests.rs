use super::*;

fn parse(text: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_str_with(text, Path::new("dir/s.toml"), &sets)
}

#[test]
fn empty_file_is_a_standing_scenario_with_defaults() {
    let s = parse("", &[]).unwrap();
    assert_eq!(s.gait.kind, GaitKind::Stand);
    assert_eq!(s.trial.duration, 20.0);
    assert_eq!(s.physics_per_tick(), 10);
    assert_eq!(s.robot.urdf, None);
}

/// The default controller is the WBC on an open-loop plan; IK + PD's default loop is closed; a set
/// `mpc.feedback` wins under either.
#[test]
fn the_mpc_feedback_default_follows_the_controller() {
    let d = parse("", &[]).unwrap();
    assert_eq!(d.control.kind, ControllerKind::Wbc);
    assert!(!d.mpc.feedback(d.control.kind));
    let ik = parse("[control]\nkind = \"ik_pd\"", &[]).unwrap();
    assert!(ik.mpc.feedback(ik.control.kind));
    for (kind, on) in [("wbc", true), ("ik_pd", false)] {
        let s = parse("", &[&format!("control.kind={kind}"), &format!("mpc.feedback={on}")]).unwrap();
        assert_eq!(s.mpc.feedback(s.control.kind), on, "{kind}");
    }
}

/// The IK's iterations per tick follow the controller (IK + PD tracks the IK's angles, the WBC
/// takes them as its posture target); a set value wins under either.
#[test]
fn the_ik_iterations_default_follows_the_controller() {
    assert_eq!(parse("", &[]).unwrap().control.ik_iterations(), 1);
    assert_eq!(parse("", &["control.kind=ik_pd"]).unwrap().control.ik_iterations(), 3);
    for kind in ["wbc", "ik_pd"] {
        let s = parse("", &[&format!("control.kind={kind}"), "control.ik_iterations=5"]).unwrap();
        assert_eq!(s.control.ik_iterations(), 5, "{kind}");
    }
    let e = parse("", &["control.ik_iterations=0"]).unwrap_err().to_string();
    assert!(e.contains("control.ik_iterations"), "{e}");
}

#[test]
fn gait_dependent_defaults_follow_the_seed() {
    let trot = parse("[gait]\nkind = \"trot\"", &[]).unwrap();
    assert_eq!((trot.gait.step_time(), trot.gait.swing_time()), (0.8, 0.5));
    assert_eq!((trot.control_horizon(), trot.prediction_horizon(), trot.beta()), (160, 320, 1e7));
    let walk = parse("[gait]\nkind = \"walk\"", &[]).unwrap();
    // step 0.5 s is the seed's; the 0.35 s swing is quadgait's (chosen on the walk headings sweep)
    assert_eq!((walk.gait.step_time(), walk.gait.swing_time()), (0.5, 0.35));
    assert_eq!((walk.control_horizon(), walk.prediction_horizon(), walk.beta()), (100, 200, 1e9));
    let set = parse("[gait]\nkind = \"walk\"\nstep_time = 0.6\n[mpc]\ncontrol_horizon = 50", &[]).unwrap();
    assert_eq!((set.gait.step_time(), set.control_horizon()), (0.6, 50));
    // The CoM-acceleration feedforward: walk on, trot off (headings sweeps), either way on request.
    assert!(walk.control.accel_feedforward(walk.gait.kind) && !trot.control.accel_feedforward(trot.gait.kind));
    let on = parse("[gait]\nkind = \"trot\"", &["control.accel_feedforward=true"]).unwrap();
    assert!(on.control.accel_feedforward(on.gait.kind));
    assert!(!trot.control.swing_from_measured && !walk.control.swing_from_measured);
    let from = parse("[gait]\nkind = \"trot\"", &["control.swing_from_measured=true"]).unwrap();
    assert!(from.control.swing_from_measured);
    // Steps are cut to the longest the gait realized at every heading: trot 0.20 m, walk 0.15 m.
    let long = ["gait.step_length=0.3"];
    let (trot, walk) =
        (parse("[gait]\nkind = \"trot\"", &long).unwrap(), parse("[gait]\nkind = \"walk\"", &long).unwrap());
    assert_eq!((trot.gait.planned_step_length(), walk.gait.planned_step_length()), (0.20, 0.15));
    assert_eq!(trot.gait.step_length, 0.3);
    let wide = parse("[gait]\nkind = \"trot\"\nmax_step_length = 0.5", &long).unwrap();
    assert_eq!(wide.gait.planned_step_length(), 0.3);
    assert_eq!(parse("[gait]\nkind = \"walk\"", &[]).unwrap().gait.planned_step_length(), 0.15);
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let e = parse("[gait]\nkind = \"trot\"\nheading_dg = 3.0\n", &[]).unwrap_err().to_string();
    assert!(e.starts_with("dir/s.toml:3:"), "{e}");
    assert!(e.contains("heading_dg"), "{e}");
    assert!(!e.contains('\n'), "one line: {e}");
}

#[test]
fn malformed_toml_names_its_line() {
    let e = parse("[robot]\ncom_height = 0.5\nlength = = 1\n", &[]).unwrap_err().to_string();
    assert!(e.starts_with("dir/s.toml:3:"), "{e}");
}

#[test]
fn unknown_gait_kind_is_refused() {
    let e = parse("[gait]\nkind = \"gallop\"\n", &[]).unwrap_err().to_string();
    assert!(e.contains("gallop"), "{e}");
}

#[test]
fn set_takes_dotted_keys_and_toml_values() {
    let s = parse(
        "[gait]\nkind = \"trot\"\n",
        &["gait.heading_deg=30", "push.force=[0.0,100.0,0.0]", "gait.kind=walk", "disturbance.accel=[0, 0.5]"],
    )
    .unwrap();
    assert_eq!(s.gait.heading_deg, 30.0);
    assert_eq!(s.push.force, [0.0, 100.0, 0.0]);
    assert_eq!(s.gait.kind, GaitKind::Walk);
    assert_eq!(s.disturbance.accel, [0.0, 0.5]);
}

#[test]
fn set_is_validated_like_the_file() {
    let e = parse("", &["gait.heading_dg=30"]).unwrap_err().to_string();
    assert!(e.contains("--set gait.heading_dg=30") && e.contains("heading_dg"), "{e}");
    let e = parse("", &["robot.com_height=-0.5"]).unwrap_err().to_string();
    assert!(e.contains("robot.com_height") && e.contains("> 0"), "{e}");
    let e = parse("", &["robot=3"]).unwrap_err().to_string();
    assert!(e.contains("--set robot=3"), "{e}");
    let e = parse("", &["no_equals_sign"]).unwrap_err().to_string();
    assert!(e.contains("KEY=VALUE"), "{e}");
}

#[test]
fn non_physical_values_are_refused_with_their_key() {
    for (text, key) in [
        ("[robot]\ncom_height = -0.5", "robot.com_height"),
        ("[gait]\nstep_time = 0.0", "gait.step_time"),
        ("[gait]\nkind = \"trot\"\nswing_time = 0.9", "gait.swing_time"),
        ("[trial]\nphysics_timestep = 0.003", "trial.physics_timestep"),
        ("[mpc]\ncontrol_horizon = 100\nprediction_horizon = 50", "mpc.prediction_horizon"),
        ("[trial]\nduration = nan", "trial.duration"),
        ("[push]\nforce = [0.0, inf, 0.0]", "push.force"),
        ("[robot]\nfoot_size = 1.0", "robot.foot_size"),
        ("[mpc]\ndcm_margin = -0.001", "mpc.dcm_margin"),
        ("[gait]\nmax_step_length = 0.0", "gait.max_step_length"),
        ("[mpc]\ntrot_zmp_band = 0.0", "mpc.trot_zmp_band"),
        ("[mpc]\ntrot_zmp_band = -inf", "mpc.trot_zmp_band"),
        ("[gait]\nwalk_zmp_square = 0.0", "gait.walk_zmp_square"),
        ("[gait]\ntrot_four_feet_square = -0.1", "gait.trot_four_feet_square"),
        ("[gait]\nkind = \"trot\"\ntrot_four_feet_square = 0.3", "gait.trot_four_feet_square"),
        ("[gait]\nwalk_zmp_square = nan", "gait.walk_zmp_square"),
        // half diagonal 0.184 m + clearance 0.01 m against the triangle's 0.188 m inradius
        ("[gait]\nkind = \"walk\"\nwalk_zmp_square = 0.26", "gait.walk_zmp_square"),
        // the seed's plans step the seed's order
        ("[gait]\nkind = \"walk\"\nwalk_order = \"mirrored\"", "gait.walk_order"),
    ] {
        let e = parse(text, &[]).unwrap_err();
        assert!(matches!(&e, ScenarioError::Invalid { key: k, .. } if k == key), "{text}: {e}");
        assert!(e.to_string().starts_with("dir/s.toml: "), "{e}");
    }
}

/// `gait.walk_order` orders a command schedule's walks: any value with one, only `auto` without;
/// an unknown order is refused.
#[test]
fn the_walk_order_is_a_command_schedules() {
    let walk = "[[command]]\nat = 0.0\ngait = \"walk\"\nvy = -0.05\n";
    for (v, want) in [("auto", WalkOrder::Auto), ("seed", WalkOrder::Seed), ("mirrored", WalkOrder::Mirrored)] {
        let s = parse(walk, &[&format!("gait.walk_order={v}")]).unwrap();
        assert_eq!(s.gait.walk_order, want);
    }
    assert_eq!(parse("", &[]).unwrap().gait.walk_order, WalkOrder::Auto);
    assert!(parse(walk, &["gait.walk_order=lateral"]).is_err());
}

#[test]
fn the_walk_and_four_feet_squares_serve_plans_of_one_gait() {
    let walk = parse("[gait]\nkind = \"walk\"", &[]).unwrap();
    assert!(walk.walks_only());
    assert_eq!(walk.zmp_square(), WALK_ZMP_SQUARE);
    assert_eq!(walk.hold_square(), None);
    let trot = parse("[gait]\nkind = \"trot\"", &[]).unwrap();
    assert_eq!(trot.zmp_square(), trot.robot.foot_size);
    assert_eq!(trot.hold_square(), Some(TROT_FOUR_FEET_SQUARE));
    // a schedule that walks, stands and then trots keeps the point foot's square
    let mixed = "[[command]]\nat = 0.0\ngait = \"walk\"\nvx = 0.05\n[[command]]\nat = 4.0\ngait = \"stand\"\n\
                 [[command]]\nat = 6.0\ngait = \"trot\"\nvx = 0.1\n";
    let mixed = parse(mixed, &[]).unwrap();
    assert!(!mixed.walks_only());
    assert_eq!((mixed.zmp_square(), mixed.hold_square()), (mixed.robot.foot_size, None));
    // a square too large for a trot-only plan is not checked against the walk's triangle
    assert!(parse("[gait]\nkind = \"trot\"\nwalk_zmp_square = 0.25", &[]).is_ok());
}

#[test]
fn relative_urdf_is_taken_from_the_scenario_folder() {
    let s = parse("[robot]\nurdf = \"../urdf/x.urdf\"", &[]).unwrap();
    assert_eq!(s.robot.urdf.as_deref(), Some(Path::new("dir/../urdf/x.urdf")));
    let s = parse("[robot]\nurdf = \"../urdf/x.urdf\"", &["gait.kind=trot"]).unwrap();
    assert_eq!(s.robot.urdf.as_deref(), Some(Path::new("dir/../urdf/x.urdf")));
    let s = parse("", &["robot.urdf=other.urdf"]).unwrap();
    assert_eq!(s.robot.urdf.as_deref(), Some(Path::new("other.urdf")));
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let e = Scenario::load(Path::new("/nonexistent/x.toml"), &[]).unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/x.toml: cannot read"), "{e}");
}

#[test]
fn command_schedule_parses_and_bad_segments_name_their_key() {
    let s = parse(
        "[[command]]\nat = 0.0\ngait = \"trot\"\nvx = 0.1\nyaw_rate_deg = 15.0\n[[command]]\nat = 9.0\ngait = \"stand\"\n",
        &[],
    )
    .unwrap();
    assert_eq!(s.commands.len(), 2);
    assert_eq!((s.commands[0].vx, s.commands[0].vy, s.commands[0].yaw_rate_deg), (0.1, 0.0, 15.0));
    assert_eq!(s.commands[1].gait, GaitKind::Stand);
    let unsorted = "[[command]]\nat = 0.0\ngait = \"trot\"\n[[command]]\nat = 0.0\ngait = \"walk\"\n";
    let e = parse(unsorted, &[]).unwrap_err().to_string();
    assert!(e.contains("command[1].at"), "{e}");
    let late = parse("[[command]]\nat = 1.0\ngait = \"trot\"\n", &[]).unwrap_err().to_string();
    assert!(late.contains("command[0].at"), "{late}");
    let gait = parse("[[command]]\nat = 0.0\ngait = \"gallop\"\n", &[]).unwrap_err().to_string();
    assert!(gait.contains("gallop"), "{gait}");
    let nan = parse("[[command]]\nat = 0.0\ngait = \"trot\"\nvx = nan\n", &[]).unwrap_err().to_string();
    assert!(nan.contains("command[0].vx"), "{nan}");
    let unknown = parse("[[command]]\nat = 0.0\ngait = \"trot\"\nspeed = 1\n", &[]).unwrap_err().to_string();
    assert!(unknown.contains("speed"), "{unknown}");
}

#[test]
fn set_reaches_into_the_command_schedule() {
    let text = "[[command]]\nat = 0.0\ngait = \"trot\"\nvx = 0.1\n[[command]]\nat = 5.0\ngait = \"stand\"\n";
    let s = parse(text, &["command[0].vx=0.05", "command[1].at=6"]).unwrap();
    assert_eq!((s.commands[0].vx, s.commands[1].at), (0.05, 6.0));
    let e = parse(text, &["command[2].vx=0.1"]).unwrap_err().to_string();
    assert!(e.contains("command[2]"), "{e}");
    let e = parse("", &["command[0].vx=0.1"]).unwrap_err().to_string();
    assert!(e.contains("not a list of tables"), "{e}");
}

/// Step timing: trot on, walk off by default (push maps), either way on request; its times and
/// thresholds are validated, naming the key.
#[test]
fn recovery_defaults_by_gait_and_its_bad_values_name_the_key() {
    let trot = parse("[gait]\nkind = \"trot\"", &[]).unwrap();
    let walk = parse("[gait]\nkind = \"walk\"", &[]).unwrap();
    assert!(trot.recovery.step_timing_for(trot.gait.kind) && !walk.recovery.step_timing_for(walk.gait.kind));
    assert_eq!(trot.recovery.resolved(trot.gait.kind).step_timing, Some(true));
    let on = parse("[gait]\nkind = \"walk\"", &["recovery.step_timing=true"]).unwrap();
    assert!(on.recovery.step_timing_for(on.gait.kind));
    for (set, key) in [
        ("recovery.dcm_error=0", "recovery.dcm_error"),
        ("recovery.dcm_error=nan", "recovery.dcm_error"),
        ("recovery.landing_time=-0.1", "recovery.landing_time"),
        ("recovery.min_swing=0", "recovery.min_swing"),
        ("recovery.min_stance=inf", "recovery.min_stance"),
    ] {
        let e = parse("[gait]\nkind = \"trot\"", &[set]).expect_err(set).to_string();
        assert!(e.contains(key), "{set}: {e}");
    }
}
