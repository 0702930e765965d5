//! `mbopt eval REQUEST.json`: one evaluation in one process (the unit a cluster scheduler runs). The request
//! is an [`EvalRequest`] (design, soil, fidelity, speeds, seed, optional layout and stress options),
//! validated like the config files; the output records the request, its key, the provenance and the
//! result, written atomically.

use super::progress::Progress;
use crate::pipeline::{run_evaluation, EvalRequest, EvalResult, Provenance};
use crate::store::canonical::request_key;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One ploughing evaluation in one process: request JSON (design, soil, fidelity, speeds, seed) in, result
/// JSON out (written atomically).
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// Request file (JSON).
    pub request: PathBuf,
    /// Result file [default: <request stem>.result.json beside the request].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Directory of cached beds [default: none, the bed is prepared and not kept].
    #[arg(long)]
    pub bed_cache: Option<PathBuf>,
}

/// What `mbopt eval` writes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvalOutput {
    pub provenance: Provenance,
    pub request_file: String,
    /// SHA-256 of the canonical request.
    pub request_key: String,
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

/// Run `mbopt eval`.
pub fn run(args: &Args) -> Result<()> {
    let request = &args.request;
    let req = EvalRequest::load(request)?;
    let key = request_key(&req).map_err(|e| anyhow::anyhow!("{}: {e}", request.display()))?;
    let mut bar = Progress::new("eval", 1000);
    let (result, _) = run_evaluation(&req, args.bed_cache.as_deref(), &mut |stage, f| {
        bar.fraction(stage, f)
    })
    .with_context(|| format!("evaluating {}", request.display()))?;
    bar.finish();
    let out = args.out.clone().unwrap_or_else(|| default_out(request));
    let doc = EvalOutput {
        provenance: Provenance::current(),
        request_file: request.display().to_string(),
        request_key: key.0,
        request: req,
        result,
    };
    crate::io::write_json(&out, &doc).with_context(|| format!("writing {}", out.display()))?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
