//! Noise of paired comparisons on common random numbers (docs/design.md §8).
//!
//! Every design's k-th bed is the same bed (seed). On bed k a design's objective is
//! `f(x, k) = μ(x) + b(x, k) + e(x, k)`: `e` the within-evaluation measurement error (its standard
//! error `se` is reported by the evaluation), `b` the design-to-design scatter on one bed (a
//! sub-degree change of the surface changes the particle trajectories), variance τ² per design.
//!
//! **Scatter.** τ² is estimated from replicate evaluations of tiny jitters of one design on one bed:
//! `τ̂² = max(0, s² − mean(se²))`, `s²` the sample variance of the replicate objectives, with m − 1
//! degrees of freedom (m replicates).
//!
//! **Paired gain.** A − B over n shared beds: `d̄ = Σ dₖ / n`, with model variance
//! `V = Σₖ (se²_A,k + se²_B,k + 2τ²) / n²` and Welch–Satterthwaite degrees of freedom
//! `ν = V² / ((2τ²/n)² / (m − 1))` (the standard errors come from hundreds of tracers: their degrees
//! of freedom are taken as infinite). With three beds or more the sample variance of the dₖ is
//! checked too: when `s_d²/n > V` it is used instead, with n − 1 degrees of freedom. The 95 % interval is
//! `d̄ ± t(0.975, ν) √V`.
//!
//! **Sequential beds.** A candidate's comparison with the incumbent starts on the beds both have and
//! adds one bed at a time ([`next_action`]) while the interval straddles 0 and the gain could still be
//! resolved: the mean is positive and, if it stayed, would be resolved at `max_beds`
//! (`d̄ > t √V √(n / max_beds)`). A step is a gain only when the lower bound is > 0.

use serde::{Deserialize, Serialize};

/// Noise handling of a search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseSettings {
    /// Most beds a candidate (and the incumbent it is compared with) is evaluated on, ≥ 1.
    pub max_beds: usize,
    /// Jittered copies of the first anchor evaluated on bed 0 to estimate the scatter τ²
    /// (0: no estimate, τ = 0; else ≥ 2).
    pub replicates: usize,
    /// Jitter of each scaled coordinate (fraction of the variable's range), in (0, 0.05].
    pub jitter: f64,
}

impl Default for NoiseSettings {
    fn default() -> Self {
        Self {
            max_beds: 1,
            replicates: 0,
            jitter: 1e-3,
        }
    }
}

impl NoiseSettings {
    /// One bed and no replicates: every evaluation is taken as exact (standard errors ignored), so
    /// the incumbent is simply the best design so far.
    pub fn is_exact(&self) -> bool {
        self.max_beds == 1 && self.replicates == 0
    }
}

/// The design-to-design scatter on one bed, estimated from replicates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scatter {
    /// τ̂² = max(0, s² − mean se²).
    pub variance: f64,
    /// Degrees of freedom of the estimate (replicates − 1; 0 for none).
    pub dof: usize,
    /// Sample variance s² of the replicate objectives.
    pub sample_variance: f64,
    /// Mean within-evaluation variance mean(se²) of the replicates.
    pub within_variance: f64,
    /// Replicates used.
    pub n: usize,
}

impl Scatter {
    /// No scatter (deterministic designs-to-bed response): τ = 0 with infinite degrees of freedom.
    pub fn none() -> Self {
        Self {
            variance: 0.0,
            dof: 0,
            sample_variance: 0.0,
            within_variance: 0.0,
            n: 0,
        }
    }

    /// τ̂ from replicate (objective, standard error) pairs; `None` below two replicates.
    pub fn estimate(values: &[(f64, Option<f64>)]) -> Option<Self> {
        let n = values.len();
        if n < 2 {
            return None;
        }
        let m = values.iter().map(|v| v.0).sum::<f64>() / n as f64;
        let s2 = values.iter().map(|v| (v.0 - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        let w = values
            .iter()
            .map(|v| v.1.unwrap_or(0.0).powi(2))
            .sum::<f64>()
            / n as f64;
        Some(Self {
            variance: (s2 - w).max(0.0),
            dof: n - 1,
            sample_variance: s2,
            within_variance: w,
            n,
        })
    }

    /// τ̂, the scatter's standard deviation.
    pub fn std(&self) -> f64 {
        self.variance.sqrt()
    }
}

/// One bed of a paired comparison: A's and B's objective and standard error on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedPair {
    pub a: f64,
    pub se_a: f64,
    pub b: f64,
    pub se_b: f64,
}

/// A paired difference A − B over shared beds with its 95 % interval (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedGain {
    pub mean: f64,
    pub std_error: f64,
    pub ci95_low: f64,
    pub ci95_high: f64,
    /// The interval excludes 0.
    pub resolved: bool,
    /// Beds.
    pub n: usize,
    /// Degrees of freedom of the quantile (`None`: infinite).
    pub dof: Option<f64>,
    /// The quantile t(0.975, ν).
    pub t: f64,
    /// Sample std of the per-bed differences (0 for one bed).
    pub sample_std: f64,
}

impl PairedGain {
    /// A − B resolved as a gain: the lower bound is above 0.
    pub fn is_gain(&self) -> bool {
        self.ci95_low > 0.0
    }

    /// Half-width t·SE of the interval: the smallest |difference| these beds could resolve.
    pub fn half_width(&self) -> f64 {
        self.t * self.std_error
    }
}

/// Paired A − B over `beds` with the design-to-design scatter `tau` (module doc); `None` without beds.
pub fn paired_gain(beds: &[BedPair], tau: &Scatter) -> Option<PairedGain> {
    let n = beds.len();
    if n == 0 {
        return None;
    }
    let nf = n as f64;
    let d: Vec<f64> = beds.iter().map(|p| p.a - p.b).collect();
    let mean = d.iter().sum::<f64>() / nf;
    let within: f64 = beds.iter().map(|p| p.se_a.powi(2) + p.se_b.powi(2)).sum();
    let scatter_part = 2.0 * tau.variance / nf;
    let mut var = within / (nf * nf) + scatter_part;
    let mut dof = (scatter_part > 0.0).then(|| {
        let k = tau.dof.max(1) as f64;
        var * var / (scatter_part * scatter_part / k)
    });
    let sample_std = if n >= 2 {
        (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt()
    } else {
        0.0
    };
    if n >= 3 && sample_std * sample_std / nf > var {
        var = sample_std * sample_std / nf;
        dof = Some(nf - 1.0);
    }
    let se = var.sqrt();
    let t = dof.map_or(1.96, t975_real);
    let (lo, hi) = (mean - t * se, mean + t * se);
    Some(PairedGain {
        mean,
        std_error: se,
        ci95_low: lo,
        ci95_high: hi,
        resolved: lo > 0.0 || hi < 0.0,
        n,
        dof,
        t,
        sample_std,
    })
}

/// What a comparison does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NextAction {
    /// The gain is resolved (lower bound > 0).
    Gain,
    /// No resolved gain, and none possible within `max_beds`.
    NoGain,
    /// Evaluate both designs on one more bed.
    MoreBeds,
}

/// The sequential rule of the module doc.
pub fn next_action(g: &PairedGain, max_beds: usize) -> NextAction {
    if g.is_gain() {
        return NextAction::Gain;
    }
    if g.n >= max_beds || g.mean <= 0.0 {
        return NextAction::NoGain;
    }
    let projected = g.half_width() * (g.n as f64 / max_beds as f64).sqrt();
    if g.mean > projected {
        NextAction::MoreBeds
    } else {
        NextAction::NoGain
    }
}

/// Two-sided 95 % critical value of Student's t with `dof` degrees of freedom (table values; 1.96 beyond 30).
pub fn t975(dof: usize) -> f64 {
    const T: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    match dof {
        0 => f64::INFINITY,
        1..=10 => T[dof - 1],
        11..=20 => 2.228 - (dof - 10) as f64 * (2.228 - 2.086) / 10.0,
        21..=30 => 2.086 - (dof - 20) as f64 * (2.086 - 2.042) / 10.0,
        _ => 1.96,
    }
}

/// [`t975`] at a real number of degrees of freedom (rounded down: conservative), ≥ 1.
pub fn t975_real(dof: f64) -> f64 {
    if !dof.is_finite() || dof > 1e6 {
        return 1.96;
    }
    t975((dof.floor() as usize).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bed(a: f64, b: f64, se: f64) -> BedPair {
        BedPair {
            a,
            se_a: se,
            b,
            se_b: se,
        }
    }

    /// Hand computation: replicates 1.0, 1.2, 0.8, 1.0 with se 0.1 → s² = 0.08/3 = 0.026667,
    /// mean se² = 0.01, τ̂² = 0.016667 with 3 dof. Two beds with d = 0.30, 0.50 and se 0.1 each:
    /// V = (4 · 0.01)/4 + 2 · 0.016667/2 = 0.01 + 0.016667 = 0.026667, SE = 0.163299;
    /// ν = V² / ((0.016667)²/3) = 7.68 → t(7) = 2.365; CI 0.4 ± 0.386202 = [0.013798, 0.786202].
    #[test]
    fn paired_ci_matches_hand_computation() {
        let tau = Scatter::estimate(&[
            (1.0, Some(0.1)),
            (1.2, Some(0.1)),
            (0.8, Some(0.1)),
            (1.0, Some(0.1)),
        ])
        .unwrap();
        assert!((tau.variance - 0.016_666_666_7).abs() < 1e-9, "{tau:?}");
        assert_eq!(tau.dof, 3);
        let g = paired_gain(&[bed(1.3, 1.0, 0.1), bed(1.5, 1.0, 0.1)], &tau).unwrap();
        assert!((g.mean - 0.4).abs() < 1e-12);
        assert!((g.std_error - 0.163_299_316).abs() < 1e-8, "{g:?}");
        assert!((g.dof.unwrap() - 7.68).abs() < 1e-9, "{g:?}");
        assert_eq!(g.t, 2.365);
        assert!((g.ci95_low - 0.013_797_1).abs() < 1e-6, "{g:?}");
        assert!(g.is_gain() && g.resolved);
        // Three beds whose differences scatter more than the model says: the sample variance is used
        // with 2 dof. d = 0, 1, 2: s = 1, SE = 1/√3 = 0.57735, t(2) = 4.303.
        let g = paired_gain(
            &[bed(1.0, 1.0, 0.0), bed(2.0, 1.0, 0.0), bed(3.0, 1.0, 0.0)],
            &Scatter::none(),
        )
        .unwrap();
        assert!(
            (g.std_error - 0.577_350_27).abs() < 1e-8 && g.t == 4.303,
            "{g:?}"
        );
        assert!(!g.resolved);
        // No noise at all: any positive difference is a gain.
        let g = paired_gain(&[bed(1.0 + 1e-9, 1.0, 0.0)], &Scatter::none()).unwrap();
        assert!(g.is_gain() && g.std_error == 0.0);
    }

    #[test]
    fn sequential_rule_adds_beds_only_while_a_gain_is_possible() {
        let tau = Scatter::none();
        let g = |d: f64, n: usize| paired_gain(&vec![bed(1.0 + d, 1.0, 0.1); n], &tau).unwrap();
        // SE on one bed 0.1414, half-width 0.277: d = 0.5 is a gain at once.
        assert_eq!(next_action(&g(0.5, 1), 4), NextAction::Gain);
        // d = 0.2 is not yet resolved; at 4 beds the half-width would be 0.139 < 0.2: more beds.
        assert_eq!(next_action(&g(0.2, 1), 4), NextAction::MoreBeds);
        // d = 0.1 could not be resolved even at 4 beds: stop.
        assert_eq!(next_action(&g(0.1, 1), 4), NextAction::NoGain);
        assert_eq!(next_action(&g(-0.2, 1), 4), NextAction::NoGain);
        assert_eq!(next_action(&g(0.2, 4), 4), NextAction::Gain);
        assert_eq!(next_action(&g(0.2, 1), 1), NextAction::NoGain);
    }
}
