//! The figures of a flocculation run and of the reference study (Peng et al., Powder Technology
//! 2014): aggregation kinetics over time and external surface against structure.

use std::path::Path;

use crate::error::Result;
use crate::plots::figure::{Axis, Figure, PlotFiles, Scale, Series};

/// Aggregate count over time, as points, with an optional model curve `(t_s, N)` as a line
/// (e.g. the Smoluchowski/Fuchs prediction N(t) = N0 / (1 + t/tau), see [`smoluchowski_count`]).
/// `scale` applies to both axes; on log axes t = 0 is left out. Writes `dir/aggregate_count.{png,svg}`.
pub fn aggregate_count_vs_time(
    dir: &Path,
    t_s: &[f64],
    n_aggregates: &[usize],
    prediction: Option<(&[f64], &[f64])>,
    scale: Scale,
) -> Result<PlotFiles> {
    let counts: Vec<f64> = n_aggregates.iter().map(|&n| n as f64).collect();
    let axis = |label: &str| Axis { label: label.to_string(), scale };
    let mut figure = Figure::new("Aggregate count", axis("time t (s)"), axis("number of aggregates N"))
        .with(Series::points("simulation", t_s, &counts));
    if let Some((t, n)) = prediction {
        figure = figure.with(Series::line("Smoluchowski/Fuchs N0/(1+t/tau)", t, n));
    }
    figure.write(dir, "aggregate_count")
}

/// N(t) = N0 / (1 + t/tau) at each `t_s`: the total particle-cluster count of Smoluchowski's
/// constant-kernel coagulation, tau = 2 / (K N0/V) (Smoluchowski 1917; Fuchs's stability ratio
/// W enters through tau = W tau_fast).
pub fn smoluchowski_count(n0: f64, tau_s: f64, t_s: &[f64]) -> Vec<f64> {
    t_s.iter().map(|t| n0 / (1.0 + t / tau_s)).collect()
}

/// External surface as a fraction of the primary particles' surface, over time.
/// Writes `dir/external_fraction.{png,svg}`.
pub fn external_fraction_vs_time(dir: &Path, t_s: &[f64], fraction: &[f64]) -> Result<PlotFiles> {
    Figure::new("External surface fraction", Axis::linear("time t (s)"), Axis::linear("external / primary surface"))
        .with(Series::points("simulation", t_s, fraction))
        .write(dir, "external_fraction")
}

/// Titles of a scatter plot and the name of its data series.
#[derive(Debug, Clone, Copy)]
pub struct ScatterLabels<'a> {
    pub title: &'a str,
    pub x: &'a str,
    pub y: &'a str,
    pub data: &'a str,
}

/// A model curve drawn over a scatter plot.
#[derive(Debug, Clone, Copy)]
pub struct FitCurve<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// Fraction of a scatter plot's height kept free of data for its legend.
const LEGEND_ROOM: f64 = 0.2;

/// Means of the data in bins, each with its interval, drawn over a scatter plot.
#[derive(Debug, Clone, Copy)]
pub struct BinnedMeans<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub low: &'a [f64],
    pub high: &'a [f64],
}

/// Data as points with an optional fitted curve as a line, linear axes: external surface against
/// coordination number or fractal dimension (the reference study's figures), or a fit's
/// prediction against the data (with the identity line as the curve). Writes `dir/name.{png,svg}`.
pub fn scatter_with_fit(
    dir: &Path,
    name: &str,
    labels: ScatterLabels<'_>,
    x: &[f64],
    y: &[f64],
    fit_curve: Option<FitCurve<'_>>,
) -> Result<PlotFiles> {
    scatter_with_fit_and_means(dir, name, labels, x, y, fit_curve, None)
}

/// [`scatter_with_fit`] with binned means and their intervals drawn over the points.
pub fn scatter_with_fit_and_means(
    dir: &Path,
    name: &str,
    labels: ScatterLabels<'_>,
    x: &[f64],
    y: &[f64],
    fit_curve: Option<FitCurve<'_>>,
    means: Option<BinnedMeans<'_>>,
) -> Result<PlotFiles> {
    // The legend's three rows sit above the data, not over it.
    let mut figure = Figure::new(labels.title, Axis::linear(labels.x), Axis::linear(labels.y))
        .with(Series::points(labels.data, x, y))
        .with_legend_room(LEGEND_ROOM);
    if let Some(curve) = fit_curve {
        figure = figure.with(Series::line(curve.label, curve.x, curve.y));
    }
    if let Some(m) = means {
        figure = figure.with(Series::means_with_intervals(m.label, m.x, m.y, m.low, m.high));
    }
    figure.write(dir, name)
}
