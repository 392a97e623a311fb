//! Secondary minima held as a state of their own (issue 14, item 2): a pair the encounter model
//! holds in a secondary minimum must spend the Boltzmann share of its time there, at any step.
//!
//! The case: one pair of cells (a = 0.5 um) in a periodic box, 10 mM and -18 mV (A = 1e-20 J, the
//! default interactions): a 4.3 kT secondary minimum at 14.7 nm behind a 39 kT barrier, so no
//! pair crosses into the primary minimum (its transfer probability is 0) and the pair is either
//! held or free outside the zone's edge. Measured: the time-averaged number of held pairs
//! (sampled every [`SAMPLE_EVERY`] steps). Expected, from the law's energy U by Simpson's rule
//! written here (not the encounter module's adaptive quadrature):
//!     Z_s / (Z_s + Z_free),  Z_s = integral_{h_b}^{h_o} 4 pi r^2 exp(-U) dh,
//!     Z_free = V - (4/3) pi r_o^3 + integral_{h_o}^{h_cut} 4 pi r^2 (exp(-(U - U_c)) - 1) dh,
//! h_b the barrier's top, h_o the edge, and outside it the profile the step applies (the law less
//! its value U_c at the cutoff gap h_cut, nothing beyond). With the whole profile outside (U in
//! place of U - U_c) the expectation differs by under 1e-3 here (the reason gives both). The same
//! in a plane (`domain.planar`: a 5.44 um square, 2 pi r for 4 pi r^2, areas for volumes), where
//! the model's rates have their planar forms (`timestep::encounter`).
//!
//! Statistics: a pair released mostly returns; the independent samples are its excursions across
//! the box, about one per (L^2 / D) / dt steps. At the default step (1e-4 s: 14 nm rms) that is
//! 1e5 steps, so the case runs at longer steps (rms relative steps of 0.1-0.2 a), where the
//! encounter model must give the same share: the error quoted is the standard error over seeds.

use super::{CaseResult, mean_and_error};
use super::wells::simpson;
use crate::constants::BOLTZMANN;
use crate::engine::World;
use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::theory::pair::PairLaw;
use std::f64::consts::PI;
use std::path::Path;

/// The cells' radius (m), as `encounters::scene_text` gives it.
const RADIUS: f64 = 0.5e-6;
/// Volume fraction of the two cells: a box of 5.44 um, over twice the surface forces' reach (2.6 um at the longest step).
const FRACTION: f64 = 0.0065;
/// Area fraction of the two discs in a plane: a square of the same 5.44 um.
const PLANAR_FRACTION: f64 = 0.0531;
/// Steps between samples of the held pairs.
pub const SAMPLE_EVERY: u64 = 5;

/// The scene of two cells at step `dt` (s) for `steps` steps, seed `seed`, in a plane if
/// `planar`: the encounter cases' scene (`encounters::scene_text`: 0.5 um cells, default
/// interactions, periodic, no gravity).
pub fn scene_text(dt: f64, steps: u64, seed: u64, planar: bool) -> String {
    let fraction = if planar { PLANAR_FRACTION } else { FRACTION };
    let text = super::encounters::scene_text(2, fraction, -0.018, 0.01, steps as f64 * dt, Some(dt), seed);
    if planar { text.replace("[domain]\n", "[domain]\nplanar = true\n") } else { text }
}

/// What one run measured: the time-averaged held pairs and its expectation (with the applied
/// profile outside, and with the whole one), and the model's releases and transfers.
#[derive(Debug, Clone, Copy)]
pub struct HeldMeasurement {
    pub held: f64,
    pub expected: f64,
    pub expected_whole_profile: f64,
    pub releases: u64,
    pub transfers: u64,
}

/// One run of [`scene_text`].
pub fn measure(dt: f64, steps: u64, seed: u64, planar: bool) -> Result<HeldMeasurement> {
    let file = Path::new("secondary.toml");
    let scene = Scene::parse(&scene_text(dt, steps, seed, planar), file)?.resolve(file)?;
    if scene.is_planar() != planar {
        return Err(Error::Runtime("the scene's dimension is not the one asked for".into()));
    }
    if scene.run.steps != steps {
        return Err(Error::Runtime(format!("the scene runs {} steps, not {steps}", scene.run.steps)));
    }
    let mut world = World::new(&scene, file)?;
    let judged = world.encounter_judgements().first().copied().ok_or_else(|| Error::Runtime("no surface forces".into()))?;
    let (Some(barrier), Some(zone)) = (judged.encounter.barrier(), judged.encounter.zone().copied()) else {
        return Err(Error::Runtime(format!("no encounter zone: {:?}", judged.encounter)));
    };
    if zone.secondary.is_none() {
        return Err(Error::Runtime("the zone holds no secondary minimum".into()));
    }
    let (mut sum, mut samples) = (0.0, 0u64);
    for step in 1..=scene.run.steps {
        world.step()?;
        if step % SAMPLE_EVERY == 0 {
            sum += world.held_pairs().len() as f64;
            samples += 1;
        }
    }
    let (_, interactions) = scene.surface_interactions().map_err(|e| Error::Runtime(e.message))?;
    let interactions = interactions.expect("[interactions] is set");
    let pair = &interactions.pairs[0];
    let cutoff = pair.cutoff_gap_m.expect("a cutoff");
    let kt = BOLTZMANN * scene.fluid.temperature;
    let u = |h: f64| pair.law.energy(h, RADIUS, RADIUS) / kt;
    let shell = |h: f64| if planar { 2.0 * PI * (2.0 * RADIUS + h) } else { 4.0 * PI * (2.0 * RADIUS + h).powi(2) };
    // The ball (planar: disc) of radius r, and the box's volume (area).
    let ball = |r: f64| if planar { PI * r * r } else { 4.0 / 3.0 * PI * r.powi(3) };
    let volume = if planar { 2.0 * ball(RADIUS) / PLANAR_FRACTION } else { 2.0 * ball(RADIUS) / FRACTION };
    let edge = zone.edge_gap_m;
    // Simpson on log-spaced pieces: the well is nanometres wide, the edge a hundred nm out.
    let pieces = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        let n = 64;
        (0..n).map(|k| {
            let (x0, x1) = (a * (b / a).powf(k as f64 / n as f64), a * (b / a).powf((k + 1) as f64 / n as f64));
            simpson(f, x0, x1, 200)
        }).sum()
    };
    let z_s = pieces(barrier.gap_m, edge, &|h| shell(h) * (-u(h)).exp());
    let u_c = u(cutoff);
    let r_o = 2.0 * RADIUS + edge;
    let free = |shift: f64| volume - ball(r_o) + pieces(edge, cutoff, &|h| shell(h) * ((-(u(h) - shift)).exp() - 1.0));
    let counts = world.encounter_counts();
    Ok(HeldMeasurement {
        held: sum / samples as f64,
        expected: z_s / (z_s + free(u_c)),
        expected_whole_profile: z_s / (z_s + free(0.0)),
        releases: counts.secondary_releases,
        transfers: counts.secondary_transfers,
    })
}

/// The held share at rms relative steps of about 0.1 a, 0.14 a and 0.2 a (dt 1.1e-3, 2.3e-3 and
/// 4.5e-3 s), each over eight runs of 18 s of the pair's time (4e6 steps at 4.5e-3 s) in
/// parallel, and in a plane at the longest step, tolerance 5 % (the issue's). Quick: the longest
/// step only, 3D and planar, four runs of 2e6 steps each. Measured (25 Dec 2026, eight runs of
/// 4e6 steps at each step): 0.989 +- 0.025 at 1.1e-3 s, 1.006 +- 0.010 at 2.3e-3 s, 0.993 +-
/// 0.008 at 4.5e-3 s; planar, four runs: 1.013 +- 0.013 at 4.5e-3 s (2e6 steps), 0.984 +- 0.009
/// at 1.1e-3 s (8e6 steps).
pub fn held_fractions(quick: bool) -> Result<Vec<CaseResult>> {
    use rayon::prelude::*;
    let (cases, seeds): (&[(f64, bool)], u64) =
        if quick { (&[(4.5e-3, false), (4.5e-3, true)], 4) } else { (&[(1.1e-3, false), (2.3e-3, false), (4.5e-3, false), (4.5e-3, true)], 8) };
    cases
        .iter()
        .map(|&(dt, planar)| {
            let steps = if quick { 2_000_000 } else { (4e6 * 4.5e-3 / dt).round() as u64 };
            let runs: Vec<HeldMeasurement> = (1..=seeds).into_par_iter().map(|seed| measure(dt, steps, seed, planar)).collect::<Result<_>>()?;
            let ratios: Vec<f64> = runs.iter().map(|r| r.held / r.expected).collect();
            let (mean, se) = mean_and_error(&ratios);
            let first = runs[0];
            let transfers: u64 = runs.iter().map(|r| r.transfers).sum();
            Ok(CaseResult {
                case: format!("secondary_minimum_held_10mM_dt{:.1}ms{}", dt * 1e3, if planar { "_planar" } else { "" }),
                reference: 1.0,
                measured: mean,
                tolerance: 0.05,
                reason: format!(
                    "time-averaged held pairs / Z_s / (Z_s + Z_free) = {:.4} (Simpson here; {:.4} with the whole profile outside the edge), one pair of 0.5 um cells in a 5.44 um periodic {}, 10 mM, -18 mV (4.3 kT at 14.7 nm), dt {dt:.1e} s, {seeds} runs of {steps} steps: standard error {:.1} %, {transfers} transfers to the primary minimum",
                    first.expected,
                    first.expected_whole_profile,
                    if planar { "square (planar)" } else { "box" },
                    100.0 * se
                ),
            })
        })
        .collect()
}
