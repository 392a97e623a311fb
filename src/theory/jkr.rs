//! JKR adhesion near contact (Johnson, Kendall and Roberts 1971): below a gap h_c the singular
//! van der Waals law is replaced by the JKR pull-off force (3/2) pi R* W, held constant.
//!
//! Two adhesion zones ([`AdhesionZone`]):
//! - `Continuous` (the scene default): h_c is the gap at which the pull-off force equals the
//!   exact Hamaker force, |F_vdW(h_c)| = (3/2) pi R* W, so the force is continuous at h_c. With
//!   the default W = A/(12 pi D0^2) ([`hamaker_work_of_adhesion`]) the Derjaguin estimate is
//!   h_c = D0 sqrt(4/3), about 0.19 nm: the zone sits inside any DLVO barrier and leaves the
//!   barrier and the stability ratio as plain DLVO gives them.
//! - `Fixed`: h_c is given (default 4 nm, the adhesion zone of the reference study, Peng et al.
//!   2014) and W is given or the one continuous with vdW at h_c.
//!
//! h_c depends (weakly, by O(h_c/R)) on the radii; the law of a species pair holds the h_c of
//! its nominal radii ([`AdhesiveVdw::continuous`]), so the engine reads one number per species pair.

use super::pair::{PairLaw, effective_radius};
use super::vdw::{CONTACT_SEPARATION, VanDerWaals};

/// Default gap (m) of the `Fixed` zone below which JKR adhesion replaces van der Waals: 4 nm (the
/// reference study's adhesion zone).
pub const DEFAULT_CUTOFF_GAP: f64 = 4e-9;

/// The work of adhesion (J/m^2) of two like surfaces from the Hamaker constant `hamaker` (J):
/// W = 2 gamma = A/(12 pi D0^2), D0 = [`CONTACT_SEPARATION`] (Israelachvili, Intermolecular and
/// Surface Forces, 3rd ed., sec. 13.6: gamma = A/(24 pi D0^2)). 9.7e-3 J/m^2 for A = 1e-20 J.
pub fn hamaker_work_of_adhesion(hamaker: f64) -> f64 {
    hamaker / (12.0 * std::f64::consts::PI * CONTACT_SEPARATION * CONTACT_SEPARATION)
}

/// How the gap h_c below which JKR acts is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdhesionZone {
    /// h_c where the pull-off force equals |F_vdW(h)| (per pair radii), at least D0.
    Continuous,
    /// h_c given (default [`DEFAULT_CUTOFF_GAP`]).
    Fixed,
}

impl AdhesionZone {
    /// The scene key's value: "continuous" or "fixed".
    pub fn name(self) -> &'static str {
        match self {
            AdhesionZone::Continuous => "continuous",
            AdhesionZone::Fixed => "fixed",
        }
    }
}

/// Where the work of adhesion W (J/m^2) comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorkOfAdhesion {
    /// Given by the scene.
    Given(f64),
    /// W = A/(12 pi D0^2) ([`hamaker_work_of_adhesion`]): twice the Hamaker surface energy.
    /// Needs van der Waals on. The default of the continuous zone.
    HamakerSurfaceEnergy,
    /// The W making the attraction continuous at a fixed h_c for each pair's own radii:
    /// (3/2) pi R* W = |F_vdW(h_c)|. Needs van der Waals on. The default of the fixed zone.
    ContinuousWithVdw,
}

impl WorkOfAdhesion {
    /// The name recorded in scene.resolved.toml: "given", "hamaker_surface_energy" or
    /// "continuous_with_vdw".
    pub fn name(self) -> &'static str {
        match self {
            WorkOfAdhesion::Given(_) => "given",
            WorkOfAdhesion::HamakerSurfaceEnergy => "hamaker_surface_energy",
            WorkOfAdhesion::ContinuousWithVdw => "continuous_with_vdw",
        }
    }
}

/// The gap h (m) at which the exact Hamaker force of `vdw` for radii `ri`, `rj` has magnitude
/// `pull_off` (N), by bisection on the decreasing |F_vdW|; D0 ([`CONTACT_SEPARATION`]) if
/// `pull_off` already exceeds |F_vdW(D0)|.
pub fn continuous_cutoff_gap(vdw: &VanDerWaals, pull_off: f64, ri: f64, rj: f64) -> f64 {
    let excess = |h: f64| -vdw.exact_force(h, ri, rj) - pull_off;
    let lo0 = CONTACT_SEPARATION;
    if !(pull_off > 0.0) || excess(lo0) <= 0.0 {
        return lo0;
    }
    let mut hi = 2.0 * lo0;
    while excess(hi) > 0.0 {
        hi *= 2.0;
    }
    let mut lo = hi / 2.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if excess(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// Van der Waals above `cutoff_gap` and the constant JKR adhesive force below it:
///   F(h) = F_vdW(h)                   for h >= h_c   (zero if `vdw` is None)
///   F(h) = -(3/2) pi R* W             for h <  h_c   (attractive; also in overlap)
///   V(h) = V(h_c) + (3/2) pi R* W (h - h_c)  for h < h_c, so V is continuous and F = -dV/dh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdhesiveVdw {
    /// Van der Waals above the cutoff gap, if on.
    pub vdw: Option<VanDerWaals>,
    /// Gap h_c (m) below which the JKR force acts: given (`Fixed`) or resolved for the species
    /// pair's nominal radii (`Continuous`, [`AdhesiveVdw::continuous`]).
    pub cutoff_gap: f64,
    /// How `cutoff_gap` was chosen.
    pub zone: AdhesionZone,
    /// Source of W.
    pub work_of_adhesion: WorkOfAdhesion,
}

impl AdhesiveVdw {
    /// The fixed zone: JKR below the given `cutoff_gap` (m).
    pub fn fixed(vdw: Option<VanDerWaals>, cutoff_gap: f64, work_of_adhesion: WorkOfAdhesion) -> Self {
        AdhesiveVdw { vdw, cutoff_gap, zone: AdhesionZone::Fixed, work_of_adhesion }
    }

    /// The continuous zone for radii `ri`, `rj` (a species pair's nominal radii): h_c where
    /// (3/2) pi R* W = |F_vdW(h_c)| ([`continuous_cutoff_gap`]).
    ///
    /// # Panics
    /// With `WorkOfAdhesion::ContinuousWithVdw`, which needs a given h_c (the scene refuses it).
    pub fn continuous(vdw: VanDerWaals, work_of_adhesion: WorkOfAdhesion, ri: f64, rj: f64) -> Self {
        assert!(
            work_of_adhesion != WorkOfAdhesion::ContinuousWithVdw,
            "the continuous zone takes a given or Hamaker W, not one continuous at a given h_c"
        );
        let mut law = AdhesiveVdw { vdw: Some(vdw), cutoff_gap: CONTACT_SEPARATION, zone: AdhesionZone::Continuous, work_of_adhesion };
        law.cutoff_gap = continuous_cutoff_gap(&vdw, law.pull_off_force(ri, rj), ri, rj);
        law
    }

    /// The JKR pull-off force (N, positive magnitude) of a pair with radii `ri`, `rj`:
    /// (3/2) pi R* W. A separating load above it breaks the bond.
    pub fn pull_off_force(&self, ri: f64, rj: f64) -> f64 {
        let jkr = |w: f64| 1.5 * std::f64::consts::PI * effective_radius(ri, rj) * w;
        match self.work_of_adhesion {
            WorkOfAdhesion::Given(w) => jkr(w),
            WorkOfAdhesion::HamakerSurfaceEnergy => {
                self.vdw.map_or(0.0, |v| jkr(hamaker_work_of_adhesion(v.hamaker_constant)))
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.5e-6;

    #[test]
    fn hamaker_work_of_adhesion_is_twice_the_surface_energy() {
        // Israelachvili sec. 13.6: gamma = A/(24 pi D0^2); W = 2 gamma.
        let a = 1e-20;
        let gamma = a / (24.0 * std::f64::consts::PI * 0.165e-9f64.powi(2));
        assert!((hamaker_work_of_adhesion(a) / (2.0 * gamma) - 1.0).abs() < 1e-14);
        assert!((hamaker_work_of_adhesion(a) - 9.74e-3).abs() < 0.01e-3, "{}", hamaker_work_of_adhesion(a));
    }

    #[test]
    fn continuous_zone_is_near_the_derjaguin_estimate_and_the_force_is_continuous() {
        let vdw = VanDerWaals::new(1e-20);
        let law = AdhesiveVdw::continuous(vdw, WorkOfAdhesion::HamakerSurfaceEnergy, R, R);
        // Derjaguin: A R*/(6 h^2) = (3/2) pi R* A/(12 pi D0^2) gives h = D0 sqrt(4/3).
        let estimate = CONTACT_SEPARATION * (4.0f64 / 3.0).sqrt();
        assert!((law.cutoff_gap / estimate - 1.0).abs() < 1e-3, "{} vs {estimate}", law.cutoff_gap);
        let hc = law.cutoff_gap;
        let above = law.force(hc * (1.0 + 1e-12), R, R);
        let below = law.force(hc * (1.0 - 1e-12), R, R);
        assert!((above / below - 1.0).abs() < 1e-9, "{above} vs {below}");
        assert!((law.energy(hc * (1.0 - 1e-12), R, R) / law.energy(hc * (1.0 + 1e-12), R, R) - 1.0).abs() < 1e-9);
        assert!((law.work_of_adhesion(R, R) / hamaker_work_of_adhesion(1e-20) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn continuous_zone_follows_a_given_w_and_stops_at_d0() {
        let vdw = VanDerWaals::new(1e-20);
        // A weaker W: the zone moves out, h_c ~ sqrt(A/(9 pi W)) (Derjaguin).
        let weak = AdhesiveVdw::continuous(vdw, WorkOfAdhesion::Given(1e-4), R, R);
        let estimate = (1e-20 / (9.0 * std::f64::consts::PI * 1e-4)).sqrt();
        assert!((weak.cutoff_gap / estimate - 1.0).abs() < 1e-2, "{} vs {estimate}", weak.cutoff_gap);
        assert!((weak.pull_off_force(R, R) + vdw.exact_force(weak.cutoff_gap, R, R)).abs() < 1e-9 * weak.pull_off_force(R, R));
        // A W above the one at D0: h_c = D0.
        let strong = AdhesiveVdw::continuous(vdw, WorkOfAdhesion::Given(1.0), R, R);
        assert_eq!(strong.cutoff_gap, CONTACT_SEPARATION);
        // Unequal radii: still continuous at their own h_c.
        let un = AdhesiveVdw::continuous(vdw, WorkOfAdhesion::HamakerSurfaceEnergy, 0.6e-6, 0.2e-6);
        let f = vdw.exact_force(un.cutoff_gap, 0.6e-6, 0.2e-6);
        assert!((f + un.pull_off_force(0.6e-6, 0.2e-6)).abs() < 1e-9 * f.abs());
    }

    #[test]
    fn fixed_zone_keeps_the_w_continuous_at_the_given_gap() {
        let vdw = VanDerWaals::new(1e-20);
        let law = AdhesiveVdw::fixed(Some(vdw), DEFAULT_CUTOFF_GAP, WorkOfAdhesion::ContinuousWithVdw);
        assert_eq!(law.zone, AdhesionZone::Fixed);
        assert_eq!(law.pull_off_force(R, R), -vdw.exact_force(4e-9, R, R));
        // The old default: ~2.2e-5 J/m^2, 450 times below the Hamaker one.
        let w = law.work_of_adhesion(R, R);
        assert!((w - 2.2e-5).abs() < 0.1e-5, "{w}");
        assert!((hamaker_work_of_adhesion(1e-20) / w - 450.0).abs() < 20.0, "{}", hamaker_work_of_adhesion(1e-20) / w);
    }
}
