//! `mbopt simulate` end to end on the micro fidelity (0.12-scale design, ~5 000 particles): every output file
//! is written, every picture is a PNG of its expected pixel size, particle frames carry the initial layer
//! and height, the forces are bit-identical on 1 thread and on all cores, and the result records its
//! inputs, fidelity, seed and version; a bad speed is refused.

use mbopt::outputs::pictures::{self, png_size};

use std::process::Command;

fn mbopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run mbopt")
}

#[test]
fn simulate_writes_results_pictures_and_frames() {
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
    // Every picture: both files, the PNG at its size.
    let sizes = [
        ("surface_3d", pictures::surface3d::SIZE),
        ("wear_map", pictures::maps::SIZE),
        ("stress_map", pictures::maps::SIZE),
        ("cross_section", pictures::cross_section::SIZE),
        ("forces", pictures::forces::SIZE),
    ];
    assert_eq!(
        sizes.map(|s| s.0),
        mbopt::outputs::simulate::PICTURES,
        "every picture simulate writes is checked here"
    );
    for (stem, size) in sizes {
        let svg = std::fs::metadata(out.join(format!("{stem}.svg"))).map_or(0, |m| m.len());
        assert!(svg > 1000, "{stem}.svg missing or empty");
        assert_eq!(
            png_size(&out.join(format!("{stem}.png"))),
            Some(size),
            "{stem}.png"
        );
    }
    // Particle frames: initial layer (0 other, 1 top, 2 bottom) and settled height, keyed by tag.
    let frame = mbopt::io::vtk::read_vtp(&out.join("frames/particles_0_00000.vtp")).unwrap();
    let field = |name: &str| {
        frame
            .point_data
            .iter()
            .find(|f| f.name == name)
            .unwrap_or_else(|| panic!("frame lacks {name}"))
            .values
            .clone()
    };
    let (mbopt::io::vtk::Values::I64(layer), mbopt::io::vtk::Values::F64(z0)) =
        (field("initial_layer"), field("initial_z_m"))
    else {
        panic!("initial_layer must be Int64 and initial_z_m Float64");
    };
    assert_eq!(layer.len(), frame.points.len());
    for l in 0..3 {
        assert!(layer.contains(&l), "no particle of initial layer {l}");
    }
    // The first frame is the settled bed: each particle's initial height is its height.
    for (p, z) in frame.points.iter().zip(&z0) {
        assert!((p[2] - z).abs() < 1e-9, "{} vs {z}", p[2]);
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
    // Bit-identical on one thread: the same forces, to the last digit written (frames too: they set
    // where force samples are cut).
    let one = tmp.path().join("sim1");
    let o = mbopt(&[
        "simulate",
        "studies/modified-tiny.toml",
        "--fidelity",
        "micro",
        "--frames",
        "--frame-interval-s",
        "0.2",
        "--threads",
        "1",
        "--out",
        one.to_str().unwrap(),
        "--bed-cache",
        beds.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (
        std::fs::read_to_string(one.join("forces.csv")).unwrap(),
        std::fs::read_to_string(out.join("forces.csv")).unwrap(),
    );
    assert!(a == b, "forces differ between 1 thread and all cores");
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
