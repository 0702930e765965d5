//! `mbopt pareto STUDY.toml`: the ε-constraint sweep of a study (`study::pareto::run_pareto`) through the
//! study's evaluation cache, written by `outputs::pareto`.

use super::progress::with_progress;
use crate::outputs::pareto::write_outputs;
use crate::pipeline::Backend;
use crate::study::executor::rounds::Recording;
use crate::study::executor::{Executor, LocalExecutor};
use crate::study::pareto::{run_pareto, ParetoReport};
use crate::study::plan::StudyDirs;
use crate::study::{StudyEvaluator, StudyPlan};
use anyhow::Result;

/// Refine a study's draft–inversion Pareto front by an ε-constraint sweep over a ladder of draft limits,
/// reusing the search's evaluation cache.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    #[command(flatten)]
    pub study: super::args::StudyArgs,
}

/// Run `mbopt pareto`.
pub fn run(args: &Args) -> Result<()> {
    let (plan, dirs, backend) = args.study.load()?;
    let slurm = args.study.slurm(&plan, &dirs)?;
    execute_with(&plan, &dirs, &backend, slurm.map(|e| Box::new(e) as _))?;
    Ok(())
}

/// Sweeps `plan` with `backend` behind the cache in `dirs` and writes the outputs (tests inject an
/// analytic backend here).
pub fn execute(plan: &StudyPlan, dirs: &StudyDirs, backend: &dyn Backend) -> Result<ParetoReport> {
    execute_with(plan, dirs, backend, None)
}

/// As [`execute`], with the rounds run by `executor` (`None`: in this process).
pub fn execute_with<'a>(
    plan: &'a StudyPlan,
    dirs: &StudyDirs,
    backend: &'a dyn Backend,
    executor: Option<Box<dyn Executor + 'a>>,
) -> Result<ParetoReport> {
    let (ladder, per) = plan.pareto_ladder()?;
    let total = 2 + ladder.len() * per;
    let (recording, rounds) =
        Recording::new(executor.unwrap_or_else(|| Box::new(LocalExecutor::for_plan(plan))));
    let report = with_progress(&format!("pareto {}", plan.study.study.name), total, |cb| {
        let mut ev = StudyEvaluator::new(plan, backend, &dirs.cache, cb)?;
        ev = ev.with_executor(Box::new(recording));
        run_pareto(&ev)
    })?;
    write_outputs(plan, &report, &dirs.out)?;
    let log = rounds.lock().map(|l| l.clone()).unwrap_or_default();
    crate::outputs::cost_model::write(&dirs.out, &plan.study.study.name, &plan.file, &log)?;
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
