//! `mbopt eval REQUEST.json`: one evaluation in one process (the unit a cluster scheduler runs). The request
//! is a request file (`pipeline::request_file`: design, soil and fidelity inline or by preset name or path,
//! speeds, seed, optional layout and stress options; schema `docs/schema/eval-request.schema.json`),
//! validated like the config files. `--out` writes the request, its key, the provenance and the result
//! (schema `docs/schema/eval-result.schema.json`); `--eval-cache DIR` stores the result per speed in the
//! evaluation cache that studies read, in its own format. Every file is written atomically.
//!
//! Exit codes ([`exit`]): 0 done, 2 bad input, 3 the evaluation failed (with `--eval-cache` the failure is
//! stored, as studies store it), 4 I/O error (reading the request or writing a result or the cache).

use super::progress::Progress;
use crate::pipeline::request_file::parse_request;
use crate::pipeline::{Backend, DemBackend, EvalRequest, EvalResult, Provenance};
use crate::store::canonical::request_key;
use crate::store::Evaluations;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The exit codes of `mbopt eval` (README "Evaluation contract").
pub mod exit {
    /// A request that cannot be read as a valid request (missing file, syntax, unknown field, range).
    pub const BAD_INPUT: i32 = 2;
    /// The evaluation ran and failed (unconstructible design, unstable simulation, non-finite metric).
    pub const EVALUATION_FAILED: i32 = 3;
    /// Reading the request or writing the result or the cache failed.
    pub const IO: i32 = 4;
}

/// An error of `mbopt eval` with its exit code.
#[derive(Debug, thiserror::Error)]
#[error("{error:#}")]
pub struct EvalExit {
    pub code: i32,
    pub error: anyhow::Error,
}

fn fail(code: i32) -> impl Fn(anyhow::Error) -> EvalExit {
    move |error| EvalExit { code, error }
}

/// One ploughing evaluation in one process: a request file in, the result written atomically to a JSON
/// file and/or the evaluation cache. Exit codes: 0 done, 2 bad input, 3 evaluation failed, 4 I/O error.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// Request file (JSON; docs/schema/eval-request.schema.json, example docs/eval-request.example.json).
    pub request: PathBuf,
    /// Result file [default: <request stem>.result.json beside the request, unless --eval-cache is given].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Evaluation cache to store the result in (per speed, the cache's own format: a study given the same
    /// --eval-cache reads it); a result already there is not recomputed.
    #[arg(long)]
    pub eval_cache: Option<PathBuf>,
    /// Directory of cached beds [default: none, the bed is prepared and not kept].
    #[arg(long)]
    pub bed_cache: Option<PathBuf>,
    /// With --eval-cache: checkpoints of the running evaluation, kept in the cache.
    #[command(flatten)]
    pub checkpoint: super::args::CheckpointArgs,
}

/// What `mbopt eval` writes.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(title = "mbopt evaluation result")]
pub struct EvalOutput {
    pub provenance: Provenance,
    pub request_file: String,
    /// SHA-256 of the canonical request.
    pub request_key: String,
    /// The request with soil and fidelity resolved.
    pub request: EvalRequest,
    pub result: EvalResult,
}

/// Default output path: `<request stem>.result.json` beside the request.
pub fn default_out(request: &Path) -> PathBuf {
    let stem = request
        .file_stem()
        .map_or("request".into(), |s| s.to_string_lossy().to_string());
    request.with_file_name(format!("{stem}.result.json"))
}

/// Reads and resolves a request file: a missing file or an invalid request is bad input, any other read
/// error an I/O error.
pub fn load_request(path: &Path) -> Result<EvalRequest, EvalExit> {
    let text = std::fs::read_to_string(path).map_err(|e| EvalExit {
        code: if e.kind() == std::io::ErrorKind::NotFound {
            exit::BAD_INPUT
        } else {
            exit::IO
        },
        error: anyhow::anyhow!("{}: cannot read: {e}", path.display()),
    })?;
    parse_request(&text, path).map_err(fail(exit::BAD_INPUT))
}

/// Run `mbopt eval` with the DEM backend.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let backend = DemBackend {
        bed_dir: args.bed_cache.clone(),
        checkpoints: (args.eval_cache.as_deref()).map(|d| args.checkpoint.in_cache(d)),
    };
    execute(args, &backend)?;
    Ok(())
}

/// `mbopt eval` with `backend` (tests inject an analytic one here).
pub fn execute(args: &Args, backend: &dyn Backend) -> Result<(), EvalExit> {
    let request = &args.request;
    let req = load_request(request)?;
    let key = request_key(&req)
        .map_err(|e| anyhow::anyhow!("{}: {e}", request.display()))
        .map_err(fail(exit::BAD_INPUT))?;
    let mut bar = Progress::new("eval", 1000);
    let mut progress = |stage: &str, f: f64| bar.fraction(stage, f);
    let result: Result<EvalResult, String> = match &args.eval_cache {
        Some(dir) => {
            let io = |e: crate::store::CacheError| EvalExit {
                code: exit::IO,
                error: anyhow::anyhow!("evaluation cache {}: {e}", dir.display()),
            };
            let evaluations = Evaluations::open(dir, backend).map_err(io)?;
            let answer = evaluations.evaluate(&req, &mut progress).map_err(io)?;
            if answer.result.is_ok() {
                eprintln!(
                    "stored in {} ({} speeds computed, {} already there)",
                    dir.display(),
                    answer.computed,
                    answer.cached
                );
            }
            answer.result
        }
        None => match backend.run(&req, &mut progress) {
            Ok(r) => match crate::io::finite::non_finite_field(&r) {
                None => Ok(r),
                Some(field) => Err(format!("the result has {field}")),
            },
            Err(e) => Err(format!("{e:#}")),
        },
    };
    bar.finish();
    let result = result.map_err(|reason| EvalExit {
        code: exit::EVALUATION_FAILED,
        error: anyhow::anyhow!("evaluating {}: {reason}", request.display()),
    })?;
    let out = match (&args.out, &args.eval_cache) {
        (Some(o), _) => Some(o.clone()),
        (None, None) => Some(default_out(request)),
        (None, Some(_)) => None,
    };
    if let Some(out) = out {
        let doc = EvalOutput {
            provenance: Provenance::current(),
            request_file: request.display().to_string(),
            request_key: key.0,
            request: req,
            result,
        };
        crate::io::write_json(&out, &doc).map_err(|e| EvalExit {
            code: exit::IO,
            error: anyhow::anyhow!("writing {}: {e}", out.display()),
        })?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
