//! The `flocdem` binary: command-line parsing and exit codes (0 ok, 2 bad input, 1 failure).

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "flocdem",
    version,
    about = "Colloidal and microbial aggregation: DEM simulation and aggregate analysis"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Structure and surface of every aggregate in a particle file (CSV or LAMMPS dump).
    Analyze(flocdem::cli::analyze::AnalyzeArgs),
    /// Go-chess surface (external, closed-pore, inaccessible, total) of every aggregate.
    Surface(flocdem::cli::surface::SurfaceArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Analyze(args) => flocdem::cli::analyze::run(args),
        Command::Surface(args) => flocdem::cli::surface::run(args),
    };
    if let Err(e) = result {
        eprintln!("flocdem: {e}");
        std::process::exit(e.exit_code());
    }
}
