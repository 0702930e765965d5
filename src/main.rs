use clap::Parser;
use mbopt::cli::{Cli, Command};
use mbopt::commands;

fn main() {
    let cli = Cli::parse();
    // The whole command runs on a worker of the pool, so each parallel loop of a time step starts
    // on a thread that is already awake. Called from outside, every loop hands its work to the
    // pool and puts the caller to sleep until it is done: a few microseconds of wake-ups per loop,
    // several loops per step, and ploughing steps take about a millisecond (21 % of a tiny
    // ploughing run's wall time went there).
    let result = match rayon::ThreadPoolBuilder::new().build() {
        Ok(pool) => pool.install(|| run(cli)),
        Err(e) => Err(anyhow::anyhow!("cannot start the thread pool: {e}")),
    };
    finish(result);
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Surface { design, out } => commands::surface::run(&design, out.as_deref()),
        Command::Check { file } => commands::check::run(&file),
        Command::Bench {
            steps,
            threads,
            skin_mm,
            pair_kernel,
            bed,
            out,
        } => commands::bench::run(steps, &threads, skin_mm, &pair_kernel, &bed, out.as_deref()),
        Command::Reproduce {
            fidelity,
            soil,
            seed,
            speed,
            literature,
            modified,
            out,
            bed_cache,
            eval_cache,
        } => commands::reproduce::run(&commands::reproduce::ReproduceArgs {
            fidelity: &fidelity,
            soil: soil.as_deref(),
            seed,
            speeds_m_s: speed,
            literature: &literature,
            modified: &modified,
            out: out.as_deref(),
            bed_cache: &bed_cache,
            eval_cache: &eval_cache,
        }),
        Command::Simulate {
            design,
            speed,
            fidelity,
            soil,
            seed,
            frames,
            frame_interval_s,
            out,
            bed_cache,
        } => commands::simulate::run(&commands::simulate::SimulateArgs {
            design: &design,
            speeds_m_s: speed,
            fidelity: &fidelity,
            soil: soil.as_deref(),
            seed,
            frames,
            frame_interval_s,
            out: out.as_deref(),
            bed_cache: &bed_cache,
        }),
        Command::Repose { config, out } => commands::repose::run(&config, out.as_deref()),
        Command::Fidelity {
            study,
            out,
            bed_cache,
            eval_cache,
        } => commands::fidelity::run(&commands::fidelity::FidelityArgs {
            study: &study,
            bed_cache: &bed_cache,
            eval_cache: &eval_cache,
            out: out.as_deref(),
        }),
        Command::Search {
            study,
            bed_cache,
            eval_cache,
        } => commands::search::run(&study, bed_cache.as_deref(), eval_cache.as_deref()),
        Command::Eval {
            request,
            out,
            bed_cache,
        } => commands::eval::run(&request, out.as_deref(), bed_cache.as_deref()),
        Command::Pareto {
            study,
            bed_cache,
            eval_cache,
        } => commands::pareto::run(&study, bed_cache.as_deref(), eval_cache.as_deref()),
    }
}

fn finish(result: anyhow::Result<()>) {
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
