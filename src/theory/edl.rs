//! Electrical double-layer interaction of two spheres, linear superposition approximation
//! (Bell, Levine and McCartney 1970; Gregory 1975, J. Colloid Interface Sci. 51, 44), which is
//! already in Derjaguin form and holds for kappa R* >> 1 and gaps beyond about a Debye length.

use super::pair::{PairLaw, effective_radius};
use crate::constants::{BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY};

/// LSA double layer between a sphere of zeta potential `zeta_i` and one of `zeta_j`:
///   F(h) = 64 pi eps_r eps_0 kappa (k_B T/(z e))^2 tanh(z e zeta_i/(4 k_B T)) tanh(z e zeta_j/(4 k_B T)) R* exp(-kappa h)
///   V(h) = F(h)/kappa.
/// Repulsive (F > 0) for like-signed zetas, attractive for opposite signs. Below contact (h < 0)
/// the exponential is continued; the contact model owns overlaps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleLayer {
    /// Debye parameter kappa (1/m).
    pub kappa: f64,
    /// 64 pi eps_r eps_0 (k_B T/(z e))^2 tanh(..zeta_i..) tanh(..zeta_j..) (J/m): the energy per
    /// unit effective radius at contact.
    pub energy_per_radius: f64,
}

impl DoubleLayer {
    /// The law for zetas `zeta_i`, `zeta_j` (V), counter-ion valence `valence`, Debye parameter
    /// `kappa` (1/m), relative permittivity `relative_permittivity` and temperature `temperature` (K).
    pub fn new(zeta_i: f64, zeta_j: f64, valence: u32, kappa: f64, relative_permittivity: f64, temperature: f64) -> Self {
        let thermal_voltage = BOLTZMANN * temperature / (valence as f64 * ELEMENTARY_CHARGE);
        let gamma = |zeta: f64| (zeta / (4.0 * thermal_voltage)).tanh();
        let energy_per_radius = 64.0
            * std::f64::consts::PI
            * relative_permittivity
            * VACUUM_PERMITTIVITY
            * thermal_voltage
            * thermal_voltage
            * gamma(zeta_i)
            * gamma(zeta_j);
        DoubleLayer { kappa, energy_per_radius }
    }

    /// Debye length 1/kappa (m).
    pub fn debye_length(&self) -> f64 {
        1.0 / self.kappa
    }
}

impl PairLaw for DoubleLayer {
    fn force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.kappa * self.energy(h, ri, rj)
    }

    fn energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.energy_per_radius * effective_radius(ri, rj) * (-self.kappa * h).exp()
    }
}
