//! Fictitious ZMP feet, moving constraint and phase queries (seed sections 4-6, 9).

use nalgebra::Vector2;
use quadgait_footplan::{
    fictitious_feet, support_margin, Footplan, FootplanError, FootplanParams, GaitKind, KinematicBox, Leg, PhaseKind,
    Timeline, Timing,
};

const B: f64 = 0.259394;
const C: f64 = 0.9303;

fn plan(kind: GaitKind, a: f64, phi: f64, steps: usize) -> Footplan {
    let kin = KinematicBox { forward: 0.3, backward: 0.3, inside: 0.3, outside: 0.3 };
    let p = FootplanParams { kind, step_length: a, heading_rad: phi, length: C, half_width: B, kin, steps };
    Footplan::new(&p).expect("valid params")
}

const TROT_T: Timing = Timing { initial_stance: 0.5, step_time: 0.8, swing_time: 0.5 };
const WALK_T: Timing = Timing { initial_stance: 0.5, step_time: 0.5, swing_time: 0.3 };

fn close(a: Vector2<f64>, b: Vector2<f64>, tol: f64) -> bool {
    (a - b).norm() < tol
}

#[test]
fn trot_fictitious_feet_zigzag_like_a_biped() {
    // Hand-worked (phi = 0): a stance whose one diagonal leads the other by d has its diagonals
    // crossing at x = mid + d/2, y = +-B d / C (sign: + when LH-RF leads). The dummy step makes
    // the lead d = A/2 at every stance, alternating diagonals.
    let a = 0.15;
    let f = fictitious_feet(&plan(GaitKind::Trot, a, 0.0, 3), GaitKind::Trot, &TROT_T).expect("valid");
    let y0 = B * a / (2.0 * C);
    let want = [
        (C / 2.0, 0.0, 0.0, 0.0),
        (C / 2.0 + a / 4.0, y0, 0.5, 1.0),
        (C / 2.0 + 3.0 * a / 4.0, -y0, 1.3, 1.8),
        (C / 2.0 + 5.0 * a / 4.0, y0, 2.1, 2.6),
    ];
    assert_eq!(f.len(), 4);
    for (j, (x, y, t0, t1)) in want.into_iter().enumerate() {
        assert!(close(f[j].center, Vector2::new(x, y), 1e-12), "foot {j}: {:?}", f[j].center);
        assert!((f[j].move_start - t0).abs() < 1e-12 && (f[j].move_end - t1).abs() < 1e-12, "foot {j} timing");
    }
}

#[test]
fn walk_fictitious_feet_are_centroids_moving_in_quad_support() {
    // The centroid moves by a quarter of each foot's displacement: d/8 for the dummy step, d/4 after.
    let (a, phi) = (0.1_f64, 0.4_f64);
    let d = Vector2::new(phi.cos(), phi.sin()) * a;
    let f = fictitious_feet(&plan(GaitKind::Walk, a, phi, 6), GaitKind::Walk, &WALK_T).expect("valid");
    assert!(close(f[0].center, Vector2::new(C / 2.0, 0.0), 1e-14));
    for (j, foot) in f.iter().enumerate().skip(1) {
        let shift = d / 8.0 + d * ((j - 1) as f64 / 4.0);
        assert!(close(foot.center, Vector2::new(C / 2.0, 0.0) + shift, 1e-14), "foot {j}");
        let tk = 0.5 + (j - 1) as f64 * 0.5;
        assert!((foot.move_start - (tk + 0.3)).abs() < 1e-12 && (foot.move_end - (tk + 0.5)).abs() < 1e-12);
    }
}

#[test]
fn walk_without_quad_support_phase_is_an_error_trot_is_not() {
    let t = Timing { initial_stance: 0.0, step_time: 0.5, swing_time: 0.5 };
    assert!(matches!(
        fictitious_feet(&plan(GaitKind::Walk, 0.1, 0.0, 4), GaitKind::Walk, &t),
        Err(FootplanError::InvalidParam { name: "swing_time", .. })
    ));
    assert!(fictitious_feet(&plan(GaitKind::Trot, 0.1, 0.0, 4), GaitKind::Trot, &t).is_ok());
    let bad = Timing { initial_stance: 0.0, step_time: 0.5, swing_time: 0.6 };
    assert!(Timeline::new(plan(GaitKind::Trot, 0.1, 0.0, 4), bad).is_err());
    let nan = Timing { initial_stance: f64::NAN, step_time: 0.5, swing_time: 0.3 };
    assert!(Timeline::new(plan(GaitKind::Trot, 0.1, 0.0, 4), nan).is_err());
    assert!(matches!(
        fictitious_feet(&plan(GaitKind::Trot, 0.1, 0.0, 4), GaitKind::Walk, &WALK_T),
        Err(FootplanError::KindMismatch { .. })
    ));
}

#[test]
fn phase_at_follows_the_step_clock() {
    let tl = Timeline::new(plan(GaitKind::Trot, 0.15, 0.0, 3), TROT_T).expect("valid");
    assert!((tl.end_time() - 2.9).abs() < 1e-12);
    let p = tl.phase_at(0.2).expect("finite t");
    assert_eq!((p.kind, p.step, p.completed), (PhaseKind::InitialStance, None, 0));
    assert!(p.airborne.is_empty());
    let p = tl.phase_at(-1.0).expect("finite t");
    assert_eq!(p.kind, PhaseKind::InitialStance);
    let p = tl.phase_at(0.5).expect("finite t");
    assert_eq!((p.kind, p.step, p.completed), (PhaseKind::Swing, Some(0), 0));
    assert_eq!(p.airborne, vec![Leg::LH, Leg::RF]);
    assert!(p.in_air(Leg::RF) && !p.in_air(Leg::LF));
    assert_eq!(p.swing_fraction, 0.0);
    let p = tl.phase_at(0.75).expect("finite t");
    assert!((p.swing_fraction - 0.5).abs() < 1e-12);
    let p = tl.phase_at(1.0).expect("finite t");
    assert_eq!((p.kind, p.step, p.completed), (PhaseKind::QuadSupport, Some(0), 1));
    assert_eq!(p.swing_fraction, 1.0);
    let p = tl.phase_at(1.3 + 0.25).expect("finite t");
    assert_eq!((p.kind, p.step), (PhaseKind::Swing, Some(1)));
    assert_eq!(p.airborne, vec![Leg::RH, Leg::LF]);
    assert!((p.swing_fraction - 0.5).abs() < 1e-12);
    let p = tl.phase_at(2.9).expect("finite t");
    assert_eq!((p.kind, p.step, p.completed), (PhaseKind::Finished, None, 3));
    assert!(tl.phase_at(f64::NAN).is_err());
    assert!(tl.phase_at(f64::INFINITY).is_err());
}

#[test]
fn trot_zmp_box_slides_along_the_standing_diagonal() {
    for phi in [0.0, 1.2, -2.0] {
        let tl = Timeline::new(plan(GaitKind::Trot, 0.15, phi, 4), TROT_T).expect("valid");
        let f = tl.fictitious_feet();
        for step in tl.plan().steps() {
            let t0 = TROT_T.step_start(step.index);
            let standing: Vec<Leg> = Leg::ALL.iter().copied().filter(|l| !step.moving.contains(l)).collect();
            let (p, q) = (step.feet_before[standing[0].index()], step.feet_before[standing[1].index()]);
            for i in 0..=10 {
                let t = t0 + TROT_T.swing_time * i as f64 / 10.0;
                let z = tl.zmp_center_at(t).expect("finite t");
                let dir = (q - p).normalize();
                let off = (z - p).x * dir.y - (z - p).y * dir.x;
                assert!(off.abs() < 1e-12, "phi = {phi}, step {}: {off} m off the diagonal", step.index);
            }
            let mid = tl.zmp_center_at(t0 + TROT_T.swing_time / 2.0).expect("finite t");
            let want = (f[step.index].center + f[step.index + 1].center) / 2.0;
            assert!(close(mid, want, 1e-12));
            // held through the quad support
            let held = tl.zmp_center_at(t0 + 0.5 * (TROT_T.swing_time + TROT_T.step_time)).expect("finite t");
            assert!(close(held, f[step.index + 1].center, 1e-14));
        }
    }
}

#[test]
fn walk_zmp_is_held_during_the_swing_and_moves_in_quad_support() {
    let tl = Timeline::new(plan(GaitKind::Walk, 0.1, 0.0, 4), WALK_T).expect("valid");
    let f = tl.fictitious_feet();
    for k in 0..4 {
        let t0 = WALK_T.step_start(k);
        for s in [0.0, 0.3, 0.9] {
            let z = tl.zmp_center_at(t0 + s * WALK_T.swing_time).expect("finite t");
            assert!(close(z, f[k].center, 1e-14), "step {k}, s = {s}");
        }
        let mid = tl.zmp_center_at(t0 + 0.4).expect("finite t");
        assert!(close(mid, (f[k].center + f[k + 1].center) / 2.0, 1e-12));
    }
    assert!(close(tl.zmp_center_at(100.0).expect("finite t"), f[4].center, 1e-14));
    assert!(close(tl.zmp_center_at(0.0).expect("finite t"), f[0].center, 1e-14));
}

#[test]
fn feet_at_lifts_only_the_swinging_feet() {
    let apex = 0.02;
    let tl = Timeline::new(plan(GaitKind::Trot, 0.15, 0.5, 3), TROT_T).expect("valid");
    let step = &tl.plan().steps()[1];
    let t0 = TROT_T.step_start(1);
    let feet = tl.feet_at(t0 + TROT_T.swing_time / 2.0, apex, 0.01).expect("valid");
    for leg in Leg::ALL {
        let (p, v) = (feet[leg.index()].pos, feet[leg.index()].vel);
        let (a, b) = (step.feet_before[leg.index()], step.feet_after[leg.index()]);
        if step.moving.contains(&leg) {
            assert!((p.z - (0.01 + apex)).abs() < 1e-15);
            assert!(close(p.xy(), (a + b) / 2.0, 1e-14));
            // peak horizontal speed of 3s^2 - 2s^3 is 1.5 |d| / T at s = 1/2
            assert!((v.xy().norm() - 1.5 * (b - a).norm() / TROT_T.swing_time).abs() < 1e-12);
        } else {
            assert!(close(p.xy(), a, 1e-15) && p.z == 0.01 && v.norm() == 0.0, "{} should stand", leg.name());
        }
    }
    // touchdown: the end of the swing meets the quad-support footholds
    let before_td = tl.feet_at(t0 + TROT_T.swing_time - 1e-9, apex, 0.0).expect("valid");
    let after_td = tl.feet_at(t0 + TROT_T.swing_time, apex, 0.0).expect("valid");
    for leg in Leg::ALL {
        assert!((before_td[leg.index()].pos - after_td[leg.index()].pos).norm() < 1e-9);
    }
    assert!(tl.feet_at(1.0, apex, f64::NAN).is_err());
}

#[test]
fn phase_boundary_ticks_at_multiples_of_the_sample_time_fall_in_the_next_phase() {
    // Regression: t = 2.9 was read as the last quad support because 0.5 + 3 * 0.8 rounds to
    // 2.9000000000000004. Every 0.01 s tick that is a boundary in decimal must start the new phase.
    let tl = Timeline::new(plan(GaitKind::Trot, 0.15, 0.0, 12), TROT_T).expect("valid");
    for i in 0..1100 {
        let t = i as f64 * 0.01;
        let p = tl.phase_at(t).expect("finite t");
        let c = (i as i64 - 50).rem_euclid(80); // centiseconds into the step
        let k = (i as i64 - 50).div_euclid(80);
        let want = if i < 50 {
            PhaseKind::InitialStance
        } else if k >= 12 {
            PhaseKind::Finished
        } else if c < 50 {
            PhaseKind::Swing
        } else {
            PhaseKind::QuadSupport
        };
        assert_eq!(p.kind, want, "t = {t}");
        if want == PhaseKind::Swing {
            assert_eq!(p.step, Some(k as usize));
            assert!((p.swing_fraction - c as f64 / 50.0).abs() < 1e-9, "t = {t}");
        }
    }
}

#[test]
fn walk_held_centroid_leaves_the_three_feet_triangle_by_the_closed_form() {
    // Known limit of the seed's walk rule (section 5: ZMP held at the previous centroid through the
    // swing). phi = 0, step 1 (RF swings) after the LH dummy step: the held centroid is
    // (C/2 + A/8, 0) while the triangle LH, LF, RH ends at the RH-LF diagonal, which at that x is at
    // y = B A / (4 C). The centroid is outside by that gap times cos(slope) = C / sqrt(C^2 + 4 B^2):
    // margin = -B A / (4 sqrt(C^2 + 4 B^2)) (about -6 mm here).
    let a = 0.1;
    let tl = Timeline::new(plan(GaitKind::Walk, a, 0.0, 4), WALK_T).expect("valid");
    let t = WALK_T.step_start(1) + WALK_T.swing_time / 2.0;
    let phase = tl.phase_at(t).expect("finite t");
    assert_eq!(phase.airborne, vec![Leg::RF]);
    let stance = tl.plan().stance(phase.completed).expect("in plan");
    let zmp = tl.zmp_center_at(t).expect("finite t");
    let m = support_margin(&stance, &phase.airborne, zmp).expect("three feet stand");
    let want = -B * a / (4.0 * (C * C + 4.0 * B * B).sqrt());
    assert!((m - want).abs() < 1e-12, "margin {m}, closed form {want}");
    // and the trot box always stays on its two-feet support line
    let tt = Timeline::new(plan(GaitKind::Trot, 0.15, 0.0, 4), TROT_T).expect("valid");
    for i in 0..=20 {
        let t = TROT_T.step_start(2) + TROT_T.swing_time * i as f64 / 20.0;
        let ph = tt.phase_at(t).expect("finite t");
        if ph.kind == PhaseKind::Swing {
            let st = tt.plan().stance(ph.completed).expect("in plan");
            let m = support_margin(&st, &ph.airborne, tt.zmp_center_at(t).expect("finite")).expect("two feet");
            assert!(m.abs() < 1e-12, "t = {t}: margin {m}");
        }
    }
}

#[test]
fn triangle_walk_keeps_the_whole_zmp_square_inside_the_three_standing_feet() {
    use quadgait_footplan::WalkZmp;
    for phi_deg in [0.0_f64, 45.0, 90.0, -135.0] {
        let p = plan(GaitKind::Walk, 0.1, phi_deg.to_radians(), 12);
        let seed = Timeline::new(p.clone(), WALK_T).expect("valid");
        // The 2 cm square's half-diagonal (14.1 mm) plus a 2 cm clearance.
        let margin = 0.02 / std::f64::consts::SQRT_2 + 0.02;
        let tri = Timeline::with_walk_zmp(p, WALK_T, WalkZmp::Triangle, margin).expect("valid");
        assert_eq!(tri.fictitious_feet().len(), seed.fictitious_feet().len() + 1);
        let (mut worst_seed, mut worst_tri) = (f64::INFINITY, f64::INFINITY);
        for i in 0..600 {
            let t = i as f64 * 0.01;
            let ph = tri.phase_at(t).expect("finite t");
            if ph.kind != PhaseKind::Swing {
                continue;
            }
            let st = tri.plan().stance(ph.completed).expect("in plan");
            let m = |tl: &Timeline| support_margin(&st, &ph.airborne, tl.zmp_center_at(t).expect("finite")).expect("3");
            worst_seed = worst_seed.min(m(&seed));
            worst_tri = worst_tri.min(m(&tri));
        }
        // The seed's rule leaves the square centre on or outside the triangle; ours keeps the
        // centre `margin` inside it, so the whole 2 cm square 2 cm clear of the edges.
        assert!(worst_seed <= 1e-12, "phi {phi_deg}: seed margin {worst_seed}");
        assert!(worst_tri > margin - 1e-9, "phi {phi_deg}: triangle margin {worst_tri} < {margin}");
    }
}

#[test]
fn triangle_walk_replacement_moves_the_next_triangle_to_the_target() {
    use quadgait_footplan::WalkZmp;
    let kin = KinematicBox { forward: 0.3, backward: 0.3, inside: 0.3, outside: 0.3 };
    let tri =
        Timeline::with_walk_zmp(plan(GaitKind::Walk, 0.1, 0.0, 8), WALK_T, WalkZmp::Triangle, 0.0141).expect("valid");
    let j = 4; // the triangle of step 3, whose newest foot lands in step 2
    let target = tri.fictitious_feet()[j].center + Vector2::new(0.004, -0.006);
    let before_step_2 = WALK_T.step_start(2) - 0.01;
    let (k, after) = tri.replacement_for(j, before_step_2, &kin, target).expect("qp").expect("step 2 can still move");
    assert_eq!(k, 2);
    let mut moved = tri.clone();
    moved.replace_landing(k, after).expect("re-placed");
    // The point sits on the inset edge between the two feet that stay: only its motion along that
    // edge follows the landing foot, so the target is approached, not reached.
    let before = (tri.fictitious_feet()[j].center - target).norm();
    let after = (moved.fictitious_feet()[j].center - target).norm();
    assert!(after < 0.7 * before, "{before} -> {after}");
    // Once step 2's foot has lifted off it can no longer be moved.
    assert!(tri.replacement_for(j, WALK_T.step_start(2), &kin, target).expect("ok").is_none());
    // Foot 1 (the first triangle) has no step before it.
    assert!(tri.replacement_for(1, 0.0, &kin, target).expect("ok").is_none());
}

/// The steps' time intervals do not overlap, in order, each swing at least `min_swing` long.
fn assert_consistent(tl: &Timeline, min_swing: f64) {
    let steps = tl.plan().steps();
    for w in steps.windows(2) {
        assert!(w[1].start >= w[0].start + w[0].period - 1e-9, "step {} starts inside step {}", w[1].index, w[0].index);
    }
    for s in steps {
        assert!(s.swing >= min_swing - 1e-9 && s.period >= s.swing - 1e-12, "step {}: {s:?}", s.index);
    }
    let feet = tl.fictitious_feet();
    for w in feet.windows(2) {
        assert!(w[1].move_start >= w[0].move_end - 1e-9 && w[1].move_end >= w[1].move_start);
    }
}

/// A cut in mid-swing lands the feet `earliest`, keeps them where they were at the cut, shortens
/// the four-feet phase and moves every later step earlier by the time saved.
#[test]
fn a_step_cut_in_its_swing_lands_early_without_a_jump_and_moves_later_steps_earlier() {
    for (kind, timing) in [(GaitKind::Trot, TROT_T), (GaitKind::Walk, WALK_T)] {
        let mut tl = Timeline::new(plan(kind, 0.1, 0.3, 8), timing).expect("timeline");
        let before = tl.clone();
        let k = 3;
        let start = timing.step_start(k);
        let t = start + 0.6 * timing.swing_time;
        let earliest = t + 0.05;
        let feet0 = tl.feet_at(t, 0.03, 0.0).expect("feet");
        let saved = tl.cut_step(t, earliest, 0.1, 0.05).expect("cut").expect("something saved");
        let stance = (timing.step_time - timing.swing_time).min(0.05);
        let expected = (start + timing.step_time) - (earliest + stance);
        assert!((saved - expected).abs() < 1e-12, "{kind:?}: saved {saved}, expected {expected}");
        let s = &tl.plan().steps()[k];
        assert!((s.start + s.swing - earliest).abs() < 1e-12, "{kind:?}: lands at {}", s.start + s.swing);
        // No jump at the cut: the feet are where the uncut swing had them.
        let feet1 = tl.feet_at(t, 0.03, 0.0).expect("feet");
        for (a, b) in feet0.iter().zip(&feet1) {
            assert!((a.pos - b.pos).norm() < 1e-12, "{kind:?}: {:?} -> {:?}", a.pos, b.pos);
        }
        // Down at the new touchdown, four feet until the next step.
        assert_eq!(tl.phase_at(earliest).expect("phase").kind, PhaseKind::QuadSupport);
        for (a, b) in tl.plan().steps()[k + 1..].iter().zip(&before.plan().steps()[k + 1..]) {
            assert!((b.start - a.start - saved).abs() < 1e-12);
            assert_eq!((a.swing, a.period, a.feet_after), (b.swing, b.period, b.feet_after));
        }
        assert_consistent(&tl, 0.1);
        // Once cut, the step is not cut again.
        assert_eq!(tl.cut_step(t + 0.01, t + 0.02, 0.1, 0.0).expect("cut"), None);
    }
}

/// A cut never shortens a swing below `min_swing`, and in the four-feet phase it shortens only
/// that phase; before the first step there is nothing to cut.
#[test]
fn a_cut_keeps_the_shortest_swing_and_cuts_only_what_is_left() {
    let mut tl = Timeline::new(plan(GaitKind::Trot, 0.1, 0.0, 8), TROT_T).expect("timeline");
    assert_eq!(tl.cut_step(0.2, 0.21, 0.2, 0.05).expect("cut"), None);
    // 0.05 s into the swing of step 1 (starts 1.3 s): lands at 1.3 + 0.2, not at 1.36.
    let saved = tl.cut_step(1.35, 1.36, 0.2, 0.05).expect("cut").expect("saved");
    let s = &tl.plan().steps()[1];
    assert!((s.swing - 0.2).abs() < 1e-12 && (s.period - 0.25).abs() < 1e-12, "{s:?}");
    assert!((saved - 0.55).abs() < 1e-12);
    assert_consistent(&tl, 0.2);
    // Step 3 in its four-feet phase (swing over at 0.5 + 3 * 0.8 - 0.55 + 0.5): only the rest of it goes.
    let t = tl.plan().steps()[3].start + 0.6;
    let saved = tl.cut_step(t, t + 0.01, 0.2, 0.05).expect("cut").expect("saved");
    let s = &tl.plan().steps()[3];
    assert!((s.swing - 0.5).abs() < 1e-12 && (s.period - 0.6 - 0.01).abs() < 1e-9, "{s:?}");
    assert!((saved - (0.8 - 0.61)).abs() < 1e-9);
    assert_consistent(&tl, 0.2);
    assert!(tl.cut_step(t, t, 0.2, 0.05).is_err(), "earliest must be after t");
    assert!(tl.cut_step(t, t + 0.1, 0.0, 0.05).is_err(), "min_swing must be > 0");
    assert!(tl.cut_step(t, t + 0.1, 0.2, -0.1).is_err(), "min_stance must be >= 0");
}
