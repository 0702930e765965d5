//! Time-step estimates (docs/design.md §3): Rayleigh time T_R = π R sqrt(ρ/G) / (0.1631 ν + 0.8766)
//! and Hertz contact duration T_h = 2.87 (m*² / (R* E*² v))^(1/5) (Johnson 1985 §11.4).

use std::f64::consts::PI;

use super::error::{check_positive, check_range, DemResult};

/// Rayleigh wave time of a sphere of radius `r` [s].
pub fn rayleigh_time(radius: f64, density: f64, shear_modulus: f64, poisson: f64) -> f64 {
    PI * radius * (density / shear_modulus).sqrt() / (0.1631 * poisson + 0.8766)
}

/// Hertz contact duration of an elastic impact at relative normal speed `v` [s].
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    2.87 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2)
}

/// What the engine accepts as a stable time step, and when it declares a blow-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimits {
    /// dt ≤ this × T_R of the smallest particle (EDEM guidance 0.2–0.4; default 0.4).
    pub max_rayleigh_fraction: f64,
    /// dt ≤ T_h / this for the stiffest pair at `impact_speed` (default 8 steps per contact).
    pub min_steps_per_contact: f64,
    /// Relative speed at which the Hertz criterion is evaluated [m/s] (default 5).
    pub impact_speed: f64,
    /// A contact overlap beyond this fraction of the smaller radius is a blow-up (default 0.25).
    pub max_overlap_fraction: f64,
    /// A particle faster than this is a blow-up [m/s] (default 100).
    pub max_speed: f64,
    /// Kinetic energy may grow at most this factor per step above the floor (default 10).
    pub ke_jump_factor: f64,
    /// Speed scale of the kinetic-energy floor [m/s] (default 0.01): jumps are judged only above
    /// ½ Σm v_floor², so a bed starting from rest under gravity is not a blow-up.
    pub ke_floor_speed: f64,
}

impl Default for StabilityLimits {
    fn default() -> Self {
        Self {
            max_rayleigh_fraction: 0.4,
            min_steps_per_contact: 8.0,
            impact_speed: 5.0,
            max_overlap_fraction: 0.25,
            max_speed: 100.0,
            ke_jump_factor: 10.0,
            ke_floor_speed: 0.01,
        }
    }
}

impl StabilityLimits {
    pub(crate) fn validate(&self) -> DemResult<()> {
        check_range(
            "max_rayleigh_fraction",
            self.max_rayleigh_fraction,
            1e-6,
            1.0,
        )?;
        check_range(
            "min_steps_per_contact",
            self.min_steps_per_contact,
            1.0,
            1e6,
        )?;
        check_positive("impact_speed", self.impact_speed)?;
        check_range("max_overlap_fraction", self.max_overlap_fraction, 1e-6, 1.0)?;
        check_positive("max_speed", self.max_speed)?;
        check_range("ke_jump_factor", self.ke_jump_factor, 1.0, 1e12)?;
        check_range("ke_floor_speed", self.ke_floor_speed, 0.0, 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_time_of_the_benchmark_soil() {
        // LIGGGHTS bench README: R = 5 mm, ρ = 2600, E = 1e8, ν = 0.3 → dt = 0.2 T_R = 2.7908e-5 s
        // (its quoted 5 digits: tolerance 1e-4 relative).
        let g = 1e8 / (2.0 * 1.3);
        let tr = rayleigh_time(0.005, 2600.0, g, 0.3);
        assert!((0.2 * tr / 2.7908e-5 - 1.0).abs() < 1e-4, "{}", 0.2 * tr);
    }

    #[test]
    fn hertz_time_scales_with_speed_to_minus_one_fifth() {
        let t1 = hertz_contact_time(1e-4, 1e-3, 5e7, 1.0);
        let t32 = hertz_contact_time(1e-4, 1e-3, 5e7, 32.0);
        assert!((t1 / t32 - 2.0).abs() < 1e-12);
        assert!(StabilityLimits::default().validate().is_ok());
    }
}
