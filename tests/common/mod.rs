//! Helpers shared by the integration tests.
#![allow(dead_code)]

#[path = "../fixtures/generator.rs"]
pub mod generator;
pub mod scenes;

use flocdem::engine::{InitialParticles, World};
use flocdem::forces::{ForceContext, ForceModel};
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::geom::Vec3;
use std::path::Path;

/// Parses and resolves scene text.
pub fn scene(text: &str) -> ResolvedScene {
    Scene::parse(text, Path::new("test.toml")).unwrap().resolve(Path::new("test.toml")).unwrap()
}

/// A world of one species with the particles given.
pub fn world_with(scene: &ResolvedScene, positions: Vec<Vec3>, radius: f64) -> World {
    let n = positions.len();
    World::with_particles(
        scene,
        InitialParticles { species: vec![0; n], radii: vec![radius; n], positions, velocities: Vec::new() },
        Path::new("test.toml"),
    )
    .unwrap()
}

/// A constant force (and torque) on chosen particles.
pub struct ConstantForce {
    pub on: Vec<(usize, Vec3, Vec3)>,
}

impl ForceModel for ConstantForce {
    fn name(&self) -> &'static str {
        "constant_test_force"
    }

    fn accumulate(&mut self, _ctx: &ForceContext, forces: &mut [Vec3], torques: &mut [Vec3]) {
        for &(i, f, t) in &self.on {
            forces[i] += f;
            torques[i] += t;
        }
    }
}

/// Mean and standard error of the mean of independent samples.
pub fn mean_and_error(samples: &[f64]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Points on a cubic lattice of spacing `spacing` filling `n` sites of a box of edge `edge`.
pub fn lattice(n: usize, spacing: f64, planar: bool) -> Vec<Vec3> {
    let per_side = if planar { (n as f64).sqrt().ceil() as usize } else { (n as f64).cbrt().ceil() as usize };
    let mut p = Vec::with_capacity(n);
    'fill: for k in 0..if planar { 1 } else { per_side } {
        for j in 0..per_side {
            for i in 0..per_side {
                if p.len() == n {
                    break 'fill;
                }
                let z = if planar { 0.0 } else { (k as f64 + 0.5) * spacing };
                p.push(Vec3::new((i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing, z));
            }
        }
    }
    p
}
