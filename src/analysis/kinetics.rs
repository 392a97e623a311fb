//! Aggregation kinetics to compare a run with: Smoluchowski's constant-kernel coagulation slowed
//! by Fuchs's stability ratio W.
//!
//! 3D, equal spheres, Brownian (perikinetic) coagulation: the fast kernel K = 8 k_B T / (3 mu)
//! (Smoluchowski 1917; Russel, Saville and Schowalter, Colloidal Dispersions, eq. 8.1.9), the
//! slow one K/W; the total cluster count then follows N(t) = N0 / (1 + t/tau) with
//! tau = 2 W / (K n0) = 3 mu W / (4 k_B T n0), n0 the initial number density.
//!
//! Planar scenes (particles moving in a plane through 3D water): the 2D diffusion-limited rate
//! is not a constant. The rate coefficient of capture in 2D decays as 1/ln(t) (the 2D
//! Smoluchowski problem has no steady state), so no single tau exists. Two curves are offered
//! instead, both labelled as what they are: (a) the 3D formula with n0 = n_A / (2 a), the area
//! density spread over a slab one diameter thick (a rough guide, not a prediction), and (b)
//! the constant-kernel law N0/(1 + t/tau) with tau fitted to the run itself
//! ([`fit_constant_kernel_tau`]).

use crate::constants::BOLTZMANN;

/// Fast (diffusion-limited) Brownian coagulation kernel of equal spheres, m^3/s: 8 k_B T / (3 mu).
pub fn fast_coagulation_kernel(temperature: f64, viscosity: f64) -> f64 {
    8.0 * BOLTZMANN * temperature / (3.0 * viscosity)
}

/// Time (s) in which the cluster count halves: tau = 2 W / (K n0).
pub fn coagulation_time(kernel: f64, stability_ratio: f64, number_density: f64) -> f64 {
    2.0 * stability_ratio / (kernel * number_density)
}

/// N(t) = N0 / (1 + t/tau) at each time.
pub fn constant_kernel_count(n0: f64, tau_s: f64, t_s: &[f64]) -> Vec<f64> {
    t_s.iter().map(|t| n0 / (1.0 + t / tau_s)).collect()
}

/// Least-squares tau of N0/N(t) - 1 = t / tau (a line through the origin in t): 1/tau =
/// sum t y / sum t^2 with y = N0/N - 1. `None` without two distinct positive times or when
/// the count never falls (no aggregation: tau would be infinite or negative).
pub fn fit_constant_kernel_tau(t_s: &[f64], counts: &[f64]) -> Option<f64> {
    let n0 = *counts.first()?;
    let (mut sty, mut stt) = (0.0, 0.0);
    for (&t, &n) in t_s.iter().zip(counts) {
        if t > 0.0 && n > 0.0 {
            sty += t * (n0 / n - 1.0);
            stt += t * t;
        }
    }
    let rate = sty / stt;
    (stt > 0.0 && rate.is_finite() && rate > 0.0).then(|| 1.0 / rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_half_life_at_one_percent_matches_the_design_note() {
        // timescales.md: a = 0.5 um, 1 % volume fraction, water at 298 K: tau = 8.5 s.
        let a: f64 = 0.5e-6;
        let n0 = 0.01 / (4.0 / 3.0 * std::f64::consts::PI * a.powi(3));
        let tau = coagulation_time(fast_coagulation_kernel(298.0, 0.89e-3), 1.0, n0);
        assert!((tau - 8.5).abs() < 0.05, "tau = {tau}");
        // The closed form 3 mu W / (4 k T n0) is the same number.
        let direct = 3.0 * 0.89e-3 / (4.0 * BOLTZMANN * 298.0 * n0);
        assert!((tau / direct - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_fitted_tau_recovers_an_exact_constant_kernel_decay() {
        let t: Vec<f64> = (0..20).map(|k| 0.1 * k as f64).collect();
        let n = constant_kernel_count(500.0, 0.37, &t);
        let tau = fit_constant_kernel_tau(&t, &n).unwrap();
        assert!((tau / 0.37 - 1.0).abs() < 1e-12, "tau = {tau}");
        assert_eq!(fit_constant_kernel_tau(&t, &vec![500.0; 20]), None);
    }
}
