//! The automatic time step.
//!
//! Rule: a step's displacement, the rms Brownian step sqrt(2 D dt) and the drift |v| dt under the
//! body forces, each stays below `fraction` x the smallest radius, so that contacts are detected
//! before particles pass through each other and an encounter spans many steps. Drag and Brownian
//! motion are integrated exactly for any dt ([`super::langevin`]), so the momentum relaxation
//! time m/gamma does not bound the step. Interaction ranges (Debye length, JKR gap) add their own
//! bounds where those forces are on.

use super::particle::ParticleProps;
use crate::scene::Scene;

/// The largest step meeting the rule for every species of a (partly) resolved scene.
pub fn auto_dt(scene: &Scene, fraction: f64) -> f64 {
    let mut dt = f64::INFINITY;
    let mut tau_m = f64::INFINITY;
    for species in &scene.species {
        let r = species.radius.lower_bound();
        let p = ParticleProps::new(r, species.density, scene, 0);
        let step = fraction * r;
        if scene.brownian.enabled.unwrap_or(true) {
            let d = p.diffusion_coefficient(scene.fluid.temperature.expect("resolved"));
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
