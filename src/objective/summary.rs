//! An evaluation reduced to the catalogue's metrics: what studies keep per evaluation and write as rows.

use super::catalogue::{metric, CATALOGUE, INVERSION_CENTRE, INVERSION_LEFT};
use crate::pipeline::{EvalResult, Provenance};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The catalogue's metrics at one speed (metrics not computed are absent).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedValues {
    pub speed_m_s: f64,
    pub values: BTreeMap<String, f64>,
    /// Standard errors of the metrics that have one.
    #[serde(default)]
    pub std_errors: BTreeMap<String, f64>,
    /// Tracers (top + bottom layer) behind each inversion index, by metric key.
    #[serde(default)]
    pub tracers: BTreeMap<String, usize>,
}

/// Tracers (top + bottom) of the left and centre inversion indices of one speed's result.
fn tracer_counts(s: &crate::pipeline::SpeedResult) -> BTreeMap<String, usize> {
    let e = &s.metrics.inversion_error;
    [
        (INVERSION_LEFT, e.left.top_count + e.left.bottom_count),
        (INVERSION_CENTRE, e.centre.top_count + e.centre.bottom_count),
    ]
    .into_iter()
    .map(|(k, n)| (k.to_string(), n))
    .collect()
}

/// One evaluation as a study keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalSummary {
    pub provenance: Provenance,
    pub backend: String,
    /// SHA-256 of the canonical request.
    pub request_key: String,
    pub fidelity: String,
    pub seed: u64,
    pub particles: usize,
    pub speeds: Vec<SpeedValues>,
    /// Why the evaluation failed (then `speeds` is empty); failures are penalized, not retried.
    pub failure: Option<String>,
    pub wall_s: f64,
}

impl EvalSummary {
    /// The catalogue's metrics of a result.
    pub fn of(r: &EvalResult) -> EvalSummary {
        EvalSummary {
            provenance: r.provenance.clone(),
            backend: r.backend.clone(),
            request_key: r.request_key.clone(),
            fidelity: r.fidelity.clone(),
            seed: r.seed,
            particles: r.particles,
            speeds: r
                .speeds
                .iter()
                .map(|s| SpeedValues {
                    speed_m_s: s.speed_m_s,
                    values: CATALOGUE
                        .iter()
                        .filter_map(|m| Some((m.key.to_string(), (m.per_speed)(s)?)))
                        .collect(),
                    std_errors: CATALOGUE
                        .iter()
                        .filter_map(|m| Some((m.key.to_string(), (m.std_error)(s)?)))
                        .collect(),
                    tracers: tracer_counts(s),
                })
                .collect(),
            failure: None,
            wall_s: r.wall_s,
        }
    }

    /// The fewest tracers behind inversion metric `key` over the speeds (`None`: none recorded).
    pub fn tracers(&self, key: &str) -> Option<usize> {
        self.speeds
            .iter()
            .filter_map(|s| s.tracers.get(key).copied())
            .min()
    }

    /// A failed evaluation.
    pub fn failed(
        backend: &str,
        request_key: String,
        fidelity: &str,
        seed: u64,
        reason: String,
    ) -> EvalSummary {
        EvalSummary {
            provenance: Provenance::current(),
            backend: backend.into(),
            request_key,
            fidelity: fidelity.into(),
            seed,
            particles: 0,
            speeds: vec![],
            failure: Some(reason),
            wall_s: 0.0,
        }
    }

    /// Metric `key` at the speed `v` [its unit].
    pub fn at_speed(&self, key: &str, v: f64) -> Option<f64> {
        self.speeds
            .iter()
            .find(|s| s.speed_m_s == v)
            .and_then(|s| s.values.get(key).copied())
    }

    /// Standard error of metric `key` at the speed `v`.
    pub fn std_error_at_speed(&self, key: &str, v: f64) -> Option<f64> {
        self.speeds
            .iter()
            .find(|s| s.speed_m_s == v)
            .and_then(|s| s.std_errors.get(key).copied())
    }

    /// Standard error of [`Self::value`].
    pub fn std_error(&self, key: &str) -> Option<f64> {
        metric(key)?.combine_std_error(
            &self.per_speed(key, |s| &s.values),
            &self.per_speed(key, |s| &s.std_errors),
        )
    }

    /// Metric `key` combined over the speeds as the catalogue says (`None`: unknown key, failed
    /// evaluation, or not computed at some speed).
    pub fn value(&self, key: &str) -> Option<f64> {
        metric(key)?.combine(&self.per_speed(key, |s| &s.values))
    }

    /// Entry `key` of one map of every speed.
    fn per_speed(
        &self,
        key: &str,
        map: fn(&SpeedValues) -> &BTreeMap<String, f64>,
    ) -> Vec<Option<f64>> {
        self.speeds
            .iter()
            .map(|s| map(s).get(key).copied())
            .collect()
    }
}
