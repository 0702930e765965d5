use clap::Parser;
use mbopt::cli::{Cli, Command};
use mbopt::commands;

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Surface { design, out } => commands::surface::run(&design, out.as_deref()),
        Command::Check { file } => commands::check::run(&file),
        Command::Repose { config, out } => commands::repose::run(&config, out.as_deref()),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
