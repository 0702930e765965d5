//! The angle-of-repose sweep's outputs (`repose::sweep`): `surface.csv` (one line per lift run),
//! `surface.json` (inputs, seeds, version, per-run results and wall times), the plot
//! `angle_vs_cohesion.{svg,png}` (one line per lift speed), `check.json`/`check.txt` (the paper's soil
//! against its 28.5°) and the surface table printed to the terminal.

use crate::config::soil::SoilFile;
use crate::pipeline::Provenance;
use crate::plot::charts::{line_chart, LineChart, Series};
use crate::repose::config::ReposeFile;
use crate::repose::sweep::{PaperCheck, RunRow, SurfacePoint};
use anyhow::Result;
use serde::Serialize;
use std::path::Path;

/// Everything `surface.json` records.
#[derive(Serialize)]
pub struct ReposeSummary {
    pub provenance: Provenance,
    pub input_file: String,
    pub input: ReposeFile,
    pub soil: SoilFile,
    pub surface: Vec<SurfacePoint>,
    pub check: PaperCheck,
    pub runs: Vec<RunRow>,
    pub total_wall_s: f64,
    pub threads: usize,
}

/// `surface.csv`: one line per run.
pub fn csv(runs: &[RunRow]) -> String {
    let mut t = crate::io::csv::CsvTable::new(&[
        "seed",
        "cohesion_energy_density_j_m3",
        "lift_speed_m_s",
        "particles",
        "packing_fraction",
        "angle_deg",
        "sector_std_deg",
        "heap_height_m",
        "at_rest",
        "lift_steps",
        "lift_sim_time_s",
        "lift_wall_s",
        "fill_wall_s",
    ]);
    for r in runs {
        t.row(&[
            r.seed.to_string(),
            r.cohesion_energy_density_j_m3.to_string(),
            r.lift_speed_m_s.to_string(),
            r.particles.to_string(),
            format!("{:.4}", r.packing_fraction),
            format!("{:.4}", r.angle_deg),
            format!("{:.4}", r.sector_std_deg),
            format!("{:.5}", r.heap_height_m),
            r.at_rest.to_string(),
            r.lift_steps.to_string(),
            format!("{:.4}", r.lift_sim_time_s),
            format!("{:.2}", r.lift_wall_s),
            format!("{:.2}", r.fill_wall_s),
        ]);
    }
    t.finish()
}

/// The plot `<out>/angle_vs_cohesion.{svg,png}`: angle of repose against Γ, one line per lift speed of the
/// grid.
pub fn plot(file: &ReposeFile, surface: &[SurfacePoint], out: &Path) -> Result<()> {
    let chart = LineChart {
        title: format!(
            "Angle of repose (cylinder lift, R = {} mm, D = {} mm, H = {} mm)",
            file.repose.particle_radius_mm,
            file.repose.cylinder_diameter_mm,
            file.repose.cylinder_height_mm
        ),
        x_label: "cohesion energy density Γ [J/m³]".into(),
        y_label: "angle of repose [°]".into(),
        series: file
            .sweep
            .lift_speed_m_s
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
    Ok(())
}

/// `check.txt`: the sweep's soil (named `soil`) at the check point against the paper's 28.5°, over
/// `seeds` seeds.
pub fn check_text(check: &PaperCheck, soil: &str, seeds: usize) -> String {
    format!(
        "soil `{soil}` (Γ = {} J/m³, lift {} m/s): angle of repose {:.2}° (sector spread {:.2}°, seed spread \
         {:.2}° over {} seeds); paper 28.5° → difference {:+.2}°\n",
        check.cohesion_energy_density_j_m3,
        check.lift_speed_m_s,
        check.angle_deg,
        check.sector_std_deg,
        check.seed_std_deg,
        seeds,
        check.difference_deg
    )
}

/// The surface as a text table (printed).
pub fn table(surface: &[SurfacePoint]) -> String {
    let mut table = String::from("Γ [J/m³]   v [m/s]   angle [°]   sector sd [°]   seed sd [°]\n");
    for p in surface {
        table.push_str(&format!(
            "{:>8}   {:>7}   {:>9.2}   {:>13.2}   {:>11.2}\n",
            p.cohesion_energy_density_j_m3,
            p.lift_speed_m_s,
            p.angle_deg,
            p.sector_std_deg,
            p.seed_std_deg
        ));
    }
    table
}
