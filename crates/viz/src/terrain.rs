//! The ground of a trial as the pictures draw it: static boxes on a ground plane, and the height of
//! their top surface (where footholds, ZMP and the commanded path are drawn).

use crate::geom::{add, mul_mv, Vec3};
use serde::{Deserialize, Serialize};

/// One static box of the terrain (what `quadgait-terrain`'s `Block` describes), drawn shaded in
/// [`crate::TERRAIN_COLOUR`]: `p_world = center + rotation * p_box` for `p_box` in `[-h, h]` per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TerrainBox {
    /// Centre in the world (m).
    pub center: [f64; 3],
    /// Half extents along the box's own axes (m), each > 0.
    pub half_extents: [f64; 3],
    /// Rotation box -> world, row-major (`rotation[row][col]`): orthonormal, determinant +1.
    pub rotation: [[f64; 3]; 3],
}

impl TerrainBox {
    /// A box aligned with the world axes: centre (m, world) and half extents (m).
    pub fn axis_aligned(center: [f64; 3], half_extents: [f64; 3]) -> TerrainBox {
        TerrainBox { center, half_extents, rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] }
    }

    /// The eight corners in the world (m); corner `i` has box coordinate `k` at `+h` when bit `k` of
    /// `i` is set, else at `-h`.
    pub fn corners(&self) -> [Vec3; 8] {
        let h = self.half_extents;
        std::array::from_fn(|i| {
            let s = |k: usize| if i & (1 << k) == 0 { -h[k] } else { h[k] };
            add(self.center, mul_mv(&self.rotation, [s(0), s(1), s(2)]))
        })
    }

    /// The top of the box over (x, y): the highest z (m) at which the vertical line through (x, y) is
    /// inside the box, `None` if the line misses it.
    pub fn top_at(&self, x: f64, y: f64) -> Option<f64> {
        let (r, c, h) = (&self.rotation, self.center, self.half_extents);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            // box coordinate k along the line q(z) = (x, y, z): p = R^T (q - c) = p0 + z d
            let p0 = r[0][k] * (x - c[0]) + r[1][k] * (y - c[1]) - r[2][k] * c[2];
            let d = r[2][k];
            if d.abs() < 1e-12 {
                if p0.abs() > h[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-h[k] - p0) / d, (h[k] - p0) / d);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
        (lo <= hi).then_some(hi)
    }

    /// Whether every number is finite, the half extents positive and the rotation a rotation
    /// (orthonormal and det +1 to 1e-6).
    pub(crate) fn is_valid(&self) -> bool {
        let r = &self.rotation;
        let finite = self.center.iter().chain(r.iter().flatten()).all(|v| v.is_finite());
        let sizes = self.half_extents.iter().all(|&h| crate::positive(h));
        let ortho = (0..3).all(|i| {
            (0..3).all(|j| {
                let dot: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                (dot - f64::from(u8::from(i == j))).abs() < 1e-6
            })
        });
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        finite && sizes && ortho && det > 0.0
    }
}

/// The top surface of a ground: the plane at `plane_z` and the boxes on it, with each box's extent in
/// x and y to skip it quickly.
pub(crate) struct Surface<'a> {
    plane_z: f64,
    boxes: Vec<(&'a TerrainBox, [f64; 4])>,
}

impl<'a> Surface<'a> {
    pub fn new(plane_z: f64, boxes: &'a [TerrainBox]) -> Surface<'a> {
        let boxes = boxes
            .iter()
            .map(|b| {
                let mut e = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
                for p in b.corners() {
                    e = [e[0].min(p[0]), e[1].max(p[0]), e[2].min(p[1]), e[3].max(p[1])];
                }
                (b, e)
            })
            .collect();
        Surface { plane_z, boxes }
    }

    /// Height of the ground at (x, y) (m): the highest box top over it, or the plane. Exactly
    /// `plane_z` where no box is (0.0 for a flat ground).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let mut z = self.plane_z;
        for (b, e) in &self.boxes {
            if x < e[0] || x > e[1] || y < e[2] || y > e[3] {
                continue;
            }
            if let Some(top) = b.top_at(x, y) {
                z = z.max(top);
            }
        }
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::rpy_to_matrix;

    #[test]
    fn top_of_an_axis_aligned_box_is_its_upper_face_inside_and_nothing_outside() {
        let b = TerrainBox::axis_aligned([1.0, 0.5, -0.2], [0.5, 0.25, 0.3]);
        assert!((b.top_at(1.2, 0.6).expect("inside") - 0.1).abs() < 1e-12);
        assert_eq!(b.top_at(1.6, 0.5), None);
        assert_eq!(b.top_at(1.0, 0.8), None);
        let c = b.corners();
        let near = |a: Vec3, b: Vec3| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-12);
        assert!(near(c[0], [0.5, 0.25, -0.5]) && near(c[7], [1.5, 0.75, 0.1]), "{c:?}");
        assert!(near(c[1], [1.5, 0.25, -0.5]) && near(c[4], [0.5, 0.25, 0.1]), "{c:?}");
        assert!(b.is_valid());
        assert!(!TerrainBox { half_extents: [0.5, 0.0, 0.3], ..b }.is_valid());
        assert!(!TerrainBox { rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], ..b }.is_valid());
    }

    #[test]
    fn top_of_a_tilted_slab_climbs_with_its_slope() {
        // a slab turned by -10 deg about y (its +x climbs), top face through the origin
        let a = 10f64.to_radians();
        let r = rpy_to_matrix([0.0, -a, 0.0]);
        let h = [5.0, 2.0, 0.25];
        let center = [-r[0][2] * h[2], -r[1][2] * h[2], -r[2][2] * h[2]];
        let b = TerrainBox { center, half_extents: h, rotation: r };
        assert!(b.is_valid());
        for x in [-1.0, 0.0, 0.7, 2.0] {
            let top = b.top_at(x, 0.3).expect("over the slab");
            assert!((top - a.tan() * x).abs() < 1e-12, "x {x}: top {top}");
        }
        let s = Surface::new(-3.0, std::slice::from_ref(&b));
        assert!((s.height(1.0, 0.0) - a.tan()).abs() < 1e-12);
        assert_eq!(s.height(1.0, 2.5), -3.0, "beside the slab: the plane");
        assert_eq!(Surface::new(0.0, &[]).height(0.3, -0.2), 0.0);
    }
}
