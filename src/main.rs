//! The `flocdem` binary: parses the command line and maps errors to exit codes
//! (0 success, 2 bad input, 1 runtime failure).

use clap::{Parser, Subcommand};
use flocdem::cli;

#[derive(Parser)]
#[command(
    name = "flocdem",
    version = flocdem::provenance::LONG_VERSION,
    about = "Colloidal and microbial aggregation: DEM simulation on Rapier and aggregate analysis (structure, Go-chess surface)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads of every computing command (default: all cores). Outputs do not depend on
    /// it: each particle draws its own random stream, and sums run in a fixed order.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scene: writes timeseries.csv, aggregates.csv, particles/NNNNNN.{csv,vtp,vtk}, scene.resolved.toml, summary.json, fit.json, plots/.
    Run(cli::run::RunArgs),
    /// Interaction profile of a particle pair in a scene: Debye length, zeta, barrier, secondary minimum, W.
    Dlvo(cli::dlvo::DlvoArgs),
    /// Structure and surface of every aggregate in a particle file (CSV or LAMMPS dump).
    Analyze(cli::analyze::AnalyzeArgs),
    /// Fit external surface against fractal dimension and coordination number (AIC-ranked model forms).
    Fit(flocdem::simulation::fit::FitArgs),
    /// Go-chess surface (external, closed-pore, inaccessible, total) of every aggregate in a particle file.
    Surface(cli::surface::SurfaceArgs),
    /// Closed-form validation cases: case, reference, measured, relative error, tolerance, pass (exit 1 if any fails).
    Validate(cli::validate::ValidateArgs),
    /// Run a grid of scenes (any scene keys as dotted paths) in parallel, or as Slurm job arrays: one folder per point, a combined CSV, resumable.
    Sweep(cli::sweep::SweepArgs),
}

/// Restores the default action of SIGPIPE, which the Rust runtime ignores: a command whose reader
/// goes away (`flocdem dlvo SCENE | head`) then ends quietly, as command-line tools do, instead of
/// panicking in `println!` or reporting a failed write to stdout.
#[cfg(unix)]
fn default_sigpipe() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: sets the disposition of one signal to the default action, before any thread starts.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

/// clap's usage error in one line: its message (the lines before `Usage:`, without tips), then
/// the usage line.
fn one_line(rendered: &str) -> String {
    let mut message = Vec::new();
    let mut usage = None;
    for line in rendered.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if let Some(u) = line.strip_prefix("Usage:") {
            usage = Some(u.trim().to_string());
            break;
        }
        if !line.starts_with("tip:") {
            message.push(line.strip_prefix("error:").unwrap_or(line).trim());
        }
    }
    let mut text = message.join(" ");
    if let Some(u) = usage {
        text.push_str(&format!(" (usage: {u}; see --help)"));
    }
    text
}

fn main() {
    #[cfg(unix)]
    default_sigpipe();
    let parsed = Cli::try_parse().unwrap_or_else(|e| {
        use clap::error::ErrorKind;
        if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand) {
            e.exit();
        }
        eprintln!("flocdem: {}", one_line(&e.render().to_string()));
        std::process::exit(2);
    });
    if let Err(e) = flocdem::threads::configure(parsed.threads) {
        eprintln!("flocdem: {e}");
        std::process::exit(e.exit_code());
    }
    let result = flocdem::threads::on_pool(|| match parsed.command {
        Command::Run(args) => cli::run::run(args).map(|_| ()),
        Command::Dlvo(args) => cli::dlvo::run(&args).map(|report| println!("{report}")),
        Command::Analyze(args) => cli::analyze::run(args),
        Command::Fit(args) => cli::fit::run(&args),
        Command::Surface(args) => cli::surface::run(args),
        Command::Validate(args) => cli::validate::run(&args),
        Command::Sweep(args) => cli::sweep::run(&args).map(|_| ()),
    });
    if let Err(e) = result {
        eprintln!("flocdem: {e}");
        std::process::exit(e.exit_code());
    }
}
