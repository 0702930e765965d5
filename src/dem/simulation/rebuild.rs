//! The neighbour rebuild, done when the lists may have expired (a particle moved skin/2, or particle
//! and tool motion together reach the skin) or the particle set changed: particles sorted by cell,
//! the pair list rebuilt with its contact histories carried over, the wall rows of the particles
//! near a wall, and the particle–triangle candidate lists of the tools.

use super::pair_contacts::PairOut;
use super::Simulation;
use crate::dem::contact::ContactHistory;
use crate::dem::error::{DemError, DemResult};
use crate::dem::neighbour::{Grid, PairList};
use crate::dem::rolling::RollingModel;
use crate::dem::vec3::V3;
use crate::dem::walls::AxisWall;

impl Simulation {
    /// Sorts particles by cell, rebuilds the pair list (carrying contact histories over) and
    /// the particle–triangle candidate lists.
    pub(super) fn rebuild(&mut self) {
        self.rebuild_after(None);
    }

    /// [`Simulation::rebuild`] after the particles were compacted by `pre` (new k ← old pre[k]) since
    /// the pair list was built: histories are carried through both permutations.
    fn rebuild_after(&mut self, pre: Option<&[u32]>) {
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
        match pre {
            Some(pre) => {
                let through: Vec<u32> = perm.iter().map(|&k| pre[k as usize]).collect();
                self.pairs.carry_history(&old, &through);
            }
            None => self.pairs.carry_history(&old, &perm),
        }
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
        // Old indices reach past the new count when particles were removed (`perm` a subset).
        let old_n = self.wall_particles.last().map_or(0, |&a| a as usize + 1);
        let mut old_row = vec![u32::MAX; old_n];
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

    /// Removes the particles with stable ids `ids` (unknown or already removed ids are refused)
    /// and rebuilds the lists at once, carrying every remaining contact history; the ids of the
    /// others stay valid. A removed particle's last state is the caller's to keep (read it first).
    pub fn remove_particles(&mut self, ids: &[u32]) -> DemResult<()> {
        if ids.is_empty() {
            return Ok(());
        }
        let n = self.p.len();
        let mut gone = vec![false; n];
        for &id in ids {
            let k = self.index_of(id).ok_or(DemError::UnknownParticle(id))?;
            gone[k] = true;
        }
        for &id in ids {
            self.index_of_id[id as usize] = u32::MAX;
        }
        let keep: Vec<u32> = (0..n as u32).filter(|&k| !gone[k as usize]).collect();
        self.p.permute(&keep);
        let mut mh = std::mem::take(&mut self.mesh_hist);
        self.mesh_hist = keep
            .iter()
            .map(|&k| std::mem::take(&mut mh[k as usize]))
            .collect();
        self.x_ref = keep.iter().map(|&k| self.x_ref[k as usize]).collect();
        self.carry_wall_rows(&keep);
        for (k, &id) in self.p.id.iter().enumerate() {
            self.index_of_id[id as usize] = k as u32;
        }
        self.total_mass = self.p.mass.iter().sum();
        self.rebuild_after(Some(&keep));
        self.ke_last = self.kinetic_energy();
        Ok(())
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
    use crate::dem::error::DemError;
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
        for (k, &id) in sim.p.id.iter().enumerate() {
            sim.index_of_id[id as usize] = k as u32;
        }
        sim.x_ref.clone_from(&sim.p.position);
        sim.carry_wall_rows(&perm);
        assert_eq!(wall_rows_by_id(&sim), before);
        assert!(sim.wall_particles.windows(2).all(|w| w[0] < w[1]));
        // A checkpoint keeps them too (rows expanded per particle on write, compacted on read).
        let back = Simulation::restore(&sim.checkpoint()).unwrap();
        assert_eq!(wall_rows_by_id(&back), before);
    }

    /// Removing particles keeps every other id valid, drops the removed ones from snapshots and
    /// lookups, gives new particles fresh ids, and a checkpoint taken after a removal continues
    /// bit-identically.
    #[test]
    fn removed_particles_leave_and_the_rest_carry_on() {
        let hi = [0.06, 0.02, 0.04];
        let mut c = SimConfig::new(1e-5, [0.0; 3], hi);
        c.walls = AxisWall::open_box([0.0; 3], hi);
        let mut sim = Simulation::new(c).unwrap();
        let init: Vec<ParticleInit> = (0..12)
            .map(|k| {
                let x = [
                    0.005 + 0.0045 * k as f64,
                    0.01,
                    0.003 + 0.0005 * (k % 3) as f64,
                ];
                ParticleInit {
                    tag: 100 + k,
                    active: k % 4 != 0,
                    ..ParticleInit::at_rest(x, 0.002, SOIL)
                }
            })
            .collect();
        sim.add_particles(&init).unwrap();
        sim.run(300).unwrap();
        sim.remove_particles(&[0, 4, 7]).unwrap();
        assert!(sim.index_of(4).is_none() && sim.index_of(5).is_some());
        assert_eq!(sim.particles().len(), 9);
        let snap = sim.snapshot();
        assert_eq!(snap.id, [1, 2, 3, 5, 6, 8, 9, 10, 11]);
        assert_eq!(snap.tag, [101, 102, 103, 105, 106, 108, 109, 110, 111]);
        assert!(matches!(
            sim.remove_particles(&[4]),
            Err(DemError::UnknownParticle(4))
        ));
        let id = sim
            .add_particles(&[ParticleInit::at_rest([0.03, 0.01, 0.03], 0.002, SOIL)])
            .unwrap();
        assert_eq!(id, 12);
        sim.run(50).unwrap();
        let mut back = Simulation::restore(&sim.checkpoint()).unwrap();
        sim.run(300).unwrap();
        back.run(300).unwrap();
        assert_eq!(sim.snapshot(), back.snapshot());
        assert!(sim
            .snapshot()
            .position
            .iter()
            .all(|x| x[2] > 0.0 && x[2] < 0.04));
    }

    /// A particle that touches no one carries no weight in the others' motion: removing a far held
    /// particle changes the rest only by the order of sums (here not at all over a short run).
    #[test]
    fn removing_an_untouched_held_particle_changes_nothing_nearby() {
        let hi = [0.08, 0.02, 0.04];
        let mut c = SimConfig::new(1e-5, [0.0; 3], hi);
        c.walls = AxisWall::open_box([0.0; 3], hi);
        let pile: Vec<ParticleInit> = (0..6)
            .map(|k| {
                ParticleInit::at_rest(
                    [
                        0.005 + 0.0041 * k as f64,
                        0.01,
                        0.0025 + 0.003 * (k % 2) as f64,
                    ],
                    0.002,
                    SOIL,
                )
            })
            .chain(std::iter::once(ParticleInit {
                active: false,
                ..ParticleInit::at_rest([0.07, 0.01, 0.002], 0.002, SOIL)
            }))
            .collect();
        let mut a = Simulation::new(c.clone()).unwrap();
        a.add_particles(&pile).unwrap();
        let mut b = a.clone();
        a.run(10).unwrap();
        b.run(10).unwrap();
        b.remove_particles(&[6]).unwrap();
        a.run(400).unwrap();
        b.run(400).unwrap();
        let (sa, sb) = (a.snapshot(), b.snapshot());
        for k in 0..6 {
            for d in 0..3 {
                assert!(
                    (sa.position[k][d] - sb.position[k][d]).abs() < 1e-12,
                    "{k} {d}"
                );
            }
        }
    }
}
