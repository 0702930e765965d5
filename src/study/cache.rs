//! Content-addressed store of evaluation results.
//!
//! Key: SHA-256 (FIPS 180-4, `sha2` crate) of the canonical serialisation of every input: the
//! input converted to a `serde_json::Value`, written with object keys sorted (byte order) and no
//! whitespace; floats in serde_json's shortest round-trip form (ryu), so two inputs share a key
//! exactly when their f64 fields are bit-identical (0.0 and −0.0 differ). Non-finite floats have
//! no JSON form and are refused.
//!
//! Store: one file `<key>.json` per result, holding the key, the canonical input and the result.
//! Writes go to a temp file in the same directory, are synced, then renamed over the final name
//! (rename is atomic within a directory on POSIX), so a kill at any moment leaves either no file
//! or a complete one; leftover temp files are never read.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};
use thiserror::Error;

use crate::optimize::{EvalError, Evaluator, Outcome};

/// What went wrong with the cache.
#[derive(Debug, Error)]
pub enum CacheError {
    #[error("cache input cannot be serialised: {0}")]
    Serialise(String),
    #[error("cache input field `{path}` is {value}: only finite numbers have a canonical form")]
    NonFinite { path: String, value: f64 },
    #[error("cache directory {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cache file {path} is not a valid entry: {reason}")]
    Corrupt { path: PathBuf, reason: String },
}

/// A SHA-256 key as 64 lowercase hex digits.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CacheKey(pub String);

fn write_canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String((*k).clone()).to_string());
                out.push(':');
                write_canonical(&m[*k], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(x, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// Canonical JSON text of `input` (sorted keys, no whitespace, exact floats).
pub fn canonical_json<T: Serialize>(input: &T) -> Result<String, CacheError> {
    // serde_json writes NaN/∞ as null: callers pass finite inputs ([`CachedEvaluator`] checks
    // the design vector; evaluator fingerprints hold configuration, finite by validation).
    let v = serde_json::to_value(input).map_err(|e| CacheError::Serialise(e.to_string()))?;
    let mut s = String::new();
    write_canonical(&v, &mut s);
    Ok(s)
}

/// SHA-256 key of the canonical serialisation of `input`.
pub fn cache_key<T: Serialize>(input: &T) -> Result<CacheKey, CacheError> {
    let text = canonical_json(input)?;
    let digest = Sha256::digest(text.as_bytes());
    Ok(CacheKey(
        digest.iter().map(|b| format!("{b:02x}")).collect(),
    ))
}

#[derive(Serialize, Deserialize)]
struct Entry {
    key: String,
    input: Value,
    result: Value,
}

/// A directory of cached results.
#[derive(Clone, Debug)]
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    /// Opens (creating if needed) a cache directory.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self, CacheError> {
        let dir = dir.as_ref().to_path_buf();
        fs::create_dir_all(&dir).map_err(|source| CacheError::Io {
            path: dir.clone(),
            source,
        })?;
        Ok(Self { dir })
    }

    /// Directory of the cache.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// File holding the entry of `key`.
    pub fn path_of(&self, key: &CacheKey) -> PathBuf {
        self.dir.join(format!("{}.json", key.0))
    }

    /// The cached result for `input`, if a complete entry exists. An entry whose stored input
    /// differs from `input` (a hash collision or a foreign file) is reported as corrupt.
    pub fn get<I: Serialize, R: DeserializeOwned>(
        &self,
        input: &I,
    ) -> Result<Option<R>, CacheError> {
        let key = cache_key(input)?;
        let path = self.path_of(&key);
        let text = match fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(CacheError::Io { path, source }),
        };
        let corrupt = |reason: String| CacheError::Corrupt {
            path: path.clone(),
            reason,
        };
        let entry: Entry = serde_json::from_str(&text).map_err(|e| corrupt(e.to_string()))?;
        let canon = canonical_json(input)?;
        if entry.key != key.0 || canonical_json(&entry.input)? != canon {
            return Err(corrupt("stored key or input does not match".into()));
        }
        serde_json::from_value(entry.result)
            .map(Some)
            .map_err(|e| corrupt(e.to_string()))
    }

    /// Stores `result` for `input` atomically (temp file in the same directory, fsync, rename).
    pub fn put<I: Serialize, R: Serialize>(
        &self,
        input: &I,
        result: &R,
    ) -> Result<CacheKey, CacheError> {
        let key = cache_key(input)?;
        let entry = Entry {
            key: key.0.clone(),
            input: serde_json::to_value(input).map_err(|e| CacheError::Serialise(e.to_string()))?,
            result: serde_json::to_value(result)
                .map_err(|e| CacheError::Serialise(e.to_string()))?,
        };
        let text = serde_json::to_string_pretty(&entry)
            .map_err(|e| CacheError::Serialise(e.to_string()))?;
        let io = |source| CacheError::Io {
            path: self.dir.clone(),
            source,
        };
        let mut tmp = tempfile::Builder::new()
            .prefix(".partial-")
            .suffix(".tmp")
            .tempfile_in(&self.dir)
            .map_err(io)?;
        tmp.write_all(text.as_bytes()).map_err(io)?;
        tmp.as_file().sync_all().map_err(io)?;
        tmp.persist(self.path_of(&key)).map_err(|e| io(e.error))?;
        // Make the rename itself durable (POSIX: fsync the directory); atomicity does not
        // depend on it, so a platform that cannot sync a directory is not an error.
        if let Ok(d) = fs::File::open(&self.dir) {
            let _ = d.sync_all();
        }
        Ok(key)
    }
}

/// The input of one cached evaluation: the evaluator's fingerprint and the named design values.
#[derive(Serialize)]
struct EvalInput<'a> {
    evaluator: &'a Value,
    design: Vec<(&'a str, f64)>,
}

/// An [`Evaluator`] that answers from a [`Cache`] when it can and stores every new outcome as
/// soon as it is computed (in parallel batches, each finished design is on disk even if the
/// batch is killed). Outcomes are returned as read back from their JSON text, so a run that
/// computes a design and a resumed run that reads it see bit-identical numbers.
pub struct CachedEvaluator<'a, E: Evaluator> {
    inner: &'a E,
    cache: Cache,
    names: Vec<String>,
    fingerprint: Value,
}

impl<'a, E: Evaluator> CachedEvaluator<'a, E> {
    /// Wraps `inner`; `names` are the design variable names in vector order.
    pub fn new(inner: &'a E, cache: Cache, names: Vec<String>) -> Self {
        let fingerprint = inner.fingerprint();
        Self {
            inner,
            cache,
            names,
            fingerprint,
        }
    }

    fn input<'b>(&'b self, x: &[f64]) -> Result<EvalInput<'b>, EvalError> {
        let err = |reason: String| EvalError::Cache {
            path: self.cache.dir.display().to_string(),
            reason,
        };
        if x.len() != self.names.len() {
            return Err(err(format!(
                "design has {} values for {} names",
                x.len(),
                self.names.len()
            )));
        }
        if let Some((n, v)) = self.names.iter().zip(x).find(|(_, v)| !v.is_finite()) {
            return Err(err(CacheError::NonFinite {
                path: n.clone(),
                value: *v,
            }
            .to_string()));
        }
        Ok(EvalInput {
            evaluator: &self.fingerprint,
            design: self
                .names
                .iter()
                .map(|s| s.as_str())
                .zip(x.iter().copied())
                .collect(),
        })
    }
}

impl<E: Evaluator> Evaluator for CachedEvaluator<'_, E> {
    fn fingerprint(&self) -> Value {
        self.fingerprint.clone()
    }

    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        let input = self.input(x)?;
        let err = |e: CacheError| EvalError::Cache {
            path: self.cache.dir.display().to_string(),
            reason: e.to_string(),
        };
        match self.cache.get::<_, Outcome>(&input) {
            Ok(Some(o)) => return Ok(o),
            Ok(None) => {}
            // A foreign or damaged entry is recomputed and replaced.
            Err(CacheError::Corrupt { .. }) => {}
            Err(e) => return Err(err(e)),
        }
        let o = self.inner.evaluate(x)?;
        self.cache.put(&input, &o).map_err(err)?;
        // Read back through the JSON text (see the type doc).
        self.cache
            .get::<_, Outcome>(&input)
            .map_err(err)?
            .ok_or_else(|| err(CacheError::Serialise("entry vanished after write".into())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Clone)]
    struct Req {
        speed_m_s: f64,
        seed: u64,
        fidelity: String,
        design: Vec<f64>,
    }

    fn base() -> Req {
        Req {
            speed_m_s: 1.5,
            seed: 7,
            fidelity: "screening".into(),
            design: vec![0.1, 0.2],
        }
    }

    #[test]
    fn key_is_stable_and_changes_with_every_field() {
        let k0 = cache_key(&base()).unwrap();
        assert_eq!(k0, cache_key(&base()).unwrap());
        assert_eq!(k0.0.len(), 64);
        let mut variants = Vec::new();
        let mut r = base();
        r.speed_m_s = f64::from_bits(1.5f64.to_bits() + 1); // one ulp
        variants.push(r);
        let mut r = base();
        r.seed = 8;
        variants.push(r);
        let mut r = base();
        r.fidelity = "standard".into();
        variants.push(r);
        let mut r = base();
        r.design[1] = f64::from_bits(0.2f64.to_bits() + 1);
        variants.push(r);
        let mut r = base();
        r.design.push(0.0);
        variants.push(r);
        for (i, v) in variants.iter().enumerate() {
            assert_ne!(cache_key(v).unwrap(), k0, "variant {i}");
        }
        // 0.0 and −0.0 are different bit patterns.
        let z = cache_key(&(0.0f64,)).unwrap();
        assert_ne!(z, cache_key(&(-0.0f64,)).unwrap());
    }

    #[test]
    fn canonical_form_sorts_keys_whatever_the_order() {
        let a: Value = serde_json::from_str(r#"{"b":1,"a":{"d":2.5,"c":[1,2]}}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"a":{"c":[1,2],"d":2.5},"b":1}"#).unwrap();
        assert_eq!(
            canonical_json(&a).unwrap(),
            r#"{"a":{"c":[1,2],"d":2.5},"b":1}"#
        );
        assert_eq!(cache_key(&a).unwrap(), cache_key(&b).unwrap());
    }

    #[test]
    fn put_get_round_trip_and_partial_temp_file_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::open(dir.path()).unwrap();
        assert_eq!(cache.get::<_, Vec<f64>>(&base()).unwrap(), None);
        // A kill during a write leaves a truncated temp file: it must not count as an entry.
        let key = cache_key(&base()).unwrap();
        fs::write(
            dir.path().join(format!(".partial-{}.tmp", key.0)),
            b"{\"key\":\"",
        )
        .unwrap();
        assert_eq!(cache.get::<_, Vec<f64>>(&base()).unwrap(), None);
        // Round trip, bit-exact on awkward values.
        let vals = vec![0.1 + 0.2, 1e-310, -0.0, f64::MAX, std::f64::consts::PI];
        cache.put(&base(), &vals).unwrap();
        let back: Vec<f64> = cache.get(&base()).unwrap().unwrap();
        assert_eq!(
            back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            vals.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // Only the entry and the stray temp file are there (no temp file of our own left over).
        let n = fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(n, 2);
        // A truncated final file (not producible by `put`, e.g. disk damage) is reported, not read.
        fs::write(cache.path_of(&key), b"{\"key\":").unwrap();
        assert!(matches!(
            cache.get::<_, Vec<f64>>(&base()),
            Err(CacheError::Corrupt { .. })
        ));
    }
}
