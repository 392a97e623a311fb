//! A plot described as plain data ([`Figure`] of [`Series`]) and rendered with plotters to PNG and
//! SVG alike, so a new plot is a few lines of data, not a new drawing routine.

use std::path::Path;

use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::error::{Error, Result};
pub use crate::plots::render::PlotFiles;
use crate::plots::render::{self, Drawing};

/// How an axis maps values to length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// Base 10; points with a value <= 0 on this axis are left out of the plot.
    Log,
}

/// An axis: its label (with the unit) and scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
}

impl Axis {
    pub fn linear(label: impl Into<String>) -> Self {
        Self { label: label.into(), scale: Scale::Linear }
    }

    pub fn log(label: impl Into<String>) -> Self {
        Self { label: label.into(), scale: Scale::Log }
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// One filled circle per point (measured data). In SVG each is one `<circle>` element.
    Points,
    /// A polyline through the points in order (model curves, predictions).
    Line,
    /// Means (larger filled circles, one `<circle>` each in SVG) with vertical interval bars
    /// and whiskers from [`Series::intervals`].
    MeansWithIntervals,
}

/// One set of (x, y) values with its legend label.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    /// [`Mark::MeansWithIntervals`] only: (low, high) of each point's interval in y.
    pub intervals: Vec<(f64, f64)>,
}

impl Series {
    /// A data series drawn as points, from paired slices (the shorter length wins).
    pub fn points(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Self {
            label: label.into(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            mark: Mark::Points,
            intervals: Vec::new(),
        }
    }

    /// A curve drawn as a line, from paired slices.
    pub fn line(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Self {
            label: label.into(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            mark: Mark::Line,
            intervals: Vec::new(),
        }
    }

    /// Means at (x, y) with intervals [low, high] in y (binned means with confidence intervals),
    /// from paired slices (the shortest length wins).
    pub fn means_with_intervals(label: impl Into<String>, x: &[f64], y: &[f64], low: &[f64], high: &[f64]) -> Self {
        let n = x.len().min(y.len()).min(low.len()).min(high.len());
        Self {
            label: label.into(),
            points: (0..n).map(|k| (x[k], y[k])).collect(),
            mark: Mark::MeansWithIntervals,
            intervals: (0..n).map(|k| (low[k], high[k])).collect(),
        }
    }
}

/// A complete 2D chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    /// Image size in pixels (PNG) or user units (SVG).
    pub size: (u32, u32),
    /// Fraction of the plot's height kept free of data at the top, for the legend (0: none).
    pub legend_room: f64,
}

/// Colour-blind-safe palette (Wong, Nature Methods 8, 441 (2011)), black first for data.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
];

const MARKER_RADIUS: i32 = 3;
/// Radius of a mean's marker and half-width of its interval's whiskers, pixels.
const MEAN_RADIUS: i32 = 5;
const WHISKER: i32 = 6;

impl Figure {
    /// An empty figure of the default size, 800 x 600.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self { title: title.into(), x, y, series: Vec::new(), size: (800, 600), legend_room: 0.0 }
    }

    /// The figure with the top `fraction` (below 1) of its plot height kept free for the legend.
    pub fn with_legend_room(mut self, fraction: f64) -> Self {
        self.legend_room = fraction.clamp(0.0, 0.9);
        self
    }

    /// The figure with `series` added on top of the earlier ones.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The points of `series` that can be drawn: finite, and positive on log axes (for means,
    /// their interval's ends too).
    fn drawable(&self, series: &Series) -> Vec<(f64, f64)> {
        self.drawable_with_intervals(series).into_iter().map(|(p, _)| p).collect()
    }

    /// [`Figure::drawable`] with each point's interval ((y, y) for points without one).
    fn drawable_with_intervals(&self, series: &Series) -> Vec<((f64, f64), (f64, f64))> {
        let fits = |v: f64, scale: Scale| v.is_finite() && (scale == Scale::Linear || v > 0.0);
        series
            .points
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| ((x, y), series.intervals.get(k).copied().unwrap_or((y, y))))
            .filter(|&((x, y), (lo, hi))| {
                fits(x, self.x.scale) && [y, lo, hi].iter().all(|&v| fits(v, self.y.scale))
            })
            .collect()
    }

    /// Number of point markers the figure draws (data points plus one legend marker per labelled
    /// point series): what an SVG reader counts as `<circle>` elements.
    pub fn marker_count(&self) -> usize {
        self.series
            .iter()
            .filter(|s| s.mark != Mark::Line)
            .map(|s| self.drawable(s).len() + usize::from(!s.label.is_empty()))
            .sum()
    }

    /// The SVG document.
    pub fn render_svg(&self) -> Result<String> {
        render::render_svg(self)
    }

    /// The PNG file's bytes (8-bit RGB).
    pub fn render_png(&self) -> Result<Vec<u8>> {
        render::render_png(self)
    }

    /// Writes `dir/name.png` and `dir/name.svg`, each atomically; creates `dir` if needed.
    pub fn write(&self, dir: &Path, name: &str) -> Result<PlotFiles> {
        render::write_png_and_svg(self, dir, name)
    }

    fn failure(&self, e: impl std::fmt::Display) -> Error {
        render::drawing_failure(&self.title, e)
    }

    /// The axis range covering every drawable value, padded so markers are not cut at the frame.
    fn range(&self, scale: Scale, values: impl Iterator<Item = f64>) -> (f64, f64) {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        match scale {
            Scale::Linear => {
                if lo > hi {
                    return (0.0, 1.0);
                }
                let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
                (lo - pad, hi + pad)
            }
            Scale::Log => {
                if lo > hi {
                    return (1.0, 10.0);
                }
                // 5 % of the decades spanned, at least a tenth of a decade either side.
                let decades = (hi / lo).log10();
                let pad = 10f64.powf((0.05 * decades).max(0.1));
                (lo / pad, hi * pad)
            }
        }
    }

    fn draw_figure<DB: DrawingBackend>(&self, root: &DrawingArea<DB, plotters::coord::Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(|e| self.failure(e))?;
        let drawable: Vec<Vec<(f64, f64)>> = self.series.iter().map(|s| self.drawable(s)).collect();
        let (x0, x1) = self.range(self.x.scale, drawable.iter().flatten().map(|p| p.0));
        // The y range holds the intervals' ends as well as the points.
        let interval_ends: Vec<f64> =
            self.series.iter().flat_map(|s| self.drawable_with_intervals(s)).flat_map(|(_, (lo, hi))| [lo, hi]).collect();
        let (y0, mut y1) = self.range(self.y.scale, drawable.iter().flatten().map(|p| p.1).chain(interval_ends));
        if self.legend_room > 0.0 {
            let keep = 1.0 - self.legend_room;
            y1 = match self.y.scale {
                Scale::Linear => y0 + (y1 - y0) / keep,
                Scale::Log => y0 * (y1 / y0).powf(1.0 / keep),
            };
        }
        match (self.x.scale, self.y.scale) {
            (Scale::Linear, Scale::Linear) => self.draw_on(root, &drawable, x0..x1, y0..y1),
            (Scale::Log, Scale::Linear) => self.draw_on(root, &drawable, log_axis(x0, x1), y0..y1),
            (Scale::Linear, Scale::Log) => self.draw_on(root, &drawable, x0..x1, log_axis(y0, y1)),
            (Scale::Log, Scale::Log) => self.draw_on(root, &drawable, log_axis(x0, x1), log_axis(y0, y1)),
        }
    }

    fn draw_on<DB, X, Y>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        drawable: &[Vec<(f64, f64)>],
        x_range: X,
        y_range: Y,
    ) -> Result<()>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| self.failure(e);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x_range, y_range)
            .map_err(fail)?;
        let tick = |v: &f64| format_tick(*v);
        chart
            .configure_mesh()
            .x_desc(self.x.label.as_str())
            .y_desc(self.y.label.as_str())
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .axis_desc_style(("sans-serif", 18))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(fail)?;
        let mut any_label = false;
        // Lines first, so that curves never hide the data points drawn over them.
        let mut order: Vec<usize> = (0..self.series.len()).collect();
        order.sort_by_key(|&k| match self.series[k].mark {
            Mark::Line => 0,
            Mark::Points => 1,
            Mark::MeansWithIntervals => 2,
        });
        for k in order {
            let (series, points) = (&self.series[k], &drawable[k]);
            let color = PALETTE[k % PALETTE.len()];
            let annotation = match series.mark {
                Mark::Points => chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, MARKER_RADIUS, color.filled())))
                    .map_err(fail)?,
                Mark::Line => chart
                    .draw_series(std::iter::once(PathElement::new(points.clone(), color.stroke_width(2))))
                    .map_err(fail)?,
                Mark::MeansWithIntervals => {
                    let with = self.drawable_with_intervals(series);
                    let style = color.stroke_width(2);
                    chart
                        .draw_series(with.iter().map(|&((x, _), (lo, hi))| PathElement::new(vec![(x, lo), (x, hi)], style)))
                        .map_err(fail)?;
                    let whisker = |at: (f64, f64)| {
                        EmptyElement::at(at) + PathElement::new(vec![(-WHISKER, 0), (WHISKER, 0)], style)
                    };
                    chart
                        .draw_series(with.iter().flat_map(|&((x, _), (lo, hi))| [whisker((x, lo)), whisker((x, hi))]))
                        .map_err(fail)?;
                    chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, MEAN_RADIUS, color.filled())))
                        .map_err(fail)?
                }
            };
            if !series.label.is_empty() {
                any_label = true;
                annotation.label(series.label.as_str());
                match series.mark {
                    Mark::Points => {
                        annotation.legend(move |(x, y)| Circle::new((x + 10, y), MARKER_RADIUS, color.filled()))
                    }
                    Mark::MeansWithIntervals => annotation.legend(move |(x, y)| {
                        EmptyElement::at((x + 10, y))
                            + Circle::new((0, 0), MEAN_RADIUS, color.filled())
                            + PathElement::new(vec![(0, -8), (0, 8)], color.stroke_width(2))
                    }),
                    Mark::Line => annotation
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))),
                };
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(fail)?;
        }
        Ok(())
    }
}

impl Drawing for Figure {
    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, plotters::coord::Shift>) -> Result<()> {
        self.draw_figure(root)
    }
}

/// Ticks of a base-10 log axis from `lo` to `hi` (both > 0): `labelled` carry a label and a
/// grid line, `unlabelled` only a light grid line.
#[derive(Debug, Clone, PartialEq)]
pub struct LogTicks {
    pub labelled: Vec<f64>,
    pub unlabelled: Vec<f64>,
}

/// Powers of ten inside [lo, hi] labelled where at least three fall inside; else 1, 2 and 5
/// times them (at least three), else every 1..9 times them, else every 1.0..9.9 times them (for
/// ranges under a decade); the 1..9 multiples not labelled get a light grid line. Each value is built as
/// an integer mantissa times a power of ten, so none is met twice: plotters' own log key points
/// add 9 x 10^k + 10^k = 10^(k+1) as a light point beside the bold 10^(k+1), which drew the label
/// 100 twice on a band of crowded grid lines (issue 16).
pub fn log_ticks(lo: f64, hi: f64) -> LogTicks {
    let mut ticks = LogTicks { labelled: Vec::new(), unlabelled: Vec::new() };
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return ticks;
    }
    let (k0, k1) = (lo.log10().floor() as i32 - 1, hi.log10().ceil() as i32);
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    // Mantissas m in [1, 10) written as m_int / 10^digits.
    let values = |mantissas: &[u32], digits: i32| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |&m| decimal(m, k - digits)))
            .filter(|&v| inside(v))
            .collect()
    };
    let ones: Vec<u32> = (1..=9).collect();
    let tenths: Vec<u32> = (10..=99).collect();
    let unlabelled = values(&ones, 0);
    ticks.labelled = [values(&[1], 0), values(&[1, 2, 5], 0), unlabelled.clone(), values(&tenths, 1)]
        .into_iter()
        .enumerate()
        .find(|(level, v)| v.len() >= if *level < 2 { 3 } else { 2 })
        .map(|(_, v)| v)
        .unwrap_or_default();
    ticks.unlabelled = unlabelled.into_iter().filter(|v| !ticks.labelled.contains(v)).collect();
    ticks
}

/// m 10^e, correctly rounded (a multiply or a divide by an exact power of ten), so that the same
/// number built from two mantissas is the same f64.
fn decimal(m: u32, e: i32) -> f64 {
    if e >= 0 { f64::from(m) * 10f64.powi(e) } else { f64::from(m) / 10f64.powi(-e) }
}

/// The labels [`log_ticks`] draws, as the figure formats them.
pub fn log_tick_labels(lo: f64, hi: f64) -> Vec<String> {
    log_ticks(lo, hi).labelled.iter().map(|&v| format_tick(v)).collect()
}

/// A log axis from `lo` to `hi` with the ticks of [`log_ticks`].
fn log_axis(lo: f64, hi: f64) -> WithKeyPoints<LogCoord<f64>> {
    let ticks = log_ticks(lo, hi);
    (lo..hi).log_scale().with_key_points(ticks.labelled).with_light_points(ticks.unlabelled)
}

/// Tick labels short enough for the label area: plain decimals for moderate magnitudes,
/// scientific notation for very large or small ones.
fn format_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.2e}")
    }
}
