//! The evaluation contract of `mbopt eval` (README "Evaluation contract"): the JSON Schemas committed under
//! docs/schema/ are the ones the types generate, the example request resolves to the request a study would
//! send, soil and fidelity are accepted by name, path or inline with the same cache key, the exit codes
//! tell bad input, a failed evaluation and an I/O error apart, and `--eval-cache` stores the result in the
//! evaluation cache's own format (a study's lookup reads it back).

use crate::common;

use clap::Parser;
use common::{root, SyntheticBackend};
use mbopt::commands::eval::{self, exit, EvalOutput};
use mbopt::pipeline::request_file::RequestFile;
use mbopt::pipeline::schema::schema_text;
use mbopt::pipeline::{Backend, EvalRequest, EvalResult};
use mbopt::store::canonical::request_key;
use mbopt::store::Evaluations;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// Set to regenerate the committed schemas (read by this test only).
const WRITE_SCHEMAS: &str = "MBOPT_WRITE_SCHEMAS";

fn check_schema(file: &str, generated: String) {
    let path = root().join("docs/schema").join(file);
    if std::env::var_os(WRITE_SCHEMAS).is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} differs from the schema the types generate: rerun with {WRITE_SCHEMAS}=1 \
         `cargo test --test suite eval_contract` and commit the file",
        path.display()
    );
}

#[test]
fn committed_schemas_are_the_generated_ones() {
    check_schema("eval-request.schema.json", schema_text::<RequestFile>());
    check_schema("eval-result.schema.json", schema_text::<EvalOutput>());
    // The schemas keep the field names of the types.
    let req: serde_json::Value = serde_json::from_str(&schema_text::<RequestFile>()).unwrap();
    for f in [
        "design",
        "soil",
        "fidelity",
        "speeds_m_s",
        "seed",
        "layout",
        "stress",
    ] {
        assert!(
            req["properties"].get(f).is_some(),
            "request schema lacks {f}"
        );
    }
    assert_eq!(req["additionalProperties"], false);
}

fn synthetic() -> SyntheticBackend {
    SyntheticBackend {
        delay: Duration::ZERO,
    }
}

#[test]
fn example_request_names_presets_and_means_the_same_as_inline_sections() {
    let example = root().join("docs/eval-request.example.json");
    let req = EvalRequest::load(&example).unwrap();
    assert_eq!(req.fidelity.name, "micro");
    assert_eq!(req.soil.name, "paper");
    // The same request from files, as `mbopt reproduce` builds it: the same key.
    let from_files = EvalRequest::from_files(
        &root().join("studies/modified-tiny.toml"),
        &[1.0],
        &root()
            .join("configs/fidelity/micro.toml")
            .display()
            .to_string(),
        Some(&root().join("configs/soil-paper.toml")),
        1,
    )
    .unwrap();
    assert_eq!(
        request_key(&req).unwrap(),
        request_key(&from_files).unwrap()
    );
    // Inline sections and paths relative to the request file resolve to the same request.
    let dir = tempfile::tempdir().unwrap();
    let inline = dir.path().join("inline.json");
    std::fs::write(&inline, serde_json::to_string_pretty(&req).unwrap()).unwrap();
    assert_eq!(EvalRequest::load(&inline).unwrap(), req);
    std::fs::create_dir_all(dir.path().join("cfg")).unwrap();
    std::fs::copy(
        root().join("configs/soil-paper.toml"),
        dir.path().join("cfg/soil.toml"),
    )
    .unwrap();
    std::fs::copy(
        root().join("configs/fidelity/micro.toml"),
        dir.path().join("cfg/micro.toml"),
    )
    .unwrap();
    let text = std::fs::read_to_string(&example)
        .unwrap()
        .replace("\"paper\"", "\"cfg/soil.toml\"")
        .replace("\"micro\"", "\"cfg/micro.toml\"");
    let by_path = dir.path().join("by-path.json");
    std::fs::write(&by_path, text).unwrap();
    assert_eq!(EvalRequest::load(&by_path).unwrap(), req);
}

fn mbopt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mbopt"))
        .args(args)
        .output()
        .unwrap()
}

/// A request layout with the given start gap and freeze margin, the rest the defaults.
fn layout(start_gap_m: &str, freeze_margin_m: &str) -> String {
    format!(
        "{{\"left_landside_x_m\": null, \"setback_m\": 0.16, \"start_gap_m\": {start_gap_m}, \
         \"end_clearance_m\": 0.1, \"active_margin_m\": 0.1, \"sample_steps\": 50, \
         \"freeze\": {{\"margin_m\": {freeze_margin_m}}}}}"
    )
}

#[test]
fn bad_input_exits_2_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let example = std::fs::read_to_string(root().join("docs/eval-request.example.json")).unwrap();
    let cases = [
        (
            "unknown.json",
            example.replace("\"seed\": 1", "\"seed\": 1, \"colour\": 3"),
            "colour",
        ),
        (
            "soil.json",
            example.replace("\"paper\"", "\"clay\""),
            "field `soil`: no soil preset `clay`",
        ),
        (
            "fidelity.json",
            example.replace("\"micro\"", "\"huge\""),
            "no fidelity preset `huge`",
        ),
        (
            "speed.json",
            example.replace("[1.0]", "[9.0]"),
            "speeds_m_s[0]",
        ),
        (
            "inline.json",
            example.replace("\"paper\"", "{\"name\": 3}"),
            "line 23",
        ),
        // A layout or stress model of the request's own is checked before anything runs.
        (
            "layout.json",
            example.replace(
                "\"seed\": 1",
                &format!("\"seed\": 1, \"layout\": {}", layout("1e5", "0.05")),
            ),
            "layout.start_gap_m",
        ),
        (
            "freeze.json",
            example.replace(
                "\"seed\": 1",
                &format!("\"seed\": 1, \"layout\": {}", layout("0.02", "-1")),
            ),
            "layout.freeze.margin_m",
        ),
        (
            "stress.json",
            example.replace(
                "\"seed\": 1",
                "\"seed\": 1, \"stress\": {\"mount_margin_m\": -1}",
            ),
            "stress.mount_margin_m",
        ),
    ];
    for (name, text, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let o = mbopt(&["eval", p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(exit::BAD_INPUT), "{name}: {err}");
        assert!(
            err.contains(name) && err.contains(want),
            "{name}: `{want}` not in {err}"
        );
    }
    let o = mbopt(&["eval", dir.path().join("missing.json").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(exit::BAD_INPUT));
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("result")));
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: eval::Args,
}

fn args(list: &[&str]) -> eval::Args {
    Cli::parse_from(std::iter::once("eval").chain(list.iter().copied())).args
}

struct Failing;

impl Backend for Failing {
    fn name(&self) -> &str {
        "synthetic"
    }
    fn run(&self, _: &EvalRequest, _: &mut dyn FnMut(&str, f64)) -> anyhow::Result<EvalResult> {
        anyhow::bail!("the bed blew up")
    }
}

#[test]
fn eval_cache_holds_the_result_in_the_cache_format_and_failures_exit_3() {
    let dir = tempfile::tempdir().unwrap();
    let example = root().join("docs/eval-request.example.json");
    let cache = dir.path().join("cache");
    let (ex, c) = (example.to_str().unwrap(), cache.to_str().unwrap());
    eval::execute(&args(&[ex, "--eval-cache", c]), &synthetic()).unwrap();
    let req = EvalRequest::load(&example).unwrap();
    let backend = synthetic();
    let evaluations = Evaluations::open(&cache, &backend).unwrap();
    let got = evaluations
        .lookup(&req)
        .unwrap()
        .expect("in the cache")
        .unwrap();
    let want = backend.run(&req, &mut |_, _| {}).unwrap();
    assert_eq!(
        serde_json::to_value(&got.speeds).unwrap(),
        serde_json::to_value(&want.speeds).unwrap()
    );
    // A second run finds it (nothing recomputed) and can also write the result file.
    let out = dir.path().join("r.json");
    eval::execute(
        &args(&[ex, "--eval-cache", c, "--out", out.to_str().unwrap()]),
        &Failing,
    )
    .unwrap();
    let doc: EvalOutput = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc.request_key, request_key(&req).unwrap().0);
    // A failed evaluation exits 3 and is stored as a failure (a study penalizes it, once).
    let other = dir.path().join("other");
    let e = eval::execute(
        &args(&[ex, "--eval-cache", other.to_str().unwrap()]),
        &Failing,
    )
    .unwrap_err();
    assert_eq!(e.code, exit::EVALUATION_FAILED, "{e}");
    assert!(e.to_string().contains("the bed blew up"), "{e}");
    let failing = Failing;
    let stored = Evaluations::open(&other, &failing)
        .unwrap()
        .lookup(&req)
        .unwrap();
    assert!(
        matches!(stored, Some(Err(ref r)) if r.contains("blew up")),
        "{stored:?}"
    );
    // An unwritable result is an I/O error.
    let blocked = dir.path().join("file");
    std::fs::write(&blocked, "x").unwrap();
    let e = eval::execute(
        &args(&[ex, "--out", blocked.join("r.json").to_str().unwrap()]),
        &synthetic(),
    )
    .unwrap_err();
    assert_eq!(e.code, exit::IO, "{e}");
    let e = eval::execute(
        &args(&[ex, "--eval-cache", blocked.to_str().unwrap()]),
        &synthetic(),
    )
    .unwrap_err();
    assert_eq!(e.code, exit::IO, "{e}");
    assert!(Path::new(&blocked).is_file());
}
