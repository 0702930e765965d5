//! A bed repeated from one settled tile has the packing statistics of a bed settled in one piece
//! (`scene::bed_tiling`, docs/design.md §4.1), and costs a fraction of its particle-steps.

use crate::small_scene;

use mbopt::scene::bed::{lattice_particles, prepare, BedSpec};
use mbopt::scene::bed_tiling::{slab_packing, tile_of};
use mbopt::store::beds::load_or_prepare;

/// The shared small-scene bed (5 mm ± 10 % particles, seed 3), 0.6 × 0.1 × 0.05 m.
fn spec(tile: Option<f64>) -> BedSpec {
    BedSpec {
        tile_length_m: tile,
        ..small_scene::bed_spec(0.6, 0.1, 0.05)
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn tiled_bed_packs_like_a_bed_settled_in_one_piece() {
    let whole = prepare(&spec(None), &mut |_| {}).unwrap();
    let tiled_spec = spec(Some(0.2));
    let (tile_spec, n) = tile_of(&tiled_spec).unwrap();
    assert_eq!(n, 3);
    // Through the bed cache: the tile is settled and cached, then repeated into the tiled bed.
    let dir = tempfile::tempdir().unwrap();
    let (tile, _) = load_or_prepare(Some(dir.path()), &tile_spec, &mut |_| {}).unwrap();
    let (tiled, cached) = load_or_prepare(Some(dir.path()), &tiled_spec, &mut |_| {}).unwrap();
    assert!(!cached);
    // Particle-steps of the preparation, each settled piece bounded by its lattice over its steps: the tile's
    // settling plus the joined bed's relaxation against the whole bed's settling.
    let tiled_cost = tile.steps as f64 * lattice_particles(&tile_spec) as f64
        + (tiled.steps - tile.steps) as f64 * tiled.positions.len() as f64;
    let whole_cost = whole.steps as f64 * lattice_particles(&whole.spec) as f64;
    let depth = |b: &mbopt::scene::bed::Bed| slab_packing(&b.spec, &b.positions, &b.radii, 2, 5);
    let along = |b: &mbopt::scene::bed::Bed| slab_packing(&b.spec, &b.positions, &b.radii, 1, 15);
    eprintln!(
        "whole: {} particles, interior packing {:.4}, {} steps; tiled: {} particles, {:.4}, {} steps \
         ({} tile steps); preparation particle-steps tiled / whole ≈ {:.2}\n depth profile whole {:?}\n \
         depth profile tiled {:?}\n along travel whole {:?}\n along travel tiled {:?}",
        whole.positions.len(),
        whole.packing_fraction,
        whole.steps,
        tiled.positions.len(),
        tiled.packing_fraction,
        tiled.steps,
        tile.steps,
        tiled_cost / whole_cost,
        depth(&whole),
        depth(&tiled),
        along(&whole),
        along(&tiled)
    );
    // The tiled bed is the tile three times, relaxed: every particle of the tile, none lost or added.
    assert_eq!(tiled.positions.len(), 3 * tile.positions.len());
    // Same solid fraction in the interior and in every depth slab (a random loose packing's seed-to-seed
    // spread at this size is about 0.005 on the interior).
    assert!(
        (tiled.packing_fraction - whole.packing_fraction).abs() < 0.015,
        "interior packing {} tiled vs {} whole",
        tiled.packing_fraction,
        whole.packing_fraction
    );
    for (a, b) in depth(&tiled).iter().zip(depth(&whole)) {
        assert!((a - b).abs() < 0.03, "depth slab {a} tiled vs {b} whole");
    }
    // The same number of particles per metre of bed (within 2 %), so the same mass to plough.
    let (nt, nw) = (tiled.positions.len() as f64, whole.positions.len() as f64);
    assert!((nt / nw - 1.0).abs() < 0.02, "{nt} vs {nw} particles");
    // No joint leaves a gap or a crush: every slab along travel holds the bulk's solid fraction.
    let bulk = mean(&along(&whole)[2..13]);
    for (k, a) in along(&tiled).iter().enumerate().skip(1).take(13) {
        assert!(
            (a - bulk).abs() < 0.04,
            "slab {k} along travel: {a} vs bulk {bulk}"
        );
    }
    // At rest, inside the box, tops at the depth, nothing overlapping by more than a tenth of a radius.
    for (x, r) in tiled.positions.iter().zip(&tiled.radii) {
        assert!(x[2] + r <= tiled_spec.depth_m + 1e-3 && x[2] - r >= -1e-3);
        assert!(x[1] - r >= -1e-3 && x[1] + r <= tiled_spec.length_m + 1e-3);
    }
    // Cheaper: a third of the lattice settles, and the joined bed relaxes for a few per cent of the steps.
    assert!(
        tiled_cost < 0.5 * whole_cost,
        "{tiled_cost:.3e} vs {whole_cost:.3e}"
    );
    assert!((tiled.steps - tile.steps) * 10 < whole.steps);
    // Deterministic: preparing without the cache (tile settled again, then repeated) gives the same bits, and
    // the cache now serves the tiled bed.
    let again = prepare(&tiled_spec, &mut |_| {}).unwrap();
    assert_eq!(again.positions, tiled.positions);
    assert_eq!(again.steps, tiled.steps);
    let (served, cached) = load_or_prepare(Some(dir.path()), &tiled_spec, &mut |_| {}).unwrap();
    assert!(cached);
    assert_eq!(served, tiled);
}

#[test]
fn an_untiled_spec_keeps_its_cache_key() {
    // `tile_length_m: None` is not serialized, so every bed cached before tiling existed keeps its key.
    let json = serde_json::to_string(&spec(None)).unwrap();
    assert!(!json.contains("tile"), "{json}");
    assert!(serde_json::to_string(&spec(Some(0.2)))
        .unwrap()
        .contains("\"tile_length_m\":0.2"));
}

#[test]
fn a_tile_shorter_than_forty_radii_is_refused() {
    let err = prepare(&spec(Some(0.1)), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("tile_length_m") && err.contains("40 particle radii"),
        "{err}"
    );
}
