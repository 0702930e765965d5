//! The angle-of-repose calibration test of the paper's "Model validation" section: a thin-walled cylinder
//! standing on a steel floor is filled with soil particles and lifted at constant speed; the soil slumps into
//! a heap whose flank angle is measured. No file I/O but loading the sweep file: `commands::repose` runs the
//! sweep ([`sweep`]) and `outputs::repose` writes the results.
//!
//! - [`cylinder`]: the open cylinder as a triangle mesh.
//! - [`heap`]: the heap-angle fit on a particle snapshot (vertical-ray height map, sector line fits).
//! - [`lift`]: the scene: fill (lattice or poured), settle, lift, come to rest, measure.
//! - [`sweep`]: the sweep over Γ × lift speed × seeds, its per-run rows and per-point statistics.
//! - [`calibrate`]: fit soil parameters to a measured angle of repose (`mbopt calibrate`).
//! - [`config`]: the sweep file (`configs/repose.toml`) schema and its range checks.

pub mod calibrate;
pub mod config;
pub mod cylinder;
pub mod heap;
pub mod lift;
pub mod sweep;

pub use config::ReposeFile;
pub use cylinder::cylinder_mesh;
pub use heap::{heap_angle, HeapAngle, HeapFit, SectorFit};
pub use lift::{fill, lift, FillProcedure, Filled, LiftResult, LiftSpec};

/// Errors of the repose scene and the heap fit.
#[derive(Debug, thiserror::Error)]
pub enum ReposeError {
    /// The DEM engine refused an input or detected a blow-up.
    #[error(transparent)]
    Dem(#[from] crate::dem::DemError),
    /// The material table could not be built from the soil.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is not allowed: {allowed}")]
    Invalid {
        name: &'static str,
        value: f64,
        allowed: String,
    },
    /// The snapshot has no heap flank to fit.
    #[error("heap fit: {0}")]
    NoHeap(String),
}

/// `Err(Invalid)` unless `lo ≤ value ≤ hi` and finite.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), ReposeError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ReposeError::Invalid {
            name,
            value,
            allowed: format!("{lo} … {hi}"),
        })
    }
}
