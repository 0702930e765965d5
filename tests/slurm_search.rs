//! A study through a real SLURM (`--executor slurm`): the one-machine cluster of `.ci/slurm-up`, started
//! here when it is not running (and stopped again if this test started it). A search whose rounds run as
//! job arrays is killed mid-run (SIGKILL), rerun, and must end with the local run's history, every
//! evaluation computed exactly once (the rerun waits for the killed run's array and submits only tasks
//! with no result). A task that fails is reported with its exit code and log and retried.
//!
//! The array tasks run this test binary's ignored test `child_eval_task`, which is `mbopt eval` with the
//! analytic backend of `tests/common` (`mbopt::commands::eval::execute`): the SLURM plumbing, the request
//! files and the cache are the real ones; the physics is not tested here (a micro DEM evaluation costs
//! minutes on the 2-core CI machine).

mod common;

use clap::Parser;
use common::{root, synthetic_study as study, SyntheticBackend};
use mbopt::commands::eval;
use mbopt::config::executor::{ExecutorKind, ExecutorSection};
use mbopt::pipeline::EvalRequest;
use mbopt::store::Evaluations;
use mbopt::study::executor::slurm::{RoundRecord, SlurmExecutor};
use mbopt::study::executor::Executor;
use mbopt::study::StudyPlan;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Read by this test binary only, never by mbopt: the arguments of an array task (one per line), the
/// study and task program of the child search.
const EVAL_ARGS: &str = "MBOPT_TEST_EVAL_ARGS";
const CHILD_STUDY: &str = "MBOPT_TEST_SLURM_STUDY";
const CHILD_PROGRAM: &str = "MBOPT_TEST_SLURM_PROGRAM";

fn synthetic() -> SyntheticBackend {
    SyntheticBackend {
        delay: Duration::ZERO,
    }
}

#[derive(Parser)]
struct EvalCli {
    #[command(flatten)]
    args: eval::Args,
}

/// An array task: `mbopt eval` with the analytic backend (does nothing when run on its own).
#[test]
#[ignore = "run by SLURM array tasks"]
fn child_eval_task() {
    let Ok(lines) = std::env::var(EVAL_ARGS) else {
        return;
    };
    let cli = EvalCli::parse_from(lines.lines());
    if let Err(e) = eval::execute(&cli.args, &synthetic()) {
        eprintln!("error: {e}");
        std::process::exit(e.code);
    }
}

/// The child search process of the kill test (does nothing when run on its own).
#[test]
#[ignore = "run by its parent test as a child process"]
fn child_slurm_search() {
    let (Ok(study), Ok(program)) = (std::env::var(CHILD_STUDY), std::env::var(CHILD_PROGRAM))
    else {
        return;
    };
    search(Path::new(&study), Some(Path::new(&program))).unwrap();
}

/// A task program: this binary's `child_eval_task` with the task's arguments; `prelude` runs first.
fn task_program(dir: &Path, name: &str, prelude: &str) -> PathBuf {
    let p = dir.join(name);
    let exe = std::env::current_exe().unwrap();
    std::fs::write(
        &p,
        format!(
            "#!/bin/sh\n{prelude}\n{EVAL_ARGS}=\"$(printf '%s\\n' \"$@\")\" exec '{}' --exact child_eval_task --ignored --test-threads=1 --nocapture\n",
            exe.display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&p).status().unwrap();
    p
}

fn slurm_section(retries: u32) -> ExecutorSection {
    ExecutorSection {
        kind: Some(ExecutorKind::Slurm),
        retries: Some(retries),
        poll_s: Some(0.2),
        ..ExecutorSection::default()
    }
}

/// `mbopt search` on the analytic backend, locally or through SLURM with task program `program`.
fn search(study: &Path, program: Option<&Path>) -> anyhow::Result<Value> {
    let plan = StudyPlan::load(study)?;
    let dirs = plan.dirs(None, None);
    let executor: Option<Box<dyn Executor>> = program.map(|p| {
        Box::new(SlurmExecutor::new(
            &slurm_section(1),
            vec![p.display().to_string()],
            &dirs.out.join("slurm"),
            &dirs.beds,
        )) as _
    });
    mbopt::commands::search::execute_with(&plan, &dirs, &synthetic(), executor)?;
    Ok(serde_json::from_str(&std::fs::read_to_string(
        dirs.out.join("summary.json"),
    )?)?)
}

/// Cache entries (`<request key>/<key>.json`) below `dir`.
fn cache_entries(dir: &Path) -> usize {
    let Ok(d) = std::fs::read_dir(dir) else {
        return 0;
    };
    d.filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| {
            std::fs::read_dir(e.path()).map_or(0, |f| {
                f.filter_map(|x| x.ok())
                    .filter(|x| x.file_name().to_string_lossy().ends_with(".json"))
                    .count()
            })
        })
        .sum()
}

/// Every round record below a SLURM work dir.
fn rounds(work: &Path) -> Vec<RoundRecord> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(work).into_iter().flatten().flatten() {
        if let Ok(t) = std::fs::read_to_string(e.path().join("round.json")) {
            out.push(serde_json::from_str(&t).unwrap());
        }
    }
    out
}

/// The parts of a report that must repeat exactly.
fn result_of(s: &Value) -> Value {
    serde_json::json!([
        s["history"],
        s["best_x"],
        s["best_fresh"],
        s["seed_spread"],
        s["result"],
        s["literature"]["objective"],
        s["modified"]["objective"]
    ])
}

/// Makes sure a cluster answers: `sinfo` as configured, else `.ci/slurm-up` (whose SLURM_CONF this
/// process then uses). Returns whether this test started the daemons (and so stops them).
fn ensure_slurm() -> bool {
    let idle = || {
        Command::new("sinfo")
            .args(["-h", "-o", "%T"])
            .output()
            .is_ok_and(|o| {
                o.status.success() && String::from_utf8_lossy(&o.stdout).contains("idle")
            })
    };
    if idle() {
        return false;
    }
    let o = Command::new(root().join(".ci/slurm-up")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), ".ci/slurm-up failed: {err}");
    let out = String::from_utf8_lossy(&o.stdout);
    let conf = out
        .lines()
        .find_map(|l| l.strip_prefix("export SLURM_CONF="))
        .unwrap_or_else(|| panic!("no SLURM_CONF from .ci/slurm-up: {out}"));
    // The only test of this binary that runs by default sets it before any thread of its own starts.
    std::env::set_var("SLURM_CONF", conf.trim());
    assert!(idle(), "the cluster of .ci/slurm-up does not answer");
    err.contains("cluster up")
}

#[test]
fn slurm_search_killed_and_resumed_ends_as_the_local_run() {
    let started = ensure_slurm();
    let dir = tempfile::tempdir().unwrap();
    // Local reference.
    let want = search(&study(&dir.path().join("local"), 10), None).unwrap();
    let total = want["computed"].as_u64().unwrap() as usize;
    assert_eq!(want["executor"], "local");
    // Through SLURM, killed once 8 evaluations are in the cache.
    let p = study(&dir.path().join("slurm"), 10);
    let program = task_program(dir.path(), "task.sh", "");
    let cache = dir.path().join("slurm/out/cache");
    let t0 = Instant::now();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_slurm_search",
            "--ignored",
            "--test-threads=1",
        ])
        .env(CHILD_STUDY, &p)
        .env(CHILD_PROGRAM, &program)
        .stdout(std::fs::File::create(dir.path().join("child.log")).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    while cache_entries(&cache) < 8 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no progress on SLURM"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the SLURM search ended early: {}",
            std::fs::read_to_string(dir.path().join("child.log")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = cache_entries(&cache);
    assert!(done < total, "killed before the end ({done} of {total})");
    assert!(!dir.path().join("slurm/out/summary.json").exists());
    let got = search(&p, Some(&program)).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    assert_eq!(got["executor"], "slurm");
    assert_eq!(
        result_of(&got),
        result_of(&want),
        "SLURM and local runs differ"
    );
    assert_eq!(cache_entries(&cache), total);
    // Every evaluation was submitted once: the rerun waited for the killed run's array and submitted
    // only the tasks with no result.
    let records = rounds(&dir.path().join("slurm/out/slurm"));
    let submitted: usize = records
        .iter()
        .flat_map(|r| &r.submissions)
        .map(|s| s.tasks.len())
        .sum();
    assert_eq!(submitted, total, "tasks submitted over both runs");
    assert!(records.iter().all(|r| r.failures.is_empty()));
    let subs: Vec<_> = records.iter().flat_map(|r| &r.submissions).collect();
    let mean = |f: fn(&mbopt::study::executor::slurm::Submission) -> f64| {
        subs.iter().map(|s| f(s)).sum::<f64>() / subs.len() as f64
    };
    eprintln!(
        "SLURM search: {} rounds, {} submissions, {total} evaluations, {wall:.1} s in all; per submission: \
         sbatch {:.3} s, wait {:.2} s; collect {:.3} s per round",
        records.len(),
        subs.len(),
        mean(|s| s.submit_s),
        mean(|s| s.wait_s),
        records.iter().map(|r| r.collect_s).sum::<f64>() / records.len() as f64
    );

    // A task that fails once is reported with its exit code and log, and resubmitted.
    let req = EvalRequest::load(&root().join("docs/eval-request.example.json")).unwrap();
    let once = task_program(
        dir.path(),
        "fail-once.sh",
        &format!(
            "m='{}'; if [ ! -e \"$m\" ]; then touch \"$m\"; echo 'boom' >&2; exit 4; fi",
            dir.path().join("failed-once").display()
        ),
    );
    let backend = synthetic();
    let run = |program: &Path, retries: u32, name: &str| {
        let evaluations =
            Evaluations::open(&dir.path().join(name).join("cache"), &backend).unwrap();
        let ex = SlurmExecutor::new(
            &slurm_section(retries),
            vec![program.display().to_string()],
            &dir.path().join(name).join("slurm"),
            &dir.path().join("beds"),
        );
        let r = ex.answer(&evaluations, std::slice::from_ref(&req), &|_, _| {});
        (r, rounds(&dir.path().join(name).join("slurm")))
    };
    let (answers, records) = run(&once, 1, "retry");
    assert!(answers[0]
        .as_ref()
        .is_ok_and(|a| a.result.is_ok() && a.computed == 1));
    let f = &records[0].failures;
    assert_eq!(f.len(), 1, "{records:?}");
    assert_eq!(f[0].exit_code, Some(4));
    assert!(std::fs::read_to_string(&f[0].log).unwrap().contains("boom"));
    assert_eq!(records[0].submissions.len(), 2);
    // Always failing, no retry: the error names the exit code and the log.
    let always = task_program(dir.path(), "fail.sh", "echo 'boom' >&2; exit 4");
    let (answers, _) = run(&always, 0, "fail");
    let e = answers[0].as_ref().unwrap_err().to_string();
    assert!(e.contains("exit code 4") && e.contains(".log"), "{e}");
    if started {
        Command::new(root().join(".ci/slurm-down"))
            .status()
            .unwrap();
    }
}
