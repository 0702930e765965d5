//! Steady-window statistics of a probe series sampled along the travel (forces, mass rates).
//!
//! Window rule (geometric, from the scene, not from the data): a bottom is fully in the soil once its rearmost
//! point has passed the bed's entry face, i.e. when its share point is `tool_length_m` into the bed, and it
//! starts to leave when the share point reaches the exit face. Of that fully engaged stretch of length L,
//! `trim_fraction`·L is dropped at each end (default 0.25: the middle half), which also skips the build-up of
//! soil on the mouldboard after full engagement. The paper reads: "Initially, the mass rate of soil coming in
//! contact with the plough starts increasing for a certain distance, becomes stable afterwards. Then, it again
//! starts decreasing while leaving the soil bed. The average forces are calculated for the middle region of the
//! total travel."
//!
//! Error of the mean: DEM force samples are strongly autocorrelated, so the naive σ/√n understates the error.
//! The standard error is taken from non-overlapping batch means (Flyvbjerg & Petersen 1989, J. Chem. Phys. 91,
//! 461): the window's samples are split in `batches` equal consecutive batches (remainder dropped at the end),
//! SE = sd(batch means)/√batches. The integrated autocorrelation time follows as τ = b·s²(batch means)/s²(x)
//! (b = samples per batch); it is 1 for white noise and (1+ρ)/(1−ρ) for an AR(1) series. The estimate is
//! unbiased only for b ≫ τ: `batch_size_ok` reports b ≥ 5τ. Samples must be equally spaced in time (constant
//! speed, fixed probe interval), which makes them equally spaced in travel too.
//!
//! Plateau check: the drift is the mean of the second half of the batch means minus that of the first half,
//! with standard error s·√(1/h₁ + 1/h₂) (h₁, h₂ batches per half), where s² is the batch means' variance from
//! successive differences, Σ(ȳ_{k+1} − ȳ_k)²/(2(n_b − 1)) (von Neumann et al. 1941, Ann. Math. Stat. 12, 153),
//! which a slow trend barely inflates (the plain variance would absorb the trend and hide it). `steady` is
//! false when |drift| > 3 SE (≈ 0.7 % false alarms on a true plateau): the window still sits on a ramp (wrong
//! tool length, soil still building up) and its mean is not a steady value.

use serde::{Deserialize, Serialize};

use super::error::{all_finite, in_range, same_len, MetricsError};

fn default_trim() -> f64 {
    0.25
}
fn default_batches() -> usize {
    20
}

/// Where the steady window lies along the travel and how its error is estimated.
///
/// Travel coordinates are those of the bottom's own share point (its foremost point) along +Y, in the same
/// frame as the bed faces: for bottoms set back from each other, pass each bottom's own share-point series.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteadyWindow {
    /// Travel coordinate of the bed's entry face [m].
    pub bed_entry_m: f64,
    /// Travel coordinate of the bed's exit face [m]; must exceed `bed_entry_m + tool_length_m`.
    pub bed_exit_m: f64,
    /// Length of the bottom along travel, share point to its rearmost point [m], ≥ 0.
    pub tool_length_m: f64,
    /// Fraction of the fully engaged stretch dropped at each end, in [0, 0.5). Default 0.25 (middle half).
    #[serde(default = "default_trim")]
    pub trim_fraction: f64,
    /// Number of batches for the batch-means standard error, ≥ 2. Default 20 (10–30 is the usual range:
    /// fewer batches make SE itself noisy, more make each batch too short for b ≫ τ).
    #[serde(default = "default_batches")]
    pub batches: usize,
}

impl SteadyWindow {
    /// Rule with the default trim (0.25) and batch count (20).
    pub fn new(bed_entry_m: f64, bed_exit_m: f64, tool_length_m: f64) -> Self {
        SteadyWindow {
            bed_entry_m,
            bed_exit_m,
            tool_length_m,
            trim_fraction: default_trim(),
            batches: default_batches(),
        }
    }

    /// The window `[start, end]` in travel coordinates [m].
    pub fn bounds(&self) -> Result<(f64, f64), MetricsError> {
        in_range(
            "bed_entry_m",
            self.bed_entry_m,
            f64::MIN,
            f64::MAX,
            "finite",
        )?;
        in_range("bed_exit_m", self.bed_exit_m, f64::MIN, f64::MAX, "finite")?;
        in_range(
            "tool_length_m",
            self.tool_length_m,
            0.0,
            f64::MAX,
            "[0, ∞) m",
        )?;
        if !(self.trim_fraction >= 0.0 && self.trim_fraction < 0.5) {
            return Err(MetricsError::OutOfRange {
                name: "trim_fraction",
                value: self.trim_fraction,
                allowed: "[0, 0.5)",
            });
        }
        let engaged = self.bed_entry_m + self.tool_length_m;
        let length = self.bed_exit_m - engaged;
        if length.is_nan() || length <= 0.0 {
            return Err(MetricsError::OutOfRange {
                name: "bed_exit_m",
                value: self.bed_exit_m,
                allowed: "greater than bed_entry_m + tool_length_m (the bottom must be fully in the soil at some point)",
            });
        }
        Ok((
            engaged + self.trim_fraction * length,
            self.bed_exit_m - self.trim_fraction * length,
        ))
    }
}

/// Statistics of one series over its steady window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyStats {
    /// Window start [m of travel].
    pub start_m: f64,
    /// Window end [m of travel].
    pub end_m: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Mean over the window (units of the series).
    pub mean: f64,
    /// Sample standard deviation (n − 1) over the window.
    pub std: f64,
    /// Standard error of the mean from batch means (autocorrelation included).
    pub std_error: f64,
    /// Naive standard error σ/√n, valid only for uncorrelated samples (kept for comparison).
    pub naive_std_error: f64,
    /// Integrated autocorrelation time τ [samples] estimated from the batches (≈1 for white noise).
    pub autocorrelation_time: f64,
    /// Samples per batch b.
    pub batch_size: usize,
    /// Whether b ≥ 5τ, i.e. the batch-means error is trustworthy.
    pub batch_size_ok: bool,
    /// Mean of the window's second half minus its first half (batch means), units of the series.
    pub drift: f64,
    /// Standard error of `drift`.
    pub drift_std_error: f64,
    /// |drift| ≤ 3 drift_std_error: no trend detected, the window is on a plateau.
    pub steady: bool,
}

/// Mean and sample variance (n − 1), serial sums in index order.
fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let ss = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>();
    (mean, if x.len() > 1 { ss / (n - 1.0) } else { 0.0 })
}

/// Steady-window mean ± std and batch-means standard error of `values` sampled at share-point travel
/// coordinates `travel_m` (strictly increasing) under `rule`.
pub fn steady_stats(
    travel_m: &[f64],
    values: &[f64],
    rule: &SteadyWindow,
) -> Result<SteadyStats, MetricsError> {
    same_len(
        "steady_stats",
        "travel_m",
        travel_m.len(),
        "values",
        values.len(),
    )?;
    all_finite("travel_m", travel_m)?;
    all_finite("values", values)?;
    for i in 1..travel_m.len() {
        if travel_m[i] <= travel_m[i - 1] {
            return Err(MetricsError::NotIncreasing {
                what: "travel_m",
                index: i,
                value: travel_m[i],
            });
        }
    }
    if rule.batches < 2 {
        return Err(MetricsError::OutOfRange {
            name: "batches",
            value: rule.batches as f64,
            allowed: "≥ 2",
        });
    }
    let (start_m, end_m) = rule.bounds()?;
    // Travel increases, so the window is one contiguous index range.
    let first = travel_m.partition_point(|&s| s < start_m);
    let last = travel_m.partition_point(|&s| s <= end_m);
    let window = &values[first..last];
    let n = window.len();
    let need = rule.batches.saturating_mul(2);
    if n < need {
        return Err(MetricsError::TooFew {
            what: "samples in the steady window (2 per batch)",
            got: n,
            need,
        });
    }
    let (mean, var) = mean_var(window);
    let b = n / rule.batches;
    let batch_means: Vec<f64> = window[..b * rule.batches]
        .chunks_exact(b)
        .map(|c| c.iter().sum::<f64>() / b as f64)
        .collect();
    let (_, var_batch) = mean_var(&batch_means);
    let half = rule.batches / 2;
    let (m1, _) = mean_var(&batch_means[..half]);
    let (m2, _) = mean_var(&batch_means[half..]);
    let drift = m2 - m1;
    let mssd = batch_means
        .windows(2)
        .map(|w| (w[1] - w[0]) * (w[1] - w[0]))
        .sum::<f64>()
        / (2.0 * (rule.batches - 1) as f64);
    let drift_std_error = (mssd * (1.0 / half as f64 + 1.0 / (rule.batches - half) as f64)).sqrt();
    let std_error = (var_batch / rule.batches as f64).sqrt();
    let autocorrelation_time = if var > 0.0 {
        b as f64 * var_batch / var
    } else {
        1.0
    };
    Ok(SteadyStats {
        start_m,
        end_m,
        samples: n,
        mean,
        std: var.sqrt(),
        std_error,
        naive_std_error: (var / n as f64).sqrt(),
        autocorrelation_time,
        batch_size: b,
        batch_size_ok: b as f64 >= 5.0 * autocorrelation_time,
        drift,
        drift_std_error,
        steady: drift.abs() <= 3.0 * drift_std_error,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Standard normal by Box–Muller (rand_distr is not a dependency).
    pub(crate) fn normal(rng: &mut ChaCha8Rng) -> f64 {
        let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// AR(1) noise x_k = ρ x_{k−1} + √(1−ρ²) σ ε_k, stationary from the first sample (marginal sd σ).
    pub(crate) fn ar1(n: usize, rho: f64, sigma: f64, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut x = sigma * normal(&mut rng);
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            out.push(x);
            x = rho * x + (1.0 - rho * rho).sqrt() * sigma * normal(&mut rng);
        }
        out
    }

    const ENTRY: f64 = 0.0;
    const EXIT: f64 = 3.0;
    const TOOL: f64 = 0.3;
    const F0: f64 = -100.0;
    /// Where the synthetic load reaches its plateau (tool length plus a soil build-up of 0.3 m).
    const PLATEAU_START: f64 = 0.6;

    /// Ramp–plateau–ramp draft trace: 0 outside the bed, linear rise over the first 0.6 m, plateau F0, linear
    /// fall over 0.3 m after the share point reaches the exit face; plus AR(1) noise. Sampled every 0.5 mm.
    fn trace(rho: f64, sigma: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let ds = 0.5e-3;
        let n = (4.0 / ds) as usize;
        let s: Vec<f64> = (0..n).map(|i| -0.5 + i as f64 * ds).collect();
        let noise = ar1(n, rho, sigma, seed);
        let f = s
            .iter()
            .zip(&noise)
            .map(|(&s, &e)| {
                let shape = if !(ENTRY..=EXIT + TOOL).contains(&s) {
                    0.0
                } else if s < PLATEAU_START {
                    (s - ENTRY) / (PLATEAU_START - ENTRY)
                } else if s <= EXIT {
                    1.0
                } else {
                    1.0 - (s - EXIT) / TOOL
                };
                F0 * shape + if shape > 0.0 { e } else { 0.0 }
            })
            .collect();
        (s, f)
    }

    #[test]
    fn window_is_middle_half_of_engaged_stretch() {
        let r = SteadyWindow::new(ENTRY, EXIT, TOOL);
        let (a, b) = r.bounds().unwrap();
        // engaged stretch [0.3, 3.0], L = 2.7, trimmed by 0.675 at each end; exact up to rounding.
        assert!(
            (a - 0.975).abs() < 1e-12 && (b - 2.325).abs() < 1e-12,
            "{a} {b}"
        );
    }

    #[test]
    fn window_lands_on_plateau_and_mean_within_theoretical_error() {
        let (rho, sigma) = (0.8, 10.0);
        let (s, f) = trace(rho, sigma, 7);
        let st = steady_stats(&s, &f, &SteadyWindow::new(ENTRY, EXIT, TOOL)).unwrap();
        assert!(st.start_m >= PLATEAU_START && st.end_m <= EXIT);
        // Theoretical SE of the mean of n AR(1) samples: σ √(τ/n), τ = (1+ρ)/(1−ρ) = 9 (large-n limit).
        let tau = (1.0 + rho) / (1.0 - rho);
        let se = sigma * (tau / st.samples as f64).sqrt();
        // 4 SE: a fixed seed, and a ±4σ miss has probability 6e-5, so a failure means a biased window/mean.
        assert!(
            (st.mean - F0).abs() < 4.0 * se,
            "mean {} se {}",
            st.mean,
            se
        );
        // The sample sd estimates σ; with ~300 effective samples its relative error is ~4 %, allow 15 %.
        assert!((st.std - sigma).abs() < 0.15 * sigma, "std {}", st.std);
        assert!(st.batch_size_ok);
        assert!(st.steady, "drift {} ± {}", st.drift, st.drift_std_error);
    }

    #[test]
    fn window_on_the_ramp_is_flagged() {
        // Same trace, but a rule that ignores the tool length and trims nothing: the window starts at the bed
        // entry, on the 0.6 m load ramp. Its first half then averages −80 N against −100 N in the second, a
        // drift of −20 N; the successive-difference SE (inflated by the ramp's steps to ≈ 3 N) keeps it at
        // ≈ 6 SE: flagged. The correct rule (previous test) is not.
        let (s, f) = trace(0.8, 10.0, 7);
        let rule = SteadyWindow {
            tool_length_m: 0.0,
            trim_fraction: 0.0,
            ..SteadyWindow::new(ENTRY, EXIT, TOOL)
        };
        let st = steady_stats(&s, &f, &rule).unwrap();
        assert!(!st.steady, "drift {} ± {}", st.drift, st.drift_std_error);
        assert!(st.drift < -5.0);
    }

    #[test]
    fn batch_means_error_has_nominal_coverage_where_naive_fails() {
        // Over 400 independent traces, |mean − F0| ≤ t·SE should hold in 95 % of them (t = 2.093, Student t
        // with 19 dof for 20 batches). Binomial sd at 400 draws is 1.1 %; the band [0.90, 0.99] is ±4 sd
        // plus the small-b bias of batch means (b/τ ≈ 15 here). The naive σ/√n with τ = 9 covers only
        // P(|Z| < 1.96/3) ≈ 49 %.
        let (rho, sigma) = (0.8, 10.0);
        let tau = (1.0 + rho) / (1.0 - rho);
        let rule = SteadyWindow::new(ENTRY, EXIT, TOOL);
        let (mut hit_bm, mut hit_naive, mut tau_sum, mut steady) = (0, 0, 0.0, 0);
        let runs = 400;
        for seed in 0..runs {
            let (s, f) = trace(rho, sigma, 1000 + seed);
            let st = steady_stats(&s, &f, &rule).unwrap();
            let err = (st.mean - F0).abs();
            hit_bm += (err <= 2.093 * st.std_error) as usize;
            hit_naive += (err <= 1.96 * st.naive_std_error) as usize;
            tau_sum += st.autocorrelation_time;
            steady += st.steady as usize;
        }
        let cov_bm = hit_bm as f64 / runs as f64;
        let cov_naive = hit_naive as f64 / runs as f64;
        assert!(
            (0.90..=0.99).contains(&cov_bm),
            "batch-means coverage {cov_bm}"
        );
        assert!(cov_naive < 0.65, "naive coverage {cov_naive}");
        // The plateau check at 3 SE (t with ~19 dof) should raise ≈ 1 % false alarms; allow 4 %.
        let steady = steady as f64 / runs as f64;
        assert!(steady >= 0.96, "plateau recognised in {steady} of the runs");
        // Mean τ estimate: batch means underestimate τ by ≈ 2ρ/((1−ρ)² b)·… ≈ 10 % at b ≈ 135; allow 20 %.
        let tau_mean = tau_sum / runs as f64;
        assert!(
            (tau_mean - tau).abs() < 0.2 * tau,
            "tau {tau_mean} vs {tau}"
        );
    }

    #[test]
    fn white_noise_gives_unit_autocorrelation_time() {
        let (s, f) = trace(0.0, 5.0, 3);
        let st = steady_stats(&s, &f, &SteadyWindow::new(ENTRY, EXIT, TOOL)).unwrap();
        // τ from 20 batches has relative sd √(2/19) ≈ 0.32; 3 sd gives [0.05, 1.95]; use [0.3, 1.9].
        assert!(
            (0.3..1.9).contains(&st.autocorrelation_time),
            "{}",
            st.autocorrelation_time
        );
    }

    #[test]
    fn serde_defaults_match_documentation() {
        let r: SteadyWindow = serde_json::from_str(
            r#"{"bed_entry_m": 0.0, "bed_exit_m": 3.0, "tool_length_m": 0.3}"#,
        )
        .unwrap();
        assert_eq!(r, SteadyWindow::new(0.0, 3.0, 0.3));
        assert_eq!((r.trim_fraction, r.batches), (0.25, 20));
        assert!(serde_json::from_str::<SteadyWindow>(
            r#"{"bed_entry_m": 0.0, "bed_exit_m": 3.0, "tool_length_m": 0.3, "trim": 0.1}"#
        )
        .is_err());
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let rule = SteadyWindow::new(ENTRY, EXIT, TOOL);
        let s = [0.0, 1.0, 2.0];
        assert!(matches!(
            steady_stats(&s, &[1.0, 2.0], &rule),
            Err(MetricsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            steady_stats(&[0.0, 2.0, 1.0], &[1.0; 3], &rule),
            Err(MetricsError::NotIncreasing { index: 2, .. })
        ));
        assert!(matches!(
            steady_stats(&s, &[1.0, f64::NAN, 2.0], &rule),
            Err(MetricsError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            steady_stats(&s, &[1.0; 3], &rule),
            Err(MetricsError::TooFew {
                got: 2,
                need: 40,
                ..
            })
        ));
        let mut bad = rule.clone();
        bad.trim_fraction = 0.5;
        assert!(matches!(
            bad.bounds(),
            Err(MetricsError::OutOfRange {
                name: "trim_fraction",
                ..
            })
        ));
        let short = SteadyWindow::new(0.0, 0.2, 0.3);
        assert!(matches!(
            short.bounds(),
            Err(MetricsError::OutOfRange {
                name: "bed_exit_m",
                ..
            })
        ));
    }
}
