//! File output: atomic writes, CSV tables, triangle meshes (STL, OBJ), ParaView (VTP/PVD), JSON.
//!
//! Every file is written to a temporary file in its target directory and renamed into place, so an
//! interrupted run leaves either the old file, the complete new one, or nothing. Written files are mode 0644
//! (readable by colleagues on a shared file system).

pub mod csv;
pub mod finite;
pub mod mesh_files;
pub mod vtk;

use std::io::Write;
use std::path::Path;

/// Permissions of every file mbopt writes (Unix): owner read-write, group and others read.
pub const FILE_MODE: u32 = 0o644;

/// Write a file atomically: `fill` writes into a temp file beside `path`, which is then made mode 0644,
/// synced and renamed onto `path` (the directory is synced too where the platform allows).
pub fn write_atomic<F>(path: &Path, fill: F) -> std::io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    atomic(path, ".tmp".into(), |tmp| {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w)?;
        w.flush()
    })
}

/// As [`write_atomic`] for writers that open the file themselves (the plot backends): `fill` gets the temp
/// file's path, which ends in `path`'s extension so a writer that picks its format by extension works.
pub fn write_atomic_via_path<F>(path: &Path, fill: F) -> std::io::Result<()>
where
    F: FnOnce(&Path) -> std::io::Result<()>,
{
    let suffix = match path.extension() {
        Some(e) => format!(".tmp.{}", e.to_string_lossy()),
        None => ".tmp".into(),
    };
    atomic(path, suffix, |tmp| fill(tmp.path()))
}

/// The temp file is `.mbopt-<random><suffix>` beside `path`.
fn atomic<F>(path: &Path, suffix: String, fill: F) -> std::io::Result<()>
where
    F: FnOnce(&mut tempfile::NamedTempFile) -> std::io::Result<()>,
{
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".mbopt-")
        .suffix(&suffix)
        .tempfile_in(dir)?;
    fill(&mut tmp)?;
    // By path, not by handle: a writer given the path may have replaced the file.
    set_file_mode(tmp.path())?;
    std::fs::File::open(tmp.path())?.sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    // Make the rename durable (POSIX: fsync the directory); atomicity does not depend on it.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(unix)]
fn set_file_mode(path: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(FILE_MODE))
}

#[cfg(not(unix))]
fn set_file_mode(_: &Path) -> std::io::Result<()> {
    Ok(())
}

/// Serialize `value` as pretty JSON, atomically. A non-finite number (which JSON cannot hold: serde_json
/// would write `null`) is refused before anything is written, with its field path.
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> std::io::Result<()> {
    if let Some(field) = finite::non_finite_field(value) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "{}: not written: {field} (a JSON number must be finite)",
                path.display()
            ),
        ));
    }
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// Write a text file atomically.
pub fn write_text(path: &Path, text: &str) -> std::io::Result<()> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_whole_file_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_text(&p, "first").unwrap();
        write_text(&p, "second").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "second");
        // A failing writer leaves the old content and no stray temp file.
        let r = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "second");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn written_files_are_mode_0644() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        let text = dir.path().join("a.txt");
        write_text(&text, "x").unwrap();
        assert_eq!(mode(&text), 0o644, "{:o}", mode(&text));
        // Replacing a file the user made private still gives 0644.
        std::fs::set_permissions(&text, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_text(&text, "y").unwrap();
        assert_eq!(mode(&text), 0o644);
        let json = dir.path().join("sub/b.json");
        write_json(&json, &[1.0, 2.0]).unwrap();
        assert_eq!(mode(&json), 0o644);
        // A writer that opens the path itself (the plot backends) gets a temp path with the extension.
        let png = dir.path().join("c.png");
        write_atomic_via_path(&png, |tmp| {
            assert_eq!(tmp.extension().unwrap(), "png");
            std::fs::write(tmp, b"img")
        })
        .unwrap();
        assert_eq!(mode(&png), 0o644);
        assert_eq!(std::fs::read(&png).unwrap(), b"img");
    }

    #[test]
    fn json_with_a_nan_is_refused_with_its_field_and_nothing_is_written() {
        #[derive(serde::Serialize)]
        struct M {
            draft_total_n: f64,
        }
        #[derive(serde::Serialize)]
        struct S {
            metrics: M,
        }
        #[derive(serde::Serialize)]
        struct R {
            speeds: Vec<S>,
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.json");
        let bad = R {
            speeds: vec![S {
                metrics: M {
                    draft_total_n: f64::NAN,
                },
            }],
        };
        let e = write_json(&p, &bad).unwrap_err().to_string();
        assert!(
            e.contains("r.json") && e.contains("speeds[0].metrics.draft_total_n is NaN"),
            "{e}"
        );
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
        let good = R {
            speeds: vec![S {
                metrics: M { draft_total_n: 1.5 },
            }],
        };
        write_json(&p, &good).unwrap();
        assert!(std::fs::read_to_string(&p).unwrap().contains("1.5"));
    }
}
