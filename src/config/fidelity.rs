//! Fidelity presets: how much physics a run buys (docs/design.md §7). The schema is final; the preset values in
//! `configs/fidelity/` are measured against the finest level by `mbopt fidelity`.

use super::validate::Checker;
use super::{load_toml, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Metrics a preset computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    Forces,
    Inversion,
    Wear,
    Stress,
}

/// `[fidelity]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FidelitySection {
    pub name: String,
    /// Soil particle radius [mm]; larger than the soil file's radius = coarse graining (contact parameters
    /// scaled as documented in the README).
    pub particle_radius_mm: f64,
    /// Soil bed length along travel [m] (paper: 3 m).
    pub bed_length_m: f64,
    /// Bed width [m] (paper: 0.5 m).
    pub bed_width_m: f64,
    /// Bed depth [m] (paper: 0.1 m).
    pub bed_depth_m: f64,
    /// Time step as a fraction of the Rayleigh time T_R.
    pub dt_factor: f64,
    /// Particles farther than this from every tool are held at rest [m]; 0 = everything moves.
    pub active_margin_m: f64,
    /// Metrics computed at this fidelity.
    pub metrics: Vec<Metric>,
}

/// A fidelity file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FidelityFile {
    pub fidelity: FidelitySection,
}

impl FidelityFile {
    pub fn load(path: &Path) -> Result<FidelityFile, ConfigError> {
        let f: FidelityFile = load_toml(path)?;
        f.validate(path)?;
        Ok(f)
    }

    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let f = &self.fidelity;
        let mut c = Checker::new(path);
        c.range(
            "fidelity.particle_radius_mm",
            f.particle_radius_mm,
            0.5,
            20.0,
            "mm",
        )
        .range("fidelity.bed_length_m", f.bed_length_m, 0.2, 10.0, "m")
        .range("fidelity.bed_width_m", f.bed_width_m, 0.1, 2.0, "m")
        .range("fidelity.bed_depth_m", f.bed_depth_m, 0.02, 0.5, "m")
        .range_open_low("fidelity.dt_factor", f.dt_factor, 0.0, 0.5, "× T_R")
        .range(
            "fidelity.active_margin_m",
            f.active_margin_m,
            0.0,
            10.0,
            "m",
        )
        .rule(
            !f.metrics.is_empty(),
            "fidelity.metrics",
            "[]".into(),
            "list at least one of forces, inversion, wear, stress",
        );
        c.finish()
    }
}

/// The shipped presets, embedded so a name resolves from any working directory.
pub const EMBEDDED: [(&str, &str); 5] = [
    ("micro", include_str!("../../configs/fidelity/micro.toml")),
    ("tiny", include_str!("../../configs/fidelity/tiny.toml")),
    (
        "screening",
        include_str!("../../configs/fidelity/screening.toml"),
    ),
    (
        "standard",
        include_str!("../../configs/fidelity/standard.toml"),
    ),
    ("paper", include_str!("../../configs/fidelity/paper.toml")),
];

/// A fidelity by file path, by `configs/fidelity/<name>.toml` under the working directory, or by the name of
/// an embedded preset.
pub fn resolve(name_or_path: &str) -> Result<FidelityFile, ConfigError> {
    let p = Path::new(name_or_path);
    if p.extension().is_some() || p.exists() {
        return FidelityFile::load(p);
    }
    let local = Path::new("configs/fidelity").join(format!("{name_or_path}.toml"));
    if local.exists() {
        return FidelityFile::load(&local);
    }
    match EMBEDDED.iter().find(|(n, _)| *n == name_or_path) {
        Some((n, text)) => {
            let origin = Path::new("<embedded>").join(format!("{n}.toml"));
            let f: FidelityFile = super::parse_toml(&origin, text)?;
            f.validate(&origin)?;
            Ok(f)
        }
        None => Err(ConfigError::Invalid {
            file: p.to_path_buf(),
            message: format!(
                "no fidelity preset `{name_or_path}`: give a file or one of {}",
                EMBEDDED.map(|e| e.0).join(", ")
            ),
        }),
    }
}
