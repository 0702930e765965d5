//! Arguments several commands share (clap `Args` flattened into theirs).

use crate::pipeline::DemBackend;
use crate::study::plan::StudyDirs;
use crate::study::StudyPlan;
use anyhow::Result;
use std::path::PathBuf;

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
