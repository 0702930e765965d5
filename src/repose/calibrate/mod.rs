//! Soil calibration (`mbopt calibrate`): fit soil parameters so that the repose scene reproduces a
//! measured angle of repose. Each parameter point is one fill and lift per seed of the scene, averaged;
//! the seed spread is the point's standard error and drives the solver's stopping rule ([`solver`]).
//! Every lift run is cached on disk (`crate::store::Cache`, key = the whole lift test, the heap fit and
//! the engine version), so a killed calibration resumes without redoing runs. No output files
//! (`outputs::calibrate` writes them).
//!
//! - [`config`]: the calibration file schema and its range checks.
//! - [`solver`]: the DEM-free solver (Brent for one parameter, Nelder–Mead for several).

pub mod config;
pub mod solver;

pub use config::{CalibrationFile, ParameterRange, SoilParameter};
pub use solver::{Estimate, Fit, Outcome, PathPoint};

use super::{fill, lift, HeapFit, LiftSpec};
use crate::config::soil::SoilFile;
use crate::pipeline::EngineVersion;
use crate::store::{Cache, Lookup, Origin};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The backend name of cached lift runs.
pub const BACKEND: &str = "repose-lift";

/// What a cached lift run is keyed on.
#[derive(Serialize)]
struct LiftRequest<'a> {
    scene: &'static str,
    spec: &'a LiftSpec,
    fit: &'a HeapFit,
}

/// One lift run (what the cache stores).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub seed: u64,
    pub particles: usize,
    pub packing_fraction: f64,
    pub angle_deg: f64,
    /// Spread of the heap angle over sectors [deg].
    pub sector_std_deg: f64,
    pub heap_height_m: f64,
    pub at_rest: bool,
    pub fill_wall_s: f64,
    pub lift_wall_s: f64,
}

/// One measured parameter point: its runs and their mean.
#[derive(Clone, Debug, Serialize)]
pub struct PointRuns {
    pub params: Vec<f64>,
    pub runs: Vec<RunRecord>,
    pub angle: Estimate,
    /// Mean packing fraction of the fills.
    pub packing_fraction: f64,
    /// Runs of this point that were computed now (the rest came from the cache).
    pub computed: usize,
}

/// What a calibration returns.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    pub fit: Fit,
    /// The measured points in the solver's order.
    pub points: Vec<PointRuns>,
    /// The soil with the fitted values.
    pub soil: SoilFile,
    /// Lift runs computed in this invocation and read from the cache.
    pub computed_runs: usize,
    pub cached_runs: usize,
}

/// Mean and standard error of the mean (sample standard deviation / √n).
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// `soil` with `values` set for `file`'s parameters.
pub fn soil_at(file: &CalibrationFile, soil: &SoilFile, values: &[f64]) -> SoilFile {
    let mut s = soil.clone();
    for (p, &v) in file.parameters.iter().zip(values) {
        p.name.set(&mut s, v);
    }
    s
}

/// One lift run at `spec`, from the cache or computed (and then stored). Returns the record and whether
/// it was computed.
fn run_once(
    cache: &Cache,
    spec: &LiftSpec,
    fit: &HeapFit,
    progress: &mut dyn FnMut(f64),
) -> Result<(RunRecord, bool)> {
    let origin = Origin {
        engine: EngineVersion::current(),
        backend: BACKEND.into(),
    };
    let request = LiftRequest {
        scene: "repose-lift",
        spec,
        fit,
    };
    if let Lookup::Hit(r) = cache.get::<_, RunRecord>(&request, &origin)? {
        return Ok((r, false));
    }
    let t = Instant::now();
    let filled = fill(spec, &mut |f| progress(0.5 * f))
        .with_context(|| format!("filling the cylinder (seed {})", spec.seed))?;
    let fill_wall_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let r = lift(spec, &filled, fit, &mut |f| progress(0.5 + 0.5 * f))
        .with_context(|| format!("lifting the cylinder (seed {})", spec.seed))?;
    let rec = RunRecord {
        seed: spec.seed,
        particles: filled.positions.len(),
        packing_fraction: filled.packing_fraction(spec),
        angle_deg: r.heap.mean_deg,
        sector_std_deg: r.heap.std_deg,
        heap_height_m: r.heap.height_m,
        at_rest: r.at_rest,
        fill_wall_s,
        lift_wall_s: t.elapsed().as_secs_f64(),
    };
    cache.put(&request, &origin, &rec)?;
    Ok((rec, true))
}

/// Calibrate `soil` with `file` (its `[solver] max_points` unless `max_points` overrides it), caching
/// every run in `cache`; `progress(label, fraction of the budget)`.
pub fn calibrate(
    file: &CalibrationFile,
    soil: &SoilFile,
    cache: &Cache,
    max_points: Option<usize>,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<Calibration> {
    let budget = max_points.unwrap_or(file.solver.max_points);
    let problem = solver::Problem {
        lo: file.parameters.iter().map(|p| p.min).collect(),
        hi: file.parameters.iter().map(|p| p.max).collect(),
        target_deg: file.target.angle_deg,
        tolerance_deg: file.target.tolerance_deg,
        max_points: budget,
    };
    let fit = file.fit.heap_fit(&file.scene);
    let seeds = &file.scene.seeds;
    let mut points: Vec<PointRuns> = Vec::new();
    let mut measure = |values: &[f64]| -> Result<Estimate> {
        let s = soil_at(file, soil, values);
        let label = file
            .parameters
            .iter()
            .zip(values)
            .map(|(p, v)| format!("{}={v:.4}", p.name.field()))
            .collect::<Vec<_>>()
            .join(" ");
        let k = points.len();
        let mut runs = Vec::new();
        let mut computed = 0;
        for (j, &seed) in seeds.iter().enumerate() {
            let spec = file.scene.lift_spec(&s, file.target.lift_speed_m_s, seed);
            let msg = format!("point {} {label} seed {seed}", k + 1);
            let (r, new) = run_once(cache, &spec, &fit, &mut |f| {
                progress(
                    &msg,
                    ((k as f64 + (j as f64 + f) / seeds.len() as f64) / budget as f64).min(1.0),
                )
            })
            .with_context(|| format!("calibration point {label}"))?;
            computed += new as usize;
            runs.push(r);
        }
        let angles: Vec<f64> = runs.iter().map(|r| r.angle_deg).collect();
        let (mean, se) = mean_se(&angles);
        let angle = Estimate {
            mean_deg: mean,
            se_deg: se,
        };
        points.push(PointRuns {
            params: values.to_vec(),
            packing_fraction: runs.iter().map(|r| r.packing_fraction).sum::<f64>()
                / runs.len() as f64,
            runs,
            angle,
            computed,
        });
        Ok(angle)
    };
    let fit_result = solver::solve(&problem, &mut measure).map_err(|e| match e {
        solver::SolveError::Measure(e) => e,
        other => anyhow::anyhow!(other),
    })?;
    progress("done", 1.0);
    let computed_runs = points.iter().map(|p| p.computed).sum();
    let cached_runs = points.iter().map(|p| p.runs.len() - p.computed).sum();
    let mut calibrated = soil_at(file, soil, &fit_result.params);
    calibrated.name = format!("{}-calibrated-{}", soil.name, file.scene.name);
    Ok(Calibration {
        fit: fit_result,
        points,
        soil: calibrated,
        computed_runs,
        cached_runs,
    })
}
