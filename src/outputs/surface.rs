//! The summary of a generated mouldboard (`mbopt surface` writes it, `mbopt check` prints it): angles,
//! construction points and areas in model-scale and full-scale millimetres.

use crate::config::design::DesignFile;
use crate::geometry::{Surface, SurfaceSpec};
use crate::pipeline::Provenance;
use serde::Serialize;
use std::path::Path;

/// A labelled point in model-scale and full-scale millimetres.
#[derive(Serialize)]
pub struct PointMm {
    pub name: String,
    pub model_mm: [f64; 2],
    pub full_scale_mm: [f64; 2],
}

/// Everything `surface` reports (also printed by `check`).
#[derive(Serialize)]
pub struct SurfaceSummary {
    pub provenance: Provenance,
    pub input_file: String,
    pub input: DesignFile,
    pub alpha0_deg: f64,
    pub beta0_deg: f64,
    pub gamma0_deg: f64,
    pub theta0_deg: f64,
    pub p_mm: f64,
    pub zmax_mm: f64,
    pub h_mm: f64,
    pub r1_mm: f64,
    pub delta_deg: f64,
    pub points: Vec<PointMm>,
    pub area_mesh_cm2: f64,
    pub area_quadrature_cm2: f64,
    pub area_relative_difference: f64,
    pub vertices: usize,
    pub triangles: usize,
    pub edge_used_mm: f64,
    pub bounding_box_min_mm: [f64; 3],
    pub bounding_box_max_mm: [f64; 3],
    pub note: &'static str,
    /// Units and scale of the STL/OBJ files `surface` wrote (`--units`, `--full-scale`); the VTP is always
    /// metres at model scale.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh_files: Option<String>,
}

impl SurfaceSummary {
    pub fn new(file: &Path, input: &DesignFile, spec: &SurfaceSpec, s: &Surface) -> SurfaceSummary {
        let scale = input.design.scale;
        let (lo, hi) = s.mesh.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
        SurfaceSummary {
            provenance: Provenance::current(),
            input_file: file.display().to_string(),
            input: input.clone(),
            alpha0_deg: s.wedge.alpha0.to_degrees(),
            beta0_deg: s.wedge.beta0.to_degrees(),
            gamma0_deg: s.wedge.gamma0.to_degrees(),
            theta0_deg: s.wedge.theta0.to_degrees(),
            p_mm: s.directrix.p * 1e3,
            zmax_mm: s.directrix.zmax * 1e3,
            h_mm: spec.a.hypot(spec.b) * 1e3,
            r1_mm: (spec.a.hypot(spec.b) + spec.dh) * 1e3,
            delta_deg: (spec.a / spec.b).asin().to_degrees(),
            points: s
                .profile
                .points
                .iter()
                .map(|p| PointMm {
                    name: p.name.clone(),
                    model_mm: [p.at[0] * 1e3, p.at[1] * 1e3],
                    full_scale_mm: [p.at[0] * 1e3 / scale, p.at[1] * 1e3 / scale],
                })
                .collect(),
            area_mesh_cm2: s.area_mesh * 1e4,
            area_quadrature_cm2: s.area_quadrature * 1e4,
            area_relative_difference: (s.area_mesh - s.area_quadrature) / s.area_quadrature,
            vertices: s.mesh.vertices.len(),
            triangles: s.mesh.triangles.len(),
            edge_used_mm: s.edge_used * 1e3,
            bounding_box_min_mm: lo.map(|v| v * 1e3),
            bounding_box_max_mm: hi.map(|v| v * 1e3),
            note: "lengths at model scale unless named full_scale; p, zmax, h, r1 at model scale; \
                   axes: x lateral (toward the wing), y travel, z up, origin at the share point O",
            mesh_files: None,
        }
    }

    /// Human-readable lines with units.
    pub fn text(&self) -> String {
        let d = &self.input.design;
        let mut s = format!(
            "design `{}` ({:?} profile) at scale {}\n\
             wedge:      γ0 = {:.4}°  θ0 = {:.4}°  →  α0 = {:.4}°  β0 = {:.4}°\n\
             directrix:  Δθ = {} °  q = {} mm (full)  p = {:.3} mm  zmax = {:.3} mm (model)\n\
             slice:      a = {} mm  b = {} mm (full)  h = {:.3} mm  R1 = {:.3} mm (model)  δ = {:.4}°  ε = {}°\n",
            d.name,
            self.input.profile.kind,
            d.scale,
            self.gamma0_deg,
            self.theta0_deg,
            self.alpha0_deg,
            self.beta0_deg,
            d.dtheta_deg,
            d.q_mm,
            self.p_mm,
            self.zmax_mm,
            d.a_mm,
            d.b_mm,
            self.h_mm,
            self.r1_mm,
            self.delta_deg,
            d.eps_deg
        );
        s.push_str("points (full-scale mm):");
        for p in &self.points {
            s.push_str(&format!(
                "  {} ({:.2}, {:.2})",
                p.name, p.full_scale_mm[0], p.full_scale_mm[1]
            ));
        }
        s.push_str(&format!(
            "\narea:       {:.3} cm² (mesh, {} triangles, edge {:.2} mm)  {:.3} cm² (quadrature)  Δ = {:.2e}\n",
            self.area_mesh_cm2,
            self.triangles,
            self.edge_used_mm,
            self.area_quadrature_cm2,
            self.area_relative_difference
        ));
        s
    }
}
