//! `mbopt eval` on a real ploughing evaluation (the only DEM run of the search tests: micro fidelity, the
//! 1/8-scale modified design, one speed, on the micro bed the suite prepares once): the result records its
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
    let beds = dir.path().join("beds");
    crate::common::micro_bed_cache(&beds);
    let o = Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(["eval", rp.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .arg("--bed-cache")
        .arg(&beds)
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
    // Read as JSON values: the fields checked below, whatever else the result holds.
    let r = &doc["result"];
    assert_eq!(r["seed"], 1);
    assert_eq!(r["fidelity"], "micro");
    assert_eq!(
        r["bed_from_cache"], true,
        "the shared micro bed was not used"
    );
    // 0.65 × 0.25 × 0.04 m = 6.5e-3 m³ of spheres of 5.24e-7 m³ (R = 5 mm): 2000–10000 spheres is a packing
    // fraction of 0.16–0.81 of the nominal box, wide because the bed settles below its nominal height.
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
    // The inversion index (DESIGN.md §5) is 1 for an unmoved bed and about 3 for a slice thrown aside and
    // turned over completely; every committed run at 1/4 scale (results/fidelity: all levels, seeds and both
    // designs at 1 m/s; results/reproduce-*: 0.5–1 m/s) lies within 1.48–2.38. An index of a mass fraction
    // does not scale with the model: 1.3–2.6 at 0.12 scale.
    for i in [m.inversion_left, m.inversion_centre] {
        assert!((1.3..=2.6).contains(&i), "inversion {i}");
    }
    // Loads scale from the committed 1/4-scale runs of the modified design at 1 m/s by s² (inertial pressure
    // ρv² on an area ∝ s²) to s³ (weight of the furrow slice), s = 0.12 / 0.25: × 0.11–0.23. Total draft
    // 43–53 N (results/fidelity, reproduce-*) → 5–12 N; the design-peak stress of the 2 mm plate, σ ∝ p L²/t²
    // with the same s² … s³, 4.6–10 MPa → 0.5–2.3 MPa. Bands ×/÷ 1.5 for the micro bed's noise.
    assert!(
        (3.0..=18.0).contains(&m.draft_total_n),
        "draft {} N",
        m.draft_total_n
    );
    assert!(m.wear_total_mm >= 0.0);
    let st = m.stress_max_mpa.expect("micro fidelity computes stress");
    assert!((0.3..=3.5).contains(&st), "stress {st} MPa");
}
