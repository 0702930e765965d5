//! `mbopt eval` on a real ploughing evaluation (the only DEM run of the search tests: micro fidelity, the
//! 1/8-scale modified design, one speed; ≈ 1–2 min on 2 cores in the dev profile): the result records its
//! request, key and version, and its metrics are physically sane.

use mbopt::config::design::DesignFile;
use mbopt::config::fidelity::FidelityFile;
use mbopt::config::soil::SoilFile;
use mbopt::pipeline::EvalRequest;
use mbopt::store::canonical::request_key as cache_key;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn eval_runs_one_real_evaluation_and_records_its_inputs() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let req = EvalRequest {
        design: DesignFile::load(&root.join("studies/modified-tiny.toml")).unwrap(),
        soil: SoilFile::load(&root.join("configs/soil-paper.toml")).unwrap(),
        fidelity: FidelityFile::load(&root.join("configs/fidelity/micro.toml"))
            .unwrap()
            .fidelity,
        speeds_m_s: vec![1.0],
        seed: 1,
        layout: None,
        stress: None,
    };
    let dir = tempfile::tempdir().unwrap();
    let rp = dir.path().join("req.json");
    std::fs::write(&rp, serde_json::to_string_pretty(&req).unwrap()).unwrap();
    let out = dir.path().join("res.json");
    let o = Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(["eval", rp.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // Inputs and version recorded; the request round-trips exactly and its key is the cache key.
    let back: EvalRequest = serde_json::from_value(doc["request"].clone()).unwrap();
    assert_eq!(back, req);
    assert_eq!(doc["request_key"], cache_key(&req).unwrap().0);
    assert_eq!(
        doc["provenance"]["mbopt_version"],
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(
        doc["provenance"]["engine"],
        serde_json::to_value(mbopt::pipeline::EngineVersion::current()).unwrap()
    );
    assert!(doc["provenance"]["git_commit"]
        .as_str()
        .is_some_and(|c| !c.is_empty()));
    // Read as JSON values: a non-finite field (bed_packing_fraction is NaN on main) is written as null,
    // which `EvalResult` cannot read back.
    let r = &doc["result"];
    assert_eq!(r["seed"], 1);
    assert_eq!(r["fidelity"], "micro");
    // 0.6 × 0.25 × 0.04 m = 6e-3 m³ of spheres of 5.24e-7 m³ (R = 5 mm): 2000–10000 spheres is a packing
    // fraction of 0.17–0.87 of the nominal box, wide because the bed settles below its nominal height.
    let n = r["particles"].as_u64().unwrap();
    assert!(n > 2000 && n < 10000, "{n}");
    let sp = &r["speeds"][0];
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    struct Metrics {
        inversion_left: f64,
        inversion_centre: f64,
        draft_total_n: f64,
        wear_total_mm: f64,
        stress_max_mpa: Option<f64>,
    }
    let m = Metrics {
        inversion_left: f(&sp["metrics"]["inversion"]["left"]["index"]),
        inversion_centre: f(&sp["metrics"]["inversion"]["centre"]["index"]),
        draft_total_n: f(&sp["metrics"]["draft_total_n"]),
        wear_total_mm: f(&sp["metrics"]["wear_total_mm"]),
        stress_max_mpa: sp["stress"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| f(&b["design_peak_mpa"]))
            .reduce(f64::max),
    };
    assert_eq!(
        sp["stress"].as_array().unwrap().len(),
        3,
        "one stress result per bottom"
    );
    // The inversion index is a sum of four mass fractions (DESIGN.md §5): within [0, 4].
    for i in [m.inversion_left, m.inversion_centre] {
        assert!((0.0..=4.0).contains(&i), "inversion {i}");
    }
    // Cutting soil takes a positive draft; stress is computed for every bottom and below yield (240 MPa)
    // for a 2 mm steel plate under a few newtons.
    assert!(m.draft_total_n > 0.0, "draft {}", m.draft_total_n);
    assert!(m.wear_total_mm >= 0.0);
    let st = m.stress_max_mpa.expect("micro fidelity computes stress");
    assert!(st > 0.0 && st < 240.0, "stress {st} MPa");
}
