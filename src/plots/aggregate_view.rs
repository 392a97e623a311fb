//! A planar aggregate drawn to scale: its particles as discs, its external boundary and the
//! boundaries of its closed pores as closed polylines (from the Go-chess trace), equal axes.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::Result;
use crate::plots::render::{Drawing, PlotFiles, drawing_failure, write_png_and_svg};

/// What to draw, in one length unit (named in `length_unit`). Boundaries are closed loops of
/// points; the last point joins the first.
#[derive(Debug, Clone, Copy)]
pub struct AggregateView<'a> {
    pub title: &'a str,
    pub length_unit: &'a str,
    pub centres: &'a [(f64, f64)],
    pub radii: &'a [f64],
    pub external_boundary: &'a [Vec<(f64, f64)>],
    pub pore_boundaries: &'a [Vec<(f64, f64)>],
}

/// Side of the (about square) plotting area, pixels; the image adds the label areas and caption.
const PLOT_SIDE: u32 = 640;
const MARGIN: u32 = 16;
const X_LABEL_AREA: u32 = 50;
const Y_LABEL_AREA: u32 = 80;
const CAPTION: u32 = 40;
/// Vertices of the polygon standing for a disc: chord error r (1 - cos(pi/64)) ~ 0.1 % of r.
const DISC_VERTICES: usize = 64;

const PARTICLE_FILL: RGBColor = RGBColor(150, 170, 200);
const PARTICLE_EDGE: RGBColor = RGBColor(60, 80, 110);
const EXTERNAL: RGBColor = RGBColor(213, 94, 0);
/// Closed pores, in every picture of an aggregate (also the ring of [`crate::plots::shaded_view`]).
pub(crate) const PORE: RGBColor = RGBColor(0, 114, 178);

/// Draws `view` into `dir/name.png` and `dir/name.svg`. In SVG each particle is one `<polygon>`.
pub fn draw_aggregate(dir: &std::path::Path, name: &str, view: &AggregateView<'_>) -> Result<PlotFiles> {
    write_png_and_svg(view, dir, name)
}

impl AggregateView<'_> {
    /// A square region holding every disc and boundary point, with a 5 % margin, so that equal
    /// data lengths are equal pixel lengths on the square plotting area.
    fn square_region(&self) -> ((f64, f64), (f64, f64)) {
        let mut lo = (f64::INFINITY, f64::INFINITY);
        let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut include = |x: f64, y: f64, r: f64| {
            if x.is_finite() && y.is_finite() && r.is_finite() {
                lo = (lo.0.min(x - r), lo.1.min(y - r));
                hi = (hi.0.max(x + r), hi.1.max(y + r));
            }
        };
        for (c, r) in self.centres.iter().zip(self.radii) {
            include(c.0, c.1, *r);
        }
        for p in self.external_boundary.iter().chain(self.pore_boundaries).flatten() {
            include(p.0, p.1, 0.0);
        }
        if lo.0 > hi.0 {
            return ((0.0, 1.0), (0.0, 1.0));
        }
        let side = (hi.0 - lo.0).max(hi.1 - lo.1).max(f64::MIN_POSITIVE) * 1.05;
        let mid = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
        ((mid.0 - 0.5 * side, mid.0 + 0.5 * side), (mid.1 - 0.5 * side, mid.1 + 0.5 * side))
    }
}

impl Drawing for AggregateView<'_> {
    fn title(&self) -> &str {
        self.title
    }

    fn size(&self) -> (u32, u32) {
        (PLOT_SIDE + Y_LABEL_AREA + 2 * MARGIN, PLOT_SIDE + X_LABEL_AREA + CAPTION + 2 * MARGIN)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| drawing_failure(self.title, e);
        root.fill(&WHITE).map_err(fail)?;
        let area = root.margin(8, 0, 0, 0).titled(self.title, ("sans-serif", 24)).map_err(fail)?;
        // The plotting area left after caption, margins and label areas; the square region is
        // widened along its longer side so one data unit is the same number of pixels both ways.
        let (w, h) = area.dim_in_pixel();
        let plot_w = f64::from(w.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1));
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1));
        let ((x0, x1), (y0, y1)) = self.square_region();
        let (x0, x1, y0, y1) = if plot_w >= plot_h {
            let half = 0.5 * (x1 - x0) * plot_w / plot_h;
            let mid = 0.5 * (x0 + x1);
            (mid - half, mid + half, y0, y1)
        } else {
            let half = 0.5 * (y1 - y0) * plot_h / plot_w;
            let mid = 0.5 * (y0 + y1);
            (x0, x1, mid - half, mid + half)
        };
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(fail)?;
        let x_desc = format!("x ({})", self.length_unit);
        let y_desc = format!("y ({})", self.length_unit);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .axis_desc_style(("sans-serif", 18))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(fail)?;
        let disc = |&(cx, cy): &(f64, f64), r: f64| -> Vec<(f64, f64)> {
            (0..DISC_VERTICES)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / DISC_VERTICES as f64;
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect()
        };
        let particles: Vec<Vec<(f64, f64)>> = self
            .centres
            .iter()
            .zip(self.radii)
            .filter(|(c, r)| c.0.is_finite() && c.1.is_finite() && r.is_finite() && **r > 0.0)
            .map(|(c, &r)| disc(c, r))
            .collect();
        chart.draw_series(particles.iter().map(|d| Polygon::new(d.clone(), PARTICLE_FILL.filled()))).map_err(fail)?;
        // Outlines keep touching particles apart to the eye.
        chart
            .draw_series(particles.iter().map(|d| {
                let mut ring = d.clone();
                ring.push(d[0]);
                PathElement::new(ring, PARTICLE_EDGE.stroke_width(1))
            }))
            .map_err(fail)?;
        let closed = |loop_points: &Vec<(f64, f64)>| {
            let mut points = loop_points.clone();
            if let Some(&first) = points.first() {
                points.push(first);
            }
            points
        };
        let boundaries =
            |chart: &mut ChartContext<'_, DB, _>, loops: &[Vec<(f64, f64)>], color: RGBColor, label: &str| {
                if loops.is_empty() {
                    return Ok(());
                }
                chart
                    .draw_series(loops.iter().map(|l| PathElement::new(closed(l), color.stroke_width(2))))
                    .map_err(fail)?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                Ok(())
            };
        boundaries(&mut chart, self.external_boundary, EXTERNAL, "external boundary")?;
        boundaries(&mut chart, self.pore_boundaries, PORE, "closed pores")?;
        if !self.external_boundary.is_empty() || !self.pore_boundaries.is_empty() {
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
