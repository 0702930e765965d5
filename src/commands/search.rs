//! `mbopt search STUDY.toml`: the design search of a study (`study::search::run_search`) through the
//! evaluation cache, written by `outputs::search` into the study's output_dir. A killed search resumes.

use super::progress::with_progress;
use crate::outputs::search::{summary_text, write_outputs};
use crate::pipeline::{Backend, DemBackend};
use crate::study::plan::StudyDirs;
use crate::study::search::{run_search, SearchReport};
use crate::study::{StudyEvaluator, StudyPlan};
use anyhow::Result;
use std::path::PathBuf;

/// Search the design space of a study file (Nelder–Mead with clarabel trust-region sub-steps, common
/// random numbers, seed spread at the anchors); outputs in the study's output_dir; a killed search
/// resumes from its cache when rerun.
#[derive(clap::Args, Debug)]
pub struct Args {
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

/// Run `mbopt search`.
pub fn run(args: &Args) -> Result<()> {
    let plan = StudyPlan::load(&args.study)?;
    let dirs = plan.dirs(args.bed_cache.as_deref(), args.eval_cache.as_deref());
    let backend = DemBackend {
        bed_dir: Some(dirs.beds.clone()),
    };
    execute(&plan, &dirs, &backend)?;
    Ok(())
}

/// Searches `plan` with `backend` behind the cache in `dirs`, writes the outputs and prints the summary's
/// head (tests inject an analytic backend here).
pub fn execute(plan: &StudyPlan, dirs: &StudyDirs, backend: &dyn Backend) -> Result<SearchReport> {
    let report = with_progress(
        &format!("search {}", plan.study.study.name),
        plan.search_evaluations(),
        |cb| {
            let ev = StudyEvaluator::new(plan, backend, &dirs.cache, cb)?;
            run_search(&ev)
        },
    )?;
    write_outputs(plan, &report, &dirs.out)?;
    eprintln!(
        "{}",
        summary_text(&report)
            .lines()
            .take(14)
            .collect::<Vec<_>>()
            .join("\n")
    );
    eprintln!("outputs in {}", dirs.out.display());
    Ok(report)
}
