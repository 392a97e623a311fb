//! `flocdem sweep SWEEP.toml [--jobs N] [--out DIR] [--point K | --combine | --slurm [--submit]]`: a grid of
//! scenes run in parallel, here or as Slurm job arrays.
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
//! **On a cluster:** `--point K` runs point K alone (skipped if finished), `--combine` writes
//! the combined outputs once every point is finished (else exits 1 naming the others, writing
//! nothing), and `--slurm` writes Slurm job arrays of the unfinished points' `--point` runs and a
//! combine job after them ([`slurm`]; `--submit` submits them).
//!
//! The parts: [`grid`] (the sweep file, its limits and points), [`points`] (a point's folder and
//! its run, points run in parallel and resumed), [`combined`] (the combined CSV, fit, plots and
//! page), [`slurm`] (job scripts and their submission).

use std::path::PathBuf;

use crate::error::{Error, Result};

pub mod combined;
pub mod grid;
pub mod points;
pub mod slurm;

pub use grid::{Grid, GridKey, MAX_SWEEP_POINTS, Sweep, SweepPoint, load_grid, load_sweep, parse_grid, parse_sweep, point_dir};
pub use combined::{Combined, write_combined};
pub use points::{PointState, SweepOutcome, already_finished, point_state, run_point, run_sweep};

/// Arguments of `flocdem sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// Sweep file (TOML): `scene = "BASE.toml"` and a `[grid]` of dotted scene keys.
    pub sweep: PathBuf,
    /// Points run at once [default: the number of cores].
    #[arg(long, conflicts_with_all = ["point", "combine", "slurm"])]
    pub jobs: Option<usize>,
    /// Output folder [default: the file's `out`, else out/<sweep file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
    /// Run point K only (numbered from 0, as the folders pKKK), unless its folder holds it
    /// finished; writes nothing combined. What a Slurm array task runs.
    #[arg(long, value_name = "K", allow_hyphen_values = true, conflicts_with_all = ["combine", "slurm"])]
    pub point: Option<String>,
    /// Write the combined outputs (sweep.csv, final_aggregates.csv, fit.json, plots/,
    /// report.html) from the points' folders; exits 1 naming the points not finished, writing
    /// nothing, if any is not.
    #[arg(long, conflicts_with = "slurm")]
    pub combine: bool,
    /// Write Slurm job scripts into OUT/slurm/: arrays whose task runs one unfinished point
    /// (`--point`), a combine job after them (`--combine`), and submit.sh that submits them.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: the partition the jobs run in [default: the cluster's default].
    #[arg(long, value_name = "P", requires = "slurm")]
    pub partition: Option<String>,
    /// With --slurm: each job's time limit, in Slurm's formats (M, M:S, H:M:S, D-H, D-H:M,
    /// D-H:M:S) [default: the partition's].
    #[arg(long, value_name = "T", requires = "slurm")]
    pub time: Option<String>,
    /// With --slurm: the cluster's MaxArraySize; array indices stay below it, larger sweeps are
    /// split into several arrays [default: from `scontrol show config`, else 1001].
    #[arg(long, value_name = "M", allow_hyphen_values = true, requires = "slurm")]
    pub array_max: Option<String>,
    /// With --slurm: submit the jobs with sbatch (the arrays, then the combine job with
    /// --dependency=afterok on them) and print their job ids.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: cores per job (`#SBATCH --cpus-per-task`); each job runs that many threads
    /// (`--threads`), with the same results as one.
    #[arg(long, value_name = "C", default_value_t = 1, requires = "slurm")]
    pub cpus_per_task: usize,
}

/// `flocdem sweep`: the whole sweep here, one point, the combination, or Slurm jobs.
pub fn run(args: &SweepArgs) -> Result<()> {
    if let Some(k) = &args.point {
        return run_one_point(args, k);
    }
    if args.combine {
        return combine(args);
    }
    if args.slurm {
        return write_slurm_jobs(args);
    }
    run_all(args).map(|_| ())
}

/// Every point not already finished, `--jobs` at a time, then the combined outputs.
fn run_all(args: &SweepArgs) -> Result<SweepOutcome> {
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
            ("trend", outcome.combined.trend.clone()),
            ("fit", outcome.combined.fit.clone()),
        ]);
    }
    if !outcome.failed.is_empty() {
        return Err(Error::Runtime(format!("sweep: points {:?} failed (see their summary.json)", outcome.failed)));
    }
    Ok(outcome)
}

/// `--point K`: only the grid is loaded and only point K built, so that each of a large sweep's
/// array tasks resolves one scene.
fn run_one_point(args: &SweepArgs, k: &str) -> Result<()> {
    let grid = load_grid(&args.sweep, args.out.as_deref())?;
    let last = grid.len() - 1;
    let index = k.parse::<usize>().ok().filter(|&i| i <= last).ok_or_else(|| {
        Error::Input(format!("--point {k}: allowed 0 to {last} (the sweep's {} points, numbered from 0 as their folders p000 ...)", grid.len()))
    })?;
    let point = grid.point(index)?;
    let dir = point_dir(&grid.out, index);
    let described = grid::describe(&grid.keys, &point.values);
    if already_finished(&dir, &point.scene_text)? {
        if !args.quiet {
            eprintln!("sweep: point {index} ({described}) already finished in {}, skipped", dir.display());
        }
        return Ok(());
    }
    let summary = run_point(&grid.out, &grid.base_file, &point)?;
    if !args.quiet {
        eprintln!("sweep: point {index} ({described}) finished in {}, {}", dir.display(), points::finished_line(&summary));
    }
    Ok(())
}

/// `--combine`: the combined outputs, only when every point is finished.
fn combine(args: &SweepArgs) -> Result<()> {
    let sweep = load_sweep(&args.sweep, args.out.as_deref())?;
    let mut unfinished: Vec<(usize, PointState)> = Vec::new();
    for p in &sweep.points {
        let state = point_state(&point_dir(&sweep.out, p.index), &p.scene_text)?;
        if state != PointState::Finished {
            unfinished.push((p.index, state));
        }
    }
    if !unfinished.is_empty() {
        return Err(Error::Runtime(format!(
            "sweep --combine: {} of {} points in {} are not finished, nothing written: {}; run them (--point K, or the sweep without --combine) and combine again",
            unfinished.len(),
            sweep.points.len(),
            sweep.out.display(),
            describe_unfinished(&unfinished)
        )));
    }
    let combined = write_combined(&sweep)?;
    if !args.quiet {
        crate::simulation::progress::print_summary_table(&[
            ("points", sweep.points.len().to_string()),
            ("combined table", sweep.out.join("sweep.csv").display().to_string()),
            ("trend", combined.trend),
            ("fit", combined.fit),
        ]);
    }
    Ok(())
}

/// `0-2, 5 (not run); 3 (failed)`: unfinished points grouped by what their folders hold.
fn describe_unfinished(unfinished: &[(usize, PointState)]) -> String {
    let label = |s: &PointState| match s {
        PointState::Finished => "finished".to_string(),
        PointState::Ended(status) => status.clone(),
        PointState::OtherScene => "its folder holds another point.toml".to_string(),
        PointState::NotRun => "not run".to_string(),
    };
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (index, state) in unfinished {
        let l = label(state);
        match groups.iter_mut().find(|g| g.0 == l) {
            Some(g) => g.1.push(*index),
            None => groups.push((l, vec![*index])),
        }
    }
    groups.iter().map(|(l, points)| format!("{} ({l})", slurm::ranges(points, ", "))).collect::<Vec<_>>().join("; ")
}

/// `--slurm`: the job scripts for the points not finished, submitted with `--submit`.
fn write_slurm_jobs(args: &SweepArgs) -> Result<()> {
    if let Some(p) = &args.partition {
        slurm::check_partition(p)?;
    }
    if let Some(t) = &args.time {
        slurm::check_time(t)?;
    }
    let explicit_max = args.array_max.as_deref().map(slurm::parse_array_max).transpose()?;
    if args.submit && !slurm::on_path("sbatch") {
        return Err(Error::Input(
            "--submit: sbatch is not on PATH; run on a Slurm login node, or leave out --submit and run OUT/slurm/submit.sh where sbatch is".into(),
        ));
    }
    let sweep = load_sweep(&args.sweep, args.out.as_deref())?;
    let absolute = |p: &std::path::Path| std::path::absolute(p).map_err(|e| Error::io(p, e));
    let context = slurm::ScriptContext {
        flocdem: std::env::current_exe().map_err(|e| Error::io("the flocdem executable", e))?,
        sweep: absolute(&args.sweep)?,
        out: absolute(&sweep.out)?,
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: args.cpus_per_task,
    };
    context.check()?;
    let (max_array_size, max_source) = match explicit_max {
        Some(m) => (m, "--array-max"),
        None => match slurm::max_array_size_from_scontrol() {
            Some(m) => (m, "scontrol show config"),
            None => (slurm::DEFAULT_MAX_ARRAY_SIZE, "Slurm's default; scontrol did not say"),
        },
    };
    let mut unfinished = Vec::new();
    for p in &sweep.points {
        if !already_finished(&point_dir(&sweep.out, p.index), &p.scene_text)? {
            unfinished.push(p.index);
        }
    }
    let arrays = slurm::split_into_arrays(&unfinished, max_array_size);
    let scripts = slurm::write_scripts(&context, &arrays)?;
    if !args.quiet {
        eprintln!(
            "sweep: {} of {} points to run ({} already finished), job arrays: {}, indices below MaxArraySize {max_array_size} ({max_source}); scripts in {}",
            unfinished.len(),
            sweep.points.len(),
            sweep.points.len() - unfinished.len(),
            arrays.len(),
            context.slurm_dir().display()
        );
    }
    if args.submit {
        for s in slurm::submit(&scripts)? {
            println!("submitted {}: job {}", s.script.display(), s.job);
        }
    } else {
        for (script, array) in &scripts.arrays {
            println!("{}: points {}", script.display(), slurm::ranges(&array.points(), ", "));
        }
        println!("{}: the combined outputs, after the arrays", scripts.combine.display());
        println!("submit with: sh {}", scripts.submit.display());
    }
    Ok(())
}
