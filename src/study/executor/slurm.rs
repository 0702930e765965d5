//! The SLURM executor: a round's requests that have no answer in the evaluation cache are written as
//! request files and submitted as one job array (`sbatch --array`); task `i` runs
//! `mbopt eval <round>/requests/<i>.json --eval-cache CACHE --bed-cache BEDS`. The executor polls `squeue`
//! (no accounting needed) until the array has left the queue, then reads every answer from the cache.
//!
//! A round is one batch of requests (task `i` = the batch's `i`-th distinct request) and lives in
//! `<work dir>/round-<id>/`, where the id is a hash of the work dir, the cache and the batch's request keys:
//! a rerun of an interrupted study proposes the same batch, so it reaches the same round, waits for the
//! round's array if it is still queued or running (job name `mbopt-<id>`), and submits only the tasks that
//! still have no result. A task whose job ended without a result is reported with its exit code (written by the job
//! script to `status/<i>.rc`) and its log (`logs/<i>-<job id>.log`), and resubmitted up to `retries`
//! times. `round.json` records every submission, every failure and the submit, wait and collect times.

use super::{cache_error, Executor, OnAnswer};
use crate::config::executor::{ExecutorSection, DEFAULT_POLL_S, DEFAULT_RETRIES};
use crate::optimize::EvalError;
use crate::pipeline::request_file::parse_request;
use crate::pipeline::EvalRequest;
use crate::store::canonical::{request_key, sha256_hex};
use crate::store::{Answer, Evaluations};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The SLURM executor's settings and where it keeps its rounds.
pub struct SlurmExecutor {
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    pub sbatch_args: Vec<String>,
    pub retries: u32,
    pub poll: Duration,
    /// The program a task runs, with leading arguments: the mbopt binary (`std::env::current_exe`).
    pub program: Vec<String>,
    /// Rounds' request files, job scripts, logs and records.
    pub work_dir: PathBuf,
    /// The bed cache the tasks share.
    pub bed_cache: PathBuf,
    /// Progress messages (submissions, failures, round times).
    pub on_event: Box<dyn Fn(&str) + Sync + Send>,
}

/// One task of a round.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Task {
    /// Array index (1-based).
    pub task: usize,
    pub request_key: String,
}

/// One `sbatch` of a round.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Submission {
    pub job_id: String,
    pub tasks: Vec<usize>,
    pub submit_s: f64,
    pub wait_s: f64,
}

/// A task whose job ended with no result in the cache.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Failure {
    pub job_id: String,
    pub task: usize,
    /// The exit code of `mbopt eval` (`None`: the task never finished its script: killed, timed out).
    pub exit_code: Option<i32>,
    pub log: PathBuf,
}

/// `round.json`: what happened to a round, over every run that reached it.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RoundRecord {
    pub round: String,
    pub job_name: String,
    pub tasks: Vec<Task>,
    pub submissions: Vec<Submission>,
    pub failures: Vec<Failure>,
    /// Time spent waiting for an array of an earlier run of this round [s].
    #[serde(default)]
    pub adopted_wait_s: f64,
    /// Time to read the answers from the cache at the end of the last run [s].
    #[serde(default)]
    pub collect_s: f64,
}

fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

fn backend_error(reason: String) -> EvalError {
    EvalError::Backend { reason }
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> EvalError {
    backend_error(format!("{}: {e}", path.display()))
}

impl SlurmExecutor {
    /// The executor of `section` (study file and flags merged); tasks run `program` and share `bed_cache`;
    /// rounds are kept in `work_dir`.
    pub fn new(
        section: &ExecutorSection,
        program: Vec<String>,
        work_dir: &Path,
        bed_cache: &Path,
    ) -> SlurmExecutor {
        SlurmExecutor {
            partition: section.partition.clone(),
            time: section.time.clone(),
            cpus_per_task: section.cpus_per_task,
            sbatch_args: section.sbatch_args.clone(),
            retries: section.retries.unwrap_or(DEFAULT_RETRIES),
            poll: Duration::from_secs_f64(section.poll_s.unwrap_or(DEFAULT_POLL_S)),
            program,
            work_dir: absolute(work_dir),
            bed_cache: absolute(bed_cache),
            on_event: Box::new(|_| {}),
        }
    }

    fn job_script(&self, dir: &Path, cache: &Path) -> String {
        let program: Vec<String> = self.program.iter().map(|a| quote(a)).collect();
        format!(
            "#!/bin/sh\n\
             # mbopt evaluation round: array task N evaluates requests/N.json into the evaluation cache.\n\
             d={dir}\n\
             t=\"${{SLURM_ARRAY_TASK_ID:?not a SLURM array task}}\"\n\
             rm -f \"$d/status/$t.rc\"\n\
             {program} eval \"$d/requests/$t.json\" --eval-cache {cache} --bed-cache {beds}\n\
             rc=$?\n\
             echo \"$rc\" > \"$d/status/$t.rc.tmp\" && mv -f \"$d/status/$t.rc.tmp\" \"$d/status/$t.rc\"\n\
             exit \"$rc\"\n",
            dir = quote(&dir.display().to_string()),
            program = program.join(" "),
            cache = quote(&cache.display().to_string()),
            beds = quote(&self.bed_cache.display().to_string()),
        )
    }

    /// Writes the round's request files (checked to read back as the same request) and job script.
    fn prepare(
        &self,
        dir: &Path,
        cache: &Path,
        pending: &[(String, &EvalRequest)],
    ) -> Result<(), EvalError> {
        for sub in ["requests", "status", "logs"] {
            let p = dir.join(sub);
            std::fs::create_dir_all(&p).map_err(|e| io_error(&p, e))?;
        }
        for (i, (key, req)) in pending.iter().enumerate() {
            let p = dir.join("requests").join(format!("{}.json", i + 1));
            crate::io::write_json(&p, req).map_err(|e| io_error(&p, e))?;
            let text = std::fs::read_to_string(&p).map_err(|e| io_error(&p, e))?;
            let back = parse_request(&text, &p).map_err(|e| io_error(&p, format!("{e:#}")))?;
            let back_key = request_key(&back).map_err(|e| io_error(&p, e))?;
            if &back_key.0 != key {
                return Err(io_error(&p, "does not read back as the same request"));
            }
        }
        let script = dir.join("job.sh");
        crate::io::write_text(&script, &self.job_script(dir, cache))
            .map_err(|e| io_error(&script, e))?;
        Ok(())
    }

    /// `sbatch` of `tasks`; the job id.
    fn submit(&self, dir: &Path, name: &str, tasks: &[usize]) -> Result<String, EvalError> {
        let list: Vec<String> = tasks.iter().map(|t| t.to_string()).collect();
        let mut cmd = Command::new("sbatch");
        cmd.arg("--parsable")
            .arg(format!("--job-name={name}"))
            .arg(format!("--array={}", list.join(",")))
            .arg(format!("--chdir={}", dir.display()))
            .arg(format!("--output={}/logs/%a-%A.log", dir.display()));
        if let Some(p) = &self.partition {
            cmd.arg(format!("--partition={p}"));
        }
        if let Some(t) = &self.time {
            cmd.arg(format!("--time={t}"));
        }
        if let Some(n) = self.cpus_per_task {
            cmd.arg(format!("--cpus-per-task={n}"));
        }
        cmd.args(&self.sbatch_args).arg(dir.join("job.sh"));
        let out = cmd
            .output()
            .map_err(|e| backend_error(format!("cannot run sbatch (is SLURM installed?): {e}")))?;
        if !out.status.success() {
            return Err(backend_error(format!(
                "sbatch failed ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let id = text.trim().split(';').next().unwrap_or("").to_string();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            return Err(backend_error(format!("sbatch printed no job id: {text:?}")));
        }
        Ok(id)
    }

    /// Waits until no job named `name` is queued or running; whether there was one.
    fn wait(&self, name: &str) -> Result<bool, EvalError> {
        let mut errors = 0;
        let mut seen = false;
        loop {
            let out = Command::new("squeue")
                .args(["-h", "-o", "%i", &format!("--name={name}")])
                .output()
                .map_err(|e| backend_error(format!("cannot run squeue: {e}")))?;
            if out.status.success() {
                if String::from_utf8_lossy(&out.stdout).trim().is_empty() {
                    return Ok(seen);
                }
                seen = true;
                errors = 0;
            } else {
                errors += 1;
                if errors >= 30 {
                    return Err(backend_error(format!(
                        "squeue failed {errors} times in a row: {}",
                        String::from_utf8_lossy(&out.stderr).trim()
                    )));
                }
            }
            std::thread::sleep(self.poll);
        }
    }

    fn answered(evaluations: &Evaluations, req: &EvalRequest) -> bool {
        matches!(evaluations.lookup(req), Ok(Some(_)))
    }

    /// Runs the requests of a round (distinct, in batch order) until each has an answer in the cache,
    /// or fails.
    fn run_round(
        &self,
        evaluations: &Evaluations,
        pending: &[(String, &EvalRequest)],
    ) -> Result<PathBuf, EvalError> {
        let cache = absolute(evaluations.dir());
        let mut keys: Vec<&str> = pending.iter().map(|(k, _)| k.as_str()).collect();
        keys.sort_unstable();
        let id = sha256_hex(&format!(
            "{}\n{}\n{}",
            self.work_dir.display(),
            cache.display(),
            keys.join("\n")
        ))[..16]
            .to_string();
        let dir = self.work_dir.join(format!("round-{id}"));
        let name = format!("mbopt-{id}");
        let record_path = dir.join("round.json");
        let mut record: RoundRecord = std::fs::read_to_string(&record_path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let tasks: Vec<Task> = pending
            .iter()
            .enumerate()
            .map(|(i, (k, _))| Task {
                task: i + 1,
                request_key: k.clone(),
            })
            .collect();
        if record.tasks != tasks {
            record = RoundRecord::default();
        }
        record.round = id.clone();
        record.job_name = name.clone();
        record.tasks = tasks;
        self.prepare(&dir, &cache, pending)?;
        let save = |r: &RoundRecord| {
            crate::io::write_json(&record_path, r).map_err(|e| io_error(&record_path, e))
        };
        // An array of an earlier, interrupted run of this round may still be queued or running.
        let t = Instant::now();
        if self.wait(&name)? {
            record.adopted_wait_s += t.elapsed().as_secs_f64();
            (self.on_event)(&format!(
                "slurm round {id}: waited {:.1} s for the array an earlier run submitted",
                t.elapsed().as_secs_f64()
            ));
        }
        let mut attempt = 0;
        loop {
            let missing: Vec<usize> = pending
                .iter()
                .enumerate()
                .filter(|(_, (_, q))| !Self::answered(evaluations, q))
                .map(|(i, _)| i + 1)
                .collect();
            if let Some(last) = record.submissions.last().filter(|_| attempt > 0) {
                let job = last.job_id.clone();
                for &task in &missing {
                    let exit_code = std::fs::read_to_string(dir.join(format!("status/{task}.rc")))
                        .ok()
                        .and_then(|t| t.trim().parse().ok());
                    let log = dir.join(format!("logs/{task}-{job}.log"));
                    (self.on_event)(&format!(
                        "slurm round {id}: task {task} (job {job}) ended without a result: {}, log {}",
                        exit_code.map_or("no exit status (killed or timed out)".into(), |c: i32| {
                            format!("exit code {c}")
                        }),
                        log.display()
                    ));
                    record.failures.push(Failure {
                        job_id: job.clone(),
                        task,
                        exit_code,
                        log,
                    });
                }
                save(&record)?;
            }
            if missing.is_empty() {
                break;
            }
            if attempt > self.retries as usize {
                let n = missing.len();
                let detail: Vec<String> = record
                    .failures
                    .iter()
                    .rev()
                    .take(n)
                    .map(|f| {
                        format!(
                            "task {} exit code {} (log {})",
                            f.task,
                            f.exit_code.map_or("none".into(), |c| c.to_string()),
                            f.log.display()
                        )
                    })
                    .collect();
                return Err(backend_error(format!(
                    "slurm round {id}: {n} task(s) without a result after {} retries: {}",
                    self.retries,
                    detail.join("; ")
                )));
            }
            for &task in &missing {
                let _ = std::fs::remove_file(dir.join(format!("status/{task}.rc")));
            }
            let t = Instant::now();
            let job_id = self.submit(&dir, &name, &missing)?;
            let submit_s = t.elapsed().as_secs_f64();
            record.submissions.push(Submission {
                job_id: job_id.clone(),
                tasks: missing.clone(),
                submit_s,
                wait_s: 0.0,
            });
            save(&record)?;
            (self.on_event)(&format!(
                "slurm round {id}: submitted job {job_id} with {} task(s){}",
                missing.len(),
                if attempt > 0 {
                    format!(" (retry {attempt} of {})", self.retries)
                } else {
                    String::new()
                }
            ));
            let t = Instant::now();
            self.wait(&name)?;
            if let Some(s) = record.submissions.last_mut() {
                s.wait_s = t.elapsed().as_secs_f64();
            }
            save(&record)?;
            attempt += 1;
        }
        Ok(record_path)
    }
}

impl Executor for SlurmExecutor {
    fn name(&self) -> &str {
        "slurm"
    }

    fn answer(
        &self,
        evaluations: &Evaluations,
        reqs: &[EvalRequest],
        on_answer: OnAnswer,
    ) -> Vec<Result<Answer, EvalError>> {
        let t0 = Instant::now();
        // The round: the batch's distinct requests; pending: those with no answer in the cache yet.
        let mut pending: BTreeSet<String> = BTreeSet::new();
        let mut order: Vec<(String, &EvalRequest)> = Vec::new();
        let mut keys = Vec::with_capacity(reqs.len());
        for q in reqs {
            let key = match request_key(q) {
                Ok(k) => k.0,
                Err(e) => {
                    return reqs
                        .iter()
                        .map(|_| Err(backend_error(e.to_string())))
                        .collect()
                }
            };
            if !order.iter().any(|(k, _)| *k == key) {
                if !Self::answered(evaluations, q) {
                    pending.insert(key.clone());
                }
                order.push((key.clone(), q));
            }
            keys.push(key);
        }
        let mut record_path = None;
        if !pending.is_empty() {
            match self.run_round(evaluations, &order) {
                Ok(p) => record_path = Some(p),
                Err(e) => return reqs.iter().map(|_| Err(e.clone())).collect(),
            }
        }
        let t_collect = Instant::now();
        let out: Vec<Result<Answer, EvalError>> = reqs
            .iter()
            .zip(&keys)
            .map(|(q, key)| {
                let result = evaluations
                    .lookup(q)
                    .map_err(|e| cache_error(evaluations, e))?
                    .ok_or_else(|| {
                        backend_error(format!("request {key}: no result in the cache"))
                    })?;
                let n = q.speeds_m_s.len();
                let computed = pending.contains(key);
                let a = Answer {
                    result,
                    computed: if computed { n } else { 0 },
                    cached: if computed { 0 } else { n },
                    stale: 0,
                };
                on_answer(q, &a);
                Ok(a)
            })
            .collect();
        if let Some(p) = record_path {
            let collect_s = t_collect.elapsed().as_secs_f64();
            if let Some(mut r) = std::fs::read_to_string(&p)
                .ok()
                .and_then(|t| serde_json::from_str::<RoundRecord>(&t).ok())
            {
                r.collect_s = collect_s;
                let _ = crate::io::write_json(&p, &r);
            }
            (self.on_event)(&format!(
                "slurm: {} of {} evaluation(s) computed on the cluster in {:.1} s (collect {:.3} s)",
                pending.len(),
                reqs.len(),
                t0.elapsed().as_secs_f64(),
                t_collect.elapsed().as_secs_f64()
            ));
        }
        out
    }
}
