//! Shared test helpers. [`SyntheticBackend`] is an analytic stand-in for the DEM, injected through the
//! library (`mbopt::pipeline::Backend`) to test the study plumbing (caching, resume, outputs, thread
//! counts) in milliseconds: smooth functions of the design values with a seed-dependent offset, written
//! into a real result's structure (`tests/data/eval_result_template.json`, a tiny-fidelity run). Never a
//! physics result: its results say `backend = "synthetic"`.
#![allow(dead_code)]

use mbopt::geometry::modified::default_semi_axes;
use mbopt::geometry::profile::ProfileKind;
use mbopt::pipeline::{Backend, EvalRequest, EvalResult, Provenance};
use mbopt::store::canonical::request_key;
use std::path::PathBuf;
use std::time::Duration;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The opening of a study file: `[study]` with its name, the two anchor design files, the paper's soil and
/// `fidelity` (a preset name, or a path relative to the crate root when it contains a `/`), as absolute paths.
#[allow(dead_code)]
pub fn study_head(name: &str, literature: &str, modified: &str, fidelity: &str) -> String {
    let r = root();
    let fid = if fidelity.contains('/') {
        r.join(fidelity).display().to_string()
    } else {
        fidelity.to_string()
    };
    format!(
        "[study]\nname = \"{name}\"\nliterature_design = \"{}\"\nmodified_design = \"{}\"\n\
         base = \"modified\"\nsoil = \"{}\"\nfidelity = \"{fid}\"\n",
        r.join(literature).display(),
        r.join(modified).display(),
        r.join("configs/soil-paper.toml").display(),
    )
}

/// Writes `text` to `dir/study.toml` (creating `dir`) and returns its path.
#[allow(dead_code)]
pub fn write_study(dir: &std::path::Path, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("study.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The analytic backend; `delay` per evaluation (to kill a search mid-run).
pub struct SyntheticBackend {
    pub delay: Duration,
}

/// The objective the synthetic backend gives a request on the study seed (both furrows alike but for a
/// constant, so tests can check the optimizer's path).
pub fn synthetic_base(req: &EvalRequest) -> f64 {
    let d = &req.design.design;
    let p = &req.design.profile;
    let (sx, sz) = default_semi_axes(d.a_mm, d.b_mm, d.dh_mm);
    let ex = p.ellipse_x_mm.unwrap_or(sx);
    let ez = p.ellipse_z_mm.unwrap_or(sz);
    let lit = (p.kind == ProfileKind::Literature) as u8 as f64;
    // Seed offset in [−0.01, 0.01]: a stand-in for the packing noise.
    let noise = ((req.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11) as f64 / (1u64 << 53) as f64
        - 0.5)
        * 0.02;
    1.6 - ((d.gamma0_deg - 34.0) / 12.0).powi(2)
        - ((d.theta0_deg - 46.0) / 10.0).powi(2)
        - ((d.dtheta_deg - 22.0) / 15.0).powi(2)
        - ((d.q_mm - 270.0) / 150.0).powi(2)
        - (d.dh_mm / 40.0).powi(2)
        - ((ex - 230.0) / 200.0).powi(2)
        - ((ez - 160.0) / 150.0).powi(2)
        - 0.1 * lit
        + noise
}

fn template() -> EvalResult {
    let text = std::fs::read_to_string(root().join("tests/data/eval_result_template.json"))
        .expect("template result");
    serde_json::from_str(&text).expect("template parses as an EvalResult")
}

impl Backend for SyntheticBackend {
    fn name(&self) -> &str {
        "synthetic"
    }

    fn run(
        &self,
        req: &EvalRequest,
        _progress: &mut dyn FnMut(&str, f64),
    ) -> anyhow::Result<EvalResult> {
        std::thread::sleep(self.delay);
        let d = &req.design.design;
        let base = synthetic_base(req);
        let mut r = template();
        let proto = r.speeds[0].clone();
        r.speeds = req
            .speeds_m_s
            .iter()
            .map(|&v| {
                let mut s = proto.clone();
                s.speed_m_s = v;
                s.metrics.inversion.left.index = base;
                s.metrics.inversion.centre.index = base - 0.05;
                let total = (200.0 + 4.0 * (d.gamma0_deg - 30.0) + 2.0 * (d.dtheta_deg - 17.0))
                    * (0.8 + 0.2 * v);
                s.metrics.draft_total_n = total;
                for (k, b) in s.metrics.bottoms.iter_mut().enumerate() {
                    b.force.draft.mean = -total * [0.4, 0.3, 0.3][k];
                }
                s.metrics.wear_total_mm = 1e-3 * (1.0 + 0.02 * (d.gamma0_deg - 30.0));
                for b in &mut s.stress {
                    b.design_peak_mpa = Some(60.0 + 0.1 * (d.q_mm - 250.0));
                }
                s.wall_s = self.delay.as_secs_f64();
                s
            })
            .collect();
        r.provenance = Provenance::current();
        r.backend = self.name().into();
        r.request_key = request_key(req)?.0;
        r.fidelity = req.fidelity.name.clone();
        r.seed = req.seed;
        r.particles = 0;
        r.bed_from_cache = true;
        r.wall_s = self.delay.as_secs_f64() * req.speeds_m_s.len() as f64;
        Ok(r)
    }
}

/// A small search study over the 1/8-scale anchors with `budget` evaluations, for the analytic backend;
/// outputs in `dir/out`.
#[allow(dead_code)]
pub fn synthetic_study(dir: &std::path::Path, budget: u64) -> PathBuf {
    let text = format!(
        r#"{head}speeds_m_s = [1.0]
seed = 1
spread_seeds = [2, 3]
max_evaluations = {budget}
output_dir = "out"

[variables]
gamma0_deg = {{ min = 22.0, max = 40.0 }}
theta0_deg = {{ min = 38.0, max = 52.0 }}
dtheta_deg = {{ min = 8.0, max = 28.0 }}

[objective]
furrows = ["left", "centre"]
combine_furrows = "mean"
combine_speeds = "mean"

[limits]
draft_total_n = {{ max = 230.0, weight = 10.0 }}
"#,
        head = study_head(
            "slurm",
            "studies/literature-tiny.toml",
            "studies/modified-tiny.toml",
            "micro"
        ),
    );
    write_study(dir, &text)
}

/// Fills the bed cache `dir` (created if missing) with the micro preset's seed-1 bed, the bed of every
/// micro run of the CLI tests. It is prepared once per test process and copied: those tests check outputs
/// and caches, not the preparation, which `cli_simulate` and the bed tests run in full.
pub fn micro_bed_cache(dir: &std::path::Path) {
    static SHARED: std::sync::OnceLock<(String, Vec<u8>)> = std::sync::OnceLock::new();
    let (name, bytes) = SHARED.get_or_init(|| {
        let req = EvalRequest::from_files(
            &root().join("studies/modified-tiny.toml"),
            &[1.0],
            "micro",
            None,
            1,
        )
        .unwrap();
        let spec = req.bed_spec();
        let tmp = tempfile::tempdir().unwrap();
        mbopt::store::beds::load_or_prepare(Some(tmp.path()), &spec, &mut |_| {}).unwrap();
        let path = mbopt::store::beds::bed_path(tmp.path(), &spec).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        (name, std::fs::read(&path).unwrap())
    });
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}
