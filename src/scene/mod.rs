//! The ploughing scene (docs/design.md §4): a settled soil bed, three bottoms of one design in series moving at
//! speed v, and the probes the metrics need. Physics only; the study layer (`commands`) does the file I/O
//! (bed cache, results).

pub mod bed;
pub mod bed_tiling;
pub mod checkpoint;
pub mod evaluate;
pub mod materials;
pub mod plough;
pub mod soil_window;
pub mod traced;

/// Errors of scene construction and runs.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Dem(#[from] crate::dem::DemError),
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    #[error("{0}")]
    Invalid(String),
    /// A run stopped on purpose at a checkpoint (`checkpoint::Checkpointing::stop_after`).
    #[error("{0}")]
    Stopped(String),
}
