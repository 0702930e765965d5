//! mbopt: mouldboard plough design by simulation.
//!
//! The folders follow the data flow (docs/design.md §1): `geometry` builds the tool surface from a design,
//! `scene` prepares the soil bed and ploughs it with the `dem` engine, `metrics` reduces the run to forces,
//! inversion and wear, `fea` computes stress; `pipeline` is the one place a request becomes a result,
//! `objective` defines every metric and the study objective, `store` keeps evaluations and beds, `optimize`
//! holds the solvers, `study` runs searches, sweeps and fidelity studies, `outputs` writes what they
//! produce, and `commands` are the thin command-line entry points. Below `pipeline` nothing prints or
//! touches files.
pub mod cli;
pub mod commands;
pub mod config;
pub mod dem;
pub mod fea;
pub mod geometry;
pub mod io;
pub mod mesh;
pub mod metrics;
pub mod objective;
pub mod optimize;
pub mod outputs;
pub mod pipeline;
pub mod plot;
pub mod repose;
pub mod scene;
pub mod store;
pub mod study;
