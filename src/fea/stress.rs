//! Stress recovery: per-triangle fibre stresses, von Mises, the peak and the safety factor.
//!
//! Each triangle reports the stress at its centroid (ξ = η = ⅓), where the DKT moments (linear in the
//! element) and the membrane stress (constant for CST, linear for the default Allman element) are most
//! accurate; "top" is the fibre at +t/2 along the triangle normal (the side the normal points to), "bottom"
//! at −t/2.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::material::{ShellMaterial, ShellSection};
use super::shell::{fibre_stresses, to_global_tensor, von_mises, LocalFrame, Vec18};
use crate::mesh::TriMesh;

/// Which surface of the plate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Fibre {
    /// +t/2 along the triangle normal.
    Top,
    /// −t/2 along the triangle normal.
    Bottom,
}

/// The largest von Mises stress of the model and where it is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PeakStress {
    /// von Mises stress [Pa].
    pub von_mises_pa: f64,
    /// Triangle index.
    pub triangle: usize,
    /// Evaluation point (the triangle centroid, mid-surface) [m].
    pub point_m: [f64; 3],
    /// Surface of the plate.
    pub fibre: Fibre,
}

/// Per-triangle stresses at the top and bottom fibres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FibreStressField {
    /// von Mises at the top fibre [Pa].
    pub von_mises_top_pa: Vec<f64>,
    /// von Mises at the bottom fibre [Pa].
    pub von_mises_bottom_pa: Vec<f64>,
    /// Global stress tensor at the top fibre, Voigt (xx, yy, zz, yz, xz, xy) [Pa].
    pub tensor_top_pa: Vec<[f64; 6]>,
    /// Global stress tensor at the bottom fibre, Voigt (xx, yy, zz, yz, xz, xy) [Pa].
    pub tensor_bottom_pa: Vec<[f64; 6]>,
}

/// Fibre stresses of every triangle from the nodal displacements (u, v, w, θx, θy, θz).
pub fn stress_field(
    mesh: &TriMesh,
    frames: &[LocalFrame],
    mat: &ShellMaterial,
    sec: &ShellSection,
    displacement: &[[f64; 6]],
) -> FibreStressField {
    let per: Vec<([f64; 3], [f64; 3], &LocalFrame)> = mesh
        .triangles
        .par_iter()
        .zip(frames.par_iter())
        .map(|(tri, frame)| {
            let d = Vec18::from_fn(|a, _| displacement[tri[a / 6] as usize][a % 6]);
            let (top, bot) = fibre_stresses(frame, mat, sec, &d, 1.0 / 3.0, 1.0 / 3.0);
            (top, bot, frame)
        })
        .collect();
    FibreStressField {
        von_mises_top_pa: per.iter().map(|p| von_mises(&p.0)).collect(),
        von_mises_bottom_pa: per.iter().map(|p| von_mises(&p.1)).collect(),
        tensor_top_pa: per.iter().map(|p| to_global_tensor(p.2, &p.0)).collect(),
        tensor_bottom_pa: per.iter().map(|p| to_global_tensor(p.2, &p.1)).collect(),
    }
}

impl FibreStressField {
    /// The peak von Mises over both fibres (first triangle wins a tie; sequential, deterministic).
    pub fn peak(&self, mesh: &TriMesh) -> PeakStress {
        self.peak_where(mesh, |_| true).unwrap_or(PeakStress {
            von_mises_pa: 0.0,
            triangle: 0,
            point_m: mesh.triangle_centroid(0),
            fibre: Fibre::Top,
        })
    }

    /// The peak von Mises over the triangles for which `include(t)` holds; `None` if none does.
    pub fn peak_where(
        &self,
        mesh: &TriMesh,
        include: impl Fn(usize) -> bool,
    ) -> Option<PeakStress> {
        let mut best: Option<PeakStress> = None;
        for t in (0..self.von_mises_top_pa.len()).filter(|&t| include(t)) {
            for (v, fibre) in [
                (self.von_mises_top_pa[t], Fibre::Top),
                (self.von_mises_bottom_pa[t], Fibre::Bottom),
            ] {
                if best.is_none_or(|b| v > b.von_mises_pa) {
                    best = Some(PeakStress {
                        von_mises_pa: v,
                        triangle: t,
                        point_m: mesh.triangle_centroid(t),
                        fibre,
                    });
                }
            }
        }
        best
    }

    /// Per-triangle maximum of the two fibres [Pa] (the field to plot).
    pub fn von_mises_max_pa(&self) -> Vec<f64> {
        self.von_mises_top_pa
            .iter()
            .zip(&self.von_mises_bottom_pa)
            .map(|(a, b)| a.max(*b))
            .collect()
    }
}

/// Distance from each triangle centroid to the nearest supported node [m] (∞ without supports).
pub fn distance_to_supports(mesh: &TriMesh, supported: &[bool]) -> Vec<f64> {
    let nodes: Vec<[f64; 3]> = (0..mesh.vertices.len())
        .filter(|&v| supported[v])
        .map(|v| mesh.vertices[v])
        .collect();
    (0..mesh.triangles.len())
        .into_par_iter()
        .map(|t| {
            let c = mesh.triangle_centroid(t);
            nodes
                .iter()
                .map(|p| {
                    ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// Safety factor against yield, yield / peak von Mises; `None` for an unstressed plate.
pub fn safety_factor(mat: &ShellMaterial, peak_pa: f64) -> Option<f64> {
    (peak_pa > 0.0).then(|| mat.yield_pa / peak_pa)
}
