//! The calibration file (`configs/calibrate.toml`): the repose scene, the measured target, the soil
//! parameters to fit with their ranges and the solver budget. Same conventions as `crate::config`:
//! `deny_unknown_fields`, units in field names, one error naming the file, the field, the value and the
//! allowed range; ranges are checked before any run.

use crate::config::soil::SoilFile;
use crate::config::validate::Checker;
use crate::config::{load_toml, ConfigError};
use crate::repose::config::{FitSection, SceneSection};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A soil parameter the calibration may fit, named by its field in the soil file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SoilParameter {
    /// Soil–soil rolling friction μr.
    #[serde(rename = "soil_soil.rolling_friction_coefficient")]
    RollingFriction,
    /// Soil–soil cohesion energy density Γ [J/m³].
    #[serde(rename = "soil_soil.cohesion_energy_density_j_m3")]
    Cohesion,
    /// Soil–soil sliding friction μ.
    #[serde(rename = "soil_soil.friction_coefficient")]
    Friction,
    /// Particle Young's modulus E [Pa] (the time step follows it).
    #[serde(rename = "particles.youngs_modulus_pa")]
    YoungsModulus,
}

impl SoilParameter {
    /// The field name in the soil file.
    pub fn field(self) -> &'static str {
        match self {
            SoilParameter::RollingFriction => "soil_soil.rolling_friction_coefficient",
            SoilParameter::Cohesion => "soil_soil.cohesion_energy_density_j_m3",
            SoilParameter::Friction => "soil_soil.friction_coefficient",
            SoilParameter::YoungsModulus => "particles.youngs_modulus_pa",
        }
    }

    /// Short symbol for plots and tables.
    pub fn symbol(self) -> &'static str {
        match self {
            SoilParameter::RollingFriction => "μr [-]",
            SoilParameter::Cohesion => "Γ [J/m³]",
            SoilParameter::Friction => "μ [-]",
            SoilParameter::YoungsModulus => "E [Pa]",
        }
    }

    /// The range the soil file allows (`SoilFile::validate`).
    pub fn allowed(self) -> (f64, f64) {
        match self {
            SoilParameter::RollingFriction | SoilParameter::Friction => (0.0, 1.0),
            SoilParameter::Cohesion => (0.0, 1e5),
            SoilParameter::YoungsModulus => (1e5, 1e11),
        }
    }

    /// The value in `soil`.
    pub fn get(self, soil: &SoilFile) -> f64 {
        match self {
            SoilParameter::RollingFriction => soil.soil_soil.rolling_friction_coefficient,
            SoilParameter::Cohesion => soil.soil_soil.cohesion_energy_density_j_m3,
            SoilParameter::Friction => soil.soil_soil.friction_coefficient,
            SoilParameter::YoungsModulus => soil.particles.youngs_modulus_pa,
        }
    }

    /// Set the value in `soil`.
    pub fn set(self, soil: &mut SoilFile, v: f64) {
        match self {
            SoilParameter::RollingFriction => soil.soil_soil.rolling_friction_coefficient = v,
            SoilParameter::Cohesion => soil.soil_soil.cohesion_energy_density_j_m3 = v,
            SoilParameter::Friction => soil.soil_soil.friction_coefficient = v,
            SoilParameter::YoungsModulus => soil.particles.youngs_modulus_pa = v,
        }
    }
}

/// `[[parameter]]`: one fitted parameter and its range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterRange {
    pub name: SoilParameter,
    pub min: f64,
    pub max: f64,
}

/// `[target]`: the measured angle of repose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSection {
    /// Measured angle of repose [deg] (the paper: 28.5°).
    pub angle_deg: f64,
    /// Half-width of the accepted band [deg] (the measurement's uncertainty).
    pub tolerance_deg: f64,
    /// Lift speed of the measurement [m/s].
    pub lift_speed_m_s: f64,
}

/// `[solver]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Most parameter points measured (each is one fill and lift per seed).
    pub max_points: usize,
}

/// A whole calibration file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// The repose scene (the `[repose]` table of a repose file); `soil_file` is the soil to calibrate.
    pub scene: SceneSection,
    #[serde(default)]
    pub fit: FitSection,
    pub target: TargetSection,
    #[serde(rename = "parameter")]
    pub parameters: Vec<ParameterRange>,
    pub solver: SolverSection,
}

impl CalibrationFile {
    /// Load and validate; also loads and validates the soil file it names (absent: the paper's table).
    pub fn load(path: &Path) -> Result<(CalibrationFile, SoilFile), ConfigError> {
        let f: CalibrationFile = load_toml(path)?;
        f.validate(path)?;
        let soil = f.scene.soil(path)?;
        Ok((f, soil))
    }

    /// Range checks, all before any run.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let mut c = Checker::new(path);
        self.scene.check(&mut c, "scene");
        c.rule(
            self.scene.seeds.len() >= 2,
            "scene.seeds",
            format!("{:?}", self.scene.seeds),
            "list at least 2 seeds (their spread drives the stopping rule)",
        );
        let mut sorted = self.scene.seeds.clone();
        sorted.sort_unstable();
        sorted.dedup();
        c.rule(
            sorted.len() == self.scene.seeds.len(),
            "scene.seeds",
            format!("{:?}", self.scene.seeds),
            "distinct seeds",
        );
        self.fit.check(&mut c, "fit");
        let t = &self.target;
        c.range("target.angle_deg", t.angle_deg, 1.0, 80.0, "°")
            .range("target.tolerance_deg", t.tolerance_deg, 0.05, 20.0, "°")
            .range("target.lift_speed_m_s", t.lift_speed_m_s, 0.01, 3.0, "m/s");
        let n = self.parameters.len();
        c.rule(
            (1..=4).contains(&n),
            "parameter",
            format!("{n} tables"),
            "1 to 4 [[parameter]] tables",
        );
        for (k, p) in self.parameters.iter().enumerate() {
            let (lo, hi) = p.name.allowed();
            let field = |f: &str| format!("parameter[{k}].{f} ({})", p.name.field());
            c.range(&field("min"), p.min, lo, hi, "(the soil file's range)")
                .range(&field("max"), p.max, lo, hi, "(the soil file's range)")
                .rule(p.max > p.min, &field("max"), p.max.to_string(), "above min");
            c.rule(
                self.parameters[..k].iter().all(|q| q.name != p.name),
                &field("name"),
                p.name.field().into(),
                "each parameter once",
            );
        }
        c.int_range(
            "solver.max_points",
            self.solver.max_points as u64,
            n as u64 + 1,
            200,
        );
        c.finish()
    }
}
