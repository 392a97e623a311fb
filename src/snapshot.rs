//! Plain-data state taken from the world at output times. Analysis and writers see only these
//! types, never Rapier's, so they serve particle files from other simulators as well.

use nalgebra::Vector3;

/// A position or vector in SI units (or, for particle files, the file's own length unit).
pub type Vec3 = Vector3<f64>;

/// Spatial dimension of a scene or particle file. Planar (2D) sets keep z = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Dim {
    Two,
    Three,
}

impl Dim {
    /// 2 or 3.
    pub fn count(self) -> usize {
        match self {
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }
}

/// An axis-aligned simulation box `[lo, hi)`, periodic or not along each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBox {
    pub lo: Vec3,
    pub hi: Vec3,
    pub periodic: [bool; 3],
}

impl SimBox {
    /// Edge lengths `hi - lo`.
    pub fn lengths(&self) -> Vec3 {
        self.hi - self.lo
    }

    /// The minimum-image separation `b - a` along periodic axes; plain difference elsewhere.
    pub fn minimum_image(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = b - a;
        let l = self.lengths();
        for k in 0..3 {
            if self.periodic[k] {
                d[k] -= l[k] * (d[k] / l[k]).round();
            }
        }
        d
    }

    /// `p` mapped into `[lo, hi)` along periodic axes.
    pub fn wrap(&self, p: &Vec3) -> Vec3 {
        let mut q = *p;
        let l = self.lengths();
        for k in 0..3 {
            if self.periodic[k] {
                q[k] = self.lo[k] + (q[k] - self.lo[k]).rem_euclid(l[k]);
                // rem_euclid can return l itself for tiny negative inputs.
                if q[k] >= self.hi[k] {
                    q[k] = self.lo[k];
                }
            }
        }
        q
    }
}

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
