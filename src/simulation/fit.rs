//! `flocdem fit AGGREGATES.csv [-o FIT.json] [--plot DIR]`: external surface against fractal
//! dimension and coordination number, in the forms of [`crate::analysis::fit`], ranked by AIC.
//!
//! The response is S = external_surface / primary surface, the primary surface being that of the
//! aggregate's particles as isolated spheres (circles). Its source, in order of precedence:
//! 1. a `primary_surface` column, when the file has one;
//! 2. `--primary-radius a` (with `--dim`): N 2 pi a (2D) or N 4 pi a^2 (3D), N = `n_particles`;
//! 3. otherwise the `total_surface` column: the r_p = 0 surface, which equals the primary surface
//!    for particles that touch without overlapping and is smaller by the overlap caps otherwise.
//!
//! FIT.json records which was used, the row counts, every form's coefficients with standard
//! errors, R^2 and AIC, and the threshold scans in C and D_f.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::fit::{HingeFit, ModelFit, Observation, Predictor, best_fit, fit_all, fit_hinge};
use crate::error::{Error, Result};
use crate::simulation::trend::AggregatesTable;
use crate::analysis::trend::MeanBin;
use crate::plots::render::PlotFiles;
use crate::plots::study::{BinnedMeans, FitCurve, ScatterLabels, scatter_with_fit, scatter_with_fit_and_means};

/// Flags of `flocdem fit`.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// Per-aggregate table (columns of `flocdem analyze`, optionally with `t_s` first).
    pub aggregates: PathBuf,
    /// Write the fit as JSON here (default: print the JSON on stdout).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Also draw fit-against-data and surface-against-structure plots (PNG and SVG) into DIR.
    #[arg(long = "plot", value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Primary particle radius, in the file's length unit: normalize by N 2 pi a (2D) or N 4 pi a^2 (3D)
    /// instead of the `total_surface` column.
    #[arg(long = "primary-radius", value_name = "A")]
    pub primary_radius: Option<f64>,
    /// Dimension for --primary-radius (surfaces are perimeters in 2D, areas in 3D).
    #[arg(long = "dim", default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dim: u8,
    /// Leave out aggregates with fewer particles (D_f and C mean little for a few particles).
    #[arg(long = "min-particles", default_value_t = 1)]
    pub min_particles: u64,
    /// With a `t_s` column: use only the rows of the last analysis time.
    #[arg(long = "final-only")]
    pub final_only: bool,
}

/// What the response was divided by.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "by", rename_all = "snake_case")]
pub enum Normalization {
    /// The file's `primary_surface` column.
    PrimarySurfaceColumn,
    /// n_particles times the surface of one primary particle of this radius.
    PrimaryRadius { radius: f64, dim: u8 },
    /// The file's `total_surface` column (the r_p = 0 surface).
    TotalSurface,
}

impl Normalization {
    fn description(self) -> &'static str {
        match self {
            Normalization::PrimarySurfaceColumn => "external_surface / primary_surface (column of the input)",
            Normalization::PrimaryRadius { dim: 2, .. } => "external_surface / (n_particles * 2 pi a)",
            Normalization::PrimaryRadius { .. } => "external_surface / (n_particles * 4 pi a^2)",
            Normalization::TotalSurface => {
                "external_surface / total_surface (r_p = 0 surface: the primary particles' surface less overlap caps)"
            }
        }
    }
}

/// How many rows of the file went into the fit, and why the others did not.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RowCounts {
    pub read: usize,
    pub used: usize,
    /// A needed cell was empty (e.g. D_f of a single particle).
    pub skipped_empty: usize,
    /// Fewer particles than --min-particles.
    pub skipped_small: usize,
    /// Not the last `t_s` (with --final-only).
    pub skipped_earlier_time: usize,
    /// D_f, C or S not positive: outside the log forms' domain, left out of all forms alike.
    pub skipped_out_of_domain: usize,
}

impl std::fmt::Display for RowCounts {
    /// `44 rows read, 0 used; left out: 40 below --min-particles, 4 with an empty cell` (only the
    /// reasons that left rows out).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} rows read, {} used", self.read, self.used)?;
        let reasons = [
            (self.skipped_small, "below --min-particles"),
            (self.skipped_empty, "with an empty cell"),
            (self.skipped_earlier_time, "before the last t_s"),
            (self.skipped_out_of_domain, "with D_f, C or S not positive"),
        ];
        let left: Vec<String> = reasons.iter().filter(|(n, _)| *n > 0).map(|(n, why)| format!("{n} {why}")).collect();
        if !left.is_empty() {
            write!(f, "; left out: {}", left.join(", "))?;
        }
        Ok(())
    }
}

/// The rows of an aggregates table, normalized and filtered.
#[derive(Debug, Clone, PartialEq)]
pub struct FitInput {
    pub observations: Vec<Observation>,
    pub normalization: Normalization,
    pub rows: RowCounts,
}

struct Columns {
    n_particles: usize,
    coordination_number: usize,
    fractal_dimension: usize,
    external_surface: usize,
    denominator: Option<usize>,
    t_s: Option<usize>,
}

/// Reads and normalizes `path`. Bad input (missing column, non-numeric or non-finite cell, bad
/// flag) is an [`Error::Input`] naming the file, line and column.
pub fn read_fit_input(path: &Path, args: &FitArgs) -> Result<FitInput> {
    let table = AggregatesTable::open(path)?;
    let mut rows = FitRowReader::new(path, args, &table.headers)?;
    table.for_each(|record| rows.push(record))?;
    Ok(rows.finish())
}

/// [`read_fit_input`] record by record, for a caller that reads the table once for several
/// purposes (`crate::simulation::report::read_trend_and_fit`).
pub struct FitRowReader<'a> {
    path: &'a Path,
    args: &'a FitArgs,
    normalization: Normalization,
    columns: Columns,
    /// (t_s, n_particles, observation) per complete row, filtered after the last time is known.
    complete: Vec<(Option<f64>, f64, Observation)>,
    rows: RowCounts,
}

impl<'a> FitRowReader<'a> {
    /// Errors: a missing column or a bad `--primary-radius`.
    pub fn new(path: &'a Path, args: &'a FitArgs, headers: &csv::StringRecord) -> Result<Self> {
        let find = |name: &str| headers.iter().position(|h| h == name);
        let require = |name: &str| {
            find(name).ok_or_else(|| {
                Error::input(
                    path,
                    format!(
                        "missing column '{name}' (need n_particles, coordination_number, fractal_dimension, \
                         external_surface and total_surface or primary_surface or --primary-radius)"
                    ),
                )
            })
        };
        let normalization = if find("primary_surface").is_some() {
            Normalization::PrimarySurfaceColumn
        } else if let Some(radius) = args.primary_radius {
            if !(radius.is_finite() && radius > 0.0) {
                return Err(Error::input(path, format!("--primary-radius {radius}: must be a positive length")));
            }
            Normalization::PrimaryRadius { radius, dim: args.dim }
        } else {
            Normalization::TotalSurface
        };
        let columns = Columns {
            n_particles: require("n_particles")?,
            coordination_number: require("coordination_number")?,
            fractal_dimension: require("fractal_dimension")?,
            external_surface: require("external_surface")?,
            denominator: match normalization {
                Normalization::PrimarySurfaceColumn => Some(require("primary_surface")?),
                Normalization::TotalSurface => Some(require("total_surface")?),
                Normalization::PrimaryRadius { .. } => None,
            },
            t_s: find("t_s"),
        };
        Ok(FitRowReader { path, args, normalization, columns, complete: Vec::new(), rows: RowCounts::default() })
    }

    /// Takes the next record. Errors: a present cell that is not a finite number.
    pub fn push(&mut self, record: &csv::StringRecord) -> Result<()> {
        let (path, columns, normalization) = (self.path, &self.columns, self.normalization);
        self.rows.read += 1;
        let line = record.position().map_or(self.rows.read + 1, |p| p.line() as usize);
        // None: empty cell. A present cell must be a finite number.
        let cell = |index: usize, name: &str| -> Result<Option<f64>> {
            let text = record.get(index).unwrap_or("");
            if text.is_empty() {
                return Ok(None);
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Some(v)),
                _ => Err(Error::input(path, format!("line {line}, column '{name}': '{text}' is not a finite number"))),
            }
        };
        let n = cell(columns.n_particles, "n_particles")?;
        let c = cell(columns.coordination_number, "coordination_number")?;
        let d = cell(columns.fractal_dimension, "fractal_dimension")?;
        let external = cell(columns.external_surface, "external_surface")?;
        let denominator = match (columns.denominator, normalization) {
            (Some(index), Normalization::PrimarySurfaceColumn) => cell(index, "primary_surface")?,
            (Some(index), _) => cell(index, "total_surface")?,
            (None, Normalization::PrimaryRadius { radius, dim }) => n.map(|n| {
                let one = match dim {
                    2 => 2.0 * std::f64::consts::PI * radius,
                    _ => 4.0 * std::f64::consts::PI * radius * radius,
                };
                n * one
            }),
            (None, _) => None,
        };
        let t = match columns.t_s {
            Some(index) => cell(index, "t_s")?,
            None => None,
        };
        let (Some(n), Some(c), Some(d), Some(external), Some(denominator)) = (n, c, d, external, denominator) else {
            self.rows.skipped_empty += 1;
            return Ok(());
        };
        if columns.t_s.is_some() && t.is_none() {
            self.rows.skipped_empty += 1;
            return Ok(());
        }
        let s = if denominator > 0.0 { external / denominator } else { f64::NAN };
        self.complete.push((
            t,
            n,
            Observation { fractal_dimension: d, coordination_number: c, normalized_external_surface: s },
        ));
        Ok(())
    }

    /// The rows normalized and filtered (`--final-only` needs the last time, known only here).
    pub fn finish(self) -> FitInput {
        let FitRowReader { args, normalization, complete, mut rows, .. } = self;
        let last_time = complete.iter().filter_map(|r| r.0).fold(f64::NEG_INFINITY, f64::max);
        let mut observations = Vec::with_capacity(complete.len());
        for (t, n, observation) in complete {
            if args.final_only && t.is_some_and(|t| t < last_time) {
                rows.skipped_earlier_time += 1;
            } else if n < args.min_particles as f64 {
                rows.skipped_small += 1;
            } else if !observation.in_every_domain() {
                rows.skipped_out_of_domain += 1;
            } else {
                observations.push(observation);
            }
        }
        rows.used = observations.len();
        FitInput { observations, normalization, rows }
    }
}

/// FIT.json.
#[derive(Debug, Serialize)]
pub struct FitReport {
    pub input: String,
    pub response: &'static str,
    pub normalization: Normalization,
    pub normalization_description: &'static str,
    pub predictors: [&'static str; 2],
    pub rows: RowCounts,
    pub min_particles: u64,
    pub final_only: bool,
    /// Name of the form with the smallest AIC.
    pub best_model: &'static str,
    pub models: Vec<ModelFit>,
    /// The linear form with a threshold in C and, separately, in D_f (absent with under 10 rows).
    pub threshold_scans: Vec<HingeFit>,
}

/// The fit of `args.aggregates` as FIT.json holds it, with the observations used and the
/// best form (for plots). Errors: bad input, or too few usable rows ([`Error::Input`]).
pub fn fit_report(args: &FitArgs) -> Result<(FitReport, Vec<Observation>, ModelFit)> {
    fit_input_report(args, read_fit_input(&args.aggregates, args)?)
}

/// [`fit_report`] of `input`, already read from `args.aggregates` by [`read_fit_input`].
pub fn fit_input_report(args: &FitArgs, input: FitInput) -> Result<(FitReport, Vec<Observation>, ModelFit)> {
    let path = args.aggregates.as_path();
    // Rows that reach the solver are valid; a fit failure is still the input's (too few rows, collinear).
    let models = fit_all(&input.observations).map_err(|e| match e {
        Error::Input(m) => Error::input(path, format!("{m} ({})", input.rows)),
        other => other,
    })?;
    let best = best_fit(&models).ok_or_else(|| Error::Runtime("no model was fitted".to_string()))?.clone();
    let report = FitReport {
        input: path.display().to_string(),
        response: "S = normalized external surface",
        normalization: input.normalization,
        normalization_description: input.normalization.description(),
        predictors: ["fractal_dimension (D_f)", "coordination_number (C)"],
        rows: input.rows,
        min_particles: args.min_particles,
        final_only: args.final_only,
        best_model: best.form.name(),
        models: models.clone(),
        threshold_scans: [Predictor::CoordinationNumber, Predictor::FractalDimension]
            .iter()
            .filter_map(|&p| fit_hinge(p, &input.observations).ok())
            .collect(),
    };
    Ok((report, input.observations, best))
}

/// The figures [`plot_fit`] writes, each as NAME.png and NAME.svg.
pub const FIT_PLOTS: [&str; 3] = ["fit_vs_data", "external_vs_coordination", "external_vs_fractal_dimension"];

/// The files [`plot_fit`] writes in `dir`.
pub fn fit_plot_files(dir: &Path) -> Vec<PathBuf> {
    FIT_PLOTS.iter().flat_map(|name| ["png", "svg"].map(|ext| dir.join(format!("{name}.{ext}")))).collect()
}

/// [`FIT_PLOTS`] in `dir`: `fit_vs_data`, `external_vs_coordination` and `external_vs_fractal_dimension`.
/// The one-predictor curves hold the other predictor at its mean over the rows used.
pub fn plot_fit(dir: &Path, observations: &[Observation], best: &ModelFit) -> Result<()> {
    plot_fit_vs_data(dir, observations, best)?;
    let s: Vec<f64> = observations.iter().map(|o| o.normalized_external_surface).collect();
    let d: Vec<f64> = observations.iter().map(|o| o.fractal_dimension).collect();
    let c: Vec<f64> = observations.iter().map(|o| o.coordination_number).collect();
    let structure = [
        StructurePlot { x: &c, s: &s, data: "aggregates", bins: &[] },
        StructurePlot { x: &d, s: &s, data: "aggregates", bins: &[] },
    ];
    plot_against_structure(dir, &structure, Some((observations, best)))?;
    Ok(())
}

/// `fit_vs_data`: the best form's prediction against the measured S, with the identity line.
pub fn plot_fit_vs_data(dir: &Path, observations: &[Observation], best: &ModelFit) -> Result<PlotFiles> {
    let s: Vec<f64> = observations.iter().map(|o| o.normalized_external_surface).collect();
    let predicted: Vec<f64> =
        observations.iter().map(|o| best.predict(o.fractal_dimension, o.coordination_number)).collect();
    let all: Vec<f64> = s.iter().chain(&predicted).copied().collect();
    let identity = span(&all);
    let best_label = format!("{} fit", best.form.name());
    scatter_with_fit(
        dir,
        FIT_PLOTS[0],
        ScatterLabels { title: "Fit against data", x: "S measured", y: "S predicted", data: best_label.as_str() },
        &s,
        &predicted,
        Some(FitCurve { label: "S predicted = S measured", x: &identity, y: &identity }),
    )
}

/// 101 values evenly from the smallest to the largest of `v`.
fn span(v: &[f64]) -> Vec<f64> {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (0..=100).map(|k| lo + (hi - lo) * k as f64 / 100.0).collect()
}

/// The rows of one surface-against-structure plot: predictor values `x`, their S, the name of
/// the rows, and binned means of S with their intervals (none: no means drawn).
#[derive(Debug, Clone, Copy)]
pub struct StructurePlot<'a> {
    pub x: &'a [f64],
    pub s: &'a [f64],
    pub data: &'a str,
    pub bins: &'a [MeanBin],
}

/// The two structure plots of `columns` (S against C, S against D_f) with `trend`'s binned
/// means; `data` names their rows.
pub fn structure_plots<'a>(
    columns: &'a crate::simulation::trend::TrendColumns,
    trend: &'a crate::simulation::trend::RunTrend,
    data: [&'a str; 2],
) -> [StructurePlot<'a>; 2] {
    [
        StructurePlot { x: &columns.c, s: &columns.s, data: data[0], bins: &trend.coordination_number.bins },
        StructurePlot { x: &columns.d, s: &columns.s_d, data: data[1], bins: &trend.fractal_dimension.bins },
    ]
}

/// `external_vs_coordination` (from `plots[0]`) and `external_vs_fractal_dimension` (from
/// `plots[1]`): S against C and D_f as points, the binned means with their 95 % intervals, and
/// with `fit` the best form over its observations with the other predictor at its mean. A plot
/// without rows is not drawn. Returns the files written.
pub fn plot_against_structure(
    dir: &Path,
    plots: &[StructurePlot<'_>; 2],
    fit: Option<(&[Observation], &ModelFit)>,
) -> Result<Vec<PlotFiles>> {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let titles = [
        ("External surface against coordination number", "coordination number C", Predictor::CoordinationNumber),
        ("External surface against fractal dimension", "fractal dimension D_f", Predictor::FractalDimension),
    ];
    let mut written = Vec::new();
    for (k, (plot, (title, x_label, predictor))) in plots.iter().zip(titles).enumerate() {
        if plot.x.is_empty() {
            continue;
        }
        let grid = span(plot.x);
        let (curve_s, curve_label) = match fit {
            Some((observations, best)) => {
                let c_mean = mean(&observations.iter().map(|o| o.coordination_number).collect::<Vec<f64>>());
                let d_mean = mean(&observations.iter().map(|o| o.fractal_dimension).collect::<Vec<f64>>());
                match predictor {
                    Predictor::CoordinationNumber => (
                        grid.iter().map(|&c| best.predict(d_mean, c)).collect::<Vec<f64>>(),
                        format!("{} fit at mean D_f = {d_mean:.3}", best.form.name()),
                    ),
                    Predictor::FractalDimension => (
                        grid.iter().map(|&d| best.predict(d, c_mean)).collect(),
                        format!("{} fit at mean C = {c_mean:.3}", best.form.name()),
                    ),
                }
            }
            None => (Vec::new(), String::new()),
        };
        let curve = fit.map(|_| FitCurve { label: curve_label.as_str(), x: &grid, y: &curve_s });
        let bx: Vec<f64> = plot.bins.iter().map(|b| b.x_mean).collect();
        let by: Vec<f64> = plot.bins.iter().map(|b| b.s_mean).collect();
        let lo: Vec<f64> = plot.bins.iter().map(|b| b.s_ci_low).collect();
        let hi: Vec<f64> = plot.bins.iter().map(|b| b.s_ci_high).collect();
        let means = (!plot.bins.is_empty()).then_some(BinnedMeans {
            label: "binned mean, 95 % CI (t)",
            x: &bx,
            y: &by,
            low: &lo,
            high: &hi,
        });
        written.push(scatter_with_fit_and_means(
            dir,
            FIT_PLOTS[k + 1],
            ScatterLabels { title, x: x_label, y: "S = external / primary surface", data: plot.data },
            plot.x,
            plot.s,
            curve,
            means,
        )?);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::RowCounts;

    #[test]
    fn row_counts_read_as_a_sentence_naming_only_the_reasons_that_left_rows_out() {
        let rows = RowCounts { read: 44, used: 0, skipped_small: 40, skipped_empty: 4, ..Default::default() };
        assert_eq!(rows.to_string(), "44 rows read, 0 used; left out: 40 below --min-particles, 4 with an empty cell");
        assert_eq!(RowCounts { read: 3, used: 3, ..Default::default() }.to_string(), "3 rows read, 3 used");
    }
}
