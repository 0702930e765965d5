//! The angle-of-repose sweep file (`configs/repose.toml`): scene dimensions, the Γ × lift-speed grid, the
//! paper check and the heap-fit settings. Same conventions as `crate::config`: `deny_unknown_fields`, units
//! in field names, one error naming the file, the field, the value and the allowed range.

use super::heap::HeapFit;
use super::lift::{FillProcedure, LiftSpec};
use crate::config::soil::SoilFile;
use crate::config::validate::Checker;
use crate::config::{load_toml, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[repose]`: the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSection {
    pub name: String,
    /// Soil file, relative to this file's folder; absent = the paper's table (`SoilFile::paper`).
    #[serde(default)]
    pub soil_file: Option<PathBuf>,
    /// Mean particle radius [mm] (coarse graining if above the soil file's 2 mm).
    pub particle_radius_mm: f64,
    /// Half-width of the uniform radius distribution, relative.
    pub radius_spread: f64,
    /// Cylinder inner diameter [mm] (at least 6 particle diameters).
    pub cylinder_diameter_mm: f64,
    /// Cylinder height = fill height [mm].
    pub cylinder_height_mm: f64,
    /// Time step / Rayleigh time.
    pub dt_factor: f64,
    /// RMS speed below which the heap is at rest [m/s].
    pub rest_speed_m_s: f64,
    /// Longest time the heap may take to come to rest after the rim clears it [s].
    pub max_rest_time_s: f64,
    /// Seeds of the fill (each seed is one repetition; the spread over seeds is reported).
    pub seeds: Vec<u64>,
    /// How the cylinder is filled: `"poured"` (default; rained in layer by layer, as a laboratory fills it)
    /// or `"lattice"` (a lattice released at once).
    #[serde(default = "lab_fill")]
    pub fill: FillProcedure,
}

fn lab_fill() -> FillProcedure {
    FillProcedure::Poured
}

/// `[sweep]`: the calibration grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Soil–soil cohesion energy densities Γ [J/m³] (paper: 10 000 … 50 000).
    pub cohesion_energy_density_j_m3: Vec<f64>,
    /// Lift speeds [m/s] (paper: 0.1 … 0.9).
    pub lift_speed_m_s: Vec<f64>,
}

/// `[check]`: where the paper's soil must land.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSection {
    /// The paper's calibrated angle of repose [deg] (Table 3: 28.5°).
    pub paper_angle_deg: f64,
    /// Lift speed of the check [m/s] (the paper does not say which; the quasi-static end is the usual one).
    pub lift_speed_m_s: f64,
}

/// `[fit]`: heap-fit settings (see `repose::heap`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSection {
    pub sectors: usize,
    pub rays_per_sector: usize,
    /// Flank band as fractions of the heap height.
    pub band_low: f64,
    pub band_high: f64,
}

impl Default for FitSection {
    fn default() -> Self {
        Self {
            sectors: 8,
            rays_per_sector: 5,
            band_low: 0.2,
            band_high: 0.8,
        }
    }
}

impl SceneSection {
    /// The soil file it names, relative to `file` (the file that holds this section; absent: the paper's table),
    /// loaded and validated.
    pub fn soil(&self, file: &Path) -> Result<SoilFile, ConfigError> {
        match &self.soil_file {
            None => Ok(SoilFile::paper()),
            Some(p) => SoilFile::load(&file.parent().unwrap_or(Path::new(".")).join(p)),
        }
    }
}

/// A whole repose file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReposeFile {
    pub repose: SceneSection,
    pub sweep: SweepSection,
    pub check: CheckSection,
    #[serde(default)]
    pub fit: FitSection,
}

impl ReposeFile {
    /// Load and validate; also loads and validates the soil file it names.
    pub fn load(path: &Path) -> Result<(ReposeFile, SoilFile), ConfigError> {
        let f: ReposeFile = load_toml(path)?;
        f.validate(path)?;
        let soil = f.repose.soil(path)?;
        Ok((f, soil))
    }

    /// Range checks (the same limits `LiftSpec::validate` enforces, here with file and field names).
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let mut c = Checker::new(path);
        self.repose.check(&mut c, "repose");
        let sw = &self.sweep;
        c.rule(
            (1..=50).contains(&sw.cohesion_energy_density_j_m3.len()),
            "sweep.cohesion_energy_density_j_m3",
            format!("{:?}", sw.cohesion_energy_density_j_m3),
            "list 1 to 50 values",
        )
        .rule(
            (1..=50).contains(&sw.lift_speed_m_s.len()),
            "sweep.lift_speed_m_s",
            format!("{:?}", sw.lift_speed_m_s),
            "list 1 to 50 values",
        );
        for (k, &g) in sw.cohesion_energy_density_j_m3.iter().enumerate() {
            c.range(
                &format!("sweep.cohesion_energy_density_j_m3[{k}]"),
                g,
                0.0,
                1e5,
                "J/m³",
            );
        }
        for (k, &v) in sw.lift_speed_m_s.iter().enumerate() {
            c.range(&format!("sweep.lift_speed_m_s[{k}]"), v, 0.01, 3.0, "m/s");
        }
        c.range(
            "check.paper_angle_deg",
            self.check.paper_angle_deg,
            0.0,
            90.0,
            "°",
        )
        .range(
            "check.lift_speed_m_s",
            self.check.lift_speed_m_s,
            0.01,
            3.0,
            "m/s",
        );
        self.fit.check(&mut c, "fit");
        c.finish()
    }

    /// The lift test of this file at cohesion `gamma` [J/m³], speed `v` [m/s] and seed `seed`.
    pub fn lift_spec(&self, soil: &SoilFile, gamma: f64, v: f64, seed: u64) -> LiftSpec {
        let mut soil = soil.clone();
        soil.soil_soil.cohesion_energy_density_j_m3 = gamma;
        self.repose.lift_spec(&soil, v, seed)
    }

    /// The heap-fit settings for this file (radial step half a mean radius, out to the catch box).
    pub fn heap_fit(&self) -> HeapFit {
        self.fit.heap_fit(&self.repose)
    }
}

impl SceneSection {
    /// Range checks of the `[table]` section into `c` (the limits `LiftSpec::validate` enforces).
    pub fn check(&self, c: &mut Checker, table: &str) {
        let s = self;
        let f = |name: &str| format!("{table}.{name}");
        c.range(
            &f("particle_radius_mm"),
            s.particle_radius_mm,
            0.5,
            20.0,
            "mm",
        )
        .range(&f("radius_spread"), s.radius_spread, 0.0, 0.5, "")
        .range(
            &f("cylinder_diameter_mm"),
            s.cylinder_diameter_mm,
            12.0 * s.particle_radius_mm,
            2000.0,
            "mm (at least 6 particle diameters)",
        )
        .range(
            &f("cylinder_height_mm"),
            s.cylinder_height_mm,
            6.0 * s.particle_radius_mm,
            4.0 * s.cylinder_diameter_mm,
            "mm (3 particle diameters … 4 cylinder diameters)",
        )
        .range(&f("dt_factor"), s.dt_factor, 1e-3, 0.5, "× T_R")
        .range(&f("rest_speed_m_s"), s.rest_speed_m_s, 1e-5, 1.0, "m/s")
        .range(&f("max_rest_time_s"), s.max_rest_time_s, 0.01, 60.0, "s")
        .rule(
            !s.seeds.is_empty() && s.seeds.len() <= 100,
            &f("seeds"),
            format!("{:?}", s.seeds),
            "list 1 to 100 seeds",
        )
        .distinct_seeds(&f("seeds"), &s.seeds, None);
    }

    /// The lift test of this scene on `soil` (its particle radius and spread replaced by the scene's) at
    /// speed `v` [m/s] and seed `seed`.
    pub fn lift_spec(&self, soil: &SoilFile, v: f64, seed: u64) -> LiftSpec {
        let s = self;
        let mut soil = soil.clone();
        soil.particles.radius_mm = s.particle_radius_mm;
        soil.particles.radius_spread = s.radius_spread;
        LiftSpec {
            soil,
            radius_m: s.particle_radius_mm * 1e-3,
            radius_spread: s.radius_spread,
            cylinder_diameter_m: s.cylinder_diameter_mm * 1e-3,
            cylinder_height_m: s.cylinder_height_mm * 1e-3,
            lift_speed_m_s: v,
            dt_factor: s.dt_factor,
            rest_speed_m_s: s.rest_speed_m_s,
            max_rest_time_s: s.max_rest_time_s,
            seed,
            fill: s.fill,
        }
    }
}

impl FitSection {
    /// Range checks of the `[table]` section into `c`.
    pub fn check(&self, c: &mut Checker, table: &str) {
        let f = self;
        c.int_range(&format!("{table}.sectors"), f.sectors as u64, 3, 360)
            .int_range(
                &format!("{table}.rays_per_sector"),
                f.rays_per_sector as u64,
                1,
                100,
            )
            .range(&format!("{table}.band_low"), f.band_low, 0.0, 0.9, "")
            .range(
                &format!("{table}.band_high"),
                f.band_high,
                f.band_low + 0.05,
                1.0,
                "(above band_low + 0.05)",
            );
    }

    /// The heap-fit settings for `scene` (radial step half a mean radius, out to the catch box).
    pub fn heap_fit(&self, scene: &SceneSection) -> HeapFit {
        let r = scene.particle_radius_mm * 1e-3;
        HeapFit {
            sectors: self.sectors,
            rays_per_sector: self.rays_per_sector,
            dr: 0.5 * r,
            r_max: 3.0 * scene.cylinder_diameter_mm * 1e-3,
            band: (self.band_low, self.band_high),
        }
    }
}
