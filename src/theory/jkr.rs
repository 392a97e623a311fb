//! JKR adhesion near contact (Johnson, Kendall and Roberts 1971): below a gap h_c the singular
//! van der Waals law is replaced by the JKR pull-off force (3/2) pi R* W, held constant.

use super::pair::{PairLaw, effective_radius};
use super::vdw::VanDerWaals;

/// Default gap (m) below which JKR adhesion replaces van der Waals: 4 nm (the reference study's adhesion zone).
pub const DEFAULT_CUTOFF_GAP: f64 = 4e-9;

/// Where the work of adhesion W (J/m^2) comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorkOfAdhesion {
    /// Given by the scene.
    Given(f64),
    /// The W making the attraction continuous at h_c for each pair's own radii:
    /// (3/2) pi R* W = |F_vdW(h_c)|. Needs van der Waals on.
    ContinuousWithVdw,
}

/// Van der Waals above `cutoff_gap` and the constant JKR adhesive force below it:
///   F(h) = F_vdW(h)                   for h >= h_c   (zero if `vdw` is None)
///   F(h) = -(3/2) pi R* W             for h <  h_c   (attractive; also in overlap)
///   V(h) = V(h_c) + (3/2) pi R* W (h - h_c)  for h < h_c, so V is continuous and F = -dV/dh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdhesiveVdw {
    /// Van der Waals above the cutoff gap, if on.
    pub vdw: Option<VanDerWaals>,
    /// Gap h_c (m) below which the JKR force acts.
    pub cutoff_gap: f64,
    /// Source of W.
    pub work_of_adhesion: WorkOfAdhesion,
}

impl AdhesiveVdw {
    /// The JKR pull-off force (N, positive magnitude) of a pair with radii `ri`, `rj`:
    /// (3/2) pi R* W. A separating load above it breaks the bond.
    pub fn pull_off_force(&self, ri: f64, rj: f64) -> f64 {
        match self.work_of_adhesion {
            WorkOfAdhesion::Given(w) => 1.5 * std::f64::consts::PI * effective_radius(ri, rj) * w,
            WorkOfAdhesion::ContinuousWithVdw => {
                self.vdw.map_or(0.0, |v| -v.exact_force(self.cutoff_gap.max(v.minimum_gap), ri, rj))
            }
        }
    }

    /// The work of adhesion W (J/m^2) in effect for radii `ri`, `rj`.
    pub fn work_of_adhesion(&self, ri: f64, rj: f64) -> f64 {
        self.pull_off_force(ri, rj) / (1.5 * std::f64::consts::PI * effective_radius(ri, rj))
    }

    fn vdw_force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.vdw.map_or(0.0, |v| v.force(h, ri, rj))
    }

    fn vdw_energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.vdw.map_or(0.0, |v| v.energy(h, ri, rj))
    }
}

impl PairLaw for AdhesiveVdw {
    fn force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        if h >= self.cutoff_gap { self.vdw_force(h, ri, rj) } else { -self.pull_off_force(ri, rj) }
    }

    fn energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        if h >= self.cutoff_gap {
            self.vdw_energy(h, ri, rj)
        } else {
            self.vdw_energy(self.cutoff_gap, ri, rj) + self.pull_off_force(ri, rj) * (h - self.cutoff_gap)
        }
    }
}
