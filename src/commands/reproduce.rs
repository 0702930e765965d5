//! `mbopt reproduce`: the paper's comparison, literature vs modified design at 0.5, 0.8 and 1.0 m/s, with
//! tables shaped like the paper's (forces per bottom; mass fractions and inversion index; total wear; stress)
//! and our relative changes (modified vs literature) beside the paper's.

use super::paper_data as paper;
use super::progress::Progress;
use super::simulate::request;
use crate::io;
use crate::plot::charts::{line_chart, LineChart, Series};
use crate::study::evaluation::{cached_evaluation, EvalRequest, EvalResult};
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `mbopt reproduce`.
pub struct ReproduceArgs<'a> {
    pub fidelity: &'a str,
    pub soil: Option<&'a Path>,
    pub seed: u64,
    pub speeds_m_s: Vec<f64>,
    pub literature: &'a Path,
    pub modified: &'a Path,
    pub out: Option<&'a Path>,
    pub bed_cache: &'a Path,
    /// Directory of cached evaluations (one entry per design, speed, fidelity and seed).
    pub eval_cache: &'a Path,
}

#[derive(Serialize)]
struct Saved<'a> {
    machine: String,
    /// This command's wall time [s].
    wall_s: f64,
    /// Σ of the evaluations' own wall times, measured when they ran [s].
    evaluations_wall_s: f64,
    /// Speed runs answered from the evaluation cache.
    cached_runs: usize,
    literature: (&'a EvalRequest, &'a EvalResult),
    modified: (&'a EvalRequest, &'a EvalResult),
}

/// Relative change of the modified design over the literature one [%].
fn rel(lit: f64, md: f64) -> f64 {
    100.0 * (md - lit) / lit.abs()
}

/// Relative change of a force's magnitude [%] (the paper quotes "+15.28 % draft" for −97.4 → −112.3 N).
fn rel_mag(lit: f64, md: f64) -> f64 {
    rel(lit.abs(), md.abs())
}

/// Index of `v` among the paper's speeds, if it is one.
fn paper_speed(v: f64) -> Option<usize> {
    paper::SPEEDS.iter().position(|s| (s - v).abs() < 1e-9)
}

/// The report tables (markdown).
pub fn tables(lit: &EvalResult, md: &EvalResult) -> String {
    let mut s = String::new();
    let names = ["right", "centre", "left"];
    let _ = writeln!(
        s,
        "fidelity `{}`, seed {}, {} particles; paper values in brackets; Δ = modified vs literature\n",
        lit.fidelity, lit.seed, lit.particles
    );
    let _ = writeln!(
        s,
        "## Forces on the bottoms [N] (soil on tool; steady-window mean ± standard error)\n"
    );
    let _ = writeln!(
        s,
        "| v [m/s] | bottom | component | literature | modified | Δ|F| ours | Δ|F| paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (sl, sm) in lit.speeds.iter().zip(&md.speeds) {
        let pi = paper_speed(sl.speed_m_s);
        for (k, (bl, bm)) in sl
            .metrics
            .bottoms
            .iter()
            .zip(&sm.metrics.bottoms)
            .enumerate()
        {
            for (c, cname) in [(1usize, "draft Fy"), (0, "lateral Fx"), (2, "vertical Fz")] {
                let pick = |b: &crate::scene::evaluate::BottomMetrics| match c {
                    0 => b.force.lateral.clone(),
                    1 => b.force.draft.clone(),
                    _ => b.force.vertical.clone(),
                };
                let (l, m) = (pick(bl), pick(bm));
                let (pl, pm) = pi
                    .map(|i| (paper::forces(i, false)[c][k], paper::forces(i, true)[c][k]))
                    .unwrap_or((f64::NAN, f64::NAN));
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {:.2} ± {:.2} [{:.2}] | {:.2} ± {:.2} [{:.2}] | {:+.1} % | {:+.1} % |",
                    sl.speed_m_s,
                    names[k],
                    cname,
                    l.mean,
                    l.std_error,
                    pl,
                    m.mean,
                    m.std_error,
                    pm,
                    rel_mag(l.mean, m.mean),
                    rel_mag(pl, pm)
                );
            }
        }
    }
    let _ = writeln!(s, "\n## Mass fractions and inversion index\n");
    let _ = writeln!(
        s,
        "| v [m/s] | design | furrow | H_T | H_B | V_T | V_B | I | I paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (sl, sm) in lit.speeds.iter().zip(&md.speeds) {
        let pi = paper_speed(sl.speed_m_s);
        for (dname, sp, modified) in [("literature", sl, false), ("modified", sm, true)] {
            for (f, fname, inv) in [
                (0, "left", &sp.metrics.inversion.left),
                (1, "centre", &sp.metrics.inversion.centre),
            ] {
                let p = pi
                    .map(|i| paper::inversion(i, modified, f)[4])
                    .unwrap_or(f64::NAN);
                let _ = writeln!(
                    s,
                    "| {} | {dname} | {fname} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {p:.2} |",
                    sl.speed_m_s, inv.h_t, inv.h_b, inv.v_t, inv.v_b, inv.index
                );
            }
        }
        for (f, fname) in [(0usize, "left"), (1, "centre")] {
            let get = |r: &crate::study::evaluation::SpeedResult| {
                if f == 0 {
                    r.metrics.inversion.left.index
                } else {
                    r.metrics.inversion.centre.index
                }
            };
            let pd = pi
                .map(|i| {
                    rel(
                        paper::inversion(i, false, f)[4],
                        paper::inversion(i, true, f)[4],
                    )
                })
                .unwrap_or(f64::NAN);
            let _ = writeln!(
                s,
                "| {} | Δ | {fname} | | | | | {:+.1} % | {pd:+.1} % |",
                sl.speed_m_s,
                rel(get(sl), get(sm))
            );
        }
    }
    bottom_table(
        &mut s,
        lit,
        md,
        "Total wear Σ depth [mm] (Archard, W = K/H)",
        3,
        &|r, k| r.metrics.bottoms[k].wear_total_depth_mm,
        &paper::wear,
    );
    bottom_table(
        &mut s,
        lit,
        md,
        "Maximum von Mises stress [MPa] (outside the mount margin)",
        2,
        &|r, k| {
            r.stress
                .get(k)
                .and_then(|x| x.design_peak_mpa)
                .unwrap_or(f64::NAN)
        },
        &paper::stress,
    );
    s
}

type SpeedResult = crate::study::evaluation::SpeedResult;

/// A per-speed, per-bottom table of one scalar: ours (literature, modified) with the paper's in brackets and both
/// relative changes.
fn bottom_table(
    s: &mut String,
    lit: &EvalResult,
    md: &EvalResult,
    title: &str,
    digits: usize,
    ours: &dyn Fn(&SpeedResult, usize) -> f64,
    theirs: &dyn Fn(usize, bool) -> [f64; 3],
) {
    let names = ["right", "centre", "left"];
    let _ = writeln!(s, "\n## {title}\n");
    let _ = writeln!(
        s,
        "| v [m/s] | bottom | literature | modified | Δ ours | Δ paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (sl, sm) in lit.speeds.iter().zip(&md.speeds) {
        let pi = paper_speed(sl.speed_m_s);
        for (k, name) in names.iter().enumerate() {
            let (l, m) = (ours(sl, k), ours(sm, k));
            let (pl, pm) = pi
                .map(|i| (theirs(i, false)[k], theirs(i, true)[k]))
                .unwrap_or((f64::NAN, f64::NAN));
            let _ = writeln!(
                s,
                "| {} | {name} | {l:.digits$} [{pl:.2}] | {m:.digits$} [{pm:.2}] | {:+.1} % | {:+.1} % |",
                sl.speed_m_s,
                rel(l, m),
                rel(pl, pm)
            );
        }
    }
}

/// A one-line description of this machine for reports.
pub fn machine() -> String {
    let cpus = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "{model}, {cpus} threads, rayon {} threads",
        rayon::current_num_threads()
    )
}

/// Run `mbopt reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    let t = Instant::now();
    let lit_req = request(
        args.literature,
        &args.speeds_m_s,
        args.fidelity,
        args.soil,
        args.seed,
    )?;
    let mod_req = request(
        args.modified,
        &args.speeds_m_s,
        args.fidelity,
        args.soil,
        args.seed,
    )?;
    let out: PathBuf = args.out.map(Path::to_path_buf).unwrap_or_else(|| {
        PathBuf::from("out").join(format!("reproduce-{}", lit_req.fidelity.name))
    });
    let mut bar = Progress::new("reproduce", 1000);
    let mut results = Vec::new();
    let mut hits = 0;
    for (i, req) in [&lit_req, &mod_req].into_iter().enumerate() {
        let name = req.design.design.name.clone();
        let (r, h) = cached_evaluation(
            req,
            args.eval_cache,
            Some(args.bed_cache),
            &mut |stage, f| bar.fraction(&format!("{name}: {stage}"), (i as f64 + f) / 2.0),
        )?;
        hits += h;
        results.push(r);
    }
    bar.finish();
    let (lit, md) = (&results[0], &results[1]);
    let wall = t.elapsed().as_secs_f64();
    // Cached speeds cost nothing now: report what the evaluations took when they ran.
    let eval_wall: f64 = results.iter().map(|r| r.wall_s).sum();
    let runs = 2 * args.speeds_m_s.len();
    let mut report = format!(
        "# mbopt reproduce: literature vs modified\n\nmbopt {}, machine: {}; the {runs} ploughing runs took \
         {eval_wall:.0} s of wall time when they ran (bed preparation included; {hits} of them read from the \
         evaluation cache by this command, which took {wall:.0} s)\n\n",
        env!("CARGO_PKG_VERSION"),
        machine(),
    );
    report.push_str(&tables(lit, md));
    std::fs::create_dir_all(&out)?;
    io::write_text(&out.join("reproduce.md"), &report)?;
    io::write_json(
        &out.join("reproduce.json"),
        &Saved {
            machine: machine(),
            wall_s: wall,
            evaluations_wall_s: eval_wall,
            cached_runs: hits,
            literature: (&lit_req, lit),
            modified: (&mod_req, md),
        },
    )?;
    // Draft vs speed per bottom, ours and the paper's.
    let mut series = Vec::new();
    for (k, bname) in ["right", "centre", "left"].iter().enumerate() {
        for (r, dname, m) in [(lit, "lit", false), (md, "mod", true)] {
            series.push(Series {
                name: format!("{bname} {dname} (mbopt)"),
                points: r
                    .speeds
                    .iter()
                    .map(|s| (s.speed_m_s, s.metrics.bottoms[k].force.draft.mean))
                    .collect(),
            });
            series.push(Series {
                name: format!("{bname} {dname} (paper)"),
                points: paper::SPEEDS
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (*v, paper::forces(i, m)[1][k]))
                    .collect(),
            });
        }
    }
    line_chart(
        &LineChart {
            title: "draft vs speed: mbopt and the paper".into(),
            x_label: "speed [m/s]".into(),
            y_label: "draft, soil on tool [N]".into(),
            series,
        },
        &out.join("draft_vs_speed"),
    )
    .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    print!("{report}");
    println!("wrote {}", out.display());
    Ok(())
}
