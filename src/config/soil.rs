//! Soil and tool material files: the paper's DEM parameter table (Table 3) plus the model choices that the
//! paper leaves to the software (rolling-friction model and lever arm, Archard constant).

use super::validate::Checker;
use super::{load_toml, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[particles]`: soil particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParticleSection {
    /// Mean particle radius [mm] (paper: 2 mm).
    pub radius_mm: f64,
    /// Half-width of a uniform radius distribution, relative to the mean (0 = monodisperse).
    #[serde(default)]
    pub radius_spread: f64,
    pub density_kg_m3: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
}

/// `[tool]`: the plough steel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ToolSection {
    pub density_kg_m3: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    /// Yield strength for the stress safety factor [Pa] (structural steel 240 MPa).
    pub yield_strength_pa: f64,
    /// Archard wear constant W = K/H [1/Pa] (paper: "K ≈ 1e-8").
    pub archard_w_per_pa: f64,
}

/// An interaction pair (soil–soil or soil–tool).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PairSection {
    /// Coefficient of restitution e.
    pub restitution: f64,
    /// Coefficient of static/sliding friction μ.
    pub friction_coefficient: f64,
    /// Coefficient of rolling friction μr (EDEM convention by default: lever arm = contact-point distance,
    /// `[models] rolling_lever_arm`).
    pub rolling_friction_coefficient: f64,
    /// Linear cohesion energy density Γ [J/m³].
    pub cohesion_energy_density_j_m3: f64,
}

/// Rolling-friction model (docs/design.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RollingModel {
    /// Constant directional torque (EDEM standard, LIGGGHTS `cdt`).
    Cdt,
    /// Elastic–plastic spring-dashpot (LIGGGHTS `epsd2`).
    Epsd2,
    /// No rolling resistance.
    None,
}

/// Lever arm of the rolling torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LeverArm {
    /// Distance from the contact point to the particle centre (EDEM; the paper's μr).
    ContactDistance,
    /// Effective radius R* (LIGGGHTS `cdt`; R/2 for equal spheres).
    EffectiveRadius,
}

/// `[models]`: model choices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    pub rolling: RollingModel,
    pub rolling_lever_arm: LeverArm,
}

/// A whole soil/material file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SoilFile {
    pub name: String,
    pub particles: ParticleSection,
    pub tool: ToolSection,
    pub soil_soil: PairSection,
    pub soil_tool: PairSection,
    pub models: ModelSection,
}

impl SoilFile {
    /// The paper's table (Badewale et al., Table 3), with EDEM's rolling convention.
    pub fn paper() -> SoilFile {
        SoilFile {
            name: "paper".into(),
            particles: ParticleSection {
                radius_mm: 2.0,
                radius_spread: 0.0,
                density_kg_m3: 2600.0,
                youngs_modulus_pa: 1e8,
                poisson_ratio: 0.3,
            },
            tool: ToolSection {
                density_kg_m3: 7850.0,
                youngs_modulus_pa: 205.4e9,
                poisson_ratio: 0.3,
                yield_strength_pa: 240e6,
                archard_w_per_pa: 1e-8,
            },
            soil_soil: PairSection {
                restitution: 0.5,
                friction_coefficient: 0.5,
                rolling_friction_coefficient: 0.2,
                cohesion_energy_density_j_m3: 30_000.0,
            },
            soil_tool: PairSection {
                restitution: 0.5,
                friction_coefficient: 0.5,
                rolling_friction_coefficient: 0.2,
                cohesion_energy_density_j_m3: 0.0,
            },
            models: ModelSection {
                rolling: RollingModel::Cdt,
                rolling_lever_arm: LeverArm::ContactDistance,
            },
        }
    }

    /// Load and validate.
    pub fn load(path: &Path) -> Result<SoilFile, ConfigError> {
        let f: SoilFile = load_toml(path)?;
        f.validate(path)?;
        Ok(f)
    }

    /// Range checks. Ranges are those the engine is tested to stay stable in (README "Allowed ranges").
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let mut c = Checker::new(path);
        let p = &self.particles;
        let t = &self.tool;
        c.range("particles.radius_mm", p.radius_mm, 0.5, 20.0, "mm")
            .range("particles.radius_spread", p.radius_spread, 0.0, 0.5, "")
            .range(
                "particles.density_kg_m3",
                p.density_kg_m3,
                100.0,
                20_000.0,
                "kg/m³",
            )
            .range(
                "particles.youngs_modulus_pa",
                p.youngs_modulus_pa,
                1e5,
                1e11,
                "Pa",
            )
            .range("particles.poisson_ratio", p.poisson_ratio, 0.0, 0.49, "")
            .range(
                "tool.density_kg_m3",
                t.density_kg_m3,
                100.0,
                20_000.0,
                "kg/m³",
            )
            .range(
                "tool.youngs_modulus_pa",
                t.youngs_modulus_pa,
                1e6,
                1e12,
                "Pa",
            )
            .range("tool.poisson_ratio", t.poisson_ratio, 0.0, 0.49, "")
            .range(
                "tool.yield_strength_pa",
                t.yield_strength_pa,
                1e6,
                1e10,
                "Pa",
            )
            .range(
                "tool.archard_w_per_pa",
                t.archard_w_per_pa,
                0.0,
                1e-4,
                "1/Pa",
            );
        for (name, pair) in [
            ("soil_soil", &self.soil_soil),
            ("soil_tool", &self.soil_tool),
        ] {
            c.range(
                &format!("{name}.restitution"),
                pair.restitution,
                0.05,
                1.0,
                "",
            )
            .range(
                &format!("{name}.friction_coefficient"),
                pair.friction_coefficient,
                0.0,
                1.0,
                "",
            )
            .range(
                &format!("{name}.rolling_friction_coefficient"),
                pair.rolling_friction_coefficient,
                0.0,
                1.0,
                "",
            )
            .range(
                &format!("{name}.cohesion_energy_density_j_m3"),
                pair.cohesion_energy_density_j_m3,
                0.0,
                1e5,
                "J/m³",
            );
        }
        c.finish()
    }
}

/// The paper's soil file as shipped (`configs/soil-paper.toml`), embedded.
pub const EMBEDDED_PAPER: &str = include_str!("../../configs/soil-paper.toml");

/// Load a soil file, or the embedded paper soil when `path` is `None`.
pub fn load_or_paper(path: Option<&Path>) -> Result<SoilFile, ConfigError> {
    match path {
        Some(p) => SoilFile::load(p),
        None => {
            let origin = Path::new("<embedded>/soil-paper.toml");
            let f: SoilFile = super::parse_toml(origin, EMBEDDED_PAPER)?;
            f.validate(origin)?;
            Ok(f)
        }
    }
}
