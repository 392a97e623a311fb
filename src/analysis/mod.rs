//! Analysis of a [`crate::snapshot::ParticleSet`]: aggregates, structure, surface and the
//! correlations between them.

pub mod aggregates;
pub mod fit;
pub mod fractal;
pub mod measured;
pub mod population;
pub mod structure;
pub mod trend;
pub mod surface;
