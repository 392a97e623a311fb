//! The figures a run draws at its end, in `DIR/plots/`: aggregate count against time with the
//! Smoluchowski/Fuchs curves, surface fractions against time, and the largest final aggregates
//! with their external boundary and closed pores.

use std::path::Path;

use crate::analysis::aggregates::Aggregate;
use crate::plots::surface_picture::{self, Traced};
use crate::analysis::surface::section;
use crate::analysis::surface::trace2d::surface_2d;
use crate::error::Result;
use crate::plots::figure::{Axis, Figure, PlotFiles, Series};
use crate::geom::Dim;

/// A model curve of the cluster count, with the label saying what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct CountCurve {
    pub label: String,
    pub t_s: Vec<f64>,
    pub count: Vec<f64>,
}

/// Aggregate count (points) and model curves (lines) against time, log count axis.
/// Writes `dir/aggregate_count.{png,svg}`.
pub fn aggregate_count(dir: &Path, t_s: &[f64], counts: &[f64], curves: &[CountCurve]) -> Result<PlotFiles> {
    let mut figure = Figure::new("Aggregate count", Axis::linear("time t (s)"), Axis::log("number of aggregates N"))
        .with(Series::points("simulation", t_s, counts));
    for c in curves {
        figure = figure.with(Series::line(c.label.clone(), &c.t_s, &c.count));
    }
    figure.size = (900, 600);
    figure.write(dir, "aggregate_count")
}

/// External, closed-pore and total (r_p = 0) surface as fractions of the primary particles'
/// surface against time. Writes `dir/surface_fractions.{png,svg}`.
pub fn surface_fractions(
    dir: &Path,
    t_s: &[f64],
    external: &[f64],
    closed: &[f64],
    total: &[f64],
    measure: &str,
) -> Result<PlotFiles> {
    Figure::new(
        format!("Surface ({measure}) as a fraction of the primary particles'"),
        Axis::linear("time t (s)"),
        Axis::linear("fraction of the primary particles' surface"),
    )
    .with(Series::points("external (Go-chess)", t_s, external))
    .with(Series::points("closed pores", t_s, closed))
    .with(Series::points("total (r_p = 0)", t_s, total))
    .write(dir, "surface_fractions")
}

/// The `count` largest aggregates, each drawn to scale with its external boundary (red) and
/// closed pores (blue, shaded): 2D traces in planar runs, the projection along z in 3D
/// (a microscope's view; pores of a projection are those of the shadow). Writes
/// `dir/largest_aggregate_K.{png,svg}`, K = 1 for the largest. Returns the files written.
pub fn largest_aggregates(
    dir: &Path,
    dim: Dim,
    aggregates: &[Aggregate],
    probe_radius: f64,
    count: usize,
) -> Result<Vec<PlotFiles>> {
    std::fs::create_dir_all(dir).map_err(|e| crate::error::Error::io(dir, e))?;
    let mut order: Vec<&Aggregate> = aggregates.iter().collect();
    order.sort_by(|a, b| b.len().cmp(&a.len()).then(a.label.cmp(&b.label)));
    let mut written = Vec::new();
    for (k, a) in order.into_iter().take(count).enumerate() {
        let (centres, radii): (Vec<[f64; 2]>, Vec<f64>) = match dim {
            Dim::Two => (a.positions.iter().map(|p| [p.x, p.y]).collect(), a.radii.clone()),
            Dim::Three => {
                let c3: Vec<[f64; 3]> = a.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
                let s = section::project(&c3, &a.radii, section::Axis::Z);
                (s.centres, s.radii)
            }
        };
        let surface = surface_2d(&centres, &radii, probe_radius);
        let items = [Traced { centres: &centres, radii: &radii, surface: &surface }];
        let files = PlotFiles {
            png: dir.join(format!("largest_aggregate_{}.png", k + 1)),
            svg: dir.join(format!("largest_aggregate_{}.svg", k + 1)),
        };
        surface_picture::write_png(&files.png, &items)?;
        surface_picture::write_svg(&files.svg, &items)?;
        written.push(files);
    }
    Ok(written)
}
