//! The subcommands, one file each: a clap `Args` struct and a `run` that parses inputs, calls the library
//! and writes the outputs (`crate::outputs`). No command imports another; `args` holds the arguments
//! several share and `progress` the progress display.

pub mod args;
pub mod bench;
pub mod calibrate;
pub mod check;
pub mod eval;
pub mod fidelity;
pub mod pareto;
pub mod progress;
pub mod repose;
pub mod reproduce;
pub mod search;
pub mod simulate;
pub mod surface;
