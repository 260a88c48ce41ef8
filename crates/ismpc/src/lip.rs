//! Linear inverted pendulum (LIP) in closed form.

use crate::MpcError;

/// Gravity acceleration used throughout, m/s^2.
pub const GRAVITY: f64 = 9.81;

/// LIP of constant CoM height `h_c`: `x'' = eta^2 (x - z) + d`, `eta = sqrt(g / h_c)` (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lip {
    eta: f64,
}

impl Lip {
    /// LIP for a CoM height `com_height` (m, finite, > 0): `eta = sqrt(9.81 / com_height)`.
    pub fn new(com_height: f64) -> Result<Self, MpcError> {
        if !(com_height.is_finite() && com_height > 0.0) {
            return Err(MpcError::InvalidConfig {
                field: "com_height",
                reason: format!("must be finite and > 0 m, got {com_height}"),
            });
        }
        Ok(Self { eta: (GRAVITY / com_height).sqrt() })
    }

    /// Natural frequency `eta = sqrt(g / h_c)`, 1/s.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    /// [`integrate`] with this pendulum's `eta`.
    pub fn step(&self, x: f64, xd: f64, z: f64, zd: f64, d: f64, dt: f64) -> (f64, f64) {
        integrate(self.eta, x, xd, z, zd, d, dt)
    }
}

/// Exact solution of `x'' = eta^2 (x - z(t)) + d` over `[0, dt]` for a ZMP moving linearly,
/// `z(t) = z + zd t` (m, m/s), and a constant extra CoM acceleration `d` (m/s^2).
///
/// With `y = x - (z + zd t - d / eta^2)` (the particular solution removed), `y'' = eta^2 y`, so
/// ```text
/// x(dt)  = z + zd dt - d/eta^2 + y0 cosh(eta dt) + (y0'/eta) sinh(eta dt)
/// xd(dt) = zd + eta y0 sinh(eta dt) + y0' cosh(eta dt)
/// y0 = x - z + d/eta^2,  y0' = xd - zd
/// ```
/// Returns `(x(dt), xd(dt))` in m and m/s. `eta` is in 1/s, `dt` in s.
pub fn integrate(eta: f64, x: f64, xd: f64, z: f64, zd: f64, d: f64, dt: f64) -> (f64, f64) {
    let offset = d / (eta * eta);
    let y0 = x - z + offset;
    let yd0 = xd - zd;
    let (s, c) = ((eta * dt).sinh(), (eta * dt).cosh());
    let x1 = z + zd * dt - offset + y0 * c + yd0 / eta * s;
    let xd1 = zd + eta * y0 * s + yd0 * c;
    (x1, xd1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RK4 of `x'' = eta^2 (x - z - zd t) + d` with a 1e-5 s step, independent of the closed form.
    fn rk4(eta: f64, x: f64, xd: f64, z: f64, zd: f64, d: f64, dt: f64) -> (f64, f64) {
        let h = 1e-5;
        let f = |t: f64, s: [f64; 2]| [s[1], eta * eta * (s[0] - z - zd * t) + d];
        let n = (dt / h).round() as usize;
        let h = dt / n as f64;
        let mut s = [x, xd];
        for k in 0..n {
            let t = k as f64 * h;
            let k1 = f(t, s);
            let k2 = f(t + h / 2.0, [s[0] + h / 2.0 * k1[0], s[1] + h / 2.0 * k1[1]]);
            let k3 = f(t + h / 2.0, [s[0] + h / 2.0 * k2[0], s[1] + h / 2.0 * k2[1]]);
            let k4 = f(t + h, [s[0] + h * k3[0], s[1] + h * k3[1]]);
            for i in 0..2 {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        (s[0], s[1])
    }

    #[test]
    fn closed_form_matches_rk4_with_and_without_disturbance() {
        let lip = Lip::new(0.56).unwrap();
        let cases = [
            (0.1, 0.0, 0.0, 0.0, 0.0, 0.3),
            (0.02, -0.1, 0.05, 0.2, 0.0, 0.5),
            (0.0, 0.3, 0.01, -0.4, 0.5, 0.8),
            (-0.05, 0.0, 0.0, 0.0, -0.4, 1.0),
        ];
        for (x, xd, z, zd, d, dt) in cases {
            let (xc, xdc) = lip.step(x, xd, z, zd, d, dt);
            let (xr, xdr) = rk4(lip.eta(), x, xd, z, zd, d, dt);
            assert!((xc - xr).abs() < 1e-9 * (1.0 + xr.abs()), "x {xc} vs {xr}");
            assert!((xdc - xdr).abs() < 1e-9 * (1.0 + xdr.abs()), "xd {xdc} vs {xdr}");
        }
    }

    #[test]
    fn zmp_under_com_at_rest_stays_at_rest() {
        // Hand-worked: x = z, xd = zd = d = 0 is an equilibrium.
        let (x, xd) = integrate(4.0, 0.3, 0.0, 0.3, 0.0, 0.0, 2.0);
        assert!((x - 0.3).abs() < 1e-15 && xd.abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_height() {
        for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(Lip::new(h), Err(MpcError::InvalidConfig { field: "com_height", .. })));
        }
    }
}
