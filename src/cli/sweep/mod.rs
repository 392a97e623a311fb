//! `flocdem sweep SWEEP.toml [--jobs N] [--out DIR]`: a grid of scenes run in parallel.
//!
//! ```toml
//! scene = "../scenes/flocculation.toml"  # base scene, relative to this file
//! # out = "out/my_sweep"                 # default out/<sweep file stem>
//! [grid]                                 # any scene keys as dotted paths, each a list of values
//! "chemistry.pH" = [2.5, 3.0, 4.0]
//! "chemistry.ionic_strength_mol_per_l" = [0.01, 0.1]
//! "species[0].volume_fraction" = [0.15, 0.25]
//! ```
//! Points are the Cartesian product of the lists (keys in sorted order, the last varying
//! fastest), numbered from 0; point k runs into `OUT/pKKK/` (its scene as `point.toml`, then
//! every output of `flocdem run`). Every point is checked before any runs: a key that is not a
//! scene key or a value a scene refuses exits 2 naming the key, and so does a grid of more than
//! [`MAX_SWEEP_POINTS`] points.
//!
//! **Resumable:** a point whose folder holds the same `point.toml` and a `summary.json` saying
//! `finished` is not run again. **Deterministic:** each point is its own scene with its own
//! seed, and the combined files are written in point order after every point is done, so the
//! results do not depend on `--jobs` or on which points were resumed.
//!
//! Combined outputs in OUT: `sweep.csv` (one row per point: the swept values, then final metrics
//! from its `summary.json`), `final_aggregates.csv` (every point's aggregates at its last
//! analysis time, with the point and swept values first), `fit.json` over those aggregates when
//! there are enough, and `plots/` (external surface against coordination number and fractal
//! dimension, per aggregate and per point).
//!
//! The parts: [`grid`] (the sweep file, its limits and points), [`points`] (a point's folder and
//! its run, points run in parallel and resumed), [`combined`] (the combined CSV, fit, plots and
//! page).

use std::path::PathBuf;

use crate::error::{Error, Result};

pub mod combined;
pub mod grid;
pub mod points;

pub use grid::{Grid, GridKey, MAX_SWEEP_POINTS, Sweep, SweepPoint, load_grid, load_sweep, parse_grid, parse_sweep, point_dir};
pub use points::{PointState, SweepOutcome, already_finished, point_state, run_point, run_sweep};

/// Arguments of `flocdem sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// Sweep file (TOML): `scene = "BASE.toml"` and a `[grid]` of dotted scene keys.
    pub sweep: PathBuf,
    /// Points run at once [default: the number of cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output folder [default: the file's `out`, else out/<sweep file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `flocdem sweep`.
pub fn run(args: &SweepArgs) -> Result<SweepOutcome> {
    let jobs = match args.jobs {
        Some(0) => return Err(Error::Input("--jobs 0: allowed 1 or more".into())),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let sweep = load_sweep(&args.sweep, args.out.as_deref())?;
    if !args.quiet {
        eprintln!("sweep: {} points into {}, {jobs} at a time", sweep.points.len(), sweep.out.display());
    }
    let outcome = run_sweep(&sweep, jobs, args.quiet)?;
    if !args.quiet {
        crate::simulation::progress::print_summary_table(&[
            ("points", outcome.points.to_string()),
            ("run now", outcome.ran.to_string()),
            ("resumed (already finished)", outcome.resumed.to_string()),
            ("failed", if outcome.failed.is_empty() { "none".into() } else { format!("{:?}", outcome.failed) }),
            ("combined table", outcome.out.join("sweep.csv").display().to_string()),
            ("fit", outcome.fit.clone()),
        ]);
    }
    if !outcome.failed.is_empty() {
        return Err(Error::Runtime(format!("sweep: points {:?} failed (see their summary.json)", outcome.failed)));
    }
    Ok(outcome)
}
