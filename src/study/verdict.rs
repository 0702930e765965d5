//! The verdict of a search: the best design against both published designs, paired over shared fresh
//! beds (beds the search never compared on, so the selection's luck does not count), with the 95 %
//! interval of `crate::optimize::noise` (within-evaluation standard errors, the design-to-design
//! scatter τ̂ and Student's t with Welch–Satterthwaite degrees of freedom), and the smallest difference
//! these beds could resolve, t·SE of best − modified.

use crate::optimize::{paired_gain, BedPair, PairedGain, Scatter};
use serde::{Deserialize, Serialize};

/// Best − modified and best − literature at one fidelity over shared beds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Verdict {
    /// Fidelity the three designs were compared at.
    pub fidelity: String,
    /// The shared beds.
    pub seeds: Vec<u64>,
    pub best_minus_modified: Option<PairedGain>,
    pub best_minus_literature: Option<PairedGain>,
    /// Smallest |best − modified| these beds and this noise could resolve at 95 %: t·SE.
    pub detectable_difference: Option<f64>,
    /// The design-to-design scatter used.
    pub scatter: Scatter,
    /// The best design is the modified anchor itself (no resolved gain was found).
    pub best_is_modified: bool,
}

/// One design's (objective, standard error) per shared bed (`None`: failed on that bed).
pub type BedValues = [Option<(f64, f64)>];

fn pairs(a: &BedValues, b: &BedValues) -> Vec<BedPair> {
    a.iter()
        .zip(b)
        .filter_map(|(x, y)| {
            let ((a, se_a), (b, se_b)) = ((*x)?, (*y)?);
            Some(BedPair { a, se_a, b, se_b })
        })
        .collect()
}

impl Verdict {
    /// The verdict from the three designs' values on `seeds` (aligned).
    pub fn of(
        fidelity: &str,
        seeds: &[u64],
        best: &BedValues,
        modified: &BedValues,
        literature: &BedValues,
        scatter: Scatter,
        best_is_modified: bool,
    ) -> Verdict {
        let bm = paired_gain(&pairs(best, modified), &scatter);
        Verdict {
            fidelity: fidelity.into(),
            seeds: seeds.to_vec(),
            best_minus_literature: paired_gain(&pairs(best, literature), &scatter),
            detectable_difference: bm.map(|g| g.half_width()),
            best_minus_modified: bm,
            scatter,
            best_is_modified,
        }
    }

    /// The verdict in one sentence.
    pub fn sentence(&self, best_name: &str) -> String {
        let f = |v: f64| format!("{v:.4}");
        match (&self.best_minus_modified, self.detectable_difference) {
            (Some(g), Some(d)) if g.is_gain() => format!(
                "design {best_name} beats the modified design by {} (95 % CI {} … {}, {} shared beds at fidelity `{}`; \
                 detectable difference {})",
                f(g.mean),
                f(g.ci95_low),
                f(g.ci95_high),
                g.n,
                self.fidelity,
                f(d)
            ),
            (Some(g), Some(d)) => format!(
                "no design within these bounds beats the modified design by more than {} (upper 95 % bound of best − \
                 modified = {} (CI {} … {}) over {} shared beds at fidelity `{}`; this study could resolve differences of \
                 {} or more)",
                f(g.ci95_high.max(0.0)),
                f(g.mean),
                f(g.ci95_low),
                f(g.ci95_high),
                g.n,
                self.fidelity,
                f(d)
            ),
            _ => "no verdict: the designs share no evaluated bed".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand computation on two beds without scatter: d = 0.2, 0.4 with se 0.05 on each value:
    /// SE = √(4 · 0.0025)/2 = 0.05, t = 1.96 (infinite dof): CI 0.3 ± 0.098, a gain; the
    /// detectable difference is 0.098.
    #[test]
    fn verdict_pairs_by_bed_and_says_it_in_words() {
        let v = Verdict::of(
            "micro",
            &[2, 3],
            &[Some((1.2, 0.05)), Some((1.4, 0.05))],
            &[Some((1.0, 0.05)), Some((1.0, 0.05))],
            &[Some((1.3, 0.05)), None],
            Scatter::none(),
            false,
        );
        let g = v.best_minus_modified.unwrap();
        assert!((g.mean - 0.3).abs() < 1e-12 && (g.std_error - 0.05).abs() < 1e-12);
        assert!((v.detectable_difference.unwrap() - 0.098).abs() < 1e-12);
        assert!(v
            .sentence("X")
            .starts_with("design X beats the modified design by 0.3000"));
        // The literature design failed on the second bed: one pair.
        assert_eq!(v.best_minus_literature.unwrap().n, 1);
        let tie = Verdict::of(
            "micro",
            &[2, 3],
            &[Some((1.0, 0.05)), Some((1.1, 0.05))],
            &[Some((1.0, 0.05)), Some((1.0, 0.05))],
            &[None, None],
            Scatter::none(),
            false,
        );
        assert!(tie.best_minus_literature.is_none());
        assert!(tie.sentence("X").starts_with(
            "no design within these bounds beats the modified design by more than 0.1480"
        ));
    }
}
