//! `mbopt bench`: the DEM throughput benchmark (issue 3): the LIGGGHTS reference scene (`../shared/liggghts-bench/`:
//! ~51 500 spheres of R = 5 mm settled in a 1.0 × 0.5 m box, full model HM + history + cdt + sjkr), timed on
//! 1 and 2 threads; prints particle-steps per second and memory per particle, writes a JSON report.

use crate::dem::bench::{measure, settle, BenchConfig};
use crate::dem::Simulation;
use anyhow::{Context, Result};
use std::path::Path;

/// Run the benchmark; the settled bed is cached as a checkpoint at `bed` (reused when present).
pub fn run(steps: u64, threads: &[usize], bed: &Path, out: Option<&Path>) -> Result<()> {
    let cfg = BenchConfig {
        steps,
        threads: threads.to_vec(),
        ..BenchConfig::default()
    };
    let (sim, secs) = if bed.exists() {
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
    let r = measure(&sim, &cfg, secs)?;
    println!(
        "particles {}  settle {:.1} s  bed top {:.4} m  pairs {}  memory {:.0} bytes/particle",
        r.particles, r.settle_seconds, r.bed_top, r.pairs, r.bytes_per_particle
    );
    for t in &r.timings {
        println!(
            "threads {}  steps {}  {:.2} s  {:.4e} particle-steps/s  rebuilds {}",
            t.threads, steps, t.seconds, t.particle_steps_per_second, t.rebuilds
        );
    }
    println!("machine: {}", super::reproduce::machine());
    if let Some(out) = out {
        crate::io::write_json(out, &r)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
