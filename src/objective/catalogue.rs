//! The metric catalogue: every metric a report, a limit or an objective uses is defined here once — its key
//! (the column name everywhere), unit, how it is read from one speed's result, how it is combined over
//! speeds, whether higher is better, and which fidelity `metrics` switch computes it (docs/design.md
//! §3–§7). A new metric is one entry of [`CATALOGUE`].

use crate::config::fidelity::Metric;
use crate::pipeline::SpeedResult;

/// Which way a metric improves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Better {
    Higher,
    Lower,
}

/// How a metric's per-speed values become one value of an evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverSpeeds {
    Mean,
    /// The largest (a limit must hold at every speed).
    Max,
}

/// One metric.
pub struct MetricDef {
    /// Column name in every report, limit name in study files.
    pub key: &'static str,
    pub label: &'static str,
    pub unit: &'static str,
    pub over_speeds: OverSpeeds,
    pub better: Better,
    /// The fidelity `metrics` switch that computes it.
    pub computed_by: Metric,
    /// The value at one speed (`None`: not computed).
    pub per_speed: fn(&SpeedResult) -> Option<f64>,
    /// Its standard error at one speed (`None`: the metric has none, e.g. a deterministic post-process).
    pub std_error: fn(&SpeedResult) -> Option<f64>,
}

impl MetricDef {
    /// `label [unit]`.
    pub fn label_with_unit(&self) -> String {
        format!("{} [{}]", self.label, self.unit)
    }

    /// Combines per-speed values (`None` when any is missing or there are none).
    pub fn combine(&self, values: &[Option<f64>]) -> Option<f64> {
        let v: Option<Vec<f64>> = values.iter().copied().collect();
        let v = v.filter(|v| !v.is_empty())?;
        Some(match self.over_speeds {
            OverSpeeds::Mean => v.iter().sum::<f64>() / v.len() as f64,
            OverSpeeds::Max => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    }

    /// The metric of a result over its speeds.
    pub fn of(&self, speeds: &[SpeedResult]) -> Option<f64> {
        let v: Vec<Option<f64>> = speeds.iter().map(self.per_speed).collect();
        self.combine(&v)
    }

    /// Standard error of the combined value from the per-speed values and errors (speeds measured
    /// independently): the mean's √(Σ se²)/n; the maximum's, the error of the speed that gave it.
    pub fn combine_std_error(&self, values: &[Option<f64>], errors: &[Option<f64>]) -> Option<f64> {
        let e: Option<Vec<f64>> = errors.iter().copied().collect();
        let e = e.filter(|e| !e.is_empty() && e.len() == values.len())?;
        match self.over_speeds {
            OverSpeeds::Mean => Some(e.iter().map(|x| x * x).sum::<f64>().sqrt() / e.len() as f64),
            OverSpeeds::Max => {
                let v: Option<Vec<f64>> = values.iter().copied().collect();
                let v = v?;
                let k = (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b]))?;
                Some(e[k])
            }
        }
    }

    /// The standard error of [`Self::of`].
    pub fn std_error_of(&self, speeds: &[SpeedResult]) -> Option<f64> {
        let v: Vec<Option<f64>> = speeds.iter().map(self.per_speed).collect();
        let e: Vec<Option<f64>> = speeds.iter().map(self.std_error).collect();
        self.combine_std_error(&v, &e)
    }
}

/// |mean draft| of bottom `k` (right 0, centre 1, left 2) [N].
fn draft(s: &SpeedResult, k: usize) -> Option<f64> {
    s.metrics.bottoms.get(k).map(|b| b.force.draft.mean.abs())
}

/// Standard error of bottom `k`'s mean draft (batch means over its steady window) [N].
fn draft_se(s: &SpeedResult, k: usize) -> Option<f64> {
    s.metrics.bottoms.get(k).map(|b| b.force.draft.std_error)
}

/// No standard error: the metric is a deterministic function of the run (wear integrates the whole run,
/// the stress is one solve under the steady load).
fn none(_: &SpeedResult) -> Option<f64> {
    None
}

/// Largest design-peak von Mises stress (outside the mount margin) of the bottoms [MPa]; `None` when no
/// bottom has one (stress not computed).
fn stress_max(s: &SpeedResult) -> Option<f64> {
    s.stress
        .iter()
        .filter_map(|b| b.design_peak_mpa)
        .reduce(f64::max)
}

/// Key of the left furrow's inversion index.
pub const INVERSION_LEFT: &str = "inversion_left";
/// Key of the centre furrow's inversion index.
pub const INVERSION_CENTRE: &str = "inversion_centre";
/// Key of the total draft.
pub const DRAFT_TOTAL: &str = "draft_total_n";
/// Key of the total wear.
pub const WEAR_TOTAL: &str = "wear_total_mm";
/// Key of the peak stress.
pub const STRESS_MAX: &str = "stress_max_mpa";

/// Every metric mbopt reports.
pub const CATALOGUE: [MetricDef; 9] = [
    MetricDef {
        key: "draft_right_n",
        label: "right bottom draft",
        unit: "N",
        over_speeds: OverSpeeds::Max,
        better: Better::Lower,
        computed_by: Metric::Forces,
        per_speed: |s| draft(s, 0),
        std_error: |s| draft_se(s, 0),
    },
    MetricDef {
        key: "draft_centre_n",
        label: "centre bottom draft",
        unit: "N",
        over_speeds: OverSpeeds::Max,
        better: Better::Lower,
        computed_by: Metric::Forces,
        per_speed: |s| draft(s, 1),
        std_error: |s| draft_se(s, 1),
    },
    MetricDef {
        key: "draft_left_n",
        label: "left bottom draft",
        unit: "N",
        over_speeds: OverSpeeds::Max,
        better: Better::Lower,
        computed_by: Metric::Forces,
        per_speed: |s| draft(s, 2),
        std_error: |s| draft_se(s, 2),
    },
    MetricDef {
        key: DRAFT_TOTAL,
        label: "total draft, Σ |mean draft| of the 3 bottoms",
        unit: "N",
        over_speeds: OverSpeeds::Max,
        better: Better::Lower,
        computed_by: Metric::Forces,
        per_speed: |s| Some(s.metrics.draft_total_n),
        std_error: |s| {
            let v: Option<Vec<f64>> = (0..3).map(|k| draft_se(s, k)).collect();
            v.map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt())
        },
    },
    MetricDef {
        key: INVERSION_LEFT,
        label: "left furrow inversion index",
        unit: "-",
        over_speeds: OverSpeeds::Mean,
        better: Better::Higher,
        computed_by: Metric::Inversion,
        per_speed: |s| Some(s.metrics.inversion.left.index),
        std_error: |s| Some(s.metrics.inversion_error.left.std_error),
    },
    MetricDef {
        key: INVERSION_CENTRE,
        label: "centre furrow inversion index",
        unit: "-",
        over_speeds: OverSpeeds::Mean,
        better: Better::Higher,
        computed_by: Metric::Inversion,
        per_speed: |s| Some(s.metrics.inversion.centre.index),
        std_error: |s| Some(s.metrics.inversion_error.centre.std_error),
    },
    MetricDef {
        key: "inversion_mean",
        label: "inversion index, mean of left and centre furrows",
        unit: "-",
        over_speeds: OverSpeeds::Mean,
        better: Better::Higher,
        computed_by: Metric::Inversion,
        per_speed: |s| {
            Some(0.5 * (s.metrics.inversion.left.index + s.metrics.inversion.centre.index))
        },
        std_error: |s| {
            let e = &s.metrics.inversion_error;
            Some(0.5 * (e.left.std_error.powi(2) + e.centre.std_error.powi(2)).sqrt())
        },
    },
    MetricDef {
        key: WEAR_TOTAL,
        label: "total Archard wear depth, 3 bottoms",
        unit: "mm",
        over_speeds: OverSpeeds::Max,
        better: Better::Lower,
        computed_by: Metric::Wear,
        per_speed: |s| Some(s.metrics.wear_total_mm),
        std_error: none,
    },
    MetricDef {
        key: STRESS_MAX,
        label: "peak von Mises outside the mount margin, worst bottom",
        unit: "MPa",
        over_speeds: OverSpeeds::Max,
        better: Better::Lower,
        computed_by: Metric::Stress,
        per_speed: stress_max,
        std_error: none,
    },
];

/// The metric of `key`.
pub fn metric(key: &str) -> Option<&'static MetricDef> {
    CATALOGUE.iter().find(|m| m.key == key)
}

/// The metric of `key`, for keys this crate names itself (a missing one is a programming error).
pub fn known(key: &str) -> &'static MetricDef {
    metric(key).unwrap_or_else(|| panic!("metric `{key}` is not in the catalogue"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_and_carry_their_unit() {
        for (i, m) in CATALOGUE.iter().enumerate() {
            assert!(
                CATALOGUE[i + 1..].iter().all(|o| o.key != m.key),
                "{}",
                m.key
            );
            let suffix = match m.unit {
                "N" => "_n",
                "mm" => "_mm",
                "MPa" => "_mpa",
                "-" => "",
                u => panic!("unit {u} has no key suffix rule"),
            };
            assert!(m.key.ends_with(suffix), "{} lacks {suffix}", m.key);
        }
    }

    #[test]
    fn combine_takes_mean_or_max_and_needs_every_value() {
        let mean = metric("inversion_left").unwrap();
        let max = metric("draft_total_n").unwrap();
        assert_eq!(mean.combine(&[Some(1.0), Some(2.0)]), Some(1.5));
        assert_eq!(max.combine(&[Some(1.0), Some(2.0)]), Some(2.0));
        assert_eq!(max.combine(&[Some(1.0), None]), None);
        assert_eq!(max.combine(&[]), None);
    }
}
