//! The `auto` time step: the largest dt for which a pair's step displacement stays a fraction of
//! the interaction range, so barrier crossing and capture are resolved.
//!
//! Rule. For a pair at gap h, with relative mobility mu = 1/gamma_i + 1/gamma_j and relative
//! diffusivity D = k_B T mu, the gap changes in one step by about
//!     d(dt) = |F(h)| mu dt + sqrt(2 D dt)      (drift plus rms Brownian step along the line of centres)
//! and the step is the largest dt with d(dt) <= f L(h), L the interaction length at h:
//!     L(h) = min( Debye length            (double layer on),
//!                 h_c                     (JKR on),
//!                 |F_vdW / dF_vdW/dh|(h)  (vdW on and h >= h_c: the gap over which it changes by e) ).
//! With x = sqrt(dt) that is the quadratic |F| mu x^2 + sqrt(2D) x - f L = 0, solved without
//! cancellation as x = 2 f L / (sqrt(2D) + sqrt(2D + 4 |F| mu f L)).
//!
//! Default f = 0.1: the force then changes by at most e^0.1 - 1 = 10.5 % over a step, and the
//! first-order drift error of a step is about half that. Measured (forward Euler drift, vdW + JKR,
//! two 0.5 um spheres in water, 40 nm -> 1 nm, against quadrature): with the one global step of
//! [`auto_time_step`] the approach time is off by 1e-4 (3e-4 without the Brownian term), because a
//! pair spends most of the approach at gaps where that step is far below its local limit; with a
//! step re-chosen at every gap by [`pair_time_step`] and no Brownian term, by 1.5 % at f = 0.1 and
//! 0.8 % at f = 0.05 (error proportional to f: first order). An engine that adapts the step per
//! pair should use f = 0.05 to stay within the 1 %.

use super::dlvo::DlvoPair;
use super::pair::PairLaw;
use super::vdw::CONTACT_SEPARATION;
use crate::constants::BOLTZMANN;

/// Default fraction f of the interaction length a step may move a pair.
pub const DEFAULT_STEP_FRACTION: f64 = 0.1;

/// Interaction length L(h) (m) at gap `h` (see the module doc), or `None` with no model on.
pub fn interaction_length(pair: &DlvoPair, h: f64, ri: f64, rj: f64) -> Option<f64> {
    let mut length = f64::INFINITY;
    if let Some(edl) = pair.double_layer {
        length = length.min(edl.debye_length());
    }
    if let Some(attraction) = pair.attraction {
        let jkr_gap = attraction.jkr_cutoff_gap();
        if let Some(hc) = jkr_gap {
            length = length.min(hc);
        }
        if let Some(vdw) = attraction.vdw() {
            if jkr_gap.is_none_or(|hc| h >= hc) {
                length = length.min(vdw.force_decay_length(h, ri, rj));
            }
        }
    }
    length.is_finite().then_some(length)
}

/// Largest dt (s) with drift `drift_speed` dt + sqrt(2 `diffusivity` dt) <= `fraction` `length`.
pub fn largest_step(drift_speed: f64, diffusivity: f64, length: f64, fraction: f64) -> f64 {
    let allowed = fraction * length;
    let b = (2.0 * diffusivity).sqrt();
    let x = 2.0 * allowed / (b + (b * b + 4.0 * drift_speed.abs() * allowed).sqrt());
    x * x
}

/// The step rule for one pair at gap `h`: friction coefficients `gamma_i`, `gamma_j` (kg/s),
/// `temperature` (K), fraction `fraction`. `None` when no model is on.
#[allow(clippy::too_many_arguments)]
pub fn pair_time_step(
    pair: &DlvoPair,
    h: f64,
    ri: f64,
    rj: f64,
    gamma_i: f64,
    gamma_j: f64,
    temperature: f64,
    fraction: f64,
) -> Option<f64> {
    let length = interaction_length(pair, h, ri, rj)?;
    let mobility = 1.0 / gamma_i + 1.0 / gamma_j;
    let drift = pair.force(h, ri, rj).abs() * mobility;
    Some(largest_step(drift, BOLTZMANN * temperature * mobility, length, fraction))
}

/// Energy (k_B T above free particles) beyond which a gap counts as thermally inaccessible for
/// the `auto` step: the Boltzmann weight e^-30 = 1e-13 means no pair of a run gets there.
pub const DEFAULT_ACCESSIBLE_ENERGY_KT: f64 = 30.0;

/// The `auto` step of a species pair: the smallest [`pair_time_step`] over 400 log-spaced gaps
/// from the contact separation (0.165 nm) to `cutoff_gap` at which V(h) <= `accessible_energy_kt`
/// k_B T, i.e. over every gap a pair inside the interaction range can reach by Brownian motion
/// (pass `f64::INFINITY` to include all; a run that pushes pairs over a barrier must).
#[allow(clippy::too_many_arguments)]
pub fn auto_time_step(
    pair: &DlvoPair,
    ri: f64,
    rj: f64,
    gamma_i: f64,
    gamma_j: f64,
    temperature: f64,
    fraction: f64,
    cutoff_gap: f64,
    accessible_energy_kt: f64,
) -> Option<f64> {
    let kt = BOLTZMANN * temperature;
    let h_lo = CONTACT_SEPARATION;
    let h_hi = cutoff_gap.max(2.0 * h_lo);
    let n = 400;
    let mut gaps: Vec<f64> = (0..=n).map(|k| h_lo * (h_hi / h_lo).powf(k as f64 / n as f64)).collect();
    if let Some(hc) = pair.attraction.and_then(|a| a.jkr_cutoff_gap()) {
        gaps.push(hc); // where the vdW decay length is shortest above the JKR region
    }
    gaps.into_iter()
        .filter(|&h| pair.energy(h, ri, rj) <= accessible_energy_kt * kt)
        .filter_map(|h| pair_time_step(pair, h, ri, rj, gamma_i, gamma_j, temperature, fraction))
        .min_by(f64::total_cmp)
}
