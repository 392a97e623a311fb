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

use crate::theory::dlvo::DlvoPair;
use crate::theory::pair::PairLaw;
use crate::theory::vdw::CONTACT_SEPARATION;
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
        if let Some(vdw) = attraction.vdw()
            && jkr_gap.is_none_or(|hc| h >= hc) {
            length = length.min(vdw.force_decay_length(h, ri, rj));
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

/// Capture probability above which a pair's fate counts as decided for the `auto` step: at gaps
/// where a pair left alone would reach contact before escaping with probability >= 1 - 1e-3, the
/// step need not resolve the approach (the capture limiter of
/// [`super::surface_forces`] lands it in contact), and the encounter rate changes by at most
/// that 1e-3.
pub const DEFAULT_COMMITTED_CAPTURE: f64 = 1.0 - 1e-3;

/// Probability that a pair released at each of the increasing `gaps` (m) reaches contact (gap
/// `gaps[0]`) before escaping to infinity, for radial diffusion in V(h) (3D, no hydrodynamic
/// interaction): P(h) = I(h) / I(h_0), I(h) = integral_h^inf exp(V/kT) / (R + h')^2 dh'
/// (the splitting probability behind Fuchs's W). Trapezoid rule on the given gaps, the tail
/// beyond the last gap taken as free (V = 0 there: the gaps end at the cutoff).
pub fn capture_probabilities(energy_kt: &[f64], gaps: &[f64], sum_radii: f64) -> Vec<f64> {
    let shift = energy_kt.iter().copied().fold(0.0_f64, f64::max);
    let weight = |k: usize| (energy_kt[k] - shift).exp() / (sum_radii + gaps[k]).powi(2);
    let n = gaps.len();
    let mut tail = vec![0.0; n];
    tail[n - 1] = (-shift).exp() / (sum_radii + gaps[n - 1]);
    for k in (0..n - 1).rev() {
        tail[k] = tail[k + 1] + 0.5 * (weight(k) + weight(k + 1)) * (gaps[k + 1] - gaps[k]);
    }
    tail.iter().map(|t| t / tail[0]).collect()
}

/// The `auto` step of a species pair: the smallest [`pair_time_step`] over 400 log-spaced gaps
/// from the contact separation (0.165 nm) to `cutoff_gap` at which V(h) <= `accessible_energy_kt`
/// k_B T, i.e. over every gap a pair inside the interaction range can reach by Brownian motion
/// (pass `f64::INFINITY` to include all; a run that pushes pairs over a barrier must), and
/// with `committed_capture` = Some(p), only those whose outcome is still open: gaps from which
/// capture is certain to p (inside a barrier, deep in an attraction; [`DEFAULT_COMMITTED_CAPTURE`])
/// are left to the capture limiter, since resolving them resolves only the fall into the
/// primary minimum, not whether it happens. `None` resolves every gap (approach times).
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
    committed_capture: Option<f64>,
) -> Option<f64> {
    let kt = BOLTZMANN * temperature;
    let h_lo = CONTACT_SEPARATION;
    let h_hi = cutoff_gap.max(2.0 * h_lo);
    let n = 400;
    let mut gaps: Vec<f64> = (0..=n).map(|k| h_lo * (h_hi / h_lo).powf(k as f64 / n as f64)).collect();
    if let Some(hc) = pair.attraction.and_then(|a| a.jkr_cutoff_gap()) {
        gaps.push(hc); // where the vdW decay length is shortest above the JKR region
    }
    gaps.sort_by(f64::total_cmp);
    let energy_kt: Vec<f64> = gaps.iter().map(|&h| pair.energy(h, ri, rj) / kt).collect();
    let capture = capture_probabilities(&energy_kt, &gaps, ri + rj);
    gaps.iter()
        .zip(&energy_kt)
        .zip(&capture)
        .filter(|((_, v), p)| **v <= accessible_energy_kt && committed_capture.is_none_or(|c| **p < c))
        .filter_map(|((&h, _), _)| pair_time_step(pair, h, ri, rj, gamma_i, gamma_j, temperature, fraction))
        .min_by(f64::total_cmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capture_probability_without_interactions_is_r_over_r_plus_h() {
        // Free diffusion: P(h) = integral_{R+h}^inf ds/s^2 / integral_R^inf ds/s^2 = R / (R + h).
        let r = 1e-6;
        let gaps: Vec<f64> = (0..=2000).map(|k| 1e-9 * (300.0f64).powf(k as f64 / 2000.0) - 1e-9).collect();
        let zero = vec![0.0; gaps.len()];
        let p = capture_probabilities(&zero, &gaps, r);
        for (h, p) in gaps.iter().zip(&p) {
            let exact = r / (r + h);
            assert!((p - exact).abs() < 1e-6, "h = {h:e}: {p} against {exact}");
        }
    }

    #[test]
    fn a_barrier_makes_capture_from_outside_unlikely_and_from_inside_certain() {
        // 10 kT over 20 nm centred at 30 nm, on R = 1 um: outside the barrier a pair mostly
        // escapes, well inside it is captured.
        let r = 1e-6;
        let gaps: Vec<f64> = (0..=4000).map(|k| 300e-9 * k as f64 / 4000.0).collect();
        let v: Vec<f64> = gaps.iter().map(|h| 10.0 * (-((h - 30e-9) / 10e-9).powi(2)).exp()).collect();
        let p = capture_probabilities(&v, &gaps, r);
        let at = |h: f64| p[(h / 300e-9 * 4000.0).round() as usize];
        assert!(at(80e-9) < 0.01, "outside: {}", at(80e-9));
        assert!(at(2e-9) > 0.999, "inside: {}", at(2e-9));
        assert!(p.windows(2).all(|w| w[1] <= w[0] + 1e-15), "P falls with the gap");
    }
}
