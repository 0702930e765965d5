//! `[executor]` of a study file, and the same settings from the command line (`--executor`,
//! `--slurm-*`): where a study's evaluations run. The local executor (default) runs them in this process;
//! the SLURM executor submits each round's pending evaluations as one job array (`crate::study::executor`).
//! The executor never changes a result, only where and when it is computed.

use super::validate::Checker;
use super::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which executor runs a study's evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ExecutorKind {
    /// In this process, `study.parallel_evaluations` at a time.
    #[default]
    Local,
    /// One SLURM job array per round, each task `mbopt eval REQUEST --eval-cache CACHE`.
    Slurm,
}

/// `[executor]`: every field optional; a command-line flag overrides the field.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutorSection {
    /// `local` (default) or `slurm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<ExecutorKind>,
    /// `sbatch --partition` [default: the cluster's default partition].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partition: Option<String>,
    /// `sbatch --time` of one task, e.g. `"00:30:00"` [default: the partition's].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// `sbatch --cpus-per-task` (the DEM uses every CPU it is given) [default: the cluster's, usually 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpus_per_task: Option<u32>,
    /// Further `sbatch` arguments, e.g. `["--mem=4G", "--account=agri"]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sbatch_args: Vec<String>,
    /// How often a task with no result after its job ended is resubmitted [default 2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retries: Option<u32>,
    /// Seconds between two `squeue` polls [default 2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poll_s: Option<f64>,
}

/// Default retries of a failed task.
pub const DEFAULT_RETRIES: u32 = 2;
/// Default seconds between `squeue` polls.
pub const DEFAULT_POLL_S: f64 = 2.0;

impl ExecutorSection {
    /// `self` with every field that `over` sets replaced (command line over study file); sbatch
    /// arguments are appended.
    pub fn overridden_by(&self, over: &ExecutorSection) -> ExecutorSection {
        let mut sbatch_args = self.sbatch_args.clone();
        sbatch_args.extend(over.sbatch_args.iter().cloned());
        ExecutorSection {
            kind: over.kind.or(self.kind),
            partition: over.partition.clone().or_else(|| self.partition.clone()),
            time: over.time.clone().or_else(|| self.time.clone()),
            cpus_per_task: over.cpus_per_task.or(self.cpus_per_task),
            sbatch_args,
            retries: over.retries.or(self.retries),
            poll_s: over.poll_s.or(self.poll_s),
        }
    }

    /// Range checks; `path` (the study file, or `<command line>`) names the fields in errors.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let mut c = Checker::new(path);
        let word = |s: &Option<String>| {
            s.as_ref()
                .is_none_or(|s| !s.is_empty() && !s.chars().any(char::is_whitespace))
        };
        c.rule(
            word(&self.partition),
            "executor.partition",
            format!("{:?}", self.partition),
            "a partition name: not empty, no spaces",
        )
        .rule(
            word(&self.time),
            "executor.time",
            format!("{:?}", self.time),
            "an sbatch time limit such as \"00:30:00\": not empty, no spaces",
        );
        if let Some(n) = self.cpus_per_task {
            c.int_range("executor.cpus_per_task", n as u64, 1, 4096);
        }
        c.int_range(
            "executor.retries",
            self.retries.unwrap_or(DEFAULT_RETRIES) as u64,
            0,
            100,
        )
        .range(
            "executor.poll_s",
            self.poll_s.unwrap_or(DEFAULT_POLL_S),
            0.05,
            600.0,
            "s",
        );
        for (i, a) in self.sbatch_args.iter().enumerate() {
            c.rule(
                a.starts_with('-'),
                &format!("executor.sbatch_args[{i}]"),
                format!("{a:?}"),
                "an sbatch option such as \"--mem=4G\"",
            );
        }
        c.finish()
    }
}
