//! `mbopt bench`: the DEM throughput benchmark (issue 3): the LIGGGHTS reference scene (`../shared/liggghts-bench/`:
//! ~51 500 spheres of R = 5 mm settled in a 1.0 × 0.5 m box, full model HM + history + cdt + sjkr), timed on
//! 1 and 2 threads; prints particle-steps per second, memory per particle and the share of each step
//! phase, writes a JSON report.

use crate::dem::bench::{measure, settle, BenchConfig};
use crate::dem::Simulation;
use crate::pipeline::engine::machine;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// DEM throughput benchmark on the LIGGGHTS reference scene (~51 500 spheres of R = 5 mm, full model):
/// particle-steps per second on each thread count and memory per particle. Compare side by side with
/// LIGGGHTS on the same machine (../shared/liggghts-bench/README.md).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Timed steps.
    #[arg(long, default_value_t = 2000)]
    pub steps: u64,
    /// Thread counts to time.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Verlet skin [mm] instead of the scene's 2 mm (LIGGGHTS `neighbor` skin; a speed knob only).
    #[arg(long)]
    pub skin_mm: Option<f64>,
    /// Pair kernel: `lanes` (widest vector unit), `avx2`, `baseline` (SSE2) or `scalar` (one
    /// contact at a time). All give the same bits; for A/B runs.
    #[arg(long, default_value = "lanes", value_parser = ["lanes", "avx2", "baseline", "scalar"])]
    pub pair_kernel: String,
    /// Settled-bed checkpoint (written on the first run, reused after).
    #[arg(long, default_value = "out/bench-bed.ckpt")]
    pub bed: PathBuf,
    /// JSON report.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run the benchmark; the settled bed is cached as a checkpoint at `bed` (reused when present).
pub fn run(args: &Args) -> Result<()> {
    let (steps, threads, skin_mm, pair_kernel, bed, out) = (
        args.steps,
        &args.threads,
        args.skin_mm,
        args.pair_kernel.as_str(),
        args.bed.as_path(),
        args.out.as_deref(),
    );
    if steps == 0 || steps > 10_000_000 {
        anyhow::bail!("--steps {steps}: allowed 1 … 10000000 timed steps");
    }
    if let Some(&t) = threads.iter().find(|&&t| t == 0 || t > 4096) {
        anyhow::bail!("--threads {t}: allowed 1 … 4096 threads per timing");
    }
    if let Some(mm) = skin_mm.filter(|mm| !(mm.is_finite() && *mm > 0.0 && *mm <= 10.0)) {
        anyhow::bail!("--skin-mm {mm}: the Verlet skin must be in (0, 10] mm");
    }
    let cfg = BenchConfig {
        steps,
        threads: threads.to_vec(),
        ..BenchConfig::default()
    };
    let reused = bed.exists();
    let (mut sim, secs) = if reused {
        let bytes = std::fs::read(bed).with_context(|| format!("cannot read {}", bed.display()))?;
        (Simulation::restore(&bytes)?, 0.0)
    } else {
        eprintln!(
            "settling the benchmark bed (once; cached at {}) …",
            bed.display()
        );
        let (sim, secs) = settle(&cfg)?;
        let bytes = sim.checkpoint();
        crate::io::write_atomic(bed, |w| w.write_all(&bytes))?;
        (sim, secs)
    };
    if let Some(mm) = skin_mm {
        sim.set_skin(mm * 1e-3)?;
    }
    use crate::dem::PairKernel;
    sim.set_pair_kernel(match pair_kernel {
        "avx2" => PairKernel::LanesAvx2,
        "baseline" => PairKernel::LanesBaseline,
        "scalar" => PairKernel::Scalar,
        _ => PairKernel::Lanes,
    });
    let r = measure(&sim, &cfg, secs)?;
    println!(
        "particles {}  settle {:.1} s  bed top {:.4} m  pairs {}  memory {:.0} bytes/particle",
        r.particles, r.settle_seconds, r.bed_top, r.pairs, r.bytes_per_particle
    );
    for t in &r.timings {
        println!(
            "threads {}  steps {}  {:.2} s  {:.4e} particle-steps/s  rebuilds {}  pairs {} ({} across force blocks)",
            t.threads,
            steps,
            t.seconds,
            t.particle_steps_per_second,
            t.rebuilds,
            t.pairs,
            t.crossing_pairs
        );
        let p = &t.phases;
        let pct = |x: f64| 100.0 * x / p.total_s().max(f64::MIN_POSITIVE);
        println!(
            "  phases: drift {:.0} %  rebuild {:.0} %  pairs {:.0} %  meshes {:.0} %  gather+walls+kick {:.0} %",
            pct(p.drift_s),
            pct(p.rebuild_s),
            pct(p.pairs_s),
            pct(p.mesh_s),
            pct(p.finish_s)
        );
    }
    println!("machine: {}", machine());
    if let Some(out) = out {
        #[derive(serde::Serialize)]
        struct Saved<'a> {
            provenance: crate::pipeline::Provenance,
            machine: String,
            /// The scene and what the flags changed in it.
            config: &'a BenchConfig,
            skin_mm: Option<f64>,
            pair_kernel: &'a str,
            /// The settled bed's checkpoint, and whether this run settled it or read it.
            bed: &'a std::path::Path,
            bed_settled_here: bool,
            report: &'a crate::dem::bench::BenchReport,
        }
        crate::io::write_json(
            out,
            &Saved {
                provenance: crate::pipeline::Provenance::current(),
                machine: machine(),
                config: &cfg,
                skin_mm,
                pair_kernel,
                bed,
                bed_settled_here: !reused,
                report: &r,
            },
        )?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
