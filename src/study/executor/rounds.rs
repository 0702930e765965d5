//! The round log of a study and the cost model built on it (README "Cost on a cluster").
//!
//! [`Recording`] wraps any executor and notes every round a study hands it: which distinct requests it
//! held and, per request, the wall time its evaluation took when it was computed (`EvalResult::wall_s`,
//! bed settling included when that evaluation settled the bed) — read from the cache, so a resumed or
//! fully cached study logs the same rounds and times as the run that computed them.
//!
//! [`predict_wall_s`] turns the log into the wall time of the same study on `slots` task slots: each round
//! waits for its slowest slot, with its new requests assigned longest first to the least-loaded slot
//! (LPT list scheduling, within 4/3 of the optimal makespan; Graham 1969), plus a fixed per-round
//! overhead (submit, scheduler latency and polling, collect). It assumes the per-evaluation times do not
//! depend on how many tasks run at once (true on separate cluster nodes; here the machine's two cores are
//! shared, so the measured 2-slot time is the check of that assumption).

use super::{Executor, OnAnswer};
use crate::optimize::EvalError;
use crate::pipeline::EvalRequest;
use crate::store::canonical::request_key;
use crate::store::{Answer, Evaluations};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// One request of a round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundTask {
    /// SHA-256 of the canonical request (the cache's request key).
    pub request_key: String,
    /// Wall time of its evaluation when it was computed [s] (`None`: the evaluation failed).
    pub wall_s: Option<f64>,
    /// Of which settling its bed [s].
    pub bed_wall_s: Option<f64>,
    /// Computed in this run (false: read from the cache).
    pub computed: bool,
}

/// One round: the distinct requests of one batch, in batch order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Round {
    pub tasks: Vec<RoundTask>,
    /// Wall time of the round in this run [s] (≈ 0 when everything was cached).
    pub run_wall_s: f64,
}

/// The rounds of one run of a study, in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoundLog {
    /// `local` or `slurm`.
    pub executor: String,
    pub rounds: Vec<Round>,
}

/// An executor that records the rounds it runs in a shared [`RoundLog`].
pub struct Recording<'a> {
    inner: Box<dyn Executor + 'a>,
    log: Arc<Mutex<RoundLog>>,
}

impl<'a> Recording<'a> {
    /// Wraps `inner`; the log is shared with the caller, who reads it after the study.
    pub fn new(inner: Box<dyn Executor + 'a>) -> (Self, Arc<Mutex<RoundLog>>) {
        let log = Arc::new(Mutex::new(RoundLog {
            executor: inner.name().to_string(),
            rounds: Vec::new(),
        }));
        (
            Self {
                inner,
                log: log.clone(),
            },
            log,
        )
    }
}

impl Executor for Recording<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn answer(
        &self,
        evaluations: &Evaluations,
        reqs: &[EvalRequest],
        on_answer: OnAnswer,
    ) -> Vec<Result<Answer, EvalError>> {
        let t0 = Instant::now();
        let out = self.inner.answer(evaluations, reqs, on_answer);
        let run_wall_s = t0.elapsed().as_secs_f64();
        let mut seen = BTreeSet::new();
        let mut tasks = Vec::new();
        for (q, a) in reqs.iter().zip(&out) {
            let Ok(key) = request_key(q) else { continue };
            if !seen.insert(key.0.clone()) {
                continue;
            }
            let (wall_s, bed_wall_s, computed) = match a {
                Ok(a) => match &a.result {
                    Ok(r) => (Some(r.wall_s), Some(r.bed_wall_s), a.computed > 0),
                    Err(_) => (None, None, a.computed > 0),
                },
                Err(_) => (None, None, false),
            };
            tasks.push(RoundTask {
                request_key: key.0,
                wall_s,
                bed_wall_s,
                computed,
            });
        }
        if let Ok(mut log) = self.log.lock() {
            log.rounds.push(Round { tasks, run_wall_s });
        }
        out
    }
}

/// Makespan of `times` on `slots` slots, longest first onto the least-loaded slot (LPT).
pub fn lpt_makespan(times: &[f64], slots: usize) -> f64 {
    let mut t: Vec<f64> = times.to_vec();
    t.sort_by(|a, b| b.total_cmp(a));
    let mut load = vec![0.0_f64; slots.max(1)];
    for x in t {
        let i = (0..load.len())
            .min_by(|&i, &j| load[i].total_cmp(&load[j]))
            .unwrap_or(0);
        load[i] += x;
    }
    load.into_iter().fold(0.0, f64::max)
}

/// Predicted wall time of the logged study on `slots` task slots [s] (module doc): per round the LPT
/// makespan of the requests not answered in an earlier round, plus `overhead_per_round_s` for every
/// round that has one. Failed evaluations count as 0 s.
pub fn predict_wall_s(log: &RoundLog, slots: usize, overhead_per_round_s: f64) -> f64 {
    let mut answered = BTreeSet::new();
    let mut total = 0.0;
    for r in &log.rounds {
        let times: Vec<f64> = r
            .tasks
            .iter()
            .filter(|t| answered.insert(t.request_key.clone()))
            .map(|t| t.wall_s.unwrap_or(0.0))
            .collect();
        if times.is_empty() {
            continue;
        }
        total += lpt_makespan(&times, slots) + overhead_per_round_s;
    }
    total
}

/// Counts of a log: rounds with new requests, distinct requests, and the widest round.
pub fn log_shape(log: &RoundLog) -> (usize, usize, usize) {
    let mut answered = BTreeSet::new();
    let (mut rounds, mut widest) = (0, 0);
    for r in &log.rounds {
        let n = r
            .tasks
            .iter()
            .filter(|t| answered.insert(t.request_key.clone()))
            .count();
        if n > 0 {
            rounds += 1;
            widest = widest.max(n);
        }
    }
    (rounds, answered.len(), widest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(k: &str, s: f64) -> RoundTask {
        RoundTask {
            request_key: k.into(),
            wall_s: Some(s),
            bed_wall_s: Some(0.0),
            computed: true,
        }
    }

    #[test]
    fn lpt_matches_hand_schedules() {
        // 3 + 3 + 2 + 2 + 2 on two slots: LPT puts 3,2,2 | 3,2 → 7 (the optimum is 6: 3+3 | 2+2+2;
        // LPT's bound 4/3·6 − 1/3·6/2 = 7 is met exactly).
        assert_eq!(lpt_makespan(&[2.0, 3.0, 2.0, 3.0, 2.0], 2), 7.0);
        assert_eq!(lpt_makespan(&[5.0, 1.0, 1.0], 1), 7.0);
        assert_eq!(lpt_makespan(&[5.0, 1.0, 1.0], 8), 5.0);
        assert_eq!(lpt_makespan(&[], 4), 0.0);
    }

    #[test]
    fn prediction_counts_each_request_once_and_each_round_overhead() {
        let log = RoundLog {
            executor: "local".into(),
            rounds: vec![
                Round {
                    tasks: vec![task("a", 10.0), task("b", 10.0), task("c", 4.0)],
                    run_wall_s: 24.0,
                },
                // "a" again (answered): only "d" is new.
                Round {
                    tasks: vec![task("a", 10.0), task("d", 6.0)],
                    run_wall_s: 6.0,
                },
                // Nothing new: no time, no overhead.
                Round {
                    tasks: vec![task("b", 10.0)],
                    run_wall_s: 0.0,
                },
            ],
        };
        assert_eq!(predict_wall_s(&log, 1, 0.0), 30.0);
        assert_eq!(predict_wall_s(&log, 2, 0.0), 14.0 + 6.0);
        assert_eq!(predict_wall_s(&log, 3, 1.0), 10.0 + 1.0 + 6.0 + 1.0);
        assert_eq!(log_shape(&log), (2, 4, 3));
        // More slots never cost more.
        let w: Vec<f64> = (1..6).map(|s| predict_wall_s(&log, s, 0.5)).collect();
        assert!(w.windows(2).all(|p| p[1] <= p[0]), "{w:?}");
    }
}
