//! Particle–particle contacts of one force block: the engine's hot loop.
//!
//! The block's pairs are taken in chunks of [`CHUNK`]. Pass A scans a chunk in list order: distance
//! test, history reset of pairs that separated, and the offsets of the touching pairs (written
//! unconditionally, counted by the test, so there is no data-dependent branch). Pass B resolves the
//! touching pairs with the full law of docs/design.md §3, [`W`] contacts at a time in SIMD lanes
//! (AVX-512, AVX2 or SSE2, picked at run time), and adds each contact's shares into the particle
//! sums in list order.
//!
//! Lanes are different contacts, each doing exactly the floating-point operations of the scalar law
//! ([`resolve`], with [`pair_contact`]) in the same order (IEEE `+ − × ÷ √` only; Rust never contracts
//! to FMA), so the lane kernel is bit-identical to the scalar one on every instruction set.
//! The scalar kernel is kept for the `epsd2` rolling spring and as the reference.
//!
//! The contact law therefore lives in two places: the scalar law in `dem/contact.rs` ([`resolve`])
//! with its parts in `dem/hertz_mindlin.rs` (normal force, tangential spring), `dem/rolling.rs`
//! (`cdt_torque`) and `dem/cohesion.rs` (`sphere_sphere_area_inv`), and its lane copy here
//! ([`lane_law`], whose comments name the scalar function each part repeats). A change to one is
//! made in the other; `every_pair_kernel_gives_the_same_bits` in `tests/suite/dem_state.rs` runs every
//! [`PairKernel`] on a mixed scene and compares the whole state bit for bit.
//!
//! Hand-written rather than a crate: this is the hot path, and what makes it fast is the data flow
//! (a small touching list in L1, particle data gathered straight into lanes, results summed from
//! registers), which a generic SIMD crate does not give.

use super::f64x8::{self as l8, F8, M8, V8, W};
use super::pair_contacts::{PairOut, SlotWriter};
use crate::dem::contact::{pair_area, resolve, ContactIn};
use crate::dem::materials::PairParams;
use crate::dem::rolling::{LeverArm, RollingModel};
use crate::dem::vec3::{add, cross, norm2, scale, sub, V3};

/// Pairs per chunk (the touching list lives on the stack).
const CHUNK: usize = 256;

/// Particle arrays and constants the kernel reads.
pub(super) struct PairInputs<'a> {
    pub position: &'a [V3],
    pub velocity: &'a [V3],
    pub angular_velocity: &'a [V3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub material: &'a [u32],
    pub active: &'a [bool],
    pub params: &'a [PairParams],
    pub nmat: usize,
    pub dt: f64,
    pub rolling: RollingModel,
}

/// The pair list of the step and where block-crossing shares go.
pub(super) struct PairRows<'a> {
    /// CSR start of each first particle's row.
    pub first_start: &'a [u32],
    /// First particle of each pair.
    pub i: &'a [u32],
    /// Partner of each pair (i < j < n for every pair: built so, validated on checkpoint load).
    pub j: &'a [u32],
    /// Slot of each block-crossing pair.
    pub second_pos: &'a [u32],
    /// r* and m* of each pair (both free).
    pub eff: &'a [[f64; 2]],
    pub slots: &'a SlotWriter,
    /// Blow-up limit: overlap / min radius.
    pub frac: f64,
}

/// One block's share of the pair list and of the particle sums.
pub(super) struct BlockMut<'a> {
    /// First particle of the block.
    pub first: usize,
    pub xi: &'a mut [V3],
    /// Rolling spring torques (`epsd2`; empty otherwise).
    pub mr: &'a mut [V3],
    pub touch: &'a mut [bool],
    pub force: &'a mut [V3],
    pub torque: &'a mut [V3],
    /// `force` and `torque` are already zero.
    pub zeroed: bool,
}

/// What one resolved contact hands to the sums.
#[derive(Clone, Copy)]
struct Resolved {
    f: V3,
    t_self: V3,
    t_partner: V3,
    xi: V3,
    delta: f64,
}

/// [`W`] resolved contacts, lane-major.
#[derive(Clone, Copy)]
struct LaneOut {
    f: V8,
    t_self: V8,
    t_partner: V8,
    xi: V8,
    delta: F8,
}

impl LaneOut {
    #[inline(always)]
    fn lane(&self, l: usize) -> Resolved {
        let v = |a: &V8| [a[0].0[l], a[1].0[l], a[2].0[l]];
        Resolved {
            f: v(&self.f),
            t_self: v(&self.t_self),
            t_partner: v(&self.t_partner),
            xi: v(&self.xi),
            delta: self.delta.0[l],
        }
    }
}

/// How particle–particle contacts are resolved. Every choice gives the same bits (tested); they
/// differ only in speed, and exist for tests and A/B runs.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub enum PairKernel {
    /// 8 contacts at a time on the widest vector unit this CPU has (AVX-512, AVX2 or SSE2).
    #[default]
    Lanes,
    /// Lanes, at most AVX2.
    LanesAvx2,
    /// Lanes on the baseline instruction set only (SSE2 on x86-64).
    LanesBaseline,
    /// One contact at a time with the scalar law. Always used with the `epsd2` rolling spring, whose
    /// history the lanes do not stage.
    Scalar,
}

/// The law's input for touching pair (i, j). The lane loop repeats these operations in this order.
#[inline(always)]
fn pair_contact(inp: &PairInputs, i: usize, j: usize, cohesive: bool) -> ContactIn {
    let (ri, rj) = (inp.radius[i], inp.radius[j]);
    let d = sub(inp.position[j], inp.position[i]);
    let rs = ri + rj;
    let dist = norm2(d).sqrt();
    let inv_dist = 1.0 / dist;
    let nrm = scale(d, inv_dist);
    let delta = rs - dist;
    let ci = ri - 0.5 * delta;
    let cj = rj - 0.5 * delta;
    let (wi, wj) = (inp.angular_velocity[i], inp.angular_velocity[j]);
    let vci = add(inp.velocity[i], cross(wi, scale(nrm, ci)));
    let vcj = add(inp.velocity[j], cross(wj, scale(nrm, -cj)));
    let (mi, mj) = (inp.mass[i], inp.mass[j]);
    // A frozen partner does not move: it acts as infinitely massive.
    let m_eff = if !inp.active[i] {
        mj
    } else if !inp.active[j] {
        mi
    } else {
        mi * mj / (mi + mj)
    };
    ContactIn {
        n: nrm,
        delta,
        r_eff: ri * rj / rs,
        m_eff,
        ci,
        cj,
        v_rel: sub(vcj, vci),
        w_rel: sub(wi, wj),
        area: if cohesive {
            pair_area(dist, inv_dist, ri, rj)
        } else {
            0.0
        },
    }
}

/// Resolves the pairs of one block. Every particle of the block ends with the sum, in list order,
/// of its shares of the block's contacts (first side and in-block partner side alike); a partner
/// in a later block gets its share through the pair's slot. Returns the lowest pair index with an
/// overlap beyond the blow-up limit.
pub(super) fn block(
    inp: &PairInputs,
    rows: &PairRows,
    blk: BlockMut,
    kernel: PairKernel,
) -> Option<usize> {
    if kernel == PairKernel::Scalar || inp.rolling == RollingModel::Epsd2 {
        return block_any(inp, rows, blk, false);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if kernel == PairKernel::Lanes && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked on the line above).
            return unsafe { block_avx512(inp, rows, blk) };
        }
        if kernel != PairKernel::LanesBaseline && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked on the line above).
            return unsafe { block_avx2(inp, rows, blk) };
        }
    }
    block_any(inp, rows, blk, true)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn block_avx512(inp: &PairInputs, rows: &PairRows, blk: BlockMut) -> Option<usize> {
    block_any(inp, rows, blk, true)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn block_avx2(inp: &PairInputs, rows: &PairRows, blk: BlockMut) -> Option<usize> {
    block_any(inp, rows, blk, true)
}

/// One instantiation per law (`lanes` or scalar) and rolling model, so the loops carry no model
/// branch. `epsd2` always takes the scalar law.
#[inline(always)]
fn block_any(inp: &PairInputs, rows: &PairRows, blk: BlockMut, lanes: bool) -> Option<usize> {
    use LeverArm::*;
    match (lanes, inp.rolling) {
        (false, _) | (true, RollingModel::Epsd2) => block_body(inp, rows, blk, None),
        (true, RollingModel::None) => block_body(inp, rows, blk, Some(RollingModel::None)),
        (true, RollingModel::Cdt(ContactDistance)) => {
            block_body(inp, rows, blk, Some(RollingModel::Cdt(ContactDistance)))
        }
        (true, RollingModel::Cdt(EffectiveRadius)) => {
            block_body(inp, rows, blk, Some(RollingModel::Cdt(EffectiveRadius)))
        }
    }
}

/// Adds one contact's shares into the sums and returns whether it is past the blow-up limit.
#[inline(always)]
fn book(
    inp: &PairInputs,
    rows: &PairRows,
    blk: &mut BlockMut,
    base: usize,
    o: usize,
    r: &Resolved,
) -> Option<usize> {
    let k = base + o;
    let b = blk.first;
    let end = b + blk.force.len();
    let (i, j) = (rows.i[k] as usize, rows.j[k] as usize);
    blk.xi[o] = r.xi;
    blk.force[i - b] = add(blk.force[i - b], r.f);
    blk.torque[i - b] = add(blk.torque[i - b], r.t_self);
    if j < end {
        blk.force[j - b] = sub(blk.force[j - b], r.f);
        blk.torque[j - b] = add(blk.torque[j - b], r.t_partner);
    } else {
        debug_assert!(rows.second_pos[k] != u32::MAX);
        rows.slots.write(
            rows.second_pos[k] as usize,
            PairOut {
                f: r.f,
                tj: r.t_partner,
            },
        );
    }
    (r.delta > rows.frac * inp.radius[i].min(inp.radius[j])).then_some(k)
}

/// Passes A and B over the block. `lanes` is the rolling model of the lane law, or `None` for the
/// scalar law.
#[inline(always)]
fn block_body(
    inp: &PairInputs,
    rows: &PairRows,
    mut blk: BlockMut,
    lanes: Option<RollingModel>,
) -> Option<usize> {
    let fs = rows.first_start;
    let b = blk.first;
    let base = fs[b] as usize;
    let end = b + blk.force.len();
    let npairs = fs[end] as usize - base;
    assert!(npairs == blk.xi.len() && npairs == blk.touch.len());
    assert!(blk.mr.is_empty() || blk.mr.len() == npairs);
    assert!(blk.force.len() == blk.torque.len() && fs[end] as usize <= rows.j.len());
    assert!(rows.i.len() == rows.j.len() && rows.j.len() == rows.second_pos.len());
    // Every particle array has the same length (the lane law's unchecked loads rest on it).
    let n = inp.position.len();
    assert!(
        [
            inp.velocity.len(),
            inp.angular_velocity.len(),
            inp.radius.len()
        ] == [n; 3]
    );
    assert!([inp.mass.len(), inp.material.len(), inp.active.len()] == [n; 3]);
    if !blk.zeroed {
        blk.force.fill([0.0; 3]);
        blk.torque.fill([0.0; 3]);
    }
    let mut bad: Option<usize> = None;
    // Touching pairs not yet resolved (offsets from `base`), in list order.
    let mut touching = [0u32; CHUNK + W];
    let mut nt = 0usize;
    let z = [F8::splat(0.0); 3];
    let mut res = LaneOut {
        f: z,
        t_self: z,
        t_partner: z,
        xi: z,
        delta: z[0],
    };
    let mut c0 = 0;
    while c0 < npairs {
        let c1 = (c0 + CHUNK).min(npairs);
        // Pass A.
        nt = scan(inp, rows, &mut blk, base, c0..c1, &mut touching, nt);
        // Pass B over whole lane groups (or everything, scalar); the rest waits for the next chunk.
        let last = c1 == npairs;
        let done = match lanes {
            Some(rolling) => {
                let whole = if last { nt.div_ceil(W) * W } else { nt / W * W };
                for g in (0..whole).step_by(W) {
                    let valid = (nt - g).min(W);
                    let mut idx = [0usize; W];
                    for (l, x) in idx.iter_mut().enumerate() {
                        // Padding lanes repeat the last contact; their results are dropped.
                        *x = touching[g + l.min(valid - 1)] as usize;
                    }
                    lane_law(inp, rows, &blk, base, &idx, rolling, &mut res);
                    for (l, &o) in idx.iter().enumerate().take(valid) {
                        let hit = book(inp, rows, &mut blk, base, o, &res.lane(l));
                        bad = bad.or(hit);
                    }
                }
                whole.min(nt)
            }
            None => {
                for &o in &touching[..nt] {
                    let r = scalar_law(inp, rows, &mut blk, base, o as usize);
                    let hit = book(inp, rows, &mut blk, base, o as usize, &r);
                    bad = bad.or(hit);
                }
                nt
            }
        };
        touching.copy_within(done..nt, 0);
        nt -= done;
        c0 = c1;
    }
    debug_assert!(nt == 0);
    bad
}

/// Pass A over the pairs at offsets `range` from `base`: distance test in list order, history
/// reset of pairs that separated, and the touching offsets appended to `touching` after its first
/// `nt`; returns the new count. A tight loop of its own, so its few pointers stay in registers.
#[inline(never)]
fn scan(
    inp: &PairInputs,
    rows: &PairRows,
    blk: &mut BlockMut,
    base: usize,
    range: std::ops::Range<usize>,
    touching: &mut [u32; CHUNK + W],
    mut nt: usize,
) -> usize {
    let end = blk.first + blk.force.len();
    assert!(range.end <= blk.touch.len() && nt + range.len() <= CHUNK + W);
    assert!(base + range.end <= rows.i.len() && rows.i.len() == rows.j.len());
    assert!(inp.radius.len() == inp.position.len());
    let (pos, rad) = (inp.position, inp.radius);
    let mut separated = [0u32; CHUNK];
    let mut ns = 0;
    assert!(range.len() <= CHUNK);
    for o in range {
        let k = base + o;
        // SAFETY: k < rows.i.len() = rows.j.len() and o < blk.touch.len() (asserted above); the
        // list holds i < j < n for every pair (built so, validated on checkpoint load), and
        // position and radius have length n; nt < CHUNK + W (asserted above, one per pair).
        unsafe {
            let (i, j) = (
                *rows.i.get_unchecked(k) as usize,
                *rows.j.get_unchecked(k) as usize,
            );
            debug_assert!(i < j && j < pos.len());
            let rs = rad.get_unchecked(i) + rad.get_unchecked(j);
            let t = norm2(sub(*pos.get_unchecked(j), *pos.get_unchecked(i))) < rs * rs;
            let was = blk.touch.get_unchecked_mut(o);
            // Pairs that separated are listed, not branched on: whether a pair touches is data the
            // branch predictor cannot learn.
            *separated.get_unchecked_mut(ns) = o as u32;
            ns += (*was & !t) as usize;
            *was = t;
            *touching.get_unchecked_mut(nt) = o as u32;
            nt += t as usize;
        }
    }
    for &o in &separated[..ns] {
        // Forget the history once; untouched slots are never read.
        let (o, k) = (o as usize, base + o as usize);
        blk.xi[o] = [0.0; 3];
        if let Some(m) = blk.mr.get_mut(o) {
            *m = [0.0; 3];
        }
        if rows.j[k] as usize >= end {
            rows.slots
                .write(rows.second_pos[k] as usize, PairOut::default());
        }
    }
    nt
}

/// The scalar law for the touching pair at offset `o` (updates its rolling spring in place).
#[inline(always)]
fn scalar_law(
    inp: &PairInputs,
    rows: &PairRows,
    blk: &mut BlockMut,
    base: usize,
    o: usize,
) -> Resolved {
    let k = base + o;
    let (i, j) = (rows.i[k] as usize, rows.j[k] as usize);
    let pp = &inp.params[inp.material[i] as usize * inp.nmat + inp.material[j] as usize];
    let c = pair_contact(inp, i, j, pp.cohesion > 0.0);
    let mut xi = blk.xi[o];
    let mut no_spring = [0.0; 3];
    let mr = blk.mr.get_mut(o).unwrap_or(&mut no_spring);
    let out = resolve(pp, inp.rolling, inp.dt, &c, &mut xi, mr);
    Resolved {
        f: out.f,
        t_self: out.t_self,
        t_partner: out.t_partner,
        xi,
        delta: c.delta,
    }
}

/// The law of [`resolve`] (with [`pair_contact`]) for [`W`] touching pairs at once, the same
/// operations in the same order per lane; both branches of each per-contact choice (Coulomb slip or
/// stick, ω_rel = 0, μr > 0, cohesion) are computed and the right one is selected per lane.
#[inline(always)]
fn lane_law(
    inp: &PairInputs,
    rows: &PairRows,
    blk: &BlockMut,
    base: usize,
    idx: &[usize; W],
    rolling: RollingModel,
    out: &mut LaneOut,
) {
    let (mut ii, mut jj, mut pk) = ([0usize; W], [0usize; W], [0usize; W]);
    let (mut r_eff, mut m_free) = (F8::splat(0.0), F8::splat(0.0));
    let n = inp.position.len();
    for l in 0..W {
        let k = base + idx[l];
        ii[l] = rows.i[k] as usize;
        jj[l] = rows.j[k] as usize;
        [r_eff.0[l], m_free.0[l]] = rows.eff[k];
        assert!(ii[l] < jj[l] && jj[l] < n && idx[l] < blk.xi.len());
        pk[l] = inp.material[ii[l]] as usize * inp.nmat + inp.material[jj[l]] as usize;
    }
    let uniform = pk.iter().all(|&p| p == pk[0]);
    let params = inp.params;
    let par = |f: fn(&PairParams) -> f64| {
        if uniform {
            F8::splat(f(&params[pk[0]]))
        } else {
            F8::from_fn(|l| f(&params[pk[l]]))
        }
    };
    // SAFETY (the unchecked loads below): every index was checked against n just above, and every
    // offset against the block's history length; every particle array has length n (asserted once
    // per block in `block_body`).
    let load3 = |a: &[V3], idx: &[usize; W]| -> V8 {
        let comp = |c: usize| F8::from_fn(|l| unsafe { a.get_unchecked(idx[l])[c] });
        [comp(0), comp(1), comp(2)]
    };
    let load = |a: &[f64], idx: &[usize; W]| F8::from_fn(|l| unsafe { *a.get_unchecked(idx[l]) });
    let frozen = |idx: &[usize; W]| M8::from_fn(|l| unsafe { !*inp.active.get_unchecked(idx[l]) });
    let zero = F8::splat(0.0);
    let (e_star, damp, mu, mu_r, coh, t_ratio, sqrt_t_ratio) = (
        par(|p| p.e_star),
        par(|p| p.damp),
        par(|p| p.mu),
        par(|p| p.mu_r),
        par(|p| p.cohesion),
        par(|p| p.t_ratio),
        par(|p| p.sqrt_t_ratio),
    );
    let d = l8::sub(load3(inp.position, &jj), load3(inp.position, &ii));
    let (ri, rj) = (load(inp.radius, &ii), load(inp.radius, &jj));
    let (vi, vj) = (load3(inp.velocity, &ii), load3(inp.velocity, &jj));
    let (wi, wj) = (
        load3(inp.angular_velocity, &ii),
        load3(inp.angular_velocity, &jj),
    );
    // pair_contact
    let rs = ri + rj;
    let dist = l8::norm2(d).sqrt();
    let inv_dist = F8::splat(1.0) / dist;
    let nrm = l8::scale(d, inv_dist);
    let delta = rs - dist;
    let ci = ri - F8::splat(0.5) * delta;
    let cj = rj - F8::splat(0.5) * delta;
    let vci = l8::add(vi, l8::cross(wi, l8::scale(nrm, ci)));
    let vcj = l8::add(vj, l8::cross(wj, l8::scale(nrm, -cj)));
    // m* and r* as `pair_contact` computes them: stored per pair, the masses gathered only when a
    // lane has a frozen particle.
    let (fi, fj) = (frozen(&ii), frozen(&jj));
    let m_eff = if fi.any() || fj.any() {
        let (mi, mj) = (load(inp.mass, &ii), load(inp.mass, &jj));
        fi.select(mj, fj.select(mi, m_free))
    } else {
        m_free
    };
    let v_rel = l8::sub(vcj, vci);
    let w_rel = l8::sub(wi, wj);
    // cohesion::sphere_sphere_area_inv
    let lens = (dist - ri - rj) * (dist + ri - rj) * (dist - ri + rj) * (dist + ri + rj);
    let area = (F8::splat(-0.25 * std::f64::consts::PI) * lens * inv_dist * inv_dist).max(zero);
    let area = coh.gt(zero).select(area, zero);
    // resolve: normal (hertz_mindlin::normal_force)
    let vn = l8::dot(v_rel, nrm);
    let sq = (r_eff * delta).sqrt();
    let sn = F8::splat(2.0) * e_star * sq;
    let f_el = F8::splat(4.0 / 3.0) * e_star * sq * delta;
    let root = (sn * m_eff).sqrt();
    let fn_s = f_el + (-damp) * root * vn;
    let fn_abs = fn_s.abs();
    let vt = l8::axpy(v_rel, -vn, nrm);
    let st = sn * t_ratio;
    let gt = damp * root * sqrt_t_ratio;
    // resolve: tangential history with the Coulomb cap (hertz_mindlin::tangential_force)
    let hist = |c: usize| F8::from_fn(|l| unsafe { blk.xi.get_unchecked(idx[l])[c] });
    let xi0: V8 = [hist(0), hist(1), hist(2)];
    let x = l8::axpy(xi0, F8::splat(inp.dt), vt);
    let x = l8::axpy(x, -l8::dot(x, nrm), nrm);
    let f_spring = l8::scale(x, st);
    let limit = mu * fn_abs;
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
    let f = l8::axpy(ft, coh * area - fn_s, nrm);
    let nxf = l8::cross(nrm, ft);
    let mut t_self = l8::scale(nxf, ci);
    let mut t_partner = l8::scale(nxf, cj);
    if let RollingModel::Cdt(lever) = rolling {
        // rolling::cdt_torque
        let (ls, lp) = match lever {
            LeverArm::ContactDistance => (ci, cj),
            LeverArm::EffectiveRadius => (r_eff, r_eff),
        };
        let w2 = l8::norm2(w_rel);
        let s = -(fn_abs * mu_r) / w2.sqrt();
        let unit = w2.eq(zero).select3([zero; 3], l8::scale(w_rel, s));
        let rolls = mu_r.gt(zero);
        t_self = rolls.select3(l8::axpy(t_self, ls, unit), t_self);
        t_partner = rolls.select3(l8::axpy(t_partner, -lp, unit), t_partner);
    }
    // Whole lane vectors stored to memory: consecutive stores are what the vectorizer starts from.
    out.f = f;
    out.t_self = t_self;
    out.t_partner = t_partner;
    out.xi = x_new;
    out.delta = delta;
}
