//! The whole-body controller's QP on a hand-built floating-base model (no DART): a rigid base
//! of mass m and diagonal inertia with its CoM offset from the base origin, massless legs whose
//! joints carry a small rotor inertia, and point feet whose linear Jacobians map the base twist
//! (`v_foot = v_base + ω × r`) and each leg's three joints (a fixed, invertible 3 × 3 block).
//! Expectations come from hand derivations or from independent computations on that model.

#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

use nalgebra::{Matrix3, SVector, Vector3};
use quadgait_control::{contact_forces, orientation_error, Jac, Wbc, WbcError, WbcOptions, WbcTargets, WbcTerms};
use quadgait_control::{WbcOutput, WbcState};

const M: f64 = 30.0;
const G: f64 = 9.81;
/// Base inertia about its CoM, kg m².
const INERTIA: [f64; 3] = [0.5, 1.0, 1.2];
/// Joint rotor inertia, kg m².
const ROTOR: f64 = 0.05;
/// CoM offset from the base origin, m (base frame = world frame: the base is level, yaw 0).
const COM_OFF: [f64; 3] = [0.06, 0.04, 0.0];
/// Feet relative to the base origin, LEGS order (LF LH RF RH).
const FEET: [[f64; 3]; 4] = [[0.35, 0.2, -0.45], [-0.35, 0.2, -0.45], [0.35, -0.2, -0.45], [-0.35, -0.2, -0.45]];
/// Each leg's joint-to-foot Jacobian block.
const LEG: [[f64; 3]; 3] = [[0.0, 0.4, 0.2], [-0.45, 0.0, 0.0], [0.1, -0.05, 0.25]];

fn skew(r: [f64; 3]) -> Matrix3<f64> {
    Matrix3::new(0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0)
}

/// `[−[r]×, I, 0]`: the linear Jacobian of a point rigidly attached to the base at `r`.
fn base_point_jacobian(r: [f64; 3]) -> Jac {
    let mut j = Jac::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(r)));
    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
    j
}

fn joint_gravity(i: usize) -> f64 {
    0.1 * (i as f64 + 1.0) - 0.6
}

/// The model at rest: the base block of `M` is the rigid body's (`m J_comᵀ J_com` plus the
/// inertia about the CoM), the joints' block `rotor × I`; `h` the base's gravity (the CoM's
/// weight and its moment `c_off × m g ẑ` about the base origin) and a small, arbitrary joint
/// gravity; all biases zero.
fn terms() -> WbcTerms {
    // Base block: kinetic energy ½ m |J_com [ω; v]|² + ½ ωᵀ I_c ω.
    let j_com = base_point_jacobian(COM_OFF);
    let mut mass_matrix = M * j_com.transpose() * j_com;
    for a in 0..3 {
        mass_matrix[(a, a)] += INERTIA[a];
    }
    for j in 6..18 {
        mass_matrix[(j, j)] = ROTOR;
    }
    let mut h = SVector::<f64, 18>::zeros();
    // Gravity force F = −m g ẑ at the CoM: h = −J_comᵀ F.
    let moment = Vector3::from(COM_OFF).cross(&Vector3::new(0.0, 0.0, M * G));
    h.fixed_rows_mut::<3>(0).copy_from(&moment);
    h[5] = M * G;
    for j in 0..12 {
        h[6 + j] = joint_gravity(j);
    }
    let feet = std::array::from_fn(|leg| {
        let mut j = base_point_jacobian(FEET[leg]);
        for r in 0..3 {
            for c in 0..3 {
                j[(r, 6 + 3 * leg + c)] = LEG[r][c];
            }
        }
        j
    });
    let mut base_angular = Jac::zeros();
    base_angular.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
    WbcTerms {
        mass_matrix,
        coriolis_gravity: h,
        feet,
        feet_bias: [Vector3::zeros(); 4],
        com: base_point_jacobian(COM_OFF),
        com_bias: Vector3::zeros(),
        base_angular,
        base_angular_bias: Vector3::zeros(),
    }
}

fn posture() -> [f64; 12] {
    std::array::from_fn(|i| [0.0, 0.6, -1.2][i % 3])
}

fn state() -> WbcState {
    WbcState {
        com: COM_OFF,
        com_vel: [0.0; 3],
        base_rotation: Matrix3::identity(),
        base_angular_velocity: [0.0; 3],
        feet: FEET,
        feet_vel: [[0.0; 3]; 4],
        joint_q: posture(),
        joint_dq: [0.0; 12],
    }
}

/// Four feet, every target at the measured state (zero task errors).
fn targets() -> WbcTargets {
    WbcTargets {
        stance: [true; 4],
        com: COM_OFF,
        com_vel: [0.0; 3],
        com_acc: [0.0; 3],
        yaw: 0.0,
        yaw_rate: 0.0,
        attitude: [0.0; 2],
        feet: FEET,
        feet_vel: [[0.0; 3]; 4],
        feet_acc: [[0.0; 3]; 4],
        posture: posture(),
    }
}

/// The default options with the model's knee signs: its posture bends every knee negative.
fn model() -> WbcOptions {
    WbcOptions { knee_signs: [-1.0; 4], ..WbcOptions::default() }
}

/// Options whose regularizations bias the tasks by far less than the tests' tolerances.
fn tight() -> WbcOptions {
    WbcOptions { w_posture: 1e-8, w_force: 1e-8, ..model() }
}

fn solve(opt: WbcOptions, terms: &WbcTerms, state: &WbcState, targets: &WbcTargets) -> WbcOutput {
    Wbc::new(opt).expect("options").step(terms, state, targets).expect("solved")
}

/// `τ_j = Σ_c M[6+j, c] q̈_c + h_{6+j} − Σ_stance Σ_a J[a, 6+j] f_a`, by loops.
fn torques_by_hand(t: &WbcTerms, out: &WbcOutput, stance: &[bool; 4]) -> [f64; 12] {
    std::array::from_fn(|j| {
        let mut tau = t.coriolis_gravity[6 + j];
        for c in 0..18 {
            tau += t.mass_matrix[(6 + j, c)] * out.qdd[c];
        }
        for leg in (0..4).filter(|&l| stance[l]) {
            for a in 0..3 {
                tau -= t.feet[leg][(a, 6 + j)] * out.forces[leg][a];
            }
        }
        tau
    })
}

/// Largest residual of the base rows `M_b q̈ + h_b − J_c,bᵀ f`, by loops.
fn base_row_residual(t: &WbcTerms, out: &WbcOutput, stance: &[bool; 4]) -> f64 {
    (0..6)
        .map(|r| {
            let mut v = t.coriolis_gravity[r];
            for c in 0..18 {
                v += t.mass_matrix[(r, c)] * out.qdd[c];
            }
            for leg in (0..4).filter(|&l| stance[l]) {
                for a in 0..3 {
                    v -= t.feet[leg][(a, r)] * out.forces[leg][a];
                }
            }
            v.abs()
        })
        .fold(0.0, f64::max)
}

fn force_sum(out: &WbcOutput) -> Vector3<f64> {
    out.forces.iter().map(|f| Vector3::from(*f)).sum()
}

fn assert_friction(out: &WbcOutput, stance: &[bool; 4], mu: f64, f_min: f64, tol: f64) {
    let c = mu / 2f64.sqrt();
    for leg in 0..4 {
        let f = out.forces[leg];
        if !stance[leg] {
            assert_eq!(f, [0.0; 3], "swing foot {leg} carries a force");
            continue;
        }
        assert!(f[2] >= f_min - tol, "foot {leg}: f_z = {} < f_min = {f_min}", f[2]);
        assert!(f[0].abs() <= c * f[2] + tol, "foot {leg}: |f_x| = {} > {}", f[0].abs(), c * f[2]);
        assert!(f[1].abs() <= c * f[2] + tol, "foot {leg}: |f_y| = {} > {}", f[1].abs(), c * f[2]);
    }
}

#[test]
fn standing_forces_carry_the_weight_under_the_com_and_torques_match_the_dynamics() {
    let (t, s, g) = (terms(), state(), targets());
    let out = solve(tight(), &t, &s, &g);
    assert!(out.status.is_solved());
    // Forces: the weight, no net horizontal force, centre of pressure under the CoM.
    let sum = force_sum(&out);
    assert!((sum - Vector3::new(0.0, 0.0, M * G)).amax() < 1e-5 * M * G, "Σf = {sum}");
    let cop: [f64; 2] =
        std::array::from_fn(|a| out.forces.iter().zip(FEET).map(|(f, p)| p[a] * f[2]).sum::<f64>() / sum.z);
    assert!((cop[0] - COM_OFF[0]).abs() < 1e-5 && (cop[1] - COM_OFF[1]).abs() < 1e-5, "CoP {cop:?}");
    // With the accelerations at zero (to the sag), the forces are the least-norm balance of the
    // base rows, computed independently by the pseudo-inverse of the torque module; the sag
    // changes the weight they carry by m · sag.
    // (The force regularization's sag, `sag_bound`, needs joint accelerations of a few times
    // that to keep the feet still.)
    let sag = sag_bound(&tight());
    assert!((t.com * out.qdd).amax() < 1.01 * sag && out.qdd.amax() < 1e-3, "q̈ = {}", out.qdd.transpose());
    let least_norm = contact_forces(&t.coriolis_gravity, &t.feet, &[true; 4]);
    for leg in 0..4 {
        for a in 0..3 {
            assert!(
                (out.forces[leg][a] - least_norm[leg][a]).abs() < 2.0 * M * sag,
                "foot {leg}: {:?} vs {:?}",
                out.forces[leg],
                least_norm[leg]
            );
        }
    }
    // Torques: the joint rows of the dynamics, and the base rows hold.
    let by_hand = torques_by_hand(&t, &out, &[true; 4]);
    for j in 0..12 {
        assert!((out.tau[j] - by_hand[j]).abs() < 1e-9, "joint {j}: {} vs {}", out.tau[j], by_hand[j]);
    }
    assert!(base_row_residual(&t, &out, &[true; 4]) < 1e-8);
}

/// The CoM sag the force regularization costs standing on four feet, m/s², derived: the
/// least-norm forces `f_ln` balancing the base scale with `g + a` (a vertical CoM acceleration
/// scales the base rows' weight and its moment alike), so with `α = Σ|f_ln|² / (m g)²` the
/// cost is `½ w_com a² + ½ w_force α m² (g + a)²`, least at
/// `a = −w_force α m² g / (w_com + w_force α m²)`; the posture term, which resists the joint
/// motion a sag needs, only reduces it.
fn sag_bound(opt: &WbcOptions) -> f64 {
    let t = terms();
    let f_ln = contact_forces(&t.coriolis_gravity, &t.feet, &[true; 4]);
    let alpha = f_ln.iter().flatten().map(|x| x * x).sum::<f64>() / (M * G).powi(2);
    opt.w_force * alpha * M * M * G / (opt.w_com + opt.w_force * alpha * M * M)
}

#[test]
fn force_regularization_sags_the_com_by_at_most_the_derived_bound() {
    let opt = model();
    let (t, s, g) = (terms(), state(), targets());
    let out = solve(opt, &t, &s, &g);
    let a_z = (t.com * out.qdd)[2];
    let bound = sag_bound(&opt);
    assert!(a_z < 0.0 && -a_z <= bound * (1.0 + 1e-6) && -a_z > 0.5 * bound, "a_z = {a_z}, bound {bound}");
    // The base rows are exact: the forces carry m (g + a_z) (the CoM is the base's point).
    assert!((force_sum(&out).z - M * (G + a_z)).abs() < 1e-8);
}

#[test]
fn friction_pyramid_holds_when_a_sideways_acceleration_asks_for_more() {
    let mu = 0.3;
    let opt = WbcOptions { friction: mu, ..tight() };
    let (t, s) = (terms(), state());
    // 6 m/s² forward needs m·6 = 180 N of traction, more than μ/√2 m g ≈ 62 N.
    let g = WbcTargets { com_acc: [6.0, 0.0, 0.0], ..targets() };
    let out = solve(opt, &t, &s, &g);
    assert_friction(&out, &[true; 4], mu, opt.min_normal_force, 1e-7);
    let c = mu / 2f64.sqrt();
    let tightest = out.forces.iter().map(|f| f[0].abs() / (c * f[2])).fold(0.0, f64::max);
    assert!((tightest - 1.0).abs() < 1e-6, "no friction face binds: max |f_x|/(μ/√2 f_z) = {tightest}");
    let a_x = (t.com * out.qdd)[0];
    assert!(a_x > 0.0 && a_x < 6.0, "a_x = {a_x}");
}

#[test]
fn minimum_normal_force_holds_when_a_pitch_correction_unloads_feet() {
    let f_min = 70.0; // m g / 4 ≈ 73.6 N per foot
    let opt = WbcOptions { min_normal_force: f_min, ..tight() };
    let (t, g) = (terms(), targets());
    // Base pitched by 0.2 rad: the orientation task asks Kp · 0.2 = 20 rad/s² about y.
    let pitch = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), 0.2);
    let s = WbcState { base_rotation: *pitch.matrix(), ..state() };
    let out = solve(opt, &t, &s, &g);
    assert_friction(&out, &[true; 4], opt.friction, f_min, 1e-7);
    let lowest = out.forces.iter().map(|f| f[2]).fold(f64::INFINITY, f64::min);
    assert!((lowest - f_min).abs() < 1e-6, "f_min does not bind: lowest f_z = {lowest}");
}

#[test]
fn binding_torque_limit_is_never_exceeded() {
    let (t, s, g) = (terms(), state(), targets());
    // Unlimited, the knees hold about 0.25 · m g / 4 ≈ 18 N m.
    let free = solve(tight(), &t, &s, &g);
    let limit = 10.0;
    assert!(free.tau.iter().any(|x| x.abs() > limit + 1.0), "unconstrained τ {:?}", free.tau);
    let opt = WbcOptions { torque_limits: [limit; 12], ..tight() };
    let out = solve(opt, &t, &s, &g);
    // Check the torques the returned accelerations and forces imply, not the clamped output.
    let raw = torques_by_hand(&t, &out, &[true; 4]);
    let worst = raw.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(worst <= limit + 1e-7, "|τ| = {worst} > {limit}");
    assert!((worst - limit).abs() < 1e-6, "the limit does not bind: max |τ| = {worst}");
    assert!(out.tau.iter().all(|x| x.abs() <= limit));
    assert!(out.tau.iter().zip(raw).all(|(a, b)| (a - b).abs() < 1e-7));
    assert!(base_row_residual(&t, &out, &[true; 4]) < 1e-8);
    assert_friction(&out, &[true; 4], opt.friction, opt.min_normal_force, 1e-7);
}

fn with_biases(mut t: WbcTerms) -> WbcTerms {
    t.com_bias = Vector3::new(0.05, 0.02, -0.03);
    t.base_angular_bias = Vector3::new(0.01, 0.0, -0.01);
    t.feet_bias = std::array::from_fn(|leg| Vector3::new(0.01 * leg as f64, -0.02, 0.03));
    t
}

#[test]
fn com_task_reaches_the_commanded_acceleration() {
    let t = with_biases(terms());
    let s = state();
    let g = WbcTargets { com_acc: [0.5, -0.3, 0.2], ..targets() };
    let out = solve(tight(), &t, &s, &g);
    let com_acc = t.com * out.qdd + t.com_bias;
    assert!((com_acc - Vector3::new(0.5, -0.3, 0.2)).amax() < 1e-4, "c̈ = {}", com_acc.transpose());
    let base_acc = t.base_angular * out.qdd + t.base_angular_bias;
    assert!(base_acc.amax() < 1e-4, "ω̇ = {}", base_acc.transpose());
    for leg in 0..4 {
        let foot_acc = t.feet[leg] * out.qdd + t.feet_bias[leg];
        assert!(foot_acc.amax() < 1e-9, "stance foot {leg} accelerates: {}", foot_acc.transpose());
    }
    // With errors: c̈ = c̈* + Kp (c* − c) + Kd (ċ* − ċ), by hand with Kp = 100, Kd = 20.
    let s = WbcState { com: [COM_OFF[0] + 0.01, COM_OFF[1], COM_OFF[2] - 0.005], com_vel: [0.02, 0.0, 0.0], ..state() };
    let out = solve(WbcOptions { kp_com: 100.0, kd_com: 20.0, ..tight() }, &t, &s, &g);
    let com_acc = t.com * out.qdd + t.com_bias;
    let want = Vector3::new(0.5 - 1.0 - 0.4, -0.3, 0.2 + 0.5);
    assert!((com_acc - want).amax() < 1e-4, "c̈ = {} want {}", com_acc.transpose(), want.transpose());
}

#[test]
fn swing_foot_tracks_its_acceleration_on_three_stance_feet() {
    let mut t = with_biases(terms());
    t.feet_bias[3] = Vector3::new(0.1, 0.0, 0.0);
    let stance = [true, true, true, false];
    let g = WbcTargets { stance, feet_acc: [[0.0; 3], [0.0; 3], [0.0; 3], [0.3, 0.0, 1.0]], ..targets() };
    // Position and velocity errors of 1 cm and 0.1 m/s: p̈ = p̈* + 400 · 0.01 + 40 · (−0.1).
    let mut s = state();
    s.feet[3][2] -= 0.01;
    s.feet_vel[3][2] = 0.1;
    let mut wbc = Wbc::new(tight()).unwrap();
    let four = wbc.step(&t, &s, &targets()).unwrap();
    assert!(!four.warm_started);
    let out = wbc.step(&t, &s, &g).unwrap();
    assert!(!out.warm_started, "a new stance set must start cold");
    let foot_acc = t.feet[3] * out.qdd + t.feet_bias[3];
    let want = Vector3::new(0.3, 0.0, 1.0 + 4.0 - 4.0);
    assert!((foot_acc - want).amax() < 1e-4, "p̈ = {}", foot_acc.transpose());
    assert_friction(&out, &stance, wbc.options().friction, wbc.options().min_normal_force, 1e-7);
    assert!(base_row_residual(&t, &out, &stance) < 1e-8);
    let com_acc = t.com * out.qdd + t.com_bias;
    assert!(com_acc.amax() < 1e-4, "c̈ = {}", com_acc.transpose());
    let by_hand = torques_by_hand(&t, &out, &stance);
    assert!(out.tau.iter().zip(by_hand).all(|(a, b)| (a - b).abs() < 1e-9));
}

/// The bug this pins: a swing target beyond the leg's reach (the body lagging its plan on a
/// trot's diagonal) made the Cartesian swing task drive the knee straight and through, so the
/// leg landed with its knee inverted (the 1.0 s trot steps at 30, 150, 210 and 330 deg fell).
/// Here LF's knee is 0.15 rad from straight, straightening at 1 rad/s, and its target lies along
/// the knee's own column of the foot Jacobian: unbounded, the QP straightens the knee further;
/// with the bound its bend acceleration is at least `2 (b_min − b − ḃ T) / T²` (10 rad/s²).
#[test]
fn knee_bound_brakes_a_knee_straightening_toward_an_out_of_reach_swing_target() {
    let t = terms();
    let stance = [false, true, true, true];
    let mut s = state();
    s.joint_q[2] = -0.15;
    s.joint_dq[2] = 1.0;
    let mut g = WbcTargets { stance, ..targets() };
    for a in 0..3 {
        g.feet[0][a] += 0.1 * LEG[a][2];
    }
    let bend_acc = |opt: WbcOptions| -solve(opt, &t, &s, &g).qdd[6 + 2];
    let bound = quadgait_control::wbc::knee_acceleration_bound(&model(), -1.0, -0.15, 1.0);
    assert!((bound - 10.0).abs() < 1e-9, "{bound}");
    let free = bend_acc(WbcOptions { knee_limit: false, ..model() });
    assert!(free < -10.0, "without the bound the knee straightens: b̈ = {free}");
    let held = bend_acc(model());
    assert!(held >= bound - 1e-7, "b̈ = {held} < {bound}");
}

#[test]
fn warm_started_step_matches_a_fresh_solver() {
    // A case with active rows: the torque limit binds.
    let opt = WbcOptions { torque_limits: [10.0; 12], ..model() };
    let (t1, s, g1) = (terms(), state(), targets());
    let mut warm = Wbc::new(opt).unwrap();
    let first = warm.step(&t1, &s, &g1).unwrap();
    assert!(!first.warm_started);
    let mut t2 = t1.clone();
    t2.coriolis_gravity[5] += 0.5;
    t2.coriolis_gravity[8] += 0.01;
    t2.mass_matrix[(6, 6)] += 1e-3;
    t2.feet[0][(2, 7)] += 1e-3;
    let g2 = WbcTargets { com_acc: [0.01, 0.0, -0.01], ..g1 };
    let second = warm.step(&t2, &s, &g2).unwrap();
    let cold = Wbc::new(opt).unwrap().step(&t2, &s, &g2).unwrap();
    assert!(second.warm_started && !cold.warm_started);
    assert!(second.iterations <= cold.iterations, "warm {} vs cold {}", second.iterations, cold.iterations);
    assert!((second.qdd - cold.qdd).amax() < 1e-8);
    for leg in 0..4 {
        for a in 0..3 {
            assert!((second.forces[leg][a] - cold.forces[leg][a]).abs() < 1e-7);
        }
    }
    assert!(second.tau.iter().zip(cold.tau).all(|(a, b)| (a - b).abs() < 1e-8));
    assert!(second.tau != first.tau, "the data change should move the answer");
}

#[test]
fn orientation_error_is_the_rotation_to_the_level_yawed_reference() {
    let roll = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
    let e = orientation_error(roll.matrix(), 0.0, [0.0; 2]);
    assert!((e - Vector3::new(-0.1, 0.0, 0.0)).amax() < 1e-12, "{e}");
    let e = orientation_error(&Matrix3::identity(), 0.3, [0.0; 2]);
    assert!((e - Vector3::new(0.0, 0.0, 0.3)).amax() < 1e-12, "{e}");
    // Wraps: yaw 3.1 measured, 3.1 − 2π commanded is the same heading.
    let yawed = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 3.1);
    let e = orientation_error(yawed.matrix(), 3.1 - std::f64::consts::TAU, [0.0; 2]);
    assert!(e.amax() < 1e-12, "{e}");
    // A pitched reference (nose up 0.1 rad on a climb) from a level base: a turn of 0.1 rad about
    // the body's y axis, negative (nose up); yawed by 0.5 the axis turns with the body.
    let e = orientation_error(&Matrix3::identity(), 0.0, [0.0, -0.1]);
    assert!((e - Vector3::new(0.0, -0.1, 0.0)).amax() < 1e-12, "{e}");
    let yaw = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5);
    let e = orientation_error(yaw.matrix(), 0.5, [0.0, -0.1]);
    let axis = yaw * Vector3::new(0.0, -0.1, 0.0);
    assert!((e - axis).amax() < 1e-12, "{e} vs {axis}");
}

#[test]
fn options_are_validated_and_nan_data_is_a_typed_error() {
    assert!(WbcOptions::default().validate().is_ok());
    let bad = WbcOptions { w_force: 0.0, ..WbcOptions::default() };
    assert!(matches!(Wbc::new(bad), Err(WbcError::Invalid { name: "w_force", .. })));
    let mut limits = [80.0; 12];
    limits[4] = -1.0;
    let bad = WbcOptions { torque_limits: limits, ..WbcOptions::default() };
    assert!(matches!(bad.validate(), Err(WbcError::Invalid { name: "torque_limits", .. })));
    for (bad, name) in [
        (WbcOptions { min_knee_bend: -0.1, ..model() }, "min_knee_bend"),
        (WbcOptions { min_knee_bend: 1.6, ..model() }, "min_knee_bend"),
        (WbcOptions { knee_horizon: 0.0, ..model() }, "knee_horizon"),
        (WbcOptions { knee_signs: [-1.0, 0.5, -1.0, 1.0], ..model() }, "knee_signs"),
    ] {
        assert!(matches!(bad.validate(), Err(WbcError::Invalid { name: n, .. }) if n == name), "{name}");
    }
    let mut wbc = Wbc::new(model()).unwrap();
    let mut t = terms();
    wbc.step(&t, &state(), &targets()).unwrap();
    t.coriolis_gravity[5] = f64::NAN;
    assert!(matches!(wbc.step(&t, &state(), &targets()), Err(WbcError::NotSolved { .. })));
}
