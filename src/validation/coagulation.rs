//! Many-body coagulation rates: a 3D dilute suspension is run, every monomer-monomer capture
//! is counted between frequent samples of aggregate membership
//! ([`crate::theory::kinetics::MonomerCaptures`]), and the count is compared with what the
//! two-body rate predicts for the monomers present, (1/2) k(t) N1^2 / V integrated over the run.
//!
//! k(t) is the numerical solution of the radial Smoluchowski problem with the scene's own DLVO
//! profile ([`crate::theory::encounter`]): its long-time value is 8 kT / (3 mu W) with W
//! Fuchs's stability ratio, and it carries the transient (1 + R/sqrt(pi D t) without
//! interactions) that a random start has. The total number of aggregates is not used: in a
//! free-draining simulation (no hydrodynamic interaction) a cluster of i particles diffuses
//! as D/i, so cluster-cluster kernels differ from the monomer one and N(t) does not follow
//! the constant-kernel law; the monomer-monomer rate is what the closed form is about.
//!
//! Capture is landing within the JKR cutoff gap h_c: the profile's primary minimum or bond is
//! deep there. The solved problem absorbs at the same gap.

use super::CaseResult;
use super::scenes::{file, first_pair_law, scene};
use crate::analysis::aggregates::component_labels;
use crate::theory::encounter::{EncounterProblem, EncounterStart, encounter_history};
use crate::theory::kinetics::MonomerCaptures;
use crate::constants::BOLTZMANN;
use crate::engine::World;
use crate::error::{Error, Result};
use crate::theory::dlvo::fuchs_stability_ratio;
use crate::theory::pair::PairLaw;
use crate::scene::ResolvedScene;
use std::time::Instant;

/// What one coagulation run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct CoagulationMeasurement {
    pub n_particles: usize,
    pub dt_s: f64,
    pub steps: u64,
    pub t_end_s: f64,
    pub wall_s: f64,
    /// Monomer-monomer captures counted.
    pub captures: u64,
    /// Captures the two-body rate predicts for the monomers present.
    pub expected: f64,
    /// Aggregates whose first join could not be told apart (see [`MonomerCaptures`]).
    pub ambiguous: u64,
    pub breakups: u64,
    /// Monomers at the start and at the end.
    pub monomers_start: usize,
    pub monomers_end: usize,
    /// Fuchs stability ratio of the scene's profile.
    pub stability_ratio: f64,
    /// Pair-steps in which the capture limiter acted.
    pub capture_limited_pairs: u64,
}

impl CoagulationMeasurement {
    /// Measured over predicted monomer-monomer captures.
    pub fn ratio(&self) -> f64 {
        self.captures as f64 / self.expected
    }

    /// Relative standard error of the ratio: captures are a sum of rare, nearly independent
    /// events (Poisson), so 1/sqrt(count).
    pub fn relative_std_error(&self) -> f64 {
        1.0 / (self.captures.max(1) as f64).sqrt()
    }
}

/// Runs `scene` (one species, 3D, periodic, JKR on) to its duration, sampling membership every
/// `sample_interval_s`, and compares the monomer-monomer captures with the two-body prediction.
/// `progress` is called with the fraction done at each sample.
pub fn measure(scene: &ResolvedScene, sample_interval_s: f64, mut progress: impl FnMut(f64)) -> Result<CoagulationMeasurement> {
    let law = first_pair_law(scene)?;
    let capture_gap = law
        .attraction
        .and_then(|a| a.jkr_cutoff_gap())
        .ok_or_else(|| Error::Input("coagulation scene: [interactions.jkr] must be on (capture is a bond)".into()))?;
    let mut world = World::new(scene, file())?;
    let started = Instant::now();
    let t_end = scene.run.duration;
    let radius = world.props()[0].radius;
    let tolerance = capture_gap / radius;
    let labels = |w: &World| component_labels(&w.snapshot().particles, tolerance);
    let mut counter = MonomerCaptures::new(labels(&world)?);
    let mut times = vec![0.0];
    let sample_steps = ((sample_interval_s / world.dt()).round() as u64).max(1);
    let total_steps = (t_end / world.dt()).round() as u64;
    while world.step_count() < total_steps {
        for _ in 0..sample_steps.min(total_steps - world.step_count()) {
            world.step()?;
        }
        counter.observe(labels(&world)?);
        times.push(world.time());
        progress(world.step_count() as f64 / total_steps as f64);
    }
    let wall_s = started.elapsed().as_secs_f64();
    let p = &world.props()[0];
    let temperature = scene.fluid.temperature;
    let kt = BOLTZMANN * temperature;
    let energy = |h: f64| law.energy(h, radius, radius);
    let problem = EncounterProblem {
        energy: &energy,
        sum_radii: 2.0 * radius,
        diffusivity: kt * 2.0 / p.gamma,
        kt,
        capture_gap,
        start: EncounterStart::Uniform,
    };
    let history = encounter_history(&problem, &times[1..]).map_err(|e| Error::Runtime(format!("encounter rate: {e}")))?;
    let mut cumulative = vec![0.0];
    cumulative.extend(history.cumulative_m3);
    let l = world.sim_box().lengths();
    let volume = l.x * l.y * l.z;
    let w = fuchs_stability_ratio(&energy, 2.0 * radius, temperature, &[capture_gap], 1e-10)
        .map_err(|e| Error::Runtime(format!("Fuchs stability ratio: {e}")))?
        .w;
    Ok(CoagulationMeasurement {
        n_particles: world.len(),
        dt_s: world.dt(),
        steps: world.step_count(),
        t_end_s: world.time(),
        wall_s,
        captures: counter.captures,
        expected: counter.expected_captures(&cumulative, volume),
        ambiguous: counter.ambiguous,
        breakups: counter.breakups,
        monomers_start: counter.monomers[0],
        monomers_end: *counter.monomers.last().expect("one sample at least"),
        stability_ratio: w,
        capture_limited_pairs: world.capture_limited_pairs(),
    })
}

/// Scene text of a 3D periodic dilute suspension of 0.5 um spheres in water: `n` particles at
/// volume fraction `phi`, Hamaker 1e-20 J, JKR bonds (W = 1e-3 J/m^2), `chemistry` (ionic
/// strength and zeta), run for `duration` s at `dt` ("auto" or a number), Brownian, no gravity.
pub fn suspension_text(n: usize, phi: f64, chemistry: &str, duration: f64, dt: &str, seed: u64) -> String {
    format!(
        r#"
        name = "coagulation"
        [[species]]
        name = "spheres"
        count = {n}
        volume_fraction = {phi}
        radius = 0.5e-6
        density = 1050.0
        [gravity]
        enabled = false
        [domain]
        boundary = "periodic"
        [chemistry]
        {chemistry}
        [interactions.vdw]
        enabled = true
        hamaker_constant = 1e-20
        [interactions.edl]
        enabled = true
        [interactions.jkr]
        enabled = true
        zone = "fixed"                # h_c = 4 nm: the capture gap of docs/benchmarks.md's rates
        work_of_adhesion = 1e-3
        [run]
        dt = {dt}
        duration = {duration}
        seed = {seed}
        "#
    )
}

/// Chemistry of the fast case: Debye length 3 nm (10.3 mM), zeta -10 mV: no barrier, W = 0.91.
pub const FAST_CHEMISTRY: &str = "ionic_strength_mol_per_l = 0.0103\n[chemistry.species.spheres]\nzeta = -0.010";

/// Chemistry of the slow case: Debye length 96 nm (1e-5 M: nearly deionised water), zeta -4.5 mV:
/// a double-layer barrier of 5.5 kT at a gap of 34 nm, W = 11.9. The long Debye length (a fifth
/// of the radius) makes the barrier wide, so that the Brownian step (rms 14 nm relative) crosses
/// it in several steps; a barrier a few nm wide would need the encounter step (`resolve_encounters`).
pub const SLOW_CHEMISTRY: &str = "ionic_strength_mol_per_l = 1e-5\n[chemistry.species.spheres]\nzeta = -0.0045";

/// One coagulation case: monomer-monomer captures against the two-body prediction. Full: the
/// issue's `claim` as tolerance, with enough captures that the statistical error is well below
/// it; quick: a small run, tolerance 3.5 standard errors (a false alarm 1 run in 2000).
fn rate_case(name: &str, chemistry: &str, phi: f64, (n, duration): (usize, f64), claim: f64, quick: bool) -> Result<CaseResult> {
    let s = scene(&suspension_text(n, phi, chemistry, duration, "\"auto\"", 3))?;
    let m = measure(&s, 0.02, |_| {})?;
    let e = m.relative_std_error();
    let tolerance = if quick { 3.5 * e } else { claim };
    Ok(CaseResult {
        case: format!("{name}_n{n}"),
        reference: m.expected,
        measured: m.captures as f64,
        tolerance,
        reason: format!(
            "monomer-monomer captures against the two-body rate (Fuchs W = {:.3}, with its transient); {} captures: statistical error {:.1} %{}{}",
            m.stability_ratio,
            m.captures,
            100.0 * e,
            if quick { ", tolerance 3.5 of it" } else { "" },
            if m.breakups > 0 { format!("; {} aggregates split", m.breakups) } else { String::new() },
        ),
    })
}

/// Fast coagulation (no barrier, W = 0.91) within 5 %; slow coagulation behind a 5.5 kT barrier
/// (W = 11.9) within 15 % (issue 7).
///
/// The full fast case runs at 0.25 %: the two-body rate is the dilute limit, and at 1 % the
/// many-body excess is measured at 7 % (16 000 spheres to 1 s: 1.071 +- 0.018): excluded volume
/// raises the contact density of a random placement by about 2.5 phi, and the reacting monomers
/// screen each other beyond xi = (4 pi R n)^-1/2 = 2 um (Felderhof and Deutch's sqrt(3 phi_c),
/// phi_c the volume fraction of capture spheres, 0.08 at 1 %). Both fall with phi.
pub fn coagulation_rates(quick: bool) -> Result<Vec<CaseResult>> {
    let (fast_phi, fast) = if quick { (0.01, (1000, 0.5)) } else { (0.0025, (16000, 2.0)) };
    let slow = if quick { (1000, 1.0) } else { (4000, 6.0) };
    Ok(vec![
        rate_case("fast_coagulation_rate", FAST_CHEMISTRY, fast_phi, fast, 0.05, quick)?,
        rate_case("slow_coagulation_rate", SLOW_CHEMISTRY, 0.02, slow, 0.15, quick)?,
    ])
}
