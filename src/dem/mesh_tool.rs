//! Rigid triangle-mesh tools with prescribed motion, sphere–triangle contact on faces, edges and
//! vertices without double counting, and per-triangle load/wear accumulators.
//!
//! Contact features: the closest point of a sphere centre on a triangle lies on its face, one of its
//! edges or one of its vertices (Ericson, *Real-Time Collision Detection* §5.1.5). A triangle pair sharing
//! an edge reports the same edge feature, so contacts are keyed by feature, not by triangle. An edge
//! contact is kept only if the centre lies in the edge's Voronoi region (it does not project into an
//! adjacent face) and no adjacent face is touched; a vertex contact only if the centre lies behind every
//! incident edge and no incident face or edge is touched. A sphere on a flat mesh thus gets exactly one
//! contact wherever it sits; a concave crease gets one per face, a convex ridge one on the edge.
//!
//! Candidates: at each neighbour rebuild a particle lists the triangles within its radius + skin
//! (`Tool::candidates`); the broad phase is a parry3d-f64 BVH of the triangles in the tool's reference
//! pose, queried per particle (the exact distance test decides, so the lists are those of a brute-force
//! scan). Every step tests only those lists (`Tool::detect`). Measured against the alternatives in
//! `examples/mesh_query_vs_parry.rs` (docs/parry.md).

use std::collections::HashMap;

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use rayon::prelude::*;

use super::contact::ContactHistory;
use super::error::{DemError, DemResult};
use super::neighbour::Grid;
use super::vec3::{add, cross, dot, mat_vec, norm, norm2, rotation_matrix, scale, sub, V3};
use crate::mesh::TriMesh;

/// Growth of the BVH query box beyond a sphere's reach [m]: covers the rounding between the world pose
/// and the reference pose (~1e-15 m for coordinates of metres), so the broad phase never misses a
/// triangle the exact distance test would keep.
const BROAD_MARGIN_M: f64 = 1e-9;

/// Prescribed rigid motion: translation at constant velocity, optional rotation at constant angular
/// velocity about a pivot that travels with the tool.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigidMotion {
    /// Translation velocity [m/s].
    pub velocity: V3,
    /// Angular velocity [rad/s] about `pivot`.
    pub angular_velocity: V3,
    /// Rotation centre at the moment the tool is added [m].
    pub pivot: V3,
}

/// Kind of the closest feature of a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Region {
    Face,
    /// Local edge k: vertices (k, k+1 mod 3).
    Edge(u8),
    /// Local vertex k.
    Vertex(u8),
}

/// Closest point of triangle (a, b, c) to p, with its feature (Ericson §5.1.5).
#[inline(always)]
pub(crate) fn closest_point(p: V3, a: V3, b: V3, c: V3) -> (V3, Region) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Region::Vertex(0));
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Region::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (add(a, scale(ab, v)), Region::Edge(0));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Region::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (add(a, scale(ac, w)), Region::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (add(b, scale(sub(c, b), w)), Region::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (add(a, add(scale(ab, v), scale(ac, w))), Region::Face)
}

/// Edge/vertex adjacency of a mesh (CSR lists).
#[derive(Clone, Debug, Default)]
pub(crate) struct Topology {
    /// Global edge id of local edges (v0v1, v1v2, v2v0) of each triangle.
    pub tri_edges: Vec<[u32; 3]>,
    pub edge_verts: Vec<[u32; 2]>,
    pub edge_tri_start: Vec<u32>,
    pub edge_tris: Vec<u32>,
    pub vert_tri_start: Vec<u32>,
    pub vert_tris: Vec<u32>,
    pub vert_edge_start: Vec<u32>,
    pub vert_edges: Vec<u32>,
}

fn csr(n: usize, pairs: &[(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for &(a, _) in pairs {
        start[a as usize + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut out = vec![0u32; pairs.len()];
    for &(a, b) in pairs {
        out[fill[a as usize] as usize] = b;
        fill[a as usize] += 1;
    }
    (start, out)
}

impl Topology {
    fn new(mesh: &TriMesh) -> Self {
        let mut edge_id: HashMap<(u32, u32), u32> = HashMap::new();
        let mut edge_verts = Vec::new();
        let mut tri_edges = Vec::with_capacity(mesh.triangles.len());
        let mut et = Vec::new();
        let mut vt = Vec::new();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let mut ids = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let id = *edge_id.entry(key).or_insert_with(|| {
                    edge_verts.push([key.0, key.1]);
                    (edge_verts.len() - 1) as u32
                });
                ids[k] = id;
                et.push((id, t as u32));
                vt.push((tri[k], t as u32));
            }
            tri_edges.push(ids);
        }
        let mut ve = Vec::new();
        for (e, v) in edge_verts.iter().enumerate() {
            ve.push((v[0], e as u32));
            ve.push((v[1], e as u32));
        }
        let (edge_tri_start, edge_tris) = csr(edge_verts.len(), &et);
        let (vert_tri_start, vert_tris) = csr(mesh.vertices.len(), &vt);
        let (vert_edge_start, vert_edges) = csr(mesh.vertices.len(), &ve);
        Self {
            tri_edges,
            edge_verts,
            edge_tri_start,
            edge_tris,
            vert_tri_start,
            vert_tris,
            vert_edge_start,
            vert_edges,
        }
    }
    fn edge_tris(&self, e: u32) -> &[u32] {
        &self.edge_tris
            [self.edge_tri_start[e as usize] as usize..self.edge_tri_start[e as usize + 1] as usize]
    }
    fn vert_tris(&self, v: u32) -> &[u32] {
        &self.vert_tris
            [self.vert_tri_start[v as usize] as usize..self.vert_tri_start[v as usize + 1] as usize]
    }
    fn vert_edges(&self, v: u32) -> &[u32] {
        &self.vert_edges[self.vert_edge_start[v as usize] as usize
            ..self.vert_edge_start[v as usize + 1] as usize]
    }
}

const KIND_FACE: u64 = 0;
const KIND_EDGE: u64 = 1;
const KIND_VERTEX: u64 = 2;

/// A sphere–feature contact found this step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeshHit {
    /// Triangle the load is booked on (the lowest-index triangle reporting the feature).
    pub tri: u32,
    /// Feature key: kind << 32 | face/edge/vertex id.
    pub key: u64,
    /// Closest point on the mesh [m].
    pub q: V3,
    pub dist: f64,
}

/// A rigid, massive mesh tool.
#[derive(Clone, Debug)]
pub struct Tool {
    /// The mesh in its pose at the moment it was added.
    pub mesh: TriMesh,
    /// Material index.
    pub material: usize,
    /// Prescribed motion.
    pub motion: RigidMotion,
    /// Simulation time at which it was added [s].
    pub(crate) t0: f64,
    /// Current world vertex positions [m].
    pub(crate) vertices: Vec<V3>,
    pub(crate) topo: Topology,
    /// Bounding-volume hierarchy (parry3d-f64) of the triangles in the reference pose (`mesh`): the
    /// broad phase of the rebuild's candidate lists.
    pub(crate) bvh: Bvh,
    /// Rotation of the current pose relative to the reference.
    pub(crate) rot: [[f64; 3]; 3],
    /// Current pivot position [m].
    pub(crate) pivot_now: V3,
    /// Largest distance of a vertex from the pivot [m] (displacement bound under rotation).
    pub(crate) reach: f64,
    /// Total force of soil on the tool, last step [N].
    pub force: V3,
    /// Total torque of soil on the tool about its current pivot, last step [N m].
    pub torque: V3,
    /// Per-triangle force of soil on the tool, last step [N].
    pub tri_force: Vec<V3>,
    /// Per-triangle force summed over steps since the last [`Tool::reset_accumulators`] [N·steps].
    pub tri_force_sum: Vec<V3>,
    /// Per-triangle Archard sum Σ Fn |Δs_t| [N m] (wear volume = W × this).
    pub tri_archard: Vec<f64>,
    /// Per-triangle number of contacts, last step.
    pub tri_contacts: Vec<u32>,
    /// Per-triangle number of contact-steps since the last reset.
    pub tri_contact_steps: Vec<u64>,
    /// Steps accumulated in the sums since the last reset.
    pub accumulated_steps: u64,
}

impl Tool {
    pub(crate) fn new(
        mesh: TriMesh,
        material: usize,
        motion: RigidMotion,
        t0: f64,
    ) -> DemResult<Self> {
        if mesh.triangles.is_empty() {
            return Err(DemError::InvalidMesh("no triangles".into()));
        }
        let nv = mesh.vertices.len();
        if nv >= (1 << 31) {
            return Err(DemError::InvalidMesh(format!(
                "{nv} vertices, at most 2^31"
            )));
        }
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if tri.iter().any(|&v| v as usize >= nv) {
                return Err(DemError::InvalidMesh(format!(
                    "triangle {t} references vertex {:?} but the mesh has {nv} vertices",
                    tri
                )));
            }
            let a = mesh.triangle_area(t);
            if !(a.is_finite() && a > 0.0) {
                return Err(DemError::InvalidMesh(format!(
                    "triangle {t} is degenerate (area {a:e} m²)"
                )));
            }
        }
        for (name, v) in [
            ("velocity", motion.velocity),
            ("angular_velocity", motion.angular_velocity),
            ("pivot", motion.pivot),
        ] {
            if !super::vec3::is_finite(v) {
                return Err(DemError::InvalidMesh(format!(
                    "motion {name} is not finite"
                )));
            }
        }
        let nt = mesh.triangles.len();
        let reach = mesh
            .vertices
            .iter()
            .map(|&v| norm(sub(v, motion.pivot)))
            .fold(0.0, f64::max);
        let boxes: Vec<Aabb> = (0..nt)
            .map(|t| {
                let c = mesh.corners(t);
                let lo = [0, 1, 2].map(|k| c[0][k].min(c[1][k]).min(c[2][k]));
                let hi = [0, 1, 2].map(|k| c[0][k].max(c[1][k]).max(c[2][k]));
                Aabb::new(Vector::from_array(lo), Vector::from_array(hi))
            })
            .collect();
        Ok(Self {
            topo: Topology::new(&mesh),
            bvh: Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes),
            vertices: mesh.vertices.clone(),
            rot: rotation_matrix([0.0; 3]),
            pivot_now: motion.pivot,
            reach,
            mesh,
            material,
            motion,
            t0,
            force: [0.0; 3],
            torque: [0.0; 3],
            tri_force: vec![[0.0; 3]; nt],
            tri_force_sum: vec![[0.0; 3]; nt],
            tri_archard: vec![0.0; nt],
            tri_contacts: vec![0; nt],
            tri_contact_steps: vec![0; nt],
            accumulated_steps: 0,
        })
    }

    /// Moves the tool to its pose at simulation time `t`.
    pub(crate) fn set_time(&mut self, t: f64) {
        let tau = t - self.t0;
        self.rot = rotation_matrix(scale(self.motion.angular_velocity, tau));
        self.pivot_now = add(self.motion.pivot, scale(self.motion.velocity, tau));
        let p0 = self.motion.pivot;
        for (x, &x0) in self.vertices.iter_mut().zip(&self.mesh.vertices) {
            *x = add(self.pivot_now, mat_vec(&self.rot, sub(x0, p0)));
        }
    }

    /// Upper bound of any vertex displacement between times `t_a` and `t_b` [m].
    pub(crate) fn displacement_bound(&self, dt: f64) -> f64 {
        dt.abs() * (norm(self.motion.velocity) + norm(self.motion.angular_velocity) * self.reach)
    }

    /// Velocity of the tool material point at `x` [m/s].
    #[inline(always)]
    pub(crate) fn point_velocity(&self, x: V3) -> V3 {
        add(
            self.motion.velocity,
            cross(self.motion.angular_velocity, sub(x, self.pivot_now)),
        )
    }

    /// The mesh in its current pose.
    pub fn current_mesh(&self) -> TriMesh {
        TriMesh {
            vertices: self.vertices.clone(),
            triangles: self.mesh.triangles.clone(),
        }
    }

    /// Current pivot position [m].
    pub fn pivot(&self) -> V3 {
        self.pivot_now
    }

    /// Zeroes the summed accumulators (force sum, Archard sum, contact-steps).
    pub fn reset_accumulators(&mut self) {
        self.tri_force_sum.iter_mut().for_each(|f| *f = [0.0; 3]);
        self.tri_archard.iter_mut().for_each(|f| *f = 0.0);
        self.tri_contact_steps.iter_mut().for_each(|f| *f = 0);
        self.accumulated_steps = 0;
    }

    #[inline(always)]
    pub(crate) fn corners(&self, t: u32) -> [V3; 3] {
        let tri = self.mesh.triangles[t as usize];
        [
            self.vertices[tri[0] as usize],
            self.vertices[tri[1] as usize],
            self.vertices[tri[2] as usize],
        ]
    }

    /// Distance from `p` to triangle `t`.
    #[inline(always)]
    pub(crate) fn distance(&self, p: V3, t: u32) -> f64 {
        let [a, b, c] = self.corners(t);
        norm(sub(p, closest_point(p, a, b, c).0))
    }

    /// The rebuild's candidate pairs (particle, `tool`, triangle) of this tool, in no particular order:
    /// every active particle p and triangle t with distance(x_p, t) < r_p + skin. The particles in the
    /// grid cells of the tool's box grown by r_max + skin are taken one by one (in parallel), each
    /// through the triangle BVH in the reference pose, then by the exact distance test.
    pub(crate) fn candidates(
        &self,
        tool: u32,
        grid: &Grid,
        (pos, rad, act): (&[V3], &[f64], &[bool]),
        r_max: f64,
        skin: f64,
        (domain_lo, domain_hi): (V3, V3),
    ) -> Vec<(u32, u32, u32)> {
        let reach = r_max + skin;
        let lo = [0, 1, 2].map(|k| {
            self.vertices
                .iter()
                .map(|v| v[k])
                .fold(f64::INFINITY, f64::min)
                - reach
        });
        let hi = [0, 1, 2].map(|k| {
            self.vertices
                .iter()
                .map(|v| v[k])
                .fold(f64::NEG_INFINITY, f64::max)
                + reach
        });
        if (0..3).any(|k| hi[k] < domain_lo[k] || lo[k] > domain_hi[k]) {
            return Vec::new();
        }
        let mut near = Vec::new();
        grid.for_each_in_box(lo, hi, |p| {
            if act[p] {
                near.push(p as u32);
            }
        });
        let (rot, p0, pc) = (&self.rot, self.motion.pivot, self.pivot_now);
        near.par_chunks(64)
            .flat_map_iter(|ps| {
                let mut out = Vec::new();
                for &p in ps {
                    let x = pos[p as usize];
                    let m = rad[p as usize] + skin;
                    // Into the reference pose: p0 + Rᵀ (x − pivot).
                    let d = sub(x, pc);
                    let xr = [0, 1, 2]
                        .map(|k| p0[k] + rot[0][k] * d[0] + rot[1][k] * d[1] + rot[2][k] * d[2]);
                    let g = m + BROAD_MARGIN_M;
                    let bx = Aabb::new(
                        Vector::new(xr[0] - g, xr[1] - g, xr[2] - g),
                        Vector::new(xr[0] + g, xr[1] + g, xr[2] + g),
                    );
                    for t in self.bvh.intersect_aabb(&bx) {
                        if self.distance(x, t) < m {
                            out.push((p, tool, t));
                        }
                    }
                }
                out
            })
            .collect()
    }

    /// Contacts of the sphere (c, r) with this tool's candidate triangles `tris` (ascending),
    /// deduplicated by feature; appended to `out`.
    pub(crate) fn detect(
        &self,
        c: V3,
        r: f64,
        tris: &[u32],
        raw: &mut Vec<MeshHit>,
        out: &mut Vec<MeshHit>,
    ) {
        raw.clear();
        for &t in tris {
            let [a, b, cc] = self.corners(t);
            let (q, region) = closest_point(c, a, b, cc);
            let d2 = norm2(sub(c, q));
            if d2 >= r * r {
                continue;
            }
            let tri = self.mesh.triangles[t as usize];
            let key = match region {
                Region::Face => (KIND_FACE << 32) | t as u64,
                Region::Edge(k) => {
                    (KIND_EDGE << 32) | self.topo.tri_edges[t as usize][k as usize] as u64
                }
                Region::Vertex(k) => (KIND_VERTEX << 32) | tri[k as usize] as u64,
            };
            raw.push(MeshHit {
                tri: t,
                key,
                q,
                dist: d2.sqrt(),
            });
        }
        let start = out.len();
        let has_face =
            |t: u32, raw: &[MeshHit]| raw.iter().any(|h| h.key == (KIND_FACE << 32) | t as u64);
        // Faces, then edges, then vertices, each in candidate order.
        for kind in [KIND_FACE, KIND_EDGE, KIND_VERTEX] {
            for h in raw.iter() {
                if h.key >> 32 != kind {
                    continue;
                }
                if out[start..].iter().any(|o| o.key == h.key) {
                    continue;
                }
                let id = (h.key & 0xffff_ffff) as u32;
                let keep = match kind {
                    KIND_FACE => true,
                    KIND_EDGE => {
                        let [va, vb] = self.topo.edge_verts[id as usize];
                        let (a, b) = (self.vertices[va as usize], self.vertices[vb as usize]);
                        let e = sub(b, a);
                        let w = sub(c, h.q);
                        self.topo.edge_tris(id).iter().all(|&t| {
                            if has_face(t, raw) {
                                return false;
                            }
                            let tri = self.mesh.triangles[t as usize];
                            let o = tri
                                .iter()
                                .copied()
                                .find(|&v| v != va && v != vb)
                                .unwrap_or(va);
                            let ao = sub(self.vertices[o as usize], a);
                            let u = sub(ao, scale(e, dot(ao, e) / norm2(e)));
                            dot(w, u) <= 1e-9 * norm(w) * norm(u)
                        })
                    }
                    _ => {
                        let v = self.vertices[id as usize];
                        let w = sub(c, v);
                        self.topo.vert_tris(id).iter().all(|&t| !has_face(t, raw))
                            && self.topo.vert_edges(id).iter().all(|&e| {
                                let ek = (KIND_EDGE << 32) | e as u64;
                                if out[start..].iter().any(|o| o.key == ek) {
                                    return false;
                                }
                                let [va, vb] = self.topo.edge_verts[e as usize];
                                let other = if va == id { vb } else { va };
                                let s = sub(self.vertices[other as usize], v);
                                dot(w, s) <= 1e-9 * norm(w) * norm(s)
                            })
                    }
                };
                if keep {
                    out.push(*h);
                }
            }
        }
    }

    /// Bytes held (capacity) by the per-triangle arrays, the current pose and the triangle BVH.
    pub fn memory_bytes(&self) -> usize {
        let nt = self.mesh.triangles.len();
        nt * (24 * 2 + 8 + 4 + 8)
            + self.vertices.len() * 24 * 2
            + nt * 12
            + self.bvh.heap_memory_size()
    }
}

/// The contact history of one particle with one tool feature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeshContact {
    pub tool: u32,
    pub key: u64,
    pub hist: ContactHistory,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hits(tool: &Tool, c: V3, r: f64) -> Vec<MeshHit> {
        let tris: Vec<u32> = (0..tool.mesh.triangles.len() as u32).collect();
        let mut raw = Vec::new();
        let mut out = Vec::new();
        tool.detect(c, r, &tris, &mut raw, &mut out);
        out
    }

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        // Points to 1e-15 (a few ulps of the unit triangle), regions exactly.
        let check = |p: V3, q: V3, reg: Region| {
            let (got, r) = closest_point(p, a, b, c);
            assert_eq!(r, reg, "{p:?}");
            assert!(norm(sub(got, q)) < 1e-15, "{p:?}: {got:?} vs {q:?}");
        };
        check([0.2, 0.2, 1.0], [0.2, 0.2, 0.0], Region::Face);
        check([-1.0, -1.0, 0.3], a, Region::Vertex(0));
        check([2.0, -0.5, 0.3], b, Region::Vertex(1));
        check([-0.5, 2.0, 0.3], c, Region::Vertex(2));
        check([0.5, -1.0, 0.3], [0.5, 0.0, 0.0], Region::Edge(0));
        check([1.0, 1.0, 0.0], [0.5, 0.5, 0.0], Region::Edge(1));
        check([-0.5, 0.5, 0.0], [0.0, 0.5, 0.0], Region::Edge(2));
    }

    #[test]
    fn flat_mesh_gives_one_contact_everywhere() {
        // A 4×4 rectangle (32 triangles, interior vertices shared by 6 or 8 triangles... here 6):
        // spheres over faces, interior edges and interior vertices must see exactly one contact, at the
        // foot of the perpendicular, with distance = height.
        let tool = Tool::new(
            TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 4, 4),
            0,
            RigidMotion::default(),
            0.0,
        )
        .unwrap();
        let r = 0.1;
        for &(x, y) in &[
            (0.3, 0.1),
            (0.25, 0.1),
            (0.25, 0.25),
            (0.5, 0.5),
            (0.26, 0.249),
            (0.125, 0.125),
        ] {
            let h = hits(&tool, [x, y, 0.05], r);
            assert_eq!(h.len(), 1, "at ({x},{y}): {h:?}");
            assert!((h[0].dist - 0.05).abs() < 1e-12);
            assert!((h[0].q[0] - x).abs() < 1e-12 && (h[0].q[1] - y).abs() < 1e-12);
        }
        // Beyond the free boundary: edge and corner contacts, one each.
        let h = hits(&tool, [1.05, 0.4, 0.0], r);
        assert_eq!(h.len(), 1);
        assert_eq!(h[0].key >> 32, KIND_EDGE);
        let h = hits(&tool, [1.03, 1.03, 0.0], r);
        assert_eq!(h.len(), 1);
        assert_eq!(h[0].key >> 32, KIND_VERTEX);
    }

    #[test]
    fn concave_crease_gives_two_contacts_convex_ridge_one() {
        // Two unit squares folded 90° along x = 0 (floor z=0 for x>0 and a wall x=0 for z>0): a sphere in the
        // corner touches both faces; the same fold seen from outside is a convex ridge: one edge contact.
        let mesh = TriMesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [0.0, 1.0, 1.0],
            ],
            triangles: vec![[0, 2, 3], [0, 3, 1], [0, 1, 5], [0, 5, 4]],
        };
        let tool = Tool::new(mesh, 0, RigidMotion::default(), 0.0).unwrap();
        let h = hits(&tool, [0.05, 0.5, 0.05], 0.08);
        assert_eq!(h.len(), 2, "{h:?}");
        let h = hits(&tool, [-0.04, 0.5, -0.04], 0.08);
        assert_eq!(h.len(), 1, "{h:?}");
        assert_eq!(h[0].key >> 32, KIND_EDGE);
    }

    #[test]
    fn bvh_candidates_of_a_moved_tool_are_the_brute_force_ones() {
        // A plate translated and turned 1 rad about a tilted axis: the reference-pose BVH must find
        // exactly the triangles within r + skin of each particle in the current pose.
        let mut tool = Tool::new(
            TriMesh::rectangle(0.0, 0.2, 0.0, 0.1, 0.05, 10, 6),
            0,
            RigidMotion {
                velocity: [0.3, -0.1, 0.05],
                angular_velocity: [0.2, 0.6, 0.8],
                pivot: [0.1, 0.05, 0.0],
            },
            0.0,
        )
        .unwrap();
        tool.set_time(1.0);
        let (lo, hi) = ([-0.3, -0.3, -0.3], [0.6, 0.4, 0.4]);
        let (r_max, skin) = (0.006, 0.002);
        let mut seed = 7u64;
        let mut u = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let c = tool.pivot();
        let pos: Vec<V3> = (0..4000)
            .map(|_| [0, 1, 2].map(|k| c[k] + 0.3 * (u() - 0.5)))
            .collect();
        let rad: Vec<f64> = pos.iter().map(|_| r_max * (0.8 + 0.2 * u())).collect();
        let act: Vec<bool> = (0..pos.len()).map(|k| k % 7 != 0).collect();
        let mut grid = Grid::new(lo, hi, 2.0 * r_max + skin);
        let perm = grid.sort_order(&pos);
        let pos: Vec<V3> = perm.iter().map(|&k| pos[k as usize]).collect();
        let rad: Vec<f64> = perm.iter().map(|&k| rad[k as usize]).collect();
        let act: Vec<bool> = perm.iter().map(|&k| act[k as usize]).collect();
        let mut got = tool.candidates(3, &grid, (&pos, &rad, &act), r_max, skin, (lo, hi));
        got.sort_unstable();
        let mut want = Vec::new();
        for p in 0..pos.len() {
            for t in 0..tool.mesh.triangles.len() as u32 {
                if act[p] && tool.distance(pos[p], t) < rad[p] + skin {
                    want.push((p as u32, 3, t));
                }
            }
        }
        assert!(want.len() > 100, "{}", want.len());
        assert_eq!(got, want);
    }

    #[test]
    fn rigid_motion_pose() {
        let mut tool = Tool::new(
            TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 1, 1),
            0,
            RigidMotion {
                velocity: [1.0, 0.0, 0.0],
                angular_velocity: [0.0, 0.0, std::f64::consts::FRAC_PI_2],
                pivot: [0.0, 0.0, 0.0],
            },
            0.0,
        )
        .unwrap();
        tool.set_time(1.0);
        // After 1 s: pivot at (1,0,0), vertex (1,0,0) rotated 90° about z → (1,1,0).
        let v = tool.vertices[1];
        assert!(
            (v[0] - 1.0).abs() < 1e-12 && (v[1] - 1.0).abs() < 1e-12,
            "{v:?}"
        );
        let u = tool.point_velocity(v);
        assert!((u[0] - (1.0 - std::f64::consts::FRAC_PI_2)).abs() < 1e-12 && u[1].abs() < 1e-12);
    }
}
