//! A tiled bed against the same bed settled in one piece, at screening fidelity (docs/design.md §4.1):
//! particles per metre, interior solid fraction, the profiles over depth and along travel (the joints'
//! slabs apart), the preparation's cost, and the modified design ploughed at 1 m/s on both beds with every
//! catalogue metric ± SE and the difference tiled − whole.
//!
//! `cargo run --release --example bed_tiling_check -- OUT_DIR LENGTH_M TILE_M [SEED [CACHE_DIR]]` (e.g.
//! `results/bed-tiling 3 0.5 1 results/cost-per-metre/cache`). Beds are read from or prepared into `out/beds`
//! (a bed's preparation wall time is measured only when this run prepares it); evaluations are cached in
//! CACHE_DIR (default OUT_DIR/cache), where the whole bed's evaluation is the one `examples/cost_per_metre.rs`
//! stores for that length. Writes OUT_DIR/table.md and OUT_DIR/table.json.

use mbopt::objective::CATALOGUE;
use mbopt::pipeline::{DemBackend, EvalRequest, Provenance};
use mbopt::scene::bed::{lattice_particles, Bed};
use mbopt::scene::bed_tiling::{slab_packing, tile_of};
use mbopt::store::beds::load_or_prepare;
use mbopt::store::Evaluations;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(a.len() >= 3, "OUT_DIR LENGTH_M TILE_M [SEED [CACHE_DIR]]");
    let out = PathBuf::from(&a[0]);
    let length_m: f64 = a[1].parse()?;
    let tile_m: f64 = a[2].parse()?;
    let seed: u64 = a.get(3).map_or(Ok(1), |s| s.parse())?;
    let cache = a.get(4).map_or(out.join("cache"), PathBuf::from);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let request = |tiled: bool| -> anyhow::Result<EvalRequest> {
        let mut r = EvalRequest::from_files(
            &root.join("configs/modified.toml"),
            &[1.0],
            "screening",
            None,
            seed,
        )?;
        r.fidelity.bed_length_m = length_m;
        r.fidelity.name = format!("screening-{length_m}m");
        if tiled {
            r.fidelity.bed_tile_length_m = Some(tile_m);
            r.fidelity.name += "-tiled";
        }
        Ok(r)
    };
    let beds = Path::new("out/beds");
    let mut rows = Vec::new();
    for tiled in [false, true] {
        let req = request(tiled)?;
        let spec = req.bed_spec();
        let t = std::time::Instant::now();
        eprintln!("{} bed …", if tiled { "tiled" } else { "whole" });
        let (bed, cached) = load_or_prepare(Some(beds), &spec, &mut |_| {})?;
        let wall = (!cached).then(|| t.elapsed().as_secs_f64());
        // Preparation particle-steps, bounded above by (lattice) × (steps) for each settled piece.
        let cost = match tile_of(&spec) {
            Some((tile_spec, n)) => {
                let (tile, _) = load_or_prepare(Some(beds), &tile_spec, &mut |_| {})?;
                eprintln!("  {n} tiles of {:.3} m", tile_spec.length_m);
                lattice_particles(&tile_spec) as f64 * tile.steps as f64
                    + bed.positions.len() as f64 * (bed.steps - tile.steps) as f64
            }
            None => lattice_particles(&spec) as f64 * bed.steps as f64,
        };
        rows.push((tiled, req, bed, wall, cost));
    }
    let slab_m = 0.05;
    let prof = |b: &Bed| {
        let n = (b.spec.length_m / slab_m).round() as usize;
        slab_packing(&b.spec, &b.positions, &b.radii, 1, n)
    };
    let depth = |b: &Bed| slab_packing(&b.spec, &b.positions, &b.radii, 2, 5);
    let mut md = format!(
        "# Tiled bed against one settled in one piece\n\n{}. Screening fidelity (R = 5 mm, 0.5 × 0.1 m), {length_m} m \
         bed, seed {seed}, tiles of at most {tile_m} m; `cargo run --release --example bed_tiling_check -- {}`. \
         Slabs along travel are {slab_m} m long; the joints' slabs are those holding a joint, the end slabs (one \
         at each wall) left out of both means.\n\n| bed | particles | per m | interior packing | along travel: \
         mean ± SD | joints' slabs | depth profile (floor → top) | preparation particle-steps (≤) | preparation \
         wall [s] |\n|---|---|---|---|---|---|---|---|---|\n",
        Provenance::current().line(),
        a.join(" ")
    );
    let mut json_rows = Vec::new();
    for (tiled, _, bed, wall, cost) in &rows {
        let p = prof(bed);
        let n = p.len();
        let joints: Vec<usize> = match tile_of(&bed.spec) {
            Some((t, k)) => (1..k)
                .map(|j| ((j as f64 * t.length_m) / slab_m).floor() as usize)
                .collect(),
            None => Vec::new(),
        };
        let inner: Vec<f64> = (1..n - 1)
            .filter(|k| !joints.contains(k))
            .map(|k| p[k])
            .collect();
        let at_joints: Vec<f64> = joints
            .iter()
            .filter(|&&k| k > 0 && k < n - 1)
            .map(|&k| p[k])
            .collect();
        let (m, sd) = mean_sd(&inner);
        let j = (!at_joints.is_empty()).then(|| mean_sd(&at_joints));
        let d = depth(bed);
        let _ = writeln!(
            md,
            "| {} | {} | {:.0} | {:.4} | {m:.4} ± {sd:.4} | {} | {} | {cost:.3e} | {} |",
            if *tiled { "tiled" } else { "whole" },
            bed.positions.len(),
            bed.positions.len() as f64 / bed.spec.length_m,
            bed.packing_fraction,
            j.map_or("–".into(), |(m, sd)| format!(
                "{m:.4} ± {sd:.4} ({} joints)",
                at_joints.len()
            )),
            d.iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(" / "),
            wall.map_or("cached".into(), |w| format!("{w:.0}"))
        );
        json_rows.push(serde_json::json!({
            "tiled": tiled, "particles": bed.positions.len(), "interior_packing": bed.packing_fraction,
            "slab_packing_along_travel": p, "joint_slabs": joints, "depth_packing": d,
            "preparation_particle_steps_bound": cost, "preparation_wall_s": wall, "steps": bed.steps,
        }));
    }
    // Plough both beds.
    let backend = DemBackend {
        bed_dir: Some(beds.to_path_buf()),
        checkpoints: None,
    };
    let evals = Evaluations::open(&cache, &backend)?;
    let mut res = Vec::new();
    for (tiled, req, ..) in &rows {
        eprintln!(
            "plough the {} bed …",
            if *tiled { "tiled" } else { "whole" }
        );
        let mut last = -1.0;
        let got = evals.evaluate(req, &mut |what, f| {
            if f - last >= 0.1 {
                last = f;
                eprintln!("  {what} {:.0} %", 100.0 * f);
            }
        })?;
        res.push(got.result.map_err(|e| anyhow::anyhow!("{e}"))?);
    }
    md += "\n## Modified design at 1 m/s on both beds\n\n| metric | whole | tiled | tiled − whole | SE | resolved |\n\
           |---|---|---|---|---|---|\n";
    let mut json_metrics = Vec::new();
    for m in CATALOGUE {
        let (Some(w), Some(t)) = (m.of(&res[0].speeds), m.of(&res[1].speeds)) else {
            continue;
        };
        // Two beds: independent realisations, so the difference's SE is √(SE_w² + SE_t²).
        let e = match (
            m.std_error_of(&res[0].speeds),
            m.std_error_of(&res[1].speeds),
        ) {
            (Some(x), Some(y)) => Some((x * x + y * y).sqrt()),
            _ => None,
        };
        let resolved = e.map(|e| (t - w).abs() > 1.96 * e);
        let _ = writeln!(
            md,
            "| {} [{}] | {w:.3} | {t:.3} | {:+.3} | {} | {} |",
            m.key,
            m.unit,
            t - w,
            e.map_or("–".into(), |e| format!("{e:.3}")),
            resolved.map_or("–", |r| if r { "yes" } else { "no" })
        );
        json_metrics.push(serde_json::json!({
            "key": m.key, "whole": w, "tiled": t, "difference": t - w, "std_error": e, "resolved": resolved,
        }));
    }
    let costs: Vec<_> = res.iter().map(|r| &r.speeds[0].cost).collect();
    let _ = writeln!(
        md,
        "\nPloughing cost: moving particle-steps {:.3e} whole, {:.3e} tiled; wall {:.0} s / {:.0} s.",
        costs[0].moving_particle_steps, costs[1].moving_particle_steps, costs[0].wall_s, costs[1].wall_s
    );
    let json = serde_json::json!({
        "provenance": Provenance::current(),
        "beds": json_rows,
        "metrics": json_metrics,
        "ploughing_cost": costs,
        "request_keys": res.iter().map(|r| r.request_key.clone()).collect::<Vec<_>>(),
    });
    std::fs::create_dir_all(&out)?;
    mbopt::io::write_text(&out.join("table.md"), &md)?;
    mbopt::io::write_json(&out.join("table.json"), &json)?;
    print!("{md}");
    Ok(())
}
