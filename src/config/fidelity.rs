//! Fidelity presets: how much physics a run buys (docs/design.md §7). The schema is final; the preset values in
//! `configs/fidelity/` are measured against the finest level by `mbopt fidelity`.

use super::validate::Checker;
use super::{load_toml, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Metrics a preset computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    Forces,
    Inversion,
    Wear,
    Stress,
}

/// `[fidelity]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// Time step as a fraction of the Rayleigh time T_R of the smallest particle, (0, 0.4] (the engine's limit).
    pub dt_factor: f64,
    /// Particles farther than this from every tool are held at rest [m]; 0 = everything moves.
    pub active_margin_m: f64,
    /// Metrics computed at this fidelity.
    pub metrics: Vec<Metric>,
    /// The inversion index's region boundaries (`[fidelity.inversion]`: `layer_interface`,
    /// `traced_fraction`); omitted = the paper's reading (halves of the slice, the inner half of each layer
    /// traced). `traced_fraction = 1` traces the whole of each layer: about twice the tracers, not the paper's
    /// choice (docs/design.md §5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<crate::pipeline::schema::InversionRegionsSchema>")]
    pub inversion: Option<crate::metrics::inversion::InversionRegions>,
    /// When soil at rest behind the last bottom freezes (`[fidelity.freeze]`: `enabled`, `margin_m`,
    /// `rest_speed_m_s`, `rest_time_s`); omitted = the measured defaults (docs/design.md §4.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeze: Option<crate::scene::soil_window::FreezeRule>,
    /// Soil Young's modulus at this fidelity [Pa], replacing the soil file's (the standard DEM speed lever:
    /// dt ∝ 1/√E; Lommen et al. 2014); omitted = the soil file's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_pa: Option<f64>,
    /// Prepare the bed from one settled tile of at most this length repeated along travel, every second copy
    /// mirrored (docs/design.md §4.1) [m]; omitted = the bed settles in one piece.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed_tile_length_m: Option<f64>,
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
        .range_open_low(
            "fidelity.dt_factor",
            f.dt_factor,
            0.0,
            crate::dem::StabilityLimits::default().max_rayleigh_fraction,
            "× T_R (the engine's stable limit)",
        )
        .range(
            "fidelity.active_margin_m",
            f.active_margin_m,
            0.0,
            10.0,
            "m",
        )
        .rule(
            f.inversion
                .as_ref()
                .is_none_or(|r| r.layer_interface > 0.0 && r.layer_interface < 1.0),
            "fidelity.inversion.layer_interface",
            format!("{:?}", f.inversion.as_ref().map(|r| r.layer_interface)),
            "allowed: greater than 0 and less than 1 (fraction of the working depth)",
        )
        .rule(
            f.inversion
                .as_ref()
                .is_none_or(|r| r.traced_fraction > 0.0 && r.traced_fraction <= 1.0),
            "fidelity.inversion.traced_fraction",
            format!("{:?}", f.inversion.as_ref().map(|r| r.traced_fraction)),
            "allowed: greater than 0, at most 1 (fraction of each layer traced)",
        )
        .rule(
            f.youngs_modulus_pa
                .is_none_or(|e| e.is_finite() && (1e5..=1e11).contains(&e)),
            "fidelity.youngs_modulus_pa",
            format!("{:?}", f.youngs_modulus_pa),
            "allowed: 1e5 … 1e11 Pa",
        );
        let tile_radii = crate::scene::bed_tiling::MIN_TILE_RADII;
        let least_tile = tile_radii * f.particle_radius_mm * 1e-3;
        c.rule(
            f.bed_tile_length_m
                .is_none_or(|t| t.is_finite() && t >= least_tile && t <= f.bed_length_m),
            "fidelity.bed_tile_length_m",
            format!("{:?}", f.bed_tile_length_m),
            &format!(
                "allowed: {tile_radii} particle radii ({least_tile} m) … fidelity.bed_length_m ({} m)",
                f.bed_length_m
            ),
        );
        if let Some(r) = &f.freeze {
            check_freeze(&mut c, "fidelity.freeze", r);
        }
        c.rule(
            !f.metrics.is_empty(),
            "fidelity.metrics",
            "[]".into(),
            "list at least one of forces, inversion, wear, stress",
        );
        c.finish()?;
        check_bed_memory(
            f.bed_length_m,
            f.bed_width_m,
            f.bed_depth_m,
            f.particle_radius_mm * 1e-3,
            &MemoryLimit::machine(),
        )
        .map(drop)
        .map_err(|message| ConfigError::Invalid {
            file: path.to_path_buf(),
            message,
        })
    }
}

/// Solid volume of the bed preparation's lattice fill over the bed volume: more than a random close packing
/// (0.64) holds, so the trimmed bed reaches its full depth.
pub const BED_FILL_FRACTION: f64 = 0.68;

/// Peak resident memory of bed preparation per lattice particle [bytes]: both settling simulations (the fill,
/// then the trimmed bed, alive together), their neighbour lists and contact histories, the lattice and the
/// snapshots. Measured with `cargo run --example bed_memory` (peak resident set, VmHWM): monodisperse R = 5 mm
/// beds of 8 904 and 32 648 lattice particles (`-- 5 0.6 0.25 0.04`, `-- 5 0.6 0.5 0.08`) peaked at 21.1 and
/// 66.7 MB, 1 965 B per added lattice particle, 2 142 B per particle with the process's own 2.5 MB; rounded up.
pub const BED_BYTES_PER_PARTICLE: f64 = 2200.0;

/// Memory limit when `/proc/meminfo` cannot be read [bytes].
pub const FALLBACK_MEMORY_BYTES: u64 = 16_000_000_000;

/// Estimated peak memory of preparing a bed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedMemory {
    /// Particles of the lattice fill (the most the preparation holds).
    pub particles: f64,
    pub bytes: f64,
}

/// The memory a bed preparation may use, and where that figure comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryLimit {
    pub bytes: u64,
    pub source: String,
}

impl MemoryLimit {
    /// This machine's total memory (`MemTotal` of `/proc/meminfo`), or [`FALLBACK_MEMORY_BYTES`] where that
    /// cannot be read.
    pub fn machine() -> MemoryLimit {
        let total = std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|t| mem_total_bytes(&t));
        match total {
            Some(bytes) => MemoryLimit {
                bytes,
                source: "this machine's memory (MemTotal)".into(),
            },
            None => MemoryLimit {
                bytes: FALLBACK_MEMORY_BYTES,
                source: "the fixed cap used where /proc/meminfo is unreadable".into(),
            },
        }
    }
}

/// `MemTotal` of a `/proc/meminfo` text [bytes] (the file's "kB" are KiB).
fn mem_total_bytes(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line
        .trim_start_matches("MemTotal:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib * 1024)
}

/// Peak memory of preparing a `length × width × depth` m bed of radius-`radius_m` spheres, before anything
/// is allocated: the lattice holds [`BED_FILL_FRACTION`] of the bed volume in spheres, rounded up to whole
/// layers of pitch 2.2 R (at most one layer more), at [`BED_BYTES_PER_PARTICLE`]. Monodisperse: a radius
/// spread only lowers the count (larger mean volume, wider pitch).
pub fn bed_memory(length_m: f64, width_m: f64, depth_m: f64, radius_m: f64) -> BedMemory {
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3);
    let pitch = 2.2 * radius_m;
    let particles = BED_FILL_FRACTION * length_m * width_m * depth_m / sphere
        + (length_m / pitch) * (width_m / pitch);
    BedMemory {
        particles,
        bytes: particles * BED_BYTES_PER_PARTICLE,
    }
}

/// The estimate of [`bed_memory`], or why the bed is refused: it needs more than `limit`.
pub fn check_bed_memory(
    length_m: f64,
    width_m: f64,
    depth_m: f64,
    radius_m: f64,
    limit: &MemoryLimit,
) -> Result<BedMemory, String> {
    let m = bed_memory(length_m, width_m, depth_m, radius_m);
    if m.bytes <= limit.bytes as f64 {
        return Ok(m);
    }
    Err(format!(
        "a bed of fidelity.bed_length_m × fidelity.bed_width_m × fidelity.bed_depth_m = {length_m} × {width_m} \
         × {depth_m} m with fidelity.particle_radius_mm = {} needs ≈ {:.3e} particles and ≈ {:.1} GB to \
         prepare ({BED_BYTES_PER_PARTICLE} B per particle), more than the {:.1} GB of {}; use a smaller \
         bed or larger particles (memory grows with the bed volume / radius³)",
        radius_m * 1e3,
        m.particles,
        m.bytes / 1e9,
        limit.bytes as f64 / 1e9,
        limit.source
    ))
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

/// A freezing rule's first field out of range, named under `prefix` (`fidelity.freeze`, `layout.freeze`).
pub fn check_freeze(c: &mut Checker, prefix: &str, rule: &crate::scene::soil_window::FreezeRule) {
    if let Some((field, value, allowed)) = rule.invalid_field() {
        c.rule(
            false,
            &format!("{prefix}.{field}"),
            format!("{value}"),
            &format!("allowed: {allowed}"),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bed_memory_is_the_lattice_count_times_the_measured_bytes() {
        // 1 × 0.5 × 0.1 m of R = 5 mm: 0.68 × 0.05 m³ / 5.236e-7 m³ = 64 935 spheres, plus one layer of
        // (1 / 0.011) × (0.5 / 0.011) = 4 132.
        let m = bed_memory(1.0, 0.5, 0.1, 0.005);
        assert!((m.particles - 69_067.0).abs() < 1.0, "{m:?}");
        assert_eq!(m.bytes, m.particles * BED_BYTES_PER_PARTICLE);
        // ∝ volume / R³ (the layer term ∝ area / R²).
        let fine = bed_memory(1.0, 0.5, 0.1, 0.0025);
        assert!((fine.particles / m.particles - 8.0).abs() < 0.5);
        let limit = MemoryLimit {
            bytes: 24_000_000_000,
            source: "a 24 GB test machine".into(),
        };
        assert_eq!(check_bed_memory(1.0, 0.5, 0.1, 0.005, &limit), Ok(m));
        // Within every range, far beyond any machine: 10 × 2 × 0.5 m of 0.5 mm spheres, 1.3e10 particles.
        let e = check_bed_memory(10.0, 2.0, 0.5, 0.0005, &limit).unwrap_err();
        for part in [
            "fidelity.bed_length_m",
            "fidelity.bed_width_m",
            "fidelity.bed_depth_m",
            "fidelity.particle_radius_mm = 0.5",
            "1.300e10 particles",
            "GB",
            "24.0 GB of a 24 GB test machine",
        ] {
            assert!(e.contains(part), "`{part}` missing: {e}");
        }
    }

    /// The freezing rule, the Young's modulus override and the bed tile are optional; out-of-range values
    /// are refused with the field and its range.
    #[test]
    fn freezing_and_stiffness_are_optional_and_checked() {
        let tiny = resolve("tiny").unwrap();
        assert_eq!(
            (
                tiny.fidelity.freeze.clone(),
                tiny.fidelity.youngs_modulus_pa
            ),
            (None, None)
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.toml");
        let text = toml::to_string(&tiny).unwrap();
        let (head, rest) = text.split_once("[fidelity]\n").unwrap();
        for (extra, field) in [
            ("youngs_modulus_pa = 1e7\n", None),
            (
                "youngs_modulus_pa = 10.0\n",
                Some("fidelity.youngs_modulus_pa"),
            ),
            ("bed_tile_length_m = 0.35\n", None),
            (
                "bed_tile_length_m = 0.01\n",
                Some("fidelity.bed_tile_length_m"),
            ),
            (
                "bed_tile_length_m = 50.0\n",
                Some("fidelity.bed_tile_length_m"),
            ),
            ("[fidelity.freeze]\nenabled = false\n", None),
            (
                "[fidelity.freeze]\nrest_speed_m_s = 0.0\n",
                Some("fidelity.freeze.rest_speed_m_s"),
            ),
            (
                "[fidelity.freeze]\nmargin_m = -0.1\n",
                Some("fidelity.freeze.margin_m"),
            ),
            (
                "[fidelity.freeze]\nrest_time_s = 20.0\n",
                Some("fidelity.freeze.rest_time_s"),
            ),
        ] {
            let body = if extra.starts_with('[') {
                format!("{head}[fidelity]\n{rest}\n{extra}")
            } else {
                format!("{head}[fidelity]\n{extra}{rest}")
            };
            std::fs::write(&p, body).unwrap();
            match (FidelityFile::load(&p), field) {
                (Ok(_), None) => {}
                (Err(e), Some(f)) => {
                    let e = e.to_string();
                    assert!(e.contains(f) && e.contains("allowed"), "{extra}: {e}");
                }
                (r, f) => panic!(
                    "{extra}: {:?} (expected an error naming {f:?})",
                    r.map(drop)
                ),
            }
        }
    }

    /// A time step the engine would refuse at run time (above 0.4 T_R of the smallest particle) is refused
    /// by the preset check already, with the field and its range.
    #[test]
    fn time_steps_beyond_the_engine_limit_are_refused_by_the_check() {
        let text = toml::to_string(&resolve("tiny").unwrap()).unwrap();
        assert!(text.contains("dt_factor = 0.2\n"), "{text}");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.toml");
        for (factor, ok) in [
            ("0.4", true),
            ("0.45", false),
            ("0.5", false),
            ("0.0", false),
        ] {
            std::fs::write(
                &p,
                text.replace("dt_factor = 0.2\n", &format!("dt_factor = {factor}\n")),
            )
            .unwrap();
            match FidelityFile::load(&p) {
                Ok(_) => assert!(ok, "dt_factor {factor} accepted"),
                Err(e) => {
                    let e = e.to_string();
                    assert!(!ok, "dt_factor {factor} refused: {e}");
                    assert!(
                        e.contains("fidelity.dt_factor") && e.contains("at most 0.4"),
                        "{e}"
                    );
                }
            }
        }
    }

    /// The inversion regions are optional (omitted: the paper's reading, and the request key of a preset
    /// does not change); out-of-range boundaries are refused with the field.
    #[test]
    fn inversion_regions_are_optional_and_checked() {
        let tiny = resolve("tiny").unwrap();
        assert_eq!(tiny.fidelity.inversion, None);
        assert!(!serde_json::to_string(&tiny.fidelity)
            .unwrap()
            .contains("\"inversion\":"));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.toml");
        let text = toml::to_string(&tiny).unwrap();
        for (frac, ok) in [(1.0, true), (0.5, true), (0.0, false), (1.5, false)] {
            std::fs::write(
                &p,
                format!("{text}\n[fidelity.inversion]\ntraced_fraction = {frac}\n"),
            )
            .unwrap();
            match FidelityFile::load(&p) {
                Ok(f) => {
                    assert!(ok, "{frac} accepted");
                    assert_eq!(f.fidelity.inversion.unwrap().traced_fraction, frac);
                }
                Err(e) => {
                    assert!(!ok, "{frac} refused: {e}");
                    assert!(
                        e.to_string().contains("fidelity.inversion.traced_fraction"),
                        "{e}"
                    );
                }
            }
        }
    }

    #[test]
    fn mem_total_is_read_in_kib() {
        let text = "MemTotal:       24683536 kB\nMemFree:         1000 kB\n";
        assert_eq!(mem_total_bytes(text), Some(24_683_536 * 1024));
        assert_eq!(mem_total_bytes("MemFree: 1 kB\n"), None);
        assert!(MemoryLimit::machine().bytes > 0);
    }
}
