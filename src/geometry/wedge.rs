//! Angles of the elementary triangular wedge OABC (Ros et al. 1995; paper eq. 2.1).
//!
//! tan α0 = tan γ0 · sin θ0 = tan β0 · tan θ0, with γ0 the rake angle, θ0 the lateral directional angle,
//! α0 the cutting angle and β0 the lateral vertical angle. All angles in radians.

use serde::Serialize;

/// The four wedge angles [rad].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Wedge {
    pub gamma0: f64,
    pub theta0: f64,
    pub alpha0: f64,
    pub beta0: f64,
}

impl Wedge {
    /// Solve eq. 2.1 for α0 and β0 from γ0 and θ0.
    pub fn from_rake_and_direction(gamma0: f64, theta0: f64) -> Wedge {
        let tan_alpha0 = gamma0.tan() * theta0.sin();
        let alpha0 = tan_alpha0.atan();
        let beta0 = (tan_alpha0 / theta0.tan()).atan();
        Wedge {
            gamma0,
            theta0,
            alpha0,
            beta0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults() {
        // γ0 = 30°, θ0 = 45°: tan α0 = tan30·sin45 = 0.408248 → α0 = 22.2077°; tan β0 = tan α0 / tan 45 → β0 = α0.
        let w = Wedge::from_rake_and_direction(30f64.to_radians(), 45f64.to_radians());
        assert!((w.alpha0.to_degrees() - 22.2077).abs() < 1e-4);
        assert!((w.beta0.to_degrees() - 22.2077).abs() < 1e-4);
    }

    #[test]
    fn other_angles_hand_computed() {
        // γ0 = 40°, θ0 = 30°: tan α0 = 0.839100·0.5 = 0.419550 → α0 = 22.7605°;
        // tan β0 = 0.419550 / 0.577350 = 0.726679 → β0 = 36.0052°.
        let w = Wedge::from_rake_and_direction(40f64.to_radians(), 30f64.to_radians());
        assert!((w.alpha0.to_degrees() - 22.7605).abs() < 1e-3);
        assert!((w.beta0.to_degrees() - 36.0052).abs() < 1e-3);
    }
}
