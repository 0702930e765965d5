//! Records the git commit the binary is built from (`MBOPT_GIT_COMMIT`, read with `env!` in
//! `pipeline::engine`): the full hash, `+dirty` when tracked files differ from it, `unknown` outside a
//! git checkout. Provenance only: nothing the binary computes depends on it.
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    for p in [
        "build.rs",
        "Cargo.toml",
        "src",
        ".git/HEAD",
        ".git/index",
        ".git/refs",
    ] {
        println!("cargo:rerun-if-changed={p}");
    }
    let commit = match git(&["rev-parse", "HEAD"]) {
        Some(hash) if !hash.is_empty() => {
            // Without optional locks: a plain `git status` rewrites `.git/index` to refresh its stat cache
            // (on every fresh clone), which the rerun-if-changed above sees, so the next cargo command
            // would rerun this script and rebuild the crate (4 min of CI).
            let dirty = git(&[
                "--no-optional-locks",
                "status",
                "--porcelain",
                "--untracked-files=no",
            ])
            .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{hash}+dirty")
            } else {
                hash
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=MBOPT_GIT_COMMIT={commit}");
}
