//! What a run may cost: a scene whose estimated memory or computing time is beyond sense is
//! refused before anything is built, with the estimate that refused it.
//!
//! The estimates are deliberately simple, from measured costs: a particle-step takes about
//! 1-2 us (summary.json `us_per_particle_step` of the example runs; the upper value is used), and
//! a particle holds about 2 kB (Rapier's body, collider and broad-phase entries, about 1 kB, plus
//! the world's ~40 per-particle vectors and the snapshot buffers).

use super::{KeyError, ResolvedScene};

/// Upper measured cost of one particle over one step, s.
pub const SECONDS_PER_PARTICLE_STEP: f64 = 2e-6;
/// Memory per particle, bytes.
pub const BYTES_PER_PARTICLE: f64 = 2048.0;
/// Longest run accepted: one week of computing, s.
pub const MAX_RUN_SECONDS: f64 = 7.0 * 24.0 * 3600.0;
/// Most memory a run may need: 16 GiB.
pub const MAX_BYTES: f64 = 16.0 * 1024.0 * 1024.0 * 1024.0;

/// Solids fraction at which random sequential addition (our placement) jams: 0.547 for discs in
/// a plane, 0.38 for spheres (Feder, J. Theor. Biol. 87, 237, 1980; Torquato and Stillinger,
/// Rev. Mod. Phys. 82, 2633, 2010). Above it placement cannot succeed, however long it tries.
pub const PLACEMENT_JAMMING_FRACTION: (f64, f64) = (0.547, 0.38);

/// Estimated cost of a resolved scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostEstimate {
    pub particles: f64,
    pub steps: f64,
    /// Computing time, s.
    pub seconds: f64,
    /// Memory, bytes.
    pub bytes: f64,
}

/// The estimate for `particles` particles over `steps` steps.
pub fn estimate(particles: f64, steps: f64) -> CostEstimate {
    CostEstimate {
        particles,
        steps,
        seconds: particles * steps * SECONDS_PER_PARTICLE_STEP,
        bytes: particles * BYTES_PER_PARTICLE,
    }
}

/// Refuses a resolved scene (counts and steps filled in) whose estimate exceeds the limits.
pub fn check(scene: &ResolvedScene) -> Result<CostEstimate, KeyError> {
    let planar = scene.is_planar();
    let jam = if planar { PLACEMENT_JAMMING_FRACTION.0 } else { PLACEMENT_JAMMING_FRACTION.1 };
    let total: f64 = scene.species.iter().map(|s| s.volume_fraction.unwrap_or(0.0)).sum();
    if total > jam {
        return Err(KeyError::new(
            format!("species[{}].volume_fraction", scene.species.len() - 1),
            format!(
                "brings the total {} fraction to {total:.3}, allowed at most {jam} (random placement jams there and could not place the particles): lower the fraction or enlarge domain.size",
                if planar { "area" } else { "volume" }
            ),
        ));
    }
    let particles: f64 = scene.species.iter().map(|s| s.count.unwrap_or(0) as f64).sum();
    let steps = scene.run.steps as f64;
    let e = estimate(particles, steps);
    if e.bytes > MAX_BYTES {
        return Err(KeyError::new(
            "species",
            format!(
                "{particles:e} particles need an estimated {:.1} GiB ({BYTES_PER_PARTICLE} bytes each), allowed at most {:.0} GiB: use fewer particles",
                e.bytes / 1024f64.powi(3),
                MAX_BYTES / 1024f64.powi(3)
            ),
        ));
    }
    if e.seconds > MAX_RUN_SECONDS {
        return Err(KeyError::new(
            "run",
            format!(
                "{particles:e} particles x {steps:e} steps need an estimated {:.3e} s ({:.1} days at {:.0e} s per particle-step) of computing, allowed at most one week: use fewer particles or steps, or a larger dt",
                e.seconds,
                e.seconds / 86400.0,
                SECONDS_PER_PARTICLE_STEP
            ),
        ));
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use std::path::Path;

    fn scene(count: u64, steps: u64) -> Result<ResolvedScene, crate::error::Error> {
        let text = format!(
            "[[species]]\ncount = {count}\nvolume_fraction = 0.1\nradius = 0.5e-6\ndensity = 1080.0\n[run]\nsteps = {steps}\n"
        );
        Scene::parse(&text, Path::new("s.toml")).unwrap().resolve(Path::new("s.toml"))
    }

    #[test]
    fn a_run_just_under_a_week_is_accepted_and_just_over_is_refused() {
        // 1e5 particles x 3e6 steps x 2 us = 6e5 s < 604800 s; x 3.1e6 = 6.2e5 s > 604800 s.
        assert!(scene(100_000, 3_000_000).is_ok());
        let e = scene(100_000, 3_100_000).unwrap_err().to_string();
        assert!(e.contains("s.toml: run: ") && e.contains("6.200e5 s") && e.contains("one week"), "{e}");
    }

    #[test]
    fn memory_beyond_the_limit_is_refused_with_its_estimate() {
        // Two species of 4.5e6: 9e6 particles x 2048 B = 17.2 GiB > 16 GiB; one step keeps the
        // time estimate small.
        let one = "[[species]]\ncount = 4500000\nvolume_fraction = 0.05\nradius = 0.5e-6\ndensity = 1080.0\n";
        let text = format!("{one}name = \"a\"\n{one}name = \"b\"\n[run]\nsteps = 1\n");
        let e = Scene::parse(&text, Path::new("s.toml")).unwrap().resolve(Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("species: 9e6 particles need an estimated 17.2 GiB"), "{e}");
    }

    #[test]
    fn a_fraction_beyond_jamming_is_refused_before_placement() {
        // 0.39 > 0.38 (3D jamming of random sequential addition); 0.37 is accepted.
        let with = |f: f64| {
            let text = format!("[[species]]\ncount = 100\nvolume_fraction = {f}\nradius = 0.5e-6\ndensity = 1080.0\n[run]\nsteps = 1\n");
            Scene::parse(&text, Path::new("s.toml")).unwrap().resolve(Path::new("s.toml"))
        };
        assert!(with(0.37).is_ok());
        let e = with(0.39).unwrap_err().to_string();
        assert!(e.contains("species[0].volume_fraction: brings the total volume fraction to 0.390, allowed at most 0.38"), "{e}");
    }

    #[test]
    fn the_largest_count_a_species_may_give_fits_the_memory_limit() {
        let most = crate::scene::species::MAX_PARTICLES;
        assert!(most as f64 * BYTES_PER_PARTICLE <= MAX_BYTES);
        assert!(scene(most, 1).is_ok());
        let e = scene(most + 1, 1).unwrap_err().to_string();
        assert!(e.contains("species[0].count: is 8000001, allowed 1 to 8e6"), "{e}");
    }

    #[test]
    fn estimate_is_particles_times_steps_times_the_measured_cost() {
        let e = estimate(1e3, 1e4);
        assert_eq!(e.seconds, 1e7 * SECONDS_PER_PARTICLE_STEP);
        assert_eq!(e.bytes, 1e3 * BYTES_PER_PARTICLE);
    }
}
