//! The neighbour rebuild, done when the lists may have expired (a particle moved skin/2, or particle
//! and tool motion together reach the skin) or the particle set changed: particles sorted by cell,
//! the pair list rebuilt with its contact histories carried over, the wall rows of the particles
//! near a wall, and the particle–triangle candidate lists of the tools.

use super::pair_contacts::PairOut;
use super::Simulation;
use crate::dem::contact::ContactHistory;
use crate::dem::neighbour::{Grid, PairList};
use crate::dem::rolling::RollingModel;
use crate::dem::vec3::V3;
use crate::dem::walls::AxisWall;

impl Simulation {
    /// Sorts particles by cell, rebuilds the pair list (carrying contact histories over) and
    /// the particle–triangle candidate lists.
    pub(super) fn rebuild(&mut self) {
        let h = 2.0 * self.r_max + self.cfg.skin;
        let mut grid = Grid::new(self.cfg.domain_lo, self.cfg.domain_hi, h);
        let perm = grid.sort_order(&self.p.position);
        self.p.permute(&perm);
        self.set_kick_factors();
        let mut mh = std::mem::take(&mut self.mesh_hist);
        self.mesh_hist = perm
            .iter()
            .map(|&k| std::mem::take(&mut mh[k as usize]))
            .collect();
        for (k, &id) in self.p.id.iter().enumerate() {
            self.index_of_id[id as usize] = k as u32;
        }
        let old = std::mem::take(&mut self.pairs);
        self.pairs = PairList::build(
            &grid,
            &self.p.position,
            &self.p.radius,
            &self.p.active,
            self.cfg.skin,
            self.cfg.rolling == RollingModel::Epsd2,
        );
        self.pairs.carry_history(&old, &perm);
        self.pairs.set_effective(&self.p.radius, &self.p.mass);
        drop(old);
        self.pair_out.clear();
        self.pair_out.resize(self.pairs.slots(), PairOut::default());
        self.x_ref.clone_from(&self.p.position);
        self.carry_wall_rows(&perm);
        self.t_ref = self.time();
        self.build_mesh_candidates(&grid);
        self.need_rebuild = false;
        self.rebuilds += 1;
    }

    /// New wall rows for the particles near a wall at `x_ref` (after the permutation `perm`, new k ←
    /// old perm[k]), with the histories of rows that stay near carried over.
    fn carry_wall_rows(&mut self, perm: &[u32]) {
        let nw = self.nw();
        let n = self.p.len();
        let mut old_row = vec![u32::MAX; n];
        for (row, &a) in self.wall_particles.iter().enumerate() {
            old_row[a as usize] = row as u32;
        }
        (self.wall_particles, self.wall_near) =
            near_walls(&self.cfg.walls, &self.x_ref, &self.p.radius, self.cfg.skin);
        let rows = self.wall_particles.len();
        let mut hist = vec![ContactHistory::default(); rows * nw];
        let mut touch = vec![0u32; rows];
        for (row, &k) in self.wall_particles.iter().enumerate() {
            let o = old_row
                .get(perm[k as usize] as usize)
                .copied()
                .unwrap_or(u32::MAX);
            if o != u32::MAX {
                let o = o as usize;
                hist[row * nw..(row + 1) * nw]
                    .copy_from_slice(&self.wall_hist[o * nw..(o + 1) * nw]);
                touch[row] = self.wall_touch[o];
            }
        }
        self.wall_hist = hist;
        self.wall_touch = touch;
    }

    fn build_mesh_candidates(&mut self, grid: &Grid) {
        let particles = (&self.p.position[..], &self.p.radius[..], &self.p.active[..]);
        let domain = (self.cfg.domain_lo, self.cfg.domain_hi);
        let mut cand: Vec<(u32, u32, u32)> = Vec::new();
        for (ti, tool) in self.tools.iter().enumerate() {
            cand.extend(tool.candidates(
                ti as u32,
                grid,
                particles,
                self.r_max,
                self.cfg.skin,
                domain,
            ));
        }
        cand.sort_unstable();
        let n = self.p.len();
        self.mesh_start = vec![0u32; n + 1];
        self.mesh_tool = cand.iter().map(|c| c.1).collect();
        self.mesh_tri = cand.iter().map(|c| c.2).collect();
        for c in &cand {
            self.mesh_start[c.0 as usize + 1] += 1;
        }
        for k in 0..n {
            self.mesh_start[k + 1] += self.mesh_start[k];
        }
        self.mesh_particles = (0..n as u32)
            .filter(|&k| self.mesh_start[k as usize + 1] > self.mesh_start[k as usize])
            .collect();
        for k in 0..n {
            if self.mesh_start[k + 1] == self.mesh_start[k] {
                self.mesh_hist[k].clear();
            }
        }
    }
}

/// The particles (at positions `x`, ascending) within R + skin of a wall; only these can touch one
/// before the next rebuild (a rebuild comes after skin/2 of motion).
pub(super) fn near_walls(
    walls: &[AxisWall],
    x: &[V3],
    r: &[f64],
    skin: f64,
) -> (Vec<u32>, Vec<u32>) {
    (0..x.len() as u32)
        .filter_map(|k| {
            let a = k as usize;
            let near = (walls.iter().enumerate())
                .filter(|(_, w)| w.distance(x[a]) < r[a] + skin)
                .fold(0u32, |m, (wi, _)| m | 1 << wi);
            (near != 0).then_some((k, near))
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::vec3::norm;
    use crate::dem::{ParticleInit, SimConfig, SOIL};

    /// Wall histories by particle id: (id, floor spring ξ, touch mask) of each wall row.
    fn wall_rows_by_id(sim: &Simulation) -> Vec<(u32, V3, u32)> {
        let mut rows: Vec<_> = (sim.wall_particles.iter().enumerate())
            .map(|(row, &k)| {
                let xi = sim.wall_hist[row * sim.nw()].xi;
                (sim.p.id[k as usize], xi, sim.wall_touch[row])
            })
            .collect();
        rows.sort_by_key(|r| r.0);
        rows
    }

    /// Wall rows are compact (near-wall particles only) and renumbered at every rebuild: a sticking
    /// particle's tangential spring must come through a reordering of the particles unchanged.
    #[test]
    fn wall_histories_survive_a_reordering() {
        let hi = [0.04, 0.02, 0.04];
        let mut c = SimConfig::new(1e-5, [0.0; 3], hi);
        c.walls = AxisWall::open_box([0.0; 3], hi);
        let mut sim = Simulation::new(c).unwrap();
        // Two spheres creeping on the floor (sticking: non-zero springs) and one floating far from
        // every wall (no wall row).
        let mut a = ParticleInit::at_rest([0.03, 0.01, 0.002], 0.002, SOIL);
        a.velocity = [1e-3, 0.0, 0.0];
        let mut b = ParticleInit::at_rest([0.01, 0.01, 0.002], 0.002, SOIL);
        b.velocity = [0.0, -2e-3, 0.0];
        let f = ParticleInit::at_rest([0.02, 0.01, 0.02], 0.002, SOIL);
        sim.add_particles(&[a, b, f]).unwrap();
        sim.run(200).unwrap();
        let before = wall_rows_by_id(&sim);
        assert_eq!(before.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1]);
        assert!(
            before.iter().all(|r| norm(r.1) > 0.0 && r.2 == 1),
            "{before:?}"
        );
        // Reverse the particle order (new k ← old perm[k]) and carry the wall rows over.
        let n = sim.p.len() as u32;
        let perm: Vec<u32> = (0..n).rev().collect();
        sim.p.permute(&perm);
        sim.x_ref.clone_from(&sim.p.position);
        sim.carry_wall_rows(&perm);
        assert_eq!(wall_rows_by_id(&sim), before);
        assert!(sim.wall_particles.windows(2).all(|w| w[0] < w[1]));
        // A checkpoint keeps them too (rows expanded per particle on write, compacted on read).
        let back = Simulation::restore(&sim.checkpoint()).unwrap();
        assert_eq!(wall_rows_by_id(&back), before);
    }
}
