//! One contact resolved with the full model: Hertz–Mindlin + tangential history + rolling + cohesion.
//! Used unchanged for particle–particle, particle–wall and particle–triangle contacts, so the three
//! agree by construction (tested by the wall/face/edge/vertex rebound test).
//!
//! The particle–particle case is written a second time, 8 contacts at a time in SIMD lanes, in
//! `dem/simulation/pair_kernel.rs` (`lane_law`; `pair_contact` there builds this law's input): the
//! same operations in the same order, so a change to `resolve` or to the functions it calls
//! (`hertz_mindlin`, `rolling::cdt_torque`, `cohesion::sphere_sphere_area_inv`) is made there too.
//! `every_pair_kernel_gives_the_same_bits` in `tests/suite/dem_state.rs` checks the two agree bit for bit.

use super::cohesion;
use super::hertz_mindlin::{normal_force, tangential_force};
use super::materials::PairParams;
use super::rolling::{cdt_torque, epsd2_torque, LeverArm, RollingModel};
use super::vec3::{axpy, cross, dot, norm2, scale, V3};

/// History carried by a contact from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactHistory {
    /// Tangential spring ξ [m] (partner relative to self).
    pub xi: V3,
    /// Rolling spring torque on self [N m] (`epsd2` only).
    pub mr: V3,
}

/// Geometry and kinematics of one contact, seen from "self" (always a particle).
pub(crate) struct ContactIn {
    /// Unit normal from self's centre toward the partner.
    pub n: V3,
    /// Overlap δ > 0 [m].
    pub delta: f64,
    pub r_eff: f64,
    pub m_eff: f64,
    /// Distance from self's centre to the contact point [m].
    pub ci: f64,
    /// Distance from the partner's centre to the contact point [m] (0 for walls and meshes).
    pub cj: f64,
    /// Velocity of the partner's contact point minus self's contact point [m/s].
    pub v_rel: V3,
    /// ω_self − ω_partner [rad/s].
    pub w_rel: V3,
    /// Cohesion contact area A [m²].
    pub area: f64,
}

/// What one contact does to self (and its partner).
pub(crate) struct ContactOut {
    /// Force on self [N]; the partner gets −f.
    pub f: V3,
    /// Torque on self about its centre [N m].
    pub t_self: V3,
    /// Torque on the partner about its centre [N m] (meaningful for particle partners).
    pub t_partner: V3,
    /// |Fn| of Hertz + damping (the Coulomb and rolling reference load) [N].
    pub fn_abs: f64,
    /// Tangential sliding distance this step |vt| dt [m] (Archard).
    pub slide: f64,
}

/// Resolves one contact (docs/design.md §3). The Coulomb and rolling limits use |Fn| of Hertz + damping,
/// without the cohesive pull (LIGGGHTS applies `sjkr` as a separate normal term).
#[inline(always)]
pub(crate) fn resolve(
    p: &PairParams,
    rolling: RollingModel,
    dt: f64,
    c: &ContactIn,
    xi: &mut V3,
    mr: &mut V3,
) -> ContactOut {
    let n = c.n;
    let vn = dot(c.v_rel, n);
    let (fn_s, sn, root_n) = normal_force(p.e_star, c.r_eff, c.m_eff, p.damp, c.delta, vn);
    let fn_abs = fn_s.abs();
    let vt = axpy(c.v_rel, -vn, n);
    // St = 8 G* sqrt(R* δ) = Sn · 4G*/E*, so sqrt(St m*) = sqrt(Sn m*) · sqrt(4G*/E*).
    let st = sn * p.t_ratio;
    let gt = p.damp * root_n * p.sqrt_t_ratio;
    let ft = tangential_force(xi, n, vt, dt, st, gt, p.mu, fn_abs);
    let f_coh = p.cohesion * c.area;
    let f = axpy(ft, f_coh - fn_s, n);
    let mut t_self = scale(cross(n, ft), c.ci);
    let mut t_partner = scale(cross(n, ft), c.cj);
    match rolling {
        RollingModel::None => {}
        RollingModel::Cdt(lever) => {
            if p.mu_r > 0.0 {
                let (ls, lp) = match lever {
                    LeverArm::ContactDistance => (c.ci, c.cj),
                    LeverArm::EffectiveRadius => (c.r_eff, c.r_eff),
                };
                let unit = cdt_torque(1.0, fn_abs * p.mu_r, 1.0, c.w_rel);
                t_self = axpy(t_self, ls, unit);
                t_partner = axpy(t_partner, -lp, unit);
            }
        }
        RollingModel::Epsd2 => {
            let m = epsd2_torque(mr, n, c.w_rel, dt, st, c.r_eff, p.mu_r, fn_abs);
            t_self = axpy(t_self, 1.0, m);
            t_partner = axpy(t_partner, -1.0, m);
        }
    }
    ContactOut {
        f,
        t_self,
        t_partner,
        fn_abs,
        slide: norm2(vt).sqrt() * dt,
    }
}

/// Cohesion area of a sphere–sphere contact at centre distance `d` = 1/`inv_d` (for the pair loop).
#[inline(always)]
pub(crate) fn pair_area(d: f64, inv_d: f64, ri: f64, rj: f64) -> f64 {
    cohesion::sphere_sphere_area_inv(d, inv_d, ri, rj)
}
