//! Evaluations through the cache: a [`Backend`] wrapped so that every request is answered per speed from
//! the one evaluation cache, or computed, stored at once and read back through its JSON text (so a run
//! that computes an evaluation and one that resumes from the cache see the same numbers). `reproduce`,
//! `fidelity` and every study share it: a run any of them made is computed once.

use super::cache::{Cache, CacheError, Lookup, Origin};
use crate::pipeline::{Backend, EngineVersion, EvalRequest, EvalResult};
use crate::store::canonical::request_key;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What the cache holds for one speed: the result, or why the evaluation failed (failures are kept, so a
/// study penalizes them once and does not retry).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stored {
    Done(Box<EvalResult>),
    Failed { reason: String },
}

/// The answer to one request.
#[derive(Clone, Debug)]
pub struct Answer {
    /// The merged result over the request's speeds, or the first failure.
    pub result: Result<EvalResult, String>,
    /// Speeds computed now, read from the cache, and recomputed because the cache held them only from
    /// another engine version or backend.
    pub computed: usize,
    pub cached: usize,
    pub stale: usize,
}

/// A backend behind the evaluation cache.
pub struct Evaluations<'a> {
    cache: Cache,
    backend: &'a dyn Backend,
    origin: Origin,
}

impl<'a> Evaluations<'a> {
    /// The cache in `dir` (created if needed) in front of `backend`.
    pub fn open(dir: &Path, backend: &'a dyn Backend) -> Result<Self, CacheError> {
        Ok(Self {
            cache: Cache::open(dir)?,
            origin: Origin {
                engine: EngineVersion::current(),
                backend: backend.name().into(),
            },
            backend,
        })
    }

    /// Engine version and backend of every entry this writes and reads.
    pub fn origin(&self) -> &Origin {
        &self.origin
    }

    /// The cache directory.
    pub fn dir(&self) -> &Path {
        self.cache.dir()
    }

    /// The cached answer of `req` if every speed is in the cache (nothing is computed).
    pub fn lookup(
        &self,
        req: &EvalRequest,
    ) -> Result<Option<Result<EvalResult, String>>, CacheError> {
        let mut parts = Vec::new();
        for &v in &req.speeds_m_s {
            match self
                .cache
                .get::<_, Stored>(&req.at_speed(v), &self.origin)?
            {
                Lookup::Hit(Stored::Done(r)) => parts.push(*r),
                Lookup::Hit(Stored::Failed { reason }) => return Ok(Some(Err(reason))),
                Lookup::Miss { .. } => return Ok(None),
            }
        }
        Ok(EvalResult::merge(parts, request_key(req)?.0).map(Ok))
    }

    /// Answers `req` speed by speed; `progress(stage, fraction of the request)`.
    pub fn evaluate(
        &self,
        req: &EvalRequest,
        progress: &mut dyn FnMut(&str, f64),
    ) -> Result<Answer, CacheError> {
        let n = req.speeds_m_s.len().max(1) as f64;
        let mut answer = Answer {
            result: Err("evaluation request lists no speed".into()),
            computed: 0,
            cached: 0,
            stale: 0,
        };
        let mut parts = Vec::new();
        for (i, &v) in req.speeds_m_s.iter().enumerate() {
            let sub = req.at_speed(v);
            let stored = match self.cache.get::<_, Stored>(&sub, &self.origin) {
                Ok(Lookup::Hit(s)) => {
                    answer.cached += 1;
                    s
                }
                found => {
                    match found {
                        Ok(Lookup::Miss { stale }) if !stale.is_empty() => answer.stale += 1,
                        // A damaged entry is recomputed and replaced.
                        Err(CacheError::Corrupt { .. }) | Ok(_) => {}
                        Err(e) => return Err(e),
                    }
                    let run = self
                        .backend
                        .run(&sub, &mut |stage, f| progress(stage, (i as f64 + f) / n));
                    let s = match run {
                        Ok(r) => match crate::io::finite::non_finite_field(&r) {
                            None => Stored::Done(Box::new(r)),
                            Some(field) => Stored::Failed {
                                reason: format!("{field} at {v} m/s"),
                            },
                        },
                        Err(e) => Stored::Failed {
                            reason: format!("{e:#}"),
                        },
                    };
                    self.cache.put(&sub, &self.origin, &s)?;
                    // The result is stored: the run's checkpoint (if its backend kept one) is spent.
                    let (ckpt, _) = self.cache.checkpoint_path(&sub, &self.origin)?;
                    let _ = std::fs::remove_file(ckpt);
                    answer.computed += 1;
                    match self.cache.get::<_, Stored>(&sub, &self.origin)? {
                        Lookup::Hit(s) => s,
                        Lookup::Miss { .. } => {
                            return Err(CacheError::Corrupt {
                                path: self.cache.dir().to_path_buf(),
                                reason: "entry vanished after write".into(),
                            })
                        }
                    }
                }
            };
            match stored {
                Stored::Done(r) => parts.push(*r),
                Stored::Failed { reason } => {
                    answer.result = Err(reason);
                    return Ok(answer);
                }
            }
        }
        let key = request_key(req)?.0;
        if let Some(r) = EvalResult::merge(parts, key) {
            answer.result = Ok(r);
        }
        Ok(answer)
    }
}
