//! The cylindroid surface swept by the parabolic directrix (Ros et al. 1995; paper eq. 2.5, m = 1):
//!
//! y(x, z) = (z − q)² / (2p) − x / tan θ(z),  θ(z) = θ0 + Δθ (z / zmax)²,  p = q tan α0 (eq. 2.2).
//!
//! The surface is the graph y = Y(x, z) over the profile plane XOZ; its area element is
//! dS = sqrt(1 + Y_x² + Y_z²) dx dz. Lengths in metres, angles in radians.

use serde::Serialize;

/// Parameters of the directrix surface (SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Directrix {
    /// Lateral directional angle at the cutting edge θ0 [rad].
    pub theta0: f64,
    /// Increase of θ from the cutting edge to zmax, Δθ [rad].
    pub dtheta: f64,
    /// Height of the parabola vertex q [m].
    pub q: f64,
    /// Parabola parameter p = q tan α0 [m].
    pub p: f64,
    /// Height at which θ reaches θ0 + Δθ [m].
    pub zmax: f64,
}

impl Directrix {
    /// Build from the wedge's cutting angle α0 (eq. 2.2: p = q tan α0).
    pub fn new(theta0: f64, dtheta: f64, q: f64, alpha0: f64, zmax: f64) -> Directrix {
        Directrix {
            theta0,
            dtheta,
            q,
            p: q * alpha0.tan(),
            zmax,
        }
    }

    /// θ(z) = θ0 + Δθ (z/zmax)².
    #[inline]
    pub fn theta(&self, z: f64) -> f64 {
        let s = z / self.zmax;
        self.theta0 + self.dtheta * s * s
    }

    /// dθ/dz = 2 Δθ z / zmax².
    #[inline]
    pub fn dtheta_dz(&self, z: f64) -> f64 {
        2.0 * self.dtheta * z / (self.zmax * self.zmax)
    }

    /// Surface height along travel, y = Y(x, z) (eq. 2.5).
    #[inline]
    pub fn y(&self, x: f64, z: f64) -> f64 {
        let dz = z - self.q;
        dz * dz / (2.0 * self.p) - x / self.theta(z).tan()
    }

    /// Partial derivatives (Y_x, Y_z).
    #[inline]
    pub fn gradient(&self, x: f64, z: f64) -> (f64, f64) {
        let th = self.theta(z);
        let s = th.sin();
        let yx = -1.0 / th.tan();
        let yz = (z - self.q) / self.p + x * self.dtheta_dz(z) / (s * s);
        (yx, yz)
    }

    /// Area element dS / (dx dz) = sqrt(1 + Y_x² + Y_z²).
    #[inline]
    pub fn area_density(&self, x: f64, z: f64) -> f64 {
        let (yx, yz) = self.gradient(x, z);
        (1.0 + yx * yx + yz * yz).sqrt()
    }

    /// The 3D surface point over (x, z): (x, Y(x, z), z).
    #[inline]
    pub fn point(&self, x: f64, z: f64) -> [f64; 3] {
        [x, self.y(x, z), z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Directrix {
        let alpha0 = (30f64.to_radians().tan() * 45f64.to_radians().sin()).atan();
        Directrix::new(45f64.to_radians(), 17f64.to_radians(), 0.250, alpha0, 0.3)
    }

    #[test]
    fn parabola_parameter() {
        // p = 250 mm · tan 22.2077° = 102.062 mm (docs/design.md §2).
        assert!((paper().p - 0.102062).abs() < 1e-6);
    }

    #[test]
    fn hand_computed_points() {
        let d = paper();
        // At the share point O: y = q²/(2p) = 0.0625/0.204124 = 0.306186 m.
        assert!((d.y(0.0, 0.0) - 0.306186).abs() < 1e-6);
        // At (x, z) = (0.1, 0.15): θ = 45° + 17°·0.25 = 49.25°, tan = 1.160672;
        // y = 0.01/0.204124 − 0.1/1.160672 = 0.048990 − 0.086157 = −0.037167.
        assert!((d.y(0.1, 0.15) + 0.037167).abs() < 1e-5);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let d = paper();
        for &(x, z) in &[(0.0, 0.0), (0.1, 0.15), (0.3, 0.25), (0.45, 0.1)] {
            let h = 1e-6;
            let fx = (d.y(x + h, z) - d.y(x - h, z)) / (2.0 * h);
            let fz = (d.y(x, z + h) - d.y(x, z - h)) / (2.0 * h);
            let (gx, gz) = d.gradient(x, z);
            assert!((fx - gx).abs() < 1e-7, "Y_x at ({x},{z})");
            assert!((fz - gz).abs() < 1e-7, "Y_z at ({x},{z})");
        }
    }
}
