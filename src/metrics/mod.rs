//! Reductions of DEM probes to the quantities the paper reports (docs/design.md §3–§5).
//!
//! Everything here takes plain slices and structs, so it runs on synthetic data and on DEM output alike.
//! Axes are the paper's: X lateral (+X toward where soil is thrown, to the right), Y travel (the tools move
//! toward +Y), Z up. Vertical positions are absolute; the datum is whatever the caller's scene uses, passed in
//! explicitly (mbopt's scene: z = 0 on the bed floor, bed top at z = bed depth, furrow bottom a below the top).
//! All loops are serial in input order, so results are bit-identical on any rayon thread count.

pub mod error;
pub mod forces;
pub mod furrow;
pub mod inversion;
pub mod inversion_error;
pub mod steady;
pub mod wear;

pub use error::MetricsError;
