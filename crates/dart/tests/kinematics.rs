//! The Rust kinematic model against DART's kinematics of the same URDF: link poses, CoM, foot
//! sphere centres and the task Jacobian at random configurations; the free joint's
//! integration; and the IK on either body reaching the same configuration.

use std::path::{Path, PathBuf};

use quadgait_dart::ik::{self, IkOptions, IkTargets, KinematicBody, ModelBody};
use quadgait_dart::kinematics::KinematicModel;
use quadgait_dart::{rpy_to_rotation, BaseState, Kinematics, Robot, RobotState, Sim, SimConfig, NDOF};

fn urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../urdf/anymal_b.urdf")
}

/// A small deterministic generator (no dependency): uniform in `[lo, hi)`.
struct Lcg(u64);
impl Lcg {
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn random_state(rng: &mut Lcg) -> RobotState {
    let rpy = [rng.range(-0.6, 0.6), rng.range(-0.6, 0.6), rng.range(-3.1, 3.1)];
    let base = BaseState {
        position: [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(0.3, 0.7)],
        rotation: rpy_to_rotation(rpy),
        ..BaseState::default()
    };
    RobotState { base, joint_q: std::array::from_fn(|_| rng.range(-1.5, 1.5)), joint_dq: [0.0; 12] }
}

fn assert_close(a: &Kinematics, b: &Kinematics, what: &str) {
    let d = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(d(&a.com, &b.com) < 1e-12, "{what}: CoM {:?} vs {:?}", a.com, b.com);
    assert!(d(a.feet.as_flattened(), b.feet.as_flattened()) < 1e-12, "{what}: feet {:?} vs {:?}", a.feet, b.feet);
    assert!(d(a.base_rotation.as_flattened(), b.base_rotation.as_flattened()) < 1e-12, "{what}: base rotation");
    assert!(d(&a.base_position, &b.base_position) < 1e-12, "{what}: base position");
    assert!(d(&a.q[6..], &b.q[6..]) < 1e-12, "{what}: joint angles");
    let jd = (a.task_jacobian - b.task_jacobian).amax();
    assert!(jd < 1e-12, "{what}: task Jacobians differ by {jd:e}\n{}\n{}", a.task_jacobian, b.task_jacobian);
}

#[test]
fn the_rust_model_gives_darts_kinematics_at_random_configurations() {
    let robot = Robot::load(&urdf()).expect("urdf");
    let model = KinematicModel::from_robot(&robot).expect("model");
    assert!((model.total_mass() - robot.total_mass).abs() < 1e-12);
    let mut sim = Sim::load(&urdf(), &SimConfig::default()).expect("sim");
    let mut rng = Lcg(7);
    for case in 0..20 {
        let s = random_state(&mut rng);
        sim.set_state(&s).expect("set");
        assert_close(&model.kinematics(&s), &sim.kinematics().expect("dart"), &format!("case {case}"));
    }
}

#[test]
fn the_free_joint_integrates_as_darts() {
    let robot = Robot::load(&urdf()).expect("urdf");
    let mut body =
        ModelBody { model: KinematicModel::from_robot(&robot).expect("model"), state: RobotState::default() };
    let mut sim = Sim::load(&urdf(), &SimConfig::default()).expect("sim");
    let mut rng = Lcg(8);
    for case in 0..10 {
        let s = random_state(&mut rng);
        let dq: [f64; NDOF] = std::array::from_fn(|_| rng.range(-0.3, 0.3));
        body.set_configuration(&s).expect("set");
        sim.set_state(&s).expect("set");
        KinematicBody::integrate_positions(&mut body, &dq).expect("rust");
        sim.integrate_positions(&dq).expect("dart");
        assert_close(&body.kinematics().expect("rust"), &sim.kinematics().expect("dart"), &format!("case {case}"));
    }
    let bad = [f64::NAN; NDOF];
    assert!(KinematicBody::integrate_positions(&mut body, &bad).is_err(), "a non-finite step is refused");
}

#[test]
fn the_ik_on_the_rust_model_reaches_the_configuration_the_ik_on_dart_reaches() {
    let robot = Robot::load(&urdf()).expect("urdf");
    let mut body =
        ModelBody { model: KinematicModel::from_robot(&robot).expect("model"), state: RobotState::default() };
    let mut sim = Sim::load(&urdf(), &SimConfig::default()).expect("sim");
    let start = RobotState {
        base: BaseState { position: [0.0, 0.0, 0.5], ..BaseState::default() },
        joint_q: [-0.1, 0.7, -1.0, -0.1, -0.7, 1.0, 0.1, 0.7, -1.0, 0.1, -0.7, 1.0],
        joint_dq: [0.0; 12],
    };
    sim.set_state(&start).expect("set");
    let k = sim.kinematics().expect("dart");
    // The stance moved: CoM 3 cm forward and 2 cm down, a 5 deg yaw, the feet where they are.
    let targets = IkTargets {
        com: [k.com[0] + 0.03, k.com[1], k.com[2] - 0.02],
        base_rotation: rpy_to_rotation([0.0, 0.0, 5f64.to_radians()]),
        feet: k.feet,
    };
    let opt = IkOptions::default();
    let a = ik::solve(&mut body, &start, &targets, &opt).expect("rust ik");
    let b = ik::solve(&mut sim, &start, &targets, &opt).expect("dart ik");
    assert!(a.converged && b.converged, "{a:?}\n{b:?}");
    assert_eq!(a.iterations, b.iterations);
    let dq = a.state.joint_q.iter().zip(&b.state.joint_q).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(dq < 1e-9, "joint angles differ by {dq:e}");
}

#[test]
fn a_urdf_without_a_leg_joint_is_refused_naming_it() {
    let text = std::fs::read_to_string(urdf()).expect("urdf").replace("\"LF_KFE\"", "\"LF_KNEE\"");
    // The robot crate refuses it already; the model's own check names the joint too.
    let mut robot = Robot::load(&urdf()).expect("urdf");
    robot.urdf = urdf_rs::read_from_string(&text).expect("still URDF");
    let e = KinematicModel::from_robot(&robot).expect_err("LF_KNEE is not a leg joint");
    assert!(e.to_string().contains("LF_KNEE"), "{e}");
}

#[test]
fn the_rust_model_gives_darts_coriolis_and_gravity_forces() {
    let robot = Robot::load(&urdf()).expect("urdf");
    let model = KinematicModel::from_robot(&robot).expect("model");
    let mut sim = Sim::load(&urdf(), &SimConfig::default()).expect("sim");
    let mut rng = Lcg(9);
    for case in 0..20 {
        let mut s = random_state(&mut rng);
        // At rest h is gravity alone; then rates up to 2 m/s, 3 rad/s and 10 rad/s at the joints.
        if case > 0 {
            s.base.lin_vel = std::array::from_fn(|_| rng.range(-2.0, 2.0));
            s.base.ang_vel = std::array::from_fn(|_| rng.range(-3.0, 3.0));
            s.joint_dq = std::array::from_fn(|_| rng.range(-10.0, 10.0));
        }
        sim.set_state(&s).expect("set");
        let want = sim.control_terms().expect("dart").coriolis_gravity;
        let got = model.bias_forces(&s);
        let d = (got - want).amax();
        assert!(d < 1e-9 * (1.0 + want.amax()), "case {case}: h differs by {d:e}\n{got}\n{want}");
    }
}

#[test]
fn the_rust_models_control_terms_are_darts() {
    let robot = Robot::load(&urdf()).expect("urdf");
    let model = KinematicModel::from_robot(&robot).expect("model");
    let mut sim = Sim::load(&urdf(), &SimConfig::default()).expect("sim");
    let mut rng = Lcg(10);
    for case in 0..10 {
        let mut s = random_state(&mut rng);
        s.joint_dq = std::array::from_fn(|_| rng.range(-5.0, 5.0));
        sim.set_state(&s).expect("set");
        let st = sim.state().expect("state");
        let (want, got) = (sim.control_terms().expect("dart"), model.control_terms(&st));
        for leg in 0..4 {
            let d = (got.foot_jacobians[leg] - want.foot_jacobians[leg]).amax();
            assert!(d < 1e-12, "case {case} leg {leg}: foot Jacobians differ by {d:e}");
        }
        let d = (got.coriolis_gravity - want.coriolis_gravity).amax();
        assert!(d < 1e-9 * (1.0 + want.coriolis_gravity.amax()), "case {case}: h differs by {d:e}");
    }
}
