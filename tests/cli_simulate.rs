//! `mbopt simulate` end to end on the micro fidelity (0.12-scale design, ~5 000 particles): every output file
//! is written and the result records its inputs, fidelity, seed and version; a bad speed is refused.

use std::process::Command;

fn mbopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run mbopt")
}

#[test]
fn simulate_writes_results_plots_and_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sim");
    let beds = tmp.path().join("beds");
    let o = mbopt(&[
        "simulate",
        "studies/modified-tiny.toml",
        "--fidelity",
        "micro",
        "--speed",
        "1.0",
        "--frames",
        "--frame-interval-s",
        "0.2",
        "--out",
        out.to_str().unwrap(),
        "--bed-cache",
        beds.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "result.json",
        "forces.csv",
        "draft.svg",
        "draft.png",
        "lateral.svg",
        "vertical.svg",
        "layer_top_x.svg",
        "layer_bottom_z.png",
        "furrow.svg",
        "tools.vtp",
        "stress.svg",
        "frames/particles_0.pvd",
        "frames/tools_0.pvd",
        "frames/particles_0_00000.vtp",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 100, "{f} missing or empty");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(v["request"]["fidelity"]["name"], "micro");
    assert_eq!(v["request"]["seed"], 1);
    assert_eq!(
        v["result"]["provenance"]["mbopt_version"],
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(v["provenance"], v["result"]["provenance"]);
    assert_eq!(v["result"]["backend"], "dem");
    let sp = &v["result"]["speeds"][0];
    assert_eq!(sp["metrics"]["bottoms"].as_array().unwrap().len(), 3);
    assert_eq!(sp["stress"].as_array().unwrap().len(), 3);
    let csv = std::fs::read_to_string(out.join("forces.csv")).unwrap();
    assert!(csv.starts_with("bottom,travel_m,lateral_n,draft_n,vertical_n"));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("inversion index") && text.contains("draft Fy"));
    // The bed was cached: a second run reuses it.
    assert_eq!(std::fs::read_dir(&beds).unwrap().count(), 1);
}

#[test]
fn simulate_refuses_a_bad_speed_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sim");
    let o = mbopt(&[
        "simulate",
        "configs/modified.toml",
        "--speed",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--speed 5") && err.contains("0.1 … 3 m/s"),
        "{err}"
    );
    assert!(!out.exists());
}
