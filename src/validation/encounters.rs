//! Slow coagulation behind barriers the Brownian step does not resolve (issue 14, item 5): the
//! encounter model's capture rate against the two-body rate k_fast / W, W by the Fuchs
//! quadrature of the case's own pair law (`theory::dlvo::fuchs_stability_ratio`, written apart
//! from the model's resistance integral and per-step calibration in `timestep::encounter`).
//!
//! Measured: the expected captures (the sum of the capture probabilities drawn), whose
//! expectation is that of the captures and whose noise is far lower when captures are rare; in a
//! dilute suspension of N = 1000 cells over a time t they should be (1/2) N (N - 1) / V x K(t) x
//! g, g the suspension's pair density at contact over the dilute limit ([`contact_value`]: 1.0126
//! at 0.5 %, which a two-body K leaves out; until 25 Dec 2026 it was left out, and the rows' 24-seed
//! means were 1.015-1.027). K is the two-body cumulative rate of the
//! pair's time-dependent radial problem (`theory::encounter`, written apart from the model) from
//! the start the model counts: random placement, the pairs placed inside the zone's edge decided
//! once by their splitting probability (counted apart, `inside_expected_captures`) and the rest
//! put at the edge. At long times K = k_fast / W x t plus a constant: the start's transient,
//! +5.3 % over 4 s for W 8.2 at 0.1 mM, +1.6 % for W 11 at 1 mM, and -1.6 to -1.8 % for the
//! 1 mM cases of W 1e3 and more, whose 0.9 kT secondary minimum at 48 nm fills from a uniform
//! start (25 Dec 2026; until then the reference was k_fast / W x t). Where the zone holds a
//! secondary minimum it does not model (`timestep::encounter::SecondaryMinimum`) the radial
//! problem's pairs gather there and hardly any reach the primary minimum in 4 s; such a case is
//! compared with the steady rate the model is built to give, k_fast / W x t, and its reason says
//! so. Where the zone holds its secondary minimum as a state of its own (100 mM, -25 mV, 18.7 kT
//! at 3.6 nm), the entries into it from outside the edge (`secondary_expected_captures`) are
//! compared with K_s(t), the same radial problem absorbing at the minimum's bottom. The statistical
//! error of one 4 s run at 0.5 % is about 7 % (1.2-1.4 % over 32 seeds); the error quoted per case is
//! the standard error over its seeds.

use super::{CaseResult, mean_and_error};
use crate::constants::BOLTZMANN;
use crate::engine::World;
use crate::error::Result;
use crate::scene::Scene;
use crate::theory::dlvo::fuchs_stability_ratio;
use crate::theory::encounter::{EncounterProblem, EncounterStart, encounter_history};
use crate::theory::pair::PairLaw;
use std::f64::consts::PI;
use std::path::Path;

const RADIUS: f64 = 0.5e-6;
const COUNT: usize = 1000;
const FRACTION: f64 = 0.005;

/// A dilute 3D periodic suspension of `count` cells (a = 0.5 um) at volume fraction `fraction`
/// in `ionic_strength` (mol/L) at zeta `zeta` (V), default interactions, no gravity, for
/// `duration` s at `dt` (s; the auto step if `None`), seed `seed`.
pub fn scene_text(count: usize, fraction: f64, zeta: f64, ionic_strength: f64, duration: f64, dt: Option<f64>, seed: u64) -> String {
    let dt = dt.map_or(String::new(), |dt| format!("dt = {dt:e}\n"));
    format!(
        r#"
name = "encounters"
[[species]]
name = "cells"
count = {count}
volume_fraction = {fraction}
radius = {RADIUS:e}
density = 1080.0
[chemistry]
ionic_strength_mol_per_l = {ionic_strength}
[chemistry.species.cells]
zeta = {zeta}
[interactions]
[domain]
boundary = "periodic"
[gravity]
enabled = false
[run]
duration = {duration}
seed = {seed}
{dt}"#
    )
}

/// What a case's expected captures are compared with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// The time-dependent radial problem from the start the model counts (module doc).
    Transient,
    /// k_fast / W x t: the zone holds a secondary minimum it does not model (module doc).
    Steady,
    /// The time-dependent radial problem absorbing at the bottom of the secondary minimum the
    /// zone holds as a state of its own, against the entries into it (module doc).
    Secondary,
    /// k_fast / W x t, but the model decides nothing here (no zone: the step resolves the
    /// barrier), so the expected captures it counts are none.
    NoZone,
}

/// A run of `text` (a [`scene_text`] of `count` cells at `fraction`) to its end: its expected
/// captures over the two-body prediction, the pair's W, the reference used and the world at
/// the end.
pub fn rate_ratio(text: &str, count: usize, fraction: f64) -> Result<(f64, f64, Reference, World)> {
    let file = Path::new("validation.toml");
    let scene = Scene::parse(text, file)?.resolve(file)?;
    let (_, interactions) = scene.surface_interactions().map_err(|e| crate::error::Error::Runtime(e.message))?;
    let law = interactions.expect("[interactions] is set").pairs[0].law;
    let temperature = scene.fluid.temperature;
    let viscosity = scene.fluid.viscosity;
    let energy = |h: f64| law.energy(h, RADIUS, RADIUS);
    let w = fuchs_stability_ratio(&energy, 2.0 * RADIUS, temperature, &[1e-9, 2e-9, 4e-9, 8e-9], 1e-10)
        .map_err(crate::error::Error::Runtime)?
        .w;
    let mut world = World::new(&scene, file)?;
    for _ in 0..scene.run.steps {
        world.step()?;
    }
    let t = world.time();
    let judged = world.encounter_judgements().first();
    let zone = judged.and_then(|j| j.encounter.zone().copied().map(|z| (z, j.secondary)));
    let kt = BOLTZMANN * temperature;
    let transient = |capture_gap: f64, edge: f64| {
        let problem = EncounterProblem {
            energy: &energy,
            sum_radii: 2.0 * RADIUS,
            diffusivity: 2.0 * kt / world.props()[0].gamma,
            kt,
            capture_gap,
            start: EncounterStart::OutsideEdge(edge),
        };
        encounter_history(&problem, &[t]).map(|h| h.cumulative_m3[0]).map_err(|e| crate::error::Error::Runtime(format!("encounter rate: {e}")))
    };
    let (cumulative, reference) = match zone {
        Some((z, None)) => match z.secondary {
            Some(s) => (transient(s.gap_m, z.edge_gap_m)?, Reference::Secondary),
            None => (transient(law.bond_gap(), z.edge_gap_m)?, Reference::Transient),
        },
        z => (8.0 * kt / (3.0 * viscosity) / w * t, if z.is_some() { Reference::Steady } else { Reference::NoZone }),
    };
    let volume = count as f64 * 4.0 / 3.0 * PI * RADIUS.powi(3) / fraction;
    let expected = 0.5 * (count * (count - 1)) as f64 / volume * cumulative * contact_value(fraction);
    let counts = world.encounter_counts();
    let measured = if reference == Reference::Secondary { counts.secondary_expected_captures } else { counts.expected_captures };
    Ok((measured / expected, w, reference, world))
}

/// The pair density at contact in a suspension of hard spheres at volume fraction `fraction`,
/// over its dilute limit: the Carnahan-Starling contact value (1 - phi/2) / (1 - phi)^3
/// (Carnahan and Starling, J. Chem. Phys. 51, 635, 1969), whose series, 1 + 5/2 phi + 4.5 phi^2
/// and so on, carries the exact first-order term (a third sphere's excluded volume overlapping both
/// of a pair's at contact) and is within 0.1 % of the exact second-order 4.5904 phi^2 below 10 %.
/// A capture rate limited by a barrier a few nanometres from contact scales with it: the
/// suspension's own cells (at 0.5 %: 1.0126) raise the rate of a real suspension over the
/// two-body problem's, which the reference includes. (The double layer's few nanometres of
/// repulsion widen the excluded spheres by under 2 % of a diameter: under 0.1 % on the value.)
pub fn contact_value(fraction: f64) -> f64 {
    (1.0 - 0.5 * fraction) / (1.0 - fraction).powi(3)
}

/// The encounter cases: name, zeta (V), ionic strength (mol/L), the step over the auto step,
/// and the full validation's tolerance. The last is a wide barrier (28 nm, 11.7 kT at 10 uM,
/// 2 rms steps wide at the default step), not in the full validation. At the default step it
/// was the encounter model's until 24 Dec (1.108 +- 0.021 of k_fast / W over seeds 1-12, 11 %
/// high) and is now the explicit step's, in substeps (`timestep::substeps`, measured by
/// `validation::wide_barriers`: the expected captures here count the model's only); so the case
/// runs at four times the auto step, where the model still takes it (1 rms step wide):
/// 1.083 +- 0.021 over seeds 1-12 of the transient reference (1.136 +- 0.022 of k_fast / W x t;
/// docs/benchmarks.md, "The start's transient"). The 0.1 mM one (-6 mV, W 8.2, 16 nm wide: 1.16
/// rms steps at the default step) gives 1.012 +- 0.023 over seeds 1-12 (1.066 +- 0.024 of k_fast
/// / W x t: the transient was that excess).
///
/// The 100 mM, -25 mV case (A = 1e-20 J) counts entries into its 18.7 kT secondary minimum (W
/// 0.91 to reach it: about diffusion-limited to the 107 nm edge). Pairs formed within a run
/// take part more slowly as doublets, and with them the count falls below the two-body one as
/// the pairs form: to 0.77 in 4 s at 0.5 % (a third of the cells paired, seeds 1-4), to 0.917 +-
/// 0.015 in 4 s at 0.1 % (seeds 1-80). So it runs 1 s at 0.2 % (about 25 entries a run; 2.5 %
/// of the cells paired by the end), 160 runs: 0.941 +- 0.013 (25 Dec 2026). The 6 % deficit is 4.5
/// standard errors and is not all the doublets' (the same design at 1 mM, -8 mV, W 1.1 with
/// the model's edge near diffusion-limited too, gives 0.989 +- 0.020 over 80 runs): it is open
/// (docs/benchmarks.md, "Slow coagulation at 5 %"), and the row's tolerance is 10 %. The other
/// 100 mM case (A = 1e-21 J, the cells' Hamaker constant, -10.5 mV: a 14.7 kT barrier at 0.54
/// nm, 0.3 nm wide, W 633, a 1.6 kT secondary minimum that is not held) measures primary
/// captures: 1.003 +- 0.013 over seeds 1-32.
pub const CASES: [EncounterCase; 7] = [
    EncounterCase::new("encounter_model_w1e3_1mM", -0.010, 0.001, 1.0, 0.05, FRACTION, 32),
    EncounterCase::new("encounter_model_w1e5_1mM", -0.011, 0.001, 1.0, 0.05, FRACTION, 32),
    EncounterCase { duration: 1.0, ..EncounterCase::new("encounter_model_w7e2_100mM", -0.025, 0.1, 1.0, 0.10, 0.002, 160) },
    EncounterCase::new("encounter_model_w1e1_1mM", -0.009, 0.001, 1.0, 0.05, FRACTION, 32),
    EncounterCase::new("encounter_model_w3e3_10uM_wide_long_step", -0.006, 1e-5, 4.0, 0.12, FRACTION, 6),
    EncounterCase::new("encounter_model_w8_100uM", -0.006, 1e-4, 1.0, 0.05, FRACTION, 32),
    EncounterCase { hamaker: Some(1e-21), ..EncounterCase::new("encounter_model_w6e2_100mM_cells", -0.0105, 0.1, 1.0, 0.05, FRACTION, 32) },
];

/// One encounter case: its name, zeta (V), ionic strength (mol/L), step over the auto step, the
/// full validation's tolerance, volume fraction and seeds, and the Hamaker constant (J) if not
/// the default 1e-20.
#[derive(Debug, Clone, Copy)]
pub struct EncounterCase {
    pub name: &'static str,
    pub zeta: f64,
    pub ionic_strength: f64,
    pub dt_factor: f64,
    pub tolerance: f64,
    pub fraction: f64,
    pub seeds: u64,
    pub hamaker: Option<f64>,
    /// Each run's length (s).
    pub duration: f64,
}

impl EncounterCase {
    const fn new(name: &'static str, zeta: f64, ionic_strength: f64, dt_factor: f64, tolerance: f64, fraction: f64, seeds: u64) -> Self {
        EncounterCase { name, zeta, ionic_strength, dt_factor, tolerance, fraction, seeds, hamaker: None, duration: 4.0 }
    }

    /// Its scene for `duration` s at `dt` (s; the auto step if `None`), seed `seed`.
    pub fn scene_text(&self, duration: f64, dt: Option<f64>, seed: u64) -> String {
        let text = scene_text(COUNT, self.fraction, self.zeta, self.ionic_strength, duration, dt, seed);
        match self.hamaker {
            Some(a) => text.replace("[interactions]\n", &format!("[interactions]\n[interactions.vdw]\nhamaker_constant = {a:e}\n")),
            None => text,
        }
    }
}

/// A case over `seeds` (one run of 1000 cells each, the runs in parallel), with tolerance
/// `claim`: its result and each seed's ratio, in seed order.
pub fn case_over_seeds(c: &EncounterCase, seeds: std::ops::RangeInclusive<u64>, claim: f64) -> Result<(CaseResult, Vec<f64>)> {
    use rayon::prelude::*;
    let (name, zeta, ionic_strength, dt_factor, fraction) = (c.name, c.zeta, c.ionic_strength, c.dt_factor, c.fraction);
    let dt = if dt_factor == 1.0 {
        None
    } else {
        let file = Path::new("validation.toml");
        let auto = Scene::parse(&c.scene_text(4.0, None, 1), file)?.resolve(file)?;
        Some(auto.run.dt() * dt_factor)
    };
    let runs: Vec<(f64, f64, Reference)> = seeds
        .clone()
        .into_par_iter()
        .map(|seed| {
            let (r, w, reference, _) = rate_ratio(&c.scene_text(c.duration, dt, seed), COUNT, fraction)?;
            Ok((r, w, reference))
        })
        .collect::<Result<_>>()?;
    let ratios: Vec<f64> = runs.iter().map(|r| r.0).collect();
    let w = runs.first().map_or(f64::NAN, |r| r.1);
    let reference = match runs.first().map(|r| r.2) {
        Some(Reference::Steady) => "k_fast/W x t, the steady rate (the zone holds a secondary minimum the model leaves out, which the radial problem's pairs would fill first: the start line's NOT MODELLED)",
        Some(Reference::NoZone) => "k_fast/W x t (no zone at this step: the model counts nothing)",
        Some(Reference::Secondary) => "the two-body cumulative rate K_s(t) of the radial problem absorbing at the bottom of the secondary minimum the zone holds as a state, from the model's start (theory::encounter): entries into it, not primary captures",
        _ => "the two-body cumulative rate K(t) of the radial problem from the model's start (theory::encounter)",
    };
    let n = ratios.len();
    let (mean, se) = if n > 1 { mean_and_error(&ratios) } else { (ratios[0], 0.07) };
    let result = CaseResult {
        case: name.to_string(),
        reference: 1.0,
        measured: mean,
        tolerance: claim,
        reason: format!(
            "expected captures / ({reference} x the Carnahan-Starling contact value {:.4} of the cells' fraction), W = {w:.4e} ({} mM, {:.1} mV{}{}), {n} run(s) of {COUNT} cells at {} % for {} s (seeds {}-{}): standard error {:.1} %{}",
            contact_value(fraction),
            1e3 * ionic_strength,
            1e3 * zeta,
            c.hamaker.map_or(String::new(), |a| format!(", A = {a:e} J")),
            if dt_factor == 1.0 { String::new() } else { format!(", {dt_factor} x the auto step") },
            100.0 * fraction,
            c.duration,
            seeds.start(),
            seeds.end(),
            100.0 * se,
            if n > 1 { "" } else { " (one run: the 7 % measured per run)" }
        ),
    };
    Ok((result, ratios))
}

/// The named encounter case over `seeds` at its full validation's tolerance, or `None` if no
/// case has the name.
pub fn named_case(name: &str, seeds: std::ops::RangeInclusive<u64>) -> Result<Option<(CaseResult, Vec<f64>)>> {
    match CASES.iter().find(|c| c.name == name) {
        Some(c) => Ok(Some(case_over_seeds(c, seeds, c.tolerance)?)),
        None => Ok(None),
    }
}

fn case(name: &str, seeds: u64, claim: f64) -> Result<CaseResult> {
    let c = CASES.iter().find(|c| c.name == name).expect("a listed case");
    Ok(case_over_seeds(c, 1..=seeds, claim)?.0)
}

/// The W ~ 1e3 case at 1 mM (a 13 kT barrier 3.4 nm wide), quick: six runs (standard error about
/// 7 % / sqrt 6 = 2.9 %), tolerance 10 % (3.4 standard errors; a false alarm about 1 run in 1500).
/// Full: also a W ~ 6e5 case at 1 mM, a W ~ 11 case at 1 mM (7.8 kT), a W ~ 8 case at 0.1 mM
/// (6.2 kT, 16 nm wide) and a W ~ 6e2 case at 100 mM (0.3 nm wide), 32 runs each (standard error
/// 1.2-1.4 %), tolerance 5 % (the issue's); and the entries into the 100 mM secondary minimum
/// (160 runs of 1 s, tolerance 10 %: [`CASES`]). Every case at the auto step: not the 10 uM one at
/// four times it. Measured (25 Dec 2026, `flocdem validate --case NAME --seeds 1-32`; mean +-
/// standard error): W 1.41e3 1.015 +- 0.013, W 6.06e5 1.013 +- 0.013, W 10.7 1.004 +- 0.012, W
/// 8.2 (0.1 mM) 1.007 +- 0.014, W 633 (100 mM) 1.003 +- 0.013. The largest, 1.5 %, leaves 3.5 %
/// to the tolerance, 2.7 standard errors: each row fails about once in 300 runs of the full
/// validation.
pub fn unresolved_barriers(quick: bool) -> Result<Vec<CaseResult>> {
    if quick {
        return Ok(vec![case("encounter_model_w1e3_1mM", 6, 0.10)?]);
    }
    CASES.iter().filter(|c| c.dt_factor == 1.0).map(|c| case(c.name, c.seeds, c.tolerance)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contact_value_follows_the_hard_sphere_virial_series_in_dilute_suspensions() {
        // The exact virial coefficients of hard spheres (B2-B5 in powers of the volume
        // fraction: Z = 1 + 4 phi + 10 phi^2 + 18.365 phi^3 + 28.224 phi^4) give the contact
        // value through Z = 1 + 4 phi g(sigma): 1 + 2.5 phi + 4.591 phi^2 + 7.056 phi^3. The
        // closed form's series has 4.5 and 7: they differ by 0.09 phi^2 and less (the sixth
        // coefficient's term is below 1e-6 at 5 %).
        for phi in [0.001_f64, 0.005, 0.01, 0.02, 0.05] {
            let virial = (10.0 * phi + 18.365 * phi * phi + 28.224 * phi.powi(3)) / 4.0 + 1.0;
            let g = contact_value(phi);
            assert!((g - virial).abs() < 0.1 * phi * phi, "phi {phi}: {g} against {virial}");
        }
        assert!((contact_value(0.005) - 1.0126).abs() < 1e-4);
    }
}
