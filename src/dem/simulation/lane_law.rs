//! The contact law of [`crate::dem::contact::resolve`] for [`W`] contacts at once (the pair
//! kernel's lanes, [`super::pair_kernel`]).
//!
//! Each lane does exactly the floating-point operations of the scalar law in the same order (IEEE
//! `+ − × ÷ √` only; Rust never contracts to FMA), so every lane gives the scalar law's bits. Both
//! branches of each per-contact choice (Coulomb slip or stick, ω_rel = 0, μr > 0) are computed and
//! the right one is selected per lane.

use super::f64x8::{self as l8, F8, V8, W};
use crate::dem::materials::PairParams;
use crate::dem::rolling::{LeverArm, RollingModel};

/// The material-pair constants of [`W`] contacts.
pub(super) struct LaneParams {
    pub e_star: F8,
    pub damp: F8,
    pub mu: F8,
    pub mu_r: F8,
    pub cohesion: F8,
    pub t_ratio: F8,
    pub sqrt_t_ratio: F8,
}

impl LaneParams {
    /// The constants of material pair `pk[l]` in lane l (one load each when all lanes share one).
    #[inline(always)]
    pub fn gather(params: &[PairParams], pk: &[usize; W]) -> Self {
        let uniform = pk.iter().all(|&p| p == pk[0]);
        let par = |f: fn(&PairParams) -> f64| {
            if uniform {
                F8::splat(f(&params[pk[0]]))
            } else {
                F8::from_fn(|l| f(&params[pk[l]]))
            }
        };
        Self {
            e_star: par(|p| p.e_star),
            damp: par(|p| p.damp),
            mu: par(|p| p.mu),
            mu_r: par(|p| p.mu_r),
            cohesion: par(|p| p.cohesion),
            t_ratio: par(|p| p.t_ratio),
            sqrt_t_ratio: par(|p| p.sqrt_t_ratio),
        }
    }
}

/// [`crate::dem::contact::ContactIn`] of [`W`] contacts, with their tangential springs.
pub(super) struct LaneContact {
    pub n: V8,
    pub delta: F8,
    pub r_eff: F8,
    pub m_eff: F8,
    pub ci: F8,
    pub cj: F8,
    pub v_rel: V8,
    pub w_rel: V8,
    pub area: F8,
    /// Tangential spring ξ before the step.
    pub xi: V8,
}

/// What [`resolve`] gives per lane.
pub(super) struct LaneResolved {
    pub f: V8,
    pub t_self: V8,
    pub t_partner: V8,
    /// Tangential spring ξ after the step.
    pub xi: V8,
}

/// [`crate::dem::contact::resolve`] (Hertz–Mindlin normal force with damping, tangential history
/// with the Coulomb cap, cohesion, `cdt` rolling) per lane. `rolling` must not be `Epsd2`, whose
/// spring the lanes do not carry.
#[inline(always)]
pub(super) fn resolve(
    p: &LaneParams,
    rolling: RollingModel,
    dt: f64,
    c: &LaneContact,
) -> LaneResolved {
    debug_assert!(rolling != RollingModel::Epsd2);
    let zero = F8::splat(0.0);
    let (nrm, delta, r_eff, v_rel) = (c.n, c.delta, c.r_eff, c.v_rel);
    // hertz_mindlin::normal_force
    let vn = l8::dot(v_rel, nrm);
    let sq = (r_eff * delta).sqrt();
    let sn = F8::splat(2.0) * p.e_star * sq;
    let f_el = F8::splat(4.0 / 3.0) * p.e_star * sq * delta;
    let root = (sn * c.m_eff).sqrt();
    let fn_s = f_el + (-p.damp) * root * vn;
    let fn_abs = fn_s.abs();
    let vt = l8::axpy(v_rel, -vn, nrm);
    let st = sn * p.t_ratio;
    let gt = p.damp * root * p.sqrt_t_ratio;
    // hertz_mindlin::tangential_force: tangential history with the Coulomb cap
    let x = l8::axpy(c.xi, F8::splat(dt), vt);
    let x = l8::axpy(x, -l8::dot(x, nrm), nrm);
    let f_spring = l8::scale(x, st);
    let limit = p.mu * fn_abs;
    let fe2 = l8::norm2(f_spring);
    let slides = fe2.gt(limit * limit);
    let stick = l8::axpy(f_spring, gt, vt);
    // The cap's square root and division only when some lane slides (most groups stick): the
    // divider is the kernel's narrowest unit, and skipping selects what the select would.
    let (ft, x_new) = if slides.any() {
        let ratio = fe2.gt(zero).select(limit / fe2.sqrt(), zero);
        let x_cap = l8::scale(x, ratio);
        (
            slides.select3(l8::scale(x_cap, st), stick),
            slides.select3(x_cap, x),
        )
    } else {
        (stick, x)
    };
    let f = l8::axpy(ft, p.cohesion * c.area - fn_s, nrm);
    let nxf = l8::cross(nrm, ft);
    let mut t_self = l8::scale(nxf, c.ci);
    let mut t_partner = l8::scale(nxf, c.cj);
    if let RollingModel::Cdt(lever) = rolling {
        // rolling::cdt_torque
        let (ls, lp) = match lever {
            LeverArm::ContactDistance => (c.ci, c.cj),
            LeverArm::EffectiveRadius => (r_eff, r_eff),
        };
        let w2 = l8::norm2(c.w_rel);
        let s = -(fn_abs * p.mu_r) / w2.sqrt();
        let unit = w2.eq(zero).select3([zero; 3], l8::scale(c.w_rel, s));
        let rolls = p.mu_r.gt(zero);
        t_self = rolls.select3(l8::axpy(t_self, ls, unit), t_self);
        t_partner = rolls.select3(l8::axpy(t_partner, -lp, unit), t_partner);
    }
    LaneResolved {
        f,
        t_self,
        t_partner,
        xi: x_new,
    }
}
