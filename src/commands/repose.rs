//! `mbopt repose`: the angle-of-repose calibration sweep (paper §"Model validation", `repose::sweep`),
//! written by `outputs::repose`: `surface.csv`, `surface.json`, the plot `angle_vs_cohesion.{svg,png}` and
//! `check.json`/`check.txt` (the sweep's soil at the check point against the paper's 28.5°).

use super::progress::Progress;
use crate::io;
use crate::outputs::repose::{check_text, csv, plot, table, ReposeSummary};
use crate::pipeline::Provenance;
use crate::repose::config::ReposeFile;
use crate::repose::sweep::run_sweep;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Angle-of-repose calibration (the paper's cylinder lift): sweep cohesion energy density × lift speed,
/// write the angle-of-repose surface (CSV, JSON, plot) and compare the paper's soil with its 28.5°.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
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
    let mut bar = Progress::new("repose", 1000);
    let sweep = run_sweep(&file, &soil, &mut |label, f| bar.fraction(label, f))?;
    bar.finish();
    io::write_text(&out.join("surface.csv"), &csv(&sweep.runs))?;
    plot(&file, &sweep.surface, &out)?;
    let check_text = check_text(&sweep.check, &soil.name, file.repose.seeds.len());
    let table = table(&sweep.surface);
    let summary = ReposeSummary {
        provenance: Provenance::current(),
        input_file: config.display().to_string(),
        input: file.clone(),
        soil,
        surface: sweep.surface,
        check: sweep.check,
        runs: sweep.runs,
        total_wall_s: t_all.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    io::write_json(&out.join("surface.json"), &summary)?;
    #[derive(serde::Serialize)]
    struct CheckFile<'a, T> {
        provenance: &'a Provenance,
        input_file: &'a str,
        seeds: &'a [u64],
        #[serde(flatten)]
        check: &'a T,
    }
    io::write_json(
        &out.join("check.json"),
        &CheckFile {
            provenance: &summary.provenance,
            input_file: &summary.input_file,
            seeds: &file.repose.seeds,
            check: &summary.check,
        },
    )?;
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
