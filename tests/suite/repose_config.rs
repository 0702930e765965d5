//! The sweep file: the shipped configs load; bad files are refused naming the file, the field, the value
//! and the allowed range.

use mbopt::config::ConfigError;
use mbopt::repose::ReposeFile;
use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn good() -> String {
    std::fs::read_to_string("configs/repose.toml").unwrap()
}

#[test]
fn shipped_configs_load_and_resolve() {
    for f in ["configs/repose.toml", "configs/repose-paper.toml"] {
        let (file, soil) = ReposeFile::load(Path::new(f)).unwrap();
        // The check point is the paper's soil (Table 3: Γ_ss = 30 000 J/m³).
        assert_eq!(soil.soil_soil.cohesion_energy_density_j_m3, 30_000.0, "{f}");
        let spec = file.lift_spec(&soil, 10_000.0, 0.5, 1);
        spec.validate().unwrap();
        assert_eq!(spec.soil.soil_soil.cohesion_energy_density_j_m3, 10_000.0);
        assert_eq!(spec.radius_m, file.repose.particle_radius_mm * 1e-3);
    }
}

#[test]
fn out_of_range_values_name_file_field_value_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "lift_speed_m_s = [0.1, 0.5, 0.9]",
            "lift_speed_m_s = [0.1, 5.0]",
            "sweep.lift_speed_m_s[1]",
            "5",
            "0.01 … 3 m/s",
        ),
        (
            "cohesion_energy_density_j_m3 = [10000.0, 30000.0, 50000.0]",
            "cohesion_energy_density_j_m3 = [-1.0]",
            "sweep.cohesion_energy_density_j_m3[0]",
            "-1",
            "0 … 100000 J/m³",
        ),
        (
            "cylinder_diameter_mm = 80.0",
            "cylinder_diameter_mm = 30.0",
            "repose.cylinder_diameter_mm",
            "30",
            "at least 6 particle diameters",
        ),
        (
            "dt_factor = 0.25",
            "dt_factor = 0.0005",
            "repose.dt_factor",
            "0.0005",
            "0.001 … 0.5",
        ),
        (
            "band_high = 0.8",
            "band_high = 0.1",
            "fit.band_high",
            "0.1",
            "above band_low",
        ),
    ];
    for (from, to, field, value, allowed) in cases {
        let text = good().replace(from, to);
        assert_ne!(text, good(), "pattern {from:?} not in configs/repose.toml");
        let p = write(dir.path(), "bad.toml", &text);
        match ReposeFile::load(&p) {
            Err(e @ ConfigError::Range { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("bad.toml"), "{msg}");
                assert!(msg.contains(&format!("`{field}`")), "{msg}");
                assert!(msg.contains(&format!("= {value} ")), "{msg}");
                assert!(msg.contains(allowed), "{msg}");
            }
            other => panic!("{to}: expected a range error, got {other:?}"),
        }
    }
}

#[test]
fn empty_lists_unknown_fields_and_bad_soil_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "empty.toml",
        &good().replace("lift_speed_m_s = [0.1, 0.5, 0.9]", "lift_speed_m_s = []"),
    );
    let msg = ReposeFile::load(&p).unwrap_err().to_string();
    assert!(
        msg.contains("empty.toml") && msg.contains("sweep.lift_speed_m_s"),
        "{msg}"
    );
    let p = write(
        dir.path(),
        "unknown.toml",
        &good().replace("seeds = [1]", "seeds = [1]\nlift_height_mm = 3.0"),
    );
    let msg = ReposeFile::load(&p).unwrap_err().to_string();
    assert!(
        msg.contains("unknown.toml") && msg.contains("lift_height_mm"),
        "{msg}"
    );
    let p = write(
        dir.path(),
        "nosoil.toml",
        &good().replace(
            "# soil_file = \"soil-paper.toml\"",
            "soil_file = \"missing.toml\"",
        ),
    );
    let msg = ReposeFile::load(&p).unwrap_err().to_string();
    assert!(msg.contains("missing.toml"), "{msg}");
}
