//! Command line (clap derive). One subcommand per job, each with its `Args` in `crate::commands`.

use crate::commands::{
    bench, calibrate, check, eval, fidelity, pareto, repose, reproduce, search, simulate, surface,
};
use clap::{Parser, Subcommand};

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
    Surface(surface::Args),
    Simulate(simulate::Args),
    Reproduce(reproduce::Args),
    Bench(bench::Args),
    Check(check::Args),
    Repose(repose::Args),
    Calibrate(calibrate::Args),
    Fidelity(fidelity::Args),
    Search(search::Args),
    Eval(eval::Args),
    Pareto(pareto::Args),
}

impl Command {
    /// The worker threads asked for with `--threads` (`None`: all cores; `mbopt bench` sets its own).
    pub fn threads(&self) -> Option<usize> {
        let pool = match self {
            Command::Surface(a) => a.pool,
            Command::Simulate(a) => a.pool,
            Command::Reproduce(a) => a.pool,
            Command::Bench(_) => return None,
            Command::Check(a) => a.pool,
            Command::Repose(a) => a.pool,
            Command::Calibrate(a) => a.pool,
            Command::Fidelity(a) => a.pool,
            Command::Search(a) => a.pool,
            Command::Eval(a) => a.pool,
            Command::Pareto(a) => a.pool,
        };
        pool.threads.map(usize::from)
    }

    /// Runs the command.
    pub fn run(&self) -> anyhow::Result<()> {
        match self {
            Command::Surface(a) => surface::run(a),
            Command::Simulate(a) => simulate::run(a),
            Command::Reproduce(a) => reproduce::run(a),
            Command::Bench(a) => bench::run(a),
            Command::Check(a) => check::run(a),
            Command::Repose(a) => repose::run(a),
            Command::Calibrate(a) => calibrate::run(a),
            Command::Fidelity(a) => fidelity::run(a),
            Command::Search(a) => search::run(a),
            Command::Eval(a) => eval::run(a),
            Command::Pareto(a) => pareto::run(a),
        }
    }
}
