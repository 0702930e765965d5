//! mbopt: mouldboard plough design by simulation.
pub mod config;
