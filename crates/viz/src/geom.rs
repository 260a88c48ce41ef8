//! Small 3D math and primitive meshes, f64, row-major 3x3 matrices.

use crate::{Pose, Shape};

/// A 3-vector (m, or unitless for directions).
pub type Vec3 = [f64; 3];
/// A row-major 3x3 matrix: `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
/// `a / |a|`; the zero vector stays zero (never NaN).
pub(crate) fn normalize(a: Vec3) -> Vec3 {
    let n = dot(a, a).sqrt();
    if n > 1e-300 {
        scale(a, 1.0 / n)
    } else {
        [0.0; 3]
    }
}
/// `m * v`.
pub(crate) fn mul_mv(m: &Mat3, v: Vec3) -> Vec3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
/// `a * b`.
pub(crate) fn mul_mm(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

/// URDF roll-pitch-yaw to a rotation matrix: `R = Rz(yaw) * Ry(pitch) * Rx(roll)`.
pub fn rpy_to_matrix(rpy: [f64; 3]) -> Mat3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Unit quaternion `[w, x, y, z]` to a rotation matrix (the quaternion is normalised first;
/// a zero quaternion gives the identity):
/// `R = I + 2w[v]x + 2[v]x^2` with `v = (x, y, z)`.
pub fn quat_to_matrix(q: [f64; 4]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n.is_nan() || n <= 1e-12 {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// A rigid transform `p' = r * p + t`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Xf {
    pub r: Mat3,
    pub t: Vec3,
}

impl Xf {
    pub fn from_pose(p: &Pose) -> Self {
        let q = p.rotation.map(f64::from);
        Xf { r: quat_to_matrix(q), t: p.position.map(f64::from) }
    }
    pub fn from_origin(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Xf { r: rpy_to_matrix(rpy), t: xyz }
    }
    /// `self * other`.
    pub fn compose(&self, o: &Xf) -> Xf {
        Xf { r: mul_mm(&self.r, &o.r), t: add(mul_mv(&self.r, o.t), self.t) }
    }
    pub fn apply(&self, p: Vec3) -> Vec3 {
        add(mul_mv(&self.r, p), self.t)
    }
}

/// Triangles of a primitive in its own frame, counter-clockwise seen from outside.
pub(crate) fn shape_mesh(shape: &Shape) -> Vec<[Vec3; 3]> {
    match *shape {
        Shape::Box { size } => box_mesh(scale(size, 0.5)),
        Shape::Cylinder { radius, length } => cylinder_mesh(radius, 0.5 * length, 16),
        Shape::Sphere { radius } => sphere_mesh(radius, 14, 8),
    }
}

fn quad(out: &mut Vec<[Vec3; 3]>, a: Vec3, b: Vec3, c: Vec3, d: Vec3) {
    out.push([a, b, c]);
    out.push([a, c, d]);
}

/// Box with half extents `h`.
pub(crate) fn box_mesh(h: Vec3) -> Vec<[Vec3; 3]> {
    let mut out = Vec::with_capacity(12);
    let c = |sx: f64, sy: f64, sz: f64| [sx * h[0], sy * h[1], sz * h[2]];
    quad(&mut out, c(1., -1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(1., -1., 1.)); // +x
    quad(&mut out, c(-1., 1., -1.), c(-1., -1., -1.), c(-1., -1., 1.), c(-1., 1., 1.)); // -x
    quad(&mut out, c(1., 1., -1.), c(-1., 1., -1.), c(-1., 1., 1.), c(1., 1., 1.)); // +y
    quad(&mut out, c(-1., -1., -1.), c(1., -1., -1.), c(1., -1., 1.), c(-1., -1., 1.)); // -y
    quad(&mut out, c(-1., -1., 1.), c(1., -1., 1.), c(1., 1., 1.), c(-1., 1., 1.)); // +z
    quad(&mut out, c(-1., 1., -1.), c(1., 1., -1.), c(1., -1., -1.), c(-1., -1., -1.)); // -z
    out
}

/// Cylinder of radius `r` and half length `hl` along z, `n` sides.
pub(crate) fn cylinder_mesh(r: f64, hl: f64, n: usize) -> Vec<[Vec3; 3]> {
    let mut out = Vec::with_capacity(4 * n);
    let p = |i: usize, z: f64| {
        let a = std::f64::consts::TAU * (i % n) as f64 / n as f64;
        [r * a.cos(), r * a.sin(), z]
    };
    for i in 0..n {
        quad(&mut out, p(i, -hl), p(i + 1, -hl), p(i + 1, hl), p(i, hl));
        out.push([[0.0, 0.0, hl], p(i, hl), p(i + 1, hl)]);
        out.push([[0.0, 0.0, -hl], p(i + 1, -hl), p(i, -hl)]);
    }
    out
}

/// UV sphere of radius `r`, `nl` longitudes and `nt` latitude bands.
pub(crate) fn sphere_mesh(r: f64, nl: usize, nt: usize) -> Vec<[Vec3; 3]> {
    let mut out = Vec::with_capacity(2 * nl * nt);
    let p = |i: usize, j: usize| {
        let lon = std::f64::consts::TAU * (i % nl) as f64 / nl as f64;
        let lat = std::f64::consts::PI * (j as f64 / nt as f64 - 0.5);
        [r * lat.cos() * lon.cos(), r * lat.cos() * lon.sin(), r * lat.sin()]
    };
    for j in 0..nt {
        for i in 0..nl {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if j > 0 {
                out.push([a, b, c]);
            }
            if j + 1 < nt {
                out.push([a, c, d]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
    }

    #[test]
    fn rpy_matches_elementary_rotations() {
        // roll 90 deg maps y to z; pitch 90 deg maps z to x; yaw 90 deg maps x to y.
        let rx = rpy_to_matrix([std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        assert!(close(mul_mv(&rx, [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]));
        let ry = rpy_to_matrix([0.0, std::f64::consts::FRAC_PI_2, 0.0]);
        assert!(close(mul_mv(&ry, [0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]));
        let rz = rpy_to_matrix([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!(close(mul_mv(&rz, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        // order: Rz*Ry*Rx applied to x: Rx keeps x, Ry(90) maps x to -z, Rz keeps -z.
        let r = rpy_to_matrix([0.3, std::f64::consts::FRAC_PI_2, 0.7]);
        assert!(close(mul_mv(&r, [1.0, 0.0, 0.0]), [0.0, 0.0, -1.0]));
    }

    #[test]
    fn quaternion_matches_axis_angle() {
        // rotation of angle a about z: q = (cos a/2, 0, 0, sin a/2)
        let a: f64 = 0.8;
        let m = quat_to_matrix([(a / 2.0).cos(), 0.0, 0.0, (a / 2.0).sin()]);
        assert!(close(mul_mv(&m, [1.0, 0.0, 0.0]), [a.cos(), a.sin(), 0.0]));
        // an unnormalised quaternion gives the same matrix
        let m2 = quat_to_matrix([3.0 * (a / 2.0).cos(), 0.0, 0.0, 3.0 * (a / 2.0).sin()]);
        assert!(close(m[0], m2[0]) && close(m[1], m2[1]));
        // zero quaternion: identity, no NaN
        let id = quat_to_matrix([0.0; 4]);
        assert!(close(id[0], [1.0, 0.0, 0.0]));
    }

    /// Signed volume by the divergence theorem: sum over triangles of a.(b x c)/6.
    fn volume(tris: &[[Vec3; 3]]) -> f64 {
        tris.iter().map(|t| dot(t[0], cross(t[1], t[2]))).sum::<f64>() / 6.0
    }

    #[test]
    fn meshes_are_closed_and_outward() {
        // box: exact volume, positive sign means outward winding
        let v = volume(&box_mesh([0.1, 0.2, 0.3]));
        assert!((v - 0.2 * 0.4 * 0.6).abs() < 1e-12, "box volume {v}");
        // cylinder with n sides: prism volume n/2 r^2 sin(2pi/n) * length
        let n = 16;
        let v = volume(&cylinder_mesh(0.05, 0.1, n));
        let exact = 0.5 * n as f64 * 0.05f64.powi(2) * (std::f64::consts::TAU / n as f64).sin() * 0.2;
        assert!((v - exact).abs() < 1e-12, "cylinder volume {v} vs {exact}");
        // sphere: positive and within 15% of 4/3 pi r^3 (coarse tessellation is smaller)
        let v = volume(&sphere_mesh(0.1, 14, 8));
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
        assert!(v > 0.85 * exact && v < exact, "sphere volume {v} vs {exact}");
    }
}
