//! The `flocdem` binary: parses the command line and maps errors to exit codes
//! (0 success, 2 bad input, 1 runtime failure).

use clap::{Parser, Subcommand};
use flocdem::cli;

#[derive(Parser)]
#[command(name = "flocdem", version, about = "Colloidal aggregation by DEM on Rapier, with Go-chess surface analysis")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scene: writes timeseries.csv, particles/NNNNNN.csv, scene.resolved.toml, summary.json.
    Run(cli::run::RunArgs),
    /// Interaction profile of a particle pair: Debye length, zetas, barrier, secondary minimum, W; -o writes gap_m,force_N,energy_kT.
    Dlvo(cli::dlvo::DlvoArgs),
}

fn main() {
    let parsed = Cli::parse();
    let result = match parsed.command {
        Command::Run(args) => cli::run::run(args).map(|s| {
            println!(
                "{} particles, {} steps of {:.3e} s to t = {:.4e} s in {:.1} s ({:.2} us per particle-step)",
                s.n_particles, s.steps, s.dt_s, s.t_end_s, s.wall_time_s, s.us_per_particle_step
            );
        }),
        Command::Dlvo(args) => cli::dlvo::run(&args).map(|report| println!("{report}")),
    };
    if let Err(e) = result {
        eprintln!("flocdem: {e}");
        std::process::exit(e.exit_code());
    }
}
