//! The spring-dashpot contact's step rules: an explicit spring must resolve the impact, so the
//! step is a fraction of the shortest undamped contact time pi sqrt(m*/k_n) (the measurements
//! behind both fractions are in [`crate::forces::spring_dashpot`]'s module doc).

use crate::theory::contact::{NormalStiffness, undamped_contact_time};
use crate::theory::particle::ParticleProps;

/// Largest step a scene may take, as a fraction of the shortest undamped contact time
/// pi sqrt(m*/k_n): restitution within 1.3 % for e >= 0.3 (3.2 % at e = 0.05), contact time
/// within 0.5 %.
pub const MAX_DT_FRACTION: f64 = 1.0 / 20.0;

/// The automatic step, as a fraction of the shortest undamped contact time: restitution within
/// 0.4 % and contact time within 0.1 % for e >= 0.05 (the issue asks for 2 %).
pub const AUTO_DT_FRACTION: f64 = 1.0 / 50.0;

/// The shortest undamped contact time over pairs of the given particles (mass kg, radius m),
/// under `stiffness`: the smallest pair of each species is enough (t_c0 grows with both radii at
/// a given density), so callers pass one (mass, radius) per species.
pub fn shortest_contact_time(stiffness: &NormalStiffness, particles: &[(f64, f64)]) -> f64 {
    let mut shortest = f64::INFINITY;
    for (a, &(ma, ra)) in particles.iter().enumerate() {
        for &(mb, rb) in &particles[a..] {
            let k = stiffness.of_pair(ra * rb / (ra + rb));
            shortest = shortest.min(undamped_contact_time(k, ma * mb / (ma + mb)));
        }
    }
    shortest
}

/// The one-line refusal of a step `dt` (s) above [`MAX_DT_FRACTION`] of the shortest undamped
/// contact time `t_c0` (s).
pub fn step_refusal(dt: f64, t_c0: f64) -> String {
    format!(
        "run.dt: {dt:e} s is too long for the spring-dashpot contact: allowed at most {:.3e} s (1/{:.0} of the shortest undamped contact time pi sqrt(m*/k_n) = {t_c0:.3e} s; beyond it restitution errs by more than 1 % at e = 0.3): use a smaller dt or \"auto\" (1/{:.0} of it)",
        MAX_DT_FRACTION * t_c0,
        1.0 / MAX_DT_FRACTION,
        1.0 / AUTO_DT_FRACTION
    )
}

/// Refuses a step above [`MAX_DT_FRACTION`] of the shortest undamped contact time of `props`
/// (the smallest particle of each of `species` species decides, see [`shortest_contact_time`]).
pub fn check_contact_step(stiffness: &NormalStiffness, props: &[ParticleProps], species: u32, dt: f64) -> Result<(), String> {
    let smallest: Vec<(f64, f64)> = (0..species)
        .filter_map(|s| {
            props.iter().filter(|p| p.species == s).min_by(|a, b| a.radius.total_cmp(&b.radius)).map(|p| (p.mass, p.radius))
        })
        .collect();
    let t_c0 = shortest_contact_time(stiffness, &smallest);
    if dt > MAX_DT_FRACTION * t_c0 {
        return Err(step_refusal(dt, t_c0));
    }
    Ok(())
}
