//! Load transfer: per-triangle forces (the DEM's time-averaged contact load) to nodal forces and
//! moments that conserve the total force and the total moment about every point exactly.
//!
//! A force F applied at p on triangle t is split with the barycentric coordinates λᵢ of p′, the
//! projection of p onto the triangle's plane: fᵢ = λᵢ F (Σλᵢ = 1, Σλᵢxᵢ = p′, so Σfᵢ = F and
//! Σ xᵢ × fᵢ = p′ × F). The offset moment (p − p′) × F is shared equally as nodal moments, so
//! Σ (xᵢ − q) × fᵢ + Σ mᵢ = (p − q) × F for every q. For p at the centroid λᵢ = 1/3 (lumped load).

use serde::{Deserialize, Serialize};

use super::FeaError;
use crate::mesh::TriMesh;

/// Forces acting on each triangle of a mesh (same numbering as the mesh).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TriangleLoads {
    /// Force on each triangle [N] (normal + tangential part), in the global frame.
    pub force_n: Vec<[f64; 3]>,
    /// Point of application of each force [m]; `None`: the triangle centroids.
    pub point_m: Option<Vec<[f64; 3]>>,
}

impl TriangleLoads {
    /// Forces at the centroids.
    pub fn at_centroids(force_n: Vec<[f64; 3]>) -> TriangleLoads {
        TriangleLoads {
            force_n,
            point_m: None,
        }
    }

    /// Sum of a normal and a tangential part per triangle (as the DEM probes accumulate them).
    pub fn from_parts(
        normal_n: &[[f64; 3]],
        tangential_n: &[[f64; 3]],
    ) -> Result<TriangleLoads, FeaError> {
        if normal_n.len() != tangential_n.len() {
            return Err(FeaError::LoadCount {
                got: tangential_n.len(),
                expected: normal_n.len(),
            });
        }
        let f = normal_n
            .iter()
            .zip(tangential_n)
            .map(|(a, b)| [a[0] + b[0], a[1] + b[1], a[2] + b[2]])
            .collect();
        Ok(TriangleLoads::at_centroids(f))
    }

    /// A uniform pressure `p_pa` [Pa] acting against each triangle's normal (p > 0 pushes on the
    /// side the normal points to): F = −p A n.
    pub fn uniform_pressure(mesh: &TriMesh, p_pa: f64) -> TriangleLoads {
        let f = (0..mesh.triangles.len())
            .map(|t| {
                let c = mesh.triangle_cross(t); // 2 A n
                [-0.5 * p_pa * c[0], -0.5 * p_pa * c[1], -0.5 * p_pa * c[2]]
            })
            .collect();
        TriangleLoads::at_centroids(f)
    }

    /// Total force [N].
    pub fn total_force(&self) -> [f64; 3] {
        let mut s = [0.0; 3];
        for f in &self.force_n {
            for k in 0..3 {
                s[k] += f[k];
            }
        }
        s
    }

    /// Total moment about `q` [N·m].
    pub fn total_moment(&self, mesh: &TriMesh, q: [f64; 3]) -> [f64; 3] {
        let mut s = [0.0; 3];
        for (t, f) in self.force_n.iter().enumerate() {
            let p = self.point(mesh, t);
            let m = cross(sub(p, q), *f);
            for k in 0..3 {
                s[k] += m[k];
            }
        }
        s
    }

    fn point(&self, mesh: &TriMesh, t: usize) -> [f64; 3] {
        match &self.point_m {
            Some(p) => p[t],
            None => mesh.triangle_centroid(t),
        }
    }

    /// Checks the sizes and finiteness against `mesh`.
    pub fn validate(&self, mesh: &TriMesh) -> Result<(), FeaError> {
        let n = mesh.triangles.len();
        if self.force_n.len() != n {
            return Err(FeaError::LoadCount {
                got: self.force_n.len(),
                expected: n,
            });
        }
        if let Some(p) = &self.point_m {
            if p.len() != n {
                return Err(FeaError::LoadCount {
                    got: p.len(),
                    expected: n,
                });
            }
        }
        for t in 0..n {
            let p = self.point(mesh, t);
            if self.force_n[t]
                .iter()
                .chain(p.iter())
                .any(|v| !v.is_finite())
            {
                return Err(FeaError::NonFiniteLoad { triangle: t });
            }
        }
        Ok(())
    }
}

use crate::mesh::{cross, sub};

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Nodal loads (Fx, Fy, Fz [N], Mx, My, Mz [N·m]) per mesh vertex, global frame.
///
/// Triangles are visited in index order, so the sums are the same on any thread count.
pub fn nodal_loads(mesh: &TriMesh, loads: &TriangleLoads) -> Result<Vec<[f64; 6]>, FeaError> {
    loads.validate(mesh)?;
    let mut out = vec![[0.0; 6]; mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let f = loads.force_n[t];
        let [a, b, c] = mesh.corners(t);
        let n2 = cross(sub(b, a), sub(c, a)); // 2 A n
        let n2n = dot(n2, n2);
        if n2n.is_nan() || n2n <= 0.0 {
            return Err(FeaError::DegenerateTriangle {
                triangle: t,
                area_m2: 0.5 * n2n.sqrt(),
            });
        }
        let (lam, m_off) = match &loads.point_m {
            None => ([1.0 / 3.0; 3], [0.0; 3]),
            Some(pts) => {
                let p = pts[t];
                // projection onto the plane and barycentric coordinates by signed sub-areas
                let h = dot(sub(p, a), n2) / n2n;
                let pp = [p[0] - h * n2[0], p[1] - h * n2[1], p[2] - h * n2[2]];
                let l1 = dot(cross(sub(b, pp), sub(c, pp)), n2) / n2n;
                let l2 = dot(cross(sub(c, pp), sub(a, pp)), n2) / n2n;
                let l3 = 1.0 - l1 - l2;
                ([l1, l2, l3], cross(sub(p, pp), f))
            }
        };
        for (i, &v) in tri.iter().enumerate() {
            let o = &mut out[v as usize];
            for k in 0..3 {
                o[k] += lam[i] * f[k];
                o[3 + k] += m_off[k] / 3.0;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A curved, irregular mesh: a rectangle mapped onto a cylinder patch with jittered vertices.
    fn curved_mesh(rng: &mut ChaCha8Rng) -> TriMesh {
        let mut m = TriMesh::rectangle(0.0, 1.2, 0.0, 0.8, 0.0, 7, 5);
        for v in &mut m.vertices {
            let th = v[0] + rng.random_range(-0.03..0.03);
            let y = v[1] + rng.random_range(-0.03..0.03);
            *v = [0.5 * th.sin(), y, 0.5 * (1.0 - th.cos())];
        }
        m
    }

    /// Total force and total moment about a random point are conserved for random forces with
    /// random (off-plane, some outside the triangle) application points and for centroid loads.
    /// Tolerance: the transfer is exact algebra; 1e-12 of the load scale covers rounding in ~100 sums.
    #[test]
    fn force_and_moment_are_conserved() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mesh = curved_mesh(&mut rng);
        let n = mesh.triangles.len();
        let forces: Vec<[f64; 3]> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.random_range(-10.0..10.0)))
            .collect();
        let points: Vec<[f64; 3]> = (0..n)
            .map(|t| {
                let c = mesh.triangle_centroid(t);
                std::array::from_fn(|k| c[k] + rng.random_range(-0.2..0.2))
            })
            .collect();
        for loads in [
            TriangleLoads {
                force_n: forces.clone(),
                point_m: Some(points),
            },
            TriangleLoads::at_centroids(forces.clone()),
        ] {
            let nodal = nodal_loads(&mesh, &loads).unwrap();
            let q = [0.3, -1.1, 0.7];
            let mut f = [0.0; 3];
            let mut m = [0.0; 3];
            for (i, l) in nodal.iter().enumerate() {
                let r = cross(sub(mesh.vertices[i], q), [l[0], l[1], l[2]]);
                for k in 0..3 {
                    f[k] += l[k];
                    m[k] += r[k] + l[3 + k];
                }
            }
            let f0 = loads.total_force();
            let m0 = loads.total_moment(&mesh, q);
            for k in 0..3 {
                assert!(
                    (f[k] - f0[k]).abs() < 1e-12 * 10.0 * n as f64,
                    "{f:?} {f0:?}"
                );
                assert!(
                    (m[k] - m0[k]).abs() < 1e-12 * 10.0 * n as f64,
                    "{m:?} {m0:?}"
                );
            }
            assert!(
                m0.iter().any(|v| v.abs() > 1.0),
                "a non-trivial moment was tested"
            );
        }
    }

    #[test]
    fn bad_loads_are_rejected() {
        let mesh = TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 1, 1);
        let short = TriangleLoads::at_centroids(vec![[0.0; 3]]);
        assert!(matches!(
            nodal_loads(&mesh, &short),
            Err(FeaError::LoadCount {
                got: 1,
                expected: 2
            })
        ));
        let nan = TriangleLoads::at_centroids(vec![[0.0; 3], [f64::NAN, 0.0, 0.0]]);
        assert!(matches!(
            nodal_loads(&mesh, &nan),
            Err(FeaError::NonFiniteLoad { triangle: 1 })
        ));
    }

    #[test]
    fn pressure_resultant_is_p_times_area() {
        // Flat unit square, normal +z: the resultant of p = 1 kPa is −1 kN along z (exact).
        let mesh = TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 3, 3);
        let f = TriangleLoads::uniform_pressure(&mesh, 1e3).total_force();
        assert!((f[2] + 1e3).abs() < 1e-9 && f[0].abs() < 1e-12);
    }
}
