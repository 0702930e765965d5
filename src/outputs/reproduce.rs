//! The paper reproduction's outputs: tables shaped like the paper's (forces per bottom; mass fractions
//! and inversion index; total wear; stress) with the paper's numbers beside ours, the catalogue metrics of
//! both designs, `reproduce.json` and the draft-vs-speed plot.

use crate::metrics::steady::SteadyStats;
use crate::objective::CATALOGUE;
use crate::optimize::noise::t975_real;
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
    /// Σ of the evaluations' own wall times, measured when they ran, in the processes that finished them
    /// (bed preparation included) [s].
    pub evaluations_wall_s: f64,
    /// Σ of the ploughing runs' wall times, every piece of a run resumed from checkpoints included [s].
    pub ploughing_wall_s: f64,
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

/// Modified − literature of one estimate each (one run per design on the same bed): the two values, the
/// standard error of their difference √(se_l² + se_m²) (the runs' sampling errors are independent), and its
/// degrees of freedom (Welch–Satterthwaite from each error's own; `None`: large, as for tracer counts).
/// The bed is common to both, so a resolved change is resolved on this bed: the bed-to-bed spread of the
/// change is not in it (`mbopt fidelity` measures that over seeds).
#[derive(Clone, Copy, Debug)]
struct Change {
    lit: f64,
    md: f64,
    se_lit: f64,
    se_md: f64,
    dof: Option<f64>,
}

impl Change {
    /// Of two steady-window means; each batch-means error has (batches − 1) degrees of freedom.
    fn of_steady(l: &SteadyStats, m: &SteadyStats) -> Change {
        let k = |s: &SteadyStats| (s.samples / s.batch_size.max(1)).max(2) as f64 - 1.0;
        let (vl, vm) = (l.std_error.powi(2), m.std_error.powi(2));
        let den = vl * vl / k(l) + vm * vm / k(m);
        Change {
            lit: l.mean,
            md: m.mean,
            se_lit: l.std_error,
            se_md: m.std_error,
            dof: (den > 0.0).then(|| (vl + vm).powi(2) / den),
        }
    }

    /// Of two estimates with many degrees of freedom (tracer counts): the normal 95 % bound.
    fn normal(lit: f64, md: f64, se_lit: f64, se_md: f64) -> Change {
        Change {
            lit,
            md,
            se_lit,
            se_md,
            dof: None,
        }
    }

    /// Standard error of the difference, √(se_l² + se_m²).
    fn se(&self) -> f64 {
        self.se_lit.hypot(self.se_md)
    }

    /// Whether |Δ| > t · SE (two-sided 95 %; t = 1.96 for large degrees of freedom), Δ taken on the
    /// magnitudes when `magnitude`.
    fn resolved(&self, magnitude: bool) -> bool {
        let d = if magnitude {
            self.md.abs() - self.lit.abs()
        } else {
            self.md - self.lit
        };
        let se = self.se();
        let t = self.dof.map_or(1.96, t975_real);
        se.is_finite() && d.abs() > t * se
    }

    /// Relative change [%] (of the magnitudes when `magnitude`) and its standard error to first order,
    /// 100 √(se_m² + (m/l)² se_l²) / |l|.
    fn relative(&self, magnitude: bool) -> (f64, f64) {
        let (l, m) = if magnitude {
            (self.lit.abs(), self.md.abs())
        } else {
            (self.lit, self.md)
        };
        let se = 100.0 * self.se_md.hypot(m / l * self.se_lit) / l.abs();
        (rel(l, m), se)
    }
}

/// The "resolved" column: whether our change is resolved (`Change::resolved`) and, if so, whether it has
/// the sign of the paper's change (`NaN`: the paper has none at this speed).
fn verdict(resolved: bool, ours: f64, paper: f64) -> &'static str {
    match (resolved, paper.is_nan()) {
        (false, _) => "no",
        (true, true) => "yes",
        (true, false) if (ours > 0.0) == (paper > 0.0) => "yes, paper's sign",
        (true, false) => "yes, opposite to the paper",
    }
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
        "Δ ± SE: the standard error of the difference from both runs' sampling errors (batch means over the \
         steady window for forces, tracer counts for the inversion index). \"resolved\": |Δ| exceeds its 95 % \
         bound (Student's t with Welch's degrees of freedom for forces, 1.96 otherwise), and whether it has the \
         paper's sign. Both designs ploughed the same bed, so this resolves the change on this bed only: the \
         bed-to-bed spread is not in it (`mbopt fidelity` measures it over seeds). Wear and stress are one \
         number per run, without a standard error.\n"
    );
    let _ = writeln!(
        s,
        "## Forces on the bottoms [N] (soil on tool; steady-window mean ± standard error)\n"
    );
    let _ = writeln!(
        s,
        "| v [m/s] | bottom | component | literature | modified | Δ|F| ours ± SE | resolved | Δ|F| paper |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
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
                let change = Change::of_steady(&l, &m);
                let (d, se) = change.relative(true);
                let pd = rel_mag(pl, pm);
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {:.2} ± {:.2} [{:.2}] | {:.2} ± {:.2} [{:.2}] | {d:+.1} ± {se:.1} % | {} | {pd:+.1} % |",
                    sl.speed_m_s,
                    names[k],
                    cname,
                    l.mean,
                    l.std_error,
                    pl,
                    m.mean,
                    m.std_error,
                    pm,
                    verdict(change.resolved(true), d, pd),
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
    let mut deltas = Vec::new();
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
                let m = &r.metrics;
                if f == 0 {
                    (m.inversion.left.index, m.inversion_error.left.std_error)
                } else {
                    (m.inversion.centre.index, m.inversion_error.centre.std_error)
                }
            };
            let ((l, el), (m, em)) = (get(sl), get(sm));
            let change = Change::normal(l, m, el, em);
            let pd = pi
                .map(|i| {
                    rel(
                        paper::inversion(i, false, f)[4],
                        paper::inversion(i, true, f)[4],
                    )
                })
                .unwrap_or(f64::NAN);
            deltas.push((sl.speed_m_s, fname, change, pd));
        }
    }
    let _ = writeln!(
        s,
        "\nΔ of the inversion index, modified − literature:\n\n| v [m/s] | furrow | Δ I ± SE | relative ± SE | resolved | paper's relative Δ |\n|---|---|---|---|---|---|"
    );
    for (v, fname, c, pd) in deltas {
        let (d, se) = c.relative(false);
        let _ = writeln!(
            s,
            "| {v} | {fname} | {:+.3} ± {:.3} | {d:+.1} ± {se:.1} % | {} | {pd:+.1} % |",
            c.md - c.lit,
            c.se(),
            verdict(c.resolved(false), d, pd)
        );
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
    cost_table(&mut s, lit, md);
    s
}

/// What each run cost: the bed's preparation and, per speed, the ploughing's wall time (summed over the pieces
/// of a run resumed from checkpoints) and particle-steps.
fn cost_table(s: &mut String, lit: &EvalResult, md: &EvalResult) {
    let _ = writeln!(
        s,
        "\n## Cost\n\nWall times sum every piece of a run or bed preparation resumed from checkpoints (a \
         stopped piece's time after its last checkpoint is lost with it and the work redone counts once, so the \
         sum is about an uninterrupted run's; a bed checkpointed by a build before 2026-12-17 counts its last \
         piece only). A bed read from the cache cost nothing here.\n"
    );
    let _ = writeln!(
        s,
        "| design | v [m/s] | particles | bed | ploughing wall [s] | moving particle-steps | peak moving particles | frozen by the end | steps |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (name, r) in [("literature", lit), ("modified", md)] {
        let bed = if r.bed_from_cache {
            "from the cache".to_string()
        } else {
            format!("prepared, {:.0} s", r.bed_wall_s)
        };
        for sp in &r.speeds {
            let c = &sp.cost;
            let _ = writeln!(
                s,
                "| {name} | {} | {} | {bed} | {:.0} | {:.3e} | {} | {} | {} |",
                sp.speed_m_s,
                r.particles,
                c.wall_s,
                c.moving_particle_steps as f64,
                c.peak_moving_particles,
                c.frozen_particles,
                sp.steps
            );
        }
    }
}

/// Every catalogue metric of both designs (combined over the speeds as the catalogue says) and Δ.
fn catalogue_table(s: &mut String, lit: &EvalResult, md: &EvalResult) {
    let _ = writeln!(
        s,
        "\n## Catalogue metrics over the speeds {:?} m/s\n",
        lit.speeds.iter().map(|x| x.speed_m_s).collect::<Vec<_>>()
    );
    let _ = writeln!(
        s,
        "| metric | over speeds | literature | modified | Δ ± SE | resolved |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for m in &CATALOGUE {
        let (l, d) = (m.of(&lit.speeds), m.of(&md.speeds));
        let (el, ed) = (m.std_error_of(&lit.speeds), m.std_error_of(&md.speeds));
        let f = |v: Option<f64>, e: Option<f64>| match (v, e) {
            (None, _) => "–".to_string(),
            (Some(v), None) => format!("{v:.4}"),
            (Some(v), Some(e)) => format!("{v:.4} ± {e:.4}"),
        };
        let change = l
            .zip(d)
            .zip(el.zip(ed))
            .map(|((l, d), (el, ed))| Change::normal(l, d, el, ed));
        let resolved = match (l.zip(d), change) {
            (None, _) => "–",
            (Some(_), None) => "no SE",
            (Some(_), Some(c)) => verdict(c.resolved(false), 0.0, f64::NAN),
        };
        let delta = l.zip(d).map(|(l, d)| d - l);
        let _ = writeln!(
            s,
            "| {} `{}` | {:?} | {} | {} | {} | {resolved} |",
            m.label_with_unit(),
            m.key,
            m.over_speeds,
            f(l, el),
            f(d, ed),
            f(delta, change.map(|c| c.se()))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(mean: f64, std_error: f64) -> SteadyStats {
        SteadyStats {
            start_m: 0.0,
            end_m: 1.0,
            samples: 200,
            mean,
            std: 1.0,
            std_error,
            naive_std_error: std_error,
            autocorrelation_time: 1.0,
            batch_size: 10,
            batch_size_ok: true,
            drift: 0.0,
            drift_std_error: 1.0,
            steady: true,
        }
    }

    #[test]
    fn welch_degrees_of_freedom_of_two_batch_means_errors() {
        // 20 batches each (19 dof): equal errors give 2 · 19 = 38; a negligible second error leaves 19.
        let c = Change::of_steady(&stats(-10.0, 1.0), &stats(-12.0, 1.0));
        assert!((c.dof.unwrap() - 38.0).abs() < 1e-12, "{c:?}");
        let c = Change::of_steady(&stats(-10.0, 1.0), &stats(-12.0, 1e-9));
        assert!((c.dof.unwrap() - 19.0).abs() < 1e-6, "{c:?}");
        // |Δ| = 2 against t(19) · 1 = 2.10: not resolved; against 2.10 · 0.5 it is.
        assert!(!c.resolved(true));
        let c = Change::of_steady(&stats(-10.0, 0.5), &stats(-12.0, 1e-9));
        assert!(c.resolved(true));
    }

    #[test]
    fn verdicts_name_the_papers_sign() {
        assert_eq!(verdict(false, 5.0, 3.0), "no");
        assert_eq!(verdict(true, 5.0, f64::NAN), "yes");
        assert_eq!(verdict(true, 5.0, 3.0), "yes, paper's sign");
        assert_eq!(verdict(true, -5.0, 3.0), "yes, opposite to the paper");
    }
}
