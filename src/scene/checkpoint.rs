//! Checkpoint files of the scene's long loops (ploughing, bed preparation; docs/design.md §4.4): the loop's
//! whole state as bytes (the engine's [`crate::dem::Simulation::checkpoint`] plus the scene's own
//! bookkeeping), so a killed run restarted from its checkpoint ends bit-identical to one never stopped.
//!
//! File format (little-endian): magic `MBOPTCKP`, u32 format, u32 kind (1 ploughing, 2 bed preparation),
//! u64 key length and the key (UTF-8: what run this is, e.g. the evaluation's cache key and engine
//! version), u64 body length, the SHA-256 of the body, the body. A file of another kind, format or key, or
//! whose body does not match its hash, is refused and the run starts over. Written atomically
//! (`crate::io::write_atomic`), so a kill leaves the previous checkpoint or the new one.

use super::SceneError;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const MAGIC: &[u8; 8] = b"MBOPTCKP";
const FORMAT: u32 = 1;

/// What loop a checkpoint belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Plough = 1,
    Bed = 2,
}

/// Where and how often a long loop checkpoints.
pub struct Checkpointing<'a> {
    /// The checkpoint file (read at the start if present, replaced at each checkpoint).
    pub path: PathBuf,
    /// Identity of the run: a checkpoint written under another key is never restored.
    pub key: String,
    /// Wall time between checkpoints [s] (written at the loop's next boundary after it has passed); 0: none
    /// on the clock.
    pub every_s: f64,
    /// Test hook: write a checkpoint after this many loop boundaries (ploughing: force samples; bed:
    /// settling checks) and stop with [`SceneError::Stopped`].
    pub stop_after: Option<u64>,
    /// Receives one line when a checkpoint is restored or refused.
    pub notify: &'a mut dyn FnMut(&str),
}

/// Why a checkpoint file was not used.
#[derive(Debug, thiserror::Error)]
#[error("checkpoint {path} not used: {reason}")]
pub struct Refused {
    pub path: PathBuf,
    pub reason: String,
}

/// The body of the checkpoint of `kind` under `key` at `path`: `Ok(None)` when there is none, `Err` naming
/// the file and the reason when the file is of another kind, format or key, truncated or damaged.
pub fn read(path: &Path, kind: Kind, key: &str) -> Result<Option<Vec<u8>>, Refused> {
    let refuse = |reason: String| Refused {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(refuse(format!("cannot read: {e}"))),
    };
    let mut at = 0usize;
    let mut take = |n: usize| -> Result<&[u8], Refused> {
        let s = at
            .checked_add(n)
            .and_then(|end| bytes.get(at..end))
            .ok_or_else(|| refuse(format!("truncated at byte {at}")))?;
        at += n;
        Ok(s)
    };
    if take(8)? != MAGIC {
        return Err(refuse("not an mbopt checkpoint (magic)".into()));
    }
    let u32_of = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
    let u64_of = |b: &[u8]| u64::from_le_bytes(b.try_into().expect("8 bytes"));
    let format = u32_of(take(4)?);
    if format != FORMAT {
        return Err(refuse(format!(
            "format {format}, this build reads format {FORMAT}"
        )));
    }
    let stored_kind = u32_of(take(4)?);
    if stored_kind != kind as u32 {
        return Err(refuse(format!(
            "a checkpoint of kind {stored_kind}, wanted {} ({kind:?})",
            kind as u32
        )));
    }
    let key_len = u64_of(take(8)?) as usize;
    let stored_key = String::from_utf8_lossy(take(key_len.min(1 << 20))?).to_string();
    if stored_key != key {
        return Err(refuse(format!(
            "written for another run (key `{stored_key}`, this run `{key}`)"
        )));
    }
    let body_len = u64_of(take(8)?) as usize;
    let hash: [u8; 32] = take(32)?.try_into().expect("32 bytes");
    let body = take(body_len)?.to_vec();
    if at != bytes.len() {
        return Err(refuse(format!("{} bytes after the body", bytes.len() - at)));
    }
    if Sha256::digest(&body)[..] != hash[..] {
        return Err(refuse("body does not match its SHA-256 (damaged)".into()));
    }
    Ok(Some(body))
}

/// Writes the concatenation of `parts` as the body of the checkpoint of `kind` under `key` at `path`,
/// atomically.
pub fn write(path: &Path, kind: Kind, key: &str, parts: &[&[u8]]) -> std::io::Result<()> {
    let mut hash = Sha256::new();
    parts.iter().for_each(|p| hash.update(p));
    let hash = hash.finalize();
    let len: usize = parts.iter().map(|p| p.len()).sum();
    crate::io::write_atomic(path, |w| {
        w.write_all(MAGIC)?;
        w.write_all(&FORMAT.to_le_bytes())?;
        w.write_all(&(kind as u32).to_le_bytes())?;
        w.write_all(&(key.len() as u64).to_le_bytes())?;
        w.write_all(key.as_bytes())?;
        w.write_all(&(len as u64).to_le_bytes())?;
        w.write_all(&hash)?;
        parts.iter().try_for_each(|p| w.write_all(p))
    })
}

/// A body of two parts: the scene's state (length-prefixed) and the engine's checkpoint.
pub(super) fn two_parts(scene: Vec<u8>) -> Vec<u8> {
    let mut b = (scene.len() as u64).to_le_bytes().to_vec();
    b.extend(scene);
    b
}

/// Splits a [`two_parts`] body into the scene's state and the engine's checkpoint.
pub(super) fn split(body: &[u8]) -> Result<(&[u8], &[u8]), String> {
    let n = body
        .get(..8)
        .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
        .ok_or("truncated")?;
    if body.len() < 8 + n {
        return Err("scene state truncated".into());
    }
    Ok((&body[8..8 + n], &body[8 + n..]))
}

/// The loop side of checkpointing: restore at the start, then at every boundary decide whether to write.
pub(super) struct Keeper<'a, 'b> {
    c: &'a mut Checkpointing<'b>,
    kind: Kind,
    last: Instant,
    boundaries: u64,
}

impl<'a, 'b> Keeper<'a, 'b> {
    pub fn new(c: &'a mut Checkpointing<'b>, kind: Kind) -> Self {
        Keeper {
            c,
            kind,
            last: Instant::now(),
            boundaries: 0,
        }
    }

    /// The decoded state (`decode(scene state, engine checkpoint)`), if a checkpoint of this run exists; a refused file is reported and ignored.
    pub fn restore<T>(
        &mut self,
        decode: impl FnOnce(&[u8], &[u8]) -> Result<T, String>,
    ) -> Option<T> {
        let path = self.c.path.clone();
        let body = match read(&path, self.kind, &self.c.key) {
            Ok(b) => b?,
            Err(e) => {
                (self.c.notify)(&format!("{e}; starting over"));
                return None;
            }
        };
        match split(&body).and_then(|(scene, engine)| decode(scene, engine)) {
            Ok(t) => Some(t),
            Err(reason) => {
                let e = Refused { path, reason };
                (self.c.notify)(&format!("{e}; starting over"));
                None
            }
        }
    }

    /// Reports a restored run.
    pub fn resumed(&mut self, what: &str) {
        (self.c.notify)(&format!(
            "resuming from checkpoint {}: {what}",
            self.c.path.display()
        ));
    }

    /// At a loop boundary: writes `encode()` (the scene's state and the engine's checkpoint) when the wall-time interval has passed or the stop hook is
    /// reached, and returns [`SceneError::Stopped`] at the hook.
    pub fn boundary(
        &mut self,
        encode: impl FnOnce() -> (Vec<u8>, Vec<u8>),
    ) -> Result<(), SceneError> {
        self.boundaries += 1;
        let stop = self.c.stop_after == Some(self.boundaries);
        let due = self.c.every_s > 0.0
            && self.last.elapsed() >= Duration::from_secs_f64(self.c.every_s.min(1e9));
        if stop || due {
            let (scene, engine) = encode();
            let head = two_parts(scene);
            write(&self.c.path, self.kind, &self.c.key, &[&head, &engine]).map_err(|e| {
                SceneError::Invalid(format!("writing checkpoint {}: {e}", self.c.path.display()))
            })?;
            self.last = Instant::now();
        }
        if stop {
            return Err(SceneError::Stopped(format!(
                "stopped after {} {} with checkpoint {}",
                self.boundaries,
                match self.kind {
                    Kind::Plough => "force samples",
                    Kind::Bed => "settling checks",
                },
                self.c.path.display()
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_refusals_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.ckpt");
        assert!(read(&p, Kind::Plough, "k").unwrap().is_none());
        write(&p, Kind::Plough, "k", &[b"state ", b"bytes"]).unwrap();
        assert_eq!(
            read(&p, Kind::Plough, "k").unwrap().unwrap(),
            b"state bytes"
        );
        let e = read(&p, Kind::Plough, "other").unwrap_err().to_string();
        assert!(e.contains("a.ckpt") && e.contains("another run"), "{e}");
        let e = read(&p, Kind::Bed, "k").unwrap_err().to_string();
        assert!(e.contains("kind 1"), "{e}");
        let mut bytes = std::fs::read(&p).unwrap();
        let n = bytes.len();
        bytes[n - 3] ^= 1;
        std::fs::write(&p, &bytes).unwrap();
        let e = read(&p, Kind::Plough, "k").unwrap_err().to_string();
        assert!(e.contains("damaged"), "{e}");
        std::fs::write(&p, &bytes[..n - 5]).unwrap();
        let e = read(&p, Kind::Plough, "k").unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
        std::fs::write(&p, b"hello").unwrap();
        assert!(read(&p, Kind::Plough, "k").is_err());
    }
}
