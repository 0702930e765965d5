//! Particle–wall contacts of one chunk of the per-particle pass: each wall row's near walls
//! (those within skin of it at the last rebuild: the only ones it can reach before the next) are
//! tested in order, contacts that ended forget their history, and each contact is resolved with
//! the scalar law and added to the particle's sums in wall order.
//!
//! One contact at a time: an 8-lane version of this loop (the pair kernel's lane law, with the
//! rows' contacts listed first) measured no faster on the benchmark bed or in a ploughing run. The
//! time goes to loading each row's particle (rows are scattered through the chunk) and to gathering
//! the lanes, not to the law.

use crate::dem::cohesion::sphere_wall_area;
use crate::dem::contact::{resolve, ContactHistory, ContactIn};
use crate::dem::materials::PairParams;
use crate::dem::rolling::RollingModel;
use crate::dem::vec3::{add, cross, scale, V3};
use crate::dem::walls::AxisWall;

/// The walls and what their contacts read of every particle.
pub(super) struct WallInputs<'a> {
    pub walls: &'a [AxisWall],
    pub wall_mat: usize,
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub material: &'a [u32],
    pub params: &'a [PairParams],
    pub nmat: usize,
    pub dt: f64,
    pub rolling: RollingModel,
    /// Blow-up limit: overlap / radius.
    pub frac: f64,
}

/// One chunk of particles (from `first`) and its wall rows.
pub(super) struct WallChunk<'a> {
    pub first: usize,
    pub active: &'a [bool],
    /// Particle of each row (ascending, inside the chunk).
    pub rows: &'a [u32],
    /// Walls each row can touch (bit per wall; the others are farther than skin/2 + its radius).
    pub near: &'a [u32],
    /// Wall histories, `walls.len()` per row.
    pub hist: &'a mut [ContactHistory],
    /// Walls each row touched in the last step (bit per wall).
    pub touch: &'a mut [u32],
    pub position: &'a [V3],
    pub velocity: &'a [V3],
    pub angular_velocity: &'a [V3],
    pub force: &'a mut [V3],
    pub torque: &'a mut [V3],
}

/// The law's input for the contact of particle `a` (velocity `v`, angular velocity `w`) with
/// `wall` at centre distance `dist` < r.
#[inline(always)]
fn wall_contact(
    inp: &WallInputs,
    pp: &PairParams,
    a: usize,
    wall: &AxisWall,
    dist: f64,
    v: V3,
    w: V3,
) -> ContactIn {
    let r = inp.radius[a];
    let delta = r - dist;
    let n = wall.toward();
    let ci = r - 0.5 * delta;
    let vci = add(v, cross(w, scale(n, ci)));
    ContactIn {
        n,
        delta,
        r_eff: r,
        m_eff: inp.mass[a],
        ci,
        cj: 0.0,
        v_rel: scale(vci, -1.0),
        w_rel: w,
        area: if pp.cohesion > 0.0 {
            sphere_wall_area(r, dist)
        } else {
            0.0
        },
    }
}

/// The set bits of `mask`, lowest first.
#[inline(always)]
fn bits(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let b = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            b
        })
    })
}

/// Adds the wall contacts of the chunk to its force and torque sums; returns the first contact
/// past the blow-up limit (particle, wall, overlap).
pub(super) fn chunk(inp: &WallInputs, c: &mut WallChunk) -> Option<(usize, usize, f64)> {
    let nw = inp.walls.len();
    let mut bad = None;
    for (row, (&a, mk)) in c.rows.iter().zip(c.touch.iter_mut()).enumerate() {
        let (a, off) = (a as usize, a as usize - c.first);
        if !c.active[off] {
            continue;
        }
        let wh = &mut c.hist[row * nw..(row + 1) * nw];
        let (x, v, w) = (c.position[off], c.velocity[off], c.angular_velocity[off]);
        let (mut fa, mut ta) = (c.force[off], c.torque[off]);
        let r = inp.radius[a];
        let pp = &inp.params[inp.material[a] as usize * inp.nmat + inp.wall_mat];
        for wi in bits(c.near[row]) {
            let wall = &inp.walls[wi];
            let dist = wall.distance(x);
            if dist >= r {
                // Not touching: a contact that ended forgets its history.
                if *mk & (1 << wi) != 0 {
                    wh[wi] = ContactHistory::default();
                    *mk &= !(1 << wi);
                }
                continue;
            }
            *mk |= 1 << wi;
            let cin = wall_contact(inp, pp, a, wall, dist, v, w);
            let h = &mut wh[wi];
            let o = resolve(pp, inp.rolling, inp.dt, &cin, &mut h.xi, &mut h.mr);
            fa = add(fa, o.f);
            ta = add(ta, o.t_self);
            if bad.is_none() && cin.delta > inp.frac * r {
                bad = Some((a, wi, cin.delta));
            }
        }
        c.force[off] = fa;
        c.torque[off] = ta;
    }
    bad
}
