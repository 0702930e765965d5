//! `mbopt calibrate` end to end on a tiny scene: the files it writes, a calibration cut short by its budget
//! resumes from the cache without redoing a run, and bad files exit 1 naming the field.

use mbopt::config::soil::SoilFile;
use std::path::Path;
use std::process::Command;

const TINY: &str = r#"
[scene]
name = "tiny"
particle_radius_mm = 5.0
radius_spread = 0.1
cylinder_diameter_mm = 60.0
cylinder_height_mm = 60.0
dt_factor = 0.25
rest_speed_m_s = 0.01
max_rest_time_s = 0.4
seeds = [4, 5]
fill = "poured"

[target]
angle_deg = TARGET
tolerance_deg = 3.0
lift_speed_m_s = 0.9

[[parameter]]
name = "soil_soil.rolling_friction_coefficient"
min = 0.0
max = 0.8

[solver]
max_points = 5
"#;

fn calibrate(cfg: &Path, out: &Path, cache: &Path, extra: &[&str]) -> (bool, String, String) {
    let run = Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args([
            "calibrate",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap();
    (
        run.status.success(),
        String::from_utf8_lossy(&run.stdout).into(),
        String::from_utf8_lossy(&run.stderr).into(),
    )
}

fn report(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap()).unwrap()
}

#[test]
fn a_calibration_cut_short_resumes_from_its_cache_without_repeating_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, TINY.replace("TARGET", "20.0")).unwrap();
    let cache = dir.path().join("cache");
    // "Killed" after two points: a budget of 2.
    let out1 = dir.path().join("out1");
    let (ok, stdout, stderr) = calibrate(&cfg, &out1, &cache, &["--max-points", "2"]);
    assert!(ok, "{stdout}\n{stderr}");
    let r1 = report(&out1);
    assert_eq!(r1["points"], 2);
    assert_eq!(r1["computed_runs"], 4, "2 points × 2 seeds");
    assert_eq!(r1["cached_runs"], 0);
    // The full calibration: the first two points come from the cache, the rest are new.
    let out2 = dir.path().join("out2");
    let (ok, stdout, stderr) = calibrate(&cfg, &out2, &cache, &[]);
    assert!(ok, "{stdout}\n{stderr}");
    let r2 = report(&out2);
    let points = r2["points"].as_u64().unwrap();
    assert!(points >= 2, "{r2}");
    assert_eq!(r2["cached_runs"], 4, "{stdout}");
    assert_eq!(r2["computed_runs"].as_u64().unwrap(), 2 * points - 4);
    let path1: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out1.join("path.json")).unwrap()).unwrap();
    let path2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("path.json")).unwrap()).unwrap();
    let (path1, path2) = (&path1["points"], &path2["points"]);
    for k in 0..2 {
        assert_eq!(path1[k]["params"], path2[k]["params"]);
        assert_eq!(
            path1[k]["angle"], path2[k]["angle"],
            "cached runs give the same angle"
        );
    }
    // Once more: nothing computed.
    let out3 = dir.path().join("out3");
    let (ok, stdout, stderr) = calibrate(&cfg, &out3, &cache, &[]);
    assert!(ok, "{stdout}\n{stderr}");
    let r3 = report(&out3);
    assert_eq!(r3["computed_runs"], 0);
    assert_eq!(r3["points"], r2["points"]);
    for f in [
        "soil-calibrated.toml",
        "path.csv",
        "path.json",
        "angle_vs_parameters.svg",
        "angle_vs_parameters.png",
        "calibration.md",
        "calibration.json",
    ] {
        assert!(out2.join(f).is_file(), "{f} missing");
    }
    // The calibrated soil is a valid soil file holding the fitted value (the rest is the paper's table).
    let soil = SoilFile::load(&out2.join("soil-calibrated.toml")).unwrap();
    let mu_r = r2["fitted"][0]["value"].as_f64().unwrap();
    assert_eq!(soil.soil_soil.rolling_friction_coefficient, mu_r);
    assert!((0.0..=0.8).contains(&mu_r));
    let paper = SoilFile::paper();
    assert_eq!(
        soil.soil_soil.friction_coefficient,
        paper.soil_soil.friction_coefficient
    );
    assert_eq!(soil.particles, paper.particles);
    // One CSV row per run, plus the header.
    let csv = std::fs::read_to_string(out2.join("path.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, 1 + 2 * points, "{csv}");
    let md = std::fs::read_to_string(out2.join("calibration.md")).unwrap();
    assert!(
        md.contains("soil_soil.rolling_friction_coefficient"),
        "{md}"
    );
}

#[test]
fn a_target_beyond_the_range_is_reported_as_out_of_reach() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    // No heap of frictional spheres stands at 75°.
    std::fs::write(&cfg, TINY.replace("TARGET", "75.0")).unwrap();
    let out = dir.path().join("out");
    let (ok, stdout, stderr) = calibrate(&cfg, &out, &dir.path().join("cache"), &[]);
    assert!(!ok, "{stdout}");
    assert!(stderr.contains("out of reach"), "{stderr}");
    assert_eq!(report(&out)["outcome"], "out_of_reach");
    assert_eq!(report(&out)["points"], 2, "only the ends are measured");
}

#[test]
fn bad_files_exit_1_naming_the_field_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    let good = TINY.replace("TARGET", "20.0");
    for (bad, field) in [
        (good.replace("max = 0.8", "max = 1.5"), "parameter[0].max"),
        (good.replace("min = 0.0", "min = 0.9"), "parameter[0].max"),
        (good.replace("seeds = [4, 5]", "seeds = [4]"), "scene.seeds"),
        (
            good.replace("tolerance_deg = 3.0", "tolerance_deg = 0.0"),
            "target.tolerance_deg",
        ),
        (
            good.replace("max_points = 5", "max_points = 1"),
            "solver.max_points",
        ),
        (
            good.replace("soil_soil.rolling_friction_coefficient", "soil_soil.colour"),
            "name",
        ),
    ] {
        let cfg = dir.path().join("bad.toml");
        std::fs::write(&cfg, bad).unwrap();
        let out = dir.path().join("out");
        let t = std::time::Instant::now();
        let (ok, _, stderr) = calibrate(&cfg, &out, &dir.path().join("cache"), &[]);
        assert!(!ok);
        assert!(
            stderr.contains(field) && stderr.contains("bad.toml"),
            "{field}: {stderr}"
        );
        assert!(!out.join("calibration.json").exists());
        assert!(t.elapsed().as_secs_f64() < 5.0, "checked before any run");
    }
}
