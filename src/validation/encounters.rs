//! Slow coagulation behind barriers the Brownian step does not resolve (issue 14, item 5): the
//! encounter model's capture rate against the two-body rate k_fast / W, W by the Fuchs
//! quadrature of the case's own pair law (`theory::dlvo::fuchs_stability_ratio`, written apart
//! from the model's resistance integral and per-step calibration in `timestep::encounter`).
//!
//! Measured: the expected captures (the sum of the capture probabilities drawn), whose
//! expectation is that of the captures and whose noise is far lower when captures are rare; in a
//! dilute suspension (0.5 %: the reflected shells' crowding adds about 2 %, estimated in
//! docs/benchmarks.md, "The start's transient in the reference") of N = 1000 cells over
//! a time t they should be (1/2) N (N - 1) / V x K(t). K is the two-body cumulative rate of the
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
//! compared with K_s(t), the same radial problem absorbing at the minimum's bottom. The statistical error of one 4 s run is about
//! 7 % (measured over six seeds, tests/encounter_model.rs); the error quoted per case is the
//! standard error over its seeds.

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
    let expected = 0.5 * (count * (count - 1)) as f64 / volume * cumulative;
    let counts = world.encounter_counts();
    let measured = if reference == Reference::Secondary { counts.secondary_expected_captures } else { counts.expected_captures };
    Ok((measured / expected, w, reference, world))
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
/// Columns: name, zeta (V), ionic strength (mol/L), step over the auto step, tolerance, volume
/// fraction, seeds in the full validation. The 100 mM case counts entries into its secondary
/// minimum (W 0.91 to reach it: 300-340 pairs, about a third of the cells, in 4 s at 0.5 %, where doublets'
/// slower motion took the count to 0.77 of the two-body one, seeds 1-4), so it runs at 0.1 %,
/// where about 80 pairs enter per run: 0.987 +- 0.039 over seeds 1-12 (25 Dec 2026).
pub const CASES: [(&str, f64, f64, f64, f64, f64, u64); 6] = [
    ("encounter_model_w1e3_1mM", -0.010, 0.001, 1.0, 0.12, FRACTION, 6),
    ("encounter_model_w1e5_1mM", -0.011, 0.001, 1.0, 0.12, FRACTION, 6),
    ("encounter_model_w7e2_100mM", -0.025, 0.1, 1.0, 0.12, 0.001, 12),
    ("encounter_model_w1e1_1mM", -0.009, 0.001, 1.0, 0.12, FRACTION, 6),
    ("encounter_model_w3e3_10uM_wide_long_step", -0.006, 1e-5, 4.0, 0.12, FRACTION, 6),
    ("encounter_model_w8_100uM", -0.006, 1e-4, 1.0, 0.12, FRACTION, 6),
];

/// A case over `seeds` (one 4 s run of 1000 cells each, the runs in parallel): its result and
/// each seed's ratio, in seed order.
pub fn case_over_seeds(
    name: &str,
    zeta: f64,
    ionic_strength: f64,
    dt_factor: f64,
    seeds: std::ops::RangeInclusive<u64>,
    claim: f64,
    fraction: f64,
) -> Result<(CaseResult, Vec<f64>)> {
    use rayon::prelude::*;
    let dt = if dt_factor == 1.0 {
        None
    } else {
        let file = Path::new("validation.toml");
        let auto = Scene::parse(&scene_text(COUNT, fraction, zeta, ionic_strength, 4.0, None, 1), file)?.resolve(file)?;
        Some(auto.run.dt() * dt_factor)
    };
    let runs: Vec<(f64, f64, Reference)> = seeds
        .clone()
        .into_par_iter()
        .map(|seed| {
            let (r, w, reference, _) = rate_ratio(&scene_text(COUNT, fraction, zeta, ionic_strength, 4.0, dt, seed), COUNT, fraction)?;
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
            "expected captures / {reference}, W = {w:.4e} ({} mM, {:.1} mV{}), {n} run(s) of {COUNT} cells at {} % for 4 s (seeds {}-{}): standard error {:.1} %{}",
            1e3 * ionic_strength,
            1e3 * zeta,
            if dt_factor == 1.0 { String::new() } else { format!(", {dt_factor} x the auto step") },
            100.0 * fraction,
            seeds.start(),
            seeds.end(),
            100.0 * se,
            if n > 1 { "" } else { " (one run: the 7 % measured per run)" }
        ),
    };
    Ok((result, ratios))
}

/// The named encounter case over `seeds`, or `None` if no case has the name.
pub fn named_case(name: &str, seeds: std::ops::RangeInclusive<u64>) -> Result<Option<(CaseResult, Vec<f64>)>> {
    match CASES.iter().find(|c| c.0 == name) {
        Some(&(name, zeta, ionic, dt_factor, claim, fraction, _)) => Ok(Some(case_over_seeds(name, zeta, ionic, dt_factor, seeds, claim, fraction)?)),
        None => Ok(None),
    }
}

fn case(name: &str, seeds: u64, claim: f64) -> Result<CaseResult> {
    let &(_, zeta, ionic, dt_factor, _, fraction, _) = CASES.iter().find(|c| c.0 == name).expect("a listed case");
    Ok(case_over_seeds(name, zeta, ionic, dt_factor, 1..=seeds, claim, fraction)?.0)
}

/// The W ~ 1e3 case at 1 mM (a 13 kT barrier 3.4 nm wide), quick: six runs (standard error about
/// 7 % / sqrt 6 = 2.9 %), tolerance 10 % (3.4 standard errors; a false alarm about 1 run in 1500).
/// Full: also a W ~ 6e5 case at 1 mM, a W ~ 7e2 case at 100 mM (a barrier at 0.86 nm, and the
/// entries into its secondary minimum measured), a W ~ 11 case at 1 mM (7.8 kT) and a W ~ 8 case
/// at 0.1 mM (6.2 kT, 16 nm wide), six runs each (twelve for 100 mM), tolerance 12 % (every case
/// at the auto step: not the 10 uM one at four times it). Measured (25 Dec 2026, seeds 1-12,
/// `flocdem validate --case NAME --seeds 1-12`; mean +- standard error) against the transient
/// reference: W 1.41e3 1.022 +- 0.021, W 10.7 1.011 +- 0.021, W 6.06e5 1.020 +- 0.021, W 8.2
/// (0.1 mM) 1.012 +- 0.023; 100 mM's entries 0.987 +- 0.039. So 12 % is over 3.5 standard errors
/// of six runs (about 3 %) for each, and 3.1 of twelve at 100 mM (3.9 %).
pub fn unresolved_barriers(quick: bool) -> Result<Vec<CaseResult>> {
    if quick {
        return Ok(vec![case("encounter_model_w1e3_1mM", 6, 0.10)?]);
    }
    CASES.iter().filter(|c| c.3 == 1.0).map(|&(name, _, _, _, claim, _, seeds)| case(name, seeds, claim)).collect()
}
