//! `rounds.json` and `cost_model.{json,md}` of a study run: the rounds the study ran
//! (`study::executor::rounds`) and the wall time the same study would take on more task slots.

use crate::pipeline::Provenance;
use crate::study::executor::rounds::{log_shape, predict_wall_s, RoundLog};
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// Task slots the model is evaluated at.
pub const SLOTS: [usize; 8] = [1, 2, 4, 8, 16, 32, 64, 128];

/// Per-round overhead of the SLURM executor [s]: on the one-machine cluster of `.ci/slurm-up` a round of
/// tasks that take no time spent 0.015 s in `sbatch`, 2.8 s from submission until the array had left the
/// queue (scheduling, task start, polling every 0.2 s) and 0.001 s collecting; the default 2 s poll adds
/// 1 s on average. A shared cluster's queue wait comes on top.
pub const SLURM_ROUND_OVERHEAD_S: f64 = 4.0;

/// One row of the model.
#[derive(Clone, Debug, Serialize)]
pub struct Prediction {
    pub slots: usize,
    /// Local executor (no per-round overhead) [s].
    pub local_wall_s: f64,
    /// SLURM job arrays ([`SLURM_ROUND_OVERHEAD_S`] per round) [s].
    pub slurm_wall_s: f64,
}

/// The cost model of one run.
#[derive(Clone, Debug, Serialize)]
pub struct CostModel {
    pub provenance: Provenance,
    pub study: String,
    /// Executor of the run that logged the rounds.
    pub executor: String,
    /// Rounds with at least one new evaluation.
    pub rounds: usize,
    pub evaluations: usize,
    pub widest_round: usize,
    /// Σ evaluation wall times (the one-slot work) [s].
    pub work_s: f64,
    /// Wall time of this run's rounds [s] (≈ 0 for a run served by the cache).
    pub run_wall_s: f64,
    pub slurm_round_overhead_s: f64,
    pub predictions: Vec<Prediction>,
}

/// The model of `log` at [`SLOTS`].
pub fn cost_model(study: &str, log: &RoundLog) -> CostModel {
    let (rounds, evaluations, widest_round) = log_shape(log);
    CostModel {
        provenance: Provenance::current(),
        study: study.to_string(),
        executor: log.executor.clone(),
        rounds,
        evaluations,
        widest_round,
        work_s: predict_wall_s(log, 1, 0.0),
        run_wall_s: log.rounds.iter().map(|r| r.run_wall_s).sum(),
        slurm_round_overhead_s: SLURM_ROUND_OVERHEAD_S,
        predictions: SLOTS
            .iter()
            .map(|&s| Prediction {
                slots: s,
                local_wall_s: predict_wall_s(log, s, 0.0),
                slurm_wall_s: predict_wall_s(log, s, SLURM_ROUND_OVERHEAD_S),
            })
            .collect(),
    }
}

/// The model as markdown.
pub fn markdown(m: &CostModel) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Cost model: {}\n", m.study);
    let _ = writeln!(
        s,
        "{} rounds, {} evaluations (widest round {}), {:.0} s of evaluation work (logged by the {} executor; \
         this run's rounds took {:.0} s). Predicted wall time on more task slots: each round waits for its \
         slowest slot (longest-first scheduling of its new evaluations), plus {:.1} s per round on SLURM. \
         Evaluation times are those measured here; a round never runs faster than its longest evaluation, \
         so slots beyond the widest round gain nothing.\n",
        m.rounds,
        m.evaluations,
        m.widest_round,
        m.work_s,
        m.executor,
        m.run_wall_s,
        m.slurm_round_overhead_s
    );
    let _ = writeln!(s, "| task slots | local [min] | SLURM [min] | speed-up |");
    let _ = writeln!(s, "|---|---|---|---|");
    let w1 = m.predictions.first().map_or(0.0, |p| p.slurm_wall_s);
    for p in &m.predictions {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} | {:.2}× |",
            p.slots,
            p.local_wall_s / 60.0,
            p.slurm_wall_s / 60.0,
            if p.slurm_wall_s > 0.0 {
                w1 / p.slurm_wall_s
            } else {
                1.0
            }
        );
    }
    let _ = writeln!(s, "\n{}", m.provenance.line());
    s
}

/// `rounds.json`: the round log with the provenance and the study file it belongs to (the log's own fields
/// stay at the top level, so the file reads back as a [`RoundLog`]).
#[derive(Serialize)]
struct RoundsFile<'a> {
    provenance: Provenance,
    study: &'a str,
    study_file: &'a Path,
    #[serde(flatten)]
    log: &'a RoundLog,
}

/// Writes `rounds.json`, `cost_model.json` and `cost_model.md` into `out`; `study_file` is the study
/// they belong to (its fidelity and seeds are in the `summary.json` beside them).
pub fn write(out: &Path, study: &str, study_file: &Path, log: &RoundLog) -> Result<()> {
    std::fs::create_dir_all(out)?;
    crate::io::write_json(
        &out.join("rounds.json"),
        &RoundsFile {
            provenance: Provenance::current(),
            study,
            study_file,
            log,
        },
    )?;
    let m = cost_model(study, log);
    crate::io::write_json(&out.join("cost_model.json"), &m)?;
    crate::io::write_text(&out.join("cost_model.md"), &markdown(&m))?;
    Ok(())
}
