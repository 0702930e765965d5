//! Hertz–Mindlin no-slip contact with restitution damping and LIGGGHTS `tangential history`
//! (docs/design.md §3; Di Renzo & Di Maio 2004; LIGGGHTS `normal_model_hertz.h`, `tangential_model_history.h`).
//!
//! Fn = 4/3 E* sqrt(R*) δ^(3/2); Sn = 2E* sqrt(R* δ); St = 8G* sqrt(R* δ);
//! Fn_d = −2 sqrt(5/6) β sqrt(Sn m*) vn; Ft = −St ξ, Ft_d = −2 sqrt(5/6) β sqrt(St m*) vt while sticking;
//! |Ft,elastic| ≤ μ|Fn|, and on sliding ξ is rescaled so that St|ξ| = μ|Fn| (no damping while sliding).
//! The spring is kept in the current tangent plane as LIGGGHTS does: ξ += vt dt, then ξ −= (ξ·n) n.
//!
//! Called through `dem::contact::resolve`; `dem/simulation/pair_kernel.rs` (`lane_law`) repeats
//! [`normal_force`] and [`tangential_force`] lane by lane, checked bit for bit by
//! `every_pair_kernel_gives_the_same_bits` (`tests/suite/dem_state.rs`).

use super::vec3::{axpy, dot, norm2, scale, V3};

/// Normal force scalar (positive = repulsive), the normal stiffness Sn and sqrt(Sn m*).
///
/// `vn` is the normal relative velocity (partner minus self, along the normal from self to partner:
/// negative while approaching); `damp` = −2 sqrt(5/6) β.
#[inline(always)]
pub fn normal_force(
    e_star: f64,
    r_eff: f64,
    m_eff: f64,
    damp: f64,
    delta: f64,
    vn: f64,
) -> (f64, f64, f64) {
    let sq = (r_eff * delta).sqrt();
    let sn = 2.0 * e_star * sq;
    let f_el = (4.0 / 3.0) * e_star * sq * delta;
    let root = (sn * m_eff).sqrt();
    let f_d = -damp * root * vn;
    (f_el + f_d, sn, root)
}

/// Elastic normal energy stored at overlap δ: ∫Fn dδ = 8/15 E* sqrt(R*) δ^(5/2) [J].
pub fn normal_energy(e_star: f64, r_eff: f64, delta: f64) -> f64 {
    (8.0 / 15.0) * e_star * r_eff.sqrt() * delta.powf(2.5)
}

/// Rotates a history vector into the plane normal to `n`, keeping its length (used by `epsd2`).
#[inline(always)]
pub fn rotate_into_plane(h: V3, n: V3) -> V3 {
    let l2 = norm2(h);
    if l2 == 0.0 {
        return h;
    }
    let p = axpy(h, -dot(h, n), n);
    let p2 = norm2(p);
    if p2 == 0.0 {
        return [0.0; 3];
    }
    scale(p, (l2 / p2).sqrt())
}

/// Result of the tangential update.
pub struct Tangential {
    /// Tangential force on self [N].
    pub force: V3,
    /// Tangential stiffness St [N/m].
    pub st: f64,
}

/// Updates the tangential spring `xi` (relative tangential displacement of the partner at the contact)
/// with the tangential relative velocity `vt` over `dt`, and returns the tangential force on self.
/// `st` = 8 G* sqrt(R* δ); `gt` = −2 sqrt(5/6) β sqrt(St m*) (the sticking damping coefficient).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn tangential_force(
    xi: &mut V3,
    n: V3,
    vt: V3,
    dt: f64,
    st: f64,
    gt: f64,
    mu: f64,
    fn_abs: f64,
) -> V3 {
    // LIGGGHTS `tangential_model_history.h`: ξ += vt dt, then drop its normal component.
    let mut x = axpy(*xi, dt, vt);
    x = axpy(x, -dot(x, n), n);
    let f_el = scale(x, st);
    let limit = mu * fn_abs;
    let fe2 = norm2(f_el);
    let force = if fe2 > limit * limit {
        // Sliding: cap the spring at the Coulomb limit, no damping (LIGGGHTS tangential history).
        let ratio = if fe2 > 0.0 { limit / fe2.sqrt() } else { 0.0 };
        x = scale(x, ratio);
        scale(x, st)
    } else {
        axpy(f_el, gt, vt)
    };
    *xi = x;
    force
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_force_is_hertz_without_velocity() {
        // Fn(δ) = 4/3 E* sqrt(R*) δ^1.5 exactly when vn = 0; Sn = dFn/dδ (checked by central difference, 1e-6).
        let (e, r, d) = (5.0e7, 1.0e-3, 2.0e-6);
        let (f, sn, _) = normal_force(e, r, 1e-4, 0.5, d, 0.0);
        assert!((f - 4.0 / 3.0 * e * r.sqrt() * d.powf(1.5)).abs() < 1e-12 * f);
        let h = 1e-10;
        let fp = normal_force(e, r, 1e-4, 0.5, d + h, 0.0).0;
        let fm = normal_force(e, r, 1e-4, 0.5, d - h, 0.0).0;
        assert!(((fp - fm) / (2.0 * h) - sn).abs() < 1e-6 * sn);
        // Energy derivative equals the force (central difference, 1e-6).
        let de = (normal_energy(e, r, d + h) - normal_energy(e, r, d - h)) / (2.0 * h);
        assert!((de - f).abs() < 1e-6 * f);
    }

    #[test]
    fn tangential_spring_caps_at_coulomb_and_resets_history() {
        let n = [0.0, 0.0, 1.0];
        let mut xi = [0.0; 3];
        // Large tangential slip: force must be exactly μ|Fn| and the history St|ξ| = μ|Fn| (reset rule).
        let st = 2.5e2;
        let t = tangential_force(&mut xi, n, [10.0, 0.0, 0.0], 1e-3, st, 0.1, 0.5, 2.0);
        let f = norm2(t).sqrt();
        assert!((f - 1.0).abs() < 1e-12);
        assert!((norm2(xi).sqrt() * st - 1.0).abs() < 1e-12);
        // Small slip sticks: elastic spring plus damping gt·vt, with the normal part of vt dropped.
        let mut xi = [0.0; 3];
        let t = tangential_force(&mut xi, n, [1e-3, 0.0, 0.0], 1e-3, st, 0.1, 0.5, 2.0);
        assert!((t[0] - (st * 1e-6 + 0.1 * 1e-3)).abs() < 1e-15 && t[2] == 0.0);
        // A tilted history is rotated into the tangent plane with its length kept.
        let h = rotate_into_plane([1.0, 0.0, 1.0], n);
        assert!(h[2].abs() < 1e-15 && (h[0] - 2f64.sqrt()).abs() < 1e-12);
    }
}
