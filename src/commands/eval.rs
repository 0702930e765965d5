//! `mbopt eval REQUEST.json [--out RESULT.json] [--bed-cache DIR]`: one evaluation in one process (the unit
//! a cluster scheduler runs). The request is an [`EvalRequest`] (design, soil, fidelity, speeds, seed, optional
//! layout and stress options), validated like the config files; the output records the request, its key, the
//! version and the result, written atomically.

use crate::config::design::DesignFile;
use crate::config::fidelity::FidelityFile;
use crate::config::validate::Checker;
use crate::study::cache::cache_key;
use crate::study::evaluation::{run_evaluation, EvalRequest, EvalResult};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::progress::Progress;

/// What `mbopt eval` writes.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvalOutput {
    pub mbopt_version: String,
    pub request_file: String,
    /// SHA-256 of the canonical request (the evaluation cache key).
    pub request_key: String,
    pub request: EvalRequest,
    pub result: EvalResult,
}

/// Reads and validates a request file; errors name the file and the field.
pub fn load_request(path: &Path) -> Result<EvalRequest> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let req: EvalRequest = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: line {}, column {}: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    validate_request(&req, path)?;
    Ok(req)
}

/// The checks of the design, soil and fidelity files, and the speeds (0.1 … 3 m/s, as in study files).
pub fn validate_request(req: &EvalRequest, path: &Path) -> Result<()> {
    DesignFile::validate(&req.design, path)?;
    req.soil.validate(path)?;
    FidelityFile {
        fidelity: req.fidelity.clone(),
    }
    .validate(path)?;
    let mut c = Checker::new(path);
    c.rule(
        !req.speeds_m_s.is_empty(),
        "speeds_m_s",
        "[]".into(),
        "list at least one speed",
    );
    for (i, v) in req.speeds_m_s.iter().enumerate() {
        c.range(&format!("speeds_m_s[{i}]"), *v, 0.1, 3.0, "m/s");
    }
    c.finish()?;
    Ok(())
}

/// Default output path: `<request stem>.result.json` beside the request.
pub fn default_out(request: &Path) -> PathBuf {
    let stem = request
        .file_stem()
        .map_or("request".into(), |s| s.to_string_lossy().to_string());
    request.with_file_name(format!("{stem}.result.json"))
}

/// Run `mbopt eval`.
pub fn run(request: &Path, out: Option<&Path>, bed_cache: Option<&Path>) -> Result<()> {
    let req = load_request(request)?;
    let key = cache_key(&req).map_err(|e| anyhow::anyhow!("{}: {e}", request.display()))?;
    let mut bar = Progress::new("eval", 1000);
    let (result, _) = run_evaluation(&req, bed_cache, &mut |stage, f| bar.fraction(stage, f))
        .with_context(|| format!("evaluating {}", request.display()))?;
    bar.finish();
    let out = out.map_or_else(|| default_out(request), Path::to_path_buf);
    let doc = EvalOutput {
        mbopt_version: env!("CARGO_PKG_VERSION").into(),
        request_file: request.display().to_string(),
        request_key: key.0,
        request: req,
        result,
    };
    crate::io::write_json(&out, &doc).with_context(|| format!("writing {}", out.display()))?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
