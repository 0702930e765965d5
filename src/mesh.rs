//! Triangle meshes shared by the geometry generator, the DEM mesh tools and the shell FE model.
//!
//! Plain arrays (SI units, metres): the DEM builds its own topology and a parry3d-f64 BVH of the
//! triangles from them, the FE model assembles on the same vertex/triangle numbering so per-triangle
//! fields line up.

use serde::{Deserialize, Serialize};

/// An indexed triangle mesh. Triangles are counter-clockwise seen from the side their normal points to.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TriMesh {
    /// Vertex positions [m].
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// a − b.
#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a × b.
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl TriMesh {
    /// The three corner positions of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Area-weighted normal of triangle `t` (length = 2 × area).
    pub fn triangle_cross(&self, t: usize) -> [f64; 3] {
        let [a, b, c] = self.corners(t);
        cross(sub(b, a), sub(c, a))
    }

    /// Area of triangle `t` [m²].
    pub fn triangle_area(&self, t: usize) -> f64 {
        let n = self.triangle_cross(t);
        0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
    }

    /// Unit normal of triangle `t`.
    pub fn triangle_normal(&self, t: usize) -> [f64; 3] {
        let n = self.triangle_cross(t);
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        [n[0] / l, n[1] / l, n[2] / l]
    }

    /// Centroid of triangle `t` [m].
    pub fn triangle_centroid(&self, t: usize) -> [f64; 3] {
        let [a, b, c] = self.corners(t);
        [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ]
    }

    /// Total area [m²].
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| self.triangle_area(t))
            .sum()
    }

    /// Axis-aligned bounding box (min, max) [m]; `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices.first()?;
        let mut lo = first;
        let mut hi = first;
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        Some((lo, hi))
    }

    /// A copy translated by `d` [m].
    pub fn translated(&self, d: [f64; 3]) -> TriMesh {
        TriMesh {
            vertices: self
                .vertices
                .iter()
                .map(|v| [v[0] + d[0], v[1] + d[1], v[2] + d[2]])
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// A flat rectangle in the plane z = `z`, spanning [x0,x1]×[y0,y1], split into `nx`×`ny`×2 triangles
    /// with normals along +z. Used by tests (plates, walls).
    pub fn rectangle(x0: f64, x1: f64, y0: f64, y1: f64, z: f64, nx: usize, ny: usize) -> TriMesh {
        let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1));
        for j in 0..=ny {
            for i in 0..=nx {
                let x = x0 + (x1 - x0) * i as f64 / nx as f64;
                let y = y0 + (y1 - y0) * j as f64 / ny as f64;
                vertices.push([x, y, z]);
            }
        }
        let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
        let mut triangles = Vec::with_capacity(2 * nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh {
            vertices,
            triangles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_area_and_normals() {
        let m = TriMesh::rectangle(0.0, 2.0, 0.0, 3.0, 0.5, 4, 5);
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert_eq!(m.triangles.len(), 40);
        for t in 0..m.triangles.len() {
            let n = m.triangle_normal(t);
            assert!((n[2] - 1.0).abs() < 1e-12);
        }
        let (lo, hi) = m.bounding_box().unwrap();
        assert_eq!(lo, [0.0, 0.0, 0.5]);
        assert_eq!(hi, [2.0, 3.0, 0.5]);
    }
}
