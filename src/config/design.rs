//! Design files: the wedge, directrix and profile parameters of one mouldboard (full-scale millimetres and
//! degrees, as in the paper's Table 1), the model scale and the mesh resolution.

use super::validate::Checker;
use super::{load_toml, ConfigError};
use crate::geometry::profile::ProfileKind;
use crate::geometry::share_edge::ShareEdgeSpec;
use crate::geometry::{ProfileSpec, SurfaceSpec};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Allowed ranges of the design parameters (full scale). The search bounds of a study must lie inside them.
pub mod bounds {
    pub const GAMMA0_DEG: (f64, f64) = (15.0, 50.0);
    pub const THETA0_DEG: (f64, f64) = (25.0, 65.0);
    pub const DTHETA_DEG: (f64, f64) = (0.0, 40.0);
    pub const Q_MM: (f64, f64) = (100.0, 500.0);
    pub const A_MM: (f64, f64) = (50.0, 300.0);
    pub const B_MM: (f64, f64) = (100.0, 500.0);
    /// Paper §2.1.3: "Δh … varies from −25 to 25 mm".
    pub const DH_MM: (f64, f64) = (-25.0, 25.0);
    pub const EPS_DEG: (f64, f64) = (0.0, 20.0);
    pub const ZMAX_MM: (f64, f64) = (20.0, 1000.0);
    pub const SCALE: (f64, f64) = (0.0, 1.0);
    pub const TURNING_X_MM: (f64, f64) = (0.0, 600.0);
    pub const TURNING_Z_MM: (f64, f64) = (-200.0, 200.0);
    pub const TIP_START_DEG: (f64, f64) = (0.0, 90.0);
    pub const ELLIPSE_MM: (f64, f64) = (10.0, 600.0);
    /// Profile family: 0 = circular tip arc (literature), 1 = quarter ellipse (modified).
    pub const TIP_SHAPE: (f64, f64) = (0.0, 1.0);
    pub const EDGE_MM: (f64, f64) = (0.5, 50.0);
    pub const AREA_TOL: (f64, f64) = (1e-5, 0.05);
    /// Share plate thickness (full scale; real shares are about 8–12 mm thick).
    pub const SHARE_THICKNESS_MM: (f64, f64) = (0.0, 30.0);
    /// Clearance angle of the share's underside bevel to the travel direction.
    pub const SHARE_CLEARANCE_DEG: (f64, f64) = (0.0, 20.0);
    /// Height of the share's top line above the cutting edge (full scale).
    pub const SHARE_HEIGHT_MM: (f64, f64) = (10.0, 200.0);
    /// Included angle of the share's edge, α0 − clearance, in the vertical plane along travel.
    pub const SHARE_EDGE_ANGLE_DEG: (f64, f64) = (10.0, 60.0);
}

/// `[design]`: the elementary wedge, the directrix and the furrow slice (full scale).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSection {
    /// A name for outputs.
    pub name: String,
    /// Rake angle γ0 [deg].
    pub gamma0_deg: f64,
    /// Lateral directional angle θ0 at the cutting edge [deg].
    pub theta0_deg: f64,
    /// Increase of θ up the surface, Δθ [deg].
    pub dtheta_deg: f64,
    /// Vertex height of the parabolic directrix q [mm].
    pub q_mm: f64,
    /// Furrow slice height (working depth) a [mm].
    pub a_mm: f64,
    /// Furrow slice width (cut width) b [mm].
    pub b_mm: f64,
    /// Δh added to h = √(a² + b²) for the arc radius R1 [mm].
    pub dh_mm: f64,
    /// Clearance angle ε between OZ and OA [deg].
    pub eps_deg: f64,
    /// Height where θ reaches θ0 + Δθ [mm]; omitted = top of the profile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zmax_mm: Option<f64>,
    /// Model scale (paper's DEM: 0.25).
    pub scale: f64,
}

/// `[profile]`: which construction trims the surface, with its choices (full scale).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileSection {
    /// `literature` (Ibrahmi et al. 2017), `modified` (founding paper) or `family` (the continuous family
    /// containing both, `geometry/family.rs`; omitted fields take the modified design's values).
    pub kind: ProfileKind,
    /// Literature, family: turning point O11, x [mm] (family default: b, i.e. R).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turning_point_x_mm: Option<f64>,
    /// Literature, family: turning point O11, z [mm] (family default: 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turning_point_z_mm: Option<f64>,
    /// Literature, family: polar angle of B1 about O11 where the tip arc starts [deg] (90 = at the apex;
    /// family default 90).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_start_deg: Option<f64>,
    /// Family: tip shape, 0 = circular arc through C (literature) … 1 = quarter ellipse (modified; default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_shape: Option<f64>,
    /// Modified: lateral semi-axis of the tip ellipse [mm]; omitted = √(b² − a²) (through C). Family: the
    /// tip's extent from B1 to C along the tangent at B1 (the quarter ellipse's semi-axis at tip_shape = 1);
    /// omitted = through C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipse_x_mm: Option<f64>,
    /// Modified: vertical semi-axis of the tip ellipse [mm]; omitted = R1 − a (through C). Family: the tip's
    /// extent from B1 to C along the inward normal at B1; omitted = through C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ellipse_z_mm: Option<f64>,
}

fn default_edge() -> f64 {
    4.0
}
fn default_tol() -> f64 {
    1e-3
}

/// `[mesh]`: triangle size on the model-scale surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MeshSection {
    /// Target triangle edge at model scale [mm].
    #[serde(default = "default_edge")]
    pub edge_mm: f64,
    /// Allowed relative difference of mesh area and quadrature; the mesh is refined until it holds.
    #[serde(default = "default_tol")]
    pub area_tolerance: f64,
}

impl Default for MeshSection {
    fn default() -> Self {
        MeshSection {
            edge_mm: default_edge(),
            area_tolerance: default_tol(),
        }
    }
}

fn default_share_height() -> f64 {
    60.0
}

/// `[share_edge]`: a share plate of finite thickness under the lowest strip of the working face
/// (`geometry/share_edge.rs`), full scale like `[design]`. Omitted: the tool is a sheet of zero thickness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShareEdgeSection {
    /// Plate thickness normal to the working face [mm].
    pub thickness_mm: f64,
    /// Angle of the underside bevel to the travel direction, in the vertical plane along travel [deg]; the
    /// edge's included angle is α0 − clearance.
    pub clearance_deg: f64,
    /// Height of the share's top line above the cutting edge [mm] (default 60).
    #[serde(default = "default_share_height")]
    pub height_mm: f64,
}

/// A design's point in the profile family, every field explicit (full scale; `DesignFile::family_point`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FamilyPoint {
    pub turning_point_x_mm: f64,
    pub turning_point_z_mm: f64,
    pub tip_start_deg: f64,
    pub tip_shape: f64,
    pub ellipse_x_mm: f64,
    pub ellipse_z_mm: f64,
}

impl FamilyPoint {
    /// The field values by their design-file (and study-variable) names.
    pub fn fields(&self) -> [(&'static str, f64); 6] {
        [
            ("turning_point_x_mm", self.turning_point_x_mm),
            ("turning_point_z_mm", self.turning_point_z_mm),
            ("tip_start_deg", self.tip_start_deg),
            ("tip_shape", self.tip_shape),
            ("ellipse_x_mm", self.ellipse_x_mm),
            ("ellipse_z_mm", self.ellipse_z_mm),
        ]
    }

    /// Write every field into a family profile section.
    pub fn section(&self) -> ProfileSection {
        ProfileSection {
            kind: ProfileKind::Family,
            turning_point_x_mm: Some(self.turning_point_x_mm),
            turning_point_z_mm: Some(self.turning_point_z_mm),
            tip_start_deg: Some(self.tip_start_deg),
            tip_shape: Some(self.tip_shape),
            ellipse_x_mm: Some(self.ellipse_x_mm),
            ellipse_z_mm: Some(self.ellipse_z_mm),
        }
    }

    /// The point a fraction `t` of the way to `other` (straight line in these parameters).
    pub fn lerp(&self, other: &FamilyPoint, t: f64) -> FamilyPoint {
        let l = |a: f64, b: f64| a + (b - a) * t;
        FamilyPoint {
            turning_point_x_mm: l(self.turning_point_x_mm, other.turning_point_x_mm),
            turning_point_z_mm: l(self.turning_point_z_mm, other.turning_point_z_mm),
            tip_start_deg: l(self.tip_start_deg, other.tip_start_deg),
            tip_shape: l(self.tip_shape, other.tip_shape),
            ellipse_x_mm: l(self.ellipse_x_mm, other.ellipse_x_mm),
            ellipse_z_mm: l(self.ellipse_z_mm, other.ellipse_z_mm),
        }
    }
}

/// A whole design file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    pub design: DesignSection,
    pub profile: ProfileSection,
    #[serde(default)]
    pub mesh: MeshSection,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub share_edge: Option<ShareEdgeSection>,
}

impl DesignFile {
    /// Load and validate.
    pub fn load(path: &Path) -> Result<DesignFile, ConfigError> {
        let f: DesignFile = load_toml(path)?;
        f.validate(path)?;
        Ok(f)
    }

    /// Range and consistency checks (first violation reported).
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        use bounds::*;
        let d = &self.design;
        let p = &self.profile;
        let mut c = Checker::new(path);
        c.range(
            "design.gamma0_deg",
            d.gamma0_deg,
            GAMMA0_DEG.0,
            GAMMA0_DEG.1,
            "deg",
        )
        .range(
            "design.theta0_deg",
            d.theta0_deg,
            THETA0_DEG.0,
            THETA0_DEG.1,
            "deg",
        )
        .range(
            "design.dtheta_deg",
            d.dtheta_deg,
            DTHETA_DEG.0,
            DTHETA_DEG.1,
            "deg",
        )
        .range("design.q_mm", d.q_mm, Q_MM.0, Q_MM.1, "mm")
        .range("design.a_mm", d.a_mm, A_MM.0, A_MM.1, "mm")
        .range("design.b_mm", d.b_mm, B_MM.0, B_MM.1, "mm")
        .range("design.dh_mm", d.dh_mm, DH_MM.0, DH_MM.1, "mm")
        .range("design.eps_deg", d.eps_deg, EPS_DEG.0, EPS_DEG.1, "deg")
        .opt_range("design.zmax_mm", d.zmax_mm, ZMAX_MM.0, ZMAX_MM.1, "mm")
        .range_open_low("design.scale", d.scale, SCALE.0, SCALE.1, "")
        .rule(
            d.theta0_deg + d.dtheta_deg < 90.0,
            "design.dtheta_deg",
            format!(
                "{} (θ0 + Δθ = {})",
                d.dtheta_deg,
                d.theta0_deg + d.dtheta_deg
            ),
            "θ0 + Δθ must stay below 90°",
        )
        .rule(
            d.a_mm < d.b_mm,
            "design.a_mm",
            format!("{}", d.a_mm),
            "the slice height a must be smaller than its width b (δ = asin(a/b))",
        )
        .opt_range(
            "profile.turning_point_x_mm",
            p.turning_point_x_mm,
            TURNING_X_MM.0,
            TURNING_X_MM.1,
            "mm",
        )
        .opt_range(
            "profile.turning_point_z_mm",
            p.turning_point_z_mm,
            TURNING_Z_MM.0,
            TURNING_Z_MM.1,
            "mm",
        )
        .opt_range(
            "profile.tip_start_deg",
            p.tip_start_deg,
            TIP_START_DEG.0,
            TIP_START_DEG.1,
            "deg",
        )
        .opt_range(
            "profile.tip_shape",
            p.tip_shape,
            TIP_SHAPE.0,
            TIP_SHAPE.1,
            "",
        )
        .opt_range(
            "profile.ellipse_x_mm",
            p.ellipse_x_mm,
            ELLIPSE_MM.0,
            ELLIPSE_MM.1,
            "mm",
        )
        .opt_range(
            "profile.ellipse_z_mm",
            p.ellipse_z_mm,
            ELLIPSE_MM.0,
            ELLIPSE_MM.1,
            "mm",
        )
        .range(
            "mesh.edge_mm",
            self.mesh.edge_mm,
            EDGE_MM.0,
            EDGE_MM.1,
            "mm",
        )
        .range(
            "mesh.area_tolerance",
            self.mesh.area_tolerance,
            AREA_TOL.0,
            AREA_TOL.1,
            "",
        );
        if let Some(se) = &self.share_edge {
            let alpha0 = (d.gamma0_deg.to_radians().tan() * d.theta0_deg.to_radians().sin())
                .atan()
                .to_degrees();
            c.range_open_low(
                "share_edge.thickness_mm",
                se.thickness_mm,
                SHARE_THICKNESS_MM.0,
                SHARE_THICKNESS_MM.1,
                "mm",
            )
            .range(
                "share_edge.clearance_deg",
                se.clearance_deg,
                SHARE_CLEARANCE_DEG.0,
                SHARE_CLEARANCE_DEG.1,
                "deg",
            )
            .range(
                "share_edge.height_mm",
                se.height_mm,
                SHARE_HEIGHT_MM.0,
                SHARE_HEIGHT_MM.1,
                "mm",
            )
            .rule(
                (SHARE_EDGE_ANGLE_DEG.0..=SHARE_EDGE_ANGLE_DEG.1)
                    .contains(&(alpha0 - se.clearance_deg)),
                "share_edge.clearance_deg",
                format!(
                    "{} (edge angle α0 − clearance = {:.2}° with α0 = {alpha0:.2}°)",
                    se.clearance_deg,
                    alpha0 - se.clearance_deg
                ),
                &format!(
                    "the edge's included angle α0 − clearance must lie in {} … {} deg: clearance at most {:.2} deg \
                     for this design",
                    SHARE_EDGE_ANGLE_DEG.0,
                    SHARE_EDGE_ANGLE_DEG.1,
                    alpha0 - SHARE_EDGE_ANGLE_DEG.0
                ),
            );
        }
        let (lit_only, mod_only) = (
            [
                ("profile.turning_point_x_mm", p.turning_point_x_mm),
                ("profile.turning_point_z_mm", p.turning_point_z_mm),
                ("profile.tip_start_deg", p.tip_start_deg),
            ],
            [
                ("profile.ellipse_x_mm", p.ellipse_x_mm),
                ("profile.ellipse_z_mm", p.ellipse_z_mm),
            ],
        );
        let (wrong, kind): (&[(&str, Option<f64>)], &str) = match p.kind {
            ProfileKind::Literature => (&mod_only, "modified\" or \"family"),
            ProfileKind::Modified => (&lit_only, "literature\" or \"family"),
            ProfileKind::Family => (&[], ""),
        };
        for (field, v) in wrong {
            c.rule(
                v.is_none(),
                field,
                format!("{}", v.unwrap_or(0.0)),
                &format!("this field applies to profile kind = \"{kind}\" only; remove it"),
            );
        }
        c.rule(
            p.tip_shape.is_none() || p.kind == ProfileKind::Family,
            "profile.tip_shape",
            format!("{}", p.tip_shape.unwrap_or(0.0)),
            "this field applies to profile kind = \"family\" only; remove it",
        );
        if p.kind == ProfileKind::Literature {
            for (field, v) in lit_only {
                c.rule(
                    v.is_some(),
                    field,
                    "missing".into(),
                    "required for profile kind = \"literature\"",
                );
            }
        }
        c.finish()
    }

    /// The same profile as a `family` design (geometry/family.rs), drawn bit for bit alike: literature →
    /// turning point and tip start as given, tip shape 0; modified → turning point R = (b, 0), tip start
    /// 90°, tip shape 1, its semi-axes as the tip extents; a family design as it is. Omitted semi-axes stay
    /// omitted (through the image of O, as both papers draw it).
    pub fn as_family(&self) -> DesignFile {
        let mut f = self.clone();
        let p = &self.profile;
        f.profile = match p.kind {
            ProfileKind::Family => return f,
            ProfileKind::Literature => ProfileSection {
                kind: ProfileKind::Family,
                tip_shape: Some(0.0),
                ..p.clone()
            },
            ProfileKind::Modified => ProfileSection {
                kind: ProfileKind::Family,
                turning_point_x_mm: Some(self.design.b_mm),
                turning_point_z_mm: Some(0.0),
                tip_start_deg: Some(90.0),
                tip_shape: Some(1.0),
                ..p.clone()
            },
        };
        f
    }

    /// The profile-family parameters of this design (full-scale mm, deg), defaults filled in:
    /// `as_family`, with omitted extents computed through the image of O.
    pub fn family_point(&self) -> FamilyPoint {
        let f = self.as_family();
        let (d, p) = (&f.design, &f.profile);
        let t = [
            p.turning_point_x_mm.unwrap_or(d.b_mm),
            p.turning_point_z_mm.unwrap_or(0.0),
        ];
        let tip_start_deg = p.tip_start_deg.unwrap_or(90.0);
        let (ex, ez) = crate::geometry::family::through_c_extents(
            d.a_mm,
            d.b_mm,
            d.dh_mm,
            t,
            tip_start_deg.to_radians(),
        );
        FamilyPoint {
            turning_point_x_mm: t[0],
            turning_point_z_mm: t[1],
            tip_start_deg,
            tip_shape: p.tip_shape.unwrap_or(1.0),
            ellipse_x_mm: p.ellipse_x_mm.unwrap_or(ex),
            ellipse_z_mm: p.ellipse_z_mm.unwrap_or(ez),
        }
    }

    /// SI, model-scale surface specification.
    pub fn surface_spec(&self) -> SurfaceSpec {
        let d = &self.design;
        let p = &self.profile;
        let s = d.scale * 1e-3; // full-scale mm → model-scale m
        let profile = match p.kind {
            ProfileKind::Literature => ProfileSpec::Literature {
                turning_point: [
                    p.turning_point_x_mm.unwrap_or(d.b_mm) * s,
                    p.turning_point_z_mm.unwrap_or(0.0) * s,
                ],
                tip_start: p.tip_start_deg.unwrap_or(90.0).to_radians(),
            },
            ProfileKind::Modified => ProfileSpec::Modified {
                semi_x: p.ellipse_x_mm.map(|v| v * s),
                semi_z: p.ellipse_z_mm.map(|v| v * s),
            },
            ProfileKind::Family => ProfileSpec::Family {
                turning_point: [
                    p.turning_point_x_mm.unwrap_or(d.b_mm) * s,
                    p.turning_point_z_mm.unwrap_or(0.0) * s,
                ],
                tip_start: p.tip_start_deg.unwrap_or(90.0).to_radians(),
                tip_shape: p.tip_shape.unwrap_or(1.0),
                extent_x: p.ellipse_x_mm.map(|v| v * s),
                extent_z: p.ellipse_z_mm.map(|v| v * s),
            },
        };
        SurfaceSpec {
            gamma0: d.gamma0_deg.to_radians(),
            theta0: d.theta0_deg.to_radians(),
            dtheta: d.dtheta_deg.to_radians(),
            q: d.q_mm * s,
            a: d.a_mm * s,
            b: d.b_mm * s,
            dh: d.dh_mm * s,
            eps: d.eps_deg.to_radians(),
            zmax: d.zmax_mm.map(|v| v * s),
            profile,
            edge: self.mesh.edge_mm * 1e-3,
            area_tolerance: self.mesh.area_tolerance,
            share_edge: self.share_edge.as_ref().map(|se| ShareEdgeSpec {
                thickness: se.thickness_mm * s,
                clearance: se.clearance_deg.to_radians(),
                height: se.height_mm * s,
            }),
        }
    }
}
