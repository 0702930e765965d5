//! `mbopt reproduce` and `mbopt fidelity`: bad fidelity study files get clear errors; `reproduce` at the
//! micro preset writes the paper-shaped tables, JSON and plot; a one-level fidelity study on the same preset and
//! seed answers entirely from the evaluation cache `reproduce` filled (same numbers), and writes its table, CSV,
//! JSON and plots.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_mbopt"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn study(dir: &Path, levels: &str) -> PathBuf {
    let text = format!(
        "[fidelity_study]\nname = \"t\"\nliterature_design = \"{}\"\nmodified_design = \"{}\"\n\
         speeds_m_s = [1.0]\noutput_dir = \"res\"\n{levels}",
        root().join("studies/literature-tiny.toml").display(),
        root().join("studies/modified-tiny.toml").display()
    );
    let p = dir.join("f.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(dir: &Path, study: &Path) -> std::process::Output {
    Command::new(bin())
        .current_dir(dir)
        .args(["fidelity"])
        .arg(study)
        .args(["--bed-cache", "beds", "--eval-cache", "evals"])
        .output()
        .unwrap()
}

#[test]
fn bad_fidelity_studies_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (levels, want) in [
        ("", "level"),
        (
            "[[level]]\nfidelity = \"nope\"\nseeds = [1]\n",
            "level[0].fidelity",
        ),
        (
            "[[level]]\nfidelity = \"micro\"\nseeds = [1, 1]\n",
            "level[0].seeds",
        ),
        (
            "[[level]]\nfidelity = \"micro\"\nseeds = []\n",
            "level[0].seeds",
        ),
    ] {
        let p = study(dir.path(), levels);
        let out = run(dir.path(), &p);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{levels}: accepted");
        assert!(
            err.contains(want) && err.contains("f.toml"),
            "{levels}: {err}"
        );
        assert!(!dir.path().join("res").exists(), "{levels}: wrote output");
    }
    // Speeds out of range name the field and the range.
    let text = std::fs::read_to_string(study(
        dir.path(),
        "[[level]]\nfidelity = \"micro\"\nseeds = [1]\n",
    ))
    .unwrap()
    .replace("speeds_m_s = [1.0]", "speeds_m_s = [5.0]");
    std::fs::write(dir.path().join("f.toml"), text).unwrap();
    let out = run(dir.path(), &dir.path().join("f.toml"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("fidelity_study.speeds_m_s[0]") && err.contains("0.1"),
        "{err}"
    );
    // A reference that is no level's preset name is refused with the names allowed.
    let text = std::fs::read_to_string(study(
        dir.path(),
        "[[level]]\nfidelity = \"micro\"\nseeds = [1]\n",
    ))
    .unwrap()
    .replace(
        "output_dir = \"res\"",
        "output_dir = \"res\"\nreference = \"tiny\"",
    );
    std::fs::write(dir.path().join("f.toml"), text).unwrap();
    let out = run(dir.path(), &dir.path().join("f.toml"));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("fidelity_study.reference") && err.contains("allowed: micro"),
        "{err}"
    );
    assert!(!dir.path().join("res").exists());
}

#[test]
fn reproduce_then_fidelity_share_the_evaluation_cache() {
    let dir = tempfile::tempdir().unwrap();
    crate::common::micro_bed_cache(&dir.path().join("beds"));
    let rep = Command::new(bin())
        .current_dir(dir.path())
        .args([
            "reproduce",
            "--fidelity",
            "micro",
            "--speed",
            "1.0",
            "--literature",
        ])
        .arg(root().join("studies/literature-tiny.toml"))
        .arg("--modified")
        .arg(root().join("studies/modified-tiny.toml"))
        .args([
            "--out",
            "rep",
            "--bed-cache",
            "beds",
            "--eval-cache",
            "evals",
        ])
        .output()
        .unwrap();
    assert!(
        rep.status.success(),
        "{}",
        String::from_utf8_lossy(&rep.stderr)
    );
    let md = std::fs::read_to_string(dir.path().join("rep/reproduce.md")).unwrap();
    for want in [
        "## Forces on the bottoms",
        "## Mass fractions and inversion index",
        "## Total wear",
        "fidelity `micro`, seed 1",
        "## Cost",
    ] {
        assert!(md.contains(want), "reproduce.md lacks {want:?}:\n{md}");
    }
    for f in ["reproduce.json", "draft_vs_speed.svg", "draft_vs_speed.png"] {
        assert!(dir.path().join("rep").join(f).is_file(), "missing {f}");
    }
    let rj: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("rep/reproduce.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(rj["cached_runs"], 0);
    // A fresh run (on a cached bed): its ploughing is part of the evaluations' wall time.
    let (plough, evals) = (
        rj["ploughing_wall_s"].as_f64().unwrap(),
        rj["evaluations_wall_s"].as_f64().unwrap(),
    );
    assert!(plough > 0.0 && plough < evals, "{plough} s of {evals} s");
    assert_eq!(
        std::fs::read_dir(dir.path().join("evals")).unwrap().count(),
        2
    );

    let p = study(dir.path(), "[[level]]\nfidelity = \"micro\"\nseeds = [1]\n");
    let first = run(dir.path(), &p);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    // Nothing new was computed: both evaluations came from reproduce's cache entries.
    assert_eq!(
        std::fs::read_dir(dir.path().join("evals")).unwrap().count(),
        2
    );
    let res = dir.path().join("res");
    for f in [
        "fidelity.md",
        "fidelity.csv",
        "fidelity.json",
        "metrics_vs_wall_time.svg",
        "metrics_vs_wall_time.png",
        "error_vs_wall_time.svg",
    ] {
        assert!(res.join(f).is_file(), "missing {f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("fidelity.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, design) in rows.iter().zip(["literature", "modified"]) {
        assert_eq!(r["design"], design);
        let d = r["values"]["draft_total_n"].as_f64().unwrap();
        let want = rj[design][1]["speeds"][0]["metrics"]["draft_total_n"]
            .as_f64()
            .unwrap();
        assert_eq!(d, want, "{design}: fidelity and reproduce disagree");
        assert!(d.is_finite() && d > 0.0, "draft {d}");
        assert!(r["values"]["inversion_mean"].as_f64().unwrap().is_finite());
        assert!(r["wall_s"].as_f64().unwrap() > 0.0);
        assert!(r["particle_steps"].as_u64().unwrap() > 0);
    }
    assert_eq!(json["reference_level"], "micro");
    // Rerun: the same rows.
    let second = run(dir.path(), &p);
    assert!(second.status.success());
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("fidelity.json")).unwrap()).unwrap();
    assert_eq!(again["rows"], json["rows"]);
}
