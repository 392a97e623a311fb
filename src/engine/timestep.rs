//! The automatic time step.
//!
//! Rule: a step's displacement, the rms Brownian step sqrt(2 D dt) and the drift |v| dt under the
//! body forces, each stays below `fraction` x the smallest radius, so that contacts are detected
//! before particles pass through each other and an encounter spans many steps. Drag and Brownian
//! motion are integrated exactly for any dt ([`super::langevin`]), so the momentum relaxation
//! time m/gamma does not bound the step. Interaction ranges (Debye length, JKR gap) add their own
//! bounds where those forces are on. The spring-dashpot contact, when on, adds its own: a fiftieth
//! of the shortest contact time (an explicit spring must resolve the impact).

use super::particle::ParticleProps;
use crate::forces::spring_dashpot;
use crate::scene::Scene;

/// The automatic step of a (partly) resolved scene: the Brownian rule ([`brownian_dt`]), and under
/// the spring-dashpot contact at most [`spring_dashpot::AUTO_DT_FRACTION`] of the shortest undamped
/// contact time ([`shortest_contact_time`]).
pub fn auto_dt(scene: &Scene, fraction: f64) -> f64 {
    let dt = brownian_dt(scene, fraction);
    match shortest_contact_time(scene) {
        Some(t_c0) => dt.min(spring_dashpot::AUTO_DT_FRACTION * t_c0),
        None => dt,
    }
}

/// The shortest undamped contact time pi sqrt(m*/k_n) over the species pairs at their smallest
/// radii (s), under the spring-dashpot contact; `None` under Rapier's constraint contact.
pub fn shortest_contact_time(scene: &Scene) -> Option<f64> {
    let stiffness = scene.contact.normal_stiffness()?;
    let smallest: Vec<(f64, f64)> = scene
        .species
        .iter()
        .map(|s| {
            let r = s.radius.lower_bound();
            (ParticleProps::new(r, s.density, scene, 0).mass, r)
        })
        .collect();
    Some(spring_dashpot::shortest_contact_time(&stiffness, &smallest))
}

/// The largest step meeting the Brownian rule for every species of a (partly) resolved scene.
pub fn brownian_dt(scene: &Scene, fraction: f64) -> f64 {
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
