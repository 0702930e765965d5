//! The evaluation chain: a design ploughed at one or more speeds on the shared bed of a seed, reduced to
//! metrics and stresses (docs/design.md §9). `mbopt eval` runs it in its own process, `mbopt simulate` with
//! full outputs, and every study through a [`Backend`] behind the evaluation cache (`crate::store`).

use super::engine::EngineVersion;
use super::engine::Provenance;
use super::request::EvalRequest;
use super::result::{BottomStress, EvalResult, SpeedResult};
use crate::config::fidelity::Metric;
use crate::fea::{analyse, StressResult, TriangleLoads};
use crate::metrics::wear::ArchardParams;
use crate::scene::bed::Bed;
use crate::scene::checkpoint::Checkpointing;
use crate::scene::evaluate::{evaluate_with, SLAB_DIAMETERS};
use crate::scene::plough::{run_checkpointed, FrameSink, PloughRun, PloughSpec};
use crate::scene::traced::check_planned;
use crate::store::canonical::request_key;
use crate::store::{Cache, Origin};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What computes an evaluation: the DEM pipeline, or (in tests) a stand-in injected through the library.
pub trait Backend: Sync {
    /// Name recorded in every result and part of every cache key.
    fn name(&self) -> &str;
    /// Runs one request. `Err` is a failed evaluation (the studies penalize and cache it).
    fn run(&self, req: &EvalRequest, progress: &mut dyn FnMut(&str, f64)) -> Result<EvalResult>;
}

/// Default wall time between checkpoints of a long run [s] (`--checkpoint-every-s`).
pub const DEFAULT_CHECKPOINT_EVERY_S: f64 = 300.0;

/// Checkpoints of long runs (docs/design.md §4.4): each speed's ploughing beside its entry in the
/// evaluation cache `dir` (`store::Cache::checkpoint_path`), a bed being settled beside its cached bed,
/// every `every_s` of wall time (0: none written; one left by an earlier run is still restored).
#[derive(Clone, Debug)]
pub struct Checkpoints {
    pub dir: PathBuf,
    pub every_s: f64,
}

/// The DEM pipeline ([`run_evaluation`]) with settled beds cached in `bed_dir` (`None`: not kept) and
/// long runs checkpointed by `checkpoints` (`None`: not checkpointed).
pub struct DemBackend {
    pub bed_dir: Option<PathBuf>,
    pub checkpoints: Option<Checkpoints>,
}

impl Backend for DemBackend {
    fn name(&self) -> &str {
        "dem"
    }
    fn run(&self, req: &EvalRequest, progress: &mut dyn FnMut(&str, f64)) -> Result<EvalResult> {
        Ok(run_evaluation_checkpointed(
            req,
            self.bed_dir.as_deref(),
            progress,
            None,
            self.checkpoints.as_ref(),
        )?
        .0)
    }
}

/// What a caller may want besides the result (for plots and frames): the bed and the raw runs.
pub struct EvalDetail {
    pub bed: Bed,
    pub spec: PloughSpec,
    pub runs: Vec<PloughRun>,
    pub stress: Vec<Vec<StressResult>>,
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
    frames: Option<Frames>,
) -> Result<(EvalResult, EvalDetail)> {
    run_evaluation_checkpointed(req, bed_cache, progress, frames, None)
}

/// The checkpoint file and key of `req`'s run at speed `v` in the evaluation cache `dir`.
fn checkpoint_of(dir: &Path, req: &EvalRequest, v: f64) -> Result<(PathBuf, String)> {
    let origin = Origin {
        engine: EngineVersion::current(),
        backend: "dem".into(),
    };
    Ok(Cache::open(dir)?.checkpoint_path(&req.at_speed(v), &origin)?)
}

/// As [`run_evaluation_with_frames`], checkpointing the bed preparation and each speed's ploughing through
/// `checkpoints` and resuming from a checkpoint an earlier run of the same request left. The result is
/// bit-identical to an uninterrupted run's but for the wall times and `bed_from_cache` (`cost.wall_s` and
/// `bed_wall_s` sum the pieces; `wall_s` is this process's).
pub fn run_evaluation_checkpointed(
    req: &EvalRequest,
    bed_cache: Option<&Path>,
    progress: &mut dyn FnMut(&str, f64),
    mut frames: Option<Frames>,
    checkpoints: Option<&Checkpoints>,
) -> Result<(EvalResult, EvalDetail)> {
    let t_all = Instant::now();
    let key = request_key(req).map_err(|e| anyhow::anyhow!("request key: {e}"))?;
    let surface_spec = req.design.surface_spec();
    let surface = surface_spec
        .generate()
        .with_context(|| format!("design `{}` is not constructible", req.design.design.name))?;
    let layout = req.layout();
    let mut spec = PloughSpec {
        tool: surface.mesh.clone(),
        working_depth_m: surface_spec.a,
        cut_width_m: surface_spec.b,
        speed_m_s: 0.0,
        layout,
    };
    // Every speed's traced stretches must hold the inversion error's slabs: refused before any simulation.
    let bed_spec = req.bed_spec();
    for &v in &req.speeds_m_s {
        let at = PloughSpec {
            speed_m_s: v,
            ..spec.clone()
        };
        check_planned(&bed_spec, &at, SLAB_DIAMETERS * 2.0 * bed_spec.radius_m)
            .with_context(|| format!("fidelity `{}` at {v} m/s", req.fidelity.name))?;
    }
    let t_bed = Instant::now();
    let (bed, prepared_s) = crate::store::beds::load_or_prepare_checkpointed(
        bed_cache,
        &bed_spec,
        &mut |f| progress("bed", f),
        checkpoints.map(|c| c.every_s),
    )?;
    let cached = prepared_s.is_none();
    // A preparation resumed from checkpoints counts every piece; a cached bed, the time to read it.
    let bed_wall_s = prepared_s.unwrap_or_else(|| t_bed.elapsed().as_secs_f64());
    let archard = ArchardParams {
        wear_constant_per_pa: req.soil.tool.archard_w_per_pa,
    };
    let stress_opts = req.stress_options();
    let want_stress = req.fidelity.metrics.contains(&Metric::Stress);
    let mut speeds = Vec::new();
    let mut runs = Vec::new();
    let mut stresses = Vec::new();
    for (i, &v) in req.speeds_m_s.iter().enumerate() {
        spec.speed_m_s = v;
        let t = Instant::now();
        let label = format!("plough {v} m/s ({}/{})", i + 1, req.speeds_m_s.len());
        let mut notify = |m: &str| eprintln!("{m}");
        let mut ckpt = match checkpoints {
            Some(c) => {
                let (path, key) = checkpoint_of(&c.dir, req, v)?;
                Some(Checkpointing {
                    path,
                    key,
                    every_s: c.every_s,
                    stop_after: None,
                    notify: &mut notify,
                })
            }
            None => None,
        };
        let r = match frames.as_mut() {
            Some(fr) => {
                let every = (fr.interval_s / bed.spec.dt()).round().max(1.0) as u64;
                let sink = &mut fr.sink;
                let mut forward = |s: &crate::dem::Snapshot| sink(i, s);
                run_checkpointed(
                    &bed,
                    &spec,
                    &mut |f| progress(&label, f),
                    Some(FrameSink {
                        every_steps: every,
                        sink: &mut forward,
                    }),
                    ckpt.as_mut(),
                )?
            }
            None => run_checkpointed(
                &bed,
                &spec,
                &mut |f| progress(&label, f),
                None,
                ckpt.as_mut(),
            )?,
        };
        let regions = req.fidelity.inversion.clone().unwrap_or_default();
        let metrics = evaluate_with(&bed, &spec, &r, &archard, &regions)?;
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
            cost: r.cost,
            wall_s: t.elapsed().as_secs_f64(),
        });
        runs.push(r);
        stresses.push(full);
    }
    let result = EvalResult {
        provenance: Provenance::current(),
        backend: "dem".into(),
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
