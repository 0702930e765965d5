//! `mbopt search STUDY.toml`: the design search of a study (`study::search::run_search`) through the
//! evaluation cache, written by `outputs::search` into the study's output_dir. A killed search resumes.

use super::progress::with_progress;
use crate::outputs::search::{summary_text, write_outputs};
use crate::pipeline::Backend;
use crate::study::executor::rounds::Recording;
use crate::study::executor::{Executor, LocalExecutor};
use crate::study::plan::StudyDirs;
use crate::study::search::{run_search, SearchReport};
use crate::study::{StudyEvaluator, StudyPlan};
use anyhow::Result;

/// Search the design space of a study file (Nelder–Mead with clarabel trust-region sub-steps, common
/// random numbers, seed spread at the anchors); outputs in the study's output_dir; a killed search
/// resumes from its cache when rerun.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    #[command(flatten)]
    pub study: super::args::StudyArgs,
}

/// Run `mbopt search`.
pub fn run(args: &Args) -> Result<()> {
    let (plan, dirs, backend) = args.study.load()?;
    let slurm = args.study.slurm(&plan, &dirs)?;
    execute_with(&plan, &dirs, &backend, slurm.map(|e| Box::new(e) as _))?;
    Ok(())
}

/// Searches `plan` with `backend` behind the cache in `dirs`, writes the outputs and prints the summary's
/// head (tests inject an analytic backend here).
pub fn execute(plan: &StudyPlan, dirs: &StudyDirs, backend: &dyn Backend) -> Result<SearchReport> {
    execute_with(plan, dirs, backend, None)
}

/// As [`execute`], with the rounds run by `executor` (`None`: in this process).
pub fn execute_with<'a>(
    plan: &'a StudyPlan,
    dirs: &StudyDirs,
    backend: &'a dyn Backend,
    executor: Option<Box<dyn Executor + 'a>>,
) -> Result<SearchReport> {
    let (recording, rounds) =
        Recording::new(executor.unwrap_or_else(|| Box::new(LocalExecutor::for_plan(plan))));
    let report = with_progress(
        &format!("search {}", plan.study.study.name),
        plan.search_evaluations(),
        |cb| {
            let mut ev = StudyEvaluator::new(plan, backend, &dirs.cache, cb)?;
            ev = ev.with_executor(Box::new(recording));
            run_search(&ev)
        },
    )?;
    write_outputs(plan, &report, &dirs.out)?;
    let log = rounds.lock().map(|l| l.clone()).unwrap_or_default();
    crate::outputs::cost_model::write(&dirs.out, &plan.study.study.name, &plan.file, &log)?;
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
