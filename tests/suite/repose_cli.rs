//! `mbopt repose` end to end on a tiny sweep: exit code, the files it writes and what they hold; a bad file
//! exits 1 and writes nothing.

use std::process::Command;

const TINY: &str = r#"
[repose]
name = "tiny"
particle_radius_mm = 5.0
radius_spread = 0.1
cylinder_diameter_mm = 60.0
cylinder_height_mm = 60.0
dt_factor = 0.25
rest_speed_m_s = 0.01
max_rest_time_s = 0.4
seeds = [4]

[sweep]
cohesion_energy_density_j_m3 = [0.0]
lift_speed_m_s = [0.9]

[check]
paper_angle_deg = 28.5
lift_speed_m_s = 0.9
"#;

#[test]
fn tiny_sweep_writes_surface_plot_and_check() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args([
            "repose",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for f in [
        "surface.csv",
        "surface.json",
        "angle_vs_cohesion.svg",
        "angle_vs_cohesion.png",
        "check.json",
        "check.txt",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // Grid Γ = 0 at 0.9 m/s plus the paper's soil (Γ = 30 000) at the check speed: two runs.
    let csv = std::fs::read_to_string(out.join("surface.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("surface.json")).unwrap()).unwrap();
    assert_eq!(
        json["provenance"]["mbopt_version"],
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(json["input"]["repose"]["seeds"][0], 4);
    assert_eq!(json["surface"].as_array().unwrap().len(), 1);
    let check = &json["check"];
    assert_eq!(check["cohesion_energy_density_j_m3"], 30000.0);
    assert_eq!(check["paper_angle_deg"], 28.5);
    let a = check["angle_deg"].as_f64().unwrap();
    let d = check["difference_deg"].as_f64().unwrap();
    assert!((a - 28.5 - d).abs() < 1e-9 && a.is_finite());
    assert!(stdout.contains("paper 28.5°"), "{stdout}");
}

#[test]
fn bad_file_exits_1_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(
        &cfg,
        TINY.replace("lift_speed_m_s = [0.9]", "lift_speed_m_s = [9.0]"),
    )
    .unwrap();
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args([
            "repose",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("sweep.lift_speed_m_s[0]"),
        "{err}"
    );
    assert!(!out.exists());
}
