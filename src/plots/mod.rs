//! Plots (plotters, PNG and SVG side by side) of runs and of the structure-surface correlation.
//! [`figure`] holds the generic x-y description, [`aggregate_view`] draws an aggregate to scale,
//! [`study`] the project's figures, [`surface_picture`] the traced Go-chess surfaces; [`render`]
//! turns any of them into files.

pub mod aggregate_view;
pub mod figure;
mod font;
pub mod render;
pub mod run_figures;
pub mod study;
pub mod surface_picture;

pub use figure::{Axis, Figure, Mark, Scale, Series};
pub use render::PlotFiles;
