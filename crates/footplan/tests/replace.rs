//! Disturbance check and foot-replacement QP (seed section 7).

use std::f64::consts::PI;

use quadgait_footplan::{replace_feet_yawed, Timeline, Timing};

use nalgebra::Vector2;
use quadgait_footplan::{
    centroid, diagonal_crossing, needs_replacement, replace_feet, support_point, Footplan, FootplanError,
    FootplanParams, GaitKind, KinematicBox, Leg, Step,
};

const B: f64 = 0.259394;
const C: f64 = 0.9303;

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

fn step_of(kind: GaitKind, phi: f64, kin: KinematicBox, k: usize) -> Step {
    let p = FootplanParams { kind, step_length: 0.1, heading_rad: phi, length: C, half_width: B, kin, steps: k + 1 };
    Footplan::new(&p).expect("valid").steps()[k].clone()
}

const BIG: KinematicBox = KinematicBox { forward: 0.4, backward: 0.4, inside: 0.4, outside: 0.4 };
const TIGHT: KinematicBox = KinematicBox { forward: 0.12, backward: 0.05, inside: 0.02, outside: 0.04 };

fn assert_in_boxes(step: &Step, out: &[Vector2<f64>; 4], kin: &KinematicBox) {
    for leg in Leg::ALL {
        let i = leg.index();
        if step.moving.contains(&leg) {
            let d = out[i] - step.feet_before[i];
            assert!(kin.contains(leg, &d, 1e-7), "{} out of its box: {d:?}", leg.name());
        } else {
            assert_eq!(out[i], step.feet_before[i], "standing {} moved", leg.name());
        }
    }
}

#[test]
fn target_at_the_planned_support_point_changes_nothing() {
    for kind in [GaitKind::Trot, GaitKind::Walk] {
        for phi in [0.0, PI / 4.0, PI / 2.0, -3.0 * PI / 4.0] {
            for k in 0..4 {
                let s = step_of(kind, phi, BIG, k);
                let target = support_point(kind, &s.feet_after).expect("planned stance has a support point");
                assert!(!needs_replacement(kind, &s.feet_after, target, 1e-9).expect("valid"));
                let out = replace_feet(kind, &s.feet_before, &s.feet_after, &s.moving, &BIG, target).expect("solved");
                for (got, want) in out.iter().zip(&s.feet_after) {
                    assert!((got - want).norm() < 1e-6, "{kind:?} phi {phi} step {k}: moved {:?}", got - want);
                }
            }
        }
    }
}

#[test]
fn trot_offset_along_the_standing_diagonal_is_reached_with_the_least_move() {
    // Closed form: with the moving feet translated by u, the crossing moves along the standing
    // diagonal b by cross(a, u) / cross(a, b) * b. Reaching a shift delta * b/|b| needs
    // cross(a, u) = delta * cross(a, b) / |b|, whose smallest |u| is |delta cross(a, b)| / (|a| |b|).
    for phi in [0.0, PI / 2.0, 2.0] {
        let s = step_of(GaitKind::Trot, phi, BIG, 2);
        let standing: Vec<Leg> = Leg::ALL.iter().copied().filter(|l| !s.moving.contains(l)).collect();
        let b = s.feet_before[standing[1].index()] - s.feet_before[standing[0].index()];
        let a = s.feet_after[s.moving[1].index()] - s.feet_after[s.moving[0].index()];
        let s0 = diagonal_crossing(&s.feet_after).expect("crossing");
        for delta in [0.03, -0.05] {
            let target = s0 + b.normalize() * delta;
            assert!(needs_replacement(GaitKind::Trot, &s.feet_after, target, 1e-3).expect("valid"));
            let out =
                replace_feet(GaitKind::Trot, &s.feet_before, &s.feet_after, &s.moving, &BIG, target).expect("solved");
            assert_in_boxes(&s, &out, &BIG);
            let got = diagonal_crossing(&out).expect("crossing");
            assert!((got - target).norm() < 1e-4 * delta.abs(), "phi {phi}: support {got:?}, target {target:?}");
            let u0 = out[s.moving[0].index()] - s.feet_after[s.moving[0].index()];
            let u1 = out[s.moving[1].index()] - s.feet_after[s.moving[1].index()];
            assert!((u0 - u1).norm() < 1e-9, "the moving diagonal keeps its direction");
            let least = (delta * cross(a, b)).abs() / (a.norm() * b.norm());
            assert!((u0.norm() - least).abs() < 1e-3 * least, "phi {phi}: |u| = {}, least {least}", u0.norm());
        }
    }
}

#[test]
fn trot_offset_target_with_tight_boxes_moves_support_toward_it() {
    for phi in [0.0, PI / 2.0, -3.0 * PI / 4.0] {
        for k in 1..4 {
            let s = step_of(GaitKind::Trot, phi, TIGHT, k);
            let s0 = diagonal_crossing(&s.feet_after).expect("crossing");
            for off in [Vector2::new(0.0, 0.3), Vector2::new(-0.2, -0.1), Vector2::new(0.25, 0.0)] {
                let target = s0 + off;
                let out = replace_feet(GaitKind::Trot, &s.feet_before, &s.feet_after, &s.moving, &TIGHT, target)
                    .expect("solved");
                assert_in_boxes(&s, &out, &TIGHT);
                let got = diagonal_crossing(&out).expect("crossing");
                assert!((got - target).norm() < off.norm(), "phi {phi} step {k}: no closer to {target:?}");
            }
        }
    }
}

#[test]
fn walk_offset_target_reached_by_four_times_the_offset() {
    // centroid = (sum of feet) / 4, so moving one foot by 4 e moves the centroid by e.
    let s = step_of(GaitKind::Walk, 0.3, BIG, 5);
    let s0 = centroid(&s.feet_after);
    let e = Vector2::new(0.02, -0.015);
    let out = replace_feet(GaitKind::Walk, &s.feet_before, &s.feet_after, &s.moving, &BIG, s0 + e).expect("solved");
    assert_in_boxes(&s, &out, &BIG);
    let i = s.moving[0].index();
    assert!((out[i] - s.feet_after[i] - e * 4.0).norm() < 1e-4 * e.norm());
    assert!((centroid(&out) - (s0 + e)).norm() < 1e-4 * e.norm());
}

#[test]
fn walk_offset_target_with_tight_box_stops_at_the_box() {
    for k in 0..4 {
        let s = step_of(GaitKind::Walk, 0.0, TIGHT, k);
        let s0 = centroid(&s.feet_after);
        let target = s0 + Vector2::new(0.0, -0.2);
        let out =
            replace_feet(GaitKind::Walk, &s.feet_before, &s.feet_after, &s.moving, &TIGHT, target).expect("solved");
        assert_in_boxes(&s, &out, &TIGHT);
        let leg = s.moving[0];
        let d = out[leg.index()] - s.feet_before[leg.index()];
        // -y is outside for a right foot, inside for a left one: the foot ends on that limit
        let limit = if leg.is_left() { -TIGHT.inside } else { -TIGHT.outside };
        assert!((d.y - limit).abs() < 1e-6, "{}: dy = {}, limit {limit}", leg.name(), d.y);
        assert!((centroid(&out) - target).norm() < 0.2);
    }
}

#[test]
fn bad_inputs_are_errors() {
    let s = step_of(GaitKind::Trot, 0.0, BIG, 0);
    let t = diagonal_crossing(&s.feet_after).expect("crossing");
    let run = |kind, moving: &[Leg], target, kin: &KinematicBox| {
        replace_feet(kind, &s.feet_before, &s.feet_after, moving, kin, target)
    };
    assert!(matches!(run(GaitKind::Trot, &[Leg::LH, Leg::RH], t, &BIG), Err(FootplanError::InvalidMovingLegs { .. })));
    assert!(matches!(run(GaitKind::Trot, &[Leg::LH], t, &BIG), Err(FootplanError::InvalidMovingLegs { .. })));
    assert!(matches!(run(GaitKind::Walk, &[Leg::LH, Leg::RF], t, &BIG), Err(FootplanError::InvalidMovingLegs { .. })));
    assert!(matches!(
        run(GaitKind::Trot, &s.moving, Vector2::new(f64::NAN, 0.0), &BIG),
        Err(FootplanError::NonFinitePoint { .. })
    ));
    let zero = KinematicBox { forward: 0.0, ..BIG };
    assert!(matches!(run(GaitKind::Trot, &s.moving, t, &zero), Err(FootplanError::InvalidParam { .. })));
    // planned feet that no common translation brings back into both boxes: infeasible QP
    let mut far = s.feet_after;
    far[Leg::LH.index()].x += 1.0;
    far[Leg::RF.index()].x -= 1.0;
    let r = replace_feet(GaitKind::Trot, &s.feet_before, &far, &s.moving, &BIG, t);
    match r {
        Err(FootplanError::Qp { status }) => assert!(status.contains("Infeasible"), "status {status}"),
        other => panic!("expected a QP status error, got {other:?}"),
    }
}

#[test]
fn replaced_landing_rechains_later_steps_and_fictitious_feet() {
    let p = FootplanParams {
        kind: GaitKind::Trot,
        step_length: 0.1,
        heading_rad: 0.3,
        length: C,
        half_width: B,
        kin: TIGHT,
        // enough steps after k for the box-cut catch-up to finish
        steps: 12,
    };
    let timing = Timing { initial_stance: 0.5, step_time: 0.8, swing_time: 0.5 };
    let mut tl = Timeline::new(Footplan::new(&p).expect("valid"), timing).expect("valid");
    let nominal = tl.plan().clone();
    let k = 2;
    let s = nominal.steps()[k].clone();
    let target = diagonal_crossing(&s.feet_after).expect("crossing") + Vector2::new(0.0, 0.05);
    let new = replace_feet(GaitKind::Trot, &s.feet_before, &s.feet_after, &s.moving, &TIGHT, target).expect("solved");
    tl.replace_landing(k, new).expect("valid replacement");
    let steps = tl.plan().steps();
    assert!(steps[k].replaced && !steps[k + 1].replaced);
    assert_eq!(steps[k].feet_after, new);
    // earlier steps untouched; later ones chained, inside their boxes, and heading back to the
    // planned stance moved by the re-placement's move m of the four feet's centroid: once every leg
    // has stepped after step k, all four feet stand at their planned place + m (the shape is back)
    assert_eq!(&steps[..k], &nominal.steps()[..k]);
    let m = s.moving.iter().map(|l| new[l.index()] - s.feet_after[l.index()]).sum::<Vector2<f64>>() / 4.0;
    assert!(m.norm() > 0.005, "the replacement moved the centroid by {m:?}");
    for j in (k + 1)..steps.len() {
        assert_eq!(steps[j].feet_before, steps[j - 1].feet_after);
        for leg in &steps[j].moving {
            let d = steps[j].feet_after[leg.index()] - steps[j].feet_before[leg.index()];
            assert!(TIGHT.contains(*leg, &d, 1e-12), "step {j} {leg:?}: {d:?}");
        }
    }
    let (last, planned) = (&steps[steps.len() - 1], &nominal.steps()[steps.len() - 1]);
    for leg in Leg::ALL {
        let i = leg.index();
        // micrometres may stay: the nominal steps sit on the box's edge, and the cut keeps direction
        let left = (last.feet_after[i] - (planned.feet_after[i] + m)).norm();
        assert!(left < 1e-5, "{leg:?}: {left} m from the planned stance + m");
    }
    let f = tl.fictitious_feet();
    assert!((f[k + 1].center - diagonal_crossing(&new).expect("crossing")).norm() < 1e-15);
    assert!((f[k + 1].center - target).norm() < (diagonal_crossing(&s.feet_after).expect("crossing") - target).norm());
    // a standing leg may not be moved, and nothing changes on error
    let before = tl.clone();
    let mut bad = new;
    let standing = Leg::ALL.into_iter().find(|l| !s.moving.contains(l)).expect("two legs stand");
    bad[standing.index()].x += 0.01;
    assert!(tl.replace_landing(k, bad).is_err());
    assert!(tl.replace_landing(99, new).is_err());
    assert_eq!(tl, before);
}

/// With the body yawed, the box is the body frame's: a foot the world-aligned box would let move
/// 0.12 m along world x (its forward) may move only what the turned box allows, and yaw 0 is the
/// world-aligned QP itself.
#[test]
fn a_yawed_body_reads_the_box_in_its_own_frame() {
    let step = step_of(GaitKind::Walk, 0.0, TIGHT, 1);
    let target = step.feet_after.iter().sum::<Vector2<f64>>() / 4.0 + Vector2::new(0.05, 0.0);
    let flat =
        replace_feet(GaitKind::Walk, &step.feet_before, &step.feet_after, &step.moving, &TIGHT, target).expect("flat");
    let same =
        replace_feet_yawed(GaitKind::Walk, &step.feet_before, &step.feet_after, &step.moving, &TIGHT, 0.0, target)
            .expect("yaw 0");
    assert_eq!(flat, same);
    let yaw = std::f64::consts::FRAC_PI_2;
    let turned =
        replace_feet_yawed(GaitKind::Walk, &step.feet_before, &step.feet_after, &step.moving, &TIGHT, yaw, target)
            .expect("turned");
    let leg = step.moving[0];
    let d = turned[leg.index()] - step.feet_before[leg.index()];
    // In the turned frame the world's +x is the body's -y: the move stays inside the box there.
    let body = Vector2::new(yaw.cos() * d.x + yaw.sin() * d.y, -yaw.sin() * d.x + yaw.cos() * d.y);
    assert!(TIGHT.contains(leg, &body, 1e-7), "{body:?}");
    assert!((turned[leg.index()] - flat[leg.index()]).norm() > 1e-3, "the turned box changes the answer");
}
