//! Two particles under the scene's surface forces (no Brownian force) against independent
//! references (src/forces/approach.rs): overdamped approach times by quadrature at the step the
//! interaction rule picks, the JKR pull-off threshold (3/2) pi R* W, and the push needed to
//! cross a double-layer barrier (its peak repulsive force).

use super::CaseResult;
use super::scenes::{RADIUS, first_pair_law, world_with};
use crate::engine::World;
use crate::error::{Error, Result};
use crate::theory::approach::overdamped_approach_time;
use crate::theory::dlvo::DlvoPair;
use crate::theory::pair::PairLaw;
use crate::timestep::interaction::{DEFAULT_STEP_FRACTION, pair_time_step};
use crate::forces::{ForceContext, ForceModel};
use crate::scene::ResolvedScene;
use crate::scene::interactions::interaction_time_step;
use crate::geom::Vec3;
use std::f64::consts::PI;

const MU: f64 = 0.89e-3;
/// JKR cutoff gap of the cases, m.
const HC: f64 = 4e-9;

/// vdW with JKR below 4 nm, no double layer.
const VDW_JKR: &str = r#"
    [interactions]
    [interactions.vdw]
    hamaker_constant = 1e-20
    [interactions.edl]
    enabled = false
    [interactions.jkr]
    cutoff_gap = 4e-9
    work_of_adhesion = 1e-3
"#;

/// 1 mM, zeta -10 mV, A = 1e-20 J, JKR W = 1e-3 J/m^2 below 4 nm: a 13 kT barrier at 5.7 nm.
const BARRIER: &str = r#"
    [chemistry]
    ionic_strength_mol_per_l = 0.001
    [chemistry.species.species0]
    zeta = -0.010
    [interactions]
    [interactions.vdw]
    hamaker_constant = 1e-20
    [interactions.jkr]
    cutoff_gap = 4e-9
    work_of_adhesion = 1e-3
"#;

fn pair_scene(extra: &str, viscosity: f64, dt: f64) -> Result<ResolvedScene> {
    super::scenes::scene(&format!(
        r#"
        [[species]]
        radius = {RADIUS:e}
        density = 1050.0
        volume_fraction = 1e-3
        [fluid]
        viscosity = {viscosity:e}
        [brownian]
        enabled = false
        rotational = false
        [gravity]
        enabled = false
        [domain]
        boundary = "walls"
        size = [2e-5, 2e-5, 2e-5]
        {extra}
        [run]
        dt = {dt:e}
        steps = 10
        "#
    ))
}

fn pair_world(s: &ResolvedScene, h0: f64) -> Result<World> {
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let half = RADIUS + h0 / 2.0;
    world_with(s, vec![c - Vec3::new(half, 0.0, 0.0), c + Vec3::new(half, 0.0, 0.0)], RADIUS)
}

fn gap(w: &World) -> f64 {
    (w.positions()[1] - w.positions()[0]).norm() - 2.0 * RADIUS
}

/// Time at which the gap first falls to `h1`, interpolated within the step (NaN if never).
fn arrival_time(w: &mut World, h1: f64, max_steps: usize) -> Result<f64> {
    let mut before = gap(w);
    for _ in 0..max_steps {
        w.step()?;
        let after = gap(w);
        if after <= h1 {
            return Ok(w.time() - w.dt() * (h1 - after) / (before - after));
        }
        before = after;
    }
    Ok(f64::NAN)
}

fn approach_case(case: &str, text: &str, viscosity: f64, h0_of: impl Fn(&DlvoPair) -> f64) -> Result<CaseResult> {
    let p = approach_against_step(case, text, viscosity, h0_of, &[1.0])?.remove(0);
    Ok(CaseResult {
        case: case.into(),
        reference: p.reference,
        measured: p.measured,
        tolerance: 0.01,
        reason: format!(
            "deterministic; first-order step error at the interaction rule's dt = {:.2e} s ({:.0} steps; tests/approach.rs measures order 1)",
            p.dt,
            p.reference / p.dt
        ),
    })
}

/// One approach of the run-time-against-error table: dt (s), steps, wall time of the steps (s),
/// measured and reference approach time (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachPoint {
    pub dt: f64,
    pub steps: u64,
    pub wall_s: f64,
    pub measured: f64,
    pub reference: f64,
}

/// The approach of a pair under the law of scene sections `text` (fluid viscosity `viscosity`)
/// from the gap `h0_of` its law gives down to the JKR gap, at dt = each of `factors` x the
/// interaction rule's step, against its quadrature; `case` names it in errors.
fn approach_against_step(
    case: &str,
    text: &str,
    viscosity: f64,
    h0_of: impl Fn(&DlvoPair) -> f64,
    factors: &[f64],
) -> Result<Vec<ApproachPoint>> {
    let probe = pair_scene(text, viscosity, 1e-6)?;
    let law = first_pair_law(&probe)?;
    let h0 = h0_of(&law);
    let gamma = 6.0 * PI * viscosity * RADIUS;
    let reference = overdamped_approach_time(&|h| law.force(h, RADIUS, RADIUS), h0, HC, gamma, gamma, &[HC], 1e-12)
        .map_err(|e| Error::Runtime(format!("{case}: reference: {e}")))?;
    let interactions = probe.surface_interactions().ok().and_then(|x| x.1).expect("interactions");
    let rule = interaction_time_step(&probe, &interactions, DEFAULT_STEP_FRACTION, None).expect("a resolving step");
    let mut points = Vec::new();
    for &factor in factors {
        let dt = factor * rule;
        let mut w = pair_world(&pair_scene(text, viscosity, dt)?, h0)?;
        let t = std::time::Instant::now();
        let measured = arrival_time(&mut w, HC, 20_000_000)?;
        points.push(ApproachPoint { dt, steps: w.step_count(), wall_s: t.elapsed().as_secs_f64(), measured, reference });
    }
    Ok(points)
}

/// The van der Waals approach from 40 nm to the JKR gap (the `approach_time_vdw_40nm_to_contact`
/// case) at dt = each of `factors` x the interaction rule's step, against its quadrature.
pub fn vdw_approach_against_step(factors: &[f64]) -> Result<Vec<ApproachPoint>> {
    approach_against_step("approach_time_vdw_40nm_to_contact", VDW_JKR, MU, |_| 40e-9, factors)
}

/// A separating load on particles 0 and 1 along their line of centres (N, > 0 pulls apart).
pub struct CentralLoad(pub f64);

impl ForceModel for CentralLoad {
    fn name(&self) -> &'static str {
        "validation_central_load"
    }

    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        let n = (ctx.positions[1] - ctx.positions[0]).normalize();
        forces[0] -= n * self.0;
        forces[1] += n * self.0;
    }
}

/// The load fraction in [lo, hi] at which `crosses(fraction)` turns true, by `iterations` bisections.
fn threshold(mut lo: f64, mut hi: f64, iterations: usize, mut crosses: impl FnMut(f64) -> Result<bool>) -> Result<f64> {
    for _ in 0..iterations {
        let mid = 0.5 * (lo + hi);
        if crosses(mid)? { hi = mid } else { lo = mid }
    }
    Ok(0.5 * (lo + hi))
}

/// Approach times, JKR pull-off and barrier-crossing thresholds.
pub fn two_particle_cases(quick: bool) -> Result<Vec<CaseResult>> {
    let mut out = vec![
        approach_case("approach_time_vdw_40nm_to_contact", VDW_JKR, MU, |_| 40e-9)?,
        // Viscosity 100 x water so that tau_m/T = 1e-5 and the overdamped reference applies.
        approach_case("approach_time_inside_dl_barrier", BARRIER, 100.0 * MU, |law| {
            let points = crate::theory::dlvo::stationary_points(law, RADIUS, RADIUS, 0.2e-9, 100e-9);
            0.9 * points.iter().find(|p| p.1).map_or(6e-9, |p| p.0)
        })?,
    ];
    let iterations = if quick { 5 } else { 8 };
    let resolution = 0.2 / 2f64.powi(iterations as i32);

    // JKR pull-off at the Brownian-size step 1e-4 s: a bond at 1 nm breaks when pulled beyond it.
    let pull_off = 1.5 * PI * (RADIUS / 2.0) * 1e-3;
    let s = pair_scene(VDW_JKR, MU, 1e-4)?;
    let measured = threshold(0.9, 1.1, iterations, |fraction| {
        let mut w = pair_world(&s, 1e-9)?;
        w.add_model(Box::new(CentralLoad(fraction * pull_off)));
        for _ in 0..500 {
            match w.step() {
                Ok(()) => {}
                // A bond that lets go leaves the full load to move the pair by more than a radius
                // in that step, which the engine refuses as unresolved: that is the break (a held
                // bond moves the pair by nothing).
                Err(Error::Runtime(m)) if m.contains("lower dt") => return Ok(true),
                Err(e) => return Err(e),
            }
        }
        Ok(gap(&w) > 10.0 * HC)
    })?;
    out.push(CaseResult {
        case: "jkr_pull_off_threshold_over_3pi_r_w_2".into(),
        reference: 1.0,
        measured,
        tolerance: 0.01,
        reason: format!("bisection of the breaking load in [0.9, 1.1] pull-off, resolution {resolution:.1e}; dt 1e-4 s"),
    });

    // Barrier: a push crosses it to contact only above the peak repulsive force.
    let probe = pair_scene(BARRIER, MU, 1e-6)?;
    let law = first_pair_law(&probe)?;
    let (mut f_peak, mut h_peak) = (f64::NEG_INFINITY, HC);
    for k in 0..=20_000 {
        let h = HC * (100e-9 / HC).powf(k as f64 / 20_000.0);
        let f = law.force(h, RADIUS, RADIUS);
        if f > f_peak {
            (f_peak, h_peak) = (f, h);
        }
    }
    let gamma = 6.0 * PI * MU * RADIUS;
    let dt = (0..=100)
        .map(|k| HC + (30e-9 - HC) * k as f64 / 100.0)
        .filter_map(|h| pair_time_step(&law, h, RADIUS, RADIUS, gamma, gamma, 298.15, 0.05))
        .fold(f64::INFINITY, f64::min);
    let s = pair_scene(BARRIER, MU, dt)?;
    let measured = threshold(0.9, 1.1, iterations, |fraction| {
        let mut w = pair_world(&s, 30e-9)?;
        w.add_model(Box::new(CentralLoad(-fraction * f_peak)));
        for _ in 0..100_000 {
            w.step()?;
            if gap(&w) < HC {
                return Ok(true);
            }
        }
        Ok(false)
    })?;
    out.push(CaseResult {
        case: "barrier_crossing_push_over_peak_force".into(),
        reference: 1.0,
        measured,
        tolerance: 0.01,
        reason: format!(
            "bisection of the crossing push in [0.9, 1.1] x peak {f_peak:.2e} N at {h_peak:.2e} m, resolution {resolution:.1e}; dt {dt:.1e} s"
        ),
    });
    Ok(out)
}
