//! Plots (plotters, PNG and SVG side by side) of runs and of the structure-surface correlation.
//! [`figure`] holds the generic x-y description, [`aggregate_view`] draws an aggregate to scale,
//! [`report_page`] writes `report.html` (summary, plots, interactive 3D view), [`shaded_view`]
//! draws 3D aggregates as shaded spheres,
//! [`study`] the project's figures, [`surface_picture`] the traced Go-chess surfaces; [`render`]
//! turns any of them into files.

pub mod aggregate_view;
pub mod colour_scale;
pub mod figure;
mod font;
pub mod render;
pub mod report_page;
pub mod run_figures;
pub mod shaded_view;
pub mod study;
pub mod surface_picture;

pub use figure::{Axis, Figure, Mark, Scale, Series};
pub use render::PlotFiles;
