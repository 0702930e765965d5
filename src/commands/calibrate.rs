//! `mbopt calibrate`: fit soil parameters to a measured angle of repose (`repose::calibrate`), written by
//! `outputs::calibrate`: `soil-calibrated.toml`, `path.{csv,json}`, `angle_vs_parameters.{svg,png}` and
//! `calibration.{md,json}`.

use super::progress::Progress;
use crate::outputs::calibrate::{fitted, write_all, Report};
use crate::pipeline::Provenance;
use crate::repose::calibrate::{calibrate, CalibrationFile, Outcome};
use crate::store::Cache;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Soil calibration: find the soil parameters (μr, Γ, μ, E within the file's ranges) whose cylinder-lift
/// heap reproduces a measured angle of repose, each point averaged over seeds; every lift run is cached,
/// so a killed calibration resumes.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// Calibration file (TOML), e.g. configs/calibrate.toml.
    pub config: PathBuf,
    /// Output directory [default: out/calibrate-<scene name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cache of lift runs [default: out/calibrate-cache].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Most parameter points this invocation measures [default: the file's solver.max_points].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(2..=200))]
    pub max_points: Option<u16>,
}

/// Run `mbopt calibrate`.
pub fn run(args: &Args) -> Result<()> {
    let t_all = Instant::now();
    let (file, soil) = CalibrationFile::load(&args.config)?;
    if let Some(n) = args.max_points {
        anyhow::ensure!(
            n as usize > file.parameters.len(),
            "--max-points {n}: needs at least {} points for {} parameter(s)",
            file.parameters.len() + 1,
            file.parameters.len()
        );
    }
    let out: PathBuf = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("calibrate-{}", file.scene.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let cache_dir = args
        .cache
        .clone()
        .unwrap_or_else(|| Path::new("out").join("calibrate-cache"));
    let cache = Cache::open(&cache_dir)?;
    let mut bar = Progress::new("calibrate", 1000);
    let c = calibrate(
        &file,
        &soil,
        &cache,
        args.max_points.map(usize::from),
        &mut |label, f| bar.fraction(label, f),
    )?;
    bar.finish();
    let report = Report {
        provenance: Provenance::current(),
        input_file: args.config.display().to_string(),
        input: &file,
        base_soil: &soil,
        outcome: c.fit.outcome,
        fitted: fitted(&file, &soil, &c),
        angle_deg: c.fit.angle.mean_deg,
        angle_se_deg: c.fit.angle.se_deg,
        from_line: c.fit.from_line,
        nearest: &c.fit.nearest,
        target_deg: file.target.angle_deg,
        tolerance_deg: file.target.tolerance_deg,
        lift_speed_m_s: file.target.lift_speed_m_s,
        points: c.points.len(),
        max_points_override: args.max_points,
        computed_runs: c.computed_runs,
        cached_runs: c.cached_runs,
        calibrated_soil: &c.soil,
        total_wall_s: t_all.elapsed().as_secs_f64(),
    };
    write_all(&out, &report, &c)?;
    for f in &report.fitted {
        println!("{} = {:.5} ± {:.5}", f.name, f.value, f.sigma);
    }
    println!(
        "angle {:.2}° ± {:.2}° (target {}° ± {}°): {:?}; {} points, {} runs computed, {} cached; wall {:.1} s; \
         wrote {}/{{soil-calibrated.toml, path.csv, path.json, angle_vs_parameters.svg, \
         angle_vs_parameters.png, calibration.md, calibration.json}}",
        report.angle_deg,
        report.angle_se_deg,
        report.target_deg,
        report.tolerance_deg,
        report.outcome,
        report.points,
        report.computed_runs,
        report.cached_runs,
        report.total_wall_s,
        out.display()
    );
    if report.outcome == Outcome::OutOfReach {
        let ends: Vec<String> = c
            .points
            .iter()
            .map(|p| {
                format!(
                    "{:?} → {:.2}° ± {:.2}°",
                    p.params, p.angle.mean_deg, p.angle.se_deg
                )
            })
            .collect();
        anyhow::bail!(
            "{}: target {}° ± {}° is out of reach of the parameter range ({}); widen [[parameter]] min/max",
            args.config.display(),
            report.target_deg,
            report.tolerance_deg,
            ends.join(", ")
        );
    }
    Ok(())
}
