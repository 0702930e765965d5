//! Outputs: what each command writes — tables (markdown, CSV), JSON documents and plots — from the
//! library's results. Every file goes through `crate::io`'s atomic writes; every document records its
//! provenance (`crate::pipeline::Provenance`).

pub mod calibrate;
pub mod cost_model;
pub mod fidelity;
pub mod pareto;
pub mod pictures;
pub mod repose;
pub mod reproduce;
pub mod search;
pub mod simulate;
pub mod surface;
