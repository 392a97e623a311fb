//! Drawings of 2D traces (an aggregate, a slice or a projection) so a user can see what was
//! counted: particles in grey, their external arcs in red, arcs facing closed pores in blue,
//! the closed pores (where a probe centre could sit but cannot get to from outside) shaded
//! light blue, and the probe-centre path around the aggregate as a thin orange line.
//! SVG and PNG through plotters' SVG and bitmap backends (no fonts, no system libraries).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::analysis::surface::trace2d::{Arc, Circle as TraceCircle, Surface2d};
use crate::error::Error;
use crate::files::write_atomically;
use crate::plots::render::{Drawing, drawing_failure, render_png, render_svg};

/// One traced 2D set of particles to draw.
pub struct Traced<'a> {
    pub centres: &'a [[f64; 2]],
    pub radii: &'a [f64],
    pub surface: &'a Surface2d,
}

const PARTICLE: RGBColor = RGBColor(200, 200, 200);
const OUTLINE: RGBColor = RGBColor(110, 110, 110);
const EXTERNAL: RGBColor = RGBColor(210, 30, 30);
const PORE_WALL: RGBColor = RGBColor(30, 70, 220);
const PORE: RGBColor = RGBColor(160, 200, 255);
const PROBE_PATH: RGBColor = RGBColor(255, 150, 0);

/// Longest side of a picture, pixels.
const SIZE: u32 = 900;

/// World-to-pixel map keeping the aspect ratio, y up.
struct View {
    x0: f64,
    y0: f64,
    scale: f64,
    margin: f64,
    height: f64,
}

impl View {
    fn new(items: &[Traced]) -> (View, (u32, u32)) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for item in items {
            let rp = item.surface.probe_radius;
            for (c, r) in item.centres.iter().zip(item.radii) {
                for k in 0..2 {
                    lo[k] = lo[k].min(c[k] - r - rp);
                    hi[k] = hi[k].max(c[k] + r + rp);
                }
            }
        }
        if !lo[0].is_finite() {
            (lo, hi) = ([-1.0; 2], [1.0; 2]);
        }
        let (w, h) = ((hi[0] - lo[0]).max(1e-300), (hi[1] - lo[1]).max(1e-300));
        let margin = 20.0;
        let inner = SIZE as f64 - 2.0 * margin;
        let scale = inner / w.max(h);
        let size = ((w * scale + 2.0 * margin).ceil() as u32, (h * scale + 2.0 * margin).ceil() as u32);
        (View { x0: lo[0], y0: lo[1], scale, margin, height: size.1 as f64 }, size)
    }

    fn pixel(&self, p: [f64; 2]) -> (i32, i32) {
        let x = (p[0] - self.x0) * self.scale + self.margin;
        let y = self.height - ((p[1] - self.y0) * self.scale + self.margin);
        (x.round() as i32, y.round() as i32)
    }

    /// Points along an arc of `circle`, about two pixels apart.
    fn arc_points(&self, circle: &TraceCircle, arc: &Arc) -> Vec<(i32, i32)> {
        let steps = ((arc.sweep * circle.radius * self.scale / 2.0).ceil() as usize).clamp(2, 2000);
        (0..=steps).map(|k| self.pixel(circle.point(arc.start + arc.sweep * k as f64 / steps as f64))).collect()
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, view: &View, items: &[Traced]) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    for item in items {
        let arrangement = &item.surface.arrangement;
        // Pores: the region a hole cycle of the expanded union encloses.
        for face in &arrangement.bounded_faces {
            let hole = &arrangement.cycles[face.cycles[0]];
            let outline: Vec<(i32, i32)> =
                hole.arcs.iter().flat_map(|a| view.arc_points(&arrangement.circles[a.circle], a)).collect();
            root.draw(&Polygon::new(outline, PORE.filled())).map_err(err)?;
        }
        for (c, &r) in item.centres.iter().zip(item.radii) {
            let (px, radius) = (view.pixel(*c), (r * view.scale).max(1.0));
            root.draw(&Circle::new(px, radius, PARTICLE.filled())).map_err(err)?;
            root.draw(&Circle::new(px, radius, OUTLINE.stroke_width(1))).map_err(err)?;
        }
        for (k, cycle) in arrangement.cycles.iter().enumerate() {
            let external = arrangement.cycle_face[k].is_none();
            let colour = if external { EXTERNAL } else { PORE_WALL };
            for arc in &cycle.arcs {
                let particle = TraceCircle { centre: item.centres[arc.circle], radius: item.radii[arc.circle] };
                root.draw(&PathElement::new(view.arc_points(&particle, arc), colour.stroke_width(3))).map_err(err)?;
                if external && item.surface.probe_radius > 0.0 {
                    let path = view.arc_points(&arrangement.circles[arc.circle], arc);
                    root.draw(&PathElement::new(path, PROBE_PATH.stroke_width(1))).map_err(err)?;
                }
            }
        }
    }
    root.present().map_err(err)
}

/// A picture of traced items, drawn by the plots module's renderers.
struct Picture<'a, 'b> {
    items: &'a [Traced<'b>],
    view: View,
    size: (u32, u32),
}

impl Drawing for Picture<'_, '_> {
    fn title(&self) -> &str {
        "surface picture"
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        draw(root, &self.view, self.items).map_err(|e| drawing_failure(self.title(), e))
    }
}

fn picture<'a, 'b>(items: &'a [Traced<'b>]) -> Picture<'a, 'b> {
    let (view, size) = View::new(items);
    Picture { items, view, size }
}

/// Writes an SVG drawing of `items` to `path` (whole or not at all).
pub fn write_svg(path: &Path, items: &[Traced]) -> Result<(), Error> {
    write_atomically(path, render_svg(&picture(items))?.as_bytes())
}

/// Writes a PNG drawing of `items` to `path` (whole or not at all).
pub fn write_png(path: &Path, items: &[Traced]) -> Result<(), Error> {
    write_atomically(path, &render_png(&picture(items))?)
}
