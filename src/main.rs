//! The `flocdem` binary: parses the command line and maps errors to exit codes
//! (2: bad input, 1: run-time failure).

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "flocdem",
    version,
    about = "Colloidal and microbial aggregation by DEM, with Go-chess external surface analysis"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Correlation of external surface against fractal dimension and coordination number.
    Fit(flocdem::cli::fit::FitArgs),
}

fn main() {
    let cli = Cli::parse();
    let outcome = match &cli.command {
        Command::Fit(args) => flocdem::cli::fit::run(args),
    };
    if let Err(error) = outcome {
        eprintln!("flocdem: {error}");
        std::process::exit(error.exit_code());
    }
}
