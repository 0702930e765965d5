//! An evaluation request: everything that determines an evaluation's result (the evaluation contract's
//! input; `mbopt eval` reads it as JSON, the studies build it from their files).

use crate::config::design::DesignFile;
use crate::config::fidelity::{self, FidelityFile, FidelitySection};
use crate::config::soil::{load_or_paper, SoilFile};
use crate::config::validate::Checker;
use crate::fea::{FeaOptions, ShellMaterial};
use crate::scene::bed::{BedSpec, BED_ALGORITHM};
use crate::scene::plough::Layout;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything that determines an evaluation's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EvalRequest {
    pub design: DesignFile,
    pub soil: SoilFile,
    pub fidelity: FidelitySection,
    pub speeds_m_s: Vec<f64>,
    /// Seed of the bed (common random numbers: every design of a study shares it).
    pub seed: u64,
    /// Scene layout at model scale; `None` = `default_layout(design scale, fidelity)`.
    #[serde(default)]
    #[schemars(with = "Option<super::schema::LayoutSchema>")]
    pub layout: Option<Layout>,
    /// Stress model options; `None` = [`EvalRequest::stress_options`]: 2 mm plate, frog mount, the soil file's
    /// tool steel.
    #[serde(default)]
    pub stress: Option<FeaOptions>,
}

/// Allowed travel speeds [m/s] (as in study files).
pub const SPEED_RANGE_M_S: (f64, f64) = (0.1, 3.0);

impl EvalRequest {
    /// The request of a design file ploughed at `speeds` with a fidelity preset name or file and a soil file
    /// (`None`: the paper's table) on the bed of `seed`.
    pub fn from_files(
        design: &Path,
        speeds: &[f64],
        fidelity_name: &str,
        soil: Option<&Path>,
        seed: u64,
    ) -> Result<EvalRequest> {
        let (lo, hi) = SPEED_RANGE_M_S;
        for v in speeds {
            if !(lo..=hi).contains(v) {
                anyhow::bail!("--speed {v} m/s is out of range; allowed: {lo} … {hi} m/s");
            }
        }
        Ok(EvalRequest {
            design: DesignFile::load(design)?,
            soil: load_or_paper(soil)?,
            fidelity: fidelity::resolve(fidelity_name)?.fidelity,
            speeds_m_s: speeds.to_vec(),
            seed,
            layout: None,
            stress: None,
        }
        .with_tool_plate())
    }

    /// Reads and validates a request file (JSON, `super::request_file`: soil and fidelity inline, by
    /// preset name or by path); errors name the file and the field.
    pub fn load(path: &Path) -> Result<EvalRequest> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        super::request_file::parse_request(&text, path)
    }

    /// The checks of the design, soil and fidelity files, and the speeds; `path` names the file in errors.
    pub fn validate(&self, path: &Path) -> Result<()> {
        DesignFile::validate(&self.design, path)?;
        self.soil.validate(path)?;
        FidelityFile {
            fidelity: self.fidelity.clone(),
        }
        .validate(path)?;
        let mut c = Checker::new(path);
        c.rule(
            !self.speeds_m_s.is_empty(),
            "speeds_m_s",
            "[]".into(),
            "list at least one speed",
        );
        let (lo, hi) = SPEED_RANGE_M_S;
        for (i, v) in self.speeds_m_s.iter().enumerate() {
            c.range(&format!("speeds_m_s[{i}]"), *v, lo, hi, "m/s");
        }
        if let Some(l) = &self.layout {
            check_layout(&mut c, l);
        }
        if let Some(o) = &self.stress {
            check_stress(&mut c, o);
        }
        c.finish()?;
        Ok(())
    }

    /// The same request at one speed (the unit the evaluation cache stores).
    pub fn at_speed(&self, v: f64) -> EvalRequest {
        EvalRequest {
            speeds_m_s: vec![v],
            ..self.clone()
        }
    }

    /// The bed this request ploughs.
    pub fn bed_spec(&self) -> BedSpec {
        let f = &self.fidelity;
        BedSpec {
            length_m: f.bed_length_m,
            width_m: f.bed_width_m,
            depth_m: f.bed_depth_m,
            radius_m: f.particle_radius_mm * 1e-3,
            radius_spread: self.soil.particles.radius_spread,
            seed: self.seed,
            dt_factor: f.dt_factor,
            soil: self.soil_at_fidelity(),
            algorithm: BED_ALGORITHM,
            tile_length_m: f.bed_tile_length_m,
        }
    }

    /// The soil as this fidelity simulates it: the soil file's, with the fidelity's Young's modulus when it
    /// sets one (dt ∝ 1/√E, docs/design.md §7).
    pub fn soil_at_fidelity(&self) -> crate::config::soil::SoilFile {
        let mut soil = self.soil.clone();
        if let Some(e) = self.fidelity.youngs_modulus_pa {
            soil.particles.youngs_modulus_pa = e;
        }
        soil
    }

    /// The stress model's options: the request's, else the defaults (2 mm plate, frog mount) with the plate
    /// material of the soil file's `[tool]` (E, ν, yield strength), the steel the DEM ploughs with.
    pub fn stress_options(&self) -> FeaOptions {
        self.stress.clone().unwrap_or_else(|| {
            let t = &self.soil.tool;
            FeaOptions {
                material: ShellMaterial {
                    youngs_pa: t.youngs_modulus_pa,
                    poisson: t.poisson_ratio,
                    yield_pa: t.yield_strength_pa,
                },
                ..FeaOptions::default()
            }
        })
    }

    /// The request with its stress model written out when the soil file's tool steel is not the stress
    /// model's default steel. Such a request then has a key of its own, so an evaluation made while the plate
    /// was always the default steel is never served for it; a request on the default steel keeps its key and
    /// its result bits. Every constructor of a request applies it.
    pub fn with_tool_plate(mut self) -> Self {
        if self.stress.is_none() {
            let o = self.stress_options();
            if o != FeaOptions::default() {
                self.stress = Some(o);
            }
        }
        self
    }

    /// The scene layout: the request's, else [`default_layout`].
    pub fn layout(&self) -> Layout {
        self.layout
            .clone()
            .unwrap_or_else(|| default_layout(self.design.design.scale, &self.fidelity))
    }
}

/// A request's own scene layout: every field in its range, before anything runs (the bottoms' clearance from
/// the walls and the floor is checked against the bed when the scene is placed).
fn check_layout(c: &mut Checker, l: &Layout) {
    c.range_open_low("layout.setback_m", l.setback_m, 0.0, 2.0, "m")
        .range("layout.start_gap_m", l.start_gap_m, 0.0, 1.0, "m")
        .range("layout.end_clearance_m", l.end_clearance_m, 0.0, 1.0, "m")
        .range("layout.active_margin_m", l.active_margin_m, 0.0, 10.0, "m")
        .rule(
            (1..=1_000_000).contains(&l.sample_steps),
            "layout.sample_steps",
            l.sample_steps.to_string(),
            "allowed: 1 … 1000000 steps",
        );
    if let Some(x) = l.left_landside_x_m {
        c.range("layout.left_landside_x_m", x, -2.0, 2.0, "m");
    }
    fidelity::check_freeze(c, "layout.freeze", &l.freeze);
}

/// A request's own stress model, checked before the DEM runs (the soil file's tool steel has the same
/// ranges; support node indices are checked against the mesh when the model is built).
fn check_stress(c: &mut Checker, o: &FeaOptions) {
    let (m, s) = (&o.material, &o.section);
    c.range("stress.material.youngs_pa", m.youngs_pa, 1e6, 1e12, "Pa")
        .range("stress.material.poisson", m.poisson, 0.0, 0.49, "")
        .range("stress.material.yield_pa", m.yield_pa, 1e6, 1e10, "Pa")
        .range_open_low("stress.section.thickness_m", s.thickness_m, 0.0, 0.1, "m")
        .range_open_low(
            "stress.section.drilling_factor",
            s.drilling_factor,
            0.0,
            1.0,
            "",
        )
        .range("stress.mount_margin_m", o.mount_margin_m, 0.0, 0.1, "m");
}

/// The layout defaults for a design at model `scale` (setback 0.64 × scale: 0.16 m at 1/4 scale) with the
/// fidelity's active margin and freezing rule.
pub fn default_layout(scale: f64, fidelity: &FidelitySection) -> Layout {
    Layout {
        setback_m: 0.64 * scale,
        active_margin_m: fidelity.active_margin_m,
        freeze: fidelity.freeze.clone().unwrap_or_default(),
        ..Layout::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request() -> EvalRequest {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        EvalRequest::from_files(&root.join("configs/modified.toml"), &[1.0], "tiny", None, 1)
            .unwrap()
    }

    /// The plate is the soil file's tool steel unless the request sets the stress model itself; the paper's
    /// table gives the stress model's own defaults to the bit, so results made before this rule are unchanged.
    #[test]
    fn the_plate_material_is_the_soil_files_tool_steel() {
        let mut req = request();
        assert_eq!(req.stress_options(), FeaOptions::default());
        assert_eq!(req.stress, None);
        req.soil.tool.youngs_modulus_pa = 200e9;
        req.soil.tool.poisson_ratio = 0.29;
        req.soil.tool.yield_strength_pa = 355e6;
        let o = req.stress_options();
        assert_eq!(
            o.material,
            ShellMaterial {
                youngs_pa: 200e9,
                poisson: 0.29,
                yield_pa: 355e6
            }
        );
        assert_eq!(o.section, FeaOptions::default().section);
        // Written out, so the request's key differs from the same request before the plate followed the tool.
        let key = |r: &EvalRequest| crate::store::canonical::request_key(r).unwrap();
        let written = req.clone().with_tool_plate();
        assert_eq!(written.stress, Some(o.clone()));
        assert_ne!(key(&written), key(&req));
        assert_eq!(written.stress_options(), o);
        let own = FeaOptions {
            mount_margin_m: 0.01,
            ..FeaOptions::default()
        };
        req.stress = Some(own.clone());
        assert_eq!(req.stress_options(), own);
    }
}
