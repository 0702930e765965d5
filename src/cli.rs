//! Command line (clap derive). One subcommand per job; `main.rs` only dispatches.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// mbopt designs mouldboard ploughs by simulation: it generates the cylindroid mouldboard surface
/// (Ros et al. 1995 directrix, Ibrahmi et al. 2017 or the modified profile), ploughs a discrete-element soil
/// bed with three bottoms in series, measures draft, inversion, wear and stress, and searches the design space.
///
/// Lengths in design files are full-scale millimetres (the paper's Table 1); `scale` makes the model.
#[derive(Parser, Debug)]
#[command(name = "mbopt", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The jobs mbopt does.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate a mouldboard surface from a design file: mesh (STL, OBJ, VTP for ParaView), profile plot
    /// (SVG, PNG) and a JSON summary with angles, construction points and areas.
    Surface {
        /// Design file (TOML), e.g. configs/modified.toml.
        design: PathBuf,
        /// Output directory [default: out/surface-<design name>].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Validate a config or study file and print what it resolves to, with units. Exit code 1 on any error.
    Check {
        /// A design, soil, fidelity or study file (TOML).
        file: PathBuf,
    },
    /// Search the design space of a study file (Nelder–Mead with clarabel trust-region sub-steps, common
    /// random numbers, seed spread at the anchors); outputs in the study's output_dir; a killed search
    /// resumes from its cache when rerun.
    Search {
        /// Study file (TOML), e.g. studies/search.toml.
        study: PathBuf,
        /// Directory of cached beds [default: <output_dir>/beds].
        #[arg(long)]
        bed_cache: Option<PathBuf>,
    },
    /// One ploughing evaluation in one process: request JSON (design, soil, fidelity, speeds, seed) in,
    /// result JSON out (written atomically).
    Eval {
        /// Request file (JSON).
        request: PathBuf,
        /// Result file [default: <request stem>.result.json beside the request].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Directory of cached beds [default: none, the bed is prepared and not kept].
        #[arg(long)]
        bed_cache: Option<PathBuf>,
    },
    /// Refine a study's draft–inversion Pareto front by an ε-constraint sweep over a ladder of draft limits,
    /// reusing the search's evaluation cache.
    Pareto {
        /// Study file (TOML).
        study: PathBuf,
        /// Directory of cached beds [default: <output_dir>/beds].
        #[arg(long)]
        bed_cache: Option<PathBuf>,
    },
}
