//! The Brownian step rule and the step-size refusals.
//!
//! Rule: a step's displacement, the rms Brownian step sqrt(2 D dt) and the drift |v| dt under the
//! body forces, each stays below `fraction` x the smallest radius, so that contacts are detected
//! before particles pass through each other and an encounter spans many steps. Drag and Brownian
//! motion are integrated exactly for any dt ([`crate::theory::langevin`]), so the momentum relaxation
//! time m/gamma does not bound the step. Interaction ranges (Debye length, JKR gap) add their own
//! bounds where those forces are on. The spring-dashpot contact, when on, adds its own: a fiftieth
//! of the shortest contact time (an explicit spring must resolve the impact).

use crate::theory::particle::ParticleProps;

/// The largest step meeting the Brownian rule for particles `smallest` (one per species, at its
/// smallest radius), with Brownian forces on when `brownian`, at `temperature` (K).
pub fn brownian_dt(smallest: &[ParticleProps], brownian: bool, temperature: f64, fraction: f64) -> f64 {
    let mut dt = f64::INFINITY;
    let mut tau_m = f64::INFINITY;
    for p in smallest {
        let r = p.radius;
        let step = fraction * r;
        if brownian {
            let d = p.diffusion_coefficient(temperature);
            dt = dt.min(step * step / (2.0 * d));
        }
        let drift = p.body_force.norm() / p.gamma;
        tau_m = tau_m.min(p.momentum_relaxation_time());
        if drift > 0.0 {
            dt = dt.min(step / drift);
        }
    }
    // Nothing drives the particles: resolve their inertia.
    if dt.is_finite() { dt } else { tau_m }
}

/// Largest rms Brownian step a scene may take, as a fraction of the smallest radius: beyond it a
/// step can carry a particle through another before Rapier sees the contact.
pub const MAX_RMS_STEP_FRACTION: f64 = 0.2;

/// Largest displacement the deterministic forces may cause in one step, as a fraction of the
/// particle's radius: beyond it the step does not resolve them and contacts can be passed through.
pub const MAX_DRIFT_FRACTION: f64 = 0.5;

/// The most a step may move a particle of `radius` whose thermal step is `noise` rms along an
/// axis (m): [`MAX_DRIFT_FRACTION`] of its radius beyond 8 rms thermal steps. Beyond it the
/// world stops the run (`World::check_drift`); walls and watched pairs are looked for within it.
pub fn max_step_displacement(radius: f64, noise: f64) -> f64 {
    MAX_DRIFT_FRACTION * radius + 8.0 * noise
}

/// The rms displacement of the most mobile particle in one step, m.
/// `brownian`: whether Brownian forces act, at `temperature` (K).
pub fn rms_step(props: &[ParticleProps], dt: f64, brownian: bool, temperature: f64) -> f64 {
    let t = temperature;
    props
        .iter()
        .map(|p| {
            let diffusive = if brownian { (2.0 * p.diffusion_coefficient(t) * dt).sqrt() } else { 0.0 };
            diffusive + p.body_force.norm() / p.gamma * dt
        })
        .fold(0.0, f64::max)
}

/// Largest rms step a crowded scene may take, as a fraction of the mean surface gap between
/// neighbours: measured (docs/stress.md) to blow up beyond about 0.2-0.25 of it at 10-30 %
/// volume fraction (Rapier's solver no longer resolves the overlaps of many simultaneous contacts).
pub const MAX_RMS_STEP_PER_GAP: f64 = 0.15;

/// Random close packing, the fraction at which the mean gap vanishes: 0.64 (3D spheres), 0.82
/// (planar discs).
fn close_packing(planar: bool) -> f64 {
    if planar { 0.82 } else { 0.64 }
}

/// Mean surface gap between neighbours in radii, (phi_rcp/phi)^(1/d) - 1 (lattice estimate).
pub fn mean_gap_in_radii(volume_fraction: f64, planar: bool) -> f64 {
    let d = if planar { 2.0 } else { 3.0 };
    ((close_packing(planar) / volume_fraction.max(1e-12)).powf(1.0 / d) - 1.0).max(0.0)
}

/// Refuses steps whose rms displacement is a large fraction of a radius, or of the mean gap
/// between neighbours in a crowded scene (total volume fraction `fraction`).
pub fn check_step_size(
    props: &[ParticleProps],
    dt: f64,
    brownian: bool,
    temperature: f64,
    fraction: f64,
    planar: bool,
) -> Result<(), String> {
    let gap = mean_gap_in_radii(fraction, planar);
    let limit = MAX_RMS_STEP_FRACTION.min(MAX_RMS_STEP_PER_GAP * gap);
    for p in props {
        let step = rms_step(std::slice::from_ref(p), dt, brownian, temperature);
        if step > limit * p.radius {
            let allowed = dt * (limit * p.radius / step).powi(2);
            let why = if limit < MAX_RMS_STEP_FRACTION {
                format!(
                    " ({:.0} % of the mean gap {:.2} radii at total fraction {fraction:.3})",
                    100.0 * MAX_RMS_STEP_PER_GAP,
                    gap
                )
            } else {
                String::new()
            };
            return Err(format!(
                    "run.dt: {dt:e} s moves a particle of radius {:.3e} m by {:.3e} m per step ({:.1} % of its radius); allowed at most {:.1} %{why}: use dt <= {allowed:.2e} s or \"auto\"",
                    p.radius,
                    step,
                    100.0 * step / p.radius,
                100.0 * limit
            ));
        }
    }
    Ok(())
}
