//! The ideal biped (seed sections 3-5): support-point geometry. The fictitious ZMP foot of each
//! four-feet stance, the walk's ZMP point while one foot swings, and the support polygon's margin.
//! (The biped's kinematic limits are the IS-MPC's `BipedLimits::of_foot_box`.)

use nalgebra::Vector2;

use crate::leg::{GaitKind, Leg};

/// 2-D cross product `a.x * b.y - a.y * b.x`.
pub(crate) fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Relative threshold under which two diagonals count as parallel: `|a x b| <= EPS |a| |b|`.
const PARALLEL_EPS: f64 = 1e-9;

/// Crossing of the diagonals LH-RF and RH-LF (seed Figure 2), m; feet indexed by [`Leg::index`].
///
/// Solves `LH + t (RF - LH) = RH + u (LF - RH)`:
/// `t = ((RH - LH) x (LF - RH)) / ((RF - LH) x (LF - RH))`.
/// `None` when a diagonal has zero length, the diagonals are parallel
/// (`|a x b| <= 1e-9 |a| |b|`), or an input is not finite. The lines, not the segments, are
/// crossed.
pub fn diagonal_crossing(feet: &[Vector2<f64>; 4]) -> Option<Vector2<f64>> {
    if feet.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
        return None;
    }
    let lh = feet[Leg::LH.index()];
    let rf = feet[Leg::RF.index()];
    let rh = feet[Leg::RH.index()];
    let lf = feet[Leg::LF.index()];
    let a = rf - lh;
    let b = lf - rh;
    let (na, nb) = (a.norm(), b.norm());
    let den = cross(&a, &b);
    if na == 0.0 || nb == 0.0 || den.abs() <= PARALLEL_EPS * na * nb {
        return None;
    }
    let t = cross(&(rh - lh), &b) / den;
    let p = lh + a * t;
    (p.x.is_finite() && p.y.is_finite()).then_some(p)
}

/// Support centroid, the mean of the four feet, m: `(LF + LH + RF + RH) / 4`.
pub fn centroid(feet: &[Vector2<f64>; 4]) -> Vector2<f64> {
    feet.iter().fold(Vector2::zeros(), |acc, p| acc + p) / 4.0
}

/// Centre of the fictitious ZMP foot of a four-feet stance, m.
///
/// Trot: the crossing of the diagonals ([`diagonal_crossing`], seed section 4); it lies on both
/// two-feet support lines, so the ZMP can slide along the standing diagonal during a swing.
/// Walk: the centroid ([`centroid`]); the seed (section 5) allows any point of the support polygon
/// and takes a centred one for a smooth ZMP, and the mean of the feet is the choice here because it
/// is linear in each foot (which the walk foot replacement uses). `None` only for a degenerate trot
/// stance.
pub fn support_point(kind: GaitKind, feet: &[Vector2<f64>; 4]) -> Option<Vector2<f64>> {
    match kind {
        GaitKind::Trot => diagonal_crossing(feet),
        GaitKind::Walk => {
            let c = centroid(feet);
            (c.x.is_finite() && c.y.is_finite()).then_some(c)
        }
    }
}

/// Signed distance (m) from `p` to the edge of the support polygon: the convex hull of the feet
/// not in `airborne`; positive inside, negative outside, 0 on the edge. A support of two feet is
/// a segment (the margin is then minus the distance to it), one foot a point. `None` when no foot
/// stands or an input is not finite.
pub fn support_margin(feet: &[Vector2<f64>; 4], airborne: &[Leg], p: Vector2<f64>) -> Option<f64> {
    let finite = |q: &Vector2<f64>| q.x.is_finite() && q.y.is_finite();
    if !finite(&p) {
        return None;
    }
    let mut pts: Vec<Vector2<f64>> =
        Leg::ALL.iter().filter(|l| !airborne.contains(l)).map(|l| feet[l.index()]).collect();
    if pts.is_empty() || !pts.iter().all(finite) {
        return None;
    }
    let hull = convex_hull(&mut pts);
    let seg_dist = |a: &Vector2<f64>, b: &Vector2<f64>| {
        let ab = b - a;
        let l2 = ab.norm_squared();
        let t = if l2 > 0.0 { ((p - a).dot(&ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (p - (a + ab * t)).norm()
    };
    let m = hull.len();
    if m == 1 {
        return Some(-(p - hull[0]).norm());
    }
    if m == 2 {
        return Some(-seg_dist(&hull[0], &hull[1]));
    }
    let edges = (0..m).map(|i| (hull[i], hull[(i + 1) % m]));
    // hull is counter-clockwise: a point is inside when it is left of every edge
    let inside = edges.clone().map(|(a, b)| cross(&(b - a), &(p - a)) / (b - a).norm()).fold(f64::INFINITY, f64::min);
    if inside >= 0.0 {
        Some(inside)
    } else {
        Some(-edges.map(|(a, b)| seg_dist(&a, &b)).fold(f64::INFINITY, f64::min))
    }
}

/// Convex hull, counter-clockwise, without collinear or repeated points (Andrew's monotone chain).
fn convex_hull(pts: &mut [Vector2<f64>]) -> Vec<Vector2<f64>> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let chain = |it: &mut dyn Iterator<Item = &Vector2<f64>>| {
        let mut h: Vec<Vector2<f64>> = Vec::new();
        for q in it {
            while h.len() >= 2 && cross(&(h[h.len() - 1] - h[h.len() - 2]), &(q - h[h.len() - 2])) <= 0.0 {
                h.pop();
            }
            h.push(*q);
        }
        h.pop(); // the last point of each chain starts the other one
        h
    };
    let mut hull = chain(&mut pts.iter());
    hull.extend(chain(&mut pts.iter().rev()));
    if hull.is_empty() {
        // all points equal
        hull.extend(pts.first().copied());
    }
    hull
}

/// [`WalkZmp::Triangle`](crate::WalkZmp::Triangle)'s ZMP point while the one leg `moving` swings
/// from the stance `feet`: the four-feet centroid pulled into the standing triangle until it is
/// `margin` (m) from every edge ([`pull_inside`]). A margin of the ZMP square's half-diagonal, `foot_size / sqrt(2)`, just keeps
/// the square inside; the planner adds a clearance to it (the foot opposite the swinging one
/// carries a share of the weight growing with the point's distance from the diagonal).
pub fn walk_swing_point(feet: &[Vector2<f64>; 4], moving: &[Leg], margin: f64) -> Vector2<f64> {
    let tri: Vec<Vector2<f64>> = Leg::ALL.iter().filter(|l| !moving.contains(l)).map(|l| feet[l.index()]).collect();
    let c = centroid(feet);
    match tri.as_slice() {
        [a, b, d] => pull_inside(&[*a, *b, *d], c, margin),
        _ => c,
    }
}

/// The point nearest to `p` whose distance to every edge of the triangle `tri` is at least `margin`
/// (m): `p` itself when it is that deep inside; else its projection on the inset triangle, the
/// homothety of `tri` about its incentre with ratio `(r - margin) / r` (r the inradius); the
/// incentre when `margin >= r`.
pub fn pull_inside(tri: &[Vector2<f64>; 3], p: Vector2<f64>, margin: f64) -> Vector2<f64> {
    let [a, b, c] = *tri;
    let (la, lb, lc) = ((b - c).norm(), (c - a).norm(), (a - b).norm());
    let perimeter = la + lb + lc;
    let area2 = cross(&(b - a), &(c - a)).abs();
    if perimeter <= 0.0 || area2 <= 0.0 {
        return p;
    }
    let incentre = (a * la + b * lb + c * lc) / perimeter;
    let r = area2 / perimeter;
    if margin >= r {
        return incentre;
    }
    let k = (r - margin) / r;
    let v = [a, b, c].map(|v| incentre + (v - incentre) * k);
    let orient = cross(&(v[1] - v[0]), &(v[2] - v[0])).signum();
    let inside = (0..3).all(|i| cross(&(v[(i + 1) % 3] - v[i]), &(p - v[i])) * orient >= 0.0);
    if inside {
        return p;
    }
    (0..3)
        .map(|i| {
            let (s, e) = (v[i], v[(i + 1) % 3]);
            let d = e - s;
            let u = ((p - s).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            s + d * u
        })
        .min_by(|x, y| (x - p).norm().total_cmp(&(y - p).norm()))
        .unwrap_or(incentre)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(c: f64, b: f64) -> [Vector2<f64>; 4] {
        [Vector2::new(c, b), Vector2::new(0.0, b), Vector2::new(c, -b), Vector2::new(0.0, -b)]
    }

    #[test]
    fn crossing_of_a_rectangle_is_its_centre() {
        for (c, b, ox, oy) in [(0.9303, 0.259394, 0.0, 0.0), (0.74, 0.2, 3.0, -1.5)] {
            let mut f = rect(c, b);
            for p in f.iter_mut() {
                *p += Vector2::new(ox, oy);
            }
            let x = diagonal_crossing(&f).expect("rectangle diagonals cross");
            assert!((x - Vector2::new(ox + c / 2.0, oy)).norm() < 1e-14);
            assert!((centroid(&f) - x).norm() < 1e-14);
        }
    }

    #[test]
    fn crossing_of_a_sheared_stance_matches_the_line_equations() {
        // LH and RF moved by d: the crossing lies on the RH-LF line (y = -b + 2b x / c) and on the
        // moved LH-RF line (y - b = -2b (x - d) / c). Solving by hand: x = (c + d) / 2,
        // y = -b + b (c + d) / c = b d / c.
        let (c, b, d) = (0.8, 0.2, 0.1);
        let mut f = rect(c, b);
        f[Leg::LH.index()].x += d;
        f[Leg::RF.index()].x += d;
        let x = diagonal_crossing(&f).expect("crossing");
        assert!((x.x - (c + d) / 2.0).abs() < 1e-14);
        assert!((x.y - b * d / c).abs() < 1e-14);
    }

    #[test]
    fn parallel_or_degenerate_diagonals_give_none() {
        let z = Vector2::zeros();
        assert_eq!(diagonal_crossing(&[z; 4]), None);
        // all feet on one line: diagonals parallel
        let line = [Vector2::new(3.0, 0.0), Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.0), Vector2::new(1.0, 0.0)];
        assert_eq!(diagonal_crossing(&line), None);
        let mut nan = rect(1.0, 0.2);
        nan[0].x = f64::NAN;
        assert_eq!(diagonal_crossing(&nan), None);
        assert_eq!(support_point(GaitKind::Walk, &nan), None);
    }

    #[test]
    fn support_margin_of_rectangle_triangle_and_segment() {
        let (c, b) = (0.8, 0.2);
        let f = rect(c, b);
        let mid = Vector2::new(c / 2.0, 0.0);
        // rectangle: nearest edges are the long sides, b away
        assert!((support_margin(&f, &[], mid).expect("stance") - b).abs() < 1e-15);
        // outside by 0.1 beyond the front edge
        assert!((support_margin(&f, &[], Vector2::new(c + 0.1, 0.0)).expect("stance") + 0.1).abs() < 1e-15);
        // LH lifted: the centre lies on the RH-LF diagonal, the triangle's edge
        assert!(support_margin(&f, &[Leg::LH], mid).expect("stance").abs() < 1e-15);
        // trot swing: two feet, the centre is on the standing diagonal; off it, minus the distance
        assert!(support_margin(&f, &[Leg::LH, Leg::RF], mid).expect("stance").abs() < 1e-15);
        let off = Vector2::new(c / 2.0, 0.05);
        let dist = 0.05 * c / (c * c + 4.0 * b * b).sqrt(); // vertical gap times cos of the slope
        assert!((support_margin(&f, &[Leg::LH, Leg::RF], off).expect("stance") + dist).abs() < 1e-15);
        assert_eq!(support_margin(&f, &Leg::ALL, mid), None);
        // duplicated points do not break the hull
        let same = [Vector2::new(1.0, 1.0); 4];
        assert!((support_margin(&same, &[], Vector2::new(1.0, 2.0)).expect("stance") + 1.0).abs() < 1e-15);
    }
}
