//! A bed inside every allowed range can need more memory than any machine has (10 × 2 × 0.5 m of 0.5 mm
//! spheres: 1.3e10 particles): it is refused at once, before anything is allocated, with the estimate and the
//! limit in the message — by `mbopt check` on the fidelity file and by bed preparation itself.

use mbopt::config::soil::SoilFile;
use mbopt::scene::bed::{prepare, BedSpec, BED_ALGORITHM};
use std::process::Command;
use std::time::{Duration, Instant};

const FIELDS: [&str; 4] = [
    "fidelity.bed_length_m",
    "fidelity.bed_width_m",
    "fidelity.bed_depth_m",
    "fidelity.particle_radius_mm",
];

fn assert_names_the_estimate(msg: &str) {
    for part in FIELDS.iter().copied().chain([
        "10 × 2 × 0.5 m",
        "1.300e10 particles",
        "GB to prepare",
        "GB of ",
    ]) {
        assert!(msg.contains(part), "`{part}` missing: {msg}");
    }
}

#[test]
fn a_bed_larger_than_the_machine_is_refused_at_once_with_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("huge.toml");
    std::fs::write(
        &file,
        "[fidelity]\nname = \"huge\"\nparticle_radius_mm = 0.5\nbed_length_m = 10.0\nbed_width_m = 2.0\n\
         bed_depth_m = 0.5\ndt_factor = 0.2\nactive_margin_m = 0.0\nmetrics = [\"forces\"]\n",
    )
    .unwrap();
    let t = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap();
    let took = t.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted: {err}");
    assert!(err.contains("huge.toml"), "{err}");
    assert_names_the_estimate(&err);
    assert!(took < Duration::from_secs(1), "refused after {took:?}");

    let spec = BedSpec {
        length_m: 10.0,
        width_m: 2.0,
        depth_m: 0.5,
        radius_m: 0.0005,
        radius_spread: 0.1,
        seed: 1,
        dt_factor: 0.2,
        soil: SoilFile::paper(),
        algorithm: BED_ALGORITHM,
        tile_length_m: None,
    };
    let t = Instant::now();
    let e = prepare(&spec, &mut |_| {}).unwrap_err().to_string();
    let took = t.elapsed();
    assert_names_the_estimate(&e);
    assert!(took < Duration::from_secs(1), "refused after {took:?}");
}
