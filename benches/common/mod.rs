//! Helpers shared by the engine benchmarks: the aggregated start both `engine` and
//! `contact_models` time, and the adhesive surface forces `engine` and `scaling` switch on.
#![allow(dead_code)] // each bench uses a part

#[path = "../../tests/fixtures/generator.rs"]
pub mod generator;

use std::path::Path;

use generator::{fcc_ball, hexagonal_patch};
use flocdem::engine::{InitialParticles, World};
use flocdem::scene::ResolvedScene;
use flocdem::geom::Vec3;

/// Surface forces of an aggregating suspension, as scene text for the default species: 0.1 M
/// salt, zeta -5 mV (no barrier), van der Waals, double layer and JKR bonds. Every pair attracts,
/// so the surface forces take all contacts and Rapier sees no particle pair.
#[allow(dead_code)] // contact_models shares this module without it
pub const ADHESIVE: &str = "[chemistry]\nionic_strength_mol_per_l = 0.1\n[chemistry.species.species0]\nzeta = -0.005\n[interactions.vdw]\nenabled = true\n[interactions.edl]\nenabled = true\n[interactions.jkr]\nenabled = true\nwork_of_adhesion = 1e-3";

/// Compact touching clusters on a grid of cells filling the scene's box: as many particles as the scene counts.
fn clustered(scene: &ResolvedScene, planar: bool, radius: f64) -> Vec<Vec3> {
    let cluster: Vec<Vec3> = if planar { hexagonal_patch(3, radius) } else { fcc_ball(3.2 * radius, radius) };
    let n = scene.species[0].count.unwrap() as usize;
    let reach = cluster.iter().map(|p| p.norm()).fold(0.0, f64::max) + radius;
    let sim_box = scene.domain.sim_box();
    let l = sim_box.lengths();
    let clusters = n.div_ceil(cluster.len());
    let per_side = if planar { (clusters as f64).sqrt().ceil() } else { (clusters as f64).cbrt().ceil() } as usize;
    let cell = l.x / per_side as f64;
    assert!(cell > 2.0 * reach + 0.2 * radius, "clusters do not fit their cells: {cell:e} vs {reach:e}");
    let mut out = Vec::with_capacity(n);
    'fill: for k in 0..if planar { 1 } else { per_side } {
        for j in 0..per_side {
            for i in 0..per_side {
                let z = if planar { 0.0 } else { (k as f64 + 0.5) * cell };
                let c = Vec3::new((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell, z);
                for p in &cluster {
                    if out.len() == n {
                        break 'fill;
                    }
                    out.push(c + p);
                }
            }
        }
    }
    out
}

/// The scene's world: placed by the engine (dilute), or in touching clusters (`aggregated`)
/// of spheres of `radius`.
pub fn build(scene: &ResolvedScene, planar: bool, aggregated: bool, radius: f64) -> World {
    let file = Path::new("bench.toml");
    if aggregated {
        let positions = clustered(scene, planar, radius);
        let n = positions.len();
        World::with_particles(
            scene,
            InitialParticles { species: vec![0; n], radii: vec![radius; n], positions, velocities: Vec::new() },
            file,
        )
        .unwrap()
    } else {
        World::new(scene, file).unwrap()
    }
}

