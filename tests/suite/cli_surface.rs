//! The binary on the shipped configs and on bad input (issue 2, item 7).

use std::path::Path;
use std::process::Command;

fn mbopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run mbopt")
}

fn summary_area(dir: &Path) -> f64 {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["area_mesh_cm2"].as_f64().unwrap()
}

#[test]
fn surface_writes_every_output_for_the_shipped_designs() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, paper_cm2) in [("literature", 101.859), ("modified", 108.568)] {
        let out = tmp.path().join(name);
        let o = mbopt(&[
            "surface",
            &format!("configs/{name}.toml"),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for f in [
            format!("{name}.stl"),
            format!("{name}.obj"),
            format!("{name}.vtp"),
            "profile.svg".into(),
            "profile.png".into(),
            "surface_3d.svg".into(),
            "surface_3d.png".into(),
            "summary.json".into(),
        ] {
            let len = std::fs::metadata(out.join(&f))
                .map(|m| m.len())
                .unwrap_or(0);
            assert!(len > 100, "{f} missing or empty");
        }
        assert_eq!(
            mbopt::outputs::pictures::png_size(&out.join("surface_3d.png")),
            Some(mbopt::outputs::pictures::surface3d::SIZE)
        );
        let a = summary_area(&out);
        assert!(
            (a / paper_cm2 - 1.0).abs() < 0.02,
            "{name}: {a} cm² vs paper {paper_cm2}"
        );
        let svg = std::fs::read_to_string(out.join("profile.svg")).unwrap();
        let texts: Vec<String> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| {
                Some(
                    t.split_once('>')?
                        .1
                        .split("</text>")
                        .next()?
                        .trim()
                        .to_string(),
                )
            })
            .collect();
        for label in ["O", "A", "C", "E", "P", "Q", "soil slice OPQR"] {
            assert!(
                texts.iter().any(|t| t == label),
                "profile plot lacks {label}: {texts:?}"
            );
        }
        assert!(
            texts.iter().any(|t| t.contains('B')) && texts.iter().any(|t| t.contains("B1")),
            "profile plot lacks B / B1: {texts:?}"
        );
        let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(
            json.contains("\"gamma0_deg\": 30.0")
                && json.contains("\"provenance\"")
                && json.contains("git_commit")
        );
    }
}

/// Every `.toml` under `dir` (relative to the crate root), recursively, sorted.
fn tomls(dir: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join(dir)];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p.display().to_string());
            }
        }
    }
    out.sort();
    out
}

/// Every shipped design, soil, fidelity, study and repose file under `configs/` and `studies/` passes
/// `mbopt check`, so no shipped file drifts out of the schema or its ranges.
#[test]
fn check_accepts_every_shipped_config() {
    let files: Vec<String> = ["configs", "studies"]
        .iter()
        .flat_map(|d| tomls(d))
        .collect();
    assert!(files.len() >= 20, "{files:?}");
    for f in &files {
        let o = mbopt(&["check", f]);
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains(": ok"), "{f}");
    }
}

#[test]
fn bad_files_are_refused_clearly_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: &[(&str, &[&str])] = &[
        (
            "tests/bad/unknown_field.toml",
            &["line 14", "unknown field `colour`"],
        ),
        ("tests/bad/wrong_type.toml", &["line 9", "invalid type"]),
        ("tests/bad/syntax.toml", &["line 4", "column 8"]),
        (
            "tests/bad/out_of_range.toml",
            &["design.gamma0_deg", "70", "15 … 50 deg"],
        ),
        (
            "tests/bad/theta_sum.toml",
            &["design.dtheta_deg", "below 90°"],
        ),
        (
            "tests/bad/unconstructible.toml",
            &["not constructible", "ellipse leaves the surface"],
        ),
        ("tests/bad/missing.toml", &["cannot read"]),
    ];
    for (file, needles) in cases {
        let out = tmp.path().join("out");
        let o = mbopt(&["surface", file, "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{file}: {err}");
        assert!(
            err.contains(file),
            "{file}: error does not name the file: {err}"
        );
        for n in *needles {
            assert!(err.contains(n), "{file}: error lacks `{n}`: {err}");
        }
        assert!(!out.exists(), "{file}: output written despite the error");
    }
    let o = mbopt(&["check", "tests/bad/soil_restitution.toml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("soil_soil.restitution") && err.contains("0.05 … 1")
    );
}

/// STL/OBJ at full scale in millimetres: the mesh is the model mesh × 1000 / scale.
#[test]
fn surface_exports_full_scale_millimetres_on_request() {
    let tmp = tempfile::tempdir().unwrap();
    let extent = |dir: &Path, args: &[&str]| -> f64 {
        let mut all = vec![
            "surface",
            "configs/modified.toml",
            "--out",
            dir.to_str().unwrap(),
        ];
        all.extend_from_slice(args);
        let o = mbopt(&all);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stl =
            stl_io::read_stl(&mut std::fs::File::open(dir.join("modified.stl")).unwrap()).unwrap();
        let xs = stl.vertices.iter().map(|v| v.0[0] as f64);
        xs.clone().fold(f64::MIN, f64::max) - xs.fold(f64::MAX, f64::min)
    };
    let model_m = extent(&tmp.path().join("m"), &[]);
    let full_mm = extent(&tmp.path().join("mm"), &["--units", "mm", "--full-scale"]);
    // configs/modified.toml: scale 0.25.
    assert!(
        (full_mm / (model_m * 1e3 / 0.25) - 1.0).abs() < 1e-5,
        "{model_m} m vs {full_mm} mm"
    );
    let obj = std::fs::read_to_string(tmp.path().join("mm/modified.obj")).unwrap();
    assert!(obj
        .lines()
        .next()
        .unwrap()
        .contains("millimetres, full scale"));
    // The VTP for ParaView stays in metres at model scale.
    assert_eq!(
        std::fs::read(tmp.path().join("m/modified.vtp"))
            .unwrap()
            .len(),
        std::fs::read(tmp.path().join("mm/modified.vtp"))
            .unwrap()
            .len()
    );
}
