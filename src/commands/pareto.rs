//! `mbopt pareto STUDY.toml`: the ε-constraint sweep of a study (`study::pareto::run_pareto`) through the
//! study's evaluation cache, written by `outputs::pareto`.

use super::progress::with_progress;
use crate::outputs::pareto::write_outputs;
use crate::pipeline::{Backend, DemBackend};
use crate::study::pareto::{run_pareto, ParetoReport};
use crate::study::plan::StudyDirs;
use crate::study::{StudyEvaluator, StudyPlan};
use anyhow::Result;
use std::path::PathBuf;

/// Refine a study's draft–inversion Pareto front by an ε-constraint sweep over a ladder of draft limits,
/// reusing the search's evaluation cache.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Study file (TOML).
    pub study: PathBuf,
    /// Directory of cached beds [default: <output_dir>/beds].
    #[arg(long)]
    pub bed_cache: Option<PathBuf>,
    /// Evaluation cache [default: <output_dir>/cache, the search's].
    #[arg(long)]
    pub eval_cache: Option<PathBuf>,
}

/// Run `mbopt pareto`.
pub fn run(args: &Args) -> Result<()> {
    let plan = StudyPlan::load(&args.study)?;
    let dirs = plan.dirs(args.bed_cache.as_deref(), args.eval_cache.as_deref());
    let backend = DemBackend {
        bed_dir: Some(dirs.beds.clone()),
    };
    execute(&plan, &dirs, &backend)?;
    Ok(())
}

/// Sweeps `plan` with `backend` behind the cache in `dirs` and writes the outputs (tests inject an
/// analytic backend here).
pub fn execute(plan: &StudyPlan, dirs: &StudyDirs, backend: &dyn Backend) -> Result<ParetoReport> {
    let (ladder, per) = plan.pareto_ladder()?;
    let total = 2 + ladder.len() * per;
    let report = with_progress(&format!("pareto {}", plan.study.study.name), total, |cb| {
        let ev = StudyEvaluator::new(plan, backend, &dirs.cache, cb)?;
        run_pareto(&ev)
    })?;
    write_outputs(plan, &report, &dirs.out)?;
    eprintln!(
        "{} levels, {} evaluations ({} computed, {} from the cache, {} recomputed: cached by another engine), front of {} designs; outputs in {}",
        report.levels.len(),
        report.history.evaluations(),
        report.computed,
        report.from_cache,
        report.stale,
        report.front.len(),
        dirs.out.display()
    );
    Ok(report)
}
