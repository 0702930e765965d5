//! Seed statistics for comparing designs on common random numbers: mean ± sample standard deviation, and
//! whether a paired difference (same beds, two designs) differs from zero at 95 % confidence (Student's t).

use serde::{Deserialize, Serialize};

/// Sample standard deviation (n − 1 in the denominator); 0 for fewer than two values.
pub fn sample_std(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Pooled standard deviation of several groups: √(Σ (nᵢ − 1) sᵢ² / Σ (nᵢ − 1)).
pub fn pooled_std(groups: &[Vec<f64>]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for g in groups.iter().filter(|g| g.len() >= 2) {
        num += (g.len() - 1) as f64 * sample_std(g).powi(2);
        den += (g.len() - 1) as f64;
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        0.0
    }
}

/// Mean, sample standard deviation and count.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Stat {
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for n = 1.
    pub std: f64,
    pub n: usize,
}

impl Stat {
    pub fn of(v: &[f64]) -> Option<Stat> {
        if v.is_empty() {
            return None;
        }
        let n = v.len();
        Some(Stat {
            mean: v.iter().sum::<f64>() / n as f64,
            std: sample_std(v),
            n,
        })
    }

    /// Stat of the differences a − b paired by index (the same bed under two designs), skipping pairs
    /// where either value is missing; `None` when no pair has both.
    pub fn paired(a: &[Option<f64>], b: &[Option<f64>]) -> Option<Stat> {
        let v: Vec<f64> = a
            .iter()
            .zip(b)
            .filter_map(|(x, y)| Some((*x)? - (*y)?))
            .collect();
        Stat::of(&v)
    }

    /// [`Stat::resolved`] in words, for reports.
    pub fn verdict(&self) -> &'static str {
        match self.resolved() {
            Some(true) => "differs from zero at 95 % confidence (Student's t)",
            Some(false) => "not distinguishable from zero at 95 % confidence (Student's t)",
            None => "one seed cannot resolve it",
        }
    }

    /// Two-sided 95 % confidence interval of the mean, mean ± t(0.975, n − 1) · std / √n (Student's t;
    /// `None` for n < 2).
    pub fn ci95(&self) -> Option<[f64; 2]> {
        (self.n >= 2).then(|| {
            let h = t975(self.n - 1) * self.std / (self.n as f64).sqrt();
            [self.mean - h, self.mean + h]
        })
    }

    /// Whether the mean differs from zero at 95 % confidence: |mean| > t(0.975, n − 1) · std / √n (Student's
    /// t, two-sided; `None` for n < 2: no spread to judge by).
    pub fn resolved(&self) -> Option<bool> {
        (self.n >= 2)
            .then(|| self.mean.abs() > t975(self.n - 1) * self.std / (self.n as f64).sqrt())
    }
}

/// Two-sided 95 % critical value of Student's t (one table for the whole crate, in `optimize::noise`).
pub use crate::optimize::noise::t975;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn student_t_and_resolution() {
        // 95 % two-sided Student's t: 12.706 at 1 dof, 2.228 at 10, 1.96 in the limit.
        assert_eq!((t975(1), t975(10), t975(1000)), (12.706, 2.228, 1.96));
        // Δ = 1, 3 (mean 2, SE 1): 2 < 12.706 · 1, not resolved with two seeds; Δ = 2.0, 2.2 is.
        assert_eq!(Stat::of(&[1.0, 3.0]).unwrap().resolved(), Some(false));
        assert_eq!(Stat::of(&[2.0, 2.2]).unwrap().resolved(), Some(true));
        assert_eq!(Stat::of(&[2.0]).unwrap().resolved(), None);
        // Its interval: 2 ± 12.706 · √2 / √2 straddles zero; 2.1 ± 12.706 · 0.1414 / √2 does not.
        let [lo, hi] = Stat::of(&[1.0, 3.0]).unwrap().ci95().unwrap();
        assert!((lo + 10.706).abs() < 1e-12 && (hi - 14.706).abs() < 1e-12);
        let [lo, _] = Stat::of(&[2.0, 2.2]).unwrap().ci95().unwrap();
        assert!(lo > 0.0);
        assert_eq!(Stat::of(&[2.0]).unwrap().ci95(), None);
    }
}
