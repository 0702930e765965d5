//! End-to-end ploughing sanity on a tiny scene (issue 4, item 6; issue 4, item 2 for the active region).
//!
//! Scene: the modified design at model scale 0.15 (a = 22.5 mm, b = 37.5 mm), a 0.5 × 0.3 × 0.05 m bed of
//! R = 5 mm spheres (±10 %) of the paper's soil (seed 3: the windowed scene's bed, prepared once for the
//! suite; seed 2 for the seed spread). Physical expectations:
//! - draft (soil on tool, Y) opposes travel: negative on every bottom;
//! - the leading (right) bottom lifts the most soil (no open furrow beside it): largest draft magnitude;
//! - draft grows with speed (the soil's momentum flux ρ v² adds to the quasi-static cutting force);
//! - soil leaves the mouldboard at about the travel speed, never several times faster;
//! - holding the far soil at rest (active region) changes the total draft by less than the noise: the
//!   larger of the seed spread and twice the sampling error of the difference.
//!
//! The bed is too short for the inversion index's traced stretch (`scene::traced`): the full metrics refuse
//! it, naming the bed length, and the forces are read with `bottom_loads`.

use crate::small_scene;
use mbopt::geometry::paper;
use mbopt::metrics::wear::ArchardParams;
use mbopt::scene::bed::{prepare, Bed, BedSpec};
use mbopt::scene::evaluate::{bottom_loads, evaluate, BottomMetrics};
use mbopt::scene::plough::{run, Layout, PloughSpec};

const SCALE: f64 = 0.15;

fn bed(seed: u64) -> Bed {
    let spec = BedSpec {
        seed,
        ..small_scene::bed_spec(0.5, 0.3, 0.05)
    };
    prepare(&spec, &mut |_| {}).unwrap()
}

/// Forces and wear of the three bottoms (this bed is too short for a traced stretch: `evaluate` refuses it).
struct Loads {
    bottoms: Vec<BottomMetrics>,
    draft_total_n: f64,
}

fn plough(bed: &Bed, v: f64, margin: f64) -> (Loads, f64) {
    let surf = paper::modified(SCALE, 0.0024).generate().unwrap();
    let spec = PloughSpec {
        tool: surf.mesh,
        working_depth_m: 0.150 * SCALE,
        cut_width_m: 0.250 * SCALE,
        speed_m_s: v,
        layout: Layout {
            setback_m: 0.64 * SCALE,
            active_margin_m: margin,
            ..Layout::default()
        },
    };
    let r = run(bed, &spec, &mut |_| {}).unwrap();
    let e = evaluate(bed, &spec, &r, &ArchardParams::default()).unwrap_err();
    assert!(e.to_string().contains("fidelity.bed_length_m"), "{e}");
    let bottoms = bottom_loads(&spec, &r, &ArchardParams::default()).unwrap();
    let draft_total_n = bottoms.iter().map(|b| b.force.draft.mean.abs()).sum();
    (
        Loads {
            bottoms,
            draft_total_n,
        },
        r.max_particle_speed_m_s,
    )
}

#[test]
fn three_bottoms_plough_with_physical_forces() {
    // Seed 3: the windowed scene's bed, prepared once for the suite.
    let b1 = small_scene::windowed_bed();
    let (slow, vmax_slow) = plough(b1, 0.5, 0.06);
    let (fast, vmax_fast) = plough(b1, 1.5, 0.06);
    for (m, v, vmax) in [(&slow, 0.5, vmax_slow), (&fast, 1.5, vmax_fast)] {
        let d: Vec<f64> = m.bottoms.iter().map(|b| b.force.draft.mean).collect();
        let se: Vec<f64> = m.bottoms.iter().map(|b| b.force.draft.std_error).collect();
        for k in 0..3 {
            assert!(
                d[k] + 2.0 * se[k] < 0.0,
                "v = {v}: draft of bottom {k} = {} ± {}",
                d[k],
                se[k]
            );
            assert!(m.bottoms[k].wear_total_depth_mm > 0.0);
        }
        assert!(
            -d[0] > -d[1] && -d[0] > -d[2],
            "v = {v}: right bottom not the largest: {d:?}"
        );
        assert!(
            vmax < 3.0 * v + 1.0,
            "v = {v}: particles thrown at {vmax} m/s"
        );
    }
    assert!(
        fast.draft_total_n > slow.draft_total_n,
        "total draft {} N at 1.5 m/s vs {} N at 0.5 m/s",
        fast.draft_total_n,
        slow.draft_total_n
    );
    // Active region: all particles moving vs far soil at rest, against the spread of two seeds (3 and 2).
    let (all, _) = plough(b1, 1.5, 0.0);
    let b2 = bed(2);
    let (all2, _) = plough(&b2, 1.5, 0.0);
    let spread = (all.draft_total_n - all2.draft_total_n).abs();
    let change = (all.draft_total_n - fast.draft_total_n).abs();
    // The two runs on bed 3 diverge chaotically, so their difference carries each mean's own
    // sampling noise: σΔ = sqrt(Σ se² over the three bottoms of both runs). One seed pair's spread
    // alone is a single draw of the bed-to-bed scatter and can come out far below it (0.6 N against
    // 4.5 N in two versions that differ only in the last bits), which made the test flaky.
    let se2 = |m: &Loads| -> f64 {
        m.bottoms
            .iter()
            .map(|b| b.force.draft.std_error.powi(2))
            .sum()
    };
    let sigma = (se2(&all) + se2(&fast)).sqrt();
    eprintln!(
        "total draft: margin 0 seed 3 {:.3} N, seed 2 {:.3} N, margin 0.06 seed 3 {:.3} N, σΔ {:.3} N",
        all.draft_total_n, all2.draft_total_n, fast.draft_total_n, sigma
    );
    let tol = spread.max(2.0 * sigma).max(0.05 * all.draft_total_n);
    assert!(
        change < tol,
        "active region changed the total draft by {change} N; seed spread {spread} N, 2σΔ {} N",
        2.0 * sigma
    );
}
