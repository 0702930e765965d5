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
    /// Angle-of-repose calibration (the paper's cylinder lift): sweep cohesion energy density × lift speed,
    /// write the angle-of-repose surface (CSV, JSON, plot) and compare the paper's soil with its 28.5°.
    Repose {
        /// Sweep file (TOML); configs/repose-paper.toml is the paper's grid at R = 2 mm (hours).
        #[arg(default_value = "configs/repose.toml")]
        config: PathBuf,
        /// Output directory [default: out/repose-<name>].
        #[arg(long)]
        out: Option<PathBuf>,
    },
}
