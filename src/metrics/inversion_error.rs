//! The uncertainty of the inversion index (docs/design.md §5): how well a finite set of tracer particles
//! measures I = H_T + H_B + V_T + V_B.
//!
//! Two estimates, both reported:
//! - batch means over slabs along travel: the traced stretch is cut into slabs of equal length on a grid
//!   fixed in the bed (multiples of the slab length from y = 0, so two designs ploughed on one bed share
//!   their slabs); each slab's tracers give its own numerators and denominators, and the index is a ratio
//!   estimator over slabs, so Var(I) = K/(K − 1) Σ_k r_k², with r_k the slab's linearised residual
//!   Σ_fractions (num_k − F·den_k)/den (Cochran 1977, §6.3, clusters = slabs). It includes whatever
//!   correlation there is between nearby tracers within a slab; the lag-1 correlation of the residuals
//!   says whether neighbouring slabs are still correlated (then slabs are too short and the error too low).
//! - the counting floor: the tracers as independent draws, Var(S) = Σ_i m_i² (c_i − S)² / M² per layer,
//!   with c_i the number of its layer's two fractions tracer i counts towards and S their sum (for one
//!   fraction of n equal masses this is the binomial p(1 − p)/n).
//!
//! The standard error reported with the index is the larger of the two (the counting error is a floor: slabs
//! cannot make tracers more numerous than they are).

use super::error::{same_len, MetricsError};
use super::inversion::{Bounds, InversionIndex, Layer, Tracers};
use serde::{Deserialize, Serialize};

/// Tracer sums of one slab of the traced stretch [kg] and counts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Slab {
    /// Slab index on the bed's grid: the slab spans [k, k + 1) × slab length along travel.
    pub k: i64,
    pub top_kg: f64,
    pub bottom_kg: f64,
    /// Top layer still over the slice (H_T numerator), bottom layer right of it (H_B), top layer below its
    /// band (V_T), bottom layer above its band (V_B).
    pub h_t_kg: f64,
    pub h_b_kg: f64,
    pub v_t_kg: f64,
    pub v_b_kg: f64,
    pub top_count: usize,
    pub bottom_count: usize,
}

/// Standard errors of one furrow's index and fractions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InversionError {
    pub slab_length_m: f64,
    /// Slabs wholly inside the traced stretch, with tracers of both layers.
    pub slabs: Vec<Slab>,
    /// Tracers of each layer (counts) and their effective numbers (Σm)²/Σm².
    pub top_count: usize,
    pub bottom_count: usize,
    /// Batch-means standard error of I over the slabs (`None` below 2 slabs).
    pub index_batch_se: Option<f64>,
    /// Counting standard error of I (tracers as independent draws).
    pub index_counting_se: f64,
    /// Counting standard errors of H_T, H_B, V_T, V_B.
    pub fraction_counting_se: [f64; 4],
    /// Lag-1 correlation of the slab residuals (`None` below 3 slabs): near zero when slabs are long enough.
    pub slab_lag1_correlation: Option<f64>,
    /// The index's standard error: the larger of the batch-means and the counting error.
    pub std_error: f64,
}

/// Slab grid index of travel position `y`.
fn slab_of(y: f64, slab_length_m: f64) -> i64 {
    (y / slab_length_m).floor() as i64
}

/// Per-slab sums of the tracers of `tracers` (settled `y`, final positions), over the slabs wholly inside
/// the traced stretch.
fn slab_sums(
    tracers: &Tracers,
    b: &Bounds,
    settled: &[[f64; 3]],
    final_positions: &[[f64; 3]],
    slab_length_m: f64,
) -> Vec<Slab> {
    let s = &tracers.slice;
    let first = (s.y_min_m / slab_length_m).ceil() as i64;
    let last = slab_of(s.y_max_m, slab_length_m); // slabs k with (k + 1)·L ≤ y_max
    let n = (last - first).max(0) as usize;
    let mut slabs: Vec<Slab> = (0..n)
        .map(|i| Slab {
            k: first + i as i64,
            top_kg: 0.0,
            bottom_kg: 0.0,
            h_t_kg: 0.0,
            h_b_kg: 0.0,
            v_t_kg: 0.0,
            v_b_kg: 0.0,
            top_count: 0,
            bottom_count: 0,
        })
        .collect();
    for t in &tracers.particles {
        let k = slab_of(settled[t.index][1], slab_length_m) - first;
        let Some(slab) = usize::try_from(k).ok().and_then(|k| slabs.get_mut(k)) else {
            continue;
        };
        let p = final_positions[t.index];
        let (hz, vt) = (b.horizontal(p[0]), b.vertical(t.layer, p[2]));
        match t.layer {
            Layer::Top => {
                slab.top_kg += t.mass_kg;
                slab.top_count += 1;
                slab.h_t_kg += if hz == 1 { t.mass_kg } else { 0.0 };
                slab.v_t_kg += if vt == 0 { t.mass_kg } else { 0.0 };
            }
            Layer::Bottom => {
                slab.bottom_kg += t.mass_kg;
                slab.bottom_count += 1;
                slab.h_b_kg += if hz == 2 { t.mass_kg } else { 0.0 };
                slab.v_b_kg += if vt == 2 { t.mass_kg } else { 0.0 };
            }
        }
    }
    slabs.retain(|s| s.top_count > 0 && s.bottom_count > 0);
    slabs
}

/// Linearised residual of each slab for the ratio estimator of I over `slabs`.
fn residuals(slabs: &[Slab]) -> Vec<f64> {
    let top: f64 = slabs.iter().map(|s| s.top_kg).sum();
    let bot: f64 = slabs.iter().map(|s| s.bottom_kg).sum();
    let sum = |f: fn(&Slab) -> f64| slabs.iter().map(f).sum::<f64>();
    let (ht, hb, vt, vb) = (
        sum(|s| s.h_t_kg) / top,
        sum(|s| s.h_b_kg) / bot,
        sum(|s| s.v_t_kg) / top,
        sum(|s| s.v_b_kg) / bot,
    );
    slabs
        .iter()
        .map(|s| {
            (s.h_t_kg - ht * s.top_kg) / top
                + (s.v_t_kg - vt * s.top_kg) / top
                + (s.h_b_kg - hb * s.bottom_kg) / bot
                + (s.v_b_kg - vb * s.bottom_kg) / bot
        })
        .collect()
}

/// K/(K − 1) Σ r² as a standard error (`None` below two values).
fn batch_se(r: &[f64]) -> Option<f64> {
    let k = r.len();
    (k >= 2).then(|| (k as f64 / (k - 1) as f64 * r.iter().map(|x| x * x).sum::<f64>()).sqrt())
}

fn lag1(r: &[f64]) -> Option<f64> {
    if r.len() < 3 {
        return None;
    }
    let m = r.iter().sum::<f64>() / r.len() as f64;
    let den: f64 = r.iter().map(|x| (x - m).powi(2)).sum();
    let num: f64 = r.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    (den > 0.0).then(|| num / den)
}

/// Standard errors of the index `index` that `tracers` gave with `final_positions`; `settled` are the
/// positions the tracers were assigned from (their travel position picks the slab).
pub fn inversion_error(
    tracers: &Tracers,
    settled: &[[f64; 3]],
    final_positions: &[[f64; 3]],
    index: &InversionIndex,
    slab_length_m: f64,
) -> Result<InversionError, MetricsError> {
    for (name, len) in [
        ("settled", settled.len()),
        ("final_positions", final_positions.len()),
    ] {
        same_len(
            "inversion_error",
            "tracers.particle_count",
            tracers.particle_count,
            name,
            len,
        )?;
    }
    if !(slab_length_m > 0.0 && slab_length_m.is_finite()) {
        return Err(MetricsError::OutOfRange {
            name: "slab_length_m",
            value: slab_length_m,
            allowed: "(0, ∞) m",
        });
    }
    // Counting floor, per layer: Σ m² (c − S)² / M².
    let (mut var_top, mut var_bot) = (0.0, 0.0);
    let mut frac_var = [0.0f64; 4];
    let (mut top_count, mut bottom_count) = (0, 0);
    let (mt, mb) = (index.top.initial_kg, index.bottom.initial_kg);
    let b = tracers.bounds()?;
    for t in &tracers.particles {
        let p = final_positions[t.index];
        let (hz, vt) = (b.horizontal(p[0]), b.vertical(t.layer, p[2]));
        let w2 = t.mass_kg * t.mass_kg;
        match t.layer {
            Layer::Top => {
                top_count += 1;
                let (a, b) = ((hz == 1) as u8 as f64, (vt == 0) as u8 as f64);
                var_top += w2 * (a + b - index.h_t - index.v_t).powi(2) / (mt * mt);
                frac_var[0] += w2 * (a - index.h_t).powi(2) / (mt * mt);
                frac_var[2] += w2 * (b - index.v_t).powi(2) / (mt * mt);
            }
            Layer::Bottom => {
                bottom_count += 1;
                let (a, b) = ((hz == 2) as u8 as f64, (vt == 2) as u8 as f64);
                var_bot += w2 * (a + b - index.h_b - index.v_b).powi(2) / (mb * mb);
                frac_var[1] += w2 * (a - index.h_b).powi(2) / (mb * mb);
                frac_var[3] += w2 * (b - index.v_b).powi(2) / (mb * mb);
            }
        }
    }
    let counting = (var_top + var_bot).sqrt();
    let slabs = slab_sums(tracers, &b, settled, final_positions, slab_length_m);
    let r = residuals(&slabs);
    let batch = batch_se(&r);
    Ok(InversionError {
        slab_length_m,
        top_count,
        bottom_count,
        index_batch_se: batch,
        index_counting_se: counting,
        fraction_counting_se: frac_var.map(f64::sqrt),
        slab_lag1_correlation: lag1(&r),
        std_error: batch.map_or(counting, |b| b.max(counting)),
        slabs,
    })
}

/// The index I_a − I_b of two designs ploughed on one bed, over the slabs both measured, with its
/// batch-means standard error from the paired slab residuals (common random numbers: the bed's own
/// variation cancels). `None` below two common slabs.
pub fn paired_difference(a: &InversionError, b: &InversionError) -> Option<(f64, f64)> {
    let common: Vec<i64> = a
        .slabs
        .iter()
        .map(|s| s.k)
        .filter(|k| b.slabs.iter().any(|t| t.k == *k))
        .collect();
    if common.len() < 2 {
        return None;
    }
    let pick = |e: &InversionError| -> Vec<Slab> {
        e.slabs
            .iter()
            .filter(|s| common.contains(&s.k))
            .cloned()
            .collect()
    };
    let (sa, sb) = (pick(a), pick(b));
    let index = |s: &[Slab]| {
        let sum = |f: fn(&Slab) -> f64| s.iter().map(f).sum::<f64>();
        let (top, bot) = (sum(|x| x.top_kg), sum(|x| x.bottom_kg));
        (sum(|x| x.h_t_kg) + sum(|x| x.v_t_kg)) / top
            + (sum(|x| x.h_b_kg) + sum(|x| x.v_b_kg)) / bot
    };
    let d: Vec<f64> = residuals(&sa)
        .iter()
        .zip(residuals(&sb))
        .map(|(x, y)| x - y)
        .collect();
    Some((index(&sa) - index(&sb), batch_se(&d)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::inversion::{inversion_index, InversionRegions, TargetSlice, Tracer};
    use rand::{Rng, SeedableRng};

    const A: f64 = 0.04;
    const W: f64 = 0.06;
    const TOP: f64 = 0.1;

    fn slice() -> TargetSlice {
        TargetSlice {
            x_left_m: 0.2,
            width_m: W,
            bed_top_z_m: TOP,
            working_depth_m: A,
            y_min_m: 0.3,
            y_max_m: 0.7,
        }
    }

    /// `n` tracers per layer of equal mass spread evenly along the stretch, each moved with probability `p`
    /// (top: below its band, V_T; bottom: right of the slice, H_B); otherwise unmoved. Then
    /// I = 1 + p̂_T + p̂_B and Var(I) = p(1 − p)/n + p(1 − p)/n exactly (binomial).
    fn relabelled(n: usize, p: f64, seed: u64) -> (Tracers, Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let s = slice();
        let z_i = TOP - A + 0.5 * A;
        let mut settled = Vec::new();
        let mut particles = Vec::new();
        for (layer, z) in [(Layer::Top, z_i + 0.1 * A), (Layer::Bottom, z_i - 0.1 * A)] {
            for i in 0..n {
                let y = s.y_min_m + (i as f64 + 0.5) / n as f64 * (s.y_max_m - s.y_min_m);
                particles.push(Tracer {
                    index: settled.len(),
                    layer,
                    mass_kg: 1e-3,
                });
                settled.push([s.x_left_m + 0.5 * W, y, z]);
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut fin = settled.clone();
        for t in &particles {
            if rng.random::<f64>() < p {
                match t.layer {
                    Layer::Top => fin[t.index][2] -= 0.5 * A,
                    Layer::Bottom => fin[t.index][0] += W,
                }
            }
        }
        let tracers = Tracers {
            slice: s,
            regions: InversionRegions::default(),
            particle_count: settled.len(),
            particles,
        };
        (tracers, settled, fin)
    }

    /// The estimated standard errors agree with the binomial theory and with the spread of the index over
    /// independent relabellings.
    #[test]
    fn random_relabelling_has_the_binomial_error() {
        let (n, p) = (400, 0.3);
        let theory = (2.0 * p * (1.0 - p) / n as f64).sqrt();
        let reps = 300;
        let (mut idx, mut batch, mut counting) = (Vec::new(), Vec::new(), Vec::new());
        for seed in 0..reps {
            let (t, settled, fin) = relabelled(n, p, seed);
            let i = inversion_index(&t, &fin).unwrap();
            let e = inversion_error(&t, &settled, &fin, &i, 0.02).unwrap();
            assert_eq!(e.slabs.len(), 20);
            assert_eq!((e.top_count, e.bottom_count), (n, n));
            idx.push(i.index);
            batch.push(e.index_batch_se.unwrap());
            counting.push(e.index_counting_se);
            assert_eq!(
                e.std_error,
                e.index_batch_se.unwrap().max(e.index_counting_se)
            );
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let m = mean(&idx);
        let sd = (idx.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (reps - 1) as f64).sqrt();
        // Expected index 1 + 2p; the spread over 300 replicates is within ±12 % of theory (its own
        // sampling error is ≈ 1/√(2·299) = 4 %).
        assert!(
            (m - (1.0 + 2.0 * p)).abs() < 3.0 * theory / (reps as f64).sqrt() * 1.5,
            "{m}"
        );
        assert!((sd / theory - 1.0).abs() < 0.12, "sd {sd} theory {theory}");
        // Counting error: p̂(1 − p̂)/n per layer, so its mean is within 2 % of theory.
        assert!(
            (mean(&counting) / theory - 1.0).abs() < 0.02,
            "{}",
            mean(&counting)
        );
        // Batch means over 20 slabs: unbiased for the variance up to the ratio estimator's O(1/K) bias.
        let rms_batch = (batch.iter().map(|b| b * b).sum::<f64>() / reps as f64).sqrt();
        assert!(
            (rms_batch / theory - 1.0).abs() < 0.1,
            "{rms_batch} vs {theory}"
        );
    }

    /// Correlated tracers (whole slabs moving together) are what the batch-means error sees and the
    /// counting error does not: it grows to the slab-level spread.
    #[test]
    fn slab_correlated_moves_raise_the_batch_error_above_the_counting_floor() {
        let (n, reps) = (400, 200);
        let mut idx = Vec::new();
        let mut batch = Vec::new();
        let mut counting = Vec::new();
        for seed in 0..reps {
            let (t, settled, _) = relabelled(n, 0.0, seed);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1000 + seed);
            // Each 0.02 m slab of the bottom layer moves right as a whole with probability 0.5.
            let moved: Vec<bool> = (0..20).map(|_| rng.random::<f64>() < 0.5).collect();
            let mut fin = settled.clone();
            for tr in t.particles.iter().filter(|p| p.layer == Layer::Bottom) {
                let k = ((settled[tr.index][1] - 0.3) / 0.02).floor() as usize;
                if moved[k] {
                    fin[tr.index][0] += W;
                }
            }
            let i = inversion_index(&t, &fin).unwrap();
            let e = inversion_error(&t, &settled, &fin, &i, 0.02).unwrap();
            idx.push(i.index);
            batch.push(e.index_batch_se.unwrap());
            counting.push(e.index_counting_se);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let m = mean(&idx);
        let sd = (idx.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (reps - 1) as f64).sqrt();
        // 20 independent slabs of a Bernoulli(0.5): sd of the mean = 0.5/√20 = 0.112.
        assert!((sd / 0.1118 - 1.0).abs() < 0.15, "{sd}");
        let rms_batch = (batch.iter().map(|b| b * b).sum::<f64>() / reps as f64).sqrt();
        assert!((rms_batch / sd - 1.0).abs() < 0.15, "{rms_batch} vs {sd}");
        assert!(
            mean(&counting) < 0.5 * sd,
            "the counting floor misses slab correlation"
        );
    }

    /// Paired differences on one bed: a design that moves the same tracers as another plus a few more
    /// differs by exactly those, with a paired error far below the unpaired one.
    #[test]
    fn paired_difference_cancels_the_shared_bed_noise() {
        let (t, settled, fin_a) = relabelled(400, 0.3, 7);
        let mut fin_b = fin_a.clone();
        // Design b moves 10 more bottom tracers right.
        let mut extra = 0;
        for tr in t.particles.iter().filter(|p| p.layer == Layer::Bottom) {
            if fin_b[tr.index][0] < 0.2 + W && extra < 10 {
                fin_b[tr.index][0] += W;
                extra += 1;
            }
        }
        let (ia, ib) = (
            inversion_index(&t, &fin_a).unwrap(),
            inversion_index(&t, &fin_b).unwrap(),
        );
        let ea = inversion_error(&t, &settled, &fin_a, &ia, 0.02).unwrap();
        let eb = inversion_error(&t, &settled, &fin_b, &ib, 0.02).unwrap();
        let (d, se) = paired_difference(&eb, &ea).unwrap();
        assert!((d - 10.0 / 400.0).abs() < 1e-12, "{d}");
        let unpaired = (ea.std_error.powi(2) + eb.std_error.powi(2)).sqrt();
        assert!(se < 0.5 * unpaired, "paired {se} unpaired {unpaired}");
        assert!(se > 0.0);
    }
}
