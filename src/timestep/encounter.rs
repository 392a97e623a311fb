//! The encounter model: what a run does with a pair whose passage through a barrier the step
//! cannot resolve.
//!
//! At the Brownian step (1e-5..1e-4 s for 0.5 um cells) a pair moves by ~10 nm per step, while a
//! double-layer barrier is 1-10 nm wide: stepped explicitly, the barrier is mostly jumped over
//! and the capture rate is that of a pair without it (measured on main before this model: at
//! -16 mV, W = 23.5, a run made 25x the Smoluchowski-Fuchs merges). The step cannot see the
//! barrier, so the pair's fate inside the barrier's range is decided by the pair's own radial
//! problem instead.
//!
//! **The zone.** Beyond an edge gap h_o the step resolves the profile: over one rms relative
//! step sigma = sqrt(2 D dt) the energy changes by at most [`EDGE_TOLERANCE_KT`] k_B T, so the
//! explicit force there moves a pair by at most a twentieth of its noise. Inside h_o (down to
//! the capture gap h_a, where the pair is bonded in its primary minimum) the profile is replaced
//! by a partially absorbing (Robin) boundary at h_o: a pair whose step ends inside h_o is
//! captured with probability P, else reflected about h_o (Erban and Chapman, Phys. Biol. 4 (2007)
//! 16-28). The Robin rate is chosen so the steady two-body capture rate is exactly the one of
//! Smoluchowski's radial problem with the full profile, k = 4 pi D / integral_{r_a}^inf
//! exp(U)/r^2 dr (= k_fast / W for equal spheres): with the outside profile stepped explicitly,
//! the flux through the edge is kappa g(r_o) with (steady state, g = 1 far away)
//!     kappa = 4 pi D exp(U(r_o)) / I_in,   I_in = integral_{r_a}^{r_o} exp(U(r)) / r^2 dr,
//! per unit edge area kappa_s = kappa / (4 pi r_o^2). In a planar scene the relative motion is in
//! the plane: I_in = integral exp(U)/r dr and kappa_s = D exp(U(r_o)) / (r_o I_in).
//!
//! **Per-step probability.** A walk reflected at the edge keeps a uniform density there, and the
//! fraction of it that ends a step beyond the edge gives the flux c sqrt(D/(pi dt)); a capture
//! probability P per crossing therefore gives kappa_s = P sqrt(D/(pi dt)) to first order
//! (Erban and Chapman's P = kappa_s sqrt(pi dt / D)). The next order, measured with a 1D walk
//! (`tools/robin_calibration.py`: kappa_s sqrt(dt/D) = (P/sqrt(pi)) (1 + c P), c = 0.8 from
//! P = 0.01 to 0.3), is kept: P solves c P^2 + P = sqrt(pi) kappa_s sqrt(dt/D). Above
//! [`MAX_CAPTURE_PROBABILITY`] the zone is barely a barrier and the explicit step is used.
//!
//! Which pairs: only those with a barrier of at least [`MIN_BARRIER_KT`] and a primary well
//! inside it; a profile without a barrier (fast aggregation) keeps the explicit step, validated
//! for it, and one without a well (repulsive to contact) never captures.

use std::f64::consts::PI;

use crate::constants::BOLTZMANN;
use crate::theory::dlvo::{DlvoPair, profile_features};
use crate::theory::pair::PairLaw;
use crate::theory::quadrature;
use crate::theory::vdw::CONTACT_SEPARATION;

/// Largest energy change (k_B T) over one rms relative step at which the step resolves the
/// profile: the explicit drift is then at most a twentieth of the noise.
pub const EDGE_TOLERANCE_KT: f64 = 0.1;

/// Barriers below this (k_B T) are left to the explicit step.
pub const MIN_BARRIER_KT: f64 = 0.5;

/// Capture probability per crossing above which the zone is not used (the first-order
/// calibration is then off by more than the second-order term can mend).
pub const MAX_CAPTURE_PROBABILITY: f64 = 0.3;

/// Second-order coefficient of the calibration (module doc).
const CALIBRATION_C: f64 = 0.8;

/// What the step needs to know of a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairMotion {
    /// Radii (m).
    pub ri: f64,
    pub rj: f64,
    /// Relative diffusivity D = k_B T (1/gamma_i + 1/gamma_j) (m^2/s).
    pub diffusivity: f64,
    /// Temperature (K).
    pub temperature: f64,
    /// The step (s).
    pub dt: f64,
    /// Relative motion in a plane.
    pub planar: bool,
    /// Gap at which a pair is captured (bonded), m.
    pub capture_gap: f64,
    /// Gap beyond which the law is not evaluated, m.
    pub cutoff_gap: f64,
}

impl PairMotion {
    /// rms relative displacement along one axis over the step (m).
    pub fn rms_step(&self) -> f64 {
        (2.0 * self.diffusivity * self.dt).sqrt()
    }
}

/// The barrier a pair meets, for reports.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Barrier {
    pub height_kt: f64,
    pub gap_m: f64,
    /// Width (m) of the range where the energy is within 1 k_B T of the top.
    pub width_m: f64,
}

/// A pair's encounter zone (module doc).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EncounterZone {
    /// Edge gap h_o (m).
    pub edge_gap_m: f64,
    /// Capture gap h_a (m).
    pub capture_gap_m: f64,
    /// U(h_o) (k_B T).
    pub edge_energy_kt: f64,
    /// Robin rate per unit edge area kappa_s (m/s).
    pub surface_rate_m_per_s: f64,
    /// Capture probability per crossing at the step.
    pub capture_probability: f64,
}

/// How the step treats a pair's barrier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Encounter {
    /// No barrier of [`MIN_BARRIER_KT`] with a well inside it: the explicit step.
    NoBarrier,
    /// The barrier rises to contact: no well to be captured in, never captured.
    NoWell(Barrier),
    /// The step resolves the passage through the barrier: the explicit step.
    Resolved(Barrier),
    /// The zone would need a capture probability above [`MAX_CAPTURE_PROBABILITY`]: the explicit step.
    Weak(Barrier, f64),
    /// The encounter model decides.
    Zone(Barrier, EncounterZone),
}

impl Encounter {
    /// The zone, if the encounter model decides this pair.
    pub fn zone(&self) -> Option<&EncounterZone> {
        match self {
            Encounter::Zone(_, z) => Some(z),
            _ => None,
        }
    }

    /// The barrier, if the pair has one.
    pub fn barrier(&self) -> Option<Barrier> {
        match *self {
            Encounter::NoBarrier => None,
            Encounter::NoWell(b) | Encounter::Resolved(b) | Encounter::Weak(b, _) | Encounter::Zone(b, _) => Some(b),
        }
    }

    /// The treatment's name in summary.json: "no_barrier", "no_well", "resolved", "too_weak" or
    /// "encounter_model".
    pub fn treatment(&self) -> &'static str {
        match self {
            Encounter::NoBarrier => "no_barrier",
            Encounter::NoWell(_) => "no_well",
            Encounter::Resolved(_) => "resolved",
            Encounter::Weak(..) => "too_weak",
            Encounter::Zone(..) => "encounter_model",
        }
    }
}

fn energy_kt(law: &DlvoPair, m: &PairMotion, h: f64) -> f64 {
    law.energy(h, m.ri, m.rj) / (BOLTZMANN * m.temperature)
}

/// Largest energy change (k_B T) within one rms step either side of `h` (never below h_a).
fn step_variation(law: &DlvoPair, m: &PairMotion, h: f64) -> f64 {
    let s = m.rms_step();
    let u = energy_kt(law, m, h);
    let lo = energy_kt(law, m, (h - s).max(m.capture_gap));
    let hi = energy_kt(law, m, h + s);
    (u - lo).abs().max((hi - u).abs())
}

/// The barrier of `law` for `m`, if one of at least [`MIN_BARRIER_KT`] stands with a well inside it.
pub fn barrier(law: &DlvoPair, m: &PairMotion) -> Result<Barrier, Encounter> {
    // From the contact separation: the well may lie inside the capture gap (a JKR zone).
    let h_lo = CONTACT_SEPARATION.min(m.capture_gap);
    let features = profile_features(law, m.ri, m.rj, m.temperature, h_lo, m.cutoff_gap.max(2.0 * m.capture_gap));
    let Some(top) = features.barrier.filter(|b| b.energy_kt >= MIN_BARRIER_KT) else {
        return Err(Encounter::NoBarrier);
    };
    // Width: where U >= U_top - 1, found by bisection on each side.
    let edge = |mut inside: f64, mut outside: f64| {
        for _ in 0..100 {
            let mid = 0.5 * (inside + outside);
            if energy_kt(law, m, mid) >= top.energy_kt - 1.0 { inside = mid } else { outside = mid }
        }
        inside
    };
    let inner = if energy_kt(law, m, m.capture_gap) >= top.energy_kt - 1.0 { m.capture_gap } else { edge(top.gap_m, m.capture_gap) };
    let mut far = 2.0 * top.gap_m.max(m.capture_gap);
    while energy_kt(law, m, far) >= top.energy_kt - 1.0 && far < 1.0 {
        far *= 2.0;
    }
    let outer = edge(top.gap_m, far);
    let b = Barrier { height_kt: top.energy_kt, gap_m: top.gap_m, width_m: outer - inner };
    if features.barrier_at_contact {
        return Err(Encounter::NoWell(b));
    }
    Ok(b)
}

/// ln of the zone's resistance integral I_in (module doc) from h_a to `edge`, in m^-1 (3D) or
/// dimensionless (planar).
fn ln_resistance(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, edge: f64) -> Result<f64, String> {
    let sum = m.ri + m.rj;
    let shift = energy_kt(law, m, barrier_gap);
    let planar = m.planar;
    let mut f = |h: f64| {
        let w = if planar { 1.0 / (sum + h) } else { 1.0 / (sum + h).powi(2) };
        (energy_kt(law, m, h) - shift).exp() * w
    };
    let mut points = vec![m.capture_gap];
    // Log-spaced breakpoints keep the first pass from stepping over the barrier.
    for k in 1..40 {
        let h = m.capture_gap * (edge / m.capture_gap).powf(k as f64 / 40.0);
        points.push(h);
    }
    points.push(barrier_gap.clamp(m.capture_gap, edge));
    points.push(edge);
    points.sort_by(f64::total_cmp);
    points.dedup();
    let r = quadrature::integrate(&mut f, &points, 0.0, 1e-8, 20_000)?;
    Ok(shift + r.value.ln())
}

/// The capture probability per crossing that gives the Robin rate `surface_rate` (m/s) at the
/// step (module doc), or `None` above 1.
pub fn capture_probability(surface_rate: f64, diffusivity: f64, dt: f64) -> f64 {
    let x = PI.sqrt() * surface_rate * (dt / diffusivity).sqrt();
    // c P^2 + P - x = 0, the root without cancellation.
    2.0 * x / (1.0 + (1.0 + 4.0 * CALIBRATION_C * x).sqrt())
}

/// The edge gap (m) of `law` for `m` beyond its barrier: the smallest gap beyond which every
/// gap's [`step_variation`] is within [`EDGE_TOLERANCE_KT`], capped at the cutoff. Also returns
/// whether the passage through the barrier itself is resolved (the variation stays within the
/// tolerance from the capture-committed inside of the barrier, U_top - 3 k_B T, outwards).
pub fn edge_gap(law: &DlvoPair, m: &PairMotion, b: &Barrier) -> (f64, bool) {
    let s = m.rms_step();
    let spacing = (0.1 * s).min(0.05 * b.width_m.max(1e-12));
    let top = b.gap_m;
    let far = m.cutoff_gap.max(top);
    // Scan outwards from the barrier top; gaps grow by at most `spacing` (or 1 % far out).
    let mut h = top;
    let mut last_unresolved = None;
    while h < far {
        if step_variation(law, m, h) > EDGE_TOLERANCE_KT {
            last_unresolved = Some(h);
        }
        h += spacing.max(0.01 * h);
    }
    let edge = last_unresolved.map_or(top, |g| (g + spacing.max(0.01 * g)).min(far));
    if last_unresolved.is_some() {
        return (edge, false);
    }
    // Inside the top, down to where capture is committed.
    let u_top = b.height_kt;
    let mut h = top;
    while h > m.capture_gap && energy_kt(law, m, h) > u_top - 3.0 {
        if step_variation(law, m, h) > EDGE_TOLERANCE_KT {
            return (top, false);
        }
        h -= spacing.min(0.01 * h).max(1e-13);
    }
    (edge, true)
}

/// How the step treats the barrier of `law` for the pair `m`.
pub fn encounter(law: &DlvoPair, m: &PairMotion) -> Encounter {
    let b = match barrier(law, m) {
        Ok(b) => b,
        Err(e) => return e,
    };
    let (edge, resolved) = edge_gap(law, m, &b);
    if resolved {
        return Encounter::Resolved(b);
    }
    match zone_at(law, m, b.gap_m, edge) {
        Some(z) if z.capture_probability <= MAX_CAPTURE_PROBABILITY => Encounter::Zone(b, z),
        Some(z) => Encounter::Weak(b, z.capture_probability),
        None => Encounter::NoBarrier,
    }
}

/// The zone of `law` for `m` with its edge at `edge` (m), the barrier top at `barrier_gap`:
/// the edge energy, Robin rate and capture probability. `None` if the quadrature fails.
pub fn zone_at(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, edge: f64) -> Option<EncounterZone> {
    let ln_i = ln_resistance(law, m, barrier_gap, edge).ok()?;
    let r_o = m.ri + m.rj + edge;
    let u_o = energy_kt(law, m, edge);
    let geometric = if m.planar { r_o } else { r_o * r_o };
    let surface_rate = m.diffusivity * (u_o - ln_i).exp() / geometric;
    Some(EncounterZone {
        edge_gap_m: edge,
        capture_gap_m: m.capture_gap,
        edge_energy_kt: u_o,
        surface_rate_m_per_s: surface_rate,
        capture_probability: capture_probability(surface_rate, m.diffusivity, m.dt),
    })
}

/// The judgement in words, for the start of a run and `flocdem dlvo`: barrier height and width,
/// the step's rms relative move, and what the step does with the barrier.
pub fn describe(e: &Encounter, m: &PairMotion, w: Option<f64>) -> String {
    let step = format!("dt {:.3e} s moves a pair {:.3} nm rms", m.dt, 1e9 * m.rms_step());
    let w = w.map_or(String::new(), |w| format!(", W {w:.3e}"));
    let b = |b: &Barrier| format!("barrier {:.2} kT at {:.3} nm, {:.3} nm wide{w}", b.height_kt, 1e9 * b.gap_m, 1e9 * b.width_m);
    match e {
        Encounter::NoBarrier => format!("no barrier above {MIN_BARRIER_KT} kT: explicit step ({step})"),
        Encounter::NoWell(x) => format!("{}, rising to contact: no well to capture into, never captured ({step})", b(x)),
        Encounter::Resolved(x) => format!("{}: resolved by the step ({step})", b(x)),
        Encounter::Weak(x, p) => format!(
            "{}: not resolved ({step}), but too weak for the encounter model (capture probability {p:.3} per crossing above {MAX_CAPTURE_PROBABILITY}): explicit step",
            b(x)
        ),
        Encounter::Zone(x, z) => format!(
            "{}: not resolved ({step}); the encounter model captures a pair reaching the {:.3} nm edge with probability {:.3e} per crossing (Robin rate {:.3e} m/s from the radial problem) and reflects it otherwise",
            b(x),
            1e9 * z.edge_gap_m,
            z.capture_probability,
            z.surface_rate_m_per_s
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::dlvo::{Attraction, fuchs_stability_ratio};
    use crate::theory::edl::DoubleLayer;
    use crate::theory::vdw::VanDerWaals;

    const T: f64 = 298.15;

    fn law(zeta: f64, ionic_strength: f64) -> DlvoPair {
        let debye = 0.304e-9 / ionic_strength.sqrt();
        DlvoPair {
            attraction: Some(Attraction::Vdw(VanDerWaals::new(1e-20))),
            double_layer: Some(DoubleLayer::new(zeta, zeta, 1, 1.0 / debye, 78.5, T)),
        }
    }

    fn motion(dt: f64) -> PairMotion {
        let gamma = 6.0 * PI * 0.89e-3 * 0.5e-6;
        PairMotion {
            ri: 0.5e-6,
            rj: 0.5e-6,
            diffusivity: 2.0 * BOLTZMANN * T / gamma,
            temperature: T,
            dt,
            planar: false,
            capture_gap: CONTACT_SEPARATION,
            cutoff_gap: 1e-6,
        }
    }

    #[test]
    fn the_robin_rate_reproduces_the_fuchs_rate_of_the_whole_profile() {
        // Steady flux through the Robin edge in series with the free outside: 1/k = 1/(4 pi r_o^2
        // kappa_s exp(-U_o)) + integral_{r_o}^inf exp(U)/r^2 dr / (4 pi D); it must equal
        // W / (4 pi R D), W from the independent Fuchs quadrature.
        let l = law(-0.018, 0.0103);
        let m = motion(1e-4);
        let Encounter::Zone(_, z) = encounter(&l, &m) else { panic!("{:?}", encounter(&l, &m)) };
        let r = m.ri + m.rj;
        let r_o = r + z.edge_gap_m;
        let e = |h: f64| l.energy(h, m.ri, m.rj);
        let outside = fuchs_stability_ratio(&|h: f64| e(h + z.edge_gap_m), r_o, T, &[], 1e-10).unwrap().w / r_o;
        let inv_k = 1.0 / (4.0 * PI * r_o * r_o * z.surface_rate_m_per_s * (-z.edge_energy_kt).exp()) + outside / (4.0 * PI * m.diffusivity);
        let w = fuchs_stability_ratio(&e, r, T, &[1e-9, 2e-9, 4e-9], 1e-10).unwrap().w;
        let expected = 4.0 * PI * r * m.diffusivity / w;
        assert!((1.0 / inv_k / expected - 1.0).abs() < 1e-4, "k {:.5e} against {expected:.5e}", 1.0 / inv_k);
    }

    #[test]
    fn capture_probability_is_erban_chapmans_at_small_rates() {
        let (d, dt) = (1e-12, 1e-4);
        let kappa = 1e-9;
        let p = capture_probability(kappa, d, dt);
        assert!((p / (kappa * (PI * dt / d).sqrt()) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn a_narrow_barrier_at_the_brownian_step_gets_a_zone_and_a_tiny_step_resolves_it() {
        let l = law(-0.018, 0.0103);
        assert!(matches!(encounter(&l, &motion(1e-4)), Encounter::Zone(..)));
        assert!(matches!(encounter(&l, &motion(1e-12)), Encounter::Resolved(..)), "{:?}", encounter(&l, &motion(1e-12)));
        // Without charge there is no barrier.
        assert_eq!(encounter(&law(-1e-4, 0.0103), &motion(1e-4)), Encounter::NoBarrier);
    }
}
