use clap::Parser;
use mbopt::cli::{Cli, Command};
use mbopt::commands;

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Surface { design, out } => commands::surface::run(&design, out.as_deref()),
        Command::Check { file } => commands::check::run(&file),
        Command::Search { study, bed_cache } => commands::search::run(&study, bed_cache.as_deref()),
        Command::Eval {
            request,
            out,
            bed_cache,
        } => commands::eval::run(&request, out.as_deref(), bed_cache.as_deref()),
        Command::Pareto { study, bed_cache } => commands::pareto::run(&study, bed_cache.as_deref()),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
