//! Ploughing at the ends of the allowed speed range (issue 7, item 4): 0.1 and 3 m/s stay bounded (no error,
//! no NaN, particles thrown at most a few times the travel speed, draft opposing travel on every bottom), and
//! speeds outside 0.1–3 m/s are refused with the range in the message, before any simulation. The bed is too
//! short for the inversion index's traced stretch, which the metrics refuse with the bed length needed.
//!
//! Scene: the modified design at model scale 0.12 (a = 18 mm, b = 30 mm) on a short 0.4 × 0.25 × 0.04 m bed
//! of R = 5 mm spheres (±10 %) of the paper's soil, far soil held at rest beyond 0.05 m.

use crate::small_scene;

use mbopt::geometry::paper;
use mbopt::metrics::wear::ArchardParams;
use mbopt::scene::bed::{prepare, Bed};
use mbopt::scene::evaluate::{bottom_loads, evaluate};
use mbopt::scene::plough::{run, Layout, PloughSpec};
use std::process::Command;

const SCALE: f64 = 0.12;

/// A settled 0.4 × 0.25 m bed of R = 5 mm (±10 %) paper soil, `depth_m` deep.
fn bed(depth_m: f64) -> Bed {
    prepare(&small_scene::bed_spec(0.4, 0.25, depth_m), &mut |_| {}).unwrap()
}

#[test]
fn slowest_and_fastest_speeds_stay_bounded() {
    let bed = bed(0.04);
    let surf = paper::modified(SCALE, 0.0024).generate().unwrap();
    for v in [0.1, 3.0] {
        let plough = PloughSpec {
            tool: surf.mesh.clone(),
            working_depth_m: 0.150 * SCALE,
            cut_width_m: 0.250 * SCALE,
            speed_m_s: v,
            layout: Layout {
                setback_m: 0.64 * SCALE,
                active_margin_m: 0.05,
                ..Layout::default()
            },
        };
        let r = run(&bed, &plough, &mut |_| {}).unwrap_or_else(|e| panic!("v = {v}: {e}"));
        assert!(r.final_positions.iter().flatten().all(|x| x.is_finite()));
        // Soil leaves the mouldboard at about the travel speed; 3 v + 1 m/s bounds a bounded run.
        assert!(
            r.max_particle_speed_m_s < 3.0 * v + 1.0,
            "v = {v}: particles thrown at {} m/s",
            r.max_particle_speed_m_s
        );
        // The 0.4 m bed is too short for a traced stretch: the metrics refuse it, naming the bed length.
        let e = evaluate(&bed, &plough, &r, &ArchardParams::default()).unwrap_err();
        assert!(
            e.to_string().contains("fidelity.bed_length_m"),
            "v = {v}: {e}"
        );
        let bottoms = bottom_loads(&plough, &r, &ArchardParams::default()).unwrap();
        for b in &bottoms {
            let d = &b.force.draft;
            assert!(
                d.mean.is_finite() && d.mean < 0.0,
                "v = {v}: {} draft {} N",
                b.name,
                d.mean
            );
            assert!(b.force.lateral.mean.is_finite() && b.force.vertical.mean.is_finite());
        }
        eprintln!(
            "v = {v} m/s: {} steps, total draft {:.3} N, max particle speed {:.3} m/s",
            r.steps,
            bottoms
                .iter()
                .map(|b| b.force.draft.mean.abs())
                .sum::<f64>(),
            r.max_particle_speed_m_s
        );
    }
}

#[test]
fn speeds_outside_the_range_are_refused() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = tempfile::tempdir().unwrap();
    for v in ["0.05", "3.5"] {
        let out = Command::new(env!("CARGO_BIN_EXE_mbopt"))
            .current_dir(dir.path())
            .args([
                "simulate",
                &format!("{root}/configs/literature.toml"),
                "--speed",
                v,
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "--speed {v} accepted");
        assert!(err.contains("0.1") && err.contains("3 m/s"), "{err}");
        assert!(
            std::fs::read_dir(dir.path()).unwrap().next().is_none(),
            "--speed {v}: wrote output"
        );
    }
}

/// Too little soil under the share for the particle size is refused before any step, with the needed depth.
/// The refusal reads the bed's spec alone, so the bed holds no particles: none is settled, none is stepped.
#[test]
fn share_too_close_to_the_floor_is_refused() {
    let bed = Bed {
        spec: small_scene::bed_spec(0.4, 0.25, 0.035),
        positions: Vec::new(),
        radii: Vec::new(),
        packing_fraction: 0.0,
        steps: 0,
    };
    let surf = paper::modified(SCALE, 0.0024).generate().unwrap();
    let plough = PloughSpec {
        tool: surf.mesh,
        working_depth_m: 0.150 * SCALE,
        cut_width_m: 0.250 * SCALE,
        speed_m_s: 1.0,
        layout: Layout {
            setback_m: 0.64 * SCALE,
            active_margin_m: 0.05,
            ..Layout::default()
        },
    };
    let err = run(&bed, &plough, &mut |_| {}).unwrap_err().to_string();
    assert!(
        err.contains("2 mean particle diameters") && err.contains("deepen the bed"),
        "{err}"
    );
}
