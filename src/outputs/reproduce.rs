//! The paper reproduction's outputs: tables shaped like the paper's (forces per bottom; mass fractions
//! and inversion index; total wear; stress) with the paper's numbers beside ours, the catalogue metrics of
//! both designs, `reproduce.json` and the draft-vs-speed plot.

use crate::objective::CATALOGUE;
use crate::pipeline::{EvalRequest, EvalResult, Provenance};
use crate::study::paper_data as paper;
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// What `reproduce.json` holds.
#[derive(Serialize)]
pub struct Saved<'a> {
    pub provenance: Provenance,
    pub machine: String,
    /// This command's wall time [s].
    pub wall_s: f64,
    /// Σ of the evaluations' own wall times, measured when they ran [s].
    pub evaluations_wall_s: f64,
    /// Speed runs answered from the evaluation cache.
    pub cached_runs: usize,
    pub literature: (&'a EvalRequest, &'a EvalResult),
    pub modified: (&'a EvalRequest, &'a EvalResult),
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
        "| v [m/s] | design | furrow | H_T | H_B | V_T | V_B | I ± SE | tracers top + bottom | I paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for (sl, sm) in lit.speeds.iter().zip(&md.speeds) {
        let pi = paper_speed(sl.speed_m_s);
        for (dname, sp, modified) in [("literature", sl, false), ("modified", sm, true)] {
            for (f, fname, inv, err) in [
                (
                    0,
                    "left",
                    &sp.metrics.inversion.left,
                    &sp.metrics.inversion_error.left,
                ),
                (
                    1,
                    "centre",
                    &sp.metrics.inversion.centre,
                    &sp.metrics.inversion_error.centre,
                ),
            ] {
                let p = pi
                    .map(|i| paper::inversion(i, modified, f)[4])
                    .unwrap_or(f64::NAN);
                let _ = writeln!(
                    s,
                    "| {} | {dname} | {fname} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} ± {:.3} | {} + {} | {p:.2} |",
                    sl.speed_m_s,
                    inv.h_t,
                    inv.h_b,
                    inv.v_t,
                    inv.v_b,
                    inv.index,
                    err.std_error,
                    err.top_count,
                    err.bottom_count
                );
            }
        }
        for (f, fname) in [(0usize, "left"), (1, "centre")] {
            let get = |r: &crate::pipeline::SpeedResult| {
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
                "| {} | Δ | {fname} | | | | | {:+.1} % | | {pd:+.1} % |",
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
    catalogue_table(&mut s, lit, md);
    s
}

/// Every catalogue metric of both designs (combined over the speeds as the catalogue says) and Δ.
fn catalogue_table(s: &mut String, lit: &EvalResult, md: &EvalResult) {
    let _ = writeln!(
        s,
        "\n## Catalogue metrics over the speeds {:?} m/s\n",
        lit.speeds.iter().map(|x| x.speed_m_s).collect::<Vec<_>>()
    );
    let _ = writeln!(s, "| metric | over speeds | literature | modified | Δ |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for m in &CATALOGUE {
        let (l, d) = (m.of(&lit.speeds), m.of(&md.speeds));
        let f = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.4}"));
        let _ = writeln!(
            s,
            "| {} `{}` | {:?} | {} | {} | {} |",
            m.label_with_unit(),
            m.key,
            m.over_speeds,
            f(l),
            f(d),
            f(l.zip(d).map(|(l, d)| d - l))
        );
    }
}

type SpeedResult = crate::pipeline::SpeedResult;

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

/// Draft vs speed per bottom, ours (± standard error) and the paper's (`<stem>.svg/png`,
/// `outputs::pictures::draft_speed`); `scales` are the two designs' model scales.
pub fn draft_vs_speed(
    lit: &EvalResult,
    md: &EvalResult,
    scales: [f64; 2],
    stem: &Path,
) -> Result<()> {
    use crate::outputs::pictures::draft_speed::{write_draft_vs_speed, DesignDrafts, DraftVsSpeed};
    let designs: Vec<DesignDrafts> = [(lit, "literature", false), (md, "modified", true)]
        .iter()
        .map(|(r, name, m)| DesignDrafts {
            name: name.to_string(),
            ours: r
                .speeds
                .iter()
                .map(|s| {
                    let b = |k: usize| {
                        let d = &s.metrics.bottoms[k].force.draft;
                        (d.mean, d.std_error)
                    };
                    (s.speed_m_s, [b(0), b(1), b(2)])
                })
                .collect(),
            paper: paper::SPEEDS
                .iter()
                .enumerate()
                .map(|(i, v)| (*v, paper::forces(i, *m)[1]))
                .collect(),
        })
        .collect();
    let notes = DraftVsSpeed::notes_for(&scales, &lit.fidelity, &designs);
    write_draft_vs_speed(
        &DraftVsSpeed {
            title: format!(
                "draft vs speed per bottom: mbopt (fidelity `{}`, seed {}) and the paper",
                lit.fidelity, lit.seed
            ),
            designs,
            notes,
        },
        stem,
    )?;
    Ok(())
}
