//! Study layer: everything that touches files. Here: the content-addressed evaluation cache.

pub mod cache;
