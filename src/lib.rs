//! mbopt: mouldboard plough design by simulation.
//!
//! Layout follows the data flow of DESIGN.md §1: `geometry` builds the tool surface, `dem` moves soil,
//! `metrics` reduces probes to forces, inversion and wear, `fea` computes stress, `optimize` searches,
//! `study` does every file I/O and `cli` is the command line. Physics modules never print or touch files.
pub mod cli;
pub mod commands;
pub mod config;
pub mod dem;
pub mod fea;
pub mod geometry;
pub mod io;
pub mod mesh;
pub mod metrics;
pub mod optimize;
pub mod plot;
pub mod repose;
pub mod scene;
pub mod study;
