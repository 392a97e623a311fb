//! The one typeface of every plot, compiled into the binary so that no system font library
//! (fontconfig, freetype) is needed to build or run: DejaVu Sans (Bitstream Vera licence, see
//! `data/fonts/DejaVuSans-LICENSE.txt`), rasterised by plotters' `ab_glyph` backend.

use std::sync::Once;

use plotters::style::{FontFamily, FontStyle, register_font};

static DEJAVU_SANS: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

static REGISTER: Once = Once::new();

/// Registers DejaVu Sans as plotters' `sans-serif` family (the family its default labels use).
/// Idempotent and cheap after the first call.
pub fn ensure_registered() {
    REGISTER.call_once(|| {
        // The bytes are a fixed, valid TrueType file; only a corrupted build could fail here.
        if register_font(FontFamily::SansSerif.as_str(), FontStyle::Normal, DEJAVU_SANS).is_err() {
            panic!("embedded DejaVuSans.ttf is not a valid font");
        }
    });
}
