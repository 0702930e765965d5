//! Arguments several commands share (clap `Args` flattened into theirs).

use crate::config::executor::{ExecutorKind, ExecutorSection};
use crate::pipeline::{Checkpoints, DemBackend};
use crate::study::executor::slurm::SlurmExecutor;
use crate::study::plan::StudyDirs;
use crate::study::StudyPlan;
use anyhow::Result;
use std::path::{Path, PathBuf};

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
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[command(flatten)]
    pub executor: ExecutorArgs,
}

/// `--checkpoint-every-s S`, on the commands that keep an evaluation cache.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct CheckpointArgs {
    /// Wall time between checkpoints of a running evaluation and of a bed being settled [s], 0 (no
    /// checkpoints written) or 1 … 1e6; a killed run, rerun with the same command, resumes from its
    /// checkpoint with the same result bits.
    #[arg(long, value_name = "S", default_value_t = crate::pipeline::DEFAULT_CHECKPOINT_EVERY_S,
          value_parser = checkpoint_every_s)]
    pub checkpoint_every_s: f64,
}

fn checkpoint_every_s(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v == 0.0 || (1.0..=1e6).contains(&v) => Ok(v),
        _ => Err(format!(
            "`{text}` is not a checkpoint interval: allowed 0 (off) or 1 … 1000000 s of wall time"
        )),
    }
}

impl CheckpointArgs {
    /// Checkpoints kept in the evaluation cache `eval_cache`.
    pub fn in_cache(&self, eval_cache: &Path) -> Checkpoints {
        Checkpoints {
            dir: eval_cache.to_path_buf(),
            every_s: self.checkpoint_every_s,
        }
    }
}

impl StudyArgs {
    /// The SLURM executor when the flags or the study's `[executor]` choose it (rounds kept in
    /// `<output_dir>/slurm`).
    pub fn slurm(&self, plan: &StudyPlan, dirs: &StudyDirs) -> Result<Option<SlurmExecutor>> {
        self.executor.slurm(
            plan.study.executor.as_ref(),
            &dirs.out.join("slurm"),
            &dirs.beds,
        )
    }

    /// The validated plan, its directories and the DEM backend with the plan's bed cache.
    pub fn load(&self) -> Result<(StudyPlan, StudyDirs, DemBackend)> {
        let plan = StudyPlan::load(&self.study)?;
        let dirs = plan.dirs(self.bed_cache.as_deref(), self.eval_cache.as_deref());
        let backend = DemBackend {
            bed_dir: Some(dirs.beds.clone()),
            checkpoints: Some(self.checkpoint.in_cache(&dirs.cache)),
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
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
    #[command(flatten)]
    pub executor: ExecutorArgs,
}

impl CacheArgs {
    /// The DEM backend with this bed cache, checkpointing into the evaluation cache.
    pub fn backend(&self) -> DemBackend {
        DemBackend {
            bed_dir: Some(self.bed_cache.clone()),
            checkpoints: Some(self.checkpoint.in_cache(&self.eval_cache)),
        }
    }

    /// The SLURM executor when the flags choose it (rounds kept in `work_dir`).
    pub fn slurm(&self, work_dir: &Path) -> Result<Option<SlurmExecutor>> {
        self.executor.slurm(None, work_dir, &self.bed_cache)
    }
}

/// Where the evaluations run (README "Running on a cluster"); flags override a study's `[executor]`.
#[derive(clap::Args, Debug, Default)]
pub struct ExecutorArgs {
    /// `local`: in this process (default); `slurm`: each round's evaluations as one SLURM job array of
    /// `mbopt eval` tasks into the evaluation cache.
    #[arg(long, value_enum)]
    pub executor: Option<ExecutorKind>,
    /// sbatch --partition.
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// sbatch --time of one task, e.g. 00:30:00.
    #[arg(long)]
    pub slurm_time: Option<String>,
    /// sbatch --cpus-per-task (the DEM uses every CPU it is given).
    #[arg(long)]
    pub slurm_cpus_per_task: Option<u32>,
    /// A further sbatch argument, repeatable: --slurm-sbatch-arg=--mem=4G.
    #[arg(long = "slurm-sbatch-arg", allow_hyphen_values = true)]
    pub slurm_sbatch_args: Vec<String>,
    /// Resubmissions of a task that ended without a result [default 2].
    #[arg(long)]
    pub slurm_retries: Option<u32>,
    /// Seconds between squeue polls [default 2].
    #[arg(long)]
    pub slurm_poll_s: Option<f64>,
}

impl ExecutorArgs {
    /// The flags as an `[executor]` section.
    pub fn section(&self) -> ExecutorSection {
        ExecutorSection {
            kind: self.executor,
            partition: self.slurm_partition.clone(),
            time: self.slurm_time.clone(),
            cpus_per_task: self.slurm_cpus_per_task,
            sbatch_args: self.slurm_sbatch_args.clone(),
            retries: self.slurm_retries,
            poll_s: self.slurm_poll_s,
        }
    }

    /// The SLURM executor of `file` overridden by the flags, if they choose `slurm`; tasks run this
    /// binary and share `bed_cache`.
    pub fn slurm(
        &self,
        file: Option<&ExecutorSection>,
        work_dir: &Path,
        bed_cache: &Path,
    ) -> Result<Option<SlurmExecutor>> {
        let s = file
            .cloned()
            .unwrap_or_default()
            .overridden_by(&self.section());
        s.validate(Path::new("[executor] with the --slurm-* flags"))?;
        if s.kind != Some(ExecutorKind::Slurm) {
            return Ok(None);
        }
        let exe = std::env::current_exe()?;
        let mut ex = SlurmExecutor::new(&s, vec![exe.display().to_string()], work_dir, bed_cache);
        ex.on_event = Box::new(|m| eprintln!("{m}"));
        Ok(Some(ex))
    }
}
