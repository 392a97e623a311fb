//! Plain-data state taken from the world at output times. Analysis and writers see only these
//! types, never Rapier's, so they serve particle files from other simulators as well.

use crate::geom::{Dim, SimBox, Vec3};

/// Particles as geometry: what structure and surface analysis need, from a run or a file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSet {
    pub dim: Dim,
    /// Identifier per particle (row order in files without an `id` column).
    pub ids: Vec<u64>,
    pub positions: Vec<Vec3>,
    pub radii: Vec<f64>,
    /// Species index per particle (0 for files without species).
    pub species: Vec<u32>,
    /// Aggregate label per particle when the source gave one; `None`: find aggregates from contacts.
    pub labels: Option<Vec<u64>>,
    /// The box, when known (always for flocdem runs; periodic axes need unwrapping in analysis).
    pub sim_box: Option<SimBox>,
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// A touching pair found by the contact solver, by particle index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub i: u32,
    pub j: u32,
    /// Surface gap at the snapshot, m (negative: overlap).
    pub gap: f64,
    /// Normal load the contact carried in the last step, N: its contact impulse over the step; for
    /// an adhesive bond, the compression plus the bond's pull-off force (the load its friction and
    /// rolling resistance act on; see `forces::surface_forces`).
    pub normal_force: f64,
}

/// The full state of a run at one output time.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub step: u64,
    pub time: f64,
    pub particles: ParticleSet,
    /// Translational velocity per particle, m/s.
    pub velocities: Vec<Vec3>,
    /// Angular velocity per particle, rad/s.
    pub angular_velocities: Vec<Vec3>,
    pub contacts: Vec<Contact>,
}
