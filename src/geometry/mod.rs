//! Mouldboard surface generation (docs/design.md §2): wedge angles → directrix surface → profile → trimmed mesh.
//!
//! Everything here is SI (metres, radians); the config layer converts the full-scale millimetre and degree
//! fields of a design file and applies the model scale.

pub mod directrix;
pub mod family;
pub mod literature;
pub mod modified;
pub mod profile;
pub mod quadrature;
pub mod share_edge;
pub mod surface_mesh;
pub mod wedge;

use crate::mesh::TriMesh;
use directrix::Directrix;
use profile::{Profile, ProfileError};
use serde::Serialize;
use share_edge::{ShareEdge, ShareEdgeSpec};
use wedge::Wedge;

/// Profile construction with its kind-specific choices (SI, model scale).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProfileSpec {
    Literature {
        /// Turning point O11 (x, z) [m].
        turning_point: [f64; 2],
        /// Polar angle of B1 about O11 [rad].
        tip_start: f64,
    },
    Modified {
        /// Ellipse semi-axes [m]; `None` = through the image of O.
        semi_x: Option<f64>,
        semi_z: Option<f64>,
    },
    /// The family containing both (`family.rs`).
    Family {
        /// Turning point T (x, z) [m].
        turning_point: [f64; 2],
        /// Polar angle of B1 about T [rad].
        tip_start: f64,
        /// Tip shape k ∈ [0, 1] (0 circular arc, 1 quarter ellipse).
        tip_shape: f64,
        /// Tip extents from B1 to C along the tangent and the normal at B1 [m]; `None` = through the image
        /// of O.
        extent_x: Option<f64>,
        extent_z: Option<f64>,
    },
}

/// A complete surface design in SI units at model scale.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SurfaceSpec {
    pub gamma0: f64,
    pub theta0: f64,
    pub dtheta: f64,
    pub q: f64,
    /// Furrow slice height a and width b [m].
    pub a: f64,
    pub b: f64,
    /// Δh, added to h = √(a² + b²) to give R1 [m].
    pub dh: f64,
    /// Clearance angle ε between OZ and OA [rad].
    pub eps: f64,
    /// Height where θ reaches θ0 + Δθ [m]; `None` = top of the profile.
    pub zmax: Option<f64>,
    pub profile: ProfileSpec,
    /// Target triangle edge [m].
    pub edge: f64,
    /// Allowed relative difference between mesh area and quadrature; the mesh is refined until it holds.
    pub area_tolerance: f64,
    /// A share plate of finite thickness under the lowest strip (`share_edge.rs`); `None`: zero thickness.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub share_edge: Option<ShareEdgeSpec>,
}

/// Why a design cannot be generated; names the broken constraint.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("θ0 + Δθ = {0:.3}° must stay below 90° (the generatrix would turn parallel to the travel direction)")]
    ThetaTooLarge(f64),
    #[error("furrow height a = {a:.1} mm must be smaller than the width b = {b:.1} mm (δ = asin(a/b) needs a < b)")]
    SliceShape { a: f64, b: f64 },
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error(transparent)]
    Mesh(#[from] surface_mesh::MeshError),
    #[error("share edge: {0}")]
    ShareEdge(String),
    #[error("mesh area does not converge to the quadrature: {rel:.3e} relative difference at edge {edge_mm:.3} mm")]
    AreaMismatch { rel: f64, edge_mm: f64 },
}

/// A generated surface: angles, directrix, profile, mesh, and its area measured two ways.
#[derive(Clone, Debug, Serialize)]
pub struct Surface {
    pub wedge: Wedge,
    pub directrix: Directrix,
    pub profile: Profile,
    #[serde(skip)]
    pub mesh: TriMesh,
    /// Area of the triangle mesh [m²].
    pub area_mesh: f64,
    /// Area by independent quadrature of dS [m²].
    pub area_quadrature: f64,
    /// Edge length actually used (after any refinement to meet the area tolerance) [m].
    pub edge_used: f64,
    /// The share plate appended to `mesh` (its working face is the share region of the surface).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub share_edge: Option<ShareEdge>,
}

impl SurfaceSpec {
    /// The profile curves alone (no mesh).
    pub fn profile(&self) -> Result<Profile, GeometryError> {
        let th = (self.theta0 + self.dtheta).to_degrees();
        if th >= 90.0 {
            return Err(GeometryError::ThetaTooLarge(th));
        }
        if self.a >= self.b {
            return Err(GeometryError::SliceShape {
                a: self.a * 1e3,
                b: self.b * 1e3,
            });
        }
        Ok(match self.profile {
            ProfileSpec::Literature {
                turning_point,
                tip_start,
            } => literature::literature(&literature::LiteratureInputs {
                a: self.a,
                b: self.b,
                dh: self.dh,
                eps: self.eps,
                turning_point,
                tip_start,
            })?,
            ProfileSpec::Modified { semi_x, semi_z } => {
                modified::modified(&modified::ModifiedInputs {
                    a: self.a,
                    b: self.b,
                    dh: self.dh,
                    eps: self.eps,
                    semi_x,
                    semi_z,
                })?
            }
            ProfileSpec::Family {
                turning_point,
                tip_start,
                tip_shape,
                extent_x,
                extent_z,
            } => family::family(&family::FamilyInputs {
                a: self.a,
                b: self.b,
                dh: self.dh,
                eps: self.eps,
                turning_point,
                tip_start,
                tip_shape,
                extent_x,
                extent_z,
            })?,
        })
    }

    /// The directrix for a given profile (zmax defaults to the profile top).
    pub fn directrix(&self, profile: &Profile) -> Directrix {
        let w = Wedge::from_rake_and_direction(self.gamma0, self.theta0);
        let zmax = self.zmax.unwrap_or_else(|| profile.top());
        Directrix::new(self.theta0, self.dtheta, self.q, w.alpha0, zmax)
    }

    /// Area by quadrature only (no mesh) [m²].
    pub fn quadrature_area(&self) -> Result<f64, GeometryError> {
        let profile = self.profile()?;
        let dir = self.directrix(&profile);
        let fine = profile.polygon(profile.perimeter() / 20_000.0);
        Ok(quadrature::surface_area(&dir, &fine, 400, 8))
    }

    /// Generate the full surface: profile, mesh (refined until its area is within `area_tolerance` of the
    /// quadrature), areas.
    pub fn generate(&self) -> Result<Surface, GeometryError> {
        let profile = self.profile()?;
        let directrix = self.directrix(&profile);
        let wedge = Wedge::from_rake_and_direction(self.gamma0, self.theta0);
        let fine = profile.polygon(profile.perimeter() / 20_000.0);
        let area_quadrature = quadrature::surface_area(&directrix, &fine, 400, 8);
        let mut edge = self.edge;
        let mut last_rel = f64::NAN;
        for _ in 0..6 {
            // Boundary samples at half the edge so chords hug the curves.
            let (mesh, top) = match &self.share_edge {
                None => {
                    let boundary = profile.polygon(0.5 * edge);
                    (
                        surface_mesh::mesh_region(&directrix, &boundary, edge)?,
                        None,
                    )
                }
                Some(se) => {
                    let top = share_edge::top_mesh(&directrix, &profile, se, edge)?;
                    (top.mesh.clone(), Some(top))
                }
            };
            let area_mesh = mesh.area();
            last_rel = (area_mesh - area_quadrature).abs() / area_quadrature;
            if last_rel <= self.area_tolerance {
                let (mesh, share_edge) = match (top, &self.share_edge) {
                    (Some(top), Some(se)) => {
                        let (m, s) = share_edge::build(&directrix, top, se, edge)?;
                        (m, Some(s))
                    }
                    _ => (mesh, None),
                };
                return Ok(Surface {
                    wedge,
                    directrix,
                    profile,
                    mesh,
                    area_mesh,
                    area_quadrature,
                    edge_used: edge,
                    share_edge,
                });
            }
            // Area error of a linear interpolant is O(edge²): shrink to just meet the tolerance.
            let factor = (self.area_tolerance / last_rel).sqrt().clamp(0.3, 0.9);
            edge *= factor;
        }
        Err(GeometryError::AreaMismatch {
            rel: last_rel,
            edge_mm: edge * 1e3,
        })
    }
}

/// The paper's designs at a given model scale, with mbopt's documented construction choices
/// (README "Construction choices"): Δh = +9.42 mm, ε = 5°, zmax = top of profile; literature turning point
/// O11 = (225.6, 0) mm with the tip arc starting at the apex (90°). Lengths given full scale, times `scale`.
pub mod paper {
    use super::*;

    fn base(scale: f64, profile: ProfileSpec, edge: f64) -> SurfaceSpec {
        SurfaceSpec {
            gamma0: 30f64.to_radians(),
            theta0: 45f64.to_radians(),
            dtheta: 17f64.to_radians(),
            q: 0.250 * scale,
            a: 0.150 * scale,
            b: 0.250 * scale,
            dh: 0.00942 * scale,
            eps: 5f64.to_radians(),
            zmax: None,
            profile,
            edge,
            area_tolerance: 1e-3,
            share_edge: None,
        }
    }

    /// Literature (Ibrahmi et al. 2017) design.
    pub fn literature(scale: f64, edge: f64) -> SurfaceSpec {
        base(
            scale,
            ProfileSpec::Literature {
                turning_point: [0.2256 * scale, 0.0],
                tip_start: std::f64::consts::FRAC_PI_2,
            },
            edge,
        )
    }

    /// Modified (founding paper) design.
    pub fn modified(scale: f64, edge: f64) -> SurfaceSpec {
        base(
            scale,
            ProfileSpec::Modified {
                semi_x: None,
                semi_z: None,
            },
            edge,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_areas_at_quarter_scale() {
        // Paper §2.1.3: 101.859 cm² (literature) and 108.568 cm² (modified, +6.6 %); issue bound 2 %.
        let lit = paper::literature(0.25, 0.004).generate().unwrap();
        let md = paper::modified(0.25, 0.004).generate().unwrap();
        let (al, am) = (lit.area_mesh * 1e4, md.area_mesh * 1e4);
        assert!((al / 101.859 - 1.0).abs() < 0.02, "literature {al} cm²");
        assert!((am / 108.568 - 1.0).abs() < 0.02, "modified {am} cm²");
        assert!((lit.area_quadrature * 1e4 / 101.859 - 1.0).abs() < 0.005);
        assert!((md.area_quadrature * 1e4 / 108.568 - 1.0).abs() < 0.005);
    }

    #[test]
    fn literal_reading_matches_design_notes() {
        // docs/design.md §2: literal reading (Δh = 0, O11 = R, tip at δ) gives 107.02 / 104.60 cm² at 1/4 scale.
        let mut lit = paper::literature(0.25, 0.004);
        lit.dh = 0.0;
        lit.profile = ProfileSpec::Literature {
            turning_point: [0.0625, 0.0],
            tip_start: (0.6f64).asin(),
        };
        let mut md = paper::modified(0.25, 0.004);
        md.dh = 0.0;
        let al = lit.quadrature_area().unwrap() * 1e4;
        let am = md.quadrature_area().unwrap() * 1e4;
        assert!((al - 107.02).abs() < 0.05, "{al}");
        assert!((am - 104.60).abs() < 0.05, "{am}");
        // And the tip arc radius 20.774 mm full scale about O12 = (466.62, 162.46) mm.
        let p = lit.profile().unwrap();
        let o12 = p.point("O12").unwrap();
        assert!((o12[0] * 4e3 - 466.62).abs() < 0.02 && (o12[1] * 4e3 - 162.46).abs() < 0.02);
    }

    #[test]
    fn theta_limit_is_refused() {
        let mut s = paper::modified(0.25, 0.004);
        s.theta0 = 60f64.to_radians();
        s.dtheta = 30f64.to_radians();
        assert!(matches!(s.generate(), Err(GeometryError::ThetaTooLarge(_))));
    }
}
