//! A 3D aggregate drawn as shaded spheres from three view directions (along z, y and x), each
//! sphere coloured by its external fraction ([`colour_scale`]) and ringed in blue where it faces a
//! closed pore. Painter's algorithm: spheres are drawn farthest first, so nearer ones cover them.
//! Each sphere is a disc shaded by concentric discs shifted towards the light (a Lambert falloff
//! to the rim, a small specular spot), then outlined; in SVG every disc is one `<circle>`.
//!
//! Planar runs keep their exact 2D traces ([`crate::plots::surface_picture`]).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::Result;
use crate::plots::aggregate_view::PORE;
use crate::plots::colour_scale::{STOPS, external_fraction_colour};
use crate::plots::render::{Drawing, PlotFiles, drawing_failure, write_png_and_svg};
use crate::plots::report_page::ViewedAggregate;

/// One aggregate to draw: centres and radii in one length unit, per-sphere external fraction
/// (0 to 1) and whether it faces a closed pore.
#[derive(Debug, Clone)]
pub struct ShadedAggregate {
    pub title: String,
    pub centres: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
    pub external_fraction: Vec<f64>,
    pub closed_pore: Vec<bool>,
}

/// A view direction: the two world axes across and up the screen, and the axis towards the viewer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct View {
    pub name: &'static str,
    pub across: usize,
    pub up: usize,
    /// Towards the viewer (larger is nearer).
    pub depth: usize,
}

/// Along z (x across, y up), along y (x across, z up; looking along +y), along x (y across, z up).
pub const VIEWS: [View; 3] = [
    View { name: "along z", across: 0, up: 1, depth: 2 },
    View { name: "along y", across: 0, up: 2, depth: 1 },
    View { name: "along x", across: 1, up: 2, depth: 0 },
];

const PANEL: u32 = 420;
const CAPTION: u32 = 40;
const LEGEND: u32 = 70;
const PANEL_MARGIN: f64 = 24.0;
/// Concentric discs per sphere: the shading's steps.
const SHADES: u32 = 10;
const OUTLINE: RGBColor = RGBColor(40, 40, 40);

/// Where one sphere lands on the image: pixel centre and radius, and its distance order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedSphere {
    pub index: usize,
    pub centre_px: (f64, f64),
    pub radius_px: f64,
    pub depth: f64,
}

impl ShadedAggregate {
    /// The aggregate of the report's 3D view (micrometres), under `title`.
    pub fn from_viewed(title: String, v: &ViewedAggregate) -> Self {
        Self {
            title,
            centres: v.centres_um.clone(),
            radii: v.radii_um.clone(),
            external_fraction: v.external_fraction.clone(),
            closed_pore: v.closed_pore.clone(),
        }
    }

    /// Pixel placement of every finite sphere in panel `panel` (0, 1, 2 for [`VIEWS`]), farthest
    /// first: the order they are drawn in. One scale for all panels (equal lengths look equal).
    pub fn placed(&self, panel: usize) -> Vec<PlacedSphere> {
        let view = VIEWS[panel];
        let finite: Vec<usize> = (0..self.centres.len())
            .filter(|&i| self.centres[i].iter().all(|c| c.is_finite()) && self.radii[i].is_finite() && self.radii[i] > 0.0)
            .collect();
        let n = finite.len().max(1) as f64;
        let mid = [0, 1, 2].map(|k| finite.iter().map(|&i| self.centres[i][k]).sum::<f64>() / n);
        let extent = finite
            .iter()
            .map(|&i| (0..3).map(|k| (self.centres[i][k] - mid[k]).abs()).fold(0.0, f64::max) + self.radii[i])
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let scale = (f64::from(PANEL) / 2.0 - PANEL_MARGIN) / extent;
        let origin = (f64::from(PANEL) * (panel as f64 + 0.5), f64::from(CAPTION) + f64::from(PANEL) / 2.0);
        let mut placed: Vec<PlacedSphere> = finite
            .into_iter()
            .map(|i| {
                let c = self.centres[i];
                PlacedSphere {
                    index: i,
                    centre_px: (origin.0 + scale * (c[view.across] - mid[view.across]), origin.1 - scale * (c[view.up] - mid[view.up])),
                    radius_px: scale * self.radii[i],
                    // Looking along +y the viewer is at -y.
                    depth: if view.depth == 1 { -c[1] } else { c[view.depth] },
                }
            })
            .collect();
        placed.sort_by(|a, b| a.depth.total_cmp(&b.depth).then(a.index.cmp(&b.index)));
        placed
    }
}

/// Shade `k` of [`SHADES`]: its radius and centre offset as fractions of the sphere's radius, and
/// its colour from `base`. The light comes from the upper left, in front: the shades shift that way
/// and brighten (Lambert: the rim, seen edge-on, is darkest), the last ones mixing towards white
/// (specular). The sphere's centre is covered only by the diffuse shades (offset below radius),
/// so it shows the sphere's own colour at about full brightness.
fn shade(k: u32, base: [u8; 3]) -> (f64, (f64, f64), RGBColor) {
    let t = f64::from(k) / f64::from(SHADES);
    let radius = 1.0 - 0.9 * t;
    let shift = 0.55 * (1.0 - radius);
    let diffuse = 0.55 + 0.5 * t.min(0.7) / 0.7;
    let specular = ((t - 0.75) / 0.25).clamp(0.0, 1.0) * 0.6;
    let c = base.map(|v| {
        let lit = (f64::from(v) * diffuse).min(255.0);
        (lit + specular * (255.0 - lit)).round() as u8
    });
    (radius, (-0.6 * shift, -0.8 * shift), RGBColor(c[0], c[1], c[2]))
}

impl Drawing for ShadedAggregate {
    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        (3 * PANEL, CAPTION + PANEL + LEGEND)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| drawing_failure(&self.title, e);
        root.fill(&WHITE).map_err(fail)?;
        let px = |v: f64| v.round() as i32;
        root.draw(&Text::new(self.title.as_str(), (12, 10), ("sans-serif", 22))).map_err(fail)?;
        for (p, view) in VIEWS.iter().enumerate() {
            let left = PANEL as i32 * p as i32;
            root.draw(&Rectangle::new([(left + 4, CAPTION as i32), (left + PANEL as i32 - 4, (CAPTION + PANEL) as i32)], RGBColor(210, 210, 210)))
                .map_err(fail)?;
            root.draw(&Text::new(view.name, (left + 10, CAPTION as i32 + 6), ("sans-serif", 16))).map_err(fail)?;
            for s in self.placed(p) {
                let base = external_fraction_colour(self.external_fraction.get(s.index).copied().unwrap_or(0.0));
                for k in 0..=SHADES {
                    let (radius, (dx, dy), colour) = shade(k, base);
                    let r = (radius * s.radius_px).max(0.5);
                    let centre = (px(s.centre_px.0 + dx * s.radius_px), px(s.centre_px.1 + dy * s.radius_px));
                    root.draw(&Circle::new(centre, r.round().max(1.0) as u32, colour.filled())).map_err(fail)?;
                }
                let centre = (px(s.centre_px.0), px(s.centre_px.1));
                let radius = s.radius_px.round().max(1.0) as u32;
                let pore = self.closed_pore.get(s.index).copied().unwrap_or(false);
                let (edge, width) = if pore { (PORE, 3) } else { (OUTLINE, 1) };
                root.draw(&Circle::new(centre, radius, edge.stroke_width(width))).map_err(fail)?;
            }
        }
        // The colour scale and the pore mark.
        let top = (CAPTION + PANEL + 16) as i32;
        let (bar_left, bar_width) = (200, 400);
        root.draw(&Text::new("external fraction", (12, top + 2), ("sans-serif", 15))).map_err(fail)?;
        for x in 0..bar_width {
            let [r, g, b] = external_fraction_colour(f64::from(x) / f64::from(bar_width - 1));
            root.draw(&Rectangle::new([(bar_left + x, top), (bar_left + x + 1, top + 16)], RGBColor(r, g, b).filled())).map_err(fail)?;
        }
        root.draw(&Rectangle::new([(bar_left, top), (bar_left + bar_width, top + 16)], OUTLINE)).map_err(fail)?;
        for (f, _) in STOPS {
            let x = bar_left + (f * f64::from(bar_width)).round() as i32;
            root.draw(&Text::new(format!("{f}"), (x - 8, top + 20), ("sans-serif", 13))).map_err(fail)?;
        }
        let key = bar_left + bar_width + 60;
        root.draw(&Circle::new((key, top + 8), 8, PORE.stroke_width(3))).map_err(fail)?;
        root.draw(&Text::new("faces a closed pore", (key + 16, top + 1), ("sans-serif", 15))).map_err(fail)?;
        Ok(())
    }
}

/// Draws `aggregate` into `dir/name.png` and `dir/name.svg`.
pub fn draw_shaded(dir: &std::path::Path, name: &str, aggregate: &ShadedAggregate) -> Result<PlotFiles> {
    write_png_and_svg(aggregate, dir, name)
}
