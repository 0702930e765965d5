//! Arguments several commands share (clap `Args` flattened into theirs).

use crate::pipeline::DemBackend;
use crate::study::plan::StudyDirs;
use crate::study::StudyPlan;
use anyhow::Result;
use std::path::PathBuf;

/// `--threads N`, on every command (`mbopt bench` instead takes the list of thread counts it times).
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct ThreadArgs {
    /// Worker threads [default: all cores]. Results are bit-identical on any thread count; only the wall
    /// time changes.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=4096))]
    pub threads: Option<u16>,
}

/// Help of every `--fidelity` option, listing the embedded presets (`config::fidelity::EMBEDDED`).
pub fn fidelity_help() -> String {
    let names: Vec<&str> = crate::config::fidelity::EMBEDDED
        .iter()
        .map(|(n, _)| *n)
        .collect();
    format!(
        "Fidelity preset ({}) or a fidelity file (TOML)",
        names.join(", ")
    )
}

/// A study file and where its caches are (`mbopt search`, `mbopt pareto`).
#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// Study file (TOML), e.g. studies/search.toml.
    pub study: PathBuf,
    /// Directory of cached beds [default: <output_dir>/beds].
    #[arg(long)]
    pub bed_cache: Option<PathBuf>,
    /// Evaluation cache, e.g. out/evals to share runs with `mbopt reproduce` and `mbopt fidelity`
    /// [default: <output_dir>/cache].
    #[arg(long)]
    pub eval_cache: Option<PathBuf>,
}

impl StudyArgs {
    /// The validated plan, its directories and the DEM backend with the plan's bed cache.
    pub fn load(&self) -> Result<(StudyPlan, StudyDirs, DemBackend)> {
        let plan = StudyPlan::load(&self.study)?;
        let dirs = plan.dirs(self.bed_cache.as_deref(), self.eval_cache.as_deref());
        let backend = DemBackend {
            bed_dir: Some(dirs.beds.clone()),
        };
        Ok((plan, dirs, backend))
    }
}

/// The shared bed and evaluation caches of `mbopt reproduce` and `mbopt fidelity`.
#[derive(clap::Args, Debug)]
pub struct CacheArgs {
    /// Directory of cached settled beds.
    #[arg(long, default_value = "out/beds")]
    pub bed_cache: PathBuf,
    /// Directory of cached evaluations (shared by `mbopt reproduce`, `mbopt fidelity` and studies given
    /// `--eval-cache`; an interrupted run resumes).
    #[arg(long, default_value = "out/evals")]
    pub eval_cache: PathBuf,
}

impl CacheArgs {
    /// The DEM backend with this bed cache.
    pub fn backend(&self) -> DemBackend {
        DemBackend {
            bed_dir: Some(self.bed_cache.clone()),
        }
    }
}
