//! `mbopt fidelity [STUDY.toml]`: what each fidelity level costs and how far it is from the finest level
//! run (`study::fidelity`), written by `outputs::fidelity`.

use super::progress::Progress;
use crate::config::fidelity_study::FidelityStudyFile;
use crate::config::soil::load_or_paper;
use crate::io;
use crate::outputs::fidelity::{csv, loadavg, plots, report, Saved};
use crate::pipeline::engine::machine;
use crate::pipeline::Provenance;
use crate::store::Evaluations;
use crate::study::executor::prefetch;
use crate::study::fidelity::{designs, requests, run_fidelity, summarise};
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;

/// Fidelity study: the literature and modified designs at each fidelity level with several seeds; a table
/// and plots of every metric against wall time, with the error against the finest level and the seed
/// spread. Evaluations are cached per speed (shared with `mbopt reproduce`); a rerun resumes.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// Fidelity study file (TOML).
    #[arg(default_value = "studies/fidelity.toml")]
    pub study: PathBuf,
    /// Output directory [default: the study's output_dir].
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub caches: super::args::CacheArgs,
}

/// Run `mbopt fidelity`.
pub fn run(args: &Args) -> Result<()> {
    let t = Instant::now();
    let load_start = loadavg();
    let study = FidelityStudyFile::load(&args.study)?;
    let s = &study.fidelity_study;
    let out = args.out.clone().unwrap_or_else(|| s.output_dir.clone());
    let backend = args.caches.backend();
    let evaluations = Evaluations::open(&args.caches.eval_cache, &backend)?;
    if let Some(slurm) = args.caches.slurm(&out.join("slurm"))? {
        prefetch(&slurm, &evaluations, &requests(&study)?)?;
    }
    let mut bar = Progress::new("fidelity", 1000);
    let (rows, _) = run_fidelity(&study, &evaluations, &mut |label, f| bar.fraction(label, f))?;
    bar.finish();
    let levels = summarise(&study, &rows)?;
    let wall = t.elapsed().as_secs_f64();
    let reference =
        crate::outputs::fidelity::reference_of(&levels).map_or("", |l| l.level.as_str());
    let provenance = Provenance::current();
    let mut text = format!(
        "# mbopt fidelity: `{}`\n\n{}, machine: {}, load average at start {load_start}, at end {}; \
         this command's wall time {wall:.0} s (cached evaluations are not rerun: their wall time is the one \
         measured when they ran). Speeds {:?} m/s; designs {} and {}; soil {}.\n\n",
        s.name,
        provenance.line(),
        machine(),
        loadavg(),
        s.speeds_m_s,
        s.literature_design.display(),
        s.modified_design.display(),
        s.soil
            .as_ref()
            .map_or("the paper's table".to_string(), |p| p.display().to_string())
    );
    text.push_str(&report(&levels));
    let (literature_design, modified_design) = designs(&study)?;
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    io::write_text(&out.join("fidelity.md"), &text)?;
    io::write_text(&out.join("fidelity.csv"), &csv(&rows))?;
    io::write_json(
        &out.join("fidelity.json"),
        &Saved {
            provenance,
            machine: machine(),
            load_average_start: load_start,
            load_average_end: loadavg(),
            study_file: args.study.display().to_string(),
            study: &study,
            literature_design,
            modified_design,
            soil: load_or_paper(s.soil.as_deref())?,
            reference_level: reference,
            wall_s: wall,
            levels: &levels,
            rows: &rows,
        },
    )?;
    plots(&levels, &out)?;
    print!("{text}");
    println!("wrote {}", out.display());
    Ok(())
}
