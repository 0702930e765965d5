//! Conventions every command follows (issue 23): `--threads N` on every command, every `--fidelity` help
//! lists every embedded preset, and the exit codes the README documents (0 done, 1 error, 2 usage).

use std::process::Command;

fn mbopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run mbopt")
}

const COMMANDS: [&str; 10] = [
    "surface",
    "simulate",
    "reproduce",
    "bench",
    "check",
    "repose",
    "fidelity",
    "search",
    "eval",
    "pareto",
];

#[test]
fn every_command_takes_threads_and_every_fidelity_help_lists_every_preset() {
    for c in COMMANDS {
        let o = mbopt(&[c, "--help"]);
        assert!(o.status.success(), "{c} --help");
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(help.contains("--threads"), "{c} --help lacks --threads");
        if help.contains("--fidelity") {
            for (name, _) in mbopt::config::fidelity::EMBEDDED {
                assert!(
                    help.contains(name),
                    "{c} --fidelity help lacks {name}: {help}"
                );
            }
        }
    }
    let help = String::from_utf8_lossy(&mbopt(&["simulate", "--help"]).stdout).to_string();
    assert!(help.contains("micro") && help.contains("tiny"));
}

#[test]
fn exit_codes_are_zero_one_and_two() {
    let tmp = tempfile::tempdir().unwrap();
    let ok = mbopt(&["check", "configs/modified.toml", "--threads", "1"]);
    assert_eq!(ok.status.code(), Some(0));
    let calibration = mbopt(&["check", "configs/calibrate.toml"]);
    assert_eq!(
        calibration.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&calibration.stderr)
    );
    assert!(String::from_utf8_lossy(&calibration.stdout).contains("calibration of soil"));
    let bad_file = mbopt(&["check", "tests/bad/out_of_range.toml"]);
    assert_eq!(bad_file.status.code(), Some(1));
    let usage = mbopt(&["simulate"]);
    assert_eq!(usage.status.code(), Some(2));
    let zero_threads = mbopt(&[
        "surface",
        "configs/modified.toml",
        "--threads",
        "0",
        "--out",
        tmp.path().join("s").to_str().unwrap(),
    ]);
    assert_eq!(zero_threads.status.code(), Some(2));
    assert!(!tmp.path().join("s").exists());
}

/// Numeric flags out of range are refused, naming the flag and its range, before anything runs or is written.
#[test]
fn numeric_flags_out_of_range_are_refused_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let bed = tmp.path().join("bench-bed.ckpt");
    let bed = bed.to_str().unwrap();
    let sim_out = tmp.path().join("sim");
    let cases: [(Vec<&str>, i32, &str); 5] = [
        (
            vec!["bench", "--steps", "0", "--bed", bed],
            1,
            "--steps 0: allowed 1",
        ),
        (
            vec!["bench", "--threads", "2,0", "--bed", bed],
            1,
            "--threads 0: allowed 1",
        ),
        (
            vec!["bench", "--skin-mm=-1", "--bed", bed],
            1,
            "--skin-mm -1",
        ),
        (
            vec![
                "simulate",
                "studies/modified-tiny.toml",
                "--fidelity",
                "micro",
                "--frames",
                "--frame-interval-s",
                "1e-6",
                "--out",
                sim_out.to_str().unwrap(),
            ],
            1,
            "allowed: 0.001 … 1 s",
        ),
        (
            vec!["reproduce", "--checkpoint-every-s", "0.001"],
            2,
            "allowed 0 (off) or 1 … 1000000 s",
        ),
    ];
    for (args, code, want) in cases {
        let o = mbopt(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: `{want}` not in {err}");
    }
    assert!(std::fs::read_dir(tmp.path()).unwrap().next().is_none());
}
