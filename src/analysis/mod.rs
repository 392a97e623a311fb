//! Analysis of a [`crate::snapshot::ParticleSet`]: aggregates, structure and surface.
pub mod surface;
