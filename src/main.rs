use clap::Parser;
use mbopt::cli::Cli;

/// Exit codes (README, "Exit codes"): 0 done; 1 an error (invalid input file or value, failed run, file
/// not writable), with the message on stderr; 2 a command-line usage error (clap: unknown option, missing
/// argument); `mbopt eval` adds its own (2 bad request, 3 failed evaluation, 4 I/O).
fn main() {
    let cli = Cli::parse();
    // The whole command runs on a worker of the pool, so each parallel loop of a time step starts
    // on a thread that is already awake. Called from outside, every loop hands its work to the
    // pool and puts the caller to sleep until it is done: a few microseconds of wake-ups per loop,
    // several loops per step, and ploughing steps take about a millisecond (21 % of a tiny
    // ploughing run's wall time went there).
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = cli.command.threads() {
        pool = pool.num_threads(n);
    }
    let result = match pool.build() {
        Ok(pool) => pool.install(|| cli.command.run()),
        Err(e) => Err(anyhow::anyhow!("cannot start the thread pool: {e}")),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        // `mbopt eval` has its own exit codes (bad input, failed evaluation, I/O); everything else exits 1.
        let code = e
            .downcast_ref::<mbopt::commands::eval::EvalExit>()
            .map_or(1, |x| x.code);
        std::process::exit(code);
    }
}
