//! The engine version and the provenance every output records.
//!
//! The engine version names the code that answers an evaluation: the crate version, the bed algorithm
//! (`scene::bed::BED_ALGORITHM`, bumped when settled beds change) and [`RESULTS_VERSION`] (bumped whenever
//! results' bits change for the same request without the bed changing). It is part of every evaluation
//! cache key, so a cache never serves a result of another engine.

use crate::scene::bed::BED_ALGORITHM;
use serde::{Deserialize, Serialize};

/// Bumped whenever an evaluation's result changes in any bit, or gains fields, for the same request and
/// bed (2: inversion standard errors, slabs and tracer counts; 3: each furrow traced over its whole steady
/// stretch, `scene::traced`; 4: soil at rest freezes, the run cost is recorded; 5: both together).
pub const RESULTS_VERSION: u32 = 5;

/// Crate version of this build.
pub const CRATE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Git commit of this build (`+dirty` when built from a modified tree; `unknown` outside git).
pub const GIT_COMMIT: &str = env!("MBOPT_GIT_COMMIT");

/// What answers an evaluation.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EngineVersion {
    pub crate_version: String,
    pub bed_algorithm: u32,
    pub results_version: u32,
}

impl EngineVersion {
    /// The engine of this build.
    pub fn current() -> Self {
        EngineVersion {
            crate_version: CRATE_VERSION.into(),
            bed_algorithm: BED_ALGORITHM,
            results_version: RESULTS_VERSION,
        }
    }
}

impl std::fmt::Display for EngineVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}+bed{}+results{}",
            self.crate_version, self.bed_algorithm, self.results_version
        )
    }
}

/// Recorded in every result file: crate version, engine version and git commit of the build.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Provenance {
    pub mbopt_version: String,
    pub engine: EngineVersion,
    pub git_commit: String,
}

impl Provenance {
    /// The provenance of this build.
    pub fn current() -> Self {
        Provenance {
            mbopt_version: CRATE_VERSION.into(),
            engine: EngineVersion::current(),
            git_commit: GIT_COMMIT.into(),
        }
    }

    /// One line for reports: `mbopt 0.1.0 (engine 0.1.0+bed5+results1, commit 1a2b3c4d…)`.
    pub fn line(&self) -> String {
        format!(
            "mbopt {} (engine {}, commit {})",
            self.mbopt_version, self.engine, self.git_commit
        )
    }
}

/// A one-line description of this machine for reports (CPU model and thread counts).
pub fn machine() -> String {
    let cpus = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "{model}, {cpus} threads, rayon {} threads",
        rayon::current_num_threads()
    )
}
