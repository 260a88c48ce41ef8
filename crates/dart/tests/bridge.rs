//! The DART bridge against independent computations: URDF figures, forward
//! kinematics by hand, free-fall closed form, mass, gravity terms, Jacobians
//! by finite differences, and the error paths.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use quadgait_dart::{joint_names, Robot};
use quadgait_dart::{rpy_to_rotation, BaseState, SimState, NDOF};
use quadgait_dart::{Collision, DartError, RobotState, Sim, SimConfig};
use quadgait_dart::{GroundBox, PlantSpec};

fn urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/anymal_b.urdf")
}

/// Upstream standing pose from anymal_b_figures.toml, quadgait order.
const STAND: [f64; 12] = [
    -0.1, 0.7, -1.0, // LF
    -0.1, -0.7, 1.0, // LH
    0.1, 0.7, -1.0, // RF
    0.1, -0.7, 1.0, // RH
];

fn sim(cfg: &SimConfig) -> Sim {
    match Sim::load(&urdf(), cfg) {
        Ok(s) => s,
        Err(e) => panic!("load failed: {e}"),
    }
}

#[test]
fn urdf_matches_the_figures() {
    let r = Robot::load(&urdf()).expect("urdf");
    // 16.793507758 + 4 (1.42462064 + 1.634976467 + 0.207204302 + 0.140170767 + 0.001) + 0.05 + 1e-6
    let leg = 1.42462064 + 1.634976467 + 0.207204302 + 0.140170767 + 0.001;
    let expected = 16.793507758 + 4.0 * leg + 0.05 + 1e-6;
    assert!((r.total_mass - expected).abs() < 1e-9, "{}", r.total_mass);
    assert!((r.total_mass - 30.475).abs() < 1e-3);
    assert_eq!(r.joints.len(), 12);
    for j in &r.joints {
        let want = if j.name.ends_with("HAA") { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        assert_eq!(j.axis, want, "{}", j.name);
        assert_eq!((j.lower, j.upper), (-9.42, 9.42), "{}", j.name);
        assert_eq!(j.effort, 80.0, "{}", j.name);
        assert_eq!(j.velocity, 15.0, "{}", j.name);
    }
    assert_eq!(r.foot_radius, 0.031);
    for off in r.foot_offsets {
        assert_eq!(off, [0.0, 0.0, 0.02325]);
    }
    // 22 joints in the file: 12 revolute + 10 fixed.
    let raw = urdf_rs::read_file(urdf()).expect("urdf-rs");
    assert_eq!(raw.joints.len(), 22);
    let revolute = raw.joints.iter().filter(|j| j.joint_type == urdf_rs::JointType::Revolute).count();
    assert_eq!(revolute, 12);
    assert!(r.links.iter().all(|l| l.link != "base" || l.shapes.len() == 8));
}

#[test]
fn joint_names_are_looked_up_by_name() {
    let s = sim(&SimConfig::default());
    let names = s.joint_names();
    assert_eq!(names.len(), 12);
    let ours = joint_names();
    let perm = s.dof_permutation();
    for (i, n) in ours.iter().enumerate() {
        assert_eq!(&names[perm[6 + i] - 6], n);
    }
}

/// Foot sphere centre of `leg` by hand from the URDF figures: chain of
/// joint origins (translations only, rpy = 0) and rotations about the axes.
fn foot_by_hand(base: [f64; 3], leg: usize, q: [f64; 3]) -> Vector3<f64> {
    let sx = if leg < 2 { 1.0 } else { -1.0 }; // left: +y
    let fx = if leg % 2 == 0 { 1.0 } else { -1.0 }; // front: +x
    let haa = Vector3::new(0.277 * fx, 0.116 * sx, 0.0);
    let hfe = Vector3::new(0.0635 * fx, 0.041 * sx, 0.0);
    let kfe = Vector3::new(0.0, 0.109 * sx, -0.25);
    let adapter = Vector3::new(0.1 * fx, -0.02 * sx, 0.0);
    let foot = Vector3::new(0.0, 0.0, -0.32125 + 0.02325);
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), q[0]);
    let ry1 = Rotation3::from_axis_angle(&Vector3::y_axis(), q[1]);
    let ry2 = Rotation3::from_axis_angle(&Vector3::y_axis(), q[2]);
    Vector3::from(base) + haa + rx * (hfe + ry1 * (kfe + ry2 * (adapter + foot)))
}

fn standing_state(z: f64) -> RobotState {
    RobotState {
        base: BaseState { position: [0.1, -0.2, z], ..BaseState::default() },
        joint_q: STAND,
        joint_dq: [0.0; 12],
    }
}

#[test]
fn feet_match_forward_kinematics_by_hand() {
    let mut s = sim(&SimConfig::default());
    s.set_state(&standing_state(0.4792)).expect("set");
    let st = s.state().expect("state");
    for leg in 0..4 {
        let q = [STAND[3 * leg], STAND[3 * leg + 1], STAND[3 * leg + 2]];
        let want = foot_by_hand([0.1, -0.2, 0.4792], leg, q);
        let got = Vector3::from(st.feet[leg]);
        assert!((got - want).norm() < 1e-9, "leg {leg}: {got} vs {want}");
    }
    assert_eq!(st.joint_q(), STAND);
    assert!((st.base.position[2] - 0.4792).abs() < 1e-12);
}

#[test]
fn set_state_round_trips_a_rotated_moving_base() {
    let mut s = sim(&SimConfig::default());
    let rot = rpy_to_rotation([0.1, -0.2, 0.7]);
    let mut st = standing_state(1.0);
    st.base.rotation = rot;
    st.base.lin_vel = [0.3, -0.1, 0.2];
    st.base.ang_vel = [0.05, 0.4, -0.2];
    st.joint_dq = std::array::from_fn(|i| 0.1 * i as f64 - 0.5);
    s.set_state(&st).expect("set");
    let got = s.state().expect("state");
    for i in 0..3 {
        for j in 0..3 {
            assert!((got.base.rotation[i][j] - rot[i][j]).abs() < 1e-12);
        }
        assert!((got.base.lin_vel[i] - st.base.lin_vel[i]).abs() < 1e-12);
        assert!((got.base.ang_vel[i] - st.base.ang_vel[i]).abs() < 1e-12);
    }
    assert_eq!(got.joint_dq(), st.joint_dq);
    let rpy = got.base.rpy();
    assert!((rpy[0] - 0.1).abs() < 1e-12 && (rpy[1] + 0.2).abs() < 1e-12 && (rpy[2] - 0.7).abs() < 1e-12);
}

#[test]
fn mass_matrix_and_gravity_match_the_total_mass() {
    let mut s = sim(&SimConfig::default());
    s.set_state(&standing_state(0.6)).expect("set");
    let d = s.dynamics().expect("dyn");
    let m = s.robot().total_mass;
    // Translational block of a free base in base coordinates is m I.
    for i in 0..3 {
        for j in 0..3 {
            let want = if i == j { m } else { 0.0 };
            assert!((d.mass_matrix[(3 + i, 3 + j)] - want).abs() < 1e-9);
        }
    }
    // At rest, level base: the base linear rows of h are the weight m g up.
    assert!((d.coriolis_gravity[5] - m * 9.81).abs() < 1e-9);
    assert!(d.coriolis_gravity[3].abs() < 1e-9 && d.coriolis_gravity[4].abs() < 1e-9);
    // M symmetric.
    assert!((d.mass_matrix - d.mass_matrix.transpose()).norm() < 1e-9);
}

#[test]
fn jacobians_match_finite_differences() {
    let mut s = sim(&SimConfig::default());
    let mut st = standing_state(0.5);
    st.base.rotation = rpy_to_rotation([0.05, 0.1, 0.3]);
    s.set_state(&st).expect("set");
    let s0 = s.state().expect("state");
    let d = s.dynamics().expect("dyn");
    let dir: [f64; NDOF] = std::array::from_fn(|i| ((i * 7 % 5) as f64 - 2.0) * 0.3);
    let eps = 1e-6;
    let step: [f64; NDOF] = std::array::from_fn(|i| dir[i] * eps);
    s.integrate_positions(&step).expect("integrate");
    let s1 = s.state().expect("state");
    let dv = nalgebra::SVector::<f64, NDOF>::from_column_slice(&dir);
    for leg in 0..4 {
        let fd = (Vector3::from(s1.feet[leg]) - Vector3::from(s0.feet[leg])) / eps;
        let jv = d.foot_jacobians[leg] * dv;
        assert!((fd - jv).norm() < 1e-4, "leg {leg}: {fd} vs {jv}");
    }
    let fd = (Vector3::from(s1.com) - Vector3::from(s0.com)) / eps;
    assert!((fd - d.com_jacobian * dv).norm() < 1e-4);
}

#[test]
fn free_fall_follows_semi_implicit_euler() {
    let mut s = sim(&SimConfig::default());
    s.set_state(&standing_state(3.0)).expect("set");
    let n = 100u32;
    s.step(n).expect("step");
    let st = s.state().expect("state");
    // v_k = -g k dt, z_n = z_0 - g dt^2 n (n + 1) / 2
    let dt = 1e-3;
    let drop = 9.81 * dt * dt * f64::from(n) * f64::from(n + 1) / 2.0;
    assert!((3.0 - st.base.position[2] - drop).abs() < 1e-9, "{}", st.base.position[2]);
    assert!((st.time - 0.1).abs() < 1e-12);
    assert!(st.other_contacts.is_empty() && st.foot_contact == [false; 4]);
    assert_eq!(s.step_count(), 100);
    assert!(s.physics_wall_s() > 0.0);
    // One thread: its CPU time inside the steps is at most their wall time, here estimated from
    // 15 of the 100 steps (the first, cold one among them).
    assert!(s.physics_cpu_s() > 0.0 && s.physics_cpu_s() <= 1.5 * s.physics_wall_s() + 1e-3);
}

#[test]
fn base_force_pushes_the_com() {
    // Push up with exactly m g plus 10 N sideways: the CoM (joints free, no
    // torque, no contact) accelerates at 10/m m/s^2 sideways and not vertically.
    let mut s = sim(&SimConfig::default());
    s.set_state(&standing_state(3.0)).expect("set");
    let m = s.robot().total_mass;
    s.set_base_force([0.0, 10.0, m * 9.81]).expect("force");
    let c0 = s.state().expect("s").com;
    s.step(200).expect("step");
    let c1 = s.state().expect("s").com;
    // semi-implicit Euler: y_n = a dt^2 n (n + 1) / 2
    let want_y = 10.0 / m * 1e-6 * 200.0 * 201.0 / 2.0;
    let got_y = c1[1] - c0[1];
    assert!((got_y - want_y).abs() < 1e-3 * want_y, "{got_y} vs {want_y}");
    // Without the force the CoM would drop g t^2 / 2 = 196 mm; the legs swing
    // under gravity relative to the held base, and the step's discretisation
    // of that motion moves the CoM by some 50 um.
    assert!((c1[2] - c0[2]).abs() < 1e-4, "{}", c1[2] - c0[2]);
}

#[test]
fn torques_are_clamped_to_the_effort_limit() {
    let mut s = sim(&SimConfig::default());
    let tau: [f64; 12] = std::array::from_fn(|i| if i % 2 == 0 { 500.0 } else { -30.0 });
    let got = s.set_joint_torques(&tau).expect("tau");
    for i in 0..12 {
        let want = if i % 2 == 0 { 80.0 } else { -30.0 };
        assert_eq!(got[i], want);
    }
    assert!(s.set_joint_torques(&[f64::NAN; 12]).is_err());
}

#[test]
fn body_poses_cover_every_link() {
    let mut s = sim(&SimConfig::default());
    s.set_state(&standing_state(0.4792)).expect("set");
    let poses = s.body_poses();
    assert_eq!(poses.len(), s.robot().links.len());
    let base = poses.iter().find(|(n, _)| n == "base").expect("base");
    assert_eq!(base.1[3], 0.1);
    assert_eq!(base.1[7], -0.2);
    assert_eq!(base.1[11], 0.4792);
    assert_eq!(base.1[15], 1.0);
}

#[test]
fn every_collision_detector_loads() {
    for c in [Collision::Ode, Collision::Bullet, Collision::Fcl, Collision::Dart] {
        let mut s = sim(&SimConfig { collision: c, ..SimConfig::default() });
        s.set_state(&standing_state(0.4792)).expect("set");
        s.step(5).expect("step");
    }
}

#[test]
fn missing_urdf_is_an_error_naming_the_file() {
    let p = Path::new("/nonexistent/robot.urdf");
    match Sim::load(p, &SimConfig::default()) {
        Err(e) => assert!(e.to_string().contains("/nonexistent/robot.urdf"), "{e}"),
        Ok(_) => panic!("loaded a missing file"),
    }
}

#[test]
fn bad_urdf_text_is_an_error_not_a_crash() {
    let p = Path::new("bad.urdf");
    assert!(matches!(
        Robot::from_text(p, "<robot name='x'><link".to_string()),
        Err(quadgait_robot::RobotError::Urdf { .. })
    ));
    // Hand DART text that it cannot parse, bypassing urdf-rs.
    let mut r = Robot::load(&urdf()).expect("urdf");
    r.urdf_text = "this is not xml".to_string();
    match Sim::from_robot(r, &SimConfig::default()) {
        Err(DartError::Dart { .. }) => {}
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("DART accepted garbage"),
    }
}

#[test]
fn bad_config_and_state_are_errors() {
    let bad = SimConfig { timestep: -1.0, ..SimConfig::default() };
    assert!(Sim::load(&urdf(), &bad).is_err());
    let mut s = sim(&SimConfig::default());
    let mut st = standing_state(0.5);
    st.base.rotation[0][0] = 2.0;
    assert!(matches!(s.set_state(&st), Err(DartError::Dart { .. })));
    st = standing_state(0.5);
    st.joint_q[3] = f64::NAN;
    assert!(s.set_state(&st).is_err());
    assert!(s.set_base_force([f64::INFINITY, 0.0, 0.0]).is_err());
}

/// Regression: worlds built, stepped on the ground and dropped in parallel
/// threads aborted the process with ODE's "aabbBound >= dMinIntExact"
/// assertion (ODE keeps process-wide state); the shim now serializes them.
#[test]
fn parallel_worlds_do_not_trip_odes_aabb_assertion() {
    let handles: Vec<_> = (0..4)
        .map(|_| {
            std::thread::spawn(|| {
                let mut falls = 0.0;
                for _ in 0..6 {
                    let mut s = sim(&SimConfig::default());
                    s.set_state(&standing_state(0.52)).expect("set");
                    s.step(60).expect("step");
                    falls += s.state().expect("state").base.position[2];
                }
                falls
            })
        })
        .collect();
    for h in handles {
        let z = h.join().expect("thread");
        assert!(z.is_finite() && z > 0.0);
    }
}

/// The per-step read (`control_terms`: h and the foot Jacobians, no mass matrix) must give the
/// values of the full `dynamics()` read (DART's `getLinearJacobian`; the shim walks each foot's
/// chain itself, so to rounding), at a rotated, moving state (h then has Coriolis terms), and
/// its Jacobians must map v onto the measured foot velocities (ṗ = J v).
#[test]
fn control_terms_equal_the_full_dynamics_read() {
    let mut s = sim(&SimConfig::default());
    let mut st = standing_state(0.55);
    st.base.rotation = rpy_to_rotation([0.08, -0.12, 0.4]);
    st.base.lin_vel = [0.2, -0.1, 0.05];
    st.base.ang_vel = [0.3, -0.2, 0.1];
    st.joint_dq = std::array::from_fn(|i| 0.2 * (i as f64) - 1.1);
    s.set_state(&st).expect("set");
    let full = s.dynamics().expect("dyn");
    let c = s.control_terms().expect("control");
    assert_eq!(c.coriolis_gravity, full.coriolis_gravity);
    for leg in 0..4 {
        let diff = (c.foot_jacobians[leg] - full.foot_jacobians[leg]).abs().max();
        assert!(diff < 1e-12, "leg {leg}: {diff:e}");
        // Not all zero: the base and the leg's own three joints move the foot.
        assert!(c.foot_jacobians[leg].abs().max() > 0.1, "leg {leg}");
    }
    // Not a trivial h: moving, so it is not the gravity of the resting robot.
    let mut still = st;
    still.joint_dq = [0.0; 12];
    still.base.lin_vel = [0.0; 3];
    still.base.ang_vel = [0.0; 3];
    s.set_state(&still).expect("set rest");
    let rest = s.control_terms().expect("control rest");
    assert!((rest.coriolis_gravity - c.coriolis_gravity).norm() > 1e-3);
    // ṗ_foot = J v against DART's own point velocities.
    s.set_state(&st).expect("set again");
    let now = s.state().expect("state");
    let c = s.control_terms().expect("control again");
    let v = nalgebra::SVector::<f64, NDOF>::from_column_slice(&now.v);
    for leg in 0..4 {
        let jv = c.foot_jacobians[leg] * v;
        assert!((jv - Vector3::from(now.feet_vel[leg])).norm() < 1e-9, "leg {leg}: {jv}");
    }
}

fn random_state(seed: u64) -> RobotState {
    let mut x = seed;
    let mut next = move || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let rpy = [0.3 * next(), 0.3 * next(), 3.0 * next()];
    let position = [next(), next(), 0.6 + 0.1 * next()];
    let lin_vel = [next(), next(), next()];
    let ang_vel = [next(), next(), next()];
    let joint_q: [f64; 12] = std::array::from_fn(|i| STAND[i] + 0.4 * next());
    let joint_dq: [f64; 12] = std::array::from_fn(|_| 2.0 * next());
    RobotState { base: BaseState { position, rotation: rpy_to_rotation(rpy), lin_vel, ang_vel }, joint_q, joint_dq }
}

/// The IK's one kinematics read (`kinematics`: no mass matrix, no h; CoM, CoM and foot Jacobians
/// computed by the shim) must give the values of `state()` and of DART's own Jacobians in
/// `dynamics()` (to 1e-12) at a random rotated, moving configuration, and its task Jacobian must
/// map v onto the task velocities DART reports (ċ, ω, ṗ_feet).
#[test]
fn kinematics_equal_the_state_and_dynamics_reads() {
    let mut s = sim(&SimConfig::default());
    for seed in [1u64, 7, 2026] {
        let rs = random_state(seed);
        s.set_state(&rs).expect("set");
        let st = s.state().expect("state");
        let d = s.dynamics().expect("dynamics");
        let k = s.kinematics().expect("kinematics");
        assert_eq!(k.q, st.q, "seed {seed}");
        assert_eq!(k.joint_q(), st.joint_q());
        assert_eq!(k.base_position, st.base.position);
        assert_eq!(k.base_rotation, st.base.rotation);
        let com_diff = k.com.iter().zip(&st.com).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(com_diff < 1e-12, "seed {seed} CoM: {com_diff:e}");
        assert_eq!(k.feet, st.feet);
        let j = &k.task_jacobian;
        let diff = (j.fixed_rows::<3>(0) - d.com_jacobian).amax();
        assert!(diff < 1e-12 && d.com_jacobian.amax() > 0.1, "seed {seed} CoM Jacobian: {diff:e}");
        assert_eq!(j.fixed_rows::<3>(3).into_owned(), d.base_angular_jacobian, "seed {seed}");
        for leg in 0..4 {
            let diff = (j.fixed_rows::<3>(6 + 3 * leg) - d.foot_jacobians[leg]).amax();
            assert!(diff < 1e-12, "seed {seed} leg {leg}: {diff:e}");
        }
        // ẋ = J v against the state read's velocities (from DART's body velocities, not the
        // Jacobian code).
        let v = nalgebra::SVector::<f64, NDOF>::from_column_slice(&st.v);
        let xd = j * v;
        let mut want = nalgebra::SVector::<f64, NDOF>::zeros();
        for i in 0..3 {
            want[i] = st.com_vel[i];
            want[3 + i] = st.base.ang_vel[i];
            for leg in 0..4 {
                want[6 + 3 * leg + i] = st.feet_vel[leg][i];
            }
        }
        assert!((xd - want).amax() < 1e-9, "seed {seed}: {}", (xd - want).amax());
        // The pose really is the random one, not a default.
        assert!((Vector3::from(k.base_position) - Vector3::from(rs.base.position)).norm() < 1e-12);
    }
}

/// The per-step reads at random rotated, moving configurations: the shim's own foot Jacobians
/// (chain walk) against DART's `getLinearJacobian` (the full dynamics read), and the state read
/// without the CoM against the full one (the same but for the CoM, which it leaves NaN).
#[test]
fn per_step_reads_match_dart_at_random_states() {
    let mut s = sim(&SimConfig::default());
    for seed in [3u64, 11, 99] {
        s.set_state(&random_state(seed)).expect("set");
        let c = s.control_terms().expect("control");
        // DART's own getLinearJacobian (the full dynamics read).
        let d = s.dynamics().expect("dynamics");
        for leg in 0..4 {
            let diff = (c.foot_jacobians[leg] - d.foot_jacobians[leg]).amax();
            assert!(diff < 1e-12, "seed {seed} leg {leg}: {diff:e}");
        }
        let full = s.state().expect("state");
        let lite = s.state_without_com().expect("state without CoM");
        assert!(lite.com.iter().chain(&lite.com_vel).all(|v| v.is_nan()));
        assert!(full.com.iter().chain(&full.com_vel).all(|v| v.is_finite()));
        let same = SimState { com: full.com, com_vel: full.com_vel, ..lite.clone() };
        assert_eq!(same, full, "seed {seed}");
    }
}

/// The URDF plant and one with a payload and scaled masses (the dynamics tests' plants).
fn two_plants() -> [PlantSpec; 2] {
    [
        PlantSpec::default(),
        PlantSpec { payload_mass: 7.0, payload_offset: [0.1, 0.05, -0.02], mass_scale: 1.1, ..PlantSpec::default() },
    ]
}

/// The shim's mass matrix (composite rigid bodies) is DART's `getMassMatrix` to rounding
/// (1e-12 relative to its largest entry) at random rotated, moving states, for the URDF plant and
/// for one with a payload and scaled masses.
#[test]
fn mass_matrix_is_darts_to_rounding() {
    let mut s = sim(&SimConfig::default());
    let plants = two_plants();
    for plant in &plants {
        s.apply_plant(plant).expect("plant");
        for seed in [5u64, 17, 123, 4242] {
            s.set_state(&random_state(seed)).expect("set");
            let ours = s.dynamics().expect("dynamics").mass_matrix;
            let dart = s.dart_mass_matrix();
            let diff = (ours - dart).amax();
            assert!(diff <= 1e-12 * dart.amax(), "seed {seed}: |M - M_dart| = {diff:e}");
            assert_eq!(ours, ours.transpose(), "seed {seed}: not symmetric");
            assert!(ours.amax() > 1.0 && ours[(6, 6)] > 0.0, "seed {seed}: not a mass matrix");
        }
    }
}

/// The state's CoM and CoM velocity (the shim's one pass) are DART's `getCOM` and
/// `getCOMLinearVelocity` bit for bit at random rotated, moving states, with and without a
/// payload and scaled masses.
#[test]
fn com_and_velocity_are_darts_bit_for_bit() {
    let mut s = sim(&SimConfig::default());
    let plants = two_plants();
    for plant in &plants {
        s.apply_plant(plant).expect("plant");
        for seed in [4u64, 23, 777] {
            s.set_state(&random_state(seed)).expect("set");
            let st = s.state().expect("state");
            let (com, vel) = s.dart_com();
            assert_eq!(st.com, com, "seed {seed}");
            assert_eq!(st.com_vel, vel, "seed {seed}");
            assert!(vel.iter().any(|v| v.abs() > 0.01), "seed {seed}: the CoM moves");
        }
    }
}

/// The shim's one recursion for h and J̇ v against DART's own: h bit for bit (`==`; DART's
/// operations in DART's order), the rates to 1e-12 relative (DART's classical accelerations at
/// zero generalized accelerations), at random rotated, moving states, with and without a
/// payload and scaled masses.
#[test]
fn bias_terms_are_darts() {
    let mut s = sim(&SimConfig::default());
    let plants = two_plants();
    for plant in &plants {
        s.apply_plant(plant).expect("plant");
        for seed in [2u64, 19, 321] {
            s.set_state(&random_state(seed)).expect("set");
            let d = s.dynamics().expect("dynamics");
            let (h, com, base, feet) = s.dart_bias_terms();
            for r in 0..NDOF {
                assert!(d.coriolis_gravity[r] == h[r], "seed {seed} h[{r}]: {} vs {}", d.coriolis_gravity[r], h[r]);
            }
            let close = |a: &Vector3<f64>, b: &Vector3<f64>, what: &str| {
                assert!((a - b).amax() <= 1e-12 * (1.0 + b.amax()), "seed {seed} {what}: {a} vs {b}");
            };
            close(&d.com_bias, &com, "CoM");
            close(&d.base_angular_bias, &base, "base");
            for leg in 0..4 {
                close(&d.feet_bias[leg], &feet[leg], "foot");
                assert!(feet[leg].norm() > 1e-3, "seed {seed}: a moving leg has a rate");
            }
        }
    }
}

/// The contact read (a bit mask of DART body indices since the per-step read allocates nothing)
/// must name the right feet: a standing robot pressed 2 mm into the ground touches with all four,
/// one with LF's knee bent up touches with the other three, one 5 cm up with none.
#[test]
fn contact_mask_names_the_touching_feet() {
    let mut s = sim(&SimConfig::default());
    // Feet at z = r - 2 mm (the sphere centre sits one radius above its lowest point).
    let stand = {
        s.set_state(&standing_state(0.4792)).expect("set");
        let st = s.state().expect("state");
        let low = st.feet.iter().map(|f| f[2]).fold(f64::INFINITY, f64::min);
        standing_state(0.4792 - (low - s.robot().foot_radius) - 0.002)
    };
    let touching = |s: &mut Sim, rs: &RobotState| {
        s.set_state(rs).expect("set");
        s.step(1).expect("step");
        let st = s.state().expect("state");
        (st.foot_contact, st.other_contacts)
    };
    assert_eq!(touching(&mut s, &stand), ([true; 4], vec![]));
    let mut lifted = stand;
    lifted.joint_q[1] += 0.5; // LF hip flexion: the foot swings up and back off the ground
    lifted.joint_q[2] -= 0.8;
    assert_eq!(touching(&mut s, &lifted), ([false, true, true, true], vec![]));
    let mut high = stand;
    high.base.position[2] += 0.05;
    assert_eq!(touching(&mut s, &high), ([false; 4], vec![]));
}

/// Regression (contact mask): the non-foot bodies on the ground come once each and sorted by
/// name, as the shim's former std::set of names gave them (the fall message lists them).
#[test]
fn other_contacts_stay_unique_and_sorted_by_name() {
    let mut s = sim(&SimConfig::default());
    // Base 10 cm above the ground, legs straight down through it: shanks, thighs and the base's
    // boxes touch.
    let mut rs = standing_state(0.10);
    rs.joint_q = [0.0; 12];
    s.set_state(&rs).expect("set");
    s.step(1).expect("step");
    let st = s.state().expect("state");
    let names = &st.other_contacts;
    assert!(names.len() >= 2, "{names:?}");
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(&sorted, names);
    let bodies: Vec<String> = s.body_poses().into_iter().map(|(n, _)| n).collect();
    for n in names {
        assert!(bodies.contains(n) && !n.ends_with("_FOOT"), "{n}");
    }
}

/// DART's `J̇ v` of the CoM, the base rotation and the feet against the central difference of the
/// Jacobians along the motion: `J̇ v ≈ (J(q ⊕ v h) − J(q ⊕ −v h)) / (2 h) · v` at random moving
/// states (velocities held).
#[test]
fn jacobian_rates_match_finite_differences() {
    let mut s = sim(&SimConfig::default());
    for seed in 1..4 {
        let st = random_state(seed);
        s.set_state(&st).expect("set");
        let now = s.state().expect("state");
        let v = nalgebra::SVector::<f64, NDOF>::from_column_slice(&now.v);
        let d = s.dynamics().expect("dynamics");
        let h = 1e-6;
        let mut at = |sign: f64| {
            s.set_state(&st).expect("set");
            let step: [f64; NDOF] = std::array::from_fn(|i| sign * h * now.v[i]);
            s.integrate_positions(&step).expect("integrate");
            s.dynamics().expect("dynamics")
        };
        let (p, m) = (at(1.0), at(-1.0));
        let fd = |a: &quadgait_dart::Jac, b: &quadgait_dart::Jac| (a - b) / (2.0 * h) * v;
        let scale = 1.0 + v.norm() * v.norm();
        let com = fd(&p.com_jacobian, &m.com_jacobian);
        assert!((com - d.com_bias).norm() < 1e-4 * scale, "seed {seed}: CoM {com} vs {}", d.com_bias);
        let base = fd(&p.base_angular_jacobian, &m.base_angular_jacobian);
        assert!(
            (base - d.base_angular_bias).norm() < 1e-4 * scale,
            "seed {seed}: base {base} vs {}",
            d.base_angular_bias
        );
        for leg in 0..4 {
            let f = fd(&p.foot_jacobians[leg], &m.foot_jacobians[leg]);
            assert!((f - d.feet_bias[leg]).norm() < 1e-4 * scale, "seed {seed} leg {leg}: {f} vs {}", d.feet_bias[leg]);
            assert!(d.feet_bias[leg].norm() > 1e-6, "seed {seed} leg {leg}: a moving leg has a rate");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Terrain boxes, plant changes, torque scale.

/// Base height at which the standing pose's lowest foot sphere centre sits at `foot_z` (level
/// base; the feet of STAND are all at one height).
fn stance_height(s: &mut Sim, foot_z: f64) -> f64 {
    s.set_state(&standing_state(1.0)).expect("set");
    let low = s.state().expect("state").feet.iter().map(|f| f[2]).fold(f64::INFINITY, f64::min);
    1.0 - (low - foot_z)
}

/// Hold STAND with a joint PD (no feedforward) for `steps` physics steps.
fn hold_stand(s: &mut Sim, steps: usize) -> SimState {
    for _ in 0..steps {
        let st = s.state_without_com().expect("state");
        let (q, dq) = (st.joint_q(), st.joint_dq());
        let tau: [f64; 12] = std::array::from_fn(|i| 300.0 * (STAND[i] - q[i]) - 6.0 * dq[i]);
        s.set_joint_torques(&tau).expect("tau");
        s.step(1).expect("step");
    }
    s.state().expect("state")
}

/// Dropped from 1 cm above a box whose top is at z = 0.10 (the box reaches down into the ground
/// plane, which it does not collide with), ANYmal holding STAND comes to rest on the box: four
/// foot contacts, foot centres one radius above the box top, nothing else touching. Without the
/// box the same drop ends one radius above z = 0.
#[test]
fn robot_rests_on_a_raised_box() {
    let top = 0.10;
    let run = |with_box: bool| {
        let mut s = sim(&SimConfig::default());
        if with_box {
            // Before the stance is set.
            s.add_ground_boxes(&[GroundBox::axis_aligned([0.1, -0.2, top - 0.15], [0.7, 0.5, 0.15])]).expect("boxes");
        }
        let r = s.robot().foot_radius;
        let z = stance_height(&mut s, top + r + 0.01);
        s.set_state(&standing_state(z)).expect("set");
        (hold_stand(&mut s, 1500), r)
    };
    let (on_box, r) = run(true);
    assert_eq!(on_box.foot_contact, [true; 4]);
    assert!(on_box.other_contacts.is_empty(), "{:?}", on_box.other_contacts);
    for f in on_box.feet {
        assert!((f[2] - (top + r)).abs() < 3e-3, "foot at {f:?}");
    }
    assert!(Vector3::from(on_box.base.lin_vel).norm() < 1e-2, "{:?}", on_box.base.lin_vel);
    let (on_ground, _) = run(false);
    assert_eq!(on_ground.foot_contact, [true; 4]);
    for f in on_ground.feet {
        assert!((f[2] - r).abs() < 3e-3, "foot at {f:?}");
    }
    let dz = on_box.base.position[2] - on_ground.base.position[2];
    assert!((dz - top).abs() < 3e-3, "the box raises the base by {dz}");
}

/// A lowered ground plane: the robot standing at z = 0 falls to the plane's new height.
#[test]
fn a_lowered_ground_plane_lowers_the_robot() {
    let run = |ground: f64| {
        let mut s = sim(&SimConfig::default());
        s.set_ground_height(ground).expect("ground");
        let r = s.robot().foot_radius;
        let z = stance_height(&mut s, r + 0.005);
        s.set_state(&standing_state(z)).expect("set");
        hold_stand(&mut s, 1000)
    };
    let (plain, low) = (run(0.0), run(-0.05));
    assert_eq!(low.foot_contact, [true; 4]);
    let dz = plain.base.position[2] - low.base.position[2];
    assert!((dz - 0.05).abs() < 3e-3, "the plane 5 cm lower lowers the base by {dz}");
    assert!(sim(&SimConfig::default()).set_ground_height(f64::NAN).is_err());
}

/// Unit normal (world) and a point of the top face of `b`.
fn top_face(b: &GroundBox) -> (Vector3<f64>, Vector3<f64>) {
    let r = nalgebra::Matrix3::from_fn(|i, j| b.rotation[i][j]);
    let n = r * Vector3::z();
    (n, Vector3::from(b.center) + r * Vector3::new(0.0, 0.0, b.half_extents[2]))
}

/// A box rotated 10 deg about y: a base pitched like the slope with its feet 2 mm into the sloped
/// face touches with all four feet (whose heights differ by some 0.12 m between front and hind),
/// 5 mm off the face with none, for every collision detector. Left to itself with the PD it rests
/// on the slope (friction 1 > tan 10 deg) with its feet one radius off the face.
#[test]
fn a_rotated_box_gives_contact_at_the_sloped_height() {
    let slope = 10f64.to_radians();
    let b = GroundBox {
        center: [0.1, -0.2, 0.0],
        half_extents: [0.8, 0.6, 0.1],
        rotation: rpy_to_rotation([0.0, slope, 0.0]),
    };
    let (n, top) = top_face(&b);
    for c in [Collision::Ode, Collision::Bullet, Collision::Fcl, Collision::Dart] {
        let mut s = sim(&SimConfig { collision: c, ..SimConfig::default() });
        s.add_ground_boxes(&[b]).expect("box");
        let r = s.robot().foot_radius;
        // Base pitched by the slope, then moved along the normal so the feet sit at `gap` off it.
        let at_gap = |s: &mut Sim, gap: f64| {
            let mut rs = standing_state(0.6);
            rs.base.rotation = b.rotation;
            s.set_state(&rs).expect("set");
            let feet = s.state().expect("state").feet;
            let d = feet.iter().map(|f| n.dot(&(Vector3::from(*f) - top))).fold(f64::INFINITY, f64::min);
            let p = Vector3::from(rs.base.position) + n * (r + gap - d);
            rs.base.position = [p.x, p.y, p.z];
            s.set_state(&rs).expect("set");
            let st = s.state().expect("state");
            for f in st.feet {
                assert!((n.dot(&(Vector3::from(f) - top)) - r - gap).abs() < 1e-9, "{c:?}: feet off the plane");
            }
            s.step(1).expect("step");
            (rs, st.feet, s.state().expect("state"))
        };
        let (_, feet, pressed) = at_gap(&mut s, -0.002);
        assert_eq!(pressed.foot_contact, [true; 4], "{c:?}");
        // Bullet also reports the foot adapters just above the feet (on the ground plane too:
        // there LF's and RF's only, at this 2 mm press), the others nothing but the feet.
        if c == Collision::Bullet {
            assert!(pressed.other_contacts.iter().all(|n| n.ends_with("_ADAPTER")), "{:?}", pressed.other_contacts);
        } else {
            assert!(pressed.other_contacts.is_empty(), "{c:?}: {:?}", pressed.other_contacts);
        }
        // Sloped heights: the hind feet (+x is front, pitch +10 deg lowers the front) sit higher.
        let (front, hind) = ((feet[0][2] + feet[2][2]) / 2.0, (feet[1][2] + feet[3][2]) / 2.0);
        assert!(hind - front > 0.1, "{c:?}: front {front}, hind {hind}");
        let (_, _, off) = at_gap(&mut s, 0.005);
        assert_eq!(off.foot_contact, [false; 4], "{c:?}");
        if c == Collision::Ode {
            let (rs, _, _) = at_gap(&mut s, 0.005);
            s.set_state(&rs).expect("set");
            let rest = hold_stand(&mut s, 1500);
            assert_eq!(rest.foot_contact, [true; 4]);
            assert!(rest.other_contacts.is_empty(), "{:?}", rest.other_contacts);
            for f in rest.feet {
                let d = n.dot(&(Vector3::from(f) - top));
                assert!((d - r).abs() < 3e-3, "foot {f:?} at {d} off the face");
            }
            assert!(Vector3::from(rest.base.lin_vel).norm() < 1e-2, "slides: {:?}", rest.base.lin_vel);
        }
    }
}

/// Non-foot bodies touching a box are listed like those touching the ground: the straight-legged
/// robot 10 cm above the ground plane, and the same 10 cm above the top of a thick box (one call
/// of two boxes, the other far away), touch with the same bodies.
#[test]
fn bodies_on_a_box_count_as_on_the_ground() {
    let read = |boxes: &[GroundBox], z: f64| {
        let mut s = sim(&SimConfig::default());
        s.add_ground_boxes(boxes).expect("boxes");
        let mut rs = standing_state(z);
        rs.joint_q = [0.0; 12];
        s.set_state(&rs).expect("set");
        s.step(1).expect("step");
        let st = s.state().expect("state");
        (st.foot_contact, st.other_contacts)
    };
    let ground = read(&[], 0.10);
    assert!(ground.1.len() >= 2, "{:?}", ground.1);
    let far = GroundBox::axis_aligned([10.0, 0.0, 0.5], [0.5, 0.5, 0.5]);
    let thick = GroundBox::axis_aligned([0.0, 0.0, -0.4], [1.5, 1.5, 0.5]); // top at z = 0.10
    assert_eq!(read(&[far, thick], 0.20), ground);
    // The far box alone changes nothing.
    assert_eq!(read(&[far], 0.10), ground);
}

/// Boxes nowhere near the robot, added in two calls, and the no-op calls (no boxes, the default
/// plant, torque scale 1) leave a standing trial bit-identical to the plain world.
#[test]
fn unused_additions_leave_the_numbers_unchanged() {
    let run = |extras: bool| {
        let mut s = sim(&SimConfig::default());
        if extras {
            s.add_ground_boxes(&[]).expect("none");
            s.add_ground_boxes(&[GroundBox::axis_aligned([5.0, 5.0, 0.2], [0.3, 0.3, 0.3])]).expect("box");
            s.add_ground_boxes(&[GroundBox::axis_aligned([-5.0, 3.0, 0.0], [1.0, 0.2, 0.4])]).expect("box");
            s.apply_plant(&PlantSpec::default()).expect("plant");
            s.set_torque_scale(1.0).expect("scale");
        }
        let r = s.robot().foot_radius;
        let z = stance_height(&mut s, r + 0.005);
        s.set_state(&standing_state(z)).expect("set");
        hold_stand(&mut s, 400)
    };
    assert_eq!(run(true), run(false));
}

/// A payload of m_p at a base-frame offset: total weight in h grows by m_p g (the base's linear
/// rows of h are Rᵀ (0, 0, M g) at rest, base coordinates), the translational mass block by m_p,
/// and the CoM moves to (M c + m_p (p + R o)) / (M + m_p). `robot()` stays the URDF's; the
/// default plant gives back the URDF's numbers exactly.
#[test]
fn payload_adds_its_weight_and_moves_the_com() {
    let mut s = sim(&SimConfig::default());
    let mut rs = standing_state(0.8);
    rs.base.rotation = rpy_to_rotation([0.1, -0.2, 0.7]);
    s.set_state(&rs).expect("set");
    let (c0, d0) = (s.state().expect("state").com, s.dynamics().expect("dyn"));
    let m = s.robot().total_mass;
    let (mp, off) = (5.0, [0.2, -0.05, 0.1]);
    s.apply_plant(&PlantSpec { payload_mass: mp, payload_offset: off, ..PlantSpec::default() }).expect("plant");
    let (st, d1) = (s.state().expect("state"), s.dynamics().expect("dyn"));
    let r = nalgebra::Matrix3::from_fn(|i, j| rs.base.rotation[i][j]);
    let p = Vector3::from(rs.base.position) + r * Vector3::from(off);
    let want = (Vector3::from(c0) * m + p * mp) / (m + mp);
    assert!((Vector3::from(st.com) - want).norm() < 1e-12, "{:?} vs {want}", st.com);
    // The shift is m_p (p - c0) / (M + m_p): some 3 cm here, not rounding.
    assert!((Vector3::from(st.com) - Vector3::from(c0)).norm() > 0.02);
    let dh = d1.coriolis_gravity.fixed_rows::<3>(3) - d0.coriolis_gravity.fixed_rows::<3>(3);
    let want_dh = r.transpose() * Vector3::new(0.0, 0.0, mp * 9.81);
    assert!((dh - want_dh).norm() < 1e-9, "{dh} vs {want_dh}");
    for i in 0..3 {
        assert!((d1.mass_matrix[(3 + i, 3 + i)] - (m + mp)).abs() < 1e-9);
    }
    // The IK's kinematics read sees the plant too.
    let k = s.kinematics().expect("kinematics");
    assert!((Vector3::from(k.com) - want).norm() < 1e-12);
    assert_eq!(s.robot().total_mass, m);
    // Calls replace each other: a second payload, then none.
    s.apply_plant(&PlantSpec { payload_mass: 2.0, payload_offset: off, ..PlantSpec::default() }).expect("plant");
    let dh2 = s.dynamics().expect("dyn").coriolis_gravity[5] - d0.coriolis_gravity[5];
    assert!((dh2 - r.transpose()[(2, 2)] * 2.0 * 9.81).abs() < 1e-9, "{dh2}");
    // DART's Jacobians (dynamics) still agree with the shim's (kinematics) with the payload.
    let (d2, k2) = (s.dynamics().expect("dyn"), s.kinematics().expect("kinematics"));
    assert!((k2.task_jacobian.fixed_rows::<3>(0) - d2.com_jacobian).amax() < 1e-12);
    for leg in 0..4 {
        assert!((k2.task_jacobian.fixed_rows::<3>(6 + 3 * leg) - d2.foot_jacobians[leg]).amax() < 1e-12);
        assert!(d2.foot_jacobians[leg].amax() > 0.1);
    }
    // Back to the URDF plant (the payload body stays, massless): the URDF's numbers.
    s.apply_plant(&PlantSpec::default()).expect("plant");
    assert_eq!(s.state().expect("state").com, c0);
    assert_eq!(s.dynamics().expect("dyn"), d0);
    assert_eq!(s.body_poses().len(), s.robot().links.len());
    // And the massless payload body steps like no body: a drop onto the ground as in a fresh world.
    let drop = |s: &mut Sim| {
        s.set_state(&standing_state(0.5)).expect("set");
        s.step(300).expect("step");
        s.state().expect("state")
    };
    assert_eq!(drop(&mut s), drop(&mut sim(&SimConfig::default())));
}

/// mass_scale 1.2: h at rest (gravity only) and the mass matrix scale by 1.2, the CoM stays.
#[test]
fn mass_scale_scales_gravity_and_inertia() {
    let mut s = sim(&SimConfig::default());
    let mut rs = standing_state(0.8);
    rs.base.rotation = rpy_to_rotation([0.05, 0.1, -0.3]);
    rs.joint_q[1] += 0.3;
    s.set_state(&rs).expect("set");
    let (c0, d0) = (s.state().expect("state").com, s.dynamics().expect("dyn"));
    s.apply_plant(&PlantSpec { mass_scale: 1.2, ..PlantSpec::default() }).expect("plant");
    let (c1, d1) = (s.state().expect("state").com, s.dynamics().expect("dyn"));
    let h_err = (d1.coriolis_gravity - d0.coriolis_gravity * 1.2).amax();
    assert!(h_err < 1e-9 * d0.coriolis_gravity.amax(), "{h_err:e}");
    assert!((d1.coriolis_gravity[5] - 1.2 * s.robot().total_mass * 9.81 * rs.base.rotation[2][2]).abs() < 1e-9);
    let m_err = (d1.mass_matrix - d0.mass_matrix * 1.2).amax();
    assert!(m_err < 1e-9 * d0.mass_matrix.amax(), "{m_err:e}");
    assert!((Vector3::from(c1) - Vector3::from(c0)).norm() < 1e-12);
    // control_terms reads the same plant.
    assert_eq!(s.control_terms().expect("control").coriolis_gravity, d1.coriolis_gravity);
}

/// joint_damping: in the air with no torque, a knee spinning at 8 rad/s keeps spinning without
/// damping and stops within 0.1 s with 2 N m s/rad (the shank's inertia about the knee is some
/// 0.02 kg m², a time constant of ~10 ms); with every joint spinning, all 12 are damped within
/// 0.3 s (a hip carries the whole leg: some 0.1 kg m², ~50 ms).
#[test]
fn joint_damping_slows_a_spinning_joint() {
    let spin = |damping: f64, dq: [f64; 12], steps: u32| {
        let mut s = sim(&SimConfig::default());
        s.apply_plant(&PlantSpec { joint_damping: damping, ..PlantSpec::default() }).expect("plant");
        let mut rs = standing_state(3.0);
        rs.joint_dq = dq;
        s.set_state(&rs).expect("set");
        s.step(steps).expect("step");
        s.state().expect("state").joint_dq()
    };
    let mut knee = [0.0; 12];
    knee[2] = 8.0;
    let free = spin(0.0, knee, 100);
    let damped = spin(2.0, knee, 100);
    assert!(free[2] > 6.0, "undamped knee slowed to {}", free[2]);
    assert!(damped[2].abs() < 0.05 * free[2], "damped knee still at {}", damped[2]);
    let all = [3.0; 12];
    let free = spin(0.0, all, 300);
    let damped = spin(2.0, all, 300);
    assert!(free.iter().map(|x| x.abs()).sum::<f64>() > 12.0, "{free:?}");
    assert!(damped.iter().all(|x| x.abs() < 0.1), "{damped:?}");
}

/// Torque scale 0.5: the command is clamped to ±80 N m first, then halved; the robot moves exactly
/// as one commanded half the torque at scale 1. Scale 1 applies the clamped command bit for bit.
#[test]
fn torque_scale_scales_the_clamped_command() {
    let mut s = sim(&SimConfig::default());
    assert_eq!(s.torque_scale(), 1.0);
    let tau: [f64; 12] = std::array::from_fn(|i| if i % 2 == 0 { 500.0 } else { -30.0 });
    s.set_torque_scale(0.5).expect("scale");
    let got = s.set_joint_torques(&tau).expect("tau");
    for i in 0..12 {
        assert_eq!(got[i], if i % 2 == 0 { 40.0 } else { -15.0 });
    }
    let run = |scale: f64, tau: [f64; 12]| {
        let mut s = sim(&SimConfig::default());
        s.set_torque_scale(scale).expect("scale");
        s.set_state(&standing_state(3.0)).expect("set");
        let applied = s.set_joint_torques(&tau).expect("tau");
        s.step(50).expect("step");
        (applied, s.state().expect("state"))
    };
    let cmd: [f64; 12] = std::array::from_fn(|i| 4.0 * (i as f64) - 20.0);
    let half: [f64; 12] = std::array::from_fn(|i| 0.5 * cmd[i]);
    let (a, sa) = run(0.5, cmd);
    let (b, sb) = run(1.0, half);
    assert_eq!(a, half);
    assert_eq!(b, half);
    assert_eq!(sa, sb);
    // Not a trivial comparison: the full command moves the joints differently.
    let (_, sc) = run(1.0, cmd);
    assert_ne!(sc.q, sa.q);
    // Scale 1 is the clamp alone.
    let mut s = sim(&SimConfig::default());
    s.set_torque_scale(1.0).expect("scale");
    let got = s.set_joint_torques(&tau).expect("tau");
    assert_eq!(got, std::array::from_fn(|i| tau[i].clamp(-80.0, 80.0)));
}

/// Every invalid input of the additions is an Err naming what is wrong, never a panic, and adds
/// or changes nothing.
#[test]
fn invalid_terrain_plant_and_scale_are_errors() {
    let mut s = sim(&SimConfig::default());
    let good = GroundBox::axis_aligned([0.0, 0.0, 0.05], [0.5, 0.5, 0.05]);
    let key = |r: Result<(), DartError>| match r {
        Err(DartError::Input { key, .. }) => key,
        Err(e) => panic!("unexpected error {e}"),
        Ok(()) => panic!("accepted"),
    };
    let mut nan = good;
    nan.center[1] = f64::NAN;
    assert_eq!(key(s.add_ground_boxes(&[good, nan])), "ground_boxes[1].center");
    let mut zero = good;
    zero.half_extents[2] = 0.0;
    assert_eq!(key(s.add_ground_boxes(&[zero])), "ground_boxes[0].half_extents");
    let mut neg = good;
    neg.half_extents[0] = -0.1;
    assert_eq!(key(s.add_ground_boxes(&[neg])), "ground_boxes[0].half_extents");
    let mut skew = good;
    skew.rotation[0][1] = 1e-3;
    assert_eq!(key(s.add_ground_boxes(&[skew])), "ground_boxes[0].rotation");
    let mut mirror = good;
    mirror.rotation[2][2] = -1.0;
    assert_eq!(key(s.add_ground_boxes(&[mirror])), "ground_boxes[0].rotation");
    let mut inf = good;
    inf.rotation[1][0] = f64::INFINITY;
    assert_eq!(key(s.add_ground_boxes(&[inf])), "ground_boxes[0].rotation");
    // A rotation off by 1e-9 is accepted.
    let mut close = good;
    close.rotation[0][0] = 1.0 + 1e-9;
    close.center[0] = 20.0;
    s.add_ground_boxes(&[close]).expect("nearly orthonormal");

    let plant = PlantSpec::default();
    for (bad, want) in [
        (PlantSpec { payload_mass: -1.0, ..plant }, "plant.payload_mass"),
        (PlantSpec { payload_mass: f64::NAN, ..plant }, "plant.payload_mass"),
        (PlantSpec { payload_offset: [0.0, f64::NAN, 0.0], ..plant }, "plant.payload_offset"),
        (PlantSpec { mass_scale: 0.0, ..plant }, "plant.mass_scale"),
        (PlantSpec { mass_scale: f64::INFINITY, ..plant }, "plant.mass_scale"),
        (PlantSpec { joint_damping: -0.1, ..plant }, "plant.joint_damping"),
    ] {
        assert_eq!(key(s.apply_plant(&bad)), want);
    }
    for bad in [0.0, -0.5, 10.5, f64::NAN, f64::INFINITY] {
        assert_eq!(key(s.set_torque_scale(bad)), "torque_scale");
    }
    assert_eq!(s.torque_scale(), 1.0);
    // The invalid calls added or changed nothing (the one valid box lies 20 m away): the robot
    // drops onto the ground as in the plain world.
    let fall = |s: &mut Sim| {
        s.set_state(&standing_state(0.52)).expect("set");
        s.step(300).expect("step");
        s.state().expect("state")
    };
    assert_eq!(fall(&mut s), fall(&mut sim(&SimConfig::default())));
}

/// The tall-box bug: terrain boxes reaching 0.5 m below the ground plane let ODE hold a foot at
/// z = 0 on a block whose top is 1.8 cm higher (seed 0's cell at x 0.8-1.0, y 0.2-0.4; 0.4 m deep
/// boxes were right). Standing on the blocks terrain, every foot rests on the height field's
/// footprint height (ODE, the default detector; DART's own took minutes over the 360 boxes).
#[test]
fn feet_rest_on_the_blocks_tops() {
    let g = quadgait_terrain::Ground::new(&quadgait_terrain::Terrain {
        kind: quadgait_terrain::TerrainKind::Blocks,
        ..Default::default()
    });
    for c in [Collision::Ode] {
        for (bx, by) in [(0.5, 0.1), (0.9, 0.1), (1.3, -0.1)] {
            let mut s = sim(&SimConfig { collision: c, ..SimConfig::default() });
            s.set_ground_height(g.plane_z()).expect("ground");
            s.add_ground_boxes(&g.boxes()).expect("boxes");
            let r = s.robot().foot_radius;
            let mut rs = standing_state(stance_height(&mut s, 0.05 + r));
            rs.base.position[0] = bx;
            rs.base.position[1] = by;
            s.set_state(&rs).expect("set");
            let st = hold_stand(&mut s, 800);
            for (leg, f) in st.feet.iter().enumerate() {
                let want = g.footprint_height(f[0], f[1], r);
                assert!(
                    (f[2] - r - want).abs() < 3e-3,
                    "{c:?}, base at ({bx}, {by}): foot {leg} at {f:?}, its bottom {:.4} m over ground {want:.4} m",
                    f[2] - r
                );
            }
        }
    }
}
