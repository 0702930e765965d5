//! Study layer: everything that touches files. Here: the content-addressed evaluation cache.

pub mod bed_cache;
pub mod cache;
pub mod evaluation;
pub mod search;
pub mod stats;
