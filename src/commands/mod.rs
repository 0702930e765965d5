//! The study layer: each subcommand reads its inputs, calls the physics modules, and writes outputs.
//! All file I/O of mbopt happens here and in `crate::io`.

pub mod bench;
pub mod check;
pub mod eval;
pub mod fidelity;
pub mod paper_data;
pub mod pareto;
pub mod progress;
pub mod repose;
pub mod reproduce;
pub mod search;
pub mod simulate;
pub mod surface;

/// Version string recorded in every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
