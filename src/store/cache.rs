//! The evaluation cache: one directory of results, each stored under the engine version and the backend
//! that computed it, so a run never reads an entry of another engine or backend.
//!
//! Layout: `<dir>/<request key>/<key>.json`, where the request key is the SHA-256 of the canonical request
//! and the key the SHA-256 of the canonical `{engine, backend, request}`. An entry holds the key, the
//! engine version, the backend, the canonical request and the result. A lookup that finds no entry of its
//! own engine and backend lists the other entries of the same request (stale: made by another engine or
//! backend), so the caller can say why it recomputes. Entries are written atomically (`crate::io`).

use super::canonical::{canonical_json, key_of, CanonicalError, Key};
use crate::pipeline::EngineVersion;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What went wrong with the cache.
#[derive(Debug, Error)]
pub enum CacheError {
    #[error("cache input {0}")]
    Canonical(#[from] CanonicalError),
    #[error("cache directory {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cache file {path} is not a valid entry: {reason}")]
    Corrupt { path: PathBuf, reason: String },
}

/// Who answered: the engine version and the backend.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Origin {
    pub engine: EngineVersion,
    pub backend: String,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "engine {}, backend {}", self.engine, self.backend)
    }
}

#[derive(Serialize)]
struct KeyInput<'a, I: Serialize> {
    engine: &'a EngineVersion,
    backend: &'a str,
    request: &'a I,
}

#[derive(Serialize, Deserialize)]
struct Entry {
    key: String,
    request_key: String,
    engine: EngineVersion,
    backend: String,
    request: Value,
    result: Value,
}

/// The answer of a lookup.
#[derive(Debug)]
pub enum Lookup<R> {
    Hit(R),
    /// No entry of this engine and backend; `stale` are the origins of the entries the request has.
    Miss {
        stale: Vec<Origin>,
    },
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

    fn paths<I: Serialize>(
        &self,
        request: &I,
        origin: &Origin,
    ) -> Result<(Key, Key, PathBuf), CacheError> {
        let request_key = key_of(request)?;
        let key = key_of(&KeyInput {
            engine: &origin.engine,
            backend: &origin.backend,
            request,
        })?;
        let path = self
            .dir
            .join(&request_key.0)
            .join(format!("{}.json", key.0));
        Ok((request_key, key, path))
    }

    /// Where a run of `request` by `origin` keeps its checkpoint while it runs: beside its entry,
    /// `<dir>/<request key>/<key>.ckpt` (`scene::checkpoint`), with the key that identifies it.
    pub fn checkpoint_path<I: Serialize>(
        &self,
        request: &I,
        origin: &Origin,
    ) -> Result<(PathBuf, String), CacheError> {
        let (_, key, path) = self.paths(request, origin)?;
        Ok((
            path.with_extension("ckpt"),
            format!("{origin}, key {}", key.0),
        ))
    }

    /// The entry of `request` made by `origin`, or the origins of the request's other entries.
    pub fn get<I: Serialize, R: DeserializeOwned>(
        &self,
        request: &I,
        origin: &Origin,
    ) -> Result<Lookup<R>, CacheError> {
        let (request_key, key, path) = self.paths(request, origin)?;
        let text = match fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Lookup::Miss {
                    stale: self.origins(&request_key),
                })
            }
            Err(source) => return Err(CacheError::Io { path, source }),
        };
        let corrupt = |reason: String| CacheError::Corrupt {
            path: path.clone(),
            reason,
        };
        let entry: Entry = serde_json::from_str(&text).map_err(|e| corrupt(e.to_string()))?;
        if entry.key != key.0
            || entry.engine != origin.engine
            || entry.backend != origin.backend
            || canonical_json(&entry.request)? != canonical_json(request)?
        {
            return Err(corrupt(
                "stored key, engine, backend or request does not match".into(),
            ));
        }
        serde_json::from_value(entry.result)
            .map(Lookup::Hit)
            .map_err(|e| corrupt(e.to_string()))
    }

    /// Origins of the readable entries of a request (any engine, any backend).
    fn origins(&self, request_key: &Key) -> Vec<Origin> {
        let Ok(dir) = fs::read_dir(self.dir.join(&request_key.0)) else {
            return vec![];
        };
        let mut out: Vec<Origin> = dir
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".json"))
            .filter_map(|e| fs::read_to_string(e.path()).ok())
            .filter_map(|t| serde_json::from_str::<Entry>(&t).ok())
            .map(|e| Origin {
                engine: e.engine,
                backend: e.backend,
            })
            .collect();
        out.sort_by_key(|o| o.to_string());
        out
    }

    /// Stores `result` for `request` as made by `origin`, atomically (temp file, fsync, rename).
    pub fn put<I: Serialize, R: Serialize>(
        &self,
        request: &I,
        origin: &Origin,
        result: &R,
    ) -> Result<Key, CacheError> {
        let (request_key, key, path) = self.paths(request, origin)?;
        if let Some(field) = crate::io::finite::non_finite_field(result) {
            return Err(CacheError::Canonical(CanonicalError::NonFinite {
                field: format!("result: {field}"),
            }));
        }
        let ser =
            |e: serde_json::Error| CacheError::Canonical(CanonicalError::Serialise(e.to_string()));
        let entry = Entry {
            key: key.0.clone(),
            request_key: request_key.0,
            engine: origin.engine.clone(),
            backend: origin.backend.clone(),
            request: serde_json::to_value(request).map_err(ser)?,
            result: serde_json::to_value(result).map_err(ser)?,
        };
        crate::io::write_json(&path, &entry).map_err(|source| CacheError::Io {
            path: path.clone(),
            source,
        })?;
        // Make the rename itself durable (POSIX: fsync the directory); atomicity does not depend on it.
        if let Some(d) = path.parent().and_then(|p| fs::File::open(p).ok()) {
            let _ = d.sync_all();
        }
        Ok(key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Clone)]
    struct Req {
        speed_m_s: f64,
        seed: u64,
    }

    fn req() -> Req {
        Req {
            speed_m_s: 1.5,
            seed: 7,
        }
    }

    fn origin(backend: &str) -> Origin {
        Origin {
            engine: EngineVersion::current(),
            backend: backend.into(),
        }
    }

    #[test]
    fn round_trip_is_bit_exact_and_partial_temp_files_are_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::open(dir.path()).unwrap();
        let o = origin("dem");
        assert!(matches!(
            cache.get::<_, Vec<f64>>(&req(), &o).unwrap(),
            Lookup::Miss { ref stale } if stale.is_empty()
        ));
        let (rk, _, path) = cache.paths(&req(), &o).unwrap();
        fs::create_dir_all(dir.path().join(&rk.0)).unwrap();
        fs::write(dir.path().join(&rk.0).join(".mbopt-x.tmp"), b"{\"key\":\"").unwrap();
        assert!(matches!(
            cache.get::<_, Vec<f64>>(&req(), &o).unwrap(),
            Lookup::Miss { .. }
        ));
        let vals = vec![0.1 + 0.2, 1e-310, -0.0, f64::MAX, std::f64::consts::PI];
        cache.put(&req(), &o, &vals).unwrap();
        let Lookup::Hit(back) = cache.get::<_, Vec<f64>>(&req(), &o).unwrap() else {
            panic!("no hit")
        };
        assert_eq!(
            back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            vals.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // A truncated final file (disk damage) is reported, not read.
        fs::write(&path, b"{\"key\":").unwrap();
        assert!(matches!(
            cache.get::<_, Vec<f64>>(&req(), &o),
            Err(CacheError::Corrupt { .. })
        ));
    }

    #[test]
    fn another_engine_or_backend_is_a_miss_that_names_the_stale_entry() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::open(dir.path()).unwrap();
        let mut old = origin("dem");
        old.engine.bed_algorithm -= 1;
        cache.put(&req(), &old, &1.0).unwrap();
        cache.put(&req(), &origin("synthetic"), &2.0).unwrap();
        match cache.get::<_, f64>(&req(), &origin("dem")).unwrap() {
            Lookup::Miss { stale } => {
                assert_eq!(stale.len(), 2);
                assert!(stale.contains(&old));
                assert!(stale.contains(&origin("synthetic")));
            }
            Lookup::Hit(v) => panic!("served {v} from another engine or backend"),
        }
        cache.put(&req(), &origin("dem"), &3.0).unwrap();
        assert!(matches!(
            cache.get::<_, f64>(&req(), &origin("dem")).unwrap(),
            Lookup::Hit(v) if v == 3.0
        ));
        assert!(matches!(
            cache.get::<_, f64>(&req(), &old).unwrap(),
            Lookup::Hit(v) if v == 1.0
        ));
    }

    #[test]
    fn non_finite_results_are_refused_with_their_field() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::open(dir.path()).unwrap();
        let e = cache
            .put(&req(), &origin("dem"), &vec![1.0, f64::NAN])
            .unwrap_err();
        assert!(e.to_string().contains("result: [1] is NaN"), "{e}");
    }
}
