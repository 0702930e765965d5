//! The engine's sphere–tool-mesh contact query outside the engine, so that it can be timed and checked
//! against other implementations (`examples/mesh_query_vs_parry.rs`). Not needed to run simulations.
//!
//! Two jobs, as the engine splits them:
//! - at a neighbour rebuild, each particle's candidate triangles: those within its radius + skin
//!   ([`MeshProbe::candidates`]: the engine's code, a BVH of the triangles per sphere;
//!   [`MeshProbe::candidates_per_triangle`]: the cell-grid scan per triangle it replaced);
//! - every step, the contacts of a sphere with its candidates ([`MeshProbe::contacts`]: the engine's
//!   closest-feature test and feature deduplication, the same code the step runs).

use super::error::DemResult;
use super::mesh_tool::{MeshHit, RigidMotion, Tool};
use super::neighbour::Grid;
use super::vec3::V3;
use crate::mesh::TriMesh;

/// One contact: the triangle it is booked on, its feature (kind << 32 | face/edge/vertex id; kind 0 face,
/// 1 edge, 2 vertex), the closest point on the mesh [m] and the distance to the sphere centre [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeHit {
    pub tri: u32,
    pub feature: u64,
    pub point: V3,
    pub dist: f64,
}

/// Work vectors of [`MeshProbe::contacts`], reused between calls as the engine reuses them.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    raw: Vec<MeshHit>,
    out: Vec<MeshHit>,
    hits: Vec<ProbeHit>,
}

/// Spheres binned in the engine's cell grid (cell edge 2 r_max + skin), as a rebuild bins them.
#[derive(Clone, Debug)]
pub struct ProbeGrid {
    grid: Grid,
    /// Sorted index k ← input index perm[k].
    perm: Vec<u32>,
    pos: Vec<V3>,
    rad: Vec<f64>,
    lo: V3,
    hi: V3,
    skin: f64,
    r_max: f64,
}

impl ProbeGrid {
    /// Bins the spheres (`pos`, `rad`) over their bounding box.
    pub fn new(pos: &[V3], rad: &[f64], skin: f64) -> Self {
        let r_max = rad.iter().copied().fold(0.0, f64::max);
        let m = r_max + skin;
        let lo = [0, 1, 2].map(|k| pos.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min) - m);
        let hi = [0, 1, 2].map(|k| pos.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max) + m);
        let mut grid = Grid::new(lo, hi, 2.0 * r_max + skin);
        let perm = grid.sort_order(pos);
        Self {
            grid,
            pos: perm.iter().map(|&k| pos[k as usize]).collect(),
            rad: perm.iter().map(|&k| rad[k as usize]).collect(),
            perm,
            lo,
            hi,
            skin,
            r_max,
        }
    }
}

/// Candidate triangles of each sphere (CSR in input order, ascending triangle ids).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Candidates {
    pub start: Vec<u32>,
    pub tris: Vec<u32>,
}

impl Candidates {
    /// From (sphere, triangle) pairs of `n` spheres (sorted here).
    pub fn from_pairs(n: usize, mut pairs: Vec<(u32, u32)>) -> Self {
        pairs.sort_unstable();
        let mut start = vec![0u32; n + 1];
        for &(p, _) in &pairs {
            start[p as usize + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        Self {
            start,
            tris: pairs.into_iter().map(|p| p.1).collect(),
        }
    }

    /// Candidates of sphere `p`.
    pub fn of(&self, p: usize) -> &[u32] {
        &self.tris[self.start[p] as usize..self.start[p + 1] as usize]
    }
}

/// A static tool mesh with the engine's topology and contact query.
#[derive(Clone, Debug)]
pub struct MeshProbe {
    tool: Tool,
}

impl MeshProbe {
    /// The tool at rest (the mesh is checked as [`super::Simulation::add_tool`] checks it).
    pub fn new(mesh: TriMesh) -> DemResult<Self> {
        Ok(Self {
            tool: Tool::new(mesh, 0, RigidMotion::default(), 0.0)?,
        })
    }

    /// Distance from `p` to triangle `t` [m].
    pub fn distance(&self, p: V3, t: u32) -> f64 {
        self.tool.distance(p, t)
    }

    /// The rebuild's candidate lists, by the engine's code ([`Tool`]'s BVH broad phase per sphere).
    pub fn candidates(&self, g: &ProbeGrid) -> Candidates {
        let act = vec![true; g.pos.len()];
        let pairs = self
            .tool
            .candidates(
                0,
                &g.grid,
                (&g.pos, &g.rad, &act),
                g.r_max,
                g.skin,
                (g.lo, g.hi),
            )
            .into_iter()
            .map(|(p, _, t)| (g.perm[p as usize], t))
            .collect();
        Candidates::from_pairs(g.pos.len(), pairs)
    }

    /// The same lists by the hand-written broad phase the engine used before the BVH: for each triangle,
    /// the spheres in the grid cells of its box grown by r_max + skin, then the exact distance test.
    pub fn candidates_per_triangle(&self, g: &ProbeGrid) -> Candidates {
        let reach = g.r_max + g.skin;
        let mut pairs = Vec::new();
        for t in 0..self.tool.mesh.triangles.len() as u32 {
            let c = self.tool.corners(t);
            let lo = [0, 1, 2].map(|k| c[0][k].min(c[1][k]).min(c[2][k]) - reach);
            let hi = [0, 1, 2].map(|k| c[0][k].max(c[1][k]).max(c[2][k]) + reach);
            if (0..3).any(|k| hi[k] < g.lo[k] || lo[k] > g.hi[k]) {
                continue;
            }
            g.grid.for_each_in_box(lo, hi, |p| {
                if self.tool.distance(g.pos[p], t) < g.rad[p] + g.skin {
                    pairs.push((g.perm[p], t));
                }
            });
        }
        Candidates::from_pairs(g.pos.len(), pairs)
    }

    /// Contacts of the sphere (`c`, `r`) with the candidate triangles `tris` (ascending), deduplicated by
    /// feature: the engine's per-step query.
    pub fn contacts<'a>(&self, c: V3, r: f64, tris: &[u32], s: &'a mut Scratch) -> &'a [ProbeHit] {
        s.out.clear();
        self.tool.detect(c, r, tris, &mut s.raw, &mut s.out);
        s.hits.clear();
        s.hits.extend(s.out.iter().map(|h| ProbeHit {
            tri: h.tri,
            feature: h.key,
            point: h.q,
            dist: h.dist,
        }));
        &s.hits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_are_the_brute_force_ones() {
        let mesh = TriMesh::rectangle(0.0, 0.1, 0.0, 0.1, 0.0, 8, 8);
        let probe = MeshProbe::new(mesh).unwrap();
        let (r, skin) = (0.005, 0.002);
        let pos: Vec<V3> = (0..400)
            .map(|k| {
                let f = k as f64;
                [
                    (f * 0.37) % 0.12 - 0.01,
                    (f * 0.53) % 0.12 - 0.01,
                    (f * 0.11) % 0.03 - 0.015,
                ]
            })
            .collect();
        let rad = vec![r; pos.len()];
        let grid = ProbeGrid::new(&pos, &rad, skin);
        let got = probe.candidates(&grid);
        let mut pairs = Vec::new();
        for (p, &x) in pos.iter().enumerate() {
            for t in 0..128 {
                if probe.distance(x, t) < r + skin {
                    pairs.push((p as u32, t));
                }
            }
        }
        assert!(!pairs.is_empty());
        assert_eq!(got, Candidates::from_pairs(pos.len(), pairs));
        assert_eq!(probe.candidates_per_triangle(&grid), got);
        // A sphere over a face of the plate touches that face only, at the foot of the perpendicular.
        let all: Vec<u32> = (0..128).collect();
        let mut s = Scratch::default();
        let h = probe.contacts([0.051, 0.052, 0.003], r, &all, &mut s);
        assert_eq!(h.len(), 1, "{h:?}");
        assert_eq!(h[0].feature >> 32, 0);
        assert!((h[0].dist - 0.003).abs() < 1e-15);
    }
}
