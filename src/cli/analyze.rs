//! `flocdem analyze FILE [--dim 2|3] [--probe-radius R] [--contact-tolerance T] [-o OUT.csv]`:
//! the structure of every aggregate in a particle file, one row per aggregate
//! ([`crate::io::aggregate_table`]), plus a JSON summary with the ensemble mass-radius fit.
//!
//! Output: with `-o OUT.csv` the table goes to `OUT.csv` and the summary to
//! `OUT.summary.json` (or `--summary PATH`); without `-o` the table goes to standard output and
//! the summary only to `--summary PATH` when given. Files are written whole or not at all.

use rayon::prelude::*;
use crate::analysis::surface::surface_columns;
use std::path::{Path, PathBuf};

use crate::analysis::aggregates::{DEFAULT_CONTACT_TOLERANCE, find_aggregates};
use crate::analysis::fractal::{CORE_GYRATION, ENSEMBLE_MIN_PARTICLES, FIT_INNER_RADII, FIT_OUTER_GYRATION, JOIN_MIN_FRACTION, JOIN_MIN_PARTS, JOIN_TOLERANCE, MIN_PARTICLES_FOR_DIMENSION, MassRadiusFit, SUBCLUSTER_MIN_PARTICLES, fit_mass_radius};
use crate::analysis::structure::measure_aggregate;
use crate::error::Error;
use crate::analysis::measured::AggregateRow;
use crate::io::aggregate_table::{write_aggregate_rows, write_aggregate_table};
use crate::io::particle_file::{ReadOptions, read_particle_file_with};
use crate::geom::Dim;

/// Structure and Go-chess surface of every aggregate in a particle file.
#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// Particle file: CSV with header `x,y[,z],r` (or `x_m,y_m,z_m,r_m`) and optional id, aggregate,
    /// species columns; or a LAMMPS text dump (atom_style sphere).
    pub file: PathBuf,
    /// Dimension: 2 or 3 [default: 3 when the file has a z column, else 2].
    #[arg(long, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dim: Option<u8>,
    /// Go-chess probe radius in the file's length unit [default: mean particle radius].
    #[arg(long, allow_negative_numbers = true)]
    pub probe_radius: Option<f64>,
    /// Contact when the surface gap <= this times the smaller radius.
    #[arg(long, default_value_t = DEFAULT_CONTACT_TOLERANCE, allow_negative_numbers = true)]
    pub contact_tolerance: f64,
    /// LAMMPS dumps: timestep block to read, 0-based [default: the last].
    #[arg(long)]
    pub frame: Option<usize>,
    /// Smallest aggregate (particles) used in the ensemble fit N = k_f (R_g/a)^D_f.
    #[arg(long, default_value_t = 10)]
    pub fit_min_particles: usize,
    /// Output table (CSV) [default: standard output].
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// JSON summary with the ensemble fit [default: OUT.summary.json next to -o OUT.csv].
    #[arg(long)]
    pub summary: Option<PathBuf>,
}

/// The JSON summary.
#[derive(Debug, serde::Serialize)]
struct Summary<'a> {
    file: &'a Path,
    dim: usize,
    n_particles: usize,
    n_aggregates: usize,
    contact_tolerance: f64,
    probe_radius: f64,
    mean_primary_radius: f64,
    radius_of_gyration: &'static str,
    fractal_dimension_estimator: String,
    ensemble_fit_min_particles: usize,
    /// `null` when fewer than 3 aggregates of at least `ensemble_fit_min_particles` exist.
    ensemble_fit: Option<MassRadiusFit>,
    /// Why `ensemble_fit` is `null`, when it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    ensemble_fit_missing: Option<String>,
}

/// Runs `flocdem analyze`.
pub fn run(args: AnalyzeArgs) -> Result<(), Error> {
    let dim = args.dim.map(|d| if d == 2 { Dim::Two } else { Dim::Three });
    if let Some(r) = args.probe_radius
        && !(r.is_finite() && r >= 0.0) {
        return Err(Error::Input(format!(
            "--probe-radius {r}: must be a finite length >= 0"
        )));
    }
    if !(args.contact_tolerance.is_finite() && args.contact_tolerance >= 0.0) {
        return Err(Error::Input(format!(
            "--contact-tolerance {}: must be a finite relative gap >= 0 (default {DEFAULT_CONTACT_TOLERANCE})",
            args.contact_tolerance
        )));
    }
    // No summary beside a device or pipe (`-o /dev/stdout`): only beside a file.
    let beside = args.output.as_ref().filter(|o| !std::fs::metadata(o).is_ok_and(|m| !m.is_file() && !m.is_dir()));
    let summary_path = args.summary.clone().or_else(|| beside.map(|o| o.with_extension("summary.json")));
    let mut outputs: Vec<(&str, &Path)> = args.output.iter().map(|p| ("-o", p.as_path())).collect();
    if let Some(p) = &summary_path {
        outputs.push((if args.summary.is_some() { "--summary" } else { "the summary beside -o" }, p.as_path()));
    }
    crate::files::check_outputs(&[&args.file], &outputs)?;
    let set = read_particle_file_with(
        &args.file,
        &ReadOptions {
            dim,
            frame: args.frame,
        },
    )?;
    let aggregates = find_aggregates(&set, args.contact_tolerance).map_err(|e| match e {
        Error::Input(m) => Error::input(&args.file, m),
        other => other,
    })?;
    let mean_radius = set.radii.iter().sum::<f64>() / set.len() as f64;
    let probe_radius = args.probe_radius.unwrap_or(mean_radius);
    let rows: Vec<AggregateRow> = aggregates
        .par_iter()
        .map(|a| {
            let mut row = AggregateRow::from_structure(a.label, measure_aggregate(set.dim, a));
            row.surface = surface_columns(set.dim, a, probe_radius);
            row
        })
        .collect();
    let sizes: Vec<usize> = rows.iter().map(|r| r.structure.n_particles).collect();
    let gyration: Vec<f64> = rows
        .iter()
        .map(|r| r.structure.radius_of_gyration)
        .collect();
    let fit = fit_mass_radius(&sizes, &gyration, mean_radius, args.fit_min_particles);
    let summary = Summary {
        file: &args.file,
        dim: set.dim.count(),
        n_particles: set.len(),
        n_aggregates: rows.len(),
        contact_tolerance: args.contact_tolerance,
        probe_radius,
        mean_primary_radius: mean_radius,
        radius_of_gyration: "radius_of_gyration: solid-weighted centres (r^3 in 3D, r^2 in 2D), without the particles' own gyration; radius_of_gyration_with_primaries adds 3/5 r^2 (sphere) or 1/2 r^2 (disc)",
        fractal_dimension_estimator: format!(
            "sub-cluster fit: slope of ln N_s on ln(R_g,s/a) (weights N_s, R_g with the primaries' own gyration) over the join hierarchy of the contact tree (cuts leaving at least {JOIN_MIN_FRACTION} of a part on each side whose parts' slopes to it agree with the fit within {JOIN_TOLERANCE}, parts of at least {SUBCLUSTER_MIN_PARTICLES}) when it has at least {JOIN_MIN_PARTS} parts, else over recursive most-even cuts (fractal_dimension_even_cuts); empty below {MIN_PARTICLES_FOR_DIMENSION} particles or when contacts do not connect the aggregate. fractal_dimension_correlation_integral: core-referenced correlation integral, {CORE_GYRATION} R_g core, {FIT_INNER_RADII} a <= r <= {FIT_OUTER_GYRATION} R_g"
        ),
        ensemble_fit_min_particles: args.fit_min_particles.max(ENSEMBLE_MIN_PARTICLES),
        ensemble_fit_missing: fit.is_none().then(|| {
            format!(
                "needs at least 3 aggregates of at least {} particles with different sizes",
                args.fit_min_particles.max(ENSEMBLE_MIN_PARTICLES)
            )
        }),
        ensemble_fit: fit,
    };
    match &args.output {
        Some(out) => write_aggregate_table(out, &rows)?,
        None => {
            let stdout = std::io::stdout();
            write_aggregate_rows(stdout.lock(), &rows).map_err(|e| Error::io("<stdout>", e))?;
        }
    }
    if let Some(p) = summary_path {
        crate::files::write_atomically_with(&p, |w| {
            serde_json::to_writer_pretty(&mut *w, &summary).map_err(std::io::Error::other)?;
            std::io::Write::write_all(w, b"\n")
        })?;
    }
    Ok(())
}
