//! Analysis of a [`crate::snapshot::ParticleSet`]: aggregates, structure and surface.

pub mod cell_grid;
pub mod aggregates;
pub mod fractal;
pub mod generator;
pub mod structure;
pub mod surface;
