//! The pair stage of a step: the pair list and the particle sums split into force blocks, run in
//! parallel with [`pair_kernel::block`] each; a pair whose partner is in a later block leaves its
//! reaction in a [`PairOut`] slot, which the per-particle pass (`integrate.rs`) adds in a fixed
//! order.

use rayon::prelude::*;

use super::pair_kernel::{self, BlockMut, PairInputs, PairRows};
use super::Simulation;
use crate::dem::vec3::V3;

/// Per-pair force slot (filled in parallel, gathered in a fixed order).
#[derive(Clone, Copy, Default)]
pub(super) struct PairOut {
    /// Force on the first particle (the second gets −f) [N].
    pub(super) f: V3,
    /// Torque on the second particle [N m].
    pub(super) tj: V3,
}

/// Shared write access to the by-second-particle slots. Each block-crossing pair owns exactly one
/// slot (`PairList::second_pos` is a permutation of the slots), so concurrent writes never alias.
pub(super) struct SlotWriter(*mut PairOut, usize);
// SAFETY: writes go through `SlotWriter::write` only, at distinct indices (one per pair).
unsafe impl Sync for SlotWriter {}
impl SlotWriter {
    #[inline(always)]
    pub(super) fn write(&self, pos: usize, v: PairOut) {
        assert!(pos < self.1);
        // SAFETY: `pos` is in bounds (checked) and owned by the calling pair alone (permutation).
        unsafe { *self.0.add(pos) = v }
    }
}
impl std::fmt::Debug for PairOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PairOut")
    }
}

impl Simulation {
    /// Pair forces, parallel over force blocks of first particles (`neighbour::FORCE_BLOCKS`),
    /// [`pair_kernel::block`] per block. Each particle sums its shares of the block's contacts in
    /// list order, and a pair whose second particle is in a later block leaves that share in the
    /// pair's slot, so every particle's `force`/`torque` is the same on any thread count; the gather
    /// adds the slots.
    /// Returns the lowest pair index with an overlap beyond the blow-up limit.
    /// `zeroed`: every particle's `force` and `torque` is already zero.
    pub(super) fn pair_forces(&mut self, frac: f64, zeroed: bool) -> Option<usize> {
        let p = &mut self.p;
        let (force, torque) = (&mut p.force, &mut p.torque);
        let inp = PairInputs {
            position: &p.position,
            velocity: &p.velocity,
            angular_velocity: &p.angular_velocity,
            radius: &p.radius,
            mass: &p.mass,
            material: &p.material,
            active: &p.active,
            params: &self.params,
            nmat: self.nmat,
            dt: self.cfg.dt,
            rolling: self.cfg.rolling,
        };
        let slots = SlotWriter(self.pair_out.as_mut_ptr(), self.pair_out.len());
        let rows = PairRows {
            first_start: &self.pairs.first_start,
            i: &self.pairs.i,
            j: &self.pairs.j,
            second_pos: &self.pairs.second_pos,
            eff: &self.pairs.eff,
            slots: &slots,
            frac,
        };
        let fs = &self.pairs.first_start;
        // The list's force blocks (set when it was built for these particles).
        let bounds = &self.pairs.block_start;
        let mut blocks = Vec::with_capacity(bounds.len());
        {
            let spring = !self.pairs.mr.is_empty();
            let mut x_rest = &mut self.pairs.xi[..];
            let mut m_rest = &mut self.pairs.mr[..];
            let mut t_rest = &mut self.pairs.touch[..];
            let mut f_rest = &mut force[..];
            let mut q_rest = &mut torque[..];
            for w in bounds.windows(2) {
                let (b, e) = (w[0] as usize, w[1] as usize);
                let len = (fs[e] - fs[b]) as usize;
                let (x1, x2) = std::mem::take(&mut x_rest).split_at_mut(len);
                let (m1, m2) =
                    std::mem::take(&mut m_rest).split_at_mut(if spring { len } else { 0 });
                let (t1, t2) = std::mem::take(&mut t_rest).split_at_mut(len);
                let (f1, f2) = std::mem::take(&mut f_rest).split_at_mut(e - b);
                let (q1, q2) = std::mem::take(&mut q_rest).split_at_mut(e - b);
                x_rest = x2;
                m_rest = m2;
                t_rest = t2;
                f_rest = f2;
                q_rest = q2;
                blocks.push(BlockMut {
                    first: b,
                    xi: x1,
                    mr: m1,
                    touch: t1,
                    force: f1,
                    torque: q1,
                    zeroed,
                });
            }
        }
        let kernel = self.pair_kernel;
        blocks
            .into_par_iter()
            .filter_map(|blk| pair_kernel::block(&inp, &rows, blk, kernel))
            .min()
    }
}
