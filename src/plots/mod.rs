//! Plots (plotters, PNG and SVG side by side) of runs and of the structure-surface correlation.
//! [`figure`] holds the generic description and renderer, [`study`] the project's figures.

pub mod figure;
mod font;
pub mod study;

pub use figure::{Axis, Figure, Mark, PlotFiles, Scale, Series};
