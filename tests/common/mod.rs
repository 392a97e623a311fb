//! Helpers shared by the integration tests.
#![allow(dead_code)]

#[path = "../fixtures/generator.rs"]
pub mod generator;
pub mod scenes;

use flocdem::engine::{InitialParticles, World};
use flocdem::forces::{ForceContext, ForceModel};
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::geom::Vec3;
use std::path::{Path, PathBuf};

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

/// Every file below `dir`, relative path and bytes; summary.json without its wall-time fields.
pub fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let mut bytes = std::fs::read(&p).unwrap();
                if p.file_name().unwrap() == "summary.json" {
                    let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                    v.as_object_mut().unwrap().remove("wall_time_s");
                    v.as_object_mut().unwrap().remove("us_per_particle_step");
                    bytes = v.to_string().into_bytes();
                }
                files.push((p.strip_prefix(dir).unwrap().to_path_buf(), bytes));
            }
        }
    }
    files.sort();
    files
}

/// The same files below `a` and `b`, byte for byte (summary.json without its wall times); the
/// message names the first that differs, `when`.
pub fn assert_same_files(a: &Path, b: &Path, when: &str) {
    let (x, y) = (contents(a), contents(b));
    assert_eq!(x.iter().map(|f| &f.0).collect::<Vec<_>>(), y.iter().map(|f| &f.0).collect::<Vec<_>>(), "files {when}");
    for ((name, p), (_, q)) in x.iter().zip(&y) {
        assert!(p == q, "{} differs {when}", name.display());
    }
}


/// Runs `flocdem run SCENE --quiet --out OUT ARGS`, asserts that it succeeded and returns its
/// summary.json.
pub fn run_scene(scene: &Path, out: &Path, args: &[&str]) -> serde_json::Value {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .arg("run")
        .arg(scene)
        .args(["--quiet", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "flocdem run {}: {}", scene.display(), String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}
