//! The pair-law interface: a stateless evaluator of one pair's central force and energy from the
//! surface gap and the two radii (HOOMD style). The pair engine owns neighbours and cutoffs.

use crate::geom::Vec3;

/// A central interaction between two spheres of radii `ri`, `rj` (m) at surface gap
/// `h = s - ri - rj` (m), s the centre distance. Parameters that depend on the species pair
/// (zetas, Hamaker constant) live in the implementing struct; radii come per call, so
/// polydisperse pairs need no new law.
pub trait PairLaw {
    /// Force along the line of centres (N); positive is repulsive. F = -dV/dh.
    fn force(&self, h: f64, ri: f64, rj: f64) -> f64;
    /// Interaction energy (J), zero at infinite separation.
    fn energy(&self, h: f64, ri: f64, rj: f64) -> f64;
}

/// Effective radius R* = ri rj / (ri + rj) (m).
pub fn effective_radius(ri: f64, rj: f64) -> f64 {
    ri * rj / (ri + rj)
}

/// The force that `law` exerts on particle j at centre offset `d = x_j - x_i` (m); the force on
/// i is exactly its negation, so applying (-f, f) conserves momentum to round-off.
/// `d` must be non-zero (coincident centres have no line of centres).
pub fn force_on_j<L: PairLaw + ?Sized>(law: &L, d: &Vec3, ri: f64, rj: f64) -> Vec3 {
    let s = d.norm();
    let h = s - ri - rj;
    d * (law.force(h, ri, rj) / s)
}
