//! Cell-based neighbour search with a Verlet skin (Allen & Tildesley §5.3): particles are binned into
//! cubic cells of edge ≥ 2 R_max + skin; a pair enters the list when its gap is below the skin; the list
//! is rebuilt when a particle has moved more than skin/2 since the last build.

use rayon::prelude::*;

use super::contact::ContactHistory;
use super::vec3::{norm2, sub, V3};

/// Force blocks per pair list, at least: the pair kernel adds a pair's reaction straight into its
/// second particle when both lie in the same block (consecutive particles in cell order), and leaves
/// it in a slot for the gather otherwise. Blocks hold equal shares of the listed pairs (the work,
/// which in a ploughing scene sits in the active region), so the pair phase balances on up to this
/// many threads, and on more for big lists ([`MAX_BLOCK_PAIRS`]); their bounds depend on the list
/// only, never on the thread count, so neither does the summation order. A neighbour lies a few
/// hundred particles on in cell order, so few pairs cross a boundary (8 % on the 51 480-sphere
/// benchmark bed).
pub(crate) const FORCE_BLOCKS: usize = 16;

/// Most pairs per force block: lists longer than FORCE_BLOCKS × this (≈ 2 M pairs, some 500 k
/// particles) get more blocks, so wide machines have work for every thread.
pub(crate) const MAX_BLOCK_PAIRS: usize = 1 << 17;

/// First particle of each force block, and n at the end: max(FORCE_BLOCKS, pairs/MAX_BLOCK_PAIRS)
/// blocks of ≈ equal pair counts, cut at particle boundaries of the CSR `first_start`.
fn force_block_starts(first_start: &[u32]) -> Vec<u32> {
    let n = first_start.len() - 1;
    let total = first_start[n] as usize;
    let blocks = FORCE_BLOCKS.max(total.div_ceil(MAX_BLOCK_PAIRS));
    let share = total.div_ceil(blocks).max(1);
    let mut starts = vec![0u32];
    let mut last = 0;
    for a in 1..n {
        if first_start[a] as usize >= first_start[last] as usize + share {
            starts.push(a as u32);
            last = a;
        }
    }
    starts.push(n as u32);
    starts
}

/// Most cells the grid may hold; beyond this the cell edge grows (memory bound, 4 bytes per cell).
const MAX_CELLS: usize = 1 << 24;

/// Uniform cell grid over the domain box. Cells are ordered with the axis of fewest cells varying
/// fastest (for a soil bin, depth): a particle's neighbours then lie close to it in the cell-sorted
/// order, which keeps the pair kernel's partner data in cache and most pairs inside one force block
/// ([`FORCE_BLOCKS`]). `coords`, `dims` and `index` all work in that permuted axis order.
///
/// Only the box of cells the particles occupy is stored (`first`, `ext`; set by `fit_cells` when
/// the particles are sorted):
/// a ploughing domain keeps headroom for thrown soil and room for the tools to enter, and scanning
/// its empty cells at every rebuild cost more than the particles did. The cells themselves are
/// those of the whole domain grid, and the stored box is indexed in the same axis order, so the
/// sorted order and every scan are the same as over the whole grid (empty cells add nothing).
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    /// World axis of each grid axis, fastest first.
    axes: [usize; 3],
    lo: V3,
    inv_h: V3,
    /// Cells of the whole domain grid along each grid axis.
    pub dims: [usize; 3],
    /// First stored cell along each grid axis.
    first: [usize; 3],
    /// Stored cells along each grid axis.
    ext: [usize; 3],
    /// CSR start of each stored cell in the cell-sorted particle order (len = stored cells + 1).
    pub cell_start: Vec<u32>,
}

impl Grid {
    /// A grid over [lo, hi] with cells of edge at least `h` (all of it stored until the particles are sorted).
    pub fn new(lo: V3, hi: V3, h: f64) -> Self {
        let mut h = h;
        let dims = loop {
            let d = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / h).floor() as usize).max(1));
            if d[0].saturating_mul(d[1]).saturating_mul(d[2]) <= MAX_CELLS {
                break d;
            }
            h *= 1.25;
        };
        // Fewest cells fastest; ties keep x before y before z.
        let mut axes = [0, 1, 2];
        axes.sort_by_key(|&a| dims[a]);
        // Cells fill the box exactly: edge = extent / dims ≥ h on each axis.
        Self {
            axes,
            lo: axes.map(|a| lo[a]),
            inv_h: axes.map(|a| dims[a] as f64 / (hi[a] - lo[a])),
            dims: axes.map(|a| dims[a]),
            first: [0; 3],
            ext: axes.map(|a| dims[a]),
            cell_start: Vec::new(),
        }
    }

    /// Cell coordinates of `x` along the grid axes (fastest first), in the whole grid.
    #[inline(always)]
    pub fn coords(&self, x: V3) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            // ⌊c⌋ clamped to the grid: truncation is the floor for c ≥ 1, and below 1 (or NaN)
            // the cell is 0. Spelled without `floor`, which is a libm call on baseline x86-64.
            let c = (x[self.axes[k]] - self.lo[k]) * self.inv_h[k];
            if c >= 1.0 {
                (c as usize).min(self.dims[k] - 1)
            } else {
                0
            }
        })
    }

    /// Stored-cell index of cell `c` (which must lie in the stored box).
    #[inline(always)]
    pub fn index(&self, c: [usize; 3]) -> usize {
        let [f, e] = [self.first, self.ext];
        ((c[2] - f[2]) * e[1] + (c[1] - f[1])) * e[0] + (c[0] - f[0])
    }

    /// The stored cells of the box [lo, hi] of cell coordinates, clamped to the stored box
    /// (`None` when they miss it).
    #[inline(always)]
    pub fn clamp_box(&self, lo: [usize; 3], hi: [usize; 3]) -> Option<([usize; 3], [usize; 3])> {
        let a = [0, 1, 2].map(|k| lo[k].max(self.first[k]));
        let b = [0, 1, 2].map(|k| hi[k].min(self.first[k] + self.ext[k] - 1));
        (0..3).all(|k| a[k] <= b[k]).then_some((a, b))
    }

    /// Stores only the box of cells that holds `pos` (the whole grid's cells, indexed within it);
    /// returns the stored cell of each particle and the number of stored cells.
    fn fit_cells(&mut self, pos: &[V3]) -> (Vec<u32>, usize) {
        let coords: Vec<[usize; 3]> = pos
            .par_iter()
            .with_min_len(4096)
            .map(|&x| self.coords(x))
            .collect();
        let (lo, hi) = coords
            .par_iter()
            .with_min_len(4096)
            .fold(
                || ([usize::MAX; 3], [0; 3]),
                |(lo, hi), c| {
                    (
                        [0, 1, 2].map(|k| lo[k].min(c[k])),
                        [0, 1, 2].map(|k| hi[k].max(c[k])),
                    )
                },
            )
            .reduce(
                || ([usize::MAX; 3], [0; 3]),
                |a, b| {
                    (
                        [0, 1, 2].map(|k| a.0[k].min(b.0[k])),
                        [0, 1, 2].map(|k| a.1[k].max(b.1[k])),
                    )
                },
            );
        if pos.is_empty() {
            (self.first, self.ext) = ([0; 3], [1; 3]);
        } else {
            self.first = lo;
            self.ext = [0, 1, 2].map(|k| hi[k] - lo[k] + 1);
        }
        let cells = coords
            .par_iter()
            .with_min_len(4096)
            .map(|&c| self.index(c) as u32)
            .collect();
        (cells, self.ext[0] * self.ext[1] * self.ext[2])
    }

    /// Fits the stored box to `pos`, then a stable counting sort of particles by cell: returns the
    /// permutation (new k ← old perm[k]). Also bins them as they will lie once permuted (fills
    /// `cell_start`, as [`Grid::bin`] of the permuted positions would).
    pub fn sort_order(&mut self, pos: &[V3]) -> Vec<u32> {
        let (cells, ncell) = self.fit_cells(pos);
        let mut count = vec![0u32; ncell + 1];
        for &c in &cells {
            count[c as usize + 1] += 1;
        }
        for k in 0..ncell {
            count[k + 1] += count[k];
        }
        self.cell_start.clone_from(&count);
        let mut perm = vec![0u32; pos.len()];
        for (p, &c) in cells.iter().enumerate() {
            perm[count[c as usize] as usize] = p as u32;
            count[c as usize] += 1;
        }
        perm
    }

    /// Fits the stored box to `pos` and bins particles already in cell order (after permutation):
    /// fills `cell_start`. (The engine takes `cell_start` from [`Grid::sort_order`]; the tests
    /// check the two agree.)
    #[cfg(test)]
    pub fn bin(&mut self, pos: &[V3]) {
        let (cells, ncell) = self.fit_cells(pos);
        let mut start = vec![0u32; ncell + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for k in 0..ncell {
            start[k + 1] += start[k];
        }
        self.cell_start = start;
    }

    /// Particle index range of the cells overlapping the box [lo, hi], visited in a fixed order.
    pub fn for_each_in_box(&self, lo: V3, hi: V3, mut f: impl FnMut(usize)) {
        let Some((a, b)) = self.clamp_box(self.coords(lo), self.coords(hi)) else {
            return;
        };
        for cz in a[2]..=b[2] {
            for cy in a[1]..=b[1] {
                let row = self.index([a[0], cy, cz]);
                let s = self.cell_start[row] as usize;
                let e = self.cell_start[row + (b[0] - a[0]) + 1] as usize;
                for p in s..e {
                    f(p);
                }
            }
        }
    }
}

/// Half neighbour list (first index < second index) in CSR order of the first particle; within a
/// particle's row, the pairs touching when the list was built come first (cell-scan order otherwise).
#[derive(Clone, Debug, Default)]
pub(crate) struct PairList {
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    /// Tangential spring ξ of each pair.
    pub xi: Vec<V3>,
    /// Rolling spring torque of each pair (`epsd2` only; empty otherwise, so `cdt` runs move half
    /// the history bytes).
    pub mr: Vec<V3>,
    /// Pair touched in the last force evaluation (its slot holds a force; its history may be non-zero).
    pub touch: Vec<bool>,
    /// CSR of pairs by first particle (len n+1).
    pub first_start: Vec<u32>,
    /// CSR start of each particle's slots, by second particle (len n+1; the last entry is the number
    /// of slots).
    pub second_start: Vec<u32>,
    /// Slot of each block-crossing pair (second particle in a later force block) in by-second-particle
    /// order, pairs in list order within a particle; `u32::MAX` for pairs inside one block. The pair
    /// kernel writes a crossing pair's second-side share there, so each particle gathers a contiguous
    /// range.
    pub second_pos: Vec<u32>,
    /// First particle of each force block, then n ([`FORCE_BLOCKS`]).
    pub block_start: Vec<u32>,
    /// Effective radius r* and mass m* of each pair, both particles free ([`PairList::set_effective`]).
    pub eff: Vec<[f64; 2]>,
}

impl PairList {
    /// Builds the list from a binned grid (particles in cell order). Pairs of two inactive particles
    /// are left out. Deterministic: the cells are scanned in a fixed order for each particle.
    pub fn build(
        grid: &Grid,
        pos: &[V3],
        radius: &[f64],
        active: &[bool],
        skin: f64,
        rolling_spring: bool,
    ) -> Self {
        let n = pos.len();
        // Blocks of first particles, each scanned in order, concatenated in block order: the list is
        // the same on any thread count.
        const BLOCK: usize = 512;
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|blk| {
                let (mut bi, mut bj) = (Vec::new(), Vec::new());
                // Pairs not touching now, of the row being scanned.
                let mut apart = Vec::new();
                for a in blk * BLOCK..((blk + 1) * BLOCK).min(n) {
                    let c = grid.coords(pos[a]);
                    let lo = [0, 1, 2].map(|k| c[k].saturating_sub(1));
                    // The particle's own cell is stored, so the clamped box is never empty.
                    let (lo, hi) = grid
                        .clamp_box(lo, [0, 1, 2].map(|k| c[k] + 1))
                        .expect("a particle's own cell is stored");
                    for cz in lo[2]..=hi[2] {
                        for cy in lo[1]..=hi[1] {
                            let row = grid.index([lo[0], cy, cz]);
                            let s = grid.cell_start[row] as usize;
                            let e = grid.cell_start[row + (hi[0] - lo[0]) + 1] as usize;
                            for b in s.max(a + 1)..e {
                                if !active[a] && !active[b] {
                                    continue;
                                }
                                let rs = radius[a] + radius[b];
                                let cut = rs + skin;
                                let d2 = norm2(sub(pos[b], pos[a]));
                                if d2 < rs * rs {
                                    bj.push(b as u32);
                                } else if d2 < cut * cut {
                                    apart.push(b as u32);
                                }
                            }
                        }
                    }
                    // Pairs touching now first, each part in scan order. This made the old per-row
                    // kernel's touching test predictable; the lane kernel scans branch-free, and
                    // the order keeps each row's contacts together in its lane groups.
                    bj.append(&mut apart);
                    bi.resize(bj.len(), a as u32);
                }
                (bi, bj)
            })
            .collect();
        let total: usize = blocks.iter().map(|b| b.0.len()).sum();
        let mut i = Vec::with_capacity(total);
        let mut j = Vec::with_capacity(total);
        for (bi, bj) in &blocks {
            i.extend_from_slice(bi);
            j.extend_from_slice(bj);
        }
        let mr = if rolling_spring {
            vec![[0.0; 3]; total]
        } else {
            Vec::new()
        };
        Self::from_parts(n, i, j, vec![[0.0; 3]; total], mr)
    }

    /// Number of slots (block-crossing pairs).
    pub fn slots(&self) -> usize {
        self.second_start.last().map_or(0, |&s| s as usize)
    }

    /// The history of pair `k`.
    #[inline]
    pub fn hist(&self, k: usize) -> ContactHistory {
        ContactHistory {
            xi: self.xi[k],
            mr: self.mr.get(k).copied().unwrap_or([0.0; 3]),
        }
    }

    /// A list from its pairs (sorted by first index) and histories (`mr` empty when no rolling
    /// spring is kept); rebuilds both CSR indexes.
    pub fn from_parts(n: usize, i: Vec<u32>, j: Vec<u32>, xi: Vec<V3>, mr: Vec<V3>) -> Self {
        let total = i.len();
        let mut pl = PairList {
            i,
            j,
            xi,
            mr,
            ..Default::default()
        };
        let mut first = vec![0u32; n + 1];
        for &a in &pl.i {
            first[a as usize + 1] += 1;
        }
        for k in 0..n {
            first[k + 1] += first[k];
        }
        pl.first_start = first;
        pl.touch = (0..total)
            .map(|k| pl.hist(k) != ContactHistory::default())
            .collect();
        pl.block_start = force_block_starts(&pl.first_start);
        // Crossing: the second particle lies past the end of the first one's block (j > i).
        let mut cross = vec![false; total];
        for w in pl.block_start.windows(2) {
            let (s, e) = (w[0] as usize, w[1] as usize);
            let rows = pl.first_start[s] as usize..pl.first_start[e] as usize;
            for (c, &j) in cross[rows.clone()].iter_mut().zip(&pl.j[rows]) {
                *c = j as usize >= e;
            }
        }
        let mut count = vec![0u32; n + 1];
        for (&b, &c) in pl.j.iter().zip(&cross) {
            if c {
                count[b as usize + 1] += 1;
            }
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        pl.second_start = count.clone();
        pl.second_pos = vec![u32::MAX; total];
        for (k, (&b, &c)) in pl.j.iter().zip(&cross).enumerate() {
            if c {
                pl.second_pos[k] = count[b as usize];
                count[b as usize] += 1;
            }
        }
        pl
    }

    /// Carries the contact histories of `old` (built before the particles were permuted by `perm`,
    /// new index k ← old index perm[k]) onto this new list: a pair that was touching with a non-zero
    /// history keeps it, oriented from its new first particle (ξ → −ξ, M → −M when the order flipped).
    /// Parallel over the new pairs; each looks its old pair up in the old list's CSR row (a few
    /// entries), so no sort and no search over all pairs. Old indices beyond the old list (particles
    /// added since) have no pairs.
    pub fn carry_history(&mut self, old: &PairList, perm: &[u32]) {
        if old.i.is_empty() {
            return;
        }
        let old_n = old.first_start.len().saturating_sub(1);
        // For each new pair: its old pair and whether the order flipped, when it carries a history.
        let src: Vec<Option<(usize, bool)>> = self
            .i
            .par_iter()
            .zip(self.j.par_iter())
            .with_min_len(4096)
            .map(|(&a, &b)| {
                let (oa, ob) = (perm[a as usize], perm[b as usize]);
                let (lo, hi) = (oa.min(ob) as usize, oa.max(ob));
                if lo >= old_n {
                    return None;
                }
                let k = (old.first_start[lo] as usize..old.first_start[lo + 1] as usize)
                    .find(|&k| old.j[k] == hi)?;
                (old.touch[k] && old.hist(k) != ContactHistory::default()).then_some((k, oa > ob))
            })
            .collect();
        let carried = |s: Option<(usize, bool)>, v: &[V3]| match s {
            Some((k, true)) => v[k].map(|x| -x),
            Some((k, false)) => v[k],
            None => [0.0; 3],
        };
        self.xi
            .par_iter_mut()
            .zip(&src)
            .for_each(|(x, &s)| *x = carried(s, &old.xi));
        if !old.mr.is_empty() {
            self.mr
                .par_iter_mut()
                .zip(&src)
                .for_each(|(m, &s)| *m = carried(s, &old.mr));
        } else {
            self.mr.fill([0.0; 3]);
        }
        self.touch
            .par_iter_mut()
            .zip(&src)
            .for_each(|(t, s)| *t = s.is_some());
    }

    /// Sets each pair's r* = rᵢrⱼ/(rᵢ + rⱼ) and m* = mᵢmⱼ/(mᵢ + mⱼ) with the contact law's own
    /// operations (the same bits), so the lane kernel loads them instead of dividing twice per
    /// contact and step: the divider is its narrowest unit. Call after the list or the particles'
    /// order changes.
    pub fn set_effective(&mut self, radius: &[f64], mass: &[f64]) {
        self.eff = self
            .i
            .par_iter()
            .zip(self.j.par_iter())
            .with_min_len(4096)
            .map(|(&a, &b)| {
                let (ri, rj) = (radius[a as usize], radius[b as usize]);
                let (mi, mj) = (mass[a as usize], mass[b as usize]);
                [ri * rj / (ri + rj), mi * mj / (mi + mj)]
            })
            .collect();
    }

    /// Bytes held (capacity).
    pub fn memory_bytes(&self) -> usize {
        (self.i.capacity() + self.j.capacity() + self.second_pos.capacity()) * 4
            + (self.first_start.capacity() + self.second_start.capacity()) * 4
            + (self.xi.capacity() + self.mr.capacity()) * 24
            + self.eff.capacity() * 16
            + self.touch.capacity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `n` points uniform in the box [lo, lo + size], from a seeded generator.
    fn points(seed: u64, n: usize, lo: V3, size: V3) -> Vec<V3> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| [0, 1, 2].map(|k| lo[k] + size[k] * rng.random::<f64>()))
            .collect()
    }

    #[test]
    fn cells_run_fastest_along_the_axis_of_fewest_cells() {
        // A 1.0 × 0.5 × 0.1 m bin in 10 mm cells: 100 × 50 × 10 cells, depth fastest, then y, then x.
        let grid = Grid::new([0.0; 3], [1.0, 0.5, 0.1], 0.01);
        assert_eq!(grid.dims, [10, 50, 100]);
        let at = |x: V3| grid.index(grid.coords(x));
        let c = at([0.305, 0.205, 0.055]);
        assert_eq!(at([0.305, 0.205, 0.065]), c + 1);
        assert_eq!(at([0.305, 0.215, 0.055]), c + 10);
        assert_eq!(at([0.315, 0.205, 0.055]), c + 500);
    }

    #[test]
    fn coords_are_the_clamped_floor() {
        // ⌊(x − lo)/edge⌋ clamped to [0, dims − 1], NaN to 0, at and around cell boundaries.
        let grid = Grid::new([-0.1, 0.0, 0.2], [0.9, 0.5, 0.3], 0.01);
        let want = |x: V3| {
            [0, 1, 2].map(|k| {
                let a = grid.axes[k];
                let c = ((x[a] - grid.lo[k]) * grid.inv_h[k]).floor();
                if c.is_nan() || c <= 0.0 {
                    0
                } else {
                    (c as usize).min(grid.dims[k] - 1)
                }
            })
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20_000 {
            let x = [0, 1, 2].map(|_| rng.random::<f64>() * 1.6 - 0.3);
            assert_eq!(grid.coords(x), want(x), "{x:?}");
        }
        for v in [
            -1.0,
            -0.0,
            0.0,
            0.01,
            0.02 - 1e-17,
            0.5,
            0.9,
            5.0,
            f64::NAN,
            f64::INFINITY,
        ] {
            for x in [[v, 0.25, 0.25], [0.4, v, 0.25], [0.4, 0.25, v]] {
                assert_eq!(grid.coords(x), want(x), "{x:?}");
            }
        }
    }

    #[test]
    fn fitted_grid_sorts_and_scans_as_the_whole_grid() {
        // Particles in a corner of a tall domain (a bed under the headroom of a ploughing box): the
        // stored box holds only their cells, the order is the whole grid's cell order (stable), and
        // box scans and the pair list find exactly what a brute-force search does.
        let n = 2000;
        let pos = points(3, n, [0.3, 0.2, 0.0], [0.2, 0.2, 0.04]);
        let mut grid = Grid::new([0.0; 3], [1.0, 1.0, 0.5], 0.01);
        let whole = grid.dims[0] * grid.dims[1] * grid.dims[2];
        let perm = grid.sort_order(&pos);
        let full_index = |x: V3| {
            let c = grid.coords(x);
            (c[2] * grid.dims[1] + c[1]) * grid.dims[0] + c[0]
        };
        let mut want: Vec<u32> = (0..n as u32).collect();
        want.sort_by_key(|&k| full_index(pos[k as usize]));
        assert_eq!(perm, want);
        let pos: Vec<V3> = perm.iter().map(|&k| pos[k as usize]).collect();
        // The sort bins the particles as they lie once permuted.
        let from_sort = grid.cell_start.clone();
        grid.bin(&pos);
        assert_eq!(grid.cell_start, from_sort);
        let stored = grid.cell_start.len() - 1;
        assert!(stored * 20 < whole, "{stored} of {whole} cells stored");
        // A box scan, partly outside the particles' cells, and one that misses them.
        let (lo, hi) = ([0.25, 0.35, 0.01], [0.42, 0.9, 0.3]);
        let mut got = Vec::new();
        grid.for_each_in_box(lo, hi, |p| got.push(p));
        let cell = |x: V3| grid.coords(x);
        let (a, b) = (cell(lo), cell(hi));
        let inside: Vec<usize> = (0..n)
            .filter(|&p| (0..3).all(|k| a[k] <= cell(pos[p])[k] && cell(pos[p])[k] <= b[k]))
            .collect();
        got.sort();
        assert!(
            inside.len() > 50 && got == inside,
            "{} vs {}",
            got.len(),
            inside.len()
        );
        let mut none = 0;
        grid.for_each_in_box([0.6, 0.6, 0.2], [0.9, 0.9, 0.4], |_| none += 1);
        assert_eq!(none, 0);
        let radius = vec![0.003; n];
        let active = vec![true; n];
        let pl = PairList::build(&grid, &pos, &radius, &active, 0.002, false);
        let mut pairs: Vec<(u32, u32)> = pl.i.iter().zip(&pl.j).map(|(&a, &b)| (a, b)).collect();
        pairs.sort();
        let mut brute = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                if norm2(sub(pos[b], pos[a])) < 0.008 * 0.008 {
                    brute.push((a as u32, b as u32));
                }
            }
        }
        assert!(brute.len() > 100);
        assert_eq!(pairs, brute);
    }

    #[test]
    fn pair_list_matches_brute_force() {
        // Every pair with gap < skin must be found exactly once, no other pair (brute force O(n²) reference).
        // n is above the smallest force block, so some pairs cross blocks and get slots.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 3000;
        let mut pos: Vec<V3> = (0..n)
            .map(|_| {
                [
                    rng.random::<f64>() * 0.2,
                    rng.random::<f64>() * 0.1,
                    rng.random::<f64>() * 0.1,
                ]
            })
            .collect();
        let radius: Vec<f64> = (0..n)
            .map(|_| 0.003 + 0.002 * rng.random::<f64>())
            .collect();
        let mut active: Vec<bool> = (0..n).map(|k| k % 3 != 0).collect();
        let skin = 0.002;
        let mut grid = Grid::new([0.0; 3], [0.2, 0.1, 0.1], 2.0 * 0.005 + skin);
        let perm = grid.sort_order(&pos);
        pos = perm.iter().map(|&k| pos[k as usize]).collect();
        let radius: Vec<f64> = perm.iter().map(|&k| radius[k as usize]).collect();
        active = perm.iter().map(|&k| active[k as usize]).collect();
        grid.bin(&pos);
        let pl = PairList::build(&grid, &pos, &radius, &active, skin, false);
        let mut got: Vec<(u32, u32)> = pl.i.iter().zip(&pl.j).map(|(&a, &b)| (a, b)).collect();
        got.sort();
        let mut want = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                let cut = radius[a] + radius[b] + skin;
                if (active[a] || active[b]) && norm2(sub(pos[b], pos[a])) < cut * cut {
                    want.push((a as u32, b as u32));
                }
            }
        }
        assert_eq!(got, want);
        assert!(want.len() > 100, "test scene too sparse: {}", want.len());
        // Within each particle's row the touching pairs come first.
        for a in 0..n {
            let row = pl.first_start[a] as usize..pl.first_start[a + 1] as usize;
            let touching = pl.j[row].iter().map(|&b| {
                let rs = radius[a] + radius[b as usize];
                norm2(sub(pos[b as usize], pos[a])) < rs * rs
            });
            let flags: Vec<bool> = touching.collect();
            assert!(
                flags.windows(2).all(|w| w[0] || !w[1]),
                "row {a}: {flags:?}"
            );
        }
        // Second-particle slots of the block-crossing pairs: a permutation of 0..slots, each inside
        // its particle's range; pairs inside a block have none.
        let mut seen = vec![0; pl.slots()];
        for (k, &pos) in pl.second_pos.iter().enumerate() {
            let (a, b) = (pl.i[k], pl.j[k]);
            let blk = pl.block_start.partition_point(|&s| s <= a) - 1;
            if b < pl.block_start[blk + 1] {
                assert_eq!(pos, u32::MAX);
                continue;
            }
            let b = b as usize;
            assert!(pl.second_start[b] <= pos && pos < pl.second_start[b + 1]);
            seen[pos as usize] += 1;
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert!(
            pl.slots() > 0 && pl.slots() < pl.i.len() / 2,
            "{} of {}",
            pl.slots(),
            pl.i.len()
        );
    }
    #[test]
    fn force_blocks_grow_with_the_list() {
        // 16 blocks up to 16 × MAX_BLOCK_PAIRS pairs, one per MAX_BLOCK_PAIRS beyond; each block within
        // its share plus one row; the blocks cover every particle in order.
        for (n, per) in [
            (1000usize, 4u32),
            (100_000, 4),
            (1_000_000, 4),
            (1_000_000, 9),
        ] {
            let first: Vec<u32> = (0..=n as u32).map(|a| a * per).collect();
            let total = n * per as usize;
            let starts = force_block_starts(&first);
            let want = FORCE_BLOCKS.max(total.div_ceil(MAX_BLOCK_PAIRS));
            assert_eq!(starts.len() - 1, want, "n {n} × {per}");
            assert!(starts[0] == 0 && *starts.last().unwrap() as usize == n);
            assert!(starts.windows(2).all(|w| w[0] < w[1]));
            let share = total.div_ceil(want);
            for w in starts.windows(2) {
                let pairs = (first[w[1] as usize] - first[w[0] as usize]) as usize;
                assert!(pairs <= share + per as usize, "{pairs} > {share}");
            }
        }
    }

    #[test]
    fn histories_follow_their_pairs_through_a_permutation() {
        // Each touching pair's spring must reach the same two particles after they are re-sorted,
        // negated exactly when the pair's first particle changed; untouched or zero springs stay zero.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let n = 400;
        let pos: Vec<V3> = (0..n)
            .map(|_| {
                [
                    0.1 * rng.random::<f64>(),
                    0.05 * rng.random::<f64>(),
                    0.05 * rng.random::<f64>(),
                ]
            })
            .collect();
        let radius = vec![0.003; n];
        let active = vec![true; n];
        let mut grid = Grid::new([0.0; 3], [0.1, 0.05, 0.05], 0.008);
        let sorted = grid.sort_order(&pos);
        let pos: Vec<V3> = sorted.iter().map(|&k| pos[k as usize]).collect();
        grid.bin(&pos);
        let mut old = PairList::build(&grid, &pos, &radius, &active, 0.002, true);
        assert!(old.i.len() > 200, "too sparse: {}", old.i.len());
        for k in 0..old.i.len() {
            if k % 3 != 2 {
                old.touch[k] = true;
                old.xi[k] = [k as f64, 1.0, -2.0];
                old.mr[k] = [0.5, k as f64, 3.0];
            }
        }
        // Shuffle, then sort by cell again (the stable sort keeps the shuffled order inside each
        // cell, so many pairs change their first particle): new k ← old perm[k].
        let mut shuffle: Vec<u32> = (0..n as u32).collect();
        for a in (1..n).rev() {
            shuffle.swap(a, rng.random_range(0..=a));
        }
        let shuffled: Vec<V3> = shuffle.iter().map(|&k| pos[k as usize]).collect();
        let perm: Vec<u32> = grid
            .sort_order(&shuffled)
            .iter()
            .map(|&k| shuffle[k as usize])
            .collect();
        let new_pos: Vec<V3> = perm.iter().map(|&k| pos[k as usize]).collect();
        grid.bin(&new_pos);
        let mut new = PairList::build(&grid, &new_pos, &radius, &active, 0.002, true);
        assert_eq!(new.i.len(), old.i.len());
        new.carry_history(&old, &perm);
        let (mut carried, mut flipped) = (0, 0);
        for k in 0..new.i.len() {
            let (oa, ob) = (perm[new.i[k] as usize], perm[new.j[k] as usize]);
            let (lo, hi) = (oa.min(ob), oa.max(ob));
            let ok = (old.first_start[lo as usize]..old.first_start[lo as usize + 1])
                .find(|&q| old.j[q as usize] == hi)
                .expect("same pair set") as usize;
            let s = if oa < ob { 1.0 } else { -1.0 };
            if ok % 3 != 2 {
                carried += 1;
                flipped += (oa > ob) as usize;
                assert!(new.touch[k]);
                assert_eq!(new.xi[k], old.xi[ok].map(|x| s * x));
                assert_eq!(new.mr[k], old.mr[ok].map(|x| s * x));
            } else {
                assert!(!new.touch[k] && new.xi[k] == [0.0; 3] && new.mr[k] == [0.0; 3]);
            }
        }
        assert!(
            carried > 100 && flipped > 20,
            "{carried} carried, {flipped} flipped"
        );
    }
}
