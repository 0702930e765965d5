//! The small ploughing scenes the scene tests share: beds of 5 mm (±10 %) particles of the paper's soil
//! (seed 3, dt 0.2 T_R), and the windowed scene of `plough_freeze.rs`, `plough_checkpoint.rs` and
//! `plough_sanity.rs`, whose bed and uninterrupted run are computed once per test process.
#![allow(dead_code)]

use mbopt::config::soil::SoilFile;
use mbopt::geometry::paper;
use mbopt::scene::bed::{prepare, Bed, BedSpec, BED_ALGORITHM};
use mbopt::scene::plough::{run, Layout, PloughRun, PloughSpec};
use mbopt::scene::soil_window::FreezeRule;
use std::sync::OnceLock;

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

/// The windowed scene's 0.5 × 0.3 × 0.05 m bed (seed 3), prepared once.
pub fn windowed_bed() -> &'static Bed {
    static BED: OnceLock<Bed> = OnceLock::new();
    BED.get_or_init(|| prepare(&bed_spec(0.5, 0.3, 0.05), &mut |_| {}).unwrap())
}

/// The windowed scene with its uninterrupted run on two threads, computed once.
pub fn windowed_reference() -> &'static (Bed, PloughSpec, PloughRun) {
    static SCENE: OnceLock<(Bed, PloughSpec, PloughRun)> = OnceLock::new();
    SCENE.get_or_init(|| {
        let (bed, spec) = windowed_scene();
        let reference = on_threads(2, || run(&bed, &spec, &mut |_| {}).unwrap());
        (bed, spec, reference)
    })
}

/// `f` run on a pool of `n` threads.
pub fn on_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

/// The modified design at scale 0.15 on the 0.5 × 0.3 × 0.05 m bed of [`windowed_bed`], active margin
/// 0.06 m, soil freezing 0.02 m behind the last bottom.
pub fn windowed_scene() -> (Bed, PloughSpec) {
    let s = WINDOWED_SCALE;
    let bed = windowed_bed().clone();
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
