//! Nominal footplans against hand-worked tables and closed forms (seed sections 3-5).

use std::f64::consts::PI;

use nalgebra::Vector2;
use quadgait_footplan::{Footplan, FootplanParams, GaitKind, KinematicBox, Leg};

const B: f64 = 0.259394; // seed Table 1 disp_B
const C: f64 = 0.9303; // seed Table 1 disp_C

fn big_box() -> KinematicBox {
    KinematicBox { forward: 0.3, backward: 0.3, inside: 0.3, outside: 0.3 }
}

fn params(kind: GaitKind, a: f64, phi: f64, kin: KinematicBox, steps: usize) -> FootplanParams {
    FootplanParams { kind, step_length: a, heading_rad: phi, length: C, half_width: B, kin, steps }
}

/// Wraps an angle difference to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    }
    if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Rows of the seed's table (columns in the seed's order: back-left, back-right, front-right,
/// front-left = feet 1, 2, 3, 4), as (x, y) pairs.
fn assert_row(feet: &[Vector2<f64>; 4], row: [(f64, f64); 4], what: &str) {
    for (n, (x, y)) in (1..=4u8).zip(row) {
        let leg = Leg::from_seed_number(n).expect("1..=4 are seed feet");
        let p = feet[leg.index()];
        assert!(
            (p.x - x).abs() < 1e-12 && (p.y - y).abs() < 1e-12,
            "{what}: foot {n} ({}) at {p:?}, want ({x}, {y})",
            leg.name()
        );
    }
}

#[test]
fn trot_table_of_seed_section_4_three_steps() {
    // disp_A = 0.15, phi = 0: x_pd = 0.075, x_p = 0.15, y_pd = y_p = 0.
    let plan = Footplan::new(&params(GaitKind::Trot, 0.15, 0.0, big_box(), 3)).expect("valid");
    assert!(!plan.truncated());
    assert_row(&plan.initial_feet(), [(0.0, B), (0.0, -B), (C, -B), (C, B)], "initial");
    let s = plan.steps();
    assert_eq!(s.len(), 3);
    // row 2: feet 1 and 3 take the dummy step
    assert_row(&s[0].feet_after, [(0.075, B), (0.0, -B), (C + 0.075, -B), (C, B)], "step 1");
    // row 3: feet 2 and 4 take a full step
    assert_row(&s[1].feet_after, [(0.075, B), (0.15, -B), (C + 0.075, -B), (C + 0.15, B)], "step 2");
    // row 4: feet 1 and 3 take a full step
    assert_row(&s[2].feet_after, [(0.225, B), (0.15, -B), (C + 0.225, -B), (C + 0.15, B)], "step 3");
    for (k, step) in s.iter().enumerate() {
        assert_eq!(step.index, k);
        let k_prev = if k == 0 { plan.initial_feet() } else { s[k - 1].feet_after };
        assert_eq!(step.feet_before, k_prev, "steps chain");
    }
}

#[test]
fn trot_table_at_45_degrees() {
    // disp_A = 0.10, phi = pi/4: x_p = y_p = 0.1 / sqrt(2), x_pd = y_pd = 0.05 / sqrt(2).
    let plan = Footplan::new(&params(GaitKind::Trot, 0.10, PI / 4.0, big_box(), 3)).expect("valid");
    let (p, pd) = (0.1 / 2f64.sqrt(), 0.05 / 2f64.sqrt());
    let s = plan.steps();
    assert_row(&s[0].feet_after, [(pd, B + pd), (0.0, -B), (C + pd, -B + pd), (C, B)], "step 1");
    assert_row(&s[1].feet_after, [(pd, B + pd), (p, -B + p), (C + pd, -B + pd), (C + p, B + p)], "step 2");
    let q = pd + p;
    assert_row(&s[2].feet_after, [(q, B + q), (p, -B + p), (C + q, -B + q), (C + p, B + p)], "step 3");
}

#[test]
fn walk_moves_one_foot_at_a_time_in_order_1_3_4_2() {
    let plan = Footplan::new(&params(GaitKind::Walk, 0.10, 0.3, big_box(), 9)).expect("valid");
    let order: Vec<u8> = plan.steps().iter().map(|s| s.moving[0].seed_number()).collect();
    assert_eq!(order, [1, 3, 4, 2, 1, 3, 4, 2, 1]);
    for step in plan.steps() {
        assert_eq!(step.moving.len(), 1);
        for leg in Leg::ALL {
            let d = step.feet_after[leg.index()] - step.feet_before[leg.index()];
            if leg == step.moving[0] {
                assert!((d - step.displacement).norm() < 1e-15);
            } else {
                assert_eq!(d, Vector2::zeros(), "leg {} moved in step {}", leg.name(), step.index);
            }
        }
    }
}

#[test]
fn dummy_step_is_half_of_the_full_step() {
    for kind in [GaitKind::Trot, GaitKind::Walk] {
        for phi in [0.0, 1.0, -2.5] {
            let plan = Footplan::new(&params(kind, 0.12, phi, big_box(), 6)).expect("valid");
            let s = plan.steps();
            assert!(s[0].dummy && s[1..].iter().all(|x| !x.dummy));
            let want_full = Vector2::new(phi.cos(), phi.sin()) * 0.12;
            assert!((s[0].displacement - want_full * 0.5).norm() < 1e-15);
            for x in &s[1..] {
                assert!((x.displacement - want_full).norm() < 1e-15);
            }
        }
        // also when the full step is shortened: the dummy stays half of what is actually taken
        let tight = KinematicBox { forward: 0.05, backward: 0.05, inside: 0.05, outside: 0.05 };
        let plan = Footplan::new(&params(kind, 0.2, 0.0, tight, 3)).expect("valid");
        assert!(plan.truncated());
        assert!((plan.steps()[0].displacement.x - 0.025).abs() < 1e-15);
        assert!((plan.steps()[1].displacement.x - 0.05).abs() < 1e-15);
    }
}

#[test]
fn shortening_keeps_heading_and_boxes_over_72_headings() {
    let kin = KinematicBox { forward: 0.05, backward: 0.03, inside: 0.02, outside: 0.04 };
    for kind in [GaitKind::Trot, GaitKind::Walk] {
        for k in 0..72 {
            let phi = -PI + k as f64 * (2.0 * PI / 72.0);
            let plan = Footplan::new(&params(kind, 0.15, phi, kin, 8)).expect("valid");
            assert!(plan.truncated(), "0.15 m never fits this box (phi = {phi})");
            for step in plan.steps() {
                let d = step.displacement;
                assert!(d.x.is_finite() && d.y.is_finite());
                assert!(
                    wrap(d.y.atan2(d.x) - phi).abs() < 1e-12,
                    "phi = {phi}: step {} at {}",
                    step.index,
                    d.y.atan2(d.x)
                );
                for leg in &step.moving {
                    let delta = step.feet_after[leg.index()] - step.feet_before[leg.index()];
                    assert!(
                        kin.contains(*leg, &delta, 1e-12),
                        "phi = {phi}: {} leaves its box by {delta:?}",
                        leg.name()
                    );
                }
            }
            // the full step is as long as possible: 1e-9 longer leaves some leg's box
            let longer = plan.full_step() * (1.0 + 1e-9);
            assert!(Leg::ALL.iter().any(|l| !kin.contains(*l, &longer, 0.0)), "phi = {phi}: not maximal");
            // formation kept: after two whole cycles every foot has taken two full steps, less half
            // a step for the feet of the dummy step
            let cycle = if kind == GaitKind::Trot { 2 } else { 4 };
            let stance = plan.stance(2 * cycle).expect("8 steps");
            let first = kind.moving_legs(0);
            for l in Leg::ALL {
                let moved = stance[l.index()] - plan.initial_feet()[l.index()];
                let steps = if first.contains(&l) { 1.5 } else { 2.0 };
                assert!((moved - plan.full_step() * steps).norm() < 1e-12, "phi = {phi}: {} moved {moved:?}", l.name());
            }
        }
    }
}

#[test]
fn shortening_scale_matches_closed_forms_on_the_axes() {
    let kin = KinematicBox { forward: 0.05, backward: 0.03, inside: 0.02, outside: 0.04 };
    let a = 0.15;
    // phi = 0: F binds; 180: B binds; +-90: one left and one right foot, so min(I, O) binds
    for (phi, want) in [(0.0, 0.05 / a), (PI, 0.03 / a), (PI / 2.0, 0.02 / a), (-PI / 2.0, 0.02 / a)] {
        let plan = Footplan::new(&params(GaitKind::Trot, a, phi, kin, 2)).expect("valid");
        assert!((plan.scale() - want).abs() < 1e-12, "phi = {phi}: {} vs {want}", plan.scale());
    }
}

#[test]
fn phi_90_and_minus_135_give_finite_correct_plans() {
    for kind in [GaitKind::Trot, GaitKind::Walk] {
        for (phi, dir) in [
            (PI / 2.0, Vector2::new(0.0, 1.0)),
            (-3.0 * PI / 4.0, Vector2::new(-1.0, -1.0) / 2f64.sqrt()),
            (PI, Vector2::new(-1.0, 0.0)),
            (-PI / 2.0, Vector2::new(0.0, -1.0)),
        ] {
            let plan = Footplan::new(&params(kind, 0.15, phi, big_box(), 10)).expect("valid");
            assert!(!plan.truncated());
            for step in plan.steps() {
                let want = dir * if step.dummy { 0.075 } else { 0.15 };
                assert!((step.displacement - want).norm() < 1e-15, "phi = {phi}: {:?}", step.displacement);
                assert!(step.feet_after.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
            }
            // total travel after whole cycles: dummy + full steps along dir
            let cycle = if kind == GaitKind::Trot { 2 } else { 4 };
            let stance = plan.stance(2 * cycle).expect("in plan");
            let lh = stance[Leg::LH.index()] - plan.initial_feet()[Leg::LH.index()];
            assert!((lh - dir * 0.225).norm() < 1e-14, "phi = {phi}: LH moved {lh:?}");
        }
    }
}

#[test]
fn zero_steps_hold_the_initial_stance_and_bad_params_are_errors() {
    let plan = Footplan::new(&params(GaitKind::Trot, 0.1, 0.0, big_box(), 0)).expect("valid");
    assert!(plan.steps().is_empty());
    assert_eq!(plan.final_feet(), plan.initial_feet());
    assert!(Footplan::new(&params(GaitKind::Trot, f64::NAN, 0.0, big_box(), 3)).is_err());
    assert!(Footplan::new(&params(GaitKind::Walk, 0.1, f64::NEG_INFINITY, big_box(), 3)).is_err());
    assert!(Footplan::new(&params(GaitKind::Walk, 0.0, 0.0, big_box(), 3)).is_err());
}

/// A moved landing carries over the foot's standing steps and starts its next step, whose
/// landing stays; the other feet and steps are untouched; a standing leg's move is an error.
#[test]
fn a_moved_foothold_carries_to_the_next_step_of_its_leg() {
    let mut plan = Footplan::new(&params(GaitKind::Walk, 0.1, 0.0, big_box(), 8)).expect("valid");
    let before = plan.clone();
    let k = 1;
    let leg = before.steps()[k].moving[0];
    let i = leg.index();
    let to = before.steps()[k].feet_after[i] + Vector2::new(0.03, -0.02);
    plan.move_foothold(k, leg, to).expect("moves");
    let next = (k + 1..before.steps().len()).find(|&j| before.steps()[j].moving.contains(&leg)).expect("a later step");
    for (j, (a, b)) in before.steps().iter().zip(plan.steps()).enumerate() {
        for l in Leg::ALL {
            let n = l.index();
            let moved_before = l == leg && j > k && j <= next;
            let moved_after = l == leg && j >= k && j < next;
            assert_eq!(
                b.feet_before[n],
                if moved_before { to } else { a.feet_before[n] },
                "step {j} {} before",
                l.name()
            );
            assert_eq!(b.feet_after[n], if moved_after { to } else { a.feet_after[n] }, "step {j} {} after", l.name());
        }
    }
    let standing = Leg::ALL.into_iter().find(|l| !before.steps()[k].moving.contains(l)).expect("a standing leg");
    assert!(plan.move_foothold(k, standing, to).is_err());
    assert!(plan.move_foothold(99, leg, to).is_err());
    assert!(plan.move_foothold(k, leg, Vector2::new(f64::NAN, 0.0)).is_err());
}
