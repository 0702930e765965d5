//! `mbopt repose`: the angle-of-repose calibration sweep (paper §"Model validation"). For every seed and
//! cohesion Γ the cylinder is filled once; every lift speed lifts a copy of that fill. Writes the
//! angle-of-repose surface as `surface.csv` and `surface.json` (inputs, seeds, version, per-run results and
//! wall times), the plot `angle_vs_cohesion.{svg,png}` (one line per lift speed) and `check.json`/`check.txt`
//! (the paper's soil against its 28.5°).

use crate::config::soil::SoilFile;
use crate::io;
use crate::plot::charts::{line_chart, LineChart, Series};
use crate::repose::config::ReposeFile;
use crate::repose::{fill, lift, Filled, HeapAngle};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::progress::Progress;

/// One lift run.
#[derive(Clone, Debug, Serialize)]
pub struct RunRow {
    pub seed: u64,
    pub cohesion_energy_density_j_m3: f64,
    pub lift_speed_m_s: f64,
    pub particles: usize,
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

/// Everything `surface.json` records.
#[derive(Serialize)]
pub struct ReposeSummary {
    pub provenance: crate::pipeline::Provenance,
    pub input_file: String,
    pub input: ReposeFile,
    pub soil: SoilFile,
    pub surface: Vec<SurfacePoint>,
    pub check: PaperCheck,
    pub runs: Vec<RunRow>,
    pub total_wall_s: f64,
    pub threads: usize,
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

/// Angle-of-repose calibration (the paper's cylinder lift): sweep cohesion energy density × lift speed,
/// write the angle-of-repose surface (CSV, JSON, plot) and compare the paper's soil with its 28.5°.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Sweep file (TOML); configs/repose-paper.toml is the paper's grid at R = 2 mm (hours).
    #[arg(default_value = "configs/repose.toml")]
    pub config: PathBuf,
    /// Output directory [default: out/repose-<name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `mbopt repose`.
pub fn run(args: &Args) -> Result<()> {
    let (config, out) = (args.config.as_path(), args.out.as_deref());
    let t_all = Instant::now();
    let (file, soil) = ReposeFile::load(config)?;
    let out: PathBuf = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out").join(format!("repose-{}", file.repose.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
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
    let mut bar = Progress::new("repose", 1000);
    let mut done = 0usize;
    let mut rows: Vec<RunRow> = Vec::new();
    for &seed in seeds {
        for (gamma, vs) in &jobs {
            let spec0 = file.lift_spec(&soil, *gamma, vs[0], seed);
            let msg = format!("fill Γ={gamma} seed {seed}");
            let t = Instant::now();
            let filled: Filled = fill(&spec0, &mut |f| {
                bar.set(
                    &msg,
                    ((done as f64 + f) / total as f64 * 1000.0) as u64,
                    1000,
                )
            })
            .with_context(|| format!("filling the cylinder at Γ = {gamma} J/m³, seed {seed}"))?;
            let fill_wall = t.elapsed().as_secs_f64();
            done += 1;
            for &v in vs {
                let spec = file.lift_spec(&soil, *gamma, v, seed);
                let msg = format!("lift Γ={gamma} v={v} seed {seed}");
                let t = Instant::now();
                let r = lift(&spec, &filled, &fit, &mut |f| {
                    bar.set(
                        &msg,
                        ((done as f64 + f) / total as f64 * 1000.0) as u64,
                        1000,
                    )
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
    bar.set("done", 1000, 1000);
    bar.finish();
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
    // CSV: one line per run.
    let mut csv = String::from(
        "seed,cohesion_energy_density_j_m3,lift_speed_m_s,particles,angle_deg,sector_std_deg,\
         heap_height_m,at_rest,lift_steps,lift_sim_time_s,lift_wall_s,fill_wall_s\n",
    );
    for r in &rows {
        csv.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.5},{},{},{:.4},{:.2},{:.2}\n",
            r.seed,
            r.cohesion_energy_density_j_m3,
            r.lift_speed_m_s,
            r.particles,
            r.angle_deg,
            r.sector_std_deg,
            r.heap_height_m,
            r.at_rest,
            r.lift_steps,
            r.lift_sim_time_s,
            r.lift_wall_s,
            r.fill_wall_s
        ));
    }
    io::write_text(&out.join("surface.csv"), &csv)?;
    let chart = LineChart {
        title: format!(
            "Angle of repose (cylinder lift, R = {} mm, D = {} mm, H = {} mm)",
            file.repose.particle_radius_mm,
            file.repose.cylinder_diameter_mm,
            file.repose.cylinder_height_mm
        ),
        x_label: "cohesion energy density Γ [J/m³]".into(),
        y_label: "angle of repose [°]".into(),
        series: speeds
            .iter()
            .map(|&v| Series {
                name: format!("lift {v} m/s"),
                points: surface
                    .iter()
                    .filter(|p| p.lift_speed_m_s == v)
                    .map(|p| (p.cohesion_energy_density_j_m3, p.angle_deg))
                    .collect(),
            })
            .collect(),
    };
    line_chart(&chart, &out.join("angle_vs_cohesion")).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    let check_text = format!(
        "paper soil (Γ = {} J/m³, lift {} m/s): angle of repose {:.2}° (sector spread {:.2}°, seed spread \
         {:.2}° over {} seeds); paper 28.5° → difference {:+.2}°\n",
        check.cohesion_energy_density_j_m3,
        check.lift_speed_m_s,
        check.angle_deg,
        check.sector_std_deg,
        check.seed_std_deg,
        seeds.len(),
        check.difference_deg
    );
    let mut table = String::from("Γ [J/m³]   v [m/s]   angle [°]   sector sd [°]   seed sd [°]\n");
    for p in &surface {
        table.push_str(&format!(
            "{:>8}   {:>7}   {:>9.2}   {:>13.2}   {:>11.2}\n",
            p.cohesion_energy_density_j_m3,
            p.lift_speed_m_s,
            p.angle_deg,
            p.sector_std_deg,
            p.seed_std_deg
        ));
    }
    let summary = ReposeSummary {
        provenance: crate::pipeline::Provenance::current(),
        input_file: config.display().to_string(),
        input: file.clone(),
        soil,
        surface,
        check,
        runs: rows,
        total_wall_s: t_all.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    io::write_json(&out.join("surface.json"), &summary)?;
    io::write_json(&out.join("check.json"), &summary.check)?;
    io::write_text(&out.join("check.txt"), &check_text)?;
    print!("{table}{check_text}");
    println!(
        "wall time {:.1} s on {} threads; wrote {}/{{surface.csv, surface.json, angle_vs_cohesion.svg, \
         angle_vs_cohesion.png, check.json, check.txt}}",
        summary.total_wall_s,
        summary.threads,
        out.display()
    );
    Ok(())
}
