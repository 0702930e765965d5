//! Batch width q of the search on a synthetic noisy problem (no DEM; `tests/suite/batch_problem.rs`):
//! for q = 1, 2, 4, 8 over 24 noise seeds, the rounds and evaluations until the search's incumbent
//! first reaches a fraction of the possible gain, mean ± standard error over the seeds that reach
//! it, and how many do; the final gap μ* − μ(best) when the search stops. Two cases: noisy with the
//! study's `[search]` defaults (paired comparisons on up to 4 beds), and low noise taken as exact
//! (one bed, as `mbopt pareto`).
//!
//! `cargo run --example batch_width [-- OUT_DIR]` (default `results/batch-width`); writes
//! OUT_DIR/batch_width.md and OUT_DIR/batch_width.json.

#[path = "../tests/suite/batch_problem.rs"]
mod batch_problem;

use batch_problem::{mu, run, settings, target, to_target, MU_STAR};
use mbopt::optimize::NoiseSettings;
use mbopt::pipeline::Provenance;
use serde::Serialize;
use std::fmt::Write as _;

const WIDTHS: [usize; 4] = [1, 2, 4, 8];
const SEEDS: u64 = 24;
const BUDGET: usize = 150;

/// A noise case: name, τ, se, paired comparisons on beds (else exact), target fractions.
struct Case {
    name: &'static str,
    tau: f64,
    se: f64,
    paired: bool,
    targets: [f64; 3],
}

const CASES: [Case; 2] = [
    Case {
        name: "noisy",
        tau: 0.02,
        se: 0.01,
        paired: true,
        targets: [0.9, 0.98, 0.995],
    },
    Case {
        name: "low noise, exact",
        tau: 0.002,
        se: 0.001,
        paired: false,
        targets: [0.98, 0.995, 0.999],
    },
];

/// Mean ± standard error of the mean.
#[derive(Clone, Copy, Debug, Serialize)]
struct Stat {
    mean: f64,
    std_error: f64,
    n: usize,
}

fn stat(v: &[f64]) -> Stat {
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n.max(1) as f64;
    let var = if n > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    Stat {
        mean,
        std_error: (var / n.max(1) as f64).sqrt(),
        n,
    }
}

#[derive(Serialize)]
struct ToTarget {
    /// Fraction of the gain from the base anchor to μ*.
    fraction: f64,
    mu_target: f64,
    /// Seeds whose incumbent reached it.
    reached: usize,
    rounds: Stat,
    /// Rounds over every seed, a seed that missed the target counting its search's rounds (a lower
    /// bound of its rounds to target).
    rounds_censored: Stat,
    evaluations: Stat,
}

#[derive(Serialize)]
struct Row {
    case: &'static str,
    tau: f64,
    se: f64,
    /// Paired comparisons on up to 4 beds with 4 replicates (else one bed, exact).
    paired: bool,
    batch_width: usize,
    targets: Vec<ToTarget>,
    /// μ* − μ(best) at the end.
    final_gap: Stat,
    /// Rounds and evaluations of the whole search.
    rounds_total: Stat,
    evaluations_total: Stat,
}

#[derive(Serialize)]
struct Report {
    provenance: Provenance,
    command: String,
    seeds: u64,
    budget: usize,
    mu_star: f64,
    rows: Vec<Row>,
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "results/batch-width".into());
    let command = "cargo run --example batch_width".to_string();
    let mut rows = Vec::new();
    for (c, q) in CASES.iter().flat_map(|c| WIDTHS.map(|q| (c, q))) {
        let mut s = settings(BUDGET, q);
        if !c.paired {
            s.noise = NoiseSettings::default();
        }
        let runs: Vec<_> = (0..SEEDS).map(|seed| run(seed, c.tau, c.se, &s)).collect();
        let targets = c
            .targets
            .iter()
            .map(|&p| {
                let m = target(p);
                let all: Vec<Option<(usize, usize)>> = runs
                    .iter()
                    .map(|(h, _, log)| to_target(h, log, m))
                    .collect();
                let hits: Vec<(usize, usize)> = all.iter().flatten().copied().collect();
                let censored: Vec<f64> = all
                    .iter()
                    .zip(&runs)
                    .map(|(a, (_, _, log))| a.map_or(log.len(), |a| a.0) as f64)
                    .collect();
                ToTarget {
                    fraction: p,
                    mu_target: m,
                    reached: hits.len(),
                    rounds: stat(&hits.iter().map(|h| h.0 as f64).collect::<Vec<_>>()),
                    rounds_censored: stat(&censored),
                    evaluations: stat(&hits.iter().map(|h| h.1 as f64).collect::<Vec<_>>()),
                }
            })
            .collect();
        let gaps: Vec<f64> = runs
            .iter()
            .map(|(h, r, _)| MU_STAR - mu(&h.records[r.best.unwrap()].x))
            .collect();
        let rt: Vec<f64> = runs.iter().map(|(_, _, l)| l.len() as f64).collect();
        let et: Vec<f64> = runs.iter().map(|(_, r, _)| r.evaluations as f64).collect();
        rows.push(Row {
            case: c.name,
            tau: c.tau,
            se: c.se,
            paired: c.paired,
            batch_width: q,
            targets,
            final_gap: stat(&gaps),
            rounds_total: stat(&rt),
            evaluations_total: stat(&et),
        });
        eprintln!("{}: q = {q} done", c.name);
    }
    let rep = Report {
        provenance: Provenance::current(),
        command: command.clone(),
        seeds: SEEDS,
        budget: BUDGET,
        mu_star: MU_STAR,
        rows,
    };
    let pm = |s: &Stat, d: usize| format!("{:.d$} ± {:.d$}", s.mean, s.std_error);
    let mut md = String::new();
    let _ = writeln!(md, "# Batch width q of the search (synthetic, no DEM)\n");
    let _ = writeln!(md, "Made by `{command}`.\n");
    let _ = writeln!(
        md,
        "Problem (`tests/suite/batch_problem.rs`): max μ = −(a − 1.6)² − ½(b − 2.4)² − 2(c − 0.8)² subject to \
         a + b ≤ 3 (reported by the evaluator), optimum μ* = −1/3 at (19/15, 26/15, 0.8); base anchor μ = {:.2}. \
         Noise per bed: bed effect 0.2 (shared, cancelled by the pairing), design-to-design scatter τ and \
         standard error se. Noisy: τ = 0.02, se = 0.01, the study defaults (paired comparisons on up to 4 beds, \
         4 replicates); low noise: τ = 0.002, se = 0.001, one bed, taken as exact. Budget {BUDGET} evaluations, \
         {SEEDS} noise seeds. A round is one call to the evaluator \
         (one job array); mean ± standard error over the seeds that reached the target. Trust-region rounds \
         hold up to q trials; Nelder–Mead rounds one design.\n",
        mu(&batch_problem::ANCHORS[0])
    );
    let _ = writeln!(
        md,
        "| case | q | target | reached | rounds to target | evaluations to target | rounds, a miss counting its search's rounds |\n|---|---|---|---|---|---|---|"
    );
    for r in &rep.rows {
        for t in &r.targets {
            let _ = writeln!(
                md,
                "| {} | {} | {:.1} % of the gain (μ ≥ {:.3}) | {}/{} | {} | {} | {} |",
                r.case,
                r.batch_width,
                100.0 * t.fraction,
                t.mu_target,
                t.reached,
                SEEDS,
                pm(&t.rounds, 1),
                pm(&t.evaluations, 1),
                pm(&t.rounds_censored, 1)
            );
        }
    }
    let _ = writeln!(
        md,
        "\n| case | q | final gap μ* − μ(best) | rounds (whole search) | evaluations |\n|---|---|---|---|---|"
    );
    for r in &rep.rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            r.case,
            r.batch_width,
            pm(&r.final_gap, 4),
            pm(&r.rounds_total, 1),
            pm(&r.evaluations_total, 1)
        );
    }
    std::fs::create_dir_all(&out).unwrap();
    let out = std::path::Path::new(&out);
    mbopt::io::write_text(&out.join("batch_width.md"), &md).unwrap();
    mbopt::io::write_json(&out.join("batch_width.json"), &rep).unwrap();
    print!("{md}");
}
