//! A long bed from one settled tile (docs/design.md §4.1): settle a tile of the bed's width and depth and
//! length L/n, then lay n copies end to end along travel, every second one mirrored in y, and let the joined
//! bed relax briefly under gravity.
//!
//! Mirroring makes the joints overlap-free: the tile settled against flat end walls, so a particle touching a
//! wall has its centre one radius from it, and its mirror image across that plane is one radius on the other
//! side, touching, never overlapping (by at most twice the tile's wall overlap). Each joint is therefore a
//! plane with the layering a wall leaves, and the bed repeats with period 2 L/n; its bulk is the tile's
//! bulk. The particle-steps of the preparation drop from (lattice fill of L) × (settling steps) to those of one
//! tile plus a short relaxation of the joined bed; `tests/suite/bed_tiling.rs` checks the packing statistics
//! against a bed prepared in one piece.
//!
//! Hand-written: no crate assembles DEM packings, and the assembly is a loop over the tile's particles.

use super::bed::{relax, Bed, BedSpec};
use super::SceneError;
use crate::dem::{ParticleInit, Simulation, SOIL};

/// Least tile length in mean particle radii (20 diameters: the wall layering of a settled packing reaches
/// about 3 diameters in from each end wall, docs/design.md §4.1).
pub const MIN_TILE_RADII: f64 = 40.0;

/// Time the joined bed relaxes at least [s] before it counts as settled (then: RMS speed below 2 mm/s).
const RELAX_MIN_S: f64 = 0.02;

/// Most time the joined bed relaxes [s]. Nothing has to fall: the copies start at rest where the settled tile
/// lay, and only the joints' contacts re-balance. An elastic wave crosses the bed's depth in well under a
/// millisecond, so 0.05 s is a hundred crossings; a settled bed's rattlers keep its RMS speed near 2 mm/s
/// for as long as it runs (the whole-bed preparation's second phase often ends at its 0.3 s limit).
const RELAX_MAX_S: f64 = 0.05;

/// The tile `spec` is prepared from and the number of copies, when `spec` asks for tiling
/// (`tile_length_m`) and its length holds more than one tile: n = ⌈L / tile_length⌉ tiles of L / n each.
pub fn tile_of(spec: &BedSpec) -> Option<(BedSpec, usize)> {
    let t = spec.tile_length_m?;
    let n = (spec.length_m / t - 1e-9).ceil().max(1.0) as usize;
    (n >= 2).then(|| {
        (
            BedSpec {
                length_m: spec.length_m / n as f64,
                tile_length_m: None,
                ..spec.clone()
            },
            n,
        )
    })
}

/// The particles of `n` copies of `tile` laid along y: copy k is shifted by k L/n, and mirrored about its
/// own middle when k is odd, so consecutive copies meet face to face with the faces that settled against
/// the same kind of wall (module docs). Bed order: copy by copy, each in the tile's order.
pub fn lay_copies(tile: &Bed, n: usize) -> Vec<ParticleInit> {
    let t = tile.spec.length_m;
    let mut out = Vec::with_capacity(tile.positions.len() * n);
    for k in 0..n {
        let y0 = k as f64 * t;
        for (x, &r) in tile.positions.iter().zip(&tile.radii) {
            let y = if k % 2 == 0 { y0 + x[1] } else { y0 + t - x[1] };
            out.push(ParticleInit::at_rest([x[0], y, x[2]], r, SOIL));
        }
    }
    out
}

/// The bed of `spec` from its settled `tile` repeated `n` times ([`tile_of`]): the copies laid end to end
/// and relaxed at rest under gravity for [`RELAX_MIN_S`] … [`RELAX_MAX_S`]. `progress` gets 0…1.
pub fn repeat_tile(
    spec: &BedSpec,
    tile: &Bed,
    n: usize,
    progress: &mut dyn FnMut(f64),
) -> Result<Bed, SceneError> {
    spec.check()?;
    let mut sim = Simulation::new(spec.sim_config(0.2)?)?;
    sim.add_particles(&lay_copies(tile, n))?;
    relax(&mut sim, RELAX_MIN_S, RELAX_MAX_S, progress)?;
    Ok(Bed::settled(spec, &sim, tile.steps + sim.step_count()))
}

/// Solid fraction of the bed in `slabs` equal slabs along `axis` (0 x, 1 y, 2 z) of its box, each sphere
/// counted whole in the slab of its centre (slabs of two diameters or more keep the error of that small).
pub fn slab_packing(
    spec: &BedSpec,
    positions: &[[f64; 3]],
    radii: &[f64],
    axis: usize,
    slabs: usize,
) -> Vec<f64> {
    let extent = [spec.width_m, spec.length_m, spec.depth_m];
    let h = extent[axis] / slabs as f64;
    let mut vol = vec![0.0; slabs];
    for (x, r) in positions.iter().zip(radii) {
        let k = ((x[axis] / h).floor().max(0.0) as usize).min(slabs - 1);
        vol[k] += 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    }
    let slab_volume = extent[0] * extent[1] * extent[2] / slabs as f64;
    vol.iter().map(|v| v / slab_volume).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::soil::SoilFile;

    fn spec(length_m: f64, tile: Option<f64>) -> BedSpec {
        BedSpec {
            length_m,
            width_m: 0.1,
            depth_m: 0.05,
            radius_m: 0.005,
            radius_spread: 0.0,
            seed: 1,
            dt_factor: 0.2,
            soil: SoilFile::paper(),
            algorithm: crate::scene::bed::BED_ALGORITHM,
            tile_length_m: tile,
        }
    }

    #[test]
    fn tiles_divide_the_bed_evenly() {
        assert!(tile_of(&spec(1.0, None)).is_none());
        assert!(
            tile_of(&spec(1.0, Some(1.0))).is_none(),
            "one tile: no tiling"
        );
        let (t, n) = tile_of(&spec(1.0, Some(0.3))).unwrap();
        assert_eq!(n, 4);
        assert!((t.length_m - 0.25).abs() < 1e-15);
        assert_eq!(t.tile_length_m, None);
        assert_eq!(tile_of(&spec(3.0, Some(0.5))).unwrap().1, 6);
    }

    /// Copies meet face to face: particles touching an end wall of the tile touch their own images across
    /// the joint, and nothing overlaps more than the tile's own wall overlap allows.
    #[test]
    fn mirrored_copies_meet_without_overlap() {
        let s = spec(0.2, None);
        // A hand-made "tile": a column of particles resting against both end walls.
        let r = 0.005;
        let tile = Bed {
            spec: s.clone(),
            positions: vec![[0.05, r, r], [0.05, 0.1, r], [0.05, 0.2 - r, r]],
            radii: vec![r; 3],
            packing_fraction: 0.0,
            steps: 0,
        };
        let laid = lay_copies(&tile, 3);
        assert_eq!(laid.len(), 9);
        let y: Vec<f64> = laid.iter().map(|p| p.position[1]).collect();
        // Copy 1 is mirrored: its first particle lies at the far end of its span.
        assert!((y[3] - (0.4 - r)).abs() < 1e-15 && (y[5] - (0.2 + r)).abs() < 1e-15);
        assert!((y[6] - (0.4 + r)).abs() < 1e-15);
        let mut sorted = y.clone();
        sorted.sort_by(f64::total_cmp);
        for w in sorted.windows(2) {
            assert!(w[1] - w[0] >= 2.0 * r - 1e-12, "{w:?}");
        }
    }
}
