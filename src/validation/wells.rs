//! Reversible wells (issue 14, item 2): pairs in a well the Brownian step does not resolve,
//! captured and released by the encounter model, must hold the well's Boltzmann weight in
//! equilibrium, at any step.
//!
//! The case: one pair of spheres (a = 0.1 um) in a periodic box, with a JKR well (van der
//! Waals and the double layer off; the fixed JKR zone, h_c = 4 nm, W set for the depth U =
//! (3/2) pi R* W h_c), so the energy is linear inside h_c and zero beyond: the reference
//! integrals below are of a profile written here, not the engine's law. Measured: the
//! time-averaged number of pairs inside a gap `h` (sampled every [`SAMPLE_EVERY`] steps, all
//! pairs by minimum image) for two gaps, the encounter zone's edge (the pairs held by the
//! model) and a fixed 60 nm beyond every step's edge. The expectation is the Boltzmann one,
//! Z(h) / (Z(h) + V - V(h)), Z(h) = integral_0^h 4 pi r^2 exp(-U) dh (Simpson here), V(h) the
//! volume within centre distance 2a + h (with more pairs, times (1/2) N (N - 1), less a crowding
//! correction of about a quarter of the mean number of partners per particle).
//!
//! Statistics: a released pair mostly returns (3D recurrence to a sphere from a step away), so
//! the independent samples are the pair's excursions across the box, one per ~2000 steps at the
//! default step; one run of 2e6 steps measures the bound fraction to about 4 % (measured over
//! seeds, see [`reversible_wells`]). Runs at other steps are as long in physical time.

use super::{CaseResult, mean_and_error};
use crate::constants::BOLTZMANN;
use crate::engine::World;
use crate::error::{Error, Result};
use crate::geom::{CellGrid, Vec3};
use crate::scene::Scene;
use std::f64::consts::PI;
use std::path::Path;

/// JKR cutoff gap of the pair cases' well (m).
const WELL_GAP: f64 = 4e-9;
/// Steps between samples of the pair count.
pub const SAMPLE_EVERY: u64 = 5;
/// The fixed outer gap (m): beyond the edge at every step used here.
pub const OUTER_GAP: f64 = 60e-9;
const TEMPERATURE: f64 = 298.15;

/// One case: `count` spheres of radius `radius` (m) at volume fraction `fraction`, a well of
/// `depth_kt` and width `gap` (m; the JKR zone's cutoff gap), step `dt` (s; 0 for the engine's
/// own, `dt = "auto"`), `steps` steps, seed `seed`.
#[derive(Debug, Clone, Copy)]
pub struct WellCase {
    pub depth_kt: f64,
    pub gap: f64,
    pub radius: f64,
    pub count: usize,
    pub fraction: f64,
    pub dt: f64,
    pub steps: u64,
    pub seed: u64,
}

impl WellCase {
    /// The work of adhesion (J/m^2) that makes the well `depth_kt` deep.
    pub fn work_of_adhesion(&self) -> f64 {
        let reduced = 0.5 * self.radius;
        self.depth_kt * BOLTZMANN * TEMPERATURE / (1.5 * PI * reduced * self.gap)
    }

    pub fn scene_text(&self) -> String {
        let WellCase { radius, count, fraction, dt, steps, seed, gap, .. } = *self;
        let w = self.work_of_adhesion();
        let dt = if dt > 0.0 { format!("{dt:e}") } else { "\"auto\"".to_string() };
        format!(
            r#"
name = "wells"
[[species]]
name = "cells"
count = {count}
volume_fraction = {fraction}
radius = {radius:e}
density = 1080.0
[fluid]
temperature = {TEMPERATURE}
[chemistry]
ionic_strength_mol_per_l = 0.1
[interactions.vdw]
enabled = false
[interactions.edl]
enabled = false
[interactions.jkr]
zone = "fixed"
cutoff_gap = {gap:e}
work_of_adhesion = {w:e}
[domain]
boundary = "periodic"
[gravity]
enabled = false
[run]
dt = {dt}
steps = {steps}
seed = {seed}
"#
        )
    }

    /// The well's energy (k_B T) at gap `h`, written here: linear from -U at contact to 0 at
    /// h_c, zero beyond.
    fn energy_kt(&self, h: f64) -> f64 {
        if h < self.gap { -self.depth_kt * (1.0 - h / self.gap) } else { 0.0 }
    }

    /// Z(h) = integral_0^h 4 pi r^2 exp(-U) dh (m^3), composite Simpson on each side of h_c.
    pub fn bound_weight(&self, h: f64) -> f64 {
        let contact = 2.0 * self.radius;
        let f = |g: f64| 4.0 * PI * (contact + g).powi(2) * (-self.energy_kt(g)).exp();
        if h <= self.gap { simpson(&f, 0.0, h, 2000) } else { simpson(&f, 0.0, self.gap, 2000) + simpson(&f, self.gap, h, 2000) }
    }

    /// Expected number of pairs within gap `h` for the box volume `volume` (m^3).
    pub fn expected_pairs(&self, h: f64, volume: f64) -> f64 {
        let z = self.bound_weight(h);
        let inside = 4.0 / 3.0 * PI * (2.0 * self.radius + h).powi(3);
        let pairs = 0.5 * (self.count * (self.count - 1)) as f64;
        pairs * z / (z + volume - inside)
    }
}

/// Composite Simpson's rule of `f` over [a, b] with `n` (even) intervals: the references here
/// are integrated apart from the engine's adaptive quadrature (`theory::quadrature`).
pub fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let dx = (b - a) / n as f64;
    let inner: f64 = (1..n).map(|k| f(a + k as f64 * dx) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
    (f(a) + f(b) + inner) * dx / 3.0
}

/// What a run measured: time-averaged pairs within the edge and within [`OUTER_GAP`], their
/// expectations, the edge (m) and the releases the model made.
#[derive(Debug, Clone, Copy)]
pub struct WellMeasurement {
    pub edge_gap_m: f64,
    pub zone_pairs: f64,
    pub expected_zone_pairs: f64,
    pub outer_pairs: f64,
    pub expected_outer_pairs: f64,
    pub releases: u64,
}

/// Pairs (of equal radii `radius`) with gap below `edge` and below `outer` at `world`'s positions.
pub fn count_pairs(world: &World, radius: f64, edge: f64, outer: f64) -> (u64, u64) {
    let positions: &[Vec3] = world.positions();
    let sim_box = world.sim_box();
    let reach = 2.0 * radius + outer;
    let grid = CellGrid::new(positions, reach, Some(sim_box));
    let (mut zone, mut shell) = (0, 0);
    grid.for_each_pair(positions, reach, |_, _, d| {
        let gap = d.norm() - 2.0 * radius;
        zone += u64::from(gap < edge);
        shell += u64::from(gap < outer);
    });
    (zone, shell)
}

/// Runs `case` (after `settle` steps not sampled) and measures it.
pub fn measure(case: &WellCase, settle: u64) -> Result<WellMeasurement> {
    let file = Path::new("validation.toml");
    let scene = Scene::parse(&case.scene_text(), file)?.resolve(file)?;
    let mut world = World::new(&scene, file)?;
    let edge = world
        .encounter_judgements()
        .first()
        .and_then(|j| j.encounter.zone().copied())
        .ok_or_else(|| Error::Runtime(format!("the {} kT well got no encounter zone", case.depth_kt)))?
        .edge_gap_m;
    if edge >= OUTER_GAP {
        return Err(Error::Runtime(format!("edge {edge:e} m is beyond the outer gap {OUTER_GAP:e} m")));
    }
    for _ in 0..settle {
        world.step()?;
    }
    let (mut zone, mut outer, mut samples) = (0u64, 0u64, 0u64);
    for step in 0..case.steps {
        world.step()?;
        if step % SAMPLE_EVERY == 0 {
            let (z, o) = count_pairs(&world, case.radius, edge, OUTER_GAP);
            (zone, outer, samples) = (zone + z, outer + o, samples + 1);
        }
    }
    let l = world.sim_box().lengths();
    let volume = l.x * l.y * l.z;
    Ok(WellMeasurement {
        edge_gap_m: edge,
        zone_pairs: zone as f64 / samples as f64,
        expected_zone_pairs: case.expected_pairs(edge, volume),
        outer_pairs: outer as f64 / samples as f64,
        expected_outer_pairs: case.expected_pairs(OUTER_GAP, volume),
        releases: world.encounter_counts().releases,
    })
}

/// The default step of the cases (s): a pair of 0.1 um spheres moves 14 nm rms along an axis.
pub const DEFAULT_DT: f64 = 2e-5;

/// The case of depth `depth_kt` at `dt` (s), seed `seed`, as long in physical time as `steps`
/// at [`DEFAULT_DT`] (at larger steps, as many steps: their box is larger, its excursions
/// rarer); the box as small as the step's neighbour reach allows.
pub fn pair_case(depth_kt: f64, dt: f64, steps_at_default: u64, seed: u64) -> WellCase {
    let fraction = if dt > 2.0 * DEFAULT_DT { 0.0045 } else { 0.015 };
    let steps = (steps_at_default as f64 * DEFAULT_DT / dt.min(DEFAULT_DT)).round() as u64;
    WellCase { depth_kt, gap: WELL_GAP, radius: 0.1e-6, count: 2, fraction, dt, steps, seed }
}

fn well_case(depth_kt: f64, dt: f64, seeds: u64, steps_at_default: u64, tolerance: f64) -> Result<CaseResult> {
    let mut ratios = Vec::new();
    let mut edge = 0.0;
    for seed in 1..=seeds {
        let m = measure(&pair_case(depth_kt, dt, steps_at_default, seed), 1000)?;
        ratios.push(m.zone_pairs / m.expected_zone_pairs);
        edge = m.edge_gap_m;
    }
    let (mean, se) = mean_and_error(&ratios);
    let bound = pair_case(depth_kt, dt, 0, 1);
    Ok(CaseResult {
        case: format!("reversible_well_{depth_kt}kT_dt{:.0}us", dt * 1e6),
        reference: 1.0,
        measured: mean,
        tolerance,
        reason: format!(
            "time-averaged bound fraction (gap below the {:.1} nm edge) / Z_b/(Z_b + V_free) (Boltzmann, Simpson), {seeds} run(s) of {:.1e} s, W_adh {:.3e} J/m2: standard error {:.1} %",
            edge * 1e9,
            (steps_at_default as f64) * DEFAULT_DT,
            bound.work_of_adhesion(),
            100.0 * se
        ),
    })
}

/// Bound fractions of reversible wells. Quick: the 5 kT well at the default step, two runs of
/// 2e6 steps (standard error about 2.5 %), tolerance 12 %. Full: wells of 2, 5 and 10 kT at a
/// quarter of, at, and 4x the default step, eight runs each, tolerance 5 % (the issue's). One run
/// scatters by 3.4 % (16 seeds of the 5 kT well at the default step, 17 Dec 2026), so eight give
/// a standard error near 1.2 %: 5 % is four of them. About 1.5 hours alone on one core (the
/// quarter-step rows are 8e6 steps a run).
pub fn reversible_wells(quick: bool) -> Result<Vec<CaseResult>> {
    if quick {
        return Ok(vec![well_case(5.0, DEFAULT_DT, 2, 2_000_000, 0.12)?]);
    }
    let mut out = Vec::new();
    for depth in [2.0, 5.0, 10.0] {
        for dt in [0.25 * DEFAULT_DT, DEFAULT_DT, 4.0 * DEFAULT_DT] {
            out.push(well_case(depth, dt, 8, 2_000_000, 0.05)?);
        }
    }
    Ok(out)
}

/// Many particles far from the monomer limit (issue 14 item 2): 400 spheres of 0.1 um at 3 %
/// in a well 3 kT deep and 20 nm wide (about 0.5 partners per particle), at step `dt` (s; 0
/// for the engine's own, 8.15e-7 s), seed `seed`. (Its steps are counted by the caller.)
pub fn crowded_case(dt: f64, seed: u64) -> WellCase {
    WellCase { depth_kt: 3.0, gap: 20e-9, radius: 0.1e-6, count: 400, fraction: 0.03, dt, steps: 1, seed }
}

/// The monomer fraction of [`crowded_case`] in equilibrium, from the Metropolis Monte Carlo of
/// tools/well_cluster_mc.c (C, written apart from the engine: hard spheres and the same linear
/// well, single-particle moves): `well_cluster_mc 400 1e-7 0.03 2e-8 3 20000 SEED` gives 0.62004
/// (seed 1) and 0.6269 (seed 2), so 0.6235 +- 0.0035. Ideal mass action of monomers and dimers
/// alone would give 0.737: clusters of three and more matter here.
pub const CROWDED_MONOMER_FRACTION: (f64, f64) = (0.6235, 0.0035);

/// The fraction of particles (equal radii `radius`) with no other within gap `gap` at `world`'s
/// positions.
pub fn monomer_fraction(world: &World, radius: f64, gap: f64) -> f64 {
    let positions: &[Vec3] = world.positions();
    let reach = 2.0 * radius + gap;
    let grid = CellGrid::new(positions, reach, Some(world.sim_box()));
    let mut partnered = vec![false; positions.len()];
    grid.for_each_pair(positions, reach, |i, j, d| {
        if d.norm() - 2.0 * radius < gap {
            (partnered[i], partnered[j]) = (true, true);
        }
    });
    partnered.iter().filter(|&&p| !p).count() as f64 / positions.len() as f64
}

/// Runs [`crowded_case`] at `dt` (s; 0 for the engine's own) for `duration` (s) and samples
/// its monomer fraction every `every` (s) after the first `settle` (s); returns the samples,
/// the error that stopped the run early if one did (the samples then end there), and the bond
/// solve's counts.
pub fn crowded_monomer_fractions(dt: f64, duration: f64, settle: f64, every: f64, seed: u64) -> Result<CrowdedRun> {
    let case = crowded_case(dt, seed);
    let file = Path::new("validation.toml");
    let scene = Scene::parse(&case.scene_text(), file)?.resolve(file)?;
    let mut world = World::new(&scene, file)?;
    let dt = world.dt();
    let steps = (duration / dt).round() as u64;
    let (settle, every) = ((settle / dt).round() as u64, ((every / dt).round() as u64).max(1));
    let mut samples = Vec::new();
    for step in 1..=steps {
        if let Err(e) = world.step() {
            return Ok(CrowdedRun { samples, stopped: Some(e), counts: world.bond_solve_counts() });
        }
        if step > settle && (step - settle) % every == 0 {
            samples.push(monomer_fraction(&world, case.radius, case.gap));
        }
    }
    Ok(CrowdedRun { samples, stopped: None, counts: world.bond_solve_counts() })
}

/// What [`crowded_monomer_fractions`] measured.
#[derive(Debug)]
pub struct CrowdedRun {
    pub samples: Vec<f64>,
    pub stopped: Option<Error>,
    pub counts: crate::forces::surface_forces::BondSolveCounts,
}

/// [`crowded_case`]'s monomer fraction against [`CROWDED_MONOMER_FRACTION`]: two runs of 0.3 s
/// (the well's pairs turn over in 8e-5 s; the fraction settles within 0.02 s, which is left
/// out), sampled every 0.01 s, tolerance 10 % (the issue's). The spread of the samples' means
/// over blocks is about 1.5 % of the fraction per run (0.6474 +- 0.0095 in a run at the
/// engine's own step, 25 Dec 2026); the two runs, at 8e-7 s, gave 0.6554 and 0.6472 (+4.4 %).
/// About 50 s a run on one core. A run the engine stops fails the case: its tolerance is then 0
/// and its reason says why.
pub fn crowded_well(quick: bool) -> Result<Vec<CaseResult>> {
    if quick {
        return Ok(Vec::new());
    }
    let (mut means, mut stopped) = (Vec::new(), Vec::new());
    for seed in 1..=2 {
        let run = crowded_monomer_fractions(8e-7, 0.3, 0.02, 0.01, seed)?;
        let samples = run.samples;
        if let Some(e) = run.stopped {
            stopped.push(format!("seed {seed} stopped after {} samples: {e}", samples.len()));
        }
        if !samples.is_empty() {
            means.push(samples.iter().sum::<f64>() / samples.len() as f64);
        }
    }
    let (mean, se) = if means.is_empty() { (0.0, 0.0) } else { mean_and_error(&means) };
    let (reference, reference_se) = CROWDED_MONOMER_FRACTION;
    let measured = format!("run means {}", means.iter().map(|m| format!("{m:.4}")).collect::<Vec<_>>().join(", "));
    let (tolerance, reason) = if stopped.is_empty() {
        (0.10, format!("monomer fraction of 400 spheres of 0.1 um at 3 % in a 3 kT, 20 nm well, two runs of 0.3 s ({measured}; standard error {se:.4}) against Metropolis Monte Carlo (tools/well_cluster_mc.c, standard error {reference_se}); tolerance the issue's"))
    } else {
        (0.0, format!("FAILED, a run stopped ({}); {measured}", stopped.join("; ")))
    };
    Ok(vec![CaseResult { case: "crowded_well_3kT_3pct".to_string(), reference, measured: mean, tolerance, reason }])
}
