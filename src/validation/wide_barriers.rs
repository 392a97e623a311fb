//! Barriers wide in rms steps (issue 14 item 1: "barriers 0.5-100 nm wide", W up to 1e6): the
//! explicit step crosses a barrier several rms steps wide by itself, and its rate rests on how
//! well the step follows the pair's drift over the barrier. This measured the plain step too low
//! for high barriers (docs/benchmarks.md, "Barriers the step resolves"); its pairs there now move
//! in substeps (`timestep::substeps`), which this measures within 5 %. The sampling runs with the encounter model off
//! (`run.encounter_model = false`), so that it measures the explicit step at any step. Counting captures does not reach W of 1e3 and beyond
//! (a dilute suspension makes one in hours), so this measures the step where the rate is
//! decided: the probability that a pair started on the barrier's outer flank crosses it before it
//! diffuses away.
//!
//! Measured by forward-flux sampling with the engine's own step: pairs of cells far apart in one
//! periodic world, each started at the gap `lambda_0` (the outer flank, 4 kT below the top) and
//! followed until it reaches the next interface (a success, whose relative position seeds the
//! next stage) or the outer gap `h_A` (a failure: the profile is within 0.5 kT of zero there);
//! interfaces 1 kT apart up to the top and down the inner flank to `h_B`, 6 kT below the top,
//! where no pair comes back. The product of the stages' fractions is the splitting probability
//! P(lambda_0), against the radial problem's P = int_{lambda_0}^{h_A} e^{U/kT} / r^2 dr /
//! int_{h_B}^{h_A} e^{U/kT} / r^2 dr by Simpson's rule over the pair's profile (written here, apart
//! from the engine and from `theory::dlvo`'s quadratures). Relative statistical error:
//! sqrt(sum_i (1 - p_i) / (p_i M_i)), M_i the stage's trials.
//!
//! What P(lambda_0) tests: the capture rate of the whole approach is the flux to lambda_0 (free
//! diffusion in a weak potential, which the step resolves) times P(lambda_0), so the rate's
//! relative error is P's. A discrete step sees a boundary only at its ends; at `h_B`, deep inside,
//! and at `h_A`, where e^{U} is 4 kT below its value at lambda_0, that shifts P by under 1e-3.

use super::CaseResult;
use super::wells::simpson;
use crate::constants::BOLTZMANN;
use crate::engine::{InitialParticles, World};
use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::scene::Scene;
use crate::theory::pair::PairLaw;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const RADIUS: f64 = 0.5e-6;
/// Pairs sit this far apart (m): beyond the force cutoff of every case here.
const SPACING: f64 = 5e-6;

/// A measured splitting probability and the radial problem's.
#[derive(Debug, Clone)]
pub struct Crossing {
    /// The product of the stages' fractions.
    pub measured: f64,
    /// Its relative standard error.
    pub relative_error: f64,
    /// The radial problem's P(lambda_0).
    pub reference: f64,
    /// Barrier height (kT) and its gap (m), W of the profile, the step (s) and its rms relative
    /// displacement along an axis (m).
    pub barrier_kt: f64,
    pub barrier_gap: f64,
    pub step: f64,
    pub rms_step: f64,
    /// Each stage's successes and trials.
    pub stages: Vec<(usize, usize)>,
}

/// The scene: `pairs` pairs in a periodic box, `ionic_strength`, zeta `zeta`, default
/// interactions, no gravity, the step `dt` (auto if `None`), the encounter model off (the
/// sampling measures the explicit step, also where the model would take the barrier).
fn scene_text(pairs: usize, zeta: f64, ionic_strength: f64, dt: Option<f64>, seed: u64) -> String {
    let side = (pairs as f64).cbrt().ceil() as usize;
    let edge = side as f64 * SPACING;
    let dt = dt.map_or("\"auto\"".to_string(), |dt| format!("{dt:e}"));
    format!(
        "name = \"wide_barrier\"\n[[species]]\nname = \"cells\"\ncount = {}\nradius = {RADIUS:e}\ndensity = 1080.0\n[domain]\nboundary = \"periodic\"\nsize = [{edge:e}, {edge:e}, {edge:e}]\n[chemistry]\nionic_strength_mol_per_l = {ionic_strength}\n[chemistry.species.cells]\nzeta = {zeta}\n[interactions]\n[gravity]\nenabled = false\n[run]\ndt = {dt}\nencounter_model = false\nsteps = 1\nseed = {seed}\n",
        2 * pairs
    )
}

/// The radial problem's probability that a pair at gap `start` reaches `inner` before `outer`
/// (absorbing both), with the profile `u` (kT) and the sum of radii `sum_radii`:
/// int_start^outer e^u / r^2 / int_inner^outer e^u / r^2, the denominator split at `top` (the
/// barrier's gap, where the integrand peaks).
fn splitting(u: &dyn Fn(f64) -> f64, sum_radii: f64, start: f64, inner: f64, top: f64, outer: f64) -> f64 {
    let integrand = |h: f64| u(h).exp() / (sum_radii + h).powi(2);
    let n = 20_000;
    let from = |a: f64| if a < top { simpson(&integrand, a, top, n) + simpson(&integrand, top, outer, n) } else { simpson(&integrand, a, outer, n) };
    from(start) / from(inner)
}

/// The gap between `lo` and `hi` where `u` (decreasing away from the top, on that side) falls to
/// `level`, by bisection.
fn gap_at(u: &dyn Fn(f64) -> f64, level: f64, mut near: f64, mut far: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (near + far);
        if u(mid) > level {
            near = mid;
        } else {
            far = mid;
        }
    }
    0.5 * (near + far)
}

/// Forward-flux sampling of the splitting probability from the barrier's outer flank, `pairs`
/// trials per stage, the step `dt_factor` times the scene's auto step.
pub fn explicit_crossing(zeta: f64, ionic_strength: f64, dt_factor: f64, pairs: usize, seed: u64) -> Result<Crossing> {
    let file = Path::new("wide_barrier.toml");
    let auto = Scene::parse(&scene_text(pairs, zeta, ionic_strength, None, seed), file)?.resolve(file)?;
    let dt = auto.run.dt() * dt_factor;
    let text = |seed: u64| scene_text(pairs, zeta, ionic_strength, Some(dt), seed);
    let scene = Scene::parse(&text(seed), file)?.resolve(file)?;
    let (_, interactions) = scene.surface_interactions().map_err(|e| Error::Runtime(e.message))?;
    let law = interactions.expect("[interactions] is set").pairs[0].law;
    let kt = BOLTZMANN * scene.fluid.temperature;
    let u = |h: f64| law.energy(h, RADIUS, RADIUS) / kt;
    // The barrier's top: the largest U over gaps 0.5 nm to 1 um.
    let grid: Vec<f64> = (0..=4000).map(|k| 0.5e-9 * (2000.0f64).powf(k as f64 / 4000.0)).collect();
    let top = grid.iter().copied().max_by(|a, b| u(*a).total_cmp(&u(*b))).unwrap();
    let u_top = u(top);
    if u_top < 5.0 {
        return Err(Error::Runtime(format!("the profile's barrier is {u_top:.2} kT: the sampling needs at least 5")));
    }
    let outer_end = 2e-6;
    let lambda0 = gap_at(&u, u_top - 4.0, top, outer_end);
    let outer = gap_at(&u, 0.5, top, outer_end);
    let inner = |level: f64| gap_at(&u, level, top, 0.2e-9);
    let mut interfaces = vec![lambda0];
    for k in 1..=3 {
        interfaces.push(gap_at(&u, u_top - 4.0 + k as f64, top, outer_end));
    }
    interfaces.extend([top, inner(u_top - 2.0), inner(u_top - 6.0)]);
    let reference = splitting(&u, 2.0 * RADIUS, lambda0, *interfaces.last().unwrap(), top, outer);

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Stage 0 starts every pair at lambda_0, in a random direction.
    let mut starts: Vec<Vec3> = (0..pairs)
        .map(|_| {
            let d = loop {
                let v = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                if v.norm() > 0.1 && v.norm() <= 1.0 {
                    break v.normalize();
                }
            };
            d * (2.0 * RADIUS + lambda0)
        })
        .collect();
    let side = (pairs as f64).cbrt().ceil() as usize;
    let mut stages = Vec::new();
    let mut measured = 1.0;
    let mut variance = 0.0;
    for (stage, &target) in interfaces.iter().enumerate().skip(1) {
        let scene = Scene::parse(&text(seed * 1000 + stage as u64), file)?.resolve(file)?;
        let mut positions = Vec::with_capacity(2 * pairs);
        for k in 0..pairs {
            let cell = Vec3::new((k % side) as f64, ((k / side) % side) as f64, (k / (side * side)) as f64);
            let centre = (cell + Vec3::new(0.5, 0.5, 0.5)) * SPACING;
            let rel = starts[k % starts.len()];
            positions.push(centre - rel / 2.0);
            positions.push(centre + rel / 2.0);
        }
        let init = InitialParticles { species: vec![0; 2 * pairs], radii: vec![RADIUS; 2 * pairs], positions, velocities: Vec::new() };
        let mut world = World::with_particles(&scene, init, file)?;
        let mut decided = vec![false; pairs];
        let mut successes = Vec::new();
        let mut open = pairs;
        let mut steps = 0usize;
        while open > 0 {
            world.step()?;
            steps += 1;
            let p = world.positions();
            for k in 0..pairs {
                if decided[k] {
                    continue;
                }
                let rel = p[2 * k + 1] - p[2 * k];
                let gap = rel.norm() - 2.0 * RADIUS;
                if gap <= target {
                    successes.push(rel);
                } else if gap < outer {
                    continue;
                }
                decided[k] = true;
                open -= 1;
            }
            if steps > 200_000 {
                return Err(Error::Runtime(format!("stage {stage}: {open} of {pairs} pairs undecided after 200 000 steps")));
            }
        }
        let fraction = successes.len() as f64 / pairs as f64;
        stages.push((successes.len(), pairs));
        if successes.is_empty() {
            return Err(Error::Runtime(format!("stage {stage}: no pair of {pairs} reached the interface at {target:e} m")));
        }
        measured *= fraction;
        variance += (1.0 - fraction) / (fraction * pairs as f64);
        starts = successes;
    }
    let d_rel = 2.0 * kt / (6.0 * std::f64::consts::PI * scene.fluid.viscosity * RADIUS);
    Ok(Crossing {
        measured,
        relative_error: variance.sqrt(),
        reference,
        barrier_kt: u_top,
        barrier_gap: top,
        step: dt,
        rms_step: (2.0 * d_rel * dt).sqrt(),
        stages,
    })
}

/// The cases, at 10 uM unless said: W 3e3 and 5e5 at a
/// quarter of the auto step, W 3e3 and 5e5 at the auto step (2.0 and 1.5 rms steps wide), W 3e3
/// at four times it (1.0 rms step; the encounter model's there, sampled here with it off), W 3e3
/// at a sixteenth (the same barrier 8 rms steps wide: the
/// sampling's check that the deficit is the step's and shrinks with it), and W 5e1 (7.3 kT, 40
/// nm wide) and W 1e1 (the slow-coagulation validation's pair) at the auto step, where the
/// explicit step takes them by default; and 0.1 mM, -6 mV (W 8.2, 1.16 rms steps at the auto
/// step, the encounter model's there): case name, zeta (V), ionic strength (mol/L), the step
/// over the auto step.
pub const CASES: [(&str, f64, f64, f64); 9] = [
    ("explicit_barrier_w3e3_10uM", -0.006, 1e-5, 0.25),
    ("explicit_barrier_w3e3_10uM_default_step", -0.006, 1e-5, 1.0),
    ("explicit_barrier_w3e3_10uM_long_step", -0.006, 1e-5, 4.0),
    ("explicit_barrier_w5e5_10uM", -0.007, 1e-5, 0.25),
    ("explicit_barrier_w5e5_10uM_default_step", -0.007, 1e-5, 1.0),
    ("explicit_barrier_w3e3_10uM_fine_step", -0.006, 1e-5, 0.0625),
    ("explicit_barrier_w5e1_10uM", -0.005, 1e-5, 1.0),
    ("explicit_barrier_w1e1_10uM", -0.0045, 1e-5, 1.0),
    ("explicit_barrier_w8_100uM_default_step", -0.006, 1e-4, 1.0),
];

/// One case with `pairs` trials per stage and `seed`.
pub fn case(name: &str, zeta: f64, ionic_strength: f64, dt_factor: f64, pairs: usize, seed: u64) -> Result<CaseResult> {
    let c = explicit_crossing(zeta, ionic_strength, dt_factor, pairs, seed)?;
    let stages: Vec<String> = c.stages.iter().map(|(s, m)| format!("{s}/{m}")).collect();
    Ok(CaseResult {
        case: name.to_string(),
        reference: c.reference,
        measured: c.measured,
        // The 5 %, against a sampling error of about 4 % per seed: these run over seeds
        // (`flocdem validate --case NAME --seeds A-B`, 20-80 s per seed), not in the full
        // validation; `tests/wide_barriers.rs` runs one of them over two seeds.
        tolerance: 0.05,
        reason: format!(
            "splitting probability from 4 kT below a {:.1} kT barrier at {:.1} nm, by forward-flux sampling of the explicit step at dt {:.3e} s ({:.1} nm rms), stages {}: standard error {:.1} %",
            c.barrier_kt,
            1e9 * c.barrier_gap,
            c.step,
            1e9 * c.rms_step,
            stages.join(" "),
            100.0 * c.relative_error
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_splitting_probability_of_free_diffusion_is_the_closed_form() {
        // U = 0: P = (1/r0 - 1/r_A) / (1/r_B - 1/r_A), r = 2a + h.
        let (s, r0, rb, ra) = (1e-6, 50e-9, 5e-9, 300e-9);
        let closed = (1.0 / (s + r0) - 1.0 / (s + ra)) / (1.0 / (s + rb) - 1.0 / (s + ra));
        let p = splitting(&|_| 0.0, s, r0, rb, 20e-9, ra);
        assert!((p - closed).abs() < 1e-10 * closed, "{p} against {closed}");
        // A linear ramp U = -h / l: the integrand is e^{-h/l} / r^2, checked against a
        // trapezoid rule of a million intervals written here.
        let l = 30e-9;
        let ramp = |h: f64| -h / l;
        let trapezoid = |a: f64, b: f64| {
            let n = 1_000_000;
            let dh = (b - a) / n as f64;
            (0..=n).map(|k| {
                let h = a + k as f64 * dh;
                let w = if k == 0 || k == n { 0.5 } else { 1.0 };
                w * (ramp(h)).exp() / (s + h).powi(2)
            }).sum::<f64>() * dh
        };
        let expected = trapezoid(r0, ra) / trapezoid(rb, ra);
        let p = splitting(&ramp, s, r0, rb, 20e-9, ra);
        assert!((p - expected).abs() < 1e-8 * expected, "{p} against {expected}");
    }
}
