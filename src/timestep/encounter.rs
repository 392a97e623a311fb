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
//! **The cutoff.** The step applies a pair's force only within its cutoff gap h_cut (where |F|
//! falls below the force tolerance), so the profile it applies outside the edge is
//! U'(h) = U(h) - U(h_cut) within h_cut and 0 beyond: van der Waals' algebraic tail is cut at
//! U_c = U(h_cut), which at 100 mM (a 1 nm Debye length, so a 212 nm cutoff for 0.5 um cells)
//! is -0.11 k_B T, and the density at the edge is exp(-U'_o), exp(U_c) = 0.90 of the whole
//! profile's. The Robin rate is therefore set for the profile the step applies: in series with
//! the outside resistance I'_out of U', the steady rate must be the whole profile's,
//! 1 / I = 1 / (I_in + I_out), so
//!     kappa = 4 pi D exp(U'_o) / (I_in + Delta I),   Delta I = I_out - I'_out
//!           = (1 - exp(-U_c)) integral_{h_o}^{h_cut} exp(U) / r^2 dr,
//! which is the formula above when nothing is cut (U_c = 0). Measured before this (22 Dec 2026,
//! 12 runs each of `src/validation/encounters.rs`'s cases): the 100 mM, -25 mV case (W 7.4e2)
//! gave 0.907 +- 0.018 of the two-body rate, the 1 mM, -10 mV case (W 1.4e3, cutoff 457 nm,
//! U_c = -0.018) 0.986 +- 0.020; with the force tolerance lowered to 1e-16 N (cutoff 690 nm)
//! the 100 mM case gave 1.020 +- 0.032 (six runs).
//!
//! **Per-step probability.** A walk reflected at the edge keeps a uniform density there, and the
//! fraction of it that ends a step beyond the edge gives the flux c sqrt(D/(pi dt)); a capture
//! probability P per crossing therefore gives kappa_s = P sqrt(D/(pi dt)) to first order
//! (Erban and Chapman's P = kappa_s sqrt(pi dt / D)). The next order, measured with a 1D walk
//! (`tools/robin_calibration.py`: kappa_s sqrt(dt/D) = (P/sqrt(pi)) (1 + c P), c = 0.8 from
//! P = 0.01 to 0.3), is kept: P solves c P^2 + P = sqrt(pi) kappa_s sqrt(dt/D). (A steady-state
//! remeasure, `tools/robin_steady.py`, gives c = 0.56-0.68 for P = 0.03-0.38 on one seed: the
//! Robin rate would then be 1-3 % low at P = 0.1-0.3; docs/benchmarks.md, "Slow coagulation at
//! 5 %". Not yet changed.) Above
//! [`MAX_CAPTURE_PROBABILITY`] the zone is barely a barrier and the explicit step is used.
//!
//! **Release (reversible wells).** A captured pair is bonded; it leaves the zone with a
//! probability p_off per step set by detailed balance, so the zone holds its Boltzmann weight
//! Z_b = integral_0^{h_o} 4 pi r^2 exp(-U) dh (planar: 2 pi r) in equilibrium. With the outside
//! density at the edge rho_o = exp(-U_o) (per unit density far away) the captures per step are
//! P rho_o M, M the mean volume one step carries into the edge's ball (`leak`: A_o sigma /
//! sqrt(2 pi) for an edge of area A_o flat on the step's scale, sigma the rms relative step
//! along one axis), and the releases p_off Z_b: so p_off = P exp(-U_o) M / Z_b. A released pair
//! is put outside the edge at y + xi, y uniform in the ball near its edge and xi a step, kept
//! when outside (`release_distance`): its density there is the chance that a step from there
//! ends inside, the distribution captures come from, so detailed balance holds position by
//! position, at any P. For a flat edge and small P this is Kramers' escape rate from the well
//! to the edge, p_off / dt = 4 pi D / (Z_b I_in). Below [`MIN_RELEASE_PROBABILITY`] a bond is
//! permanent (a deep primary minimum).
//!
//! **Secondary minima.** Beyond a barrier the profile may fall again, to a secondary minimum of
//! depth U_s at h_s inside the edge (at 100 mM, -25 mV and 0.5 um cells, 18.7 k_B T at 3.6 nm
//! behind a 15 k_B T barrier). Pairs reach it about as fast as uncharged ones reach contact and stay
//! there (hours at 100 mM): the steady primary rate k_fast / W holds only once it is filled, and a
//! zone that captured at that rate and reflected every other pair would show such a suspension
//! stable where its particles pair in secondary minima. So a zone which holds a secondary minimum
//! at least [`SECONDARY_REPORT_KT`] deep keeps it as a state of
//! its own ([`SecondaryZone`]), a reversible well between the barrier's top h_b and the edge: a pair
//! crossing the edge enters it with the probability of the Robin rate of the well's resistance
//! integral_{h_s}^{h_o} exp(U)/r^2 dr (capped at 1, as for a barrier-free well), is held within
//! the well's width at 1 k_B T about h_s (a constraint without friction: the surfaces are
//! nanometres apart), leaves through the edge with
//! p_off = P exp(-U_o) M / Z_s, Z_s = integral_{h_b}^{h_o} 4 pi r^2 exp(-U) dh, and crosses the
//! barrier into the primary minimum at Kramers' rate from a filled well, 4 pi D / (Z_s I_p),
//! I_p = integral_{h_a}^{h_s} exp(U)/r^2 dr (planar: 2 pi D, 2 pi r, 1/r). In steady state the
//! primary flux is then 4 pi D / I_p per unit bulk density less the well's small share of the
//! resistance, Fuchs' rate of the whole profile; from a random start the well fills first, as in the
//! radial problem solved in time. A primary minimum shallow enough to leave (near the critical
//! coagulation concentration, and at high salt with the Hamaker constants of cells, 1e-21 J) is
//! left back over the barrier into the secondary one, at Kramers' rate from the filled primary
//! well, 4 pi D / (Z_p I_p), Z_p = integral_{0}^{h_b} 4 pi r^2 exp(-U) dh: the two passages are in
//! detailed balance, Z_p k_release = Z_s k_transfer, and a pair leaves the zone only from the
//! secondary minimum, through the edge. (Before, such a zone released its bonds to the edge and
//! left the secondary minimum out, reporting it: 0.3 M, -12 mV, 0.5 um cells at 1e-21 J have a
//! 3.0 kT one at 2.4 nm behind an 11.8 kT barrier.)
//!
//! **Found inside.** A pair found inside the edge without having crossed it (a random start, a
//! push by a third particle) is decided once, captured with the splitting probability of its
//! gap ([`capture_from_inside`]), else put at the edge.
//!
//! Which pairs: those with a barrier of at least [`MIN_BARRIER_KT`] and a primary well inside
//! it, narrower than [`RESOLVED_WIDTH_STEPS`] rms steps (a wider one is crossed in several
//! explicit steps, its pairs substepped there, [`super::substeps`]), and those without such a barrier whose well is not resolved by the step and shallow
//! enough to release ([`Encounter::Well`]: no barrier, so P is the Robin rate's capped at 1,
//! which gives at most the rate of an absorbing edge); a profile with a deep barrier-free well
//! (fast aggregation) keeps the explicit step, validated for it, and one without a well
//! (repulsive to contact) never captures.

use std::f64::consts::PI;

use crate::constants::BOLTZMANN;
use crate::theory::dlvo::{DlvoPair, Extremum, fuchs_stability_ratio, profile_features};
use crate::theory::pair::PairLaw;
use crate::theory::quadrature;
use crate::theory::vdw::CONTACT_SEPARATION;
use super::substeps::FlankSubsteps;

/// Largest energy change (k_B T) over one rms relative step at which the step resolves the
/// profile: the explicit drift is then at most a twentieth of the noise.
pub const EDGE_TOLERANCE_KT: f64 = 0.1;

/// Barriers below this (k_B T) are left to the explicit step.
pub const MIN_BARRIER_KT: f64 = 0.5;

/// Barrier width (at 1 k_B T below its top, in rms relative steps) from which the explicit step
/// crosses the barrier in several steps and is used, whatever the edge tolerance says. The zone
/// of such a barrier would reach far out (0.27 um beyond contact for the slow-coagulation
/// case's 50 nm-wide barrier, 3.5 steps), and its reflecting edge then crowds a suspension like
/// hard spheres of that size: 1000 spheres at 2 % over 1 s gave 1.09 +- 0.04 of the two-body
/// rate and 4000 over 4 s 1.20 +- 0.06 with the zone, 0.96 +- 0.06 and 0.96 +- 0.06 with the
/// explicit step (17 Dec 2026). How the step crosses them: in substeps ([`super::substeps`]).
/// It was 2.5 while the explicit step crossed alone: with substeps, forward-flux sampling at the
/// default step gives 0.981 +- 0.014 of the radial problem for an 11.7 kT barrier 2.0 rms steps
/// wide (the zone gave 1.108 +- 0.021 of k_fast / W there) and 0.985 +- 0.025 for 17.2 kT at 1.5
/// (`flocdem validate --case explicit_barrier_w3e3_10uM_default_step`, `_w5e5_10uM_default_step`,
/// seeds 1-8; docs/benchmarks.md, "Barriers the step resolves"). Narrower barriers would need
/// more than 178 substeps; the zone takes them.
pub const RESOLVED_WIDTH_STEPS: f64 = 1.5;

/// Capture probability per crossing above which the zone is not used (the first-order
/// calibration is then off by more than the second-order term can mend).
pub const MAX_CAPTURE_PROBABILITY: f64 = 0.3;

/// Second-order coefficient of the calibration (module doc).
const CALIBRATION_C: f64 = 0.8;

/// Release probability per step below which a bond is permanent: 1e15 pair-steps (a million
/// bonds over a billion steps) would release fewer than one.
pub const MIN_RELEASE_PROBABILITY: f64 = 1e-15;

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

/// A barrier-free well, for reports.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Well {
    /// Depth at its bottom (k_B T, positive).
    pub depth_kt: f64,
    /// Gap of its bottom (m).
    pub gap_m: f64,
}

/// A pair's encounter zone (module doc).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EncounterZone {
    /// Edge gap h_o (m).
    pub edge_gap_m: f64,
    /// Capture gap h_a (m).
    pub capture_gap_m: f64,
    /// U(h_o) as the step applies it outside the edge (k_B T): the law's energy less its value
    /// at the cutoff gap, where the step's force stops (module doc, "The cutoff").
    pub edge_energy_kt: f64,
    /// Robin rate per unit edge area kappa_s (m/s).
    pub surface_rate_m_per_s: f64,
    /// Capture probability per crossing at the step.
    pub capture_probability: f64,
    /// ln of the zone's Boltzmann weight Z_b (ln m^3; planar ln m^2); with a secondary minimum,
    /// of the primary minimum's alone, Z_p, up to the barrier's top.
    pub ln_bound_weight: f64,
    /// Probability per step that a bonded pair leaves the zone (0: permanent); with a secondary
    /// minimum, that it crosses the barrier into that minimum (module doc, "Secondary minima").
    pub release_probability: f64,
    /// ln of the resistance integral I_in from h_a to h_o (module doc; -inf for an edge at the
    /// capture gap), the denominator of [`capture_from_inside`].
    #[serde(skip)]
    pub ln_resistance: f64,
    /// The secondary minimum the model holds pairs in, when the zone has one (module doc,
    /// "Secondary minima").
    pub secondary: Option<SecondaryZone>,
}

/// A secondary minimum beyond the barrier and inside the zone's edge, held as a state of its own
/// (module doc, "Secondary minima"): a pair crossing the edge enters it with
/// `capture_probability`, and a pair in it leaves through the edge with `release_probability`
/// per step or crosses the barrier into the primary minimum with `transfer_probability`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SecondaryZone {
    /// Depth at its bottom (k_B T, positive).
    pub depth_kt: f64,
    /// Gap h_s of its bottom (m).
    pub gap_m: f64,
    /// The gaps (m) within which a pair in it is held: where the energy is within 1 k_B T of the
    /// bottom (the well's thermal width), so that a held pair moves within the well rather than
    /// being held at one length.
    pub hold_gaps_m: (f64, f64),
    /// Probability per crossing of the edge that a pair enters it.
    pub capture_probability: f64,
    /// ln of its Boltzmann weight Z_s from the barrier's top to the edge (ln m^3; planar ln m^2).
    pub ln_weight: f64,
    /// Probability per step that a pair in it leaves through the edge (detailed balance).
    pub release_probability: f64,
    /// Its ln, not cut off at [`MIN_RELEASE_PROBABILITY`]: a load's speed-up
    /// ([`LoadedRelease`]) multiplies this.
    #[serde(skip)]
    pub ln_release_probability: f64,
    /// Probability per step that a pair in it crosses the barrier into the primary minimum
    /// (Kramers: dt 4 pi D / (Z_s I_p), I_p = integral_{h_a}^{h_s} exp(U)/r^2 dh; planar 2 pi D,
    /// exp(U)/r).
    pub transfer_probability: f64,
    /// The largest attraction on the well's outer flank, between h_s and the edge (N): a pair
    /// whose steady load pulls it apart harder than this is pulled off, as the well's tilted
    /// profile then has no minimum left ([`outer_flank_pull_off`]).
    pub pull_off_n: f64,
    /// ln of I_p, the resistance from the capture gap to h_s.
    #[serde(skip)]
    pub ln_resistance_in: f64,
    /// ln of the resistance from h_s to the edge.
    #[serde(skip)]
    pub ln_resistance_out: f64,
}

impl SecondaryZone {
    /// Mean time (s) a pair stays in it, at step `dt`, before it leaves or crosses over.
    pub fn mean_residence_s(&self, dt: f64) -> f64 {
        dt / (self.release_probability + self.transfer_probability)
    }
}

/// Where a free pair found inside a zone with a secondary minimum goes
/// ([`fate_from_inside`]): the probabilities of the primary and of the secondary minimum
/// (the rest is put at the edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsideFate {
    pub primary: f64,
    pub secondary: f64,
}

/// A secondary minimum beyond the barrier and inside the zone's edge. The zone captures into the
/// primary minimum at the steady rate and reflects every other pair, so no pair is ever held in
/// it: where it is deep, pairs would gather there (secondary-minimum aggregation) long before the
/// steady state the capture rate assumes. For reports.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SecondaryMinimum {
    /// Depth at its bottom (k_B T, positive).
    pub depth_kt: f64,
    /// Gap of its bottom (m).
    pub gap_m: f64,
    /// The stability ratio of reaching it from far away (3D; `None` in a plane): Fuchs' integral
    /// from its bottom out, (r_i + r_j) integral_{h_s}^inf exp(U) / r^2 dh. Near 1: pairs
    /// reach it about as fast as uncharged ones reach contact.
    pub stability_ratio: Option<f64>,
    /// Mean time (s) a pair at its bottom takes to diffuse out to the cutoff gap, reflected at
    /// the barrier's top ([`mean_first_passage`]).
    pub mean_stay_s: f64,
}

/// Shallower secondary minima than this (k_B T) are not reported: a pair spends little more time
/// in one than in as much free volume.
pub const SECONDARY_REPORT_KT: f64 = 2.0;

impl EncounterZone {
    /// Mean time (s) a captured pair stays, at step `dt`; infinite for a permanent bond.
    pub fn mean_residence_s(&self, dt: f64) -> f64 {
        if self.release_probability > 0.0 { dt / self.release_probability } else { f64::INFINITY }
    }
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
    /// No barrier, but a well the step does not resolve and shallow enough to release: the
    /// encounter model decides captures and releases.
    Well(Well, EncounterZone),
    /// What the encounter model would decide (a barrier, or a well if `None`), left to the explicit
    /// step because the scene switched the model off (`run.encounter_model = false`).
    Off(Option<Barrier>),
}

impl Encounter {
    /// The zone, if the encounter model decides this pair.
    pub fn zone(&self) -> Option<&EncounterZone> {
        match self {
            Encounter::Zone(_, z) | Encounter::Well(_, z) => Some(z),
            _ => None,
        }
    }

    /// The barrier, if the pair has one.
    pub fn barrier(&self) -> Option<Barrier> {
        match *self {
            Encounter::NoBarrier | Encounter::Well(..) | Encounter::Off(None) => None,
            Encounter::NoWell(b) | Encounter::Resolved(b) | Encounter::Weak(b, _) | Encounter::Zone(b, _) | Encounter::Off(Some(b)) => Some(b),
        }
    }

    /// The treatment's name in summary.json: "no_barrier", "no_well", "resolved", "too_weak",
    /// "encounter_model" or "reversible_well".
    pub fn treatment(&self) -> &'static str {
        match self {
            Encounter::NoBarrier => "no_barrier",
            Encounter::NoWell(_) => "no_well",
            Encounter::Resolved(_) => "resolved",
            Encounter::Weak(..) => "too_weak",
            Encounter::Zone(..) => "encounter_model",
            Encounter::Well(..) => "reversible_well",
            Encounter::Off(_) => "encounter_model_off",
        }
    }

    /// This judgement with the encounter model switched off: what it would decide is left to
    /// the explicit step.
    pub fn without_model(self) -> Encounter {
        match self {
            Encounter::Zone(b, _) => Encounter::Off(Some(b)),
            Encounter::Well(..) => Encounter::Off(None),
            other => other,
        }
    }
}

/// The pair's energy at gap `h` in k_B T.
pub(super) fn energy_kt(law: &DlvoPair, m: &PairMotion, h: f64) -> f64 {
    law.energy(h, m.ri, m.rj) / (BOLTZMANN * m.temperature)
}

/// The gap between `inside` (where the energy is at least `level` kT) and `outside` (where it
/// is below) at which it falls to `level`, by bisection: the last gap found at or above it.
pub(super) fn gap_at_level(law: &DlvoPair, m: &PairMotion, level: f64, mut inside: f64, mut outside: f64) -> f64 {
    for _ in 0..100 {
        let mid = 0.5 * (inside + outside);
        if energy_kt(law, m, mid) >= level { inside = mid } else { outside = mid }
    }
    inside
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
    let edge = |inside: f64, outside: f64| gap_at_level(law, m, top.energy_kt - 1.0, inside, outside);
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
    ln_resistance_from(law, m, barrier_gap, m.capture_gap, edge)
}

/// ln of integral_{from}^{edge} exp(U) / r^2 dh (planar: / r), the part of I_in beyond `from`.
fn ln_resistance_from(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, from: f64, edge: f64) -> Result<f64, String> {
    let sum = m.ri + m.rj;
    let shift = energy_kt(law, m, barrier_gap.clamp(from, edge));
    let planar = m.planar;
    let mut f = |h: f64| {
        let w = if planar { 1.0 / (sum + h) } else { 1.0 / (sum + h).powi(2) };
        (energy_kt(law, m, h) - shift).exp() * w
    };
    let mut points = vec![from];
    // Log-spaced breakpoints keep the first pass from stepping over the barrier.
    for k in 1..40 {
        let h = m.capture_gap * (edge / m.capture_gap).powf(k as f64 / 40.0);
        if h > from {
            points.push(h);
        }
    }
    points.push(barrier_gap.clamp(from, edge));
    points.push(edge);
    points.sort_by(f64::total_cmp);
    points.dedup();
    let r = quadrature::integrate(&mut f, &points, 0.0, 1e-8, 20_000)?;
    Ok(shift + r.value.ln())
}

/// The probability that a pair found inside its zone at gap `h` (a random start, or pushed in
/// by a third particle) is captured before it leaves through the edge: the splitting
/// probability of the pair's radial problem with the full profile,
///     pi(h) = integral_h^{h_o} exp(U)/r^2 dr / integral_{h_a}^{h_o} exp(U)/r^2 dr
/// (planar: / r), 1 at the capture gap and 0 at the edge. A pair inside moves without force
/// (the zone has no profile), so deciding it per step at the crossing probability P would give
/// it a chance on every step it spends there: from a random start at 2 % volume, ~80 pairs per
/// 1000 spheres sit in a 230 nm-wide zone for ~180 steps each, which made the slow-coagulation
/// case 1.29x its two-body rate (17 Dec 2026). `None` if a quadrature fails.
pub fn capture_from_inside(law: &DlvoPair, m: &PairMotion, zone: &EncounterZone, barrier_gap: f64, h: f64) -> Option<f64> {
    let edge = zone.edge_gap_m;
    if h <= m.capture_gap {
        return Some(1.0);
    }
    if h >= edge {
        return Some(0.0);
    }
    let beyond = ln_resistance_from(law, m, barrier_gap, h, edge).ok()?;
    Some((beyond - zone.ln_resistance).exp().clamp(0.0, 1.0))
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
        Err(Encounter::NoBarrier) => return well(law, m).unwrap_or(Encounter::NoBarrier),
        Err(e) => return e,
    };
    let (edge, resolved) = edge_gap(law, m, &b);
    if resolved || b.width_m >= RESOLVED_WIDTH_STEPS * m.rms_step() {
        return Encounter::Resolved(b);
    }
    match zone_at(law, m, b.gap_m, edge) {
        Some(z) if z.capture_probability <= MAX_CAPTURE_PROBABILITY => Encounter::Zone(b, z),
        Some(z) => Encounter::Weak(b, z.capture_probability),
        None => Encounter::NoBarrier,
    }
}

/// [`encounter`] as a run judges the pair: with the encounter model off (`model` false, the
/// scene's `run.encounter_model`), what the model would decide is left to the explicit step.
pub fn judge(law: &DlvoPair, m: &PairMotion, model: bool) -> Encounter {
    let e = encounter(law, m);
    if model { e } else { e.without_model() }
}

/// The secondary minimum that the zone of the judgement `e` (of `law` for `m`) holds and does not
/// model: beyond its barrier, inside its edge and at least [`SECONDARY_REPORT_KT`] deep, with its
/// depth, gap, the stability ratio of reaching it and the mean time a pair stays in it
/// ([`SecondaryMinimum`]). `None` for any other judgement. For reports: computed once per species
/// pair at the start, kept beside the judgement, not in the zone the step copies.
pub fn unmodelled_secondary(law: &DlvoPair, m: &PairMotion, e: &Encounter) -> Option<SecondaryMinimum> {
    let Encounter::Zone(b, zone) = e else { return None };
    if zone.secondary.is_some() {
        return None; // held as a state of its own
    }
    let bottom = secondary_bottom(law, m, b.gap_m, zone.edge_gap_m)?;
    let sum = m.ri + m.rj;
    // Fuchs' integral from the minimum out: the profile moved to start there, for radii summing
    // to sum + h_s, and back to the contact's scale.
    let moved = |x: f64| law.energy(bottom.gap_m + x, m.ri, m.rj);
    let stability_ratio = (!m.planar)
        .then(|| fuchs_stability_ratio(&moved, sum + bottom.gap_m, m.temperature, &[], 1e-8).ok())
        .flatten()
        .map(|w| w.w * sum / (sum + bottom.gap_m));
    let u = |h: f64| energy_kt(law, m, h);
    let far = m.cutoff_gap.max(2.0 * b.gap_m);
    let mean_stay_s = mean_first_passage(&u, sum, m.planar, m.diffusivity, (b.gap_m, bottom.gap_m, far));
    Some(SecondaryMinimum { depth_kt: -bottom.energy_kt, gap_m: bottom.gap_m, stability_ratio, mean_stay_s })
}

/// Mean first-passage time (s) of the radial problem with energy `u` (k_B T, of the gap) and
/// relative diffusivity `d` (m^2/s) for centre distance `sum` + gap: from the gap `start` out to
/// `exit`, reflected at `reflect` (gaps in m, reflect <= start < exit),
///     tau = integral_{start}^{exit} exp(U(h)) / (D g(h)) integral_{reflect}^{h} g exp(-U) dh' dh,
/// g = 4 pi r^2 (planar 2 pi r). Trapezoids on 4000 log-spaced gaps (a few parts in 1e5 on a
/// smooth profile), the inner integral carried scaled by exp(U) so that no exponential
/// overflows while neighbouring gaps differ by less than about 700 k_B T.
pub fn mean_first_passage(u: &dyn Fn(f64) -> f64, sum: f64, planar: bool, d: f64, (reflect, start, exit): (f64, f64, f64)) -> f64 {
    let gaps = passage_gaps(reflect, exit, 4000);
    let energies: Vec<f64> = gaps.iter().map(|&h| u(h)).collect();
    first_passage_on(&gaps, &energies, sum, planar, d, start)
}

/// `n` + 1 log-spaced gaps from `reflect` to `exit` (m), for [`first_passage_on`].
fn passage_gaps(reflect: f64, exit: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| reflect * (exit / reflect).powf(k as f64 / n as f64)).collect()
}

/// [`mean_first_passage`] on the `energies` (k_B T) at `gaps` (m, increasing from the
/// reflecting gap to the exit), from gap `start`.
fn first_passage_on(gaps: &[f64], energies: &[f64], sum: f64, planar: bool, d: f64, start: f64) -> f64 {
    let g = |h: f64| if planar { 2.0 * PI * (sum + h) } else { 4.0 * PI * (sum + h).powi(2) };
    // scaled(h) = exp(U(h)) integral_{reflect}^{h} g exp(-U) (trapezoids), carried from gap to gap
    // as exp(U_new - U_old) (scaled + g_old dh / 2) + g_new dh / 2: no exponential of the
    // profile's whole range, which a load's tilt widens (by 220 k_B T at 9 pN over a 100 nm
    // flank; past f64's 709 for a deeper well under a longer one). Then the outer integral of
    // scaled / (D g) from `start`.
    let mut scaled = 0.0;
    let mut tau = 0.0;
    let mut previous: Option<(f64, f64, f64)> = None; // (gap, energy, outer integrand)
    for (&h, &e) in gaps.iter().zip(energies) {
        if let Some((h0, e0, _)) = previous {
            scaled = (e - e0).exp() * (scaled + 0.5 * g(h0) * (h - h0)) + 0.5 * g(h) * (h - h0);
        }
        let outer = scaled / (d * g(h));
        if let Some((h0, _, o0)) = previous
            && h0 >= start
        {
            tau += 0.5 * (outer + o0) * (h - h0);
        }
        previous = Some((h, e, outer));
    }
    tau
}

/// Loads at which [`LoadedRelease`] tabulates its speed-up: k / (LOAD_POINTS - 1) of the
/// pull-off, k = 0 .. LOAD_POINTS - 1.
pub const LOAD_POINTS: usize = 17;

/// How a steady load F (N) pulling a held pair apart speeds its release from a secondary
/// minimum: the factor T(0) / T(F), T(F) the mean first passage from the well's bottom h_s out to
/// the zone's edge in the tilted profile U(h) - F (h - h_s), reflected at the barrier's top
/// ([`mean_first_passage`]). At and beyond the pull-off F_max (the largest attraction on the
/// outer flank, [`outer_flank_pull_off`]) the tilted profile keeps no minimum: the pair is pulled
/// off. The zone's release rate at zero load comes from detailed balance (module doc); under a
/// load it is multiplied by this factor, which carries the tilt's whole effect on the passage
/// time (the well's shape included, not a Bell-Evans exponential) but leaves the entries into the
/// well at their zero-load rate and a compressive load's push towards the barrier unmodelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadedRelease {
    /// F_max (N).
    pub pull_off_n: f64,
    /// ln T(0) - ln T(F) at the tabulated loads.
    ln_speedup: [f64; LOAD_POINTS],
}

impl LoadedRelease {
    /// The table for the secondary minimum `s` of `law` for `m`, behind the barrier's top at
    /// `barrier_gap`, inside the edge at `edge` (m).
    pub fn new(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, s: &SecondaryZone, edge: f64) -> LoadedRelease {
        let kt = BOLTZMANN * m.temperature;
        // 1000 gaps: the ln ratios are within 3e-5 of the unit test's own 20 000-gap quadrature
        // (4000 gaps: 8e-6), at a quarter of the cost; computed once per bin of radii.
        let gaps = passage_gaps(barrier_gap, edge, 1000);
        let energies: Vec<f64> = gaps.iter().map(|&h| energy_kt(law, m, h)).collect();
        let passage = |load: f64| {
            let tilted: Vec<f64> = gaps.iter().zip(&energies).map(|(&h, &e)| e - load * (h - s.gap_m) / kt).collect();
            first_passage_on(&gaps, &tilted, m.ri + m.rj, m.planar, m.diffusivity, s.gap_m).ln()
        };
        let at_rest = passage(0.0);
        let mut ln_speedup = [0.0; LOAD_POINTS];
        for (k, x) in ln_speedup.iter_mut().enumerate().skip(1) {
            *x = (at_rest - passage(s.pull_off_n * k as f64 / (LOAD_POINTS - 1) as f64)).max(0.0);
        }
        LoadedRelease { pull_off_n: s.pull_off_n, ln_speedup }
    }

    /// ln of the factor by which a steady load `load` (N; > 0 pulling apart) multiplies the release
    /// rate: linear in the load between the tabulated ones, 0 for none or a compressive one;
    /// `None` at or beyond the pull-off.
    pub fn ln_speedup(&self, load: f64) -> Option<f64> {
        if load >= self.pull_off_n {
            return None;
        }
        let x = (load.max(0.0) / self.pull_off_n) * (LOAD_POINTS - 1) as f64;
        let k = (x as usize).min(LOAD_POINTS - 2);
        let f = x - k as f64;
        Some(self.ln_speedup[k] + f * (self.ln_speedup[k + 1] - self.ln_speedup[k]))
    }
}

/// The reversible well of a barrier-free `law` for `m`, if its release probability is at least
/// [`MIN_RELEASE_PROBABILITY`]: the edge is the smallest gap beyond which every gap's
/// [`step_variation`] is within [`EDGE_TOLERANCE_KT`] (scanned out from the capture gap to two
/// rms steps beyond the cutoff), or the capture gap itself when the step resolves the profile
/// beyond it (a JKR well inside h_c: every step ending inside is bonded, P = 1).
fn well(law: &DlvoPair, m: &PairMotion) -> Option<Encounter> {
    let h_lo = CONTACT_SEPARATION.min(m.capture_gap);
    let s = m.rms_step();
    let far = m.cutoff_gap.max(m.capture_gap) + 2.0 * s;
    let bottom = profile_features(law, m.ri, m.rj, m.temperature, h_lo, far).primary_minimum?;
    if bottom.energy_kt >= 0.0 {
        return None;
    }
    let spacing = 0.1 * s;
    let mut h = m.capture_gap;
    let mut last_unresolved = None;
    while h < far {
        if step_variation(law, m, h) > EDGE_TOLERANCE_KT {
            last_unresolved = Some(h);
        }
        h += spacing.max(0.01 * h);
    }
    let edge = last_unresolved.map_or(m.capture_gap, |g| g + spacing.max(0.01 * g));
    let zone = zone_at(law, m, m.capture_gap, edge)?;
    (zone.release_probability > 0.0).then_some(Encounter::Well(Well { depth_kt: -bottom.energy_kt, gap_m: bottom.gap_m }, zone))
}

/// ln of the Boltzmann weight integral_{from}^{edge} g exp(-U) dh, g = 4 pi r^2 (planar 2 pi r):
/// the zone's Z_b from contact (`from` 0), a secondary minimum's Z_s from the barrier's top.
fn ln_weight_between(law: &DlvoPair, m: &PairMotion, from: f64, edge: f64) -> Result<f64, String> {
    let sum = m.ri + m.rj;
    let mut points = vec![from, CONTACT_SEPARATION.min(edge), m.capture_gap.min(edge)];
    for k in 0..=40 {
        points.push(m.capture_gap.min(edge) * (edge / m.capture_gap.min(edge)).powf(k as f64 / 40.0));
        if from > 0.0 {
            points.push(from * (edge / from).powf(k as f64 / 40.0));
        }
    }
    points.retain(|&h| h >= from && h <= edge);
    points.sort_by(f64::total_cmp);
    points.dedup();
    let shift = points.iter().map(|&h| -energy_kt(law, m, h)).fold(f64::NEG_INFINITY, f64::max);
    let planar = m.planar;
    let mut f = |h: f64| {
        let r = sum + h;
        let g = if planar { 2.0 * PI * r } else { 4.0 * PI * r * r };
        g * (-energy_kt(law, m, h) - shift).exp()
    };
    let r = quadrature::integrate(&mut f, &points, 0.0, 1e-8, 20_000)?;
    Ok(shift + r.value.ln())
}

/// How the cutoff gap h_cut (beyond which the step applies no force) changes the outside of an
/// edge at `edge` (m): U_c = U(h_cut) in k_B T (U(h_o) if h_cut <= h_o: the step applies nothing
/// outside), and Delta I = (1 - exp(-U_c)) integral_{h_o}^{h_cut} exp(U)/r^2 dh (planar: / r),
/// the outside resistance of the whole profile less that of the profile the step applies
/// (module doc, "The cutoff").
fn cutoff_truncation(law: &DlvoPair, m: &PairMotion, edge: f64) -> Result<(f64, f64), String> {
    if m.cutoff_gap <= edge {
        return Ok((energy_kt(law, m, edge), 0.0));
    }
    let u_c = energy_kt(law, m, m.cutoff_gap);
    let outside = ln_resistance_from(law, m, edge, edge, m.cutoff_gap)?.exp();
    Ok((u_c, -(-u_c).exp_m1() * outside))
}

/// The zone of `law` for `m` with its edge at `edge` (m), the barrier top at `barrier_gap` (the
/// capture gap for a barrier-free well): the edge energy, Robin rate, capture probability (at
/// most 1), Boltzmann weight and release probability, and the secondary minimum it holds pairs
/// in ([`secondary_zone`]) when its primary bond is permanent. `None` if a quadrature fails.
pub fn zone_at(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, edge: f64) -> Option<EncounterZone> {
    // An edge at the capture gap has no inside to resist: every crossing is captured.
    let ln_i = if edge > m.capture_gap { ln_resistance(law, m, barrier_gap, edge).ok()? } else { f64::NEG_INFINITY };
    let ln_z = ln_weight_between(law, m, 0.0, edge).ok()?;
    let rates = edge_rates(law, m, ln_i, ln_z, edge)?;
    let mut zone = EncounterZone {
        edge_gap_m: edge,
        capture_gap_m: m.capture_gap,
        edge_energy_kt: rates.edge_energy_kt,
        surface_rate_m_per_s: rates.surface_rate,
        capture_probability: rates.capture,
        ln_bound_weight: ln_z,
        release_probability: rates.release,
        ln_resistance: ln_i,
        secondary: None,
    };
    if barrier_gap > m.capture_gap {
        zone.secondary = secondary_zone(law, m, barrier_gap, edge);
    }
    // With a secondary minimum, a pair leaving the primary one crosses the barrier into it
    // (module doc, "Secondary minima"): at Kramers' rate from the filled primary well,
    // dt 4 pi D / (Z_p I_p), Z_p its weight up to the barrier's top, so that
    // Z_p p_release = Z_s p_transfer (detailed balance between the two minima).
    if let Some(s) = zone.secondary {
        let ln_z_p = ln_weight_between(law, m, 0.0, barrier_gap).ok()?;
        let release = (passage_flux(m).ln() - ln_z_p - s.ln_resistance_in).exp().min(1.0);
        zone.ln_bound_weight = ln_z_p;
        zone.release_probability = if release >= MIN_RELEASE_PROBABILITY { release } else { 0.0 };
    }
    Some(zone)
}

/// dt 4 pi D (planar dt 2 pi D), the flux factor of the passages over a barrier between two
/// filled wells (m^3 per m, planar m^2).
fn passage_flux(m: &PairMotion) -> f64 {
    (if m.planar { 2.0 * PI } else { 4.0 * PI }) * m.diffusivity * m.dt
}

/// What an edge at `edge` (m) with inside resistance `ln_i` (ln I_in) and Boltzmann weight
/// `ln_z` (ln Z) does at the step (module doc).
struct EdgeRates {
    /// U(h_o) as the step applies it (k_B T).
    edge_energy_kt: f64,
    /// Robin rate per unit edge area (m/s).
    surface_rate: f64,
    /// Capture probability per crossing (at most 1).
    capture: f64,
    /// Release probability per step (0 below [`MIN_RELEASE_PROBABILITY`]).
    release: f64,
    /// Its ln, not cut off.
    ln_release: f64,
}

fn edge_rates(law: &DlvoPair, m: &PairMotion, ln_i: f64, ln_z: f64, edge: f64) -> Option<EdgeRates> {
    let r_o = m.ri + m.rj + edge;
    // The outside as the step applies it: U - U(h_cut) within the cutoff gap (module doc).
    let (u_cut, delta) = cutoff_truncation(law, m, edge).ok()?;
    let u_o = energy_kt(law, m, edge) - u_cut;
    // ln (I_in + Delta I); a truncation that takes away more resistance than the inside holds
    // leaves no finite Robin rate (an absorbing edge, P = 1).
    let ln_denominator = if delta == 0.0 {
        ln_i
    } else if ln_i == f64::NEG_INFINITY {
        f64::NAN
    } else {
        let x = delta * (-ln_i).exp();
        if x > -1.0 { ln_i + x.ln_1p() } else { f64::NAN }
    };
    let geometric = if m.planar { r_o } else { r_o * r_o };
    let surface_rate = if ln_denominator.is_nan() { f64::INFINITY } else { m.diffusivity * (u_o - ln_denominator).exp() / geometric };
    let capture = if surface_rate.is_finite() { capture_probability(surface_rate, m.diffusivity, m.dt).min(1.0) } else { 1.0 };
    // p_off = P exp(-U_o) M / Z_b, in logs (Z_b may pass f64's range).
    let ln_release = capture.ln() - u_o + leak(r_o, m.rms_step(), m.planar).ln() - ln_z;
    let release = ln_release.exp().min(1.0);
    Some(EdgeRates {
        edge_energy_kt: u_o,
        surface_rate,
        capture,
        release: if release >= MIN_RELEASE_PROBABILITY { release } else { 0.0 },
        ln_release,
    })
}

/// The bottom of the secondary minimum of `law` for `m` beyond the barrier's top at
/// `barrier_gap` and inside the edge at `edge` (m), if it is at least [`SECONDARY_REPORT_KT`]
/// deep: the one a zone holds ([`secondary_zone`]) or reports ([`unmodelled_secondary`]).
fn secondary_bottom(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, edge: f64) -> Option<Extremum> {
    let far = m.cutoff_gap.max(2.0 * barrier_gap);
    let bottom = profile_features(law, m.ri, m.rj, m.temperature, CONTACT_SEPARATION.min(m.capture_gap), far).secondary_minimum?;
    (bottom.gap_m > barrier_gap && bottom.gap_m < edge && -bottom.energy_kt >= SECONDARY_REPORT_KT).then_some(bottom)
}

/// The secondary minimum of `law` for `m` between the barrier's top at `barrier_gap` and the
/// zone's edge at `edge`, held as a state of its own (module doc, "Secondary minima"), if one at
/// least [`SECONDARY_REPORT_KT`] deep lies there. `None` if a quadrature fails.
pub fn secondary_zone(law: &DlvoPair, m: &PairMotion, barrier_gap: f64, edge: f64) -> Option<SecondaryZone> {
    let bottom = secondary_bottom(law, m, barrier_gap, edge)?;
    let h_s = bottom.gap_m;
    let ln_in = ln_resistance_from(law, m, barrier_gap, m.capture_gap, h_s).ok()?;
    let ln_out = ln_resistance_from(law, m, h_s, h_s, edge).ok()?;
    let ln_z = ln_weight_between(law, m, barrier_gap, edge).ok()?;
    let rates = edge_rates(law, m, ln_out, ln_z, edge)?;
    // The well's thermal width, found by bisection on each side (`gap_at_level` keeps the gap
    // on the side where the energy is at least the level: here the outside of the well).
    let level = bottom.energy_kt + 1.0;
    let inner = if energy_kt(law, m, barrier_gap) > level { gap_at_level(law, m, level, barrier_gap, h_s) } else { barrier_gap };
    let outer = if energy_kt(law, m, edge) > level { gap_at_level(law, m, level, edge, h_s) } else { edge };
    let transfer = (passage_flux(m).ln() - ln_z - ln_in).exp().min(1.0);
    Some(SecondaryZone {
        depth_kt: -bottom.energy_kt,
        gap_m: h_s,
        hold_gaps_m: (inner, outer),
        capture_probability: rates.capture,
        ln_weight: ln_z,
        release_probability: rates.release,
        ln_release_probability: rates.ln_release,
        transfer_probability: if transfer >= MIN_RELEASE_PROBABILITY { transfer } else { 0.0 },
        pull_off_n: outer_flank_pull_off(law, m, h_s, edge),
        ln_resistance_in: ln_in,
        ln_resistance_out: ln_out,
    })
}

/// The largest attraction (N, >= 0) of `law` for `m` on the outer flank of a well whose bottom
/// is at `bottom`, up to `edge` (m): max over h in [bottom, edge] of dU/dh. Under a steady load
/// F pulling the pair apart the well becomes U(h) - F h, which keeps a minimum only while F is
/// below this. Sampled at 256 gaps evenly in ln h, then refined by golden-section search on the
/// bracket of the largest sample (dU/dh has one maximum on a DLVO flank: the attraction's
/// inflection).
pub fn outer_flank_pull_off(law: &DlvoPair, m: &PairMotion, bottom: f64, edge: f64) -> f64 {
    let pull = |h: f64| -law.force(h, m.ri, m.rj);
    const SAMPLES: usize = 256;
    let ratio = (edge / bottom).ln() / (SAMPLES - 1) as f64;
    let gap = |k: usize| if k + 1 == SAMPLES { edge } else { bottom * (ratio * k as f64).exp() };
    let best = (0..SAMPLES).max_by(|&a, &b| pull(gap(a)).total_cmp(&pull(gap(b)))).unwrap_or(0);
    let (mut lo, mut hi) = (gap(best.saturating_sub(1)), gap((best + 1).min(SAMPLES - 1)));
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (a, b) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
        if pull(a) > pull(b) { hi = b } else { lo = a }
    }
    pull(0.5 * (lo + hi)).max(pull(gap(best))).max(0.0)
}

/// Where a free pair found inside `zone` at gap `h` goes when the zone holds a secondary minimum
/// (`None` without one: [`capture_from_inside`] decides): inside the minimum's bottom, into the
/// primary minimum with the splitting probability integral_h^{h_s} exp(U)/r^2 dh / I_p, else into
/// the secondary; beyond it, into the secondary with integral_h^{h_o} / integral_{h_s}^{h_o},
/// else to the edge. `None` also if a quadrature fails.
pub fn fate_from_inside(law: &DlvoPair, m: &PairMotion, zone: &EncounterZone, barrier_gap: f64, h: f64) -> Option<InsideFate> {
    let s = zone.secondary?;
    if h <= m.capture_gap {
        return Some(InsideFate { primary: 1.0, secondary: 0.0 });
    }
    if h >= zone.edge_gap_m {
        return Some(InsideFate { primary: 0.0, secondary: 0.0 });
    }
    if h < s.gap_m {
        let primary = (ln_resistance_from(law, m, barrier_gap, h, s.gap_m).ok()? - s.ln_resistance_in).exp().clamp(0.0, 1.0);
        return Some(InsideFate { primary, secondary: 1.0 - primary });
    }
    let secondary = (ln_resistance_from(law, m, h, h, zone.edge_gap_m).ok()? - s.ln_resistance_out).exp().clamp(0.0, 1.0);
    Some(InsideFate { primary: 0.0, secondary })
}

/// The mean volume (m^3; planar m^2) that one step of rms `sigma` per axis carries out of a
/// ball (planar: a disc) of radius `radius`: M = integral over the ball of Pr(y + xi outside),
/// which by the kernel's symmetry is also the volume it carries in from outside (module doc).
/// A half-space gives area x sigma / sqrt(2 pi); the ball's curvature changes that at second
/// order in sigma / radius. Nested Simpson over the depth (to 10 sigma) and the direction of
/// the step: along a ray at angle theta to the outward radius from y at distance rho the
/// boundary is at t = sqrt(R^2 - rho^2 sin^2 theta) - rho cos theta, and the step's length
/// exceeds t with the chi survival S(t) (3D: erfc(t/(sqrt 2 sigma)) + sqrt(2/pi) (t/sigma)
/// exp(-t^2 / 2 sigma^2); planar: exp(-t^2 / 2 sigma^2)).
pub fn leak(radius: f64, sigma: f64, planar: bool) -> f64 {
    let survival = |t: f64| {
        let x = t / sigma;
        if planar {
            (-0.5 * x * x).exp()
        } else {
            libm::erfc(x / 2f64.sqrt()) + (2.0 / PI).sqrt() * x * (-0.5 * x * x).exp()
        }
    };
    let escape = |rho: f64| {
        // Mean of S(t) over step directions: planar uniform in theta, 3D uniform in cos theta.
        let along = |theta: f64| {
            let (sin, cos) = theta.sin_cos();
            let t = (radius * radius - rho * rho * sin * sin).max(0.0).sqrt() - rho * cos;
            survival(t.max(0.0)) * if planar { 1.0 / PI } else { 0.5 * sin }
        };
        simpson(&along, 0.0, PI, 400)
    };
    let shell = |rho: f64| if planar { 2.0 * PI * rho } else { 4.0 * PI * rho * rho } * escape(rho);
    simpson(&shell, (radius - 10.0 * sigma).max(0.0), radius, 400)
}

/// Simpson's rule of `f` over [a, b] with `n` (even) intervals.
fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let dx = (b - a) / n as f64;
    let inner: f64 = (1..n).map(|k| f(a + k as f64 * dx) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
    (f(a) + f(b) + inner) * dx / 3.0
}

/// The centre distance (m) at which a released pair is put, for a zone edge at centre distance
/// `radius`: |y + xi| for y uniform in the ball (planar: disc) within 10 sigma of its edge and a
/// step xi of rms `sigma` per axis, kept when outside. Its density outside is then Pr(a step
/// from there ends inside), the distribution captures come from (module doc).
pub fn release_distance(radius: f64, sigma: f64, planar: bool, rng: &mut dyn rand::Rng) -> f64 {
    use rand_distr::{Distribution, StandardNormal};
    let inner = (radius - 10.0 * sigma).max(0.0);
    loop {
        let u: f64 = rand::RngExt::random::<f64>(rng);
        // Uniform in the shell: rho^d drawn uniform between inner^d and radius^d.
        let rho = if planar {
            (inner * inner + u * (radius * radius - inner * inner)).sqrt()
        } else {
            (inner.powi(3) + u * (radius.powi(3) - inner.powi(3))).cbrt()
        };
        let (x, y): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
        let z: f64 = if planar { 0.0 } else { StandardNormal.sample(rng) };
        let end = ((rho + sigma * x).powi(2) + (sigma * y).powi(2) + (sigma * z).powi(2)).sqrt();
        if end > radius {
            return end;
        }
    }
}

/// The judgement in words, for the start of a run and `flocdem dlvo`: barrier height and width,
/// the step's rms relative move, and what the step does with the barrier (`substeps`: those of
/// its pairs on a barrier the explicit step crosses, [`super::substeps`]).
pub fn describe(e: &Encounter, m: &PairMotion, w: Option<f64>, substeps: Option<&FlankSubsteps>, secondary: Option<&SecondaryMinimum>) -> String {
    let step = format!("dt {:.3e} s moves a pair {:.3} nm rms", m.dt, 1e9 * m.rms_step());
    let w = w.map_or(String::new(), |w| format!(", W {w:.3e}"));
    let b = |b: &Barrier| format!("barrier {:.2} kT at {:.3} nm, {:.3} nm wide{w}", b.height_kt, 1e9 * b.gap_m, 1e9 * b.width_m);
    let sub = substeps.map_or(String::new(), |s| {
        format!(
            "; pairs within {:.1} nm move in {} substeps per step there, which cross wide barriers at the radial problem's rate (measured within 5 %, docs/benchmarks.md, \"Barriers the step resolves\")",
            1e9 * s.window_gap,
            s.count
        )
    });
    match e {
        Encounter::NoBarrier => format!("no barrier above {MIN_BARRIER_KT} kT: explicit step ({step})"),
        Encounter::NoWell(x) => format!("{}, rising to contact: no well to capture into, never captured ({step})", b(x)),
        Encounter::Resolved(x) => format!("{}: crossed by the explicit step ({step}; {:.1} rms steps wide){sub}", b(x), x.width_m / m.rms_step()),
        Encounter::Off(Some(x)) => format!(
            "{}: not resolved ({step}; {:.1} rms steps wide), left to the explicit step: the encounter model is off (run.encounter_model = false), so the capture rate is the step's, not k_fast/W{sub}",
            b(x),
            x.width_m / m.rms_step()
        ),
        Encounter::Off(None) => format!(
            "a well the step does not resolve ({step}), left to the explicit step: the encounter model is off (run.encounter_model = false), so bonds are not released at the well's rate"
        ),
        Encounter::Weak(x, p) => format!(
            "{}: not resolved ({step}), but too weak for the encounter model (capture probability {p:.3} per crossing above {MAX_CAPTURE_PROBABILITY}): explicit step{sub}",
            b(x)
        ),
        Encounter::Zone(x, z) if z.secondary.is_some() => format!(
            "{}: not resolved ({step}){}{}",
            b(x),
            z.secondary.as_ref().map_or(String::new(), |s| held_words(s, z, m.dt)),
            release_words(z, m.dt)
        ),
        Encounter::Zone(x, z) => format!(
            "{}: not resolved ({step}); the encounter model captures a pair reaching the {:.3} nm edge with probability {:.3e} per crossing (Robin rate {:.3e} m/s from the radial problem) and reflects it otherwise{}{}",
            b(x),
            1e9 * z.edge_gap_m,
            z.capture_probability,
            z.surface_rate_m_per_s,
            release_words(z, m.dt),
            secondary.map_or(String::new(), secondary_words)
        ),
        Encounter::Well(x, z) => format!(
            "no barrier, a well {:.3} kT deep at {:.3} nm not resolved ({step}); the encounter model captures a pair reaching the {:.3} nm edge with probability {:.3e} per crossing and reflects it otherwise{}",
            x.depth_kt,
            1e9 * x.gap_m,
            1e9 * z.edge_gap_m,
            z.capture_probability,
            release_words(z, m.dt)
        ),
    }
}

/// What a zone does not do with its secondary minimum, in words.
fn secondary_words(s: &SecondaryMinimum) -> String {
    let reached = s.stability_ratio.map_or(String::new(), |w| format!(" at W {w:.3}"));
    format!(
        "; NOT MODELLED: a secondary minimum {:.2} kT deep at {:.3} nm lies inside the edge; pairs would reach it{reached} and stay {:.3e} s on average (mean first passage out to the cutoff gap), but the model holds none there (it reflects every pair it does not capture into the primary minimum)",
        s.depth_kt,
        1e9 * s.gap_m,
        s.mean_stay_s
    )
}

/// What a zone does with the secondary minimum it holds pairs in, in words.
fn held_words(s: &SecondaryZone, z: &EncounterZone, dt: f64) -> String {
    format!(
        "; a secondary minimum {:.2} kT deep at {:.3} nm lies inside the {:.3} nm edge and is a state of its own: the encounter model holds a pair reaching the edge there (between {:.3} and {:.3} nm, its width at 1 kT) with probability {:.3e} per crossing (reflects it otherwise), releases it with probability {:.3e} per step (detailed balance with Z_s {:.3e}) and passes it over the barrier into the primary minimum with probability {:.3e} per step (Kramers); mean stay {:.3e} s; a pair whose steady load pulls it apart by more than the well's {:.3e} N (its steepest attraction) is pulled off",
        s.depth_kt,
        1e9 * s.gap_m,
        1e9 * z.edge_gap_m,
        1e9 * s.hold_gaps_m.0,
        1e9 * s.hold_gaps_m.1,
        s.capture_probability,
        s.release_probability,
        s.ln_weight.exp(),
        s.transfer_probability,
        s.mean_residence_s(dt),
        s.pull_off_n
    )
}

/// What a zone's release does, in words (empty for a permanent bond).
fn release_words(z: &EncounterZone, dt: f64) -> String {
    if z.release_probability == 0.0 {
        return String::new();
    }
    if z.secondary.is_some() {
        return format!(
            "; a pair in the primary minimum crosses the barrier back into the secondary one with probability {:.3e} per step (Kramers, in detailed balance with the passage into it: Z_p {:.3e}; mean stay {:.3e} s)",
            z.release_probability,
            z.ln_bound_weight.exp(),
            z.mean_residence_s(dt)
        );
    }
    format!(
        "; a bonded pair leaves with probability {:.3e} per step (detailed balance with Z_b {:.3e}; mean stay {:.3e} s)",
        z.release_probability,
        z.ln_bound_weight.exp(),
        z.mean_residence_s(dt)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::dlvo::Attraction;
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

    #[test]
    fn a_wide_barrier_is_crossed_explicitly_in_substeps_and_left_so_with_the_model_off() {
        // 10 uM (Debye length 96 nm): barriers tens of nm wide, more than 1.5 rms steps at a
        // quarter of the default step (7.1 nm rms; -4 and -6 mV) and at the default step (-6
        // mV, 2.0 steps). The explicit step takes them, in substeps making a substep's rms move
        // a twentieth of the barrier's width, out to where the energy is 4 kT below the top (0.5
        // kT for the 4 mV one, 3.8 kT high); the judgement says so. At four times the default
        // step the 12 kT one is the encounter model's, and with the model off the explicit
        // step's, saying so.
        for (dt, zeta) in [(2.547e-5, -0.004), (2.547e-5, -0.006), (1.019e-4, -0.006)] {
            let m = motion(dt);
            let l = law(zeta, 1e-5);
            let e = encounter(&l, &m);
            let Encounter::Resolved(b) = e else { panic!("{e:?}") };
            assert!(b.width_m >= RESOLVED_WIDTH_STEPS * m.rms_step(), "{b:?}");
            let s = super::super::substeps::for_encounter(&l, &m, &e).expect("a wide barrier is substepped");
            let ratio = super::super::substeps::SUBSTEP_RESOLUTION * m.rms_step() / b.width_m;
            assert_eq!(s.count, (ratio * ratio).ceil() as u32, "{s:?} {b:?}");
            let u = |h: f64| l.energy(h, m.ri, m.rj) / (BOLTZMANN * T);
            let level = (b.height_kt - 4.0).max(0.5);
            assert!(s.window_gap > b.gap_m && (u(s.window_gap) - level).abs() < 1e-3, "{s:?}: U {} against {level}", u(s.window_gap));
            assert!(describe(&e, &m, None, Some(&s), None).contains(&format!("in {} substeps per step", s.count)));
            assert_eq!(e.without_model(), e);
        }
        let long_step = motion(4.076e-4);
        let zone = encounter(&law(-0.006, 1e-5), &long_step);
        let Encounter::Zone(b, _) = zone else { panic!("{zone:?}") };
        assert_eq!(zone.without_model(), Encounter::Off(Some(b)));
        assert!(describe(&zone.without_model(), &long_step, None, None, None).contains("encounter model is off"));
    }

    #[test]
    fn the_mean_first_passage_of_a_flat_profile_is_the_closed_form() {
        // U = 0: tau = (1/D) int_{r_s}^{r_c} (1/g) int_{r_b}^{r} g, in closed form.
        let (sum, d) = (1e-6, 1e-12);
        let (rb, rs, rc) = (sum + 1e-9, sum + 5e-9, sum + 600e-9);
        let flat = |_: f64| 0.0;
        let three = mean_first_passage(&flat, sum, false, d, (1e-9, 5e-9, 600e-9));
        let three_ref = ((rc * rc - rs * rs) / 2.0 + rb.powi(3) * (1.0 / rc - 1.0 / rs)) / (3.0 * d);
        assert!((three / three_ref - 1.0).abs() < 1e-4, "{three} against {three_ref}");
        let plane = mean_first_passage(&flat, sum, true, d, (1e-9, 5e-9, 600e-9));
        let plane_ref = ((rc * rc - rs * rs) / 2.0 - rb * rb * (rc / rs).ln()) / (2.0 * d);
        assert!((plane / plane_ref - 1.0).abs() < 1e-4, "{plane} against {plane_ref}");
    }

    #[test]
    fn a_deep_secondary_minimum_inside_the_zone_is_reported_with_its_rate_and_stay() {
        // 100 mM, -25 mV (A = 1e-20 J, 0.5 um): a 15 kT barrier at 0.86 nm and, beyond it, a
        // secondary minimum about 19 kT deep at 3.6 nm, inside the zone's ~107 nm edge. Pairs
        // reach it about as fast as uncharged ones reach contact, and a pair in it stays for
        // days; the model holds none there, and says so.
        // (The zone holds it as a state of its own; the report is of a zone that would not.)
        let (l, m) = (law(-0.025, 0.1), motion(1.019e-4));
        let mut e = encounter(&l, &m);
        let Encounter::Zone(b, z) = &mut e else { panic!("{e:?}") };
        assert!(unmodelled_secondary(&l, &m, &Encounter::Zone(*b, *z)).is_none(), "held, so not reported");
        z.secondary = None;
        let (b, z) = (*b, *z);
        let s = unmodelled_secondary(&l, &m, &e).expect("a deep secondary minimum inside the edge");
        assert!(s.gap_m > b.gap_m && s.gap_m < z.edge_gap_m && s.depth_kt > 10.0, "{s:?}");
        let sum = m.ri + m.rj;
        let u = |h: f64| l.energy(h, m.ri, m.rj) / (BOLTZMANN * T);
        let breaks = |a: f64, c: f64| -> Vec<f64> { (0..=60).map(|k| a * (c / a).powf(k as f64 / 60.0)).collect() };
        // W of reaching it, against the integral in the gap by the adaptive quadrature (not
        // theory::dlvo's Fuchs routine, in 2a/r, that the code calls):
        // W_s = sum int_{h_s}^inf exp(U) / r^2 dh, the profile to 1 mm and nothing beyond.
        let mut fuchs = |h: f64| (u(h) + s.depth_kt).exp() / (sum + h).powi(2);
        let beyond = quadrature::integrate(&mut fuchs, &breaks(s.gap_m, 1e-3), 0.0, 1e-10, 50_000).unwrap().value;
        let w_ref = sum * (beyond * (-s.depth_kt).exp() + 1.0 / (sum + 1e-3));
        let w = s.stability_ratio.unwrap();
        assert!((w / w_ref - 1.0).abs() < 1e-3, "W {w} against {w_ref}");
        assert!(w < 1.5, "reached nearly at the fast rate: {w}");
        // Its stay, against the deep-well form Z_s * int_{h_s}^{h_cut} exp(U) / (D 4 pi r^2) by
        // the adaptive quadrature (Z_s over the well from the barrier's top to the cutoff).
        let shell = |h: f64| 4.0 * PI * (sum + h).powi(2);
        let mut well = |h: f64| shell(h) * (-(u(h) + s.depth_kt)).exp();
        let z_s = quadrature::integrate(&mut well, &breaks(b.gap_m, m.cutoff_gap), 0.0, 1e-10, 50_000).unwrap().value;
        let mut out = |h: f64| (u(h) + s.depth_kt).exp() / (m.diffusivity * shell(h));
        let i_out = quadrature::integrate(&mut out, &breaks(s.gap_m, m.cutoff_gap), 0.0, 1e-10, 50_000).unwrap().value;
        let kramers = z_s * i_out;
        assert!((s.mean_stay_s / kramers - 1.0).abs() < 0.02, "stay {} s against {kramers} s", s.mean_stay_s);
        assert!(s.mean_stay_s > 3600.0, "{s:?}");
        assert!(describe(&e, &m, None, None, Some(&s)).contains("NOT MODELLED: a secondary minimum"));
        // 1 mM, -10 mV: the secondary minimum (under 1 kT at 48 nm) is not reported.
        let shallow = law(-0.010, 1e-3);
        let e = encounter(&shallow, &m);
        assert!(matches!(e, Encounter::Zone(..)), "{e:?}");
        assert_eq!(unmodelled_secondary(&shallow, &m, &e), None);
    }

    #[test]
    fn a_held_secondary_minimum_passes_pairs_into_the_primary_at_the_steady_fuchs_rate() {
        // 100 mM, -25 mV: the 18.7 kT secondary minimum at 3.6 nm is a state of its own. Filled
        // (Z_s per unit bulk density), it feeds the primary minimum at Z_s p_t / dt, which must be
        // the steady rate 4 pi D / I_p: against I_p by the adaptive quadrature here, and against
        // k_fast / W of theory::dlvo's Fuchs quadrature of the whole profile (the well's own share
        // of the resistance, from h_s out, is below 1e-3 of it).
        let (l, m) = (law(-0.025, 0.1), motion(1.019e-4));
        let e = encounter(&l, &m);
        let Encounter::Zone(b, z) = e else { panic!("{e:?}") };
        let s = z.secondary.expect("held as a state");
        assert!(s.gap_m > b.gap_m && s.gap_m < z.edge_gap_m && (s.depth_kt - 18.7).abs() < 0.1, "{s:?}");
        let (lo, hi) = s.hold_gaps_m;
        assert!(b.gap_m < lo && lo < s.gap_m && s.gap_m < hi && hi < z.edge_gap_m, "{s:?}");
        for h in [lo, hi] {
            let above = l.energy(h, m.ri, m.rj) / (BOLTZMANN * T) + s.depth_kt;
            assert!((above - 1.0).abs() < 1e-6, "1 kT above the bottom at {h}: {above}");
        }
        let sum = m.ri + m.rj;
        let u = |h: f64| l.energy(h, m.ri, m.rj) / (BOLTZMANN * T);
        let breaks = |a: f64, c: f64| -> Vec<f64> { (0..=60).map(|k| a * (c / a).powf(k as f64 / 60.0)).collect() };
        let shift = b.height_kt;
        let mut inner = |h: f64| (u(h) - shift).exp() / (sum + h).powi(2);
        let mut points = breaks(m.capture_gap, s.gap_m);
        points.push(b.gap_m);
        points.sort_by(f64::total_cmp);
        let i_p = quadrature::integrate(&mut inner, &points, 0.0, 1e-10, 50_000).unwrap().value * shift.exp();
        let mut well = |h: f64| 4.0 * PI * (sum + h).powi(2) * (-(u(h) + s.depth_kt)).exp();
        let z_s = quadrature::integrate(&mut well, &breaks(b.gap_m, z.edge_gap_m), 0.0, 1e-10, 50_000).unwrap().value * s.depth_kt.exp();
        assert!((s.ln_weight.exp() / z_s - 1.0).abs() < 1e-4, "Z_s {} against {z_s}", s.ln_weight.exp());
        let fed = z_s * s.transfer_probability / m.dt;
        let steady = 4.0 * PI * m.diffusivity / i_p;
        assert!((fed / steady - 1.0).abs() < 1e-4, "{fed} against {steady}");
        let energy = |h: f64| l.energy(h, m.ri, m.rj);
        let w = fuchs_stability_ratio(&energy, sum, T, &[b.gap_m], 1e-10).unwrap().w;
        let k_fuchs = 4.0 * PI * m.diffusivity * sum / w;
        assert!((fed / k_fuchs - 1.0).abs() < 2e-3, "{fed} against k_fast/W {k_fuchs}");
        // Entry and release: a pair crossing the edge mostly enters (W about 0.9 to reach it),
        // and leaves after hours, not within a run.
        assert!(s.capture_probability > 0.1 && s.capture_probability <= 1.0, "{s:?}");
        assert!(s.mean_residence_s(m.dt) > 3600.0, "{s:?}");
        assert!(describe(&e, &m, None, None, None).contains("is a state of its own"));
        // Found inside: at the bottom it is in the well; just inside the barrier's top it mostly
        // falls into the primary minimum; at the edge it is outside.
        let fate = |h: f64| fate_from_inside(&l, &m, &z, b.gap_m, h).unwrap();
        assert_eq!(fate(s.gap_m), InsideFate { primary: 0.0, secondary: 1.0 });
        let near_top = fate(0.5 * (m.capture_gap + b.gap_m));
        assert!(near_top.primary > 0.5 && (near_top.primary + near_top.secondary - 1.0).abs() < 1e-12, "{near_top:?}");
        assert_eq!(fate(z.edge_gap_m), InsideFate { primary: 0.0, secondary: 0.0 });
        let mid = fate(0.5 * (s.gap_m + z.edge_gap_m));
        assert!(mid.primary == 0.0 && mid.secondary > 0.0 && mid.secondary < 1.0, "{mid:?}");
        // A shallow one (1 mM, -10 mV: under 1 kT at 48 nm) is not held.
        let e = encounter(&law(-0.010, 1e-3), &m);
        assert!(e.zone().is_some_and(|z| z.secondary.is_none()), "{e:?}");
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
        // Steady flux through the Robin edge in series with the outside the step applies (the
        // law's energy less its value at the cutoff gap, 0 beyond): 1/k = 1/(4 pi r_o^2 kappa_s
        // exp(-U'_o)) + integral_{r_o}^inf exp(U')/r^2 dr / (4 pi D); it must equal W / (4 pi R D),
        // W of the whole profile from the independent Fuchs quadrature. Cutoffs far out (U_c
        // -0.004 kT) and close in (200 nm: -0.11 kT at 10 mM, -18 mV; 100 mM, -25 mV, where the
        // default force tolerance puts it).
        for (zeta, ionic_strength, cutoff) in [(-0.018, 0.0103, 1e-6), (-0.018, 0.0103, 2e-7), (-0.025, 0.1, 2.116e-7)] {
            let l = law(zeta, ionic_strength);
            let m = PairMotion { cutoff_gap: cutoff, ..motion(1e-4) };
            let Encounter::Zone(_, z) = encounter(&l, &m) else { panic!("{:?}", encounter(&l, &m)) };
            let r = m.ri + m.rj;
            let r_o = r + z.edge_gap_m;
            let e = |h: f64| l.energy(h, m.ri, m.rj);
            let applied = |h: f64| if h + z.edge_gap_m < cutoff { e(h + z.edge_gap_m) - e(cutoff) } else { 0.0 };
            let outside = fuchs_stability_ratio(&applied, r_o, T, &[cutoff - z.edge_gap_m], 1e-10).unwrap().w / r_o;
            let inv_k = 1.0 / (4.0 * PI * r_o * r_o * z.surface_rate_m_per_s * (-z.edge_energy_kt).exp()) + outside / (4.0 * PI * m.diffusivity);
            let w = fuchs_stability_ratio(&e, r, T, &[1e-9, 2e-9, 4e-9], 1e-10).unwrap().w;
            let expected = 4.0 * PI * r * m.diffusivity / w;
            assert!((1.0 / inv_k / expected - 1.0).abs() < 1e-4, "cutoff {cutoff:e}: k {:.5e} against {expected:.5e}", 1.0 / inv_k);
            let u_c = e(cutoff) / (BOLTZMANN * T);
            assert!((z.edge_energy_kt - (e(z.edge_gap_m) / (BOLTZMANN * T) - u_c)).abs() < 1e-12, "edge energy as applied");
            if cutoff < 3e-7 {
                assert!(u_c < -0.05, "the case cuts a tail worth testing: U_c {u_c}");
            }
        }
    }

    #[test]
    fn a_pair_found_inside_is_captured_with_its_splitting_probability() {
        // Reference: the splitting probability's two integrals by a composite Simpson rule on a
        // uniform grid of 200 000 intervals, written here apart from the adaptive quadrature.
        let l = law(-0.018, 0.0103);
        let m = motion(1e-4);
        let Encounter::Zone(b, z) = encounter(&l, &m) else { panic!("{:?}", encounter(&l, &m)) };
        let (h_a, h_o) = (m.capture_gap, z.edge_gap_m);
        let u = |h: f64| l.energy(h, m.ri, m.rj) / (BOLTZMANN * T);
        let simpson = |from: f64| {
            let n = 200_000;
            let dh = (h_o - from) / n as f64;
            let f = |h: f64| (u(h) - b.height_kt).exp() / (m.ri + m.rj + h).powi(2);
            let inner: f64 = (1..n).map(|k| f(from + k as f64 * dh) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
            (f(from) + f(h_o) + inner) * dh / 3.0
        };
        let total = simpson(h_a);
        let mut last = 1.0;
        for h in [0.5e-9, b.gap_m, 0.5 * (b.gap_m + h_o), h_o - 0.1e-9] {
            let p = capture_from_inside(&l, &m, &z, b.gap_m, h).unwrap();
            let expected = simpson(h) / total;
            assert!((p - expected).abs() < 1e-6 * expected.max(1e-3), "gap {h:e}: {p} against {expected}");
            assert!(p <= last, "not decreasing outwards at {h:e}");
            last = p;
        }
        let at_top = capture_from_inside(&l, &m, &z, b.gap_m, b.gap_m).unwrap();
        assert!(at_top > 0.01 && at_top < 0.99, "at the barrier's top {at_top}");
        assert_eq!(capture_from_inside(&l, &m, &z, b.gap_m, h_a), Some(1.0));
        assert_eq!(capture_from_inside(&l, &m, &z, b.gap_m, h_o), Some(0.0));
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

    #[test]
    fn the_leak_of_a_large_ball_is_the_half_space_one_and_of_a_small_one_less() {
        // Half-space: area sigma / sqrt(2 pi); the ball's correction is second order.
        let (r, sigma) = (1e-6, 1e-9);
        for planar in [false, true] {
            let area = if planar { 2.0 * PI * r } else { 4.0 * PI * r * r };
            let flat = area * sigma / (2.0 * PI).sqrt();
            let m = leak(r, sigma, planar);
            assert!((m / flat - 1.0).abs() < 1e-4, "planar {planar}: {m:e} vs {flat:e}");
        }
        // A step as long as the radius: Monte Carlo of the same definition, written apart.
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (r, sigma) = (1.0, 0.3);
        let n = 400_000;
        let mut out = 0u32;
        for _ in 0..n {
            // y uniform in the unit ball by rejection, then a step.
            let y = loop {
                let v: [f64; 3] = std::array::from_fn(|_| 2.0 * rand::RngExt::random::<f64>(&mut rng) - 1.0);
                if v.iter().map(|c| c * c).sum::<f64>() < 1.0 {
                    break v;
                }
            };
            let e: f64 = (0..3).map(|k| { let x: f64 = StandardNormal.sample(&mut rng); (y[k] + sigma * x).powi(2) }).sum();
            out += u32::from(e > 1.0);
        }
        let volume = 4.0 / 3.0 * PI;
        let mc = volume * out as f64 / n as f64;
        let se = volume * ((out as f64 / n as f64) * (1.0 - out as f64 / n as f64) / n as f64).sqrt();
        let m = leak(r, sigma, false);
        assert!((m - mc).abs() < 4.0 * se, "leak {m} vs Monte Carlo {mc} +- {se}");
    }

    /// A JKR well alone (van der Waals and double layer off): linear from -U at contact to 0 at
    /// h_c = 4 nm, W set for the depth.
    fn jkr_well(depth_kt: f64) -> DlvoPair {
        use crate::theory::jkr::{AdhesiveVdw, WorkOfAdhesion};
        let w = depth_kt * BOLTZMANN * T / (1.5 * PI * 0.25e-6 * 4e-9);
        DlvoPair { attraction: Some(Attraction::Adhesive(AdhesiveVdw::fixed(None, 4e-9, WorkOfAdhesion::Given(w)))), double_layer: None }
    }

    #[test]
    fn a_shallow_well_inside_the_bond_gap_releases_by_detailed_balance() {
        let m = PairMotion { capture_gap: 4e-9, cutoff_gap: 4e-9, ..motion(1e-4) };
        let Encounter::Well(well, z) = encounter(&jkr_well(5.0), &m) else { panic!("{:?}", encounter(&jkr_well(5.0), &m)) };
        assert!((well.depth_kt - 5.0 * (1.0 - CONTACT_SEPARATION / 4e-9)).abs() < 1e-9, "{well:?}");
        // Nothing beyond h_c: the step resolves the outside, the edge is h_c, every crossing captures.
        assert_eq!((z.edge_gap_m, z.capture_probability), (4e-9, 1.0));
        // Z_b in closed form: integral_0^hc 4 pi (R + h)^2 exp(U (1 - h/hc)) dh, by parts.
        let (r, hc, u) = (1e-6, 4e-9, 5.0);
        let k = u / hc; // exp(U - k h)
        let antiderivative = |h: f64| {
            let e = (u - k * h).exp();
            -e * ((r + h).powi(2) / k + 2.0 * (r + h) / (k * k) + 2.0 / (k * k * k))
        };
        let z_b = 4.0 * PI * (antiderivative(hc) - antiderivative(0.0));
        assert!((z.ln_bound_weight.exp() / z_b - 1.0).abs() < 1e-6, "{} vs {z_b}", z.ln_bound_weight.exp());
        // p_off = M / Z_b with M the flat-edge leak to second order in sigma / r_o.
        let r_o = r + hc;
        let flat = 4.0 * PI * r_o * r_o * m.rms_step() / (2.0 * PI).sqrt();
        assert!((z.release_probability * z_b / flat - 1.0).abs() < 1e-3, "{}", z.release_probability);
        // Deeper wells release less, by their weight; a deep one never.
        let ten = encounter(&jkr_well(10.0), &m).zone().copied().unwrap();
        assert!(ten.release_probability < z.release_probability / 50.0);
        assert_eq!(encounter(&jkr_well(60.0), &m), Encounter::NoBarrier);
    }

    #[test]
    fn the_default_deep_primary_well_stays_bonded() {
        // van der Waals with the Hamaker JKR zone, no charge: hundreds of kT, explicit step.
        use crate::theory::jkr::{AdhesiveVdw, WorkOfAdhesion};
        let m = motion(1e-4);
        let adhesive = AdhesiveVdw::continuous(VanDerWaals::new(1e-20), WorkOfAdhesion::HamakerSurfaceEnergy, 0.5e-6, 0.5e-6);
        let law = DlvoPair { attraction: Some(Attraction::Adhesive(adhesive)), double_layer: None };
        let m = PairMotion { capture_gap: adhesive.cutoff_gap, cutoff_gap: 3e-7, ..m };
        assert_eq!(encounter(&law, &m), Encounter::NoBarrier);
        // Behind a barrier too: the zone captures, and its bonds are permanent.
        let z = *encounter(&law_with_jkr(-0.018, 0.0103), &PairMotion { capture_gap: adhesive.cutoff_gap, ..motion(1e-4) }).zone().unwrap();
        assert_eq!(z.release_probability, 0.0);
    }

    fn law_with_jkr(zeta: f64, ionic_strength: f64) -> DlvoPair {
        use crate::theory::jkr::{AdhesiveVdw, WorkOfAdhesion};
        let adhesive = AdhesiveVdw::continuous(VanDerWaals::new(1e-20), WorkOfAdhesion::HamakerSurfaceEnergy, 0.5e-6, 0.5e-6);
        DlvoPair { attraction: Some(Attraction::Adhesive(adhesive)), ..law(zeta, ionic_strength) }
    }

    /// Cells (A = 1e-21 J) at 0.3 M: a primary minimum behind a barrier at a few tenths of a nm
    /// and a 2.5-3 kT secondary minimum at 2.4-3 nm.
    fn cells_law(zeta: f64) -> DlvoPair {
        DlvoPair { attraction: Some(Attraction::Vdw(VanDerWaals::new(1e-21))), ..law(zeta, 0.3) }
    }

    /// Simpson's rule on `n` log-spaced pieces of [a, b] (a > 0), 200 intervals each: for the
    /// references, apart from the adaptive quadrature the zone's weights and resistances use.
    fn simpson_log(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        (0..n)
            .map(|k| {
                let (x0, x1) = (a * (b / a).powf(k as f64 / n as f64), a * (b / a).powf((k + 1) as f64 / n as f64));
                simpson(f, x0, x1, 200)
            })
            .sum()
    }

    #[test]
    fn a_load_speeds_the_release_from_a_secondary_minimum_as_its_tilted_first_passage_and_pulls_it_off_at_the_steepest_attraction() {
        // 10 mM, -18 mV (the tank's cells, A = 1e-20 J): a 4.2 kT secondary minimum at 14.4 nm
        // held as a state, its edge at 106 nm. References written here: the pull-off from central differences of
        // the energy (not the law's force) on 20 000 gaps of the flank; the passage times from a
        // nested trapezoid on 20 000 evenly spaced gaps, its inner integral carried as a log-sum
        // (the code: 1000 log-spaced gaps, carried scaled). Agreement within 1e-3 of the pull-off
        // (the grid's spacing at the attraction's maximum) and 1e-3 in ln T (the two grids agree
        // to 3e-5 at loads of 1/8 to 15/16 of the pull-off, 0.67 pN; 25 Dec 2026).
        let (l, m) = (law(-0.018, 0.0103), motion(1e-4));
        let Encounter::Zone(b, z) = encounter(&l, &m) else { panic!("{:?}", encounter(&l, &m)) };
        let s = z.secondary.expect("the secondary minimum held");
        let kt = BOLTZMANN * T;
        let (lo, hi) = (s.gap_m, z.edge_gap_m);
        let n = 20_000;
        let at = |k: usize| lo + (hi - lo) * k as f64 / n as f64;
        let dh = 1e-12;
        let steepest = (0..=n).map(|k| (l.energy(at(k) + dh, m.ri, m.rj) - l.energy(at(k) - dh, m.ri, m.rj)) / (2.0 * dh)).fold(0.0, f64::max);
        assert!((s.pull_off_n / steepest - 1.0).abs() < 1e-3, "{} against {steepest}", s.pull_off_n);
        assert!(s.pull_off_n > 1e-13 && s.pull_off_n < 1e-11, "{}", s.pull_off_n);
        let table = LoadedRelease::new(&l, &m, b.gap_m, &s, z.edge_gap_m);
        let passage = |load: f64| {
            let (a, n) = (b.gap_m, 20_000);
            let gap = |k: usize| a + (hi - a) * k as f64 / n as f64;
            let w = |h: f64| energy_kt(&l, &m, h) - load * (h - s.gap_m) / kt;
            let shell = |h: f64| 4.0 * PI * (m.ri + m.rj + h).powi(2);
            let (mut ln_inner, mut tau) = (f64::NEG_INFINITY, 0.0);
            let mut last: Option<(f64, f64, f64)> = None; // gap, ln of the inner integrand, outer integrand
            for k in 0..=n {
                let h = gap(k);
                let ln_weight = shell(h).ln() - w(h);
                if let Some((h0, l0, _)) = last {
                    let piece = 0.5 * (h - h0);
                    let (p, q) = (l0 + piece.ln(), ln_weight + piece.ln());
                    for term in [p, q] {
                        let big = ln_inner.max(term);
                        ln_inner = big + ((ln_inner - big).exp() + (term - big).exp()).ln();
                    }
                }
                let outer = (w(h) + ln_inner).exp() / (m.diffusivity * shell(h));
                if let Some((h0, _, o0)) = last
                    && h0 >= s.gap_m
                {
                    tau += 0.5 * (outer + o0) * (h - h0);
                }
                last = Some((h, ln_weight, outer));
            }
            tau.ln()
        };
        let at_rest = passage(0.0);
        assert_eq!(table.ln_speedup(0.0), Some(0.0));
        assert_eq!(table.ln_speedup(-1e-12), Some(0.0), "a compressive load keeps the rate at rest");
        let mut last = 0.0;
        for k in [2, 4, 8, 12, 15] {
            let load = s.pull_off_n * k as f64 / (LOAD_POINTS - 1) as f64;
            let x = table.ln_speedup(load).unwrap();
            let reference = at_rest - passage(load);
            assert!((x - reference).abs() < 1e-3, "load {load:e} N: ln speed-up {x} against {reference}");
            assert!(x > last, "the speed-up grows with the load");
            last = x;
        }
        // Half the pull-off already takes the release over several kT of the well's depth.
        assert!(table.ln_speedup(0.5 * s.pull_off_n).unwrap() > 1.0);
        assert_eq!(table.ln_speedup(s.pull_off_n), None);
        assert_eq!(table.ln_speedup(2.0 * s.pull_off_n), None);
    }

    #[test]
    fn a_shallow_primary_minimum_is_left_into_its_secondary_one_in_detailed_balance_at_kramers_rate() {
        // 0.3 M, -19 mV: the primary minimum is metastable, 65 kT at contact (the law's constant
        // force below the contact separation) under an 80 kT barrier at 0.21 nm; the secondary
        // minimum is 2.4 kT deep at 3.3 nm. The zone holds the secondary minimum, and a bonded
        // pair leaves the primary one into it: Z_p p_release = dt 4 pi D / I_p (Z and I by
        // Simpson here; Z_s p_transfer too where that is above 1e-15), and p_release / dt within
        // 5 % of the inverse mean first passage from contact to the secondary minimum's bottom,
        // reflected at contact (`mean_first_passage`, tested against its closed form): Kramers'
        // rate over a barrier 15.5 kT above the well, whose error is of order kT / 15.5 kT
        // (measured 1.4 %; 0.01-0.1 % at -16 to -18 mV, with barriers of 21-45 kT above it).
        let (l, m) = (cells_law(-0.019), motion(1e-4));
        let e = encounter(&l, &m);
        let Encounter::Zone(b, z) = e else { panic!("{e:?}") };
        let s = z.secondary.expect("the secondary minimum held");
        assert!(z.release_probability > 0.0, "{z:?}");
        assert!(unmodelled_secondary(&l, &m, &e).is_none());
        let text = describe(&e, &m, None, None, None);
        assert!(text.contains("crosses the barrier back into the secondary one") && !text.contains("NOT MODELLED"), "{text}");
        let sum = m.ri + m.rj;
        let u = |h: f64| energy_kt(&l, &m, h);
        let shell = |h: f64| 4.0 * PI * (sum + h).powi(2);
        let z_p = simpson_log(&|h| shell(h) * (-u(h)).exp(), 1e-15, b.gap_m, 48);
        let z_s = simpson_log(&|h| shell(h) * (-u(h)).exp(), b.gap_m, z.edge_gap_m, 64);
        let i_p = simpson_log(&|h| u(h).exp() / (sum + h).powi(2), m.capture_gap, s.gap_m, 64);
        assert!((z.ln_bound_weight - z_p.ln()).abs() < 1e-3, "Z_p {} against {z_p}", z.ln_bound_weight.exp());
        assert!((s.ln_weight - z_s.ln()).abs() < 1e-3, "Z_s {} against {z_s}", s.ln_weight.exp());
        let flux = 4.0 * PI * m.diffusivity * m.dt / i_p;
        assert!((z.release_probability * z_p / flux - 1.0).abs() < 2e-3, "{} against {flux}", z.release_probability * z_p);
        // (The passage into the primary minimum is the same flux over Z_s: below 1e-15 per step
        // it counts as none, as here.)
        assert!(s.transfer_probability == 0.0 || (s.transfer_probability * z_s / flux - 1.0).abs() < 2e-3, "{} against {flux}", s.transfer_probability * z_s);
        let tau = mean_first_passage(&u, sum, false, m.diffusivity, (1e-15, 1e-15, s.gap_m));
        let kramers = z.release_probability / m.dt;
        assert!((kramers * tau - 1.0).abs() < 0.05, "Kramers {kramers:e} /s against 1 / MFPT {:e} /s", 1.0 / tau);
    }

    #[test]
    fn a_secondary_minimum_beside_a_bond_once_released_to_the_edge_is_held() {
        // 0.3 M, -12 mV: a 3.0 kT secondary minimum at 2.4 nm behind a 12 kT barrier. The zone's
        // primary bond is reversible (under 1e-15 per step it counts as permanent): until 25 Dec
        // 2026 such a zone released its bonds to the edge and left the secondary minimum out
        // ("NOT MODELLED"); now it holds it, whatever the primary does.
        for zeta in [-0.012, -0.013] {
            let (l, m) = (cells_law(zeta), motion(4.5e-3));
            let e = encounter(&l, &m);
            let Encounter::Zone(_, z) = e else { panic!("{e:?}") };
            let s = z.secondary.expect("held");
            assert!(s.depth_kt > 2.5 && s.depth_kt < 3.5, "{s:?}");
            assert!(!describe(&e, &m, None, None, None).contains("NOT MODELLED"));
            assert!(unmodelled_secondary(&l, &m, &e).is_none());
        }
    }
}
