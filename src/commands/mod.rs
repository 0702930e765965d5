//! The study layer: each subcommand reads its inputs, calls the physics modules, and writes outputs.
//! All file I/O of mbopt happens here and in `crate::io`.

pub mod check;
pub mod paper_data;
pub mod progress;
pub mod reproduce;
pub mod simulate;
pub mod repose;
pub mod surface;

/// Version string recorded in every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
