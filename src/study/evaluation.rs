//! One evaluation: a design ploughed at one or more speeds on the shared bed of a seed, reduced to metrics
//! and stresses. This is the unit `mbopt eval` runs in its own process, `mbopt simulate` runs with full
//! outputs, and the search caches by the hash of its request (DESIGN.md §9).

use super::bed_cache::load_or_prepare;
use super::cache::cache_key;
use crate::config::design::DesignFile;
use crate::config::fidelity::{FidelitySection, Metric};
use crate::config::soil::SoilFile;
use crate::fea::{analyse, FeaOptions, StressResult, StressSummary, TriangleLoads};
use crate::metrics::wear::ArchardParams;
use crate::scene::bed::{Bed, BedSpec, BED_ALGORITHM};
use crate::scene::evaluate::{evaluate, PloughMetrics};
use crate::scene::plough::{run, run_observed, FrameSink, Layout, PloughRun, PloughSpec};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Everything that determines an evaluation's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalRequest {
    pub design: DesignFile,
    pub soil: SoilFile,
    pub fidelity: FidelitySection,
    pub speeds_m_s: Vec<f64>,
    /// Seed of the bed (common random numbers: every design of a study shares it).
    pub seed: u64,
    /// Scene layout at model scale; `None` = `default_layout(design scale, fidelity)`.
    #[serde(default)]
    pub layout: Option<Layout>,
    /// Stress model options; `None` = defaults (structural steel, 2 mm plate, frog mount).
    #[serde(default)]
    pub stress: Option<FeaOptions>,
}

/// The layout defaults for a design at model `scale` (setback 0.64 × scale: 0.16 m at 1/4 scale) with the
/// fidelity's active margin.
pub fn default_layout(scale: f64, fidelity: &FidelitySection) -> Layout {
    Layout {
        setback_m: 0.64 * scale,
        active_margin_m: fidelity.active_margin_m,
        ..Layout::default()
    }
}

/// Stress of one bottom under its steady-window load.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BottomStress {
    pub name: String,
    pub summary: StressSummary,
    /// Design peak von Mises (outside the mount margin) [MPa].
    pub design_peak_mpa: Option<f64>,
    pub solve_s: f64,
}

/// Result at one speed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpeedResult {
    pub speed_m_s: f64,
    pub metrics: PloughMetrics,
    pub stress: Vec<BottomStress>,
    pub steps: u64,
    pub active_particle_steps: u64,
    pub wall_s: f64,
}

/// A whole evaluation result (what `mbopt eval` writes).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvalResult {
    pub mbopt_version: String,
    /// SHA-256 of the canonical request.
    pub request_key: String,
    pub fidelity: String,
    pub seed: u64,
    pub particles: usize,
    pub bed_packing_fraction: f64,
    pub bed_from_cache: bool,
    pub bed_wall_s: f64,
    pub design_area_cm2: f64,
    pub speeds: Vec<SpeedResult>,
    pub wall_s: f64,
}

/// What a caller may want besides the result (for plots and frames): the bed and the raw runs.
pub struct EvalDetail {
    pub bed: Bed,
    pub spec: PloughSpec,
    pub runs: Vec<PloughRun>,
    pub stress: Vec<Vec<StressResult>>,
}

/// The bed a request ploughs.
pub fn bed_spec(req: &EvalRequest) -> BedSpec {
    let f = &req.fidelity;
    BedSpec {
        length_m: f.bed_length_m,
        width_m: f.bed_width_m,
        depth_m: f.bed_depth_m,
        radius_m: f.particle_radius_mm * 1e-3,
        radius_spread: req.soil.particles.radius_spread,
        seed: req.seed,
        dt_factor: f.dt_factor,
        soil: req.soil.clone(),
        algorithm: BED_ALGORITHM,
    }
}

/// ParaView frames of an evaluation: `sink(speed index, snapshot)` every `interval_s` of simulated time.
pub struct Frames<'a> {
    pub interval_s: f64,
    pub sink: &'a mut dyn FnMut(usize, &crate::dem::Snapshot),
}

/// Run an evaluation. `bed_cache` is the directory of cached beds (`None`: prepare without caching);
/// `progress(stage, fraction)` reports progress.
pub fn run_evaluation(
    req: &EvalRequest,
    bed_cache: Option<&Path>,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<(EvalResult, EvalDetail)> {
    run_evaluation_with_frames(req, bed_cache, progress, None)
}

/// As [`run_evaluation`], writing frames through `frames`.
pub fn run_evaluation_with_frames(
    req: &EvalRequest,
    bed_cache: Option<&Path>,
    progress: &mut dyn FnMut(&str, f64),
    mut frames: Option<Frames>,
) -> Result<(EvalResult, EvalDetail)> {
    let t_all = Instant::now();
    let key = cache_key(req).map_err(|e| anyhow::anyhow!("request key: {e}"))?;
    let surface_spec = req.design.surface_spec();
    let surface = surface_spec
        .generate()
        .with_context(|| format!("design `{}` is not constructible", req.design.design.name))?;
    let t_bed = Instant::now();
    let (bed, cached) = load_or_prepare(bed_cache, &bed_spec(req), &mut |f| progress("bed", f))?;
    let bed_wall_s = t_bed.elapsed().as_secs_f64();
    let layout = req
        .layout
        .clone()
        .unwrap_or_else(|| default_layout(req.design.design.scale, &req.fidelity));
    let mut spec = PloughSpec {
        tool: surface.mesh.clone(),
        working_depth_m: surface_spec.a,
        cut_width_m: surface_spec.b,
        speed_m_s: 0.0,
        layout,
    };
    let archard = ArchardParams {
        wear_constant_per_pa: req.soil.tool.archard_w_per_pa,
    };
    let stress_opts = req.stress.clone().unwrap_or_default();
    let want_stress = req.fidelity.metrics.contains(&Metric::Stress);
    let mut speeds = Vec::new();
    let mut runs = Vec::new();
    let mut stresses = Vec::new();
    for (i, &v) in req.speeds_m_s.iter().enumerate() {
        spec.speed_m_s = v;
        let t = Instant::now();
        let label = format!("plough {v} m/s ({}/{})", i + 1, req.speeds_m_s.len());
        let r = match frames.as_mut() {
            Some(fr) => {
                let every = (fr.interval_s / bed.spec.dt()).round().max(1.0) as u64;
                let sink = &mut fr.sink;
                let mut forward = |s: &crate::dem::Snapshot| sink(i, s);
                run_observed(
                    &bed,
                    &spec,
                    &mut |f| progress(&label, f),
                    Some(FrameSink {
                        every_steps: every,
                        sink: &mut forward,
                    }),
                )?
            }
            None => run(&bed, &spec, &mut |f| progress(&label, f))?,
        };
        let metrics = evaluate(&bed, &spec, &r, &archard)?;
        let mut bottom_stress = Vec::new();
        let mut full = Vec::new();
        if want_stress {
            for b in &r.bottoms {
                let ts = Instant::now();
                let res = analyse(
                    &spec.tool,
                    &TriangleLoads::at_centroids(b.tri_force_window.clone()),
                    &stress_opts,
                )
                .with_context(|| format!("stress of the {} bottom", b.name))?;
                bottom_stress.push(BottomStress {
                    name: b.name.clone(),
                    design_peak_mpa: res.design_peak.map(|p| p.von_mises_pa * 1e-6),
                    summary: res.summary(),
                    solve_s: ts.elapsed().as_secs_f64(),
                });
                full.push(res);
            }
        }
        speeds.push(SpeedResult {
            speed_m_s: v,
            metrics,
            stress: bottom_stress,
            steps: r.steps,
            active_particle_steps: r.active_particle_steps,
            wall_s: t.elapsed().as_secs_f64(),
        });
        runs.push(r);
        stresses.push(full);
    }
    let result = EvalResult {
        mbopt_version: env!("CARGO_PKG_VERSION").into(),
        request_key: key.0,
        fidelity: req.fidelity.name.clone(),
        seed: req.seed,
        particles: bed.positions.len(),
        bed_packing_fraction: bed.packing_fraction,
        bed_from_cache: cached,
        bed_wall_s,
        design_area_cm2: surface.area_mesh * 1e4,
        speeds,
        wall_s: t_all.elapsed().as_secs_f64(),
    };
    Ok((
        result,
        EvalDetail {
            bed,
            spec,
            runs,
            stress: stresses,
        },
    ))
}

/// What the evaluation cache is keyed by: the request and the code that answers it.
#[derive(Serialize)]
struct CachedRequest<'a> {
    mbopt_version: &'a str,
    bed_algorithm: u32,
    request: &'a EvalRequest,
}

/// Run `req` through the evaluation cache in `cache_dir`, one cached entry per speed, so that a run shared
/// by `reproduce`, `fidelity` and a search (same design, soil, fidelity, seed, layout, speed) is computed once
/// and an interrupted command resumes without redoing finished speeds. Returns the merged result and how
/// many speeds came from the cache.
pub fn cached_evaluation(
    req: &EvalRequest,
    cache_dir: &Path,
    bed_cache: Option<&Path>,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<(EvalResult, usize)> {
    let cache = super::cache::Cache::open(cache_dir)?;
    let n = req.speeds_m_s.len().max(1);
    let mut parts: Vec<EvalResult> = Vec::new();
    let mut hits = 0;
    for (i, &v) in req.speeds_m_s.iter().enumerate() {
        let mut sub = req.clone();
        sub.speeds_m_s = vec![v];
        let input = CachedRequest {
            mbopt_version: env!("CARGO_PKG_VERSION"),
            bed_algorithm: BED_ALGORITHM,
            request: &sub,
        };
        let r = match cache.get::<_, EvalResult>(&input)? {
            Some(r) => {
                hits += 1;
                r
            }
            None => {
                let (r, _) = run_evaluation(&sub, bed_cache, &mut |stage, f| {
                    progress(stage, (i as f64 + f) / n as f64)
                })?;
                cache.put(&input, &r)?;
                r
            }
        };
        parts.push(r);
    }
    let mut it = parts.into_iter();
    let mut merged = it
        .next()
        .ok_or_else(|| anyhow::anyhow!("evaluation request lists no speed"))?;
    for p in it {
        merged.bed_from_cache &= p.bed_from_cache;
        merged.bed_wall_s += p.bed_wall_s;
        merged.wall_s += p.wall_s;
        merged.speeds.extend(p.speeds);
    }
    merged.request_key = cache_key(req)
        .map_err(|e| anyhow::anyhow!("request key: {e}"))?
        .0;
    Ok((merged, hits))
}
