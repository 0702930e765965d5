//! Runs the DEM throughput benchmark (issue 3, item 8):
//! `cargo run --release --example dem_bench [--bed FILE] [--steps N] [--threads 1,2]`.
//! With `--bed`, the settled bed is read from FILE when it exists (a checkpoint) and written there
//! otherwise, so repeated timings skip the settling. Until `mbopt bench` exists this is the command.

use mbopt::dem::bench::{measure, settle, BenchConfig};
use mbopt::dem::Simulation;

fn main() -> anyhow::Result<()> {
    let mut cfg = BenchConfig::default();
    let mut bed: Option<String> = None;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = || {
            it.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--bed" => bed = Some(val()?.clone()),
            "--steps" => cfg.steps = val()?.parse()?,
            "--settle" => cfg.settle_steps = val()?.parse()?,
            "--warm" => cfg.warm_steps = val()?.parse()?,
            "--threads" => {
                cfg.threads = val()?
                    .split(',')
                    .map(|t| t.parse())
                    .collect::<Result<_, _>>()?
            }
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let (sim, secs) = match &bed {
        Some(path) if std::path::Path::new(path).exists() => {
            (Simulation::restore(&std::fs::read(path)?)?, 0.0)
        }
        _ => {
            let (sim, secs) = settle(&cfg)?;
            if let Some(path) = &bed {
                let bytes = sim.checkpoint();
                mbopt::io::write_atomic(std::path::Path::new(path), |w| w.write_all(&bytes))?;
            }
            (sim, secs)
        }
    };
    let r = measure(&sim, &cfg, secs)?;
    println!(
        "particles {} settle {:.1} s top {:.4} m KE {:.3e} J pairs {} bytes/particle {:.0}",
        r.particles,
        r.settle_seconds,
        r.bed_top,
        r.settled_kinetic_energy,
        r.pairs,
        r.bytes_per_particle
    );
    for t in &r.timings {
        println!(
            "threads {} steps {} time {:.2} s particle-steps/s {:.4e} rebuilds {}",
            t.threads, cfg.steps, t.seconds, t.particle_steps_per_second, t.rebuilds
        );
    }
    Ok(())
}
