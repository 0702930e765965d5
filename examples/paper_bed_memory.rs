//! Memory and step cost of the paper's bed held as one simulation (docs/benchmarks.md, issue: the paper's
//! scene). A settled screening bed (R = 5 mm, 1 m, seed 1, read from or prepared into `out/beds`) is scaled
//! to R = 2 mm, which keeps its contact network, and mirrored along every axis until it fills the paper's
//! 3 × 0.5 × 0.1 m box (a mirror image across a face of the box never overlaps the original). Every particle
//! moves, as at the `paper` preset (`active_margin_m = 0`). The example runs STEPS steps and prints the
//! particle count, the engine's own bytes per particle (`Simulation::memory_bytes`), the process's resident
//! peak (VmHWM, /proc/self/status, Linux) and the particle-steps per second.
//!
//! `cargo run --release --example paper_bed_memory -- [STEPS]` (default 100).
use mbopt::dem::{ParticleInit, Simulation, SOIL};
use mbopt::pipeline::EvalRequest;
use mbopt::scene::bed::BedSpec;
use mbopt::store::beds::load_or_prepare;
use std::path::{Path, PathBuf};

#[path = "common/proc_status.rs"]
mod proc_status;
use proc_status::status_kib;

/// The spheres of `x`, `r` (inside the box `0 … extent`) scaled by `s` and mirrored across the box's faces
/// until they fill `0 … target`, keeping those wholly inside `target`.
fn scale_and_mirror(
    x: &[[f64; 3]],
    r: &[f64],
    extent: [f64; 3],
    s: f64,
    target: [f64; 3],
) -> Vec<([f64; 3], f64)> {
    let e = extent.map(|v| v * s);
    let copies = [0, 1, 2].map(|a| (target[a] / e[a]).ceil() as i64);
    let mut out = Vec::new();
    for i in 0..copies[0] {
        for j in 0..copies[1] {
            for k in 0..copies[2] {
                let c = [i, j, k];
                for (p, &rad) in x.iter().zip(r) {
                    let rad = rad * s;
                    let q: [f64; 3] = [0, 1, 2].map(|a| {
                        let v = p[a] * s;
                        let local = if c[a] % 2 == 0 { v } else { e[a] - v };
                        c[a] as f64 * e[a] + local
                    });
                    if (0..3).all(|a| q[a] - rad >= 0.0 && q[a] + rad <= target[a]) {
                        out.push((q, rad));
                    }
                }
            }
        }
    }
    out
}

fn main() -> anyhow::Result<()> {
    let steps: u64 = std::env::args()
        .nth(1)
        .map_or(Ok(100), |s| s.parse())
        .map_err(|e| anyhow::anyhow!("STEPS: {e}"))?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let req = EvalRequest::from_files(
        &root.join("configs/modified.toml"),
        &[1.0],
        "screening",
        None,
        1,
    )?;
    let screening = req.bed_spec();
    let (bed, cached) = load_or_prepare(Some(Path::new("out/beds")), &screening, &mut |_| {})?;
    let paper = EvalRequest::from_files(
        &root.join("configs/modified.toml"),
        &[1.0],
        "paper",
        None,
        1,
    )?;
    let spec: BedSpec = paper.bed_spec();
    let target = [spec.width_m, spec.length_m, spec.depth_m];
    let extent = [screening.width_m, screening.length_m, screening.depth_m];
    let s = spec.radius_m / screening.radius_m;
    let rss0 = status_kib("VmRSS:");
    let spheres = scale_and_mirror(&bed.positions, &bed.radii, extent, s, target);
    let init: Vec<ParticleInit> = spheres
        .iter()
        .map(|&(x, r)| ParticleInit::at_rest(x, r, SOIL))
        .collect();
    let n = init.len();
    let mut sim = Simulation::new(spec.sim_config(0.35)?)?;
    sim.add_particles(&init)?;
    drop(init);
    let t = std::time::Instant::now();
    sim.run(1)?;
    let first = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    sim.run(steps)?;
    let wall = t.elapsed().as_secs_f64();
    let peak = status_kib("VmHWM:");
    let engine = sim.memory_bytes();
    println!(
        "paper bed {:.1} × {:.1} × {:.2} m, R = {} mm (screening bed scaled by {s}{}): {n} particles, {} contact \
         pairs in the list; engine arrays {:.2} GB = {:.0} B per particle; process peak {:.2} GB (VmHWM; \
         {:.2} GB resident before the bed was built) = {:.0} B per particle above that; first step (neighbour \
         build) {first:.1} s, then {steps} steps in {wall:.1} s = {:.3e} particle-steps/s",
        target[1],
        target[0],
        target[2],
        spec.radius_m * 1e3,
        if cached { ", from the cache" } else { "" },
        sim.pair_count(),
        engine as f64 / 1e9,
        engine as f64 / n as f64,
        peak as f64 * 1024.0 / 1e9,
        rss0 as f64 * 1024.0 / 1e9,
        (peak - rss0) as f64 * 1024.0 / n as f64,
        n as f64 * steps as f64 / wall
    );
    Ok(())
}
