//! `reproduce.md` says of every change of the modified design over the literature one whether it is
//! resolved against the two runs' standard errors and whether it has the paper's sign. Results of the
//! synthetic backend with drafts and inversion indices set by hand; the paper's changes at 1.0 m/s are
//! +10.8 % (right draft), +10.6 % (centre) and +2.8 % (left).

use crate::common;
use mbopt::pipeline::{Backend, EvalRequest, EvalResult};

fn result(design: &str, drafts: [(f64, f64); 3], inversion_left: (f64, f64)) -> EvalResult {
    let req =
        EvalRequest::from_files(&common::root().join(design), &[1.0], "tiny", None, 1).unwrap();
    let b = common::SyntheticBackend {
        delay: std::time::Duration::ZERO,
    };
    let mut r = b.run(&req, &mut |_, _| {}).unwrap();
    let m = &mut r.speeds[0].metrics;
    for (b, (mean, se)) in m.bottoms.iter_mut().zip(drafts) {
        b.force.draft.mean = mean;
        b.force.draft.std_error = se;
    }
    m.inversion.left.index = inversion_left.0;
    m.inversion_error.left.std_error = inversion_left.1;
    r
}

/// The cells of the table row that starts with `head`.
fn row<'a>(md: &'a str, head: &str) -> Vec<&'a str> {
    let line = md
        .lines()
        .find(|l| l.starts_with(head))
        .unwrap_or_else(|| panic!("no row {head:?} in\n{md}"));
    line.split('|').map(str::trim).collect()
}

#[test]
fn every_change_says_whether_it_is_resolved_and_has_the_papers_sign() {
    let lit = result(
        "configs/literature.toml",
        [(-100.0, 1.0), (-50.0, 5.0), (-60.0, 0.5)],
        (1.00, 0.01),
    );
    let md = result(
        "configs/modified.toml",
        [(-120.0, 1.0), (-52.0, 5.0), (-50.0, 0.5)],
        (1.03, 0.05),
    );
    let t = mbopt::outputs::reproduce::tables(&lit, &md);
    // Right: +20 % ± 100·√(1 + 1.2²)/100 = 1.6 %, resolved, the paper's sign.
    let r = row(&t, "| 1 | right | draft Fy |");
    assert_eq!(r[6], "+20.0 ± 1.6 %", "{r:?}");
    assert_eq!(r[7], "yes, paper's sign");
    // Centre: +2 N against an SE of 7.1 N: not resolved.
    assert_eq!(row(&t, "| 1 | centre | draft Fy |")[7], "no");
    // Left: −10 N against 0.71 N (−16.7 % ± 100·√(0.5² + (5/6 · 0.5)²)/60 = 1.1 %), resolved, while the
    // paper's left draft grows.
    let l = row(&t, "| 1 | left | draft Fy |");
    assert_eq!(l[6], "-16.7 ± 1.1 %", "{l:?}");
    assert_eq!(l[7], "yes, opposite to the paper");
    // Inversion, left furrow: +0.03 against √(0.01² + 0.05²) = 0.051: not resolved.
    let i = row(&t, "| 1 | left | +0.030 ± 0.051 |");
    assert_eq!(i[5], "no", "{i:?}");
    // The catalogue table gives the right draft's change with its SE and verdict.
    let c = t
        .lines()
        .find(|l| l.contains("`draft_right_n`"))
        .expect("catalogue row of the right draft");
    assert!(
        c.contains("20.0000 ± 1.4142") && c.ends_with("| yes |"),
        "{c}"
    );
    let w = t
        .lines()
        .find(|l| l.contains("`wear_total_mm`"))
        .expect("catalogue row of the total wear");
    assert!(w.ends_with("| no SE |"), "{w}");
    // The cost table: one row per design and speed, with the run's own particle-steps.
    let cost = row(&t, "| modified | 1 |");
    let steps = md.speeds[0].cost.moving_particle_steps as f64;
    assert_eq!(cost[6], format!("{steps:.3e}"), "{cost:?}");
}
