//! Cost per metre of furrow (docs/benchmarks.md): the modified design ploughed at 1 m/s, seed 1, on screening
//! beds of several lengths, with soil freezing on (the default) or off. Per case: moving and present
//! particle-steps and wall time per metre of travel, the peak numbers of moving and present particles, the
//! particles frozen, and every catalogue metric ± its standard error; then, for each length run both ways, the
//! paired difference freezing on − off of every metric with its standard error and whether it is resolved.
//!
//! `cargo run --release --example cost_per_metre -- OUT_DIR CASE...`, a case being a bed length in metres,
//! optionally `:off` (e.g. `results/cost-per-metre 1 1:off 2 3`). Evaluations are cached in OUT_DIR/cache
//! (a killed run resumes; beds are cached in out/beds); writes OUT_DIR/table.md and OUT_DIR/table.json.

use mbopt::objective::CATALOGUE;
use mbopt::pipeline::{DemBackend, EvalRequest, EvalResult, Provenance};
use mbopt::scene::soil_window::FreezeRule;
use mbopt::store::Evaluations;
use std::fmt::Write as _;
use std::path::PathBuf;

struct Case {
    length_m: f64,
    freeze: bool,
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().expect("OUT_DIR CASE..."));
    let cases: Vec<Case> = args
        .map(|a| {
            let (l, off) = a
                .split_once(':')
                .map_or((a.as_str(), false), |(l, f)| (l, f == "off"));
            Case {
                length_m: l
                    .parse()
                    .expect("CASE: a bed length in metres, optionally :off"),
                freeze: !off,
            }
        })
        .collect();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let backend = DemBackend {
        bed_dir: Some(PathBuf::from("out/beds")),
        checkpoints: None,
    };
    let evals = Evaluations::open(&out.join("cache"), &backend)?;
    let mut results: Vec<(String, &Case, EvalResult, f64)> = Vec::new();
    for c in &cases {
        let mut req = EvalRequest::from_files(
            &root.join("configs/modified.toml"),
            &[1.0],
            "screening",
            None,
            1,
        )?;
        let label = format!(
            "{} m{}",
            c.length_m,
            if c.freeze { "" } else { ", no freezing" }
        );
        req.fidelity.bed_length_m = c.length_m;
        req.fidelity.name = format!("screening-{}m", c.length_m);
        if !c.freeze {
            req.fidelity.freeze = Some(FreezeRule::off());
            req.fidelity.name += "-nofreeze";
        }
        eprintln!("{label}: ploughing …");
        let mut last = -1.0;
        let a = evals.evaluate(&req, &mut |what, f| {
            if f - last >= 0.05 {
                last = f;
                eprintln!("  {what} {:.0} %", 100.0 * f);
            }
        })?;
        let r = a.result.map_err(|e| anyhow::anyhow!("{label}: {e}"))?;
        eprintln!("  done ({} computed, {} cached)", a.computed, a.cached);
        // Furrow ploughed: Σ over the bottoms of the bed length each share point crossed (bottom k starts
        // k setbacks farther back and stops with the leader, so a short bed's rear bottoms plough less).
        let lay = req.layout();
        let furrow_m: f64 = (0..3)
            .map(|k| (c.length_m - lay.end_clearance_m - k as f64 * lay.setback_m).max(0.0))
            .sum();
        results.push((label, c, r, furrow_m));
    }
    let mut md = format!(
        "# Cost per metre of furrow\n\n{}. Modified design, screening fidelity (R = 5 mm, 0.5 × 0.1 m bed), seed 1, \
         1 m/s; `cargo run --release --example cost_per_metre -- {} {}`. Per metre of travel: moving = particles \
         integrated, present = in the simulation (moving plus the held and frozen boundary layer); wall times on \
         the shared 2-core machine (compare ratios within this table only).\n\n\
         Furrow = Σ over the three bottoms of the bed length each one ploughed (its share point's travel inside \
         the bed): the rear bottoms start one and two setbacks (0.16 m) behind the leader and stop with it.\n\n\
         | bed | particles | travel [m] | furrow [m] | moving steps/m | moving steps/furrow m | present steps/m \
         | wall [s/m] | wall [s/furrow m] | peak moving | peak present | frozen | ploughing wall [s] |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        Provenance::current().line(),
        out.display(),
        std::env::args().skip(2).collect::<Vec<_>>().join(" ")
    );
    let mut json_cases = Vec::new();
    for (label, _, r, furrow_m) in &results {
        let s = &r.speeds[0];
        let c = &s.cost;
        let per = |v: f64| v / c.travel_m;
        let _ = writeln!(
            md,
            "| {label} | {} | {:.2} | {furrow_m:.2} | {:.3e} | {:.3e} | {:.3e} | {:.1} | {:.1} | {} | {} | {} | {:.0} |",
            r.particles,
            c.travel_m,
            per(c.moving_particle_steps as f64),
            c.moving_particle_steps as f64 / furrow_m,
            per(c.present_particle_steps as f64),
            per(c.wall_s),
            c.wall_s / furrow_m,
            c.peak_moving_particles,
            c.peak_present_particles,
            c.frozen_particles,
            c.wall_s
        );
        json_cases.push(serde_json::json!({
            "case": label,
            "particles": r.particles,
            "furrow_m": furrow_m,
            "cost": c,
            "metrics": CATALOGUE.iter().map(|m| serde_json::json!({
                "key": m.key,
                "value": m.of(&r.speeds),
                "std_error": m.std_error_of(&r.speeds),
            })).collect::<Vec<_>>(),
            "traced_y_m": s.metrics.traced_y_m,
            "request_key": r.request_key,
        }));
    }
    // Per added metre (consecutive lengths with freezing on) and the longest against the shortest.
    let on: Vec<_> = results.iter().filter(|r| r.1.freeze).collect();
    if on.len() >= 2 {
        md += "\n## Per added metre and longest against shortest (freezing on)\n\n| from → to | Δ moving steps \
               / Δ travel m | Δ wall s / Δ travel m |\n|---|---|---|\n";
        for w in on.windows(2) {
            let (a, b) = (&w[0].2.speeds[0].cost, &w[1].2.speeds[0].cost);
            let dt = b.travel_m - a.travel_m;
            let _ = writeln!(
                md,
                "| {} → {} | {:.3e} | {:.1} |",
                w[0].0,
                w[1].0,
                (b.moving_particle_steps as f64 - a.moving_particle_steps as f64) / dt,
                (b.wall_s - a.wall_s) / dt
            );
        }
        let (first, last) = (on[0], on[on.len() - 1]);
        let (a, b) = (&first.2.speeds[0].cost, &last.2.speeds[0].cost);
        // Ratios longest / shortest of the totals, then per metre of travel and of furrow.
        let steps = b.moving_particle_steps as f64 / a.moving_particle_steps as f64;
        let wall = b.wall_s / a.wall_s;
        let (travel, furrow) = (b.travel_m / a.travel_m, last.3 / first.3);
        let _ = writeln!(
            md,
            "\n{} against {}: moving particle-steps per metre of travel ×{:.3}, per metre of furrow ×{:.3}; \
             wall time per metre of travel ×{:.3}, per metre of furrow ×{:.3}; peak moving particles ×{:.3}.",
            last.0,
            first.0,
            steps / travel,
            steps / furrow,
            wall / travel,
            wall / furrow,
            b.peak_moving_particles as f64 / a.peak_moving_particles as f64
        );
    }
    md += "\n## Metrics\n\n| bed |";
    for m in CATALOGUE {
        let _ = write!(md, " {} [{}] |", m.key, m.unit);
    }
    md += "\n|---|";
    md += &"---|".repeat(CATALOGUE.len());
    md += "\n";
    for (label, _, r, _) in &results {
        let _ = write!(md, "| {label} |");
        for m in CATALOGUE {
            let _ = match (m.of(&r.speeds), m.std_error_of(&r.speeds)) {
                (Some(v), Some(e)) => write!(md, " {v:.3} ± {e:.3} |"),
                (Some(v), None) => write!(md, " {v:.3} |"),
                _ => write!(md, " – |"),
            };
        }
        md += "\n";
    }
    // Freezing on − off on the same bed: independent realisations of the chaotic ploughing, so the
    // difference's standard error is √(SE_on² + SE_off²); resolved when |Δ| > 1.96 SE.
    let mut paired = Vec::new();
    for (lon, con, ron, _) in results.iter().filter(|r| r.1.freeze) {
        let Some((_, _, roff, _)) = results
            .iter()
            .find(|r| !r.1.freeze && r.1.length_m == con.length_m)
        else {
            continue;
        };
        let _ = writeln!(md, "\n## Freezing on − off, {lon} bed\n\n| metric | Δ | SE | resolved |\n|---|---|---|---|");
        for m in CATALOGUE {
            let (Some(a), Some(b)) = (m.of(&ron.speeds), m.of(&roff.speeds)) else {
                continue;
            };
            let e = match (m.std_error_of(&ron.speeds), m.std_error_of(&roff.speeds)) {
                (Some(x), Some(y)) => Some((x * x + y * y).sqrt()),
                _ => None,
            };
            let resolved = e.map(|e| (a - b).abs() > 1.96 * e);
            let _ = writeln!(
                md,
                "| {} [{}] | {:+.4} | {} | {} |",
                m.key,
                m.unit,
                a - b,
                e.map_or("–".into(), |e| format!("{e:.4}")),
                resolved.map_or("–", |r| if r { "yes" } else { "no" })
            );
            paired.push(serde_json::json!({
                "bed_length_m": con.length_m, "key": m.key, "difference": a - b,
                "std_error": e, "resolved": resolved,
            }));
        }
    }
    let json = serde_json::json!({
        "provenance": Provenance::current(),
        "cases": json_cases,
        "freezing_on_minus_off": paired,
    });
    std::fs::create_dir_all(&out)?;
    mbopt::io::write_text(&out.join("table.md"), &md)?;
    mbopt::io::write_json(&out.join("table.json"), &json)?;
    print!("{md}");
    Ok(())
}
