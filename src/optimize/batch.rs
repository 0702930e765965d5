//! Batch width q of the trust-region sub-steps (`SearchSettings::batch_width`): which q trials a
//! sub-step evaluates together, in which order they challenge the incumbent, and the radius after
//! them.
//!
//! **Trials.** The model step at Δ and the steps of the same local program at the radii of the
//! ladder `Δ·g, Δ·s, Δ·g², Δ·s², …` (g = `trust.grow`, s = `trust.shrink`; radii outside
//! `[radius_min, radius_max]` are skipped), each projected; a trial that coincides with an
//! earlier one or the centre ([`coincide`]: steps cut short by the same constraint or bound differ
//! only by solver accuracy) is dropped and the next rung taken, until q trials or the ladder is
//! spent.
//! One round then does what q = 1 needs several rounds for: the longer steps are the growth a
//! very successful step would bring, the shorter ones the backtracking a rejection would
//! (Conn, Gould & Toint 2000, §10.3.2).
//!
//! **Choice.** The new trials challenge the incumbent best first (feasible before infeasible,
//! then by objective on their bed, infeasible ones by penalty cost; [`challenge_order`]), each by
//! the usual paired rule, so the incumbent moves to the best trial whose gain resolves, and only a
//! resolved gain moves it. The sub-step's ratio test and radius update use that trial and its
//! own radius r: accepted and very successful at its boundary → `min(r·g, radius_max)`, accepted
//! → r, none accepted → `max(s·Δ, radius_min)` as after one rejected step ([`next_radius`]):
//! under noise a shorter step's smaller gain is harder to resolve, so rejected shorter trials are
//! no reason to shrink further. With q = 1 this is the one-trial sub-step exactly.

use super::evaluator::{Outcome, Penalty};
use super::settings::TrustSettings;

/// Radii of the trials of a sub-step at radius `radius`, in order: `radius` first, then the
/// ladder of the module doc; at most `2q + 2` (spares for trials that coincide), one for q = 1.
pub(crate) fn radius_ladder(radius: f64, q: usize, t: &TrustSettings) -> Vec<f64> {
    let mut out = vec![radius];
    if q <= 1 {
        return out;
    }
    let most = 2 * q + 2;
    let (mut up, mut down) = (radius, radius);
    // Rungs outside the bounds are skipped; the ladder ends when both sides have left them.
    while out.len() < most && (up * t.grow <= t.radius_max || down * t.shrink >= t.radius_min) {
        up *= t.grow;
        if up <= t.radius_max && up > radius {
            out.push(up);
        }
        down *= t.shrink;
        if down >= t.radius_min && out.len() < most {
            out.push(down);
        }
        if t.grow <= 1.0 && down < t.radius_min {
            break;
        }
    }
    out
}

/// Trials `a` and `b` of radii ≥ `r` coincide: ‖a − b‖∞ ≤ r/10 (distinct rungs of one direction
/// differ by at least r/2).
pub(crate) fn coincide(a: &[f64], b: &[f64], r: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 0.1 * r)
}

/// The order in which the new records `new` (index, outcome under the study's limits) challenge
/// the incumbent: feasible ones by objective, highest first, then the others by penalty cost,
/// lowest first; ties by index.
pub(crate) fn challenge_order(new: &[(usize, Outcome)], penalty: &Penalty) -> Vec<usize> {
    let mut keyed: Vec<(bool, f64, usize)> = new
        .iter()
        .map(|(i, o)| {
            if o.is_feasible() {
                (false, -o.objective().unwrap_or(f64::NEG_INFINITY), *i)
            } else {
                (true, penalty.cost(o), *i)
            }
        })
        .collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
    keyed.into_iter().map(|k| k.2).collect()
}

/// Radius after a sub-step at radius `radius`: `accepted` is the accepted trial's radius, ratio
/// and whether its step reached its boundary (module doc).
pub(crate) fn next_radius(
    radius: f64,
    accepted: Option<(f64, f64, bool)>,
    t: &TrustSettings,
) -> f64 {
    match accepted {
        Some((r, rho, boundary)) if rho >= t.eta_grow && boundary => (r * t.grow).min(t.radius_max),
        Some((r, _, _)) => r,
        None => (radius * t.shrink).max(t.radius_min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ladder_alternates_longer_and_shorter_steps_within_bounds() {
        let t = TrustSettings::default(); // Δ ∈ [1e-4, 0.5], ×2, ×½
        assert_eq!(radius_ladder(0.1, 1, &t), vec![0.1]);
        assert_eq!(
            radius_ladder(0.1, 2, &t),
            vec![0.1, 0.2, 0.05, 0.4, 0.025, 0.0125]
        );
        // At the largest radius only shorter steps remain.
        assert_eq!(
            radius_ladder(0.5, 2, &t),
            vec![0.5, 0.25, 0.125, 0.0625, 0.03125, 0.015625]
        );
        // Near both bounds the ladder runs out and ends.
        let t = TrustSettings {
            radius_min: 0.05,
            radius_max: 0.2,
            ..t
        };
        assert_eq!(radius_ladder(0.1, 4, &t), vec![0.1, 0.2, 0.05]);
    }

    #[test]
    fn trials_coincide_within_a_tenth_of_the_radius() {
        assert!(coincide(&[0.5, 0.5], &[0.5 + 1e-7, 0.5], 0.1));
        assert!(coincide(&[0.5, 0.5], &[0.505, 0.495], 0.1));
        assert!(!coincide(&[0.5, 0.5], &[0.55, 0.5], 0.1));
    }

    #[test]
    fn best_feasible_trial_challenges_first() {
        let p = Penalty::new(1000.0, 10.0).unwrap();
        let ev = |f: f64, g: f64| Outcome::Evaluated {
            objective: f,
            constraints: vec![super::super::evaluator::ConstraintValue {
                name: "g".into(),
                value: g,
                limit: 1.0,
            }],
            objective_se: None,
        };
        let new = vec![
            (4, ev(1.0, 0.5)),
            (5, ev(3.0, 2.0)), // infeasible: after every feasible one
            (6, ev(2.0, 0.9)),
            (7, Outcome::Failed { reason: "x".into() }),
            (8, ev(2.0, 0.1)), // tie with 6: lower index first
            (9, ev(0.0, 1.5)),
        ];
        // Infeasible costs: #5 −3 + 1000·1² = 997, #9 0 + 1000·0.5² = 250, #7 failure 10.
        assert_eq!(challenge_order(&new, &p), vec![6, 8, 4, 7, 9, 5]);
    }

    #[test]
    fn radius_follows_the_accepted_trial() {
        let t = TrustSettings::default();
        assert_eq!(next_radius(0.1, Some((0.2, 0.9, true)), &t), 0.4);
        assert_eq!(next_radius(0.1, Some((0.2, 0.9, false)), &t), 0.2);
        assert_eq!(next_radius(0.1, Some((0.05, 0.5, true)), &t), 0.05);
        assert_eq!(next_radius(0.1, None, &t), 0.05);
        assert_eq!(next_radius(0.4, Some((0.4, 0.8, true)), &t), 0.5);
        assert_eq!(next_radius(1.5e-4, None, &t), 1e-4);
    }
}
