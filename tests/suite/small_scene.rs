//! The small ploughing scenes the scene tests share: beds of 5 mm (±10 %) particles of the paper's soil
//! (seed 3, dt 0.2 T_R), and the windowed scene of `plough_freeze.rs` and `plough_checkpoint.rs`.
#![allow(dead_code)]

use mbopt::config::soil::SoilFile;
use mbopt::geometry::paper;
use mbopt::scene::bed::{prepare, Bed, BedSpec, BED_ALGORITHM};
use mbopt::scene::plough::{Layout, PloughSpec};
use mbopt::scene::soil_window::FreezeRule;

/// Scale of the windowed scene's design.
pub const WINDOWED_SCALE: f64 = 0.15;

/// A bed of the given size.
pub fn bed_spec(length_m: f64, width_m: f64, depth_m: f64) -> BedSpec {
    BedSpec {
        length_m,
        width_m,
        depth_m,
        radius_m: 0.005,
        radius_spread: 0.1,
        seed: 3,
        dt_factor: 0.2,
        soil: SoilFile::paper(),
        algorithm: BED_ALGORITHM,
        tile_length_m: None,
    }
}

/// The modified design at scale 0.15 on a 0.5 × 0.3 × 0.05 m bed, active margin 0.06 m, soil freezing
/// 0.02 m behind the last bottom.
pub fn windowed_scene() -> (Bed, PloughSpec) {
    let s = WINDOWED_SCALE;
    let bed = prepare(&bed_spec(0.5, 0.3, 0.05), &mut |_| {}).unwrap();
    let spec = PloughSpec {
        tool: paper::modified(s, 0.0024).generate().unwrap().mesh,
        working_depth_m: 0.150 * s,
        cut_width_m: 0.250 * s,
        speed_m_s: 1.0,
        layout: Layout {
            setback_m: 0.64 * s,
            active_margin_m: 0.06,
            freeze: FreezeRule {
                margin_m: 0.02,
                ..FreezeRule::default()
            },
            ..Layout::default()
        },
    };
    (bed, spec)
}
