//! Supports (essential boundary conditions): which nodal DOFs are held at zero.
//!
//! A support rule ([`SupportSpec`]) selects mesh vertices generically (explicit list, distance to a
//! plane, distance to a polyline) or by the default frog mount, and fixes the DOFs of a [`Fixity`].
//! Rules resolve to a per-node mask ([`Supports`]) in the mesh's own vertex numbering.

use serde::{Deserialize, Serialize};

use super::FeaError;
use crate::mesh::TriMesh;

/// Which DOFs of a selected node are fixed.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Fixity {
    /// All six DOFs (bolted, welded).
    #[default]
    Clamped,
    /// Translations only (a pin or a ball joint).
    Pinned,
    /// An explicit mask over (u, v, w, θx, θy, θz) in the global frame.
    Mask([bool; 6]),
}

impl Fixity {
    /// The DOF mask (u, v, w, θx, θy, θz).
    pub fn mask(self) -> [bool; 6] {
        match self {
            Fixity::Clamped => [true; 6],
            Fixity::Pinned => [true, true, true, false, false, false],
            Fixity::Mask(m) => m,
        }
    }
}

/// Default landside fraction of the frog mount (see [`FrogMount`]).
pub const DEFAULT_FROG_LANDSIDE_FRACTION: f64 = 0.3;
/// Default height fraction of the frog mount (see [`FrogMount`]).
pub const DEFAULT_FROG_HEIGHT_FRACTION: f64 = 0.5;

/// The default mount: where a real bottom bolts to its frog.
///
/// The frog is the cast or welded body behind the share and the lower landside part of the
/// mouldboard; the share and the mouldboard are bolted to it through countersunk bolts in that
/// region, while the wing and the upper part overhang it freely. In mouldboard coordinates (X
/// lateral toward the wing, Y travel, Z up, z = 0 the cutting edge, landside edge at the smallest x)
/// the clamped region is the nodes with x − x_min ≤ `landside_fraction`·(x_max − x_min) and
/// z − z_min ≤ `height_fraction`·(z_max − z_min), all six DOFs fixed. Defaults 0.3 and 0.5: a
/// frog spans about the landside third of the cut width and half the working depth (our choice;
/// the paper does not state its mounting).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrogMount {
    /// Clamped width from the landside edge, as a fraction of the mesh width in x, in (0, 1].
    pub landside_fraction: f64,
    /// Clamped height from the lowest point, as a fraction of the mesh height in z, in (0, 1].
    pub height_fraction: f64,
}

impl Default for FrogMount {
    fn default() -> Self {
        FrogMount {
            landside_fraction: DEFAULT_FROG_LANDSIDE_FRACTION,
            height_fraction: DEFAULT_FROG_HEIGHT_FRACTION,
        }
    }
}

/// A rule that selects support nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SupportSpec {
    /// The default frog mount, clamped.
    Frog(FrogMount),
    /// Explicit vertex indices.
    Nodes {
        /// Vertex indices into the mesh.
        nodes: Vec<usize>,
        /// DOFs to fix.
        #[serde(default)]
        fixity: Fixity,
    },
    /// Vertices within `distance_m` of the plane through `point_m` with normal `normal`.
    NearPlane {
        /// A point of the plane [m].
        point_m: [f64; 3],
        /// Plane normal (any length > 0).
        normal: [f64; 3],
        /// Selection distance [m], ≥ 0.
        distance_m: f64,
        /// DOFs to fix.
        #[serde(default)]
        fixity: Fixity,
    },
    /// Vertices within `distance_m` of the polyline through `points_m`.
    NearPolyline {
        /// Polyline vertices [m] (≥ 1 point).
        points_m: Vec<[f64; 3]>,
        /// Selection distance [m], ≥ 0.
        distance_m: f64,
        /// DOFs to fix.
        #[serde(default)]
        fixity: Fixity,
    },
}

impl Default for SupportSpec {
    fn default() -> Self {
        SupportSpec::Frog(FrogMount::default())
    }
}

/// Resolved supports: a fixed-DOF mask per mesh vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct Supports {
    /// `fixed[node][dof]`, DOF order (u, v, w, θx, θy, θz).
    pub fixed: Vec<[bool; 6]>,
}

impl Supports {
    /// No support on any of `n_nodes` vertices.
    pub fn free(n_nodes: usize) -> Supports {
        Supports {
            fixed: vec![[false; 6]; n_nodes],
        }
    }

    /// Adds `fixity` at each node in `nodes` (validated against the mesh size).
    pub fn fix_nodes(&mut self, nodes: &[usize], fixity: Fixity) -> Result<(), FeaError> {
        let n = self.fixed.len();
        let m = fixity.mask();
        for &node in nodes {
            let f = self.fixed.get_mut(node).ok_or(FeaError::SupportNode {
                node,
                n_vertices: n,
            })?;
            for k in 0..6 {
                f[k] |= m[k];
            }
        }
        Ok(())
    }

    /// Adds `fixity` at every vertex whose position satisfies `pred`; returns how many matched.
    pub fn fix_where(
        &mut self,
        mesh: &TriMesh,
        fixity: Fixity,
        pred: impl Fn([f64; 3]) -> bool,
    ) -> usize {
        let nodes = nodes_where(mesh, pred);
        // indices come from the mesh itself, so they are in range
        let _ = self.fix_nodes(&nodes, fixity);
        nodes.len()
    }

    /// Number of nodes with at least one fixed DOF.
    pub fn n_supported(&self) -> usize {
        self.fixed.iter().filter(|f| f.iter().any(|&b| b)).count()
    }
}

/// Indices of the vertices whose position satisfies `pred`.
pub fn nodes_where(mesh: &TriMesh, pred: impl Fn([f64; 3]) -> bool) -> Vec<usize> {
    (0..mesh.vertices.len())
        .filter(|&i| pred(mesh.vertices[i]))
        .collect()
}

/// Distance from `p` to the segment a–b.
fn segment_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let s = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - s * ab[0], ap[1] - s * ab[1], ap[2] - s * ab[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

fn check_finite_nonneg(name: &'static str, v: f64) -> Result<(), FeaError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(FeaError::OutOfRange {
            name,
            value: v,
            allowed: ">= 0 and finite",
        })
    }
}

impl SupportSpec {
    /// Resolves the rule on `mesh` into a per-node mask; an empty selection is an error.
    pub fn resolve(&self, mesh: &TriMesh) -> Result<Supports, FeaError> {
        let mut s = Supports::free(mesh.vertices.len());
        let (rule, count) = match self {
            SupportSpec::Frog(f) => {
                for (name, v) in [
                    ("frog.landside_fraction", f.landside_fraction),
                    ("frog.height_fraction", f.height_fraction),
                ] {
                    if !(v > 0.0 && v <= 1.0) {
                        return Err(FeaError::OutOfRange {
                            name,
                            value: v,
                            allowed: "(0, 1]",
                        });
                    }
                }
                let (lo, hi) = mesh.bounding_box().ok_or(FeaError::EmptyMesh)?;
                let xmax = lo[0] + f.landside_fraction * (hi[0] - lo[0]);
                let zmax = lo[2] + f.height_fraction * (hi[2] - lo[2]);
                let n = s.fix_where(mesh, Fixity::Clamped, |p| p[0] <= xmax && p[2] <= zmax);
                ("frog mount", n)
            }
            SupportSpec::Nodes { nodes, fixity } => {
                s.fix_nodes(nodes, *fixity)?;
                ("node list", nodes.len())
            }
            SupportSpec::NearPlane {
                point_m,
                normal,
                distance_m,
                fixity,
            } => {
                check_finite_nonneg("near_plane.distance_m", *distance_m)?;
                let l =
                    (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
                if !(l > 0.0 && l.is_finite()) {
                    return Err(FeaError::OutOfRange {
                        name: "near_plane.normal (length)",
                        value: l,
                        allowed: "> 0 and finite",
                    });
                }
                let n = s.fix_where(mesh, *fixity, |p| {
                    let d = (0..3).map(|k| (p[k] - point_m[k]) * normal[k]).sum::<f64>() / l;
                    d.abs() <= *distance_m
                });
                ("near plane", n)
            }
            SupportSpec::NearPolyline {
                points_m,
                distance_m,
                fixity,
            } => {
                check_finite_nonneg("near_polyline.distance_m", *distance_m)?;
                if points_m.is_empty() {
                    return Err(FeaError::OutOfRange {
                        name: "near_polyline.points_m (count)",
                        value: 0.0,
                        allowed: ">= 1 point",
                    });
                }
                let n = s.fix_where(mesh, *fixity, |p| {
                    let d = if points_m.len() == 1 {
                        segment_distance(p, points_m[0], points_m[0])
                    } else {
                        points_m
                            .windows(2)
                            .map(|w| segment_distance(p, w[0], w[1]))
                            .fold(f64::INFINITY, f64::min)
                    };
                    d <= *distance_m
                });
                ("near polyline", n)
            }
        };
        if count == 0 {
            return Err(FeaError::EmptySupport { rule });
        }
        Ok(s)
    }
}

/// Checks that the supports stop every rigid-body motion of every connected part of the mesh.
///
/// For each connected component (triangles sharing vertices) the six rigid modes
/// u = c + ω × (x − x̄), θ = ω, restricted to the fixed DOFs, must have full rank 6: the Gram
/// matrix G = Σ rᵢ rᵢᵀ over the fixed DOFs (lengths scaled by the component size) is positive
/// definite, smallest/largest eigenvalue > 1e-10. Catches e.g. a single pinned node, or nodes
/// pinned on one straight line (rotation about it free), before the factorisation.
pub fn check_rigid_modes(mesh: &TriMesh, supports: &Supports) -> Result<(), FeaError> {
    let nv = mesh.vertices.len();
    // union-find over vertices joined by triangles
    let mut parent: Vec<usize> = (0..nv).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut used = vec![false; nv];
    for tri in &mesh.triangles {
        let a = find(&mut parent, tri[0] as usize);
        for &v in &tri[1..] {
            let b = find(&mut parent, v as usize);
            parent[b] = a;
        }
        for &v in tri {
            used[v as usize] = true;
        }
    }
    let mut roots: Vec<usize> = Vec::new();
    let mut comp = vec![usize::MAX; nv];
    for v in 0..nv {
        if used[v] {
            let r = find(&mut parent, v);
            let k = match roots.iter().position(|&x| x == r) {
                Some(k) => k,
                None => {
                    roots.push(r);
                    roots.len() - 1
                }
            };
            comp[v] = k;
        }
    }
    for k in 0..roots.len() {
        let nodes: Vec<usize> = (0..nv).filter(|&v| comp[v] == k).collect();
        let n = nodes.len() as f64;
        let mut c = [0.0; 3];
        for &v in &nodes {
            for (ca, xa) in c.iter_mut().zip(mesh.vertices[v]) {
                *ca += xa / n;
            }
        }
        let scale = nodes
            .iter()
            .map(|&v| {
                (0..3)
                    .map(|a| (mesh.vertices[v][a] - c[a]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut g = nalgebra::Matrix6::<f64>::zeros();
        for &v in &nodes {
            let x: [f64; 3] = std::array::from_fn(|a| (mesh.vertices[v][a] - c[a]) / scale);
            // rows: DOF (u, v, w, θx, θy, θz); columns: modes (cx, cy, cz, ωx, ωy, ωz)
            let mut r = nalgebra::Matrix6::<f64>::zeros();
            for a in 0..3 {
                r[(a, a)] = 1.0;
                r[(3 + a, 3 + a)] = 1.0;
            }
            // ω × x: (ωy z − ωz y, ωz x − ωx z, ωx y − ωy x)
            r[(0, 4)] = x[2];
            r[(0, 5)] = -x[1];
            r[(1, 5)] = x[0];
            r[(1, 3)] = -x[2];
            r[(2, 3)] = x[1];
            r[(2, 4)] = -x[0];
            for d in 0..6 {
                if supports.fixed[v][d] {
                    let row = r.row(d).transpose();
                    g += row * row.transpose();
                }
            }
        }
        let eig = g.symmetric_eigen().eigenvalues;
        let max = eig.max();
        let free = eig
            .iter()
            .filter(|&&e| e.is_nan() || e <= 1e-10 * max)
            .count();
        if free > 0 {
            return Err(FeaError::Unsupported {
                vertex: nodes[0],
                free_modes: if max > 0.0 { free } else { 6 },
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frog_mount_selects_lower_landside_corner() {
        // 7 × 7 cells on [0, 0.1] × [0, 0.05] in x–y, then mapped to an x–z wall (y = 0); the
        // cut lines x = 0.03, z = 0.025 fall between node columns/rows (no rounding ambiguity).
        let mut m = TriMesh::rectangle(0.0, 0.1, 0.0, 0.05, 0.0, 7, 7);
        for v in &mut m.vertices {
            *v = [v[0], 0.0, v[1]];
        }
        let s = SupportSpec::default().resolve(&m).unwrap();
        // x ≤ 0.03 (columns 0, 1, 2 of pitch 1/70) and z ≤ 0.025 (rows 0–3 of pitch 0.05/7)
        assert_eq!(s.n_supported(), 3 * 4);
        for (i, f) in s.fixed.iter().enumerate() {
            let p = m.vertices[i];
            assert_eq!(f[0], p[0] < 0.03 && p[2] < 0.025);
        }
    }

    #[test]
    fn generic_rules_and_errors() {
        let m = TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 4, 4);
        let plane = SupportSpec::NearPlane {
            point_m: [0.0, 0.0, 0.0],
            normal: [2.0, 0.0, 0.0],
            distance_m: 1e-9,
            fixity: Fixity::Pinned,
        };
        let s = plane.resolve(&m).unwrap();
        assert_eq!(s.n_supported(), 5);
        assert_eq!(s.fixed[0], [true, true, true, false, false, false]);
        let line = SupportSpec::NearPolyline {
            points_m: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
            distance_m: 0.01,
            fixity: Fixity::Clamped,
        };
        assert_eq!(line.resolve(&m).unwrap().n_supported(), 9);
        let bad = SupportSpec::Nodes {
            nodes: vec![3, 99],
            fixity: Fixity::Clamped,
        };
        assert!(matches!(
            bad.resolve(&m),
            Err(FeaError::SupportNode { node: 99, .. })
        ));
        let far = SupportSpec::NearPlane {
            point_m: [5.0, 0.0, 0.0],
            normal: [1.0, 0.0, 0.0],
            distance_m: 0.1,
            fixity: Fixity::Clamped,
        };
        assert!(far
            .resolve(&m)
            .unwrap_err()
            .to_string()
            .contains("near plane"));
    }

    #[test]
    fn rigid_mode_check_finds_free_motions() {
        let m = TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 4, 4);
        let mut s = Supports::free(m.vertices.len());
        s.fix_nodes(&[0], Fixity::Pinned).unwrap();
        // one pinned node: the three rotations about it are free
        assert_eq!(
            check_rigid_modes(&m, &s),
            Err(FeaError::Unsupported {
                vertex: 0,
                free_modes: 3
            })
        );
        // pinned along the line y = 0: the rotation about that line is still free
        s.fix_where(&m, Fixity::Pinned, |p| p[1] == 0.0);
        assert!(matches!(
            check_rigid_modes(&m, &s),
            Err(FeaError::Unsupported { free_modes: 1, .. })
        ));
        // a single clamped node is enough for a rigid body
        let mut s = Supports::free(m.vertices.len());
        s.fix_nodes(&[7], Fixity::Clamped).unwrap();
        assert_eq!(check_rigid_modes(&m, &s), Ok(()));
        // two disconnected plates, only one supported
        let mut two = m.clone();
        let off = two.vertices.len() as u32;
        let b = m.translated([3.0, 0.0, 0.0]);
        two.vertices.extend(b.vertices);
        two.triangles.extend(
            b.triangles
                .iter()
                .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
        );
        let mut s = Supports::free(two.vertices.len());
        s.fix_nodes(&[7], Fixity::Clamped).unwrap();
        assert!(matches!(
            check_rigid_modes(&two, &s),
            Err(FeaError::Unsupported { free_modes: 6, .. })
        ));
    }

    #[test]
    fn spec_round_trips_through_json() {
        let spec = SupportSpec::default();
        let j = serde_json::to_string(&spec).unwrap();
        assert_eq!(serde_json::from_str::<SupportSpec>(&j).unwrap(), spec);
    }
}
