//! What is kept between runs: the one evaluation cache (key = SHA-256 of the canonical request, the engine
//! version and the backend) and the cache of settled beds. Every file goes through `crate::io`'s atomic
//! writes.

pub mod beds;
pub mod cache;
pub mod canonical;
pub mod evaluations;

pub use cache::{Cache, CacheError, Lookup, Origin};
pub use evaluations::{Answer, Evaluations, Stored};
