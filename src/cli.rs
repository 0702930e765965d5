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
    /// Plough a soil bed with three bottoms of one design (right bottom leading, centre and left following) and
    /// write forces, wear, inversion index and stress: JSON, CSV, plots, ParaView files.
    Simulate {
        /// Design file (TOML).
        design: PathBuf,
        /// Travel speed(s) [m/s], 0.1 … 3; repeat or comma-separate for several.
        #[arg(long, value_delimiter = ',', default_value = "1.0")]
        speed: Vec<f64>,
        /// Fidelity preset name (screening, standard, paper) or a fidelity file.
        #[arg(long, default_value = "screening")]
        fidelity: String,
        /// Soil and tool material file [default: the paper's table, configs/soil-paper.toml].
        #[arg(long)]
        soil: Option<PathBuf>,
        /// Seed of the soil bed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write ParaView frames (particles and tools) with a .pvd series.
        #[arg(long)]
        frames: bool,
        /// Simulated time between frames [s].
        #[arg(long, default_value_t = 0.02)]
        frame_interval_s: f64,
        /// Output directory [default: out/simulate-<design>-<speed>ms-<fidelity>-seed<seed>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Directory of cached settled beds.
        #[arg(long, default_value = "out/beds")]
        bed_cache: PathBuf,
    },
    /// Reproduce the paper's comparison: literature vs modified design at 0.5, 0.8 and 1.0 m/s, with tables
    /// shaped like the paper's and our relative changes beside the paper's.
    Reproduce {
        /// Fidelity preset name (tiny, screening, standard, paper) or a fidelity file.
        #[arg(long, default_value = "screening")]
        fidelity: String,
        /// Soil and tool material file [default: the paper's table].
        #[arg(long)]
        soil: Option<PathBuf>,
        /// Seed of the soil bed (shared by both designs).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Speeds [m/s].
        #[arg(long, value_delimiter = ',', default_value = "0.5,0.8,1.0")]
        speed: Vec<f64>,
        /// Literature design file.
        #[arg(long, default_value = "configs/literature.toml")]
        literature: PathBuf,
        /// Modified design file.
        #[arg(long, default_value = "configs/modified.toml")]
        modified: PathBuf,
        /// Output directory [default: out/reproduce-<fidelity>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Directory of cached settled beds.
        #[arg(long, default_value = "out/beds")]
        bed_cache: PathBuf,
        /// Directory of cached evaluations (shared with `mbopt fidelity`; an interrupted run resumes).
        #[arg(long, default_value = "out/evals")]
        eval_cache: PathBuf,
    },
    /// DEM throughput benchmark on the LIGGGHTS reference scene (~51 500 spheres of R = 5 mm, full model):
    /// particle-steps per second on each thread count and memory per particle. Compare side by side with
    /// LIGGGHTS on the same machine (../shared/liggghts-bench/README.md).
    Bench {
        /// Timed steps.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Thread counts to time.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Verlet skin [mm] instead of the scene's 2 mm (LIGGGHTS `neighbor` skin; a speed knob only).
        #[arg(long)]
        skin_mm: Option<f64>,
        /// Pair kernel: `lanes` (widest vector unit), `avx2`, `baseline` (SSE2) or `scalar` (one
        /// contact at a time). All give the same bits; for A/B runs.
        #[arg(long, default_value = "lanes", value_parser = ["lanes", "avx2", "baseline", "scalar"])]
        pair_kernel: String,
        /// Settled-bed checkpoint (written on the first run, reused after).
        #[arg(long, default_value = "out/bench-bed.ckpt")]
        bed: PathBuf,
        /// JSON report.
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
    /// Fidelity study: the literature and modified designs at each fidelity level with several seeds; a table
    /// and plots of every metric against wall time, with the error against the finest level and the seed
    /// spread. Evaluations are cached per speed (shared with `mbopt reproduce`); a rerun resumes.
    Fidelity {
        /// Fidelity study file (TOML).
        #[arg(default_value = "studies/fidelity.toml")]
        study: PathBuf,
        /// Output directory [default: the study's output_dir].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Directory of cached settled beds.
        #[arg(long, default_value = "out/beds")]
        bed_cache: PathBuf,
        /// Directory of cached evaluations.
        #[arg(long, default_value = "out/evals")]
        eval_cache: PathBuf,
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
        /// Per-speed evaluation cache shared with `mbopt reproduce` and `mbopt fidelity` (e.g. out/evals):
        /// runs they made are reused [default: none, only the study's own cache].
        #[arg(long)]
        eval_cache: Option<PathBuf>,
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
        /// Per-speed evaluation cache shared with `mbopt reproduce` and `mbopt fidelity` (e.g. out/evals):
        /// runs they made are reused [default: none, only the study's own cache].
        #[arg(long)]
        eval_cache: Option<PathBuf>,
    },
}
