//! On-disk cache of settled beds, keyed by a SHA-256 of everything that made the bed (`BedSpec`, which
//! includes the bed-algorithm version): settle once, plough many times.
//!
//! Format (little-endian): magic `MBOPTBED`, u32 format version, u64 particle count, f64 packing fraction,
//! u64 preparation steps, then x, y, z, r per particle as raw f64 bits (exact), then the spec as JSON.
//! Written to a temp file and renamed, so a kill leaves no partial bed.

use super::canonical::key_of;
use crate::scene::bed::{prepare_checkpointed, Bed, BedSpec};
use crate::scene::checkpoint::Checkpointing;
use crate::scene::SceneError;
use std::io::Read;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"MBOPTBED";
const FORMAT: u32 = 1;

/// Path of the cached bed of `spec` in `dir`.
pub fn bed_path(dir: &Path, spec: &BedSpec) -> anyhow::Result<PathBuf> {
    Ok(path_of(dir, &bed_key(spec)?))
}

/// The cache key of the bed `spec` makes.
fn bed_key(spec: &BedSpec) -> anyhow::Result<String> {
    Ok(key_of(spec)
        .map_err(|e| anyhow::anyhow!("bed cache key: {e}"))?
        .0)
}

/// The cache file of the bed keyed `key` in `dir`.
fn path_of(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("bed-{}.bin", &key[..24]))
}

fn write_bed(path: &Path, bed: &Bed) -> std::io::Result<()> {
    crate::io::write_atomic(path, |w| {
        w.write_all(MAGIC)?;
        w.write_all(&FORMAT.to_le_bytes())?;
        w.write_all(&(bed.positions.len() as u64).to_le_bytes())?;
        w.write_all(&bed.packing_fraction.to_le_bytes())?;
        w.write_all(&bed.steps.to_le_bytes())?;
        for (x, r) in bed.positions.iter().zip(&bed.radii) {
            for v in [x[0], x[1], x[2], *r] {
                w.write_all(&v.to_le_bytes())?;
            }
        }
        serde_json::to_writer(&mut *w, &bed.spec).map_err(std::io::Error::other)
    })
}

fn read_bed(path: &Path, spec: &BedSpec) -> anyhow::Result<Bed> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.read_to_end(&mut bytes)?;
    let bad = || anyhow::anyhow!("{}: not a valid mbopt bed file", path.display());
    if bytes.len() < 36 || &bytes[..8] != MAGIC {
        return Err(bad());
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap());
    let f64_at = |o: usize| f64::from_le_bytes(bytes[o..o + 8].try_into().unwrap());
    if u32_at(8) != FORMAT {
        return Err(bad());
    }
    let n = u64_at(12) as usize;
    // A damaged count must not overflow (a panic in debug builds): it is refused like a short file.
    let Some(body) = n.checked_mul(32).and_then(|b| b.checked_add(36)) else {
        return Err(bad());
    };
    if bytes.len() < body {
        return Err(bad());
    }
    let stored: BedSpec = serde_json::from_slice(&bytes[body..]).map_err(|_| bad())?;
    if &stored != spec {
        return Err(anyhow::anyhow!(
            "{}: bed cache collision (stored spec differs)",
            path.display()
        ));
    }
    let mut positions = Vec::with_capacity(n);
    let mut radii = Vec::with_capacity(n);
    for i in 0..n {
        let o = 36 + 32 * i;
        positions.push([f64_at(o), f64_at(o + 8), f64_at(o + 16)]);
        radii.push(f64_at(o + 24));
    }
    Ok(Bed {
        spec: stored,
        positions,
        radii,
        packing_fraction: f64_at(20),
        steps: u64_at(28),
    })
}

/// The settled bed of `spec`: read from `dir` if cached, else prepared and stored there. Returns the bed and
/// whether it came from the cache.
pub fn load_or_prepare(
    dir: Option<&Path>,
    spec: &BedSpec,
    progress: &mut dyn FnMut(f64),
) -> anyhow::Result<(Bed, bool)> {
    let (bed, prepared_s) = load_or_prepare_checkpointed(dir, spec, progress, None)?;
    Ok((bed, prepared_s.is_none()))
}

/// As [`load_or_prepare`]; with `checkpoint_every_s` and a `dir`, a bed being prepared is checkpointed
/// beside its cache file (`bed-<key>.ckpt`, every that many seconds of wall time; 0: none written) and a
/// preparation killed earlier resumes from its checkpoint. The checkpoint is deleted once the bed is stored.
/// Returns the bed and, when it was prepared now, the wall time of its preparation, every piece of one resumed
/// from a checkpoint included [s] (`None`: read from the cache).
pub fn load_or_prepare_checkpointed(
    dir: Option<&Path>,
    spec: &BedSpec,
    progress: &mut dyn FnMut(f64),
    checkpoint_every_s: Option<f64>,
) -> anyhow::Result<(Bed, Option<f64>)> {
    if let Some(dir) = dir {
        let key = bed_key(spec)?;
        let path = path_of(dir, &key);
        let ckpt_path = path.with_extension("ckpt");
        if path.exists() {
            if let Ok(bed) = read_bed(&path, spec) {
                let _ = std::fs::remove_file(&ckpt_path);
                return Ok((bed, None));
            }
        }
        if let Some((tile_spec, n)) = crate::scene::bed_tiling::tile_of(spec) {
            // The tile is a bed of its own in the cache: every length tiled from it reuses it.
            let (tile, tile_s) = load_or_prepare_checkpointed(
                Some(dir),
                &tile_spec,
                &mut |f| progress(0.9 * f),
                checkpoint_every_s,
            )?;
            let repeated = std::time::Instant::now();
            let bed = crate::scene::bed_tiling::repeat_tile(spec, &tile, n, &mut |f| {
                progress(0.9 + 0.1 * f)
            })
            .map_err(|e: SceneError| anyhow::anyhow!(e))?;
            write_bed(&path, &bed)?;
            return Ok((
                bed,
                Some(tile_s.unwrap_or(0.0) + repeated.elapsed().as_secs_f64()),
            ));
        }
        let mut notify = |m: &str| eprintln!("{m}");
        let mut ckpt = checkpoint_every_s.map(|every_s| Checkpointing {
            path: ckpt_path.clone(),
            key: format!("bed {key}"),
            every_s,
            stop_after: None,
            notify: &mut notify,
        });
        let prepared = prepare_checkpointed(spec, progress, ckpt.as_mut())
            .map_err(|e: SceneError| anyhow::anyhow!(e))?;
        write_bed(&path, &prepared.bed)?;
        let _ = std::fs::remove_file(&ckpt_path);
        return Ok((prepared.bed, Some(prepared.wall_s)));
    }
    let prepared = prepare_checkpointed(spec, progress, None)?;
    Ok((prepared.bed, Some(prepared.wall_s)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::soil::SoilFile;

    #[test]
    fn bed_round_trips_bit_exactly_and_keys_follow_the_spec() {
        let spec = BedSpec {
            length_m: 0.1,
            width_m: 0.1,
            depth_m: 0.05,
            radius_m: 0.005,
            radius_spread: 0.1,
            seed: 3,
            dt_factor: 0.2,
            soil: SoilFile::paper(),
            algorithm: crate::scene::bed::BED_ALGORITHM,
            tile_length_m: None,
        };
        let bed = Bed {
            spec: spec.clone(),
            positions: vec![[0.1, 0.2, 1.0 / 3.0], [std::f64::consts::PI, -0.0, 1e-300]],
            radii: vec![0.005, 0.0051],
            packing_fraction: 0.55,
            steps: 42,
        };
        let dir = tempfile::tempdir().unwrap();
        let p = bed_path(dir.path(), &spec).unwrap();
        write_bed(&p, &bed).unwrap();
        assert_eq!(read_bed(&p, &spec).unwrap(), bed);
        let mut other = spec.clone();
        other.seed = 4;
        assert_ne!(bed_path(dir.path(), &other).unwrap(), p);
        assert!(read_bed(&p, &other).is_err());
        // A truncated file is refused, not misread.
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..50]).unwrap();
        assert!(read_bed(&p, &spec).is_err());
        // So is one whose particle count is damaged past any size (no overflow, no panic).
        let mut huge = bytes.clone();
        huge[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
        std::fs::write(&p, &huge).unwrap();
        let e = read_bed(&p, &spec).unwrap_err().to_string();
        assert!(e.contains("not a valid mbopt bed file"), "{e}");
    }
}
