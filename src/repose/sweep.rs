//! The angle-of-repose sweep: for every seed and cohesion Γ the cylinder is filled once; every lift speed
//! lifts a copy of that fill. The grid is Γ × lift speed, plus the paper's soil at the check speed if the
//! grid lacks it. Returns one row per lift run, the mean over seeds at every grid point and where the paper's
//! soil lands; no printing, no files (`outputs::repose` writes them).

use super::config::ReposeFile;
use super::{fill, lift, Filled, HeapAngle};
use crate::config::soil::SoilFile;
use anyhow::{Context, Result};
use serde::Serialize;
use std::time::Instant;

/// One lift run.
#[derive(Clone, Debug, Serialize)]
pub struct RunRow {
    pub seed: u64,
    pub cohesion_energy_density_j_m3: f64,
    pub lift_speed_m_s: f64,
    pub particles: usize,
    /// Solid fraction of the trimmed fill (`Filled::packing_fraction`).
    pub packing_fraction: f64,
    pub angle_deg: f64,
    /// Spread over sectors [deg].
    pub sector_std_deg: f64,
    pub heap_height_m: f64,
    pub at_rest: bool,
    pub lift_steps: u64,
    pub lift_sim_time_s: f64,
    /// Wall time of the lift stage [s] (the fill is shared by the speeds: `fill_wall_s`).
    pub lift_wall_s: f64,
    pub fill_wall_s: f64,
    pub dt_s: f64,
    pub heap: HeapAngle,
}

/// One grid point: the mean over seeds.
#[derive(Clone, Debug, Serialize)]
pub struct SurfacePoint {
    pub cohesion_energy_density_j_m3: f64,
    pub lift_speed_m_s: f64,
    pub angle_deg: f64,
    /// Standard deviation over seeds (0 with one seed) [deg].
    pub seed_std_deg: f64,
    /// Mean over seeds of the sector spread [deg].
    pub sector_std_deg: f64,
    pub seeds: usize,
}

/// Where the paper's soil lands.
#[derive(Clone, Debug, Serialize)]
pub struct PaperCheck {
    pub cohesion_energy_density_j_m3: f64,
    pub lift_speed_m_s: f64,
    pub angle_deg: f64,
    pub seed_std_deg: f64,
    pub sector_std_deg: f64,
    pub paper_angle_deg: f64,
    pub difference_deg: f64,
}

/// What the sweep returns.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// Every lift run, in the order run (seed, then Γ, then speed).
    pub runs: Vec<RunRow>,
    /// The grid Γ × lift speed (Γ outer), each the mean over seeds.
    pub surface: Vec<SurfacePoint>,
    /// The paper's soil at the check speed against the paper's angle.
    pub check: PaperCheck,
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, s)
}

fn surface_point(rows: &[&RunRow], gamma: f64, v: f64) -> SurfacePoint {
    let a: Vec<f64> = rows.iter().map(|r| r.angle_deg).collect();
    let (angle, seed_std) = mean_std(&a);
    SurfacePoint {
        cohesion_energy_density_j_m3: gamma,
        lift_speed_m_s: v,
        angle_deg: angle,
        seed_std_deg: seed_std,
        sector_std_deg: rows.iter().map(|r| r.sector_std_deg).sum::<f64>() / rows.len() as f64,
        seeds: rows.len(),
    }
}

/// Run the sweep of `file` on `soil`: fill and lift every point for every seed; `progress(label, fraction
/// of the sweep)`.
pub fn run_sweep(
    file: &ReposeFile,
    soil: &SoilFile,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<Sweep> {
    let gammas = &file.sweep.cohesion_energy_density_j_m3;
    let speeds = &file.sweep.lift_speed_m_s;
    let paper_gamma = soil.soil_soil.cohesion_energy_density_j_m3;
    let v_check = file.check.lift_speed_m_s;
    // Grid points, plus the paper's soil at the check speed if the grid lacks it.
    let mut jobs: Vec<(f64, Vec<f64>)> = gammas.iter().map(|&g| (g, speeds.clone())).collect();
    match jobs.iter_mut().find(|(g, _)| *g == paper_gamma) {
        Some((_, vs)) if vs.contains(&v_check) => {}
        Some((_, vs)) => vs.push(v_check),
        None => jobs.push((paper_gamma, vec![v_check])),
    }
    let fit = file.heap_fit();
    let seeds = &file.repose.seeds;
    let total: usize = seeds.len() * jobs.iter().map(|(_, vs)| vs.len() + 1).sum::<usize>();
    let mut done = 0usize;
    let mut rows: Vec<RunRow> = Vec::new();
    for &seed in seeds {
        for (gamma, vs) in &jobs {
            let spec0 = file.lift_spec(soil, *gamma, vs[0], seed);
            let msg = format!("fill Γ={gamma} seed {seed}");
            let t = Instant::now();
            let filled: Filled = fill(&spec0, &mut |f| {
                progress(&msg, (done as f64 + f) / total as f64)
            })
            .with_context(|| format!("filling the cylinder at Γ = {gamma} J/m³, seed {seed}"))?;
            let fill_wall = t.elapsed().as_secs_f64();
            done += 1;
            for &v in vs {
                let spec = file.lift_spec(soil, *gamma, v, seed);
                let msg = format!("lift Γ={gamma} v={v} seed {seed}");
                let t = Instant::now();
                let r = lift(&spec, &filled, &fit, &mut |f| {
                    progress(&msg, (done as f64 + f) / total as f64)
                })
                .with_context(|| {
                    format!("lifting at Γ = {gamma} J/m³, v = {v} m/s, seed {seed}")
                })?;
                done += 1;
                rows.push(RunRow {
                    seed,
                    cohesion_energy_density_j_m3: *gamma,
                    lift_speed_m_s: v,
                    particles: filled.positions.len(),
                    packing_fraction: filled.packing_fraction(&spec),
                    angle_deg: r.heap.mean_deg,
                    sector_std_deg: r.heap.std_deg,
                    heap_height_m: r.heap.height_m,
                    at_rest: r.at_rest,
                    lift_steps: r.steps,
                    lift_sim_time_s: r.sim_time_s,
                    lift_wall_s: t.elapsed().as_secs_f64(),
                    fill_wall_s: fill_wall,
                    dt_s: filled.dt,
                    heap: r.heap,
                });
            }
        }
    }
    progress("done", 1.0);
    let pick = |g: f64, v: f64| -> Vec<&RunRow> {
        rows.iter()
            .filter(|r| r.cohesion_energy_density_j_m3 == g && r.lift_speed_m_s == v)
            .collect()
    };
    let surface: Vec<SurfacePoint> = gammas
        .iter()
        .flat_map(|&g| speeds.iter().map(move |&v| (g, v)))
        .map(|(g, v)| surface_point(&pick(g, v), g, v))
        .collect();
    let cp = surface_point(&pick(paper_gamma, v_check), paper_gamma, v_check);
    let check = PaperCheck {
        cohesion_energy_density_j_m3: paper_gamma,
        lift_speed_m_s: v_check,
        angle_deg: cp.angle_deg,
        seed_std_deg: cp.seed_std_deg,
        sector_std_deg: cp.sector_std_deg,
        paper_angle_deg: file.check.paper_angle_deg,
        difference_deg: cp.angle_deg - file.check.paper_angle_deg,
    };
    Ok(Sweep {
        runs: rows,
        surface,
        check,
    })
}
