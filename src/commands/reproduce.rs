//! `mbopt reproduce`: the paper's comparison, literature vs modified at 0.5, 0.8 and 1.0 m/s
//! (`study::reproduce`), written by `outputs::reproduce`.

use super::progress::Progress;
use crate::io;
use crate::outputs::reproduce::{draft_vs_speed, tables, Saved};
use crate::pipeline::engine::machine;
use crate::pipeline::{EvalRequest, Provenance};
use crate::store::Evaluations;
use crate::study::executor::prefetch;
use crate::study::reproduce::run_reproduce;
use anyhow::Result;
use std::path::PathBuf;
use std::time::Instant;

/// Reproduce the paper's comparison: literature vs modified design at 0.5, 0.8 and 1.0 m/s, with tables
/// shaped like the paper's and our relative changes beside the paper's.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    #[arg(long, default_value = "screening", help = super::args::fidelity_help())]
    pub fidelity: String,
    /// Soil and tool material file [default: the paper's table].
    #[arg(long)]
    pub soil: Option<PathBuf>,
    /// Seed of the soil bed (shared by both designs).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Speeds [m/s].
    #[arg(long, value_delimiter = ',', default_value = "0.5,0.8,1.0")]
    pub speed: Vec<f64>,
    /// Literature design file.
    #[arg(long, default_value = "configs/literature.toml")]
    pub literature: PathBuf,
    /// Modified design file.
    #[arg(long, default_value = "configs/modified.toml")]
    pub modified: PathBuf,
    /// Output directory [default: out/reproduce-<fidelity>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub caches: super::args::CacheArgs,
}

/// Run `mbopt reproduce`.
pub fn run(args: &Args) -> Result<()> {
    let t = Instant::now();
    let request = |design: &PathBuf| {
        EvalRequest::from_files(
            design,
            &args.speed,
            &args.fidelity,
            args.soil.as_deref(),
            args.seed,
        )
    };
    let (lit_req, mod_req) = (request(&args.literature)?, request(&args.modified)?);
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("reproduce-{}", lit_req.fidelity.name))
    });
    let backend = args.caches.backend();
    let evaluations = Evaluations::open(&args.caches.eval_cache, &backend)?;
    if let Some(slurm) = args.caches.slurm(&out.join("slurm"))? {
        prefetch(&slurm, &evaluations, &[lit_req.clone(), mod_req.clone()])?;
    }
    let mut bar = Progress::new("reproduce", 1000);
    let (lit, md, hits) = run_reproduce(&lit_req, &mod_req, &evaluations, &mut |l, f| {
        bar.fraction(l, f)
    })?;
    bar.finish();
    let wall = t.elapsed().as_secs_f64();
    // Cached speeds cost nothing now: report what the evaluations took when they ran.
    let eval_wall = lit.wall_s + md.wall_s;
    // A run resumed from checkpoints sums its pieces in `cost.wall_s`; `wall_s` is the finishing process's.
    let plough_wall: f64 = lit
        .speeds
        .iter()
        .chain(&md.speeds)
        .map(|s| s.cost.wall_s)
        .sum();
    let runs = 2 * args.speed.len();
    let provenance = Provenance::current();
    let mut report = format!(
        "# mbopt reproduce: literature vs modified\n\n{}, machine: {}; the {runs} ploughing runs took \
         {plough_wall:.0} s of wall time when they ran (every piece of a run resumed from checkpoints; bed \
         preparation not included, see \"Cost\" at the end); {hits} of them were read from the evaluation \
         cache by this command, which took {wall:.0} s\n\nDesigns `{}` and `{}`, soil {}, fidelity `{}`, bed seed {}, \
         speeds {:?} m/s.\n\n",
        provenance.line(),
        machine(),
        args.literature.display(),
        args.modified.display(),
        args.soil
            .as_ref()
            .map_or("the paper's table".to_string(), |p| format!("`{}`", p.display())),
        lit_req.fidelity.name,
        args.seed,
        args.speed,
    );
    report.push_str(&tables(&lit, &md));
    std::fs::create_dir_all(&out)?;
    io::write_text(&out.join("reproduce.md"), &report)?;
    io::write_json(
        &out.join("reproduce.json"),
        &Saved {
            provenance,
            machine: machine(),
            wall_s: wall,
            evaluations_wall_s: eval_wall,
            ploughing_wall_s: plough_wall,
            cached_runs: hits,
            literature: (&lit_req, &lit),
            modified: (&mod_req, &md),
        },
    )?;
    draft_vs_speed(
        &lit,
        &md,
        [lit_req.design.design.scale, mod_req.design.design.scale],
        &out.join("draft_vs_speed"),
    )?;
    print!("{report}");
    println!("wrote {}", out.display());
    Ok(())
}
