//! Contact closed forms: the linear spring-dashpot's damping ratio and contact times, and the
//! normal stiffness of a pair (given, or the Hertz secant stiffness from Young's modulus).

use std::f64::consts::PI;

/// Overlap, as a fraction of R*, at which the Hertz force sets the linear stiffness from Young's
/// modulus: small strain (Hertz holds), an order below the default `max_overlap` of 0.2.
pub const HERTZ_REFERENCE_OVERLAP: f64 = 0.01;

/// Linear stiffness (N/m) of a Hertz contact of effective radius `r_star` (m) between two spheres of
/// one material: the secant F_H(d)/d at d = 0.01 R*, F_H = (4/3) E* sqrt(R*) d^(3/2), with
/// E* = E / (2 (1 - nu^2)) (Johnson, Contact Mechanics, 1985, ch. 4).
pub fn hertz_secant_stiffness(youngs_modulus: f64, poisson_ratio: f64, r_star: f64) -> f64 {
    let e_star = youngs_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
    4.0 / 3.0 * e_star * (r_star * HERTZ_REFERENCE_OVERLAP * r_star).sqrt()
}

/// Where a pair's normal stiffness comes from (resolved `spring_dashpot` scenes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalStiffness {
    /// The same k_n (N/m) for every pair.
    Given(f64),
    /// Hertz secant stiffness from E (Pa) and nu, per pair.
    Hertz { youngs_modulus: f64, poisson_ratio: f64 },
}

impl NormalStiffness {
    /// k_n (N/m) of a pair of effective radius `r_star` (m).
    pub fn of_pair(&self, r_star: f64) -> f64 {
        match *self {
            NormalStiffness::Given(k) => k,
            NormalStiffness::Hertz { youngs_modulus, poisson_ratio } => {
                hertz_secant_stiffness(youngs_modulus, poisson_ratio, r_star)
            }
        }
    }
}

/// Damping ratio zeta of the linear spring-dashpot that gives restitution `e` in [0, 1]:
/// -ln e / sqrt(pi^2 + ln^2 e) (1 at e = 0: critical damping).
pub fn damping_ratio(e: f64) -> f64 {
    if e <= 0.0 {
        return 1.0;
    }
    let l = e.ln();
    -l / (PI * PI + l * l).sqrt()
}

/// Contact time pi/(omega_0 sqrt(1 - zeta^2)) of a linear spring-dashpot, s (infinite at zeta >= 1).
pub fn contact_time(stiffness: f64, reduced_mass: f64, zeta: f64) -> f64 {
    let omega_0 = (stiffness / reduced_mass).sqrt();
    let s = 1.0 - zeta * zeta;
    if s <= 0.0 { f64::INFINITY } else { PI / (omega_0 * s.sqrt()) }
}

/// Undamped contact time pi sqrt(m*/k_n), s: the step rule's time scale (defined for every e).
pub fn undamped_contact_time(stiffness: f64, reduced_mass: f64) -> f64 {
    PI * (reduced_mass / stiffness).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_ratio_inverts_the_restitution_closed_form() {
        for e in [0.05, 0.3, 0.6, 0.9, 1.0] {
            let z = damping_ratio(e);
            let back = (-PI * z / (1.0 - z * z).sqrt()).exp();
            assert!((back - e).abs() < 1e-12, "e {e}: zeta {z} gives {back}");
        }
        assert_eq!(damping_ratio(0.0), 1.0);
    }
}
