//! The executor settings: a study file's `[executor]` table is checked like every other table (file, field,
//! range), the command-line flags override it, and a bad flag is refused before anything is evaluated.

use crate::common;

use mbopt::config::executor::{ExecutorKind, ExecutorSection};
use mbopt::config::study::StudyFile;
use std::path::{Path, PathBuf};
use std::process::Command;

fn study(dir: &Path, executor: &str) -> PathBuf {
    let text = format!(
        r#"{head}speeds_m_s = [1.0]
seed = 1
spread_seeds = [2]
max_evaluations = 4
output_dir = "out"

[variables]
gamma0_deg = {{ min = 22.0, max = 40.0 }}

[objective]
furrows = ["left"]
combine_furrows = "mean"
combine_speeds = "mean"

{executor}
"#,
        head = common::study_head(
            "x",
            "studies/literature-tiny.toml",
            "studies/modified-tiny.toml",
            "micro"
        ),
    );
    common::write_study(dir, &text)
}

#[test]
fn executor_table_is_read_checked_and_overridden_by_flags() {
    let dir = tempfile::tempdir().unwrap();
    let p = study(
        dir.path(),
        "[executor]\nkind = \"slurm\"\npartition = \"compute\"\ncpus_per_task = 4\nsbatch_args = [\"--mem=4G\"]\n",
    );
    let f = StudyFile::load(&p).unwrap();
    let e = f.executor.clone().unwrap();
    assert_eq!(e.kind, Some(ExecutorKind::Slurm));
    assert_eq!(e.cpus_per_task, Some(4));
    // Flags win; sbatch arguments add up.
    let flags = ExecutorSection {
        kind: Some(ExecutorKind::Local),
        cpus_per_task: Some(8),
        sbatch_args: vec!["--account=agri".into()],
        ..ExecutorSection::default()
    };
    let m = e.overridden_by(&flags);
    assert_eq!(m.kind, Some(ExecutorKind::Local));
    assert_eq!(m.cpus_per_task, Some(8));
    assert_eq!(m.partition.as_deref(), Some("compute"));
    assert_eq!(m.sbatch_args, ["--mem=4G", "--account=agri"]);
    // Bad tables name the file and the field.
    for (table, want) in [
        ("[executor]\ncpus_per_task = 0\n", "executor.cpus_per_task"),
        ("[executor]\npoll_s = 0.0\n", "executor.poll_s"),
        (
            "[executor]\nsbatch_args = [\"mem=4G\"]\n",
            "executor.sbatch_args[0]",
        ),
        ("[executor]\nkind = \"kubernetes\"\n", "kind"),
        ("[executor]\nqueue = \"x\"\n", "queue"),
    ] {
        let p = study(dir.path(), table);
        let e = StudyFile::load(&p).unwrap_err().to_string();
        assert!(
            e.contains("study.toml") && e.contains(want),
            "`{want}` not in {e}"
        );
    }
}

#[test]
fn bad_executor_flags_are_refused_before_any_evaluation() {
    let dir = tempfile::tempdir().unwrap();
    let p = study(dir.path(), "");
    for (flags, want) in [
        (
            vec!["--executor", "slurm", "--slurm-poll-s", "0"],
            "executor.poll_s",
        ),
        (
            vec!["--executor", "slurm", "--slurm-partition", "a b"],
            "executor.partition",
        ),
        (vec!["--executor", "cloud"], "cloud"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_mbopt"))
            .arg("search")
            .arg(&p)
            .args(&flags)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flags:?}");
        assert!(err.contains(want), "`{want}` not in {err}");
        assert!(
            !dir.path().join("out/cache").exists(),
            "{flags:?}: something was evaluated"
        );
    }
}
