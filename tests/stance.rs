//! IK stance, balance feedforward and fall rules against hand computations.

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use quadgait::metrics::median;
use quadgait::trial::{fall_reason, flipped_knees, solve_stance, stance_targets, FallLimits, PushSpec, STANDING_POSE};
use quadgait::AppError;
use quadgait_dart::ik::{self, IkOptions};
use quadgait_dart::{BaseState, ControlTerms, Dynamics, RobotState, Sim, SimConfig, SimState};

/// The feedforward maths of quadgait-control on DART's terms.
trait Terms {
    fn terms(&self) -> (&nalgebra::SVector<f64, 18>, &[quadgait_control::Jac; 4]);
}
impl Terms for Dynamics {
    fn terms(&self) -> (&nalgebra::SVector<f64, 18>, &[quadgait_control::Jac; 4]) {
        (&self.coriolis_gravity, &self.foot_jacobians)
    }
}
impl Terms for ControlTerms {
    fn terms(&self) -> (&nalgebra::SVector<f64, 18>, &[quadgait_control::Jac; 4]) {
        (&self.coriolis_gravity, &self.foot_jacobians)
    }
}
fn contact_forces(d: &impl Terms, stance: &[bool; 4]) -> [[f64; 3]; 4] {
    let (h, j) = d.terms();
    quadgait_control::contact_forces(h, j, stance)
}
fn balance_feedforward(d: &impl Terms, stance: &[bool; 4]) -> [f64; 12] {
    let (h, j) = d.terms();
    quadgait_control::balance_feedforward(h, j, stance)
}
fn accelerating_contact_forces(d: &impl Terms, stance: &[bool; 4], bf: &[f64; 6]) -> [[f64; 3]; 4] {
    let (h, j) = d.terms();
    quadgait_control::accelerating_contact_forces(h, j, stance, bf)
}
fn accelerating_feedforward(d: &impl Terms, stance: &[bool; 4], bf: &[f64; 6]) -> [f64; 12] {
    let (h, j) = d.terms();
    quadgait_control::accelerating_feedforward(h, j, stance, bf)
}
use quadgait_control::accel_base_force;

fn urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/anymal_b.urdf")
}

fn sim() -> Sim {
    Sim::load(&urdf(), &SimConfig::default()).expect("load")
}

/// Foot sphere centre by hand from the URDF figures (base level at `base`).
fn foot_by_hand(base: [f64; 3], leg: usize, q: [f64; 3]) -> Vector3<f64> {
    let sy = if leg < 2 { 1.0 } else { -1.0 };
    let fx = if leg % 2 == 0 { 1.0 } else { -1.0 };
    let haa = Vector3::new(0.277 * fx, 0.116 * sy, 0.0);
    let hfe = Vector3::new(0.0635 * fx, 0.041 * sy, 0.0);
    let kfe = Vector3::new(0.0, 0.109 * sy, -0.25);
    let adapter = Vector3::new(0.1 * fx, -0.02 * sy, 0.0);
    let foot = Vector3::new(0.0, 0.0, -0.32125 + 0.02325);
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), q[0]);
    let ry1 = Rotation3::from_axis_angle(&Vector3::y_axis(), q[1]);
    let ry2 = Rotation3::from_axis_angle(&Vector3::y_axis(), q[2]);
    Vector3::from(base) + haa + rx * (hfe + ry1 * (kfe + ry2 * (adapter + foot)))
}

#[test]
fn default_stance_is_reached_with_level_base_and_unflipped_knees() {
    let mut s = sim();
    let sol = solve_stance(&mut s, Path::new("t.toml"), 0.50, 0.88, 0.259, 1e-6).expect("stance");
    assert!(sol.converged && sol.position_miss < 1e-6);
    let st = s.state().expect("state");
    assert!((st.com[2] - 0.50).abs() < 1e-6 && st.com[0].abs() < 1e-6 && st.com[1].abs() < 1e-6);
    assert!(st.base.tilt() < 1e-6 && st.base.rpy()[2].abs() < 1e-6);
    // Feet by hand from the solved joint angles and base position.
    let q = sol.state.joint_q;
    for leg in 0..4 {
        let p = foot_by_hand(sol.state.base.position, leg, [q[3 * leg], q[3 * leg + 1], q[3 * leg + 2]]);
        let fx = if leg % 2 == 0 { 0.44 } else { -0.44 };
        let sy = if leg < 2 { 0.259 } else { -0.259 };
        assert!((p - Vector3::new(fx, sy, 0.031)).norm() < 1e-6, "leg {leg}: {p}");
        // Knees keep the upstream signs; the colleague measured about 0.56 rad.
        assert!(q[3 * leg + 2] * STANDING_POSE[3 * leg + 2] > 0.0);
        assert!((q[3 * leg + 2].abs() - 0.56).abs() < 0.05, "knee {}", q[3 * leg + 2]);
    }
}

#[test]
fn unreachable_stance_reports_the_miss_in_mm_and_the_keys() {
    let mut s = sim();
    let e = solve_stance(&mut s, Path::new("seed.toml"), 0.56, 0.93, 0.259, 1e-6)
        .expect_err("the seed stance is out of reach with a level base");
    let AppError::Ik { miss_mm, .. } = &e else { panic!("not an IK error: {e}") };
    // The colleague measured 9-17 mm for lengths 0.88-0.93 m at CoM 0.56 m.
    assert!(*miss_mm > 5.0 && *miss_mm < 20.0, "{miss_mm}");
    let msg = e.to_string();
    for part in ["seed.toml", "IK misses the stance by", "robot.com_height 0.56", "robot.length 0.93"] {
        assert!(msg.contains(part), "{msg}");
    }
}

#[test]
fn ik_reaches_a_tilted_target_posture() {
    // General IK: a rolled and yawed base over the default footprint.
    let mut s = sim();
    let mut t = stance_targets(s.robot(), 0.48, 0.88, 0.259);
    t.base_rotation = quadgait_dart::rpy_to_rotation([0.05, 0.0, 0.1]);
    let start = RobotState {
        base: BaseState { position: [0.0, 0.0, 0.5], ..BaseState::default() },
        joint_q: STANDING_POSE,
        joint_dq: [0.0; 12],
    };
    let sol = ik::solve(&mut s, &start, &t, &IkOptions::default()).expect("ik");
    assert!(sol.converged, "{sol:?}");
    let rpy = s.state().expect("state").base.rpy();
    assert!((rpy[0] - 0.05).abs() < 1e-6 && rpy[1].abs() < 1e-6 && (rpy[2] - 0.1).abs() < 1e-6);
}

#[test]
fn contact_forces_carry_the_weight_and_cancel_sideways() {
    let mut s = sim();
    solve_stance(&mut s, Path::new("t.toml"), 0.50, 0.88, 0.259, 1e-6).expect("stance");
    let d = s.dynamics().expect("dyn");
    let m = s.robot().total_mass;
    let f = contact_forces(&d, &[true; 4]);
    let sum: Vector3<f64> = f.iter().map(|x| Vector3::from(*x)).sum();
    // Newton at rest: the feet carry m g.
    assert!((sum - Vector3::new(0.0, 0.0, m * 9.81)).norm() < 1e-6, "{sum}");
    // Symmetric stance around the CoM: each foot carries about a quarter.
    for fl in f {
        assert!((fl[2] - m * 9.81 / 4.0).abs() < 0.1 * m * 9.81 / 4.0, "{fl:?}");
    }
    // Three feet still carry the weight; the swing foot carries nothing.
    let f3 = contact_forces(&d, &[true, true, true, false]);
    let sum3: f64 = f3.iter().map(|x| x[2]).sum();
    assert!((sum3 - m * 9.81).abs() < 1e-6 && f3[3] == [0.0; 3]);
    // The feedforward balances the joint rows: h_j - J_j^T f.
    let tau = balance_feedforward(&d, &[true; 4]);
    let mut resid = d.coriolis_gravity.clone_owned();
    for (leg, fl) in f.iter().enumerate() {
        resid -= d.foot_jacobians[leg].transpose() * Vector3::from(*fl);
    }
    for i in 0..12 {
        assert!((tau[i] - resid[6 + i]).abs() < 1e-9);
    }
    for i in 0..6 {
        assert!(resid[i].abs() < 1e-6, "base row {i}: {}", resid[i]);
    }
}

#[test]
fn accelerating_contact_forces_push_the_com_at_the_asked_acceleration() {
    let mut s = sim();
    solve_stance(&mut s, Path::new("t.toml"), 0.50, 0.88, 0.259, 1e-6).expect("stance");
    // Tilt and turn the base a little so a frame mix-up (world vs base axes) would show.
    let st = s.state().expect("state");
    let base = BaseState {
        position: st.base.position,
        rotation: quadgait_dart::rpy_to_rotation([0.05, -0.04, 0.3]),
        ..BaseState::default()
    };
    s.set_state(&RobotState { base, joint_q: st.joint_q(), joint_dq: [0.0; 12] }).expect("set");
    let d = s.dynamics().expect("dyn");
    let k = s.kinematics().expect("kin");
    let m = s.robot().total_mass;
    let a = [0.6, -0.4, 0.2];
    let bf = accel_base_force(&k.task_jacobian, m, a);
    let f = accelerating_contact_forces(&d, &[true; 4], &bf);
    let c = Vector3::from(k.com);
    let sum: Vector3<f64> = f.iter().map(|x| Vector3::from(*x)).sum();
    // Newton: the feet carry m g and push the CoM at a.
    let want = m * Vector3::new(a[0], a[1], a[2] + 9.81);
    assert!((sum - want).norm() < 1e-6 * want.norm(), "{sum} vs {want}");
    // Euler about the CoM (robot at rest, no angular momentum asked): the forces' moment is zero.
    let moment: Vector3<f64> =
        f.iter().zip(k.feet).map(|(fl, p)| (Vector3::from(p) - c).cross(&Vector3::from(*fl))).sum();
    assert!(moment.norm() < 1e-6 * m * 9.81, "moment about the CoM {moment}");
    // No acceleration asked: the static balance, bit for bit.
    assert_eq!(accelerating_contact_forces(&d, &[true; 4], &[0.0; 6]), contact_forces(&d, &[true; 4]));
    assert_eq!(accelerating_feedforward(&d, &[true; 4], &[0.0; 6]), balance_feedforward(&d, &[true; 4]));
    // Pushing forward changes the joints' feedforward (the stance legs do the work).
    let tau = accelerating_feedforward(&d, &[true; 4], &bf);
    let tau0 = balance_feedforward(&d, &[true; 4]);
    assert!(tau.iter().zip(tau0).any(|(x, y)| (x - y).abs() > 0.5), "{tau:?} vs {tau0:?}");
}

fn state_at(z: f64, rpy: [f64; 3], others: Vec<String>) -> SimState {
    let mut s = sim();
    s.set_state(&RobotState {
        base: BaseState {
            position: [0.0, 0.0, z],
            rotation: quadgait_dart::rpy_to_rotation(rpy),
            ..BaseState::default()
        },
        joint_q: STANDING_POSE,
        joint_dq: [0.0; 12],
    })
    .expect("set");
    let mut st = s.state().expect("state");
    st.other_contacts = others;
    st
}

#[test]
fn fall_rules_fire_on_height_tilt_and_body_contact() {
    let lim = FallLimits { min_base_height: 0.25, max_tilt_deg: 30.0 };
    let flat = quadgait_terrain::Ground::flat();
    assert_eq!(fall_reason(&state_at(0.5, [0.0; 3], vec![]), &lim, &flat), None);
    let low = fall_reason(&state_at(0.2, [0.0; 3], vec![]), &lim, &flat).expect("low");
    assert!(low.contains("fall.min_base_height"), "{low}");
    let d31 = 31f64.to_radians();
    assert!(fall_reason(&state_at(0.5, [d31, 0.0, 0.0], vec![]), &lim, &flat).is_some());
    assert!(fall_reason(&state_at(0.5, [0.0, -d31, 0.0], vec![]), &lim, &flat).is_some());
    // Yaw is not a fall.
    assert_eq!(fall_reason(&state_at(0.5, [0.0, 0.0, 1.5], vec![]), &lim, &flat), None);
    let knee = fall_reason(&state_at(0.5, [0.0; 3], vec!["LF_SHANK".into()]), &lim, &flat).expect("contact");
    assert!(knee.contains("LF_SHANK"), "{knee}");
    // Over a 10 deg slope the height counts from the ground under the base: 0.5 m up at x = 0
    // stands, the same z over ground 0.3 m higher (x = 1.70 m on the slope) has fallen.
    let slope = quadgait_terrain::Ground::new(&quadgait_terrain::Terrain {
        kind: quadgait_terrain::TerrainKind::Slope,
        slope_deg: 10.0,
        ..Default::default()
    });
    assert_eq!(fall_reason(&state_at(0.5, [0.0; 3], vec![]), &lim, &slope), None);
    let mut up = state_at(0.5, [0.0; 3], vec![]);
    up.base.position[0] = 1.70;
    assert!(fall_reason(&up, &lim, &slope).expect("over the slope").contains("min_base_height"));
}

#[test]
fn flipped_knees_are_named() {
    assert!(flipped_knees(&STANDING_POSE).is_empty());
    let mut q = STANDING_POSE;
    q[5] = -0.3; // LH_KFE
    let f = flipped_knees(&q);
    assert_eq!(f.len(), 1);
    assert!(f[0].starts_with("LH_KFE"));
}

#[test]
fn push_window_and_median() {
    let p = PushSpec { start: 2.0, duration: 0.25, force: [0.0, 900.0, 0.0] };
    assert_eq!(p.at(1.999), [0.0; 3]);
    assert_eq!(p.at(2.0), [0.0, 900.0, 0.0]);
    assert_eq!(p.at(2.249), [0.0, 900.0, 0.0]);
    assert_eq!(p.at(2.25), [0.0; 3]);
    assert_eq!(PushSpec::default().at(0.0), [0.0; 3]);
    assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    assert_eq!(median(&[]), 0.0);
}

fn pushed_stand(friction: f64) -> quadgait::trial::LoopOutcome {
    use quadgait::trial::{run, StandController, TrialConfig};
    use quadgait_control::Gains;
    let cfg = TrialConfig {
        duration: 0.5,
        mpc_timestep: 0.01,
        sim: SimConfig { friction, ..SimConfig::default() },
        gains: Gains { kp: 300.0, kd: 10.0 },
        push: PushSpec { start: 0.0, duration: 10.0, force: [0.0, 50.0, 0.0] },
        fall: FallLimits { min_base_height: 0.25, max_tilt_deg: 30.0 },
        sensing: Default::default(),
        ground: quadgait_terrain::Ground::flat(),
        plant: Default::default(),
    };
    let mut s = Sim::load(&urdf(), &cfg.sim).expect("load");
    let sol = solve_stance(&mut s, Path::new("t.toml"), 0.50, 0.88, 0.259, 1e-6).expect("stance");
    s.set_state(&sol.state).expect("set");
    let mut c = StandController::new(sol.state.joint_q);
    run(&mut s, &mut c, &cfg).expect("run")
}

#[test]
fn friction_coefficient_reaches_the_contacts() {
    // 50 N sideways for 0.5 s: without friction nothing holds the robot, so
    // the CoM slides y = (F/m) t^2 / 2 = 0.205 m; with mu = 1 it stays.
    let m = 30.475;
    let want = 0.5 * 50.0 / m * 0.25;
    let slide = pushed_stand(0.0);
    let dy = slide.figures.com_end[1] - slide.figures.com_start[1];
    assert!((dy - want).abs() < 0.15 * want, "{dy} vs {want}");
    assert!(slide.figures.max_foot_slip_m > 0.1);
    let hold = pushed_stand(1.0);
    let dy = hold.figures.com_end[1] - hold.figures.com_start[1];
    assert!(dy.abs() < 0.02, "{dy}");
    assert!(hold.figures.max_foot_slip_m < 2e-3);
    assert!(!hold.figures.fell);
    // One row per 10 ms plus the last: 50 + 1; one pose frame each.
    assert_eq!(hold.rows.len(), 51);
    assert_eq!(hold.frames.len(), 51);
}

/// The IK hands back the task Jacobian at the configuration it returns (so the walking loop
/// need not read the dynamics again): equal to 1e-12 to DART's Jacobians in `dynamics()` read on
/// the Sim the IK leaves at its solution and at `sol.state` in another Sim (the base pose goes
/// through a rotation matrix there; the previous iterate would differ by a Newton step), and it
/// maps a joint rate onto the foot velocity DART reports.
#[test]
fn ik_solution_carries_the_task_jacobian_at_its_state() {
    let mut s = sim();
    let mut t = stance_targets(s.robot(), 0.47, 0.88, 0.259);
    t.base_rotation = quadgait_dart::rpy_to_rotation([0.0, 0.04, -0.2]);
    t.feet[0][2] += 0.05; // LF in the air
    let start = RobotState {
        base: BaseState { position: [0.0, 0.0, 0.5], ..BaseState::default() },
        joint_q: STANDING_POSE,
        joint_dq: [0.0; 12],
    };
    let sol = ik::solve(&mut s, &start, &t, &IkOptions::default()).expect("ik");
    assert!(sol.converged && sol.iterations > 0, "{sol:?}");
    let j = &sol.task_jacobian;
    let here = s.dynamics().expect("dynamics at the solution");
    let mut other = sim();
    other.set_state(&sol.state).expect("set");
    let there = other.dynamics().expect("dynamics");
    // The shim builds the CoM and foot rows itself: DART's own (`dynamics`) to rounding.
    for d in [&here, &there] {
        let mut want = nalgebra::SMatrix::<f64, 18, 18>::zeros();
        want.fixed_rows_mut::<3>(0).copy_from(&d.com_jacobian);
        want.fixed_rows_mut::<3>(3).copy_from(&d.base_angular_jacobian);
        for leg in 0..4 {
            want.fixed_rows_mut::<3>(6 + 3 * leg).copy_from(&d.foot_jacobians[leg]);
        }
        assert!((j - want).amax() < 1e-12, "{}", (j - want).amax());
    }
    // LF's knee at 1 rad/s: the LF rows give DART's foot velocity, the other feet stay still.
    let mut moving = sol.state;
    moving.joint_dq[2] = 1.0;
    other.set_state(&moving).expect("set moving");
    let st = other.state().expect("state");
    let v = nalgebra::SVector::<f64, 18>::from_column_slice(&st.v);
    let xd = j * v;
    for leg in 0..4 {
        let got = Vector3::new(xd[6 + 3 * leg], xd[7 + 3 * leg], xd[8 + 3 * leg]);
        assert!((got - Vector3::from(st.feet_vel[leg])).norm() < 1e-9, "leg {leg}: {got}");
    }
    assert!(Vector3::from(st.feet_vel[0]).norm() > 0.1);
}
