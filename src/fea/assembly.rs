//! Global stiffness assembly: element matrices of [`super::shell`] summed into a sparse symmetric
//! matrix over the free DOFs (supported DOFs eliminated, K_ff u_f = f_f).

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

use super::boundary::Supports;
use super::material::{ShellMaterial, ShellSection};
use super::shell::{global_stiffness, LocalFrame, Mat18};
use super::FeaError;
use crate::mesh::TriMesh;

/// Marker for an eliminated (supported or unused) DOF in [`DofMap::index`].
pub const FIXED: usize = usize::MAX;

/// Numbering of the free DOFs: global DOF 6·node + k → free index, or [`FIXED`].
#[derive(Clone, Debug)]
pub struct DofMap {
    /// Free index of each global DOF.
    pub index: Vec<usize>,
    /// Number of free DOFs.
    pub n_free: usize,
}

impl DofMap {
    /// Free DOFs are those neither supported nor on a vertex that no triangle uses (such a vertex
    /// has no stiffness; its displacement is reported as zero).
    pub fn new(mesh: &TriMesh, supports: &Supports) -> DofMap {
        let mut used = vec![false; mesh.vertices.len()];
        for tri in &mesh.triangles {
            for &v in tri {
                used[v as usize] = true;
            }
        }
        let mut index = vec![FIXED; 6 * mesh.vertices.len()];
        let mut n_free = 0;
        for (node, fixed) in supports.fixed.iter().enumerate() {
            for k in 0..6 {
                if used[node] && !fixed[k] {
                    index[6 * node + k] = n_free;
                    n_free += 1;
                }
            }
        }
        DofMap { index, n_free }
    }

    /// Free indices of the 18 DOFs of triangle `tri`.
    pub fn element(&self, tri: &[u32; 3]) -> [usize; 18] {
        std::array::from_fn(|a| self.index[6 * tri[a / 6] as usize + a % 6])
    }
}

/// Checks the mesh and builds the local frame of every triangle.
pub fn element_frames(mesh: &TriMesh) -> Result<Vec<LocalFrame>, FeaError> {
    if mesh.triangles.is_empty() {
        return Err(FeaError::EmptyMesh);
    }
    let nv = mesh.vertices.len();
    for (i, v) in mesh.vertices.iter().enumerate() {
        if v.iter().any(|c| !c.is_finite()) {
            return Err(FeaError::NonFiniteVertex { vertex: i });
        }
    }
    mesh.triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= nv) {
                return Err(FeaError::BadIndex {
                    triangle: t,
                    vertex: v as usize,
                    n_vertices: nv,
                });
            }
            LocalFrame::new(&mesh.corners(t)).ok_or(FeaError::DegenerateTriangle {
                triangle: t,
                area_m2: mesh.triangle_area(t),
            })
        })
        .collect()
}

/// Element stiffness matrices (global frame), computed in parallel; order = triangle order.
pub fn element_stiffnesses(
    frames: &[LocalFrame],
    mat: &ShellMaterial,
    sec: &ShellSection,
) -> Vec<Mat18> {
    frames
        .par_iter()
        .map(|f| global_stiffness(f, mat, sec))
        .collect()
}

/// Lower triangle of K_ff as a compressed sparse column matrix.
///
/// The pattern comes from the node adjacency (nodes sharing a triangle, 6 × 6 blocks); free DOFs
/// are numbered node-major, so the rows of each column are sorted by construction. Element
/// matrices are added in triangle order, so the values are bit-identical on any thread count.
pub fn assemble(
    mesh: &TriMesh,
    dofs: &DofMap,
    elements: &[Mat18],
) -> Result<SparseColMat<usize, f64>, FeaError> {
    let nv = mesh.vertices.len();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for tri in &mesh.triangles {
        for &a in tri {
            adj[a as usize].extend_from_slice(tri);
        }
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    let mut col_ptr = Vec::with_capacity(dofs.n_free + 1);
    col_ptr.push(0usize);
    let mut row_idx = Vec::new();
    for (node, nbs) in adj.iter().enumerate() {
        for k in 0..6 {
            let c = dofs.index[6 * node + k];
            if c == FIXED {
                continue;
            }
            for &nb in nbs {
                for kk in 0..6 {
                    let r = dofs.index[6 * nb as usize + kk];
                    if r != FIXED && r >= c {
                        row_idx.push(r);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
    }
    if col_ptr.len() != dofs.n_free + 1 {
        return Err(FeaError::Factorisation(format!(
            "DOF numbering is not node-major ({} columns for {} free DOFs)",
            col_ptr.len() - 1,
            dofs.n_free
        )));
    }
    let mut val = vec![0.0; row_idx.len()];
    for (tri, ke) in mesh.triangles.iter().zip(elements) {
        let idx = dofs.element(tri);
        for b in 0..18 {
            let c = idx[b];
            if c == FIXED {
                continue;
            }
            let (lo, hi) = (col_ptr[c], col_ptr[c + 1]);
            let rows = &row_idx[lo..hi];
            for a in 0..18 {
                let r = idx[a];
                if r != FIXED && r >= c {
                    if let Ok(p) = rows.binary_search(&r) {
                        val[lo + p] += ke[(a, b)];
                    }
                }
            }
        }
    }
    let symbolic =
        SymbolicSparseColMat::new_checked(dofs.n_free, dofs.n_free, col_ptr, None, row_idx);
    Ok(SparseColMat::new(symbolic, val))
}

/// y = K x for the symmetric matrix stored as its lower triangle.
pub fn symmetric_matvec(k: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    let cp = k.col_ptr();
    let ri = k.row_idx();
    let v = k.val();
    for c in 0..k.ncols() {
        for p in cp[c]..cp[c + 1] {
            let r = ri[p];
            y[r] += v[p] * x[c];
            if r != c {
                y[c] += v[p] * x[r];
            }
        }
    }
    y
}
