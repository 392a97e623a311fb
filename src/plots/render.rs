//! Rendering any drawing to PNG (in memory, then encoded) and SVG, and writing both atomically.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::files::write_atomically;
use crate::plots::font;

/// The two files a plot was written to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotFiles {
    pub png: PathBuf,
    pub svg: PathBuf,
}

/// Something that draws itself on any plotters backend.
pub trait Drawing {
    /// For error messages.
    fn title(&self) -> &str;
    /// Image size in pixels (PNG) or user units (SVG).
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// A drawing error as a run-time error naming the plot.
pub fn drawing_failure(title: &str, e: impl std::fmt::Display) -> Error {
    Error::Runtime(format!("plot '{title}': drawing failed: {e}"))
}

/// The SVG document.
pub fn render_svg(drawing: &impl Drawing) -> Result<String> {
    font::ensure_registered();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, drawing.size()).into_drawing_area();
        drawing.draw(&root)?;
        root.present().map_err(|e| drawing_failure(drawing.title(), e))?;
    }
    Ok(svg)
}

/// The PNG file's bytes (8-bit RGB).
pub fn render_png(drawing: &impl Drawing) -> Result<Vec<u8>> {
    font::ensure_registered();
    let (w, h) = drawing.size();
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        drawing.draw(&root)?;
        root.present().map_err(|e| drawing_failure(drawing.title(), e))?;
    }
    let mut bytes = Vec::new();
    let encoded = (|| {
        let mut encoder = png::Encoder::new(&mut bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgb)?;
        writer.finish()
    })();
    encoded.map_err(|e| Error::Runtime(format!("plot '{}': PNG encoding failed: {e}", drawing.title())))?;
    Ok(bytes)
}

/// Writes `dir/name.png` and `dir/name.svg`, each atomically; creates `dir` if needed. Both are
/// rendered before either is written, so a drawing failure leaves neither file.
pub fn write_png_and_svg(drawing: &impl Drawing, dir: &Path, name: &str) -> Result<PlotFiles> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let files = PlotFiles { png: dir.join(format!("{name}.png")), svg: dir.join(format!("{name}.svg")) };
    let (png, svg) = (render_png(drawing)?, render_svg(drawing)?);
    write_atomically(&files.png, &png)?;
    write_atomically(&files.svg, svg.as_bytes())?;
    Ok(files)
}
