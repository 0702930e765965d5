//! Rolling friction models (docs/design.md §3): constant directional torque (EDEM standard / LIGGGHTS `cdt`)
//! and the elastic–plastic spring (LIGGGHTS `epsd2`, Iwashita & Oda 1998; Ai et al. 2011).

use super::hertz_mindlin::rotate_into_plane;
use super::vec3::{axpy, dot, norm2, scale, V3};

/// Lever arm of the `cdt` torque τ = −μr |Fn| L ω̂rel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LeverArm {
    /// EDEM: L = distance from the particle centre to the contact point (what the paper's μr = 0.2 means).
    ContactDistance,
    /// LIGGGHTS `cdt`: L = R* (R/2 for two equal spheres, R for a wall); paper's 0.2 is LIGGGHTS's 0.4.
    EffectiveRadius,
}

/// Which rolling-resistance model the contacts use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RollingModel {
    /// No rolling resistance.
    None,
    /// Constant directional torque τi = −μr |Fn| L ω̂rel (ω_rel = ωi − ωj).
    Cdt(LeverArm),
    /// Elastic–plastic spring: M += −kr ω_roll dt with kr = St R*², |M| ≤ μr |Fn| R*.
    Epsd2,
}

impl Default for RollingModel {
    /// The paper's EDEM model: `cdt` with the contact-distance lever arm.
    fn default() -> Self {
        RollingModel::Cdt(LeverArm::ContactDistance)
    }
}

/// `cdt` torque on self: −μr |Fn| L ω̂rel (zero when ω_rel = 0). Repeated lane by lane in
/// `dem/simulation/pair_kernel.rs` (`lane_law`; see `dem::contact`).
#[inline(always)]
pub fn cdt_torque(mu_r: f64, fn_abs: f64, lever: f64, w_rel: V3) -> V3 {
    let w2 = norm2(w_rel);
    if w2 == 0.0 {
        return [0.0; 3];
    }
    scale(w_rel, -mu_r * fn_abs * lever / w2.sqrt())
}

/// `epsd2` spring update; returns the torque on self (the partner gets the opposite).
/// `m` is the stored spring torque, `n` the contact normal, `w_rel` = ωi − ωj.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn epsd2_torque(
    m: &mut V3,
    n: V3,
    w_rel: V3,
    dt: f64,
    st: f64,
    r_eff: f64,
    mu_r: f64,
    fn_abs: f64,
) -> V3 {
    let w_roll = axpy(w_rel, -dot(w_rel, n), n);
    let kr = st * r_eff * r_eff;
    let mut t = rotate_into_plane(*m, n);
    t = axpy(t, -kr * dt, w_roll);
    let limit = mu_r * fn_abs * r_eff;
    let t2 = norm2(t);
    if t2 > limit * limit {
        t = scale(t, limit / t2.sqrt());
    }
    *m = t;
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdt_opposes_rotation_with_fixed_magnitude() {
        // Magnitude μr|Fn|L whatever |ω| (to rounding), direction −ω̂.
        let t = cdt_torque(0.2, 3.0, 0.01, [0.0, 5.0, 0.0]);
        assert!(
            t[0] == 0.0 && t[2] == 0.0 && (t[1] + 0.006).abs() < 1e-17,
            "{t:?}"
        );
        assert_eq!(cdt_torque(0.2, 3.0, 0.01, [0.0; 3]), [0.0; 3]);
    }

    #[test]
    fn epsd2_is_elastic_then_capped() {
        let n = [0.0, 0.0, 1.0];
        let mut m = [0.0; 3];
        // Small rotation: M = −kr Δθ exactly (elastic branch).
        let t = epsd2_torque(&mut m, n, [0.0, 1e-3, 0.0], 1e-3, 1e4, 1e-3, 0.2, 1.0);
        assert!((t[1] + 1e4 * 1e-6 * 1e-6).abs() < 1e-20);
        // Twisting about the normal does not load the rolling spring.
        let mut m2 = [0.0; 3];
        assert_eq!(
            epsd2_torque(&mut m2, n, [0.0, 0.0, 7.0], 1e-3, 1e4, 1e-3, 0.2, 1.0),
            [0.0; 3]
        );
        // Large rotation: capped at μr |Fn| R*.
        let t = epsd2_torque(&mut m, n, [0.0, 1e6, 0.0], 1e-3, 1e4, 1e-3, 0.2, 1.0);
        assert!((norm2(t).sqrt() - 0.2 * 1e-3).abs() < 1e-15);
    }
}
