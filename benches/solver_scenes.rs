//! The step of surface-force scenes by who solves their contacts (issue 17 item 1): 1e4 spheres
//! at 1 %, `dt = "auto"`, in a periodic box and between walls, with every pair attracting and
//! with mixed charge (a lognormal population of cells at -18 mV with larger clay particles at
//! +20 mV, 50 mM, gravity on) between walls and in a cylindrical vessel (Rapier's colliders),
//! each from a dilute start.
//!
//! The cases' blocks alternate (a, b, c, d, a, b, ...) so that a load that comes and goes on a
//! shared machine falls on all of them; each line quotes the median over blocks of the cost per
//! particle-step and its split (forces and bond solve / Langevin / Rapier / read-back / images).
//!
//! Run: `cargo bench --bench solver_scenes` (about a minute). Writes
//! `target/bench/solver_scenes.csv`. `FLOCDEM_SOLVER_N` sets the particle count (default 1e4).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use flocdem::engine::World;
use flocdem::scene::{ResolvedScene, Scene};

mod common;
use common::ADHESIVE;

const BLOCKS: usize = 5;
const STEPS_PER_BLOCK: usize = 20;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Edge of the cube holding `n` spheres of radius 0.5 um at 1 % (m).
fn edge(n: usize) -> f64 {
    (n as f64 * 4.0 / 3.0 * std::f64::consts::PI * 0.5e-6f64.powi(3) / 0.01).cbrt()
}

fn resolve(text: &str) -> ResolvedScene {
    let file = Path::new("solver_scenes.toml");
    Scene::parse(text, file).unwrap().resolve(file).unwrap()
}

/// Every pair attracts (0.1 M, -5 mV; no gravity): `boundary` periodic or walls.
fn adhesive(n: usize, boundary: &str) -> ResolvedScene {
    let l = edge(n);
    resolve(&format!(
        "[[species]]\ncount = {n}\nradius = 0.5e-6\ndensity = 1050.0\n[gravity]\nenabled = false\n[domain]\nboundary = \"{boundary}\"\nsize = [{l:e}, {l:e}, {l:e}]\n{ADHESIVE}\n[run]\ndt = \"auto\"\nduration = 1.0\nseed = 1\n"
    ))
}

/// The mixture of issue 17: lognormal cells (median 0.5 um) at -18 mV, 4 % of the particles clay
/// of 1 um at +20 mV, 50 mM, walls, gravity. Cells repel cells and clay clay; cells and clay attract.
fn mixture(n: usize, boundary: &str) -> ResolvedScene {
    let l = edge(n) * 1.1;
    let clay = n / 25;
    let cells = n - clay;
    resolve(&format!(
        "[[species]]\nname = \"cells\"\ncount = {cells}\nradius = {{ distribution = \"lognormal\", median = 0.5e-6, sigma = 0.2 }}\ndensity = 1050.0\n\
         [[species]]\nname = \"clay\"\ncount = {clay}\nradius = 1e-6\ndensity = 2650.0\n\
         [domain]\nboundary = \"{boundary}\"\nsize = [{l:e}, {l:e}, {l:e}]\n\
         [chemistry]\nionic_strength_mol_per_l = 0.05\n[chemistry.species.cells]\nzeta = -0.018\n[chemistry.species.clay]\nzeta = 0.020\n\
         [interactions]\n[run]\ndt = \"auto\"\nduration = 1.0\nseed = 1\n"
    ))
}

struct Case {
    name: &'static str,
    world: World,
    per_step: Vec<f64>,
    split: Vec<[f64; 5]>,
}

fn main() {
    let n: usize = std::env::var("FLOCDEM_SOLVER_N").ok().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    std::fs::create_dir_all("target/bench").unwrap();
    let file = Path::new("solver_scenes.toml");
    let scenes = [
        ("periodic_adhesive", adhesive(n, "periodic")),
        ("walled_adhesive", adhesive(n, "walls")),
        ("walled_mixed_charge", mixture(n, "walls")),
        ("vessel_mixed_charge", mixture(n, "cylinder")),
    ];
    let mut cases: Vec<Case> = scenes
        .iter()
        .map(|(name, scene)| {
            let mut world = World::new(scene, file).unwrap();
            for _ in 0..5 {
                world.step().unwrap();
            }
            Case { name, world, per_step: Vec::new(), split: Vec::new() }
        })
        .collect();
    for _ in 0..BLOCKS {
        for case in cases.iter_mut() {
            let before = case.world.profile();
            let t = Instant::now();
            for _ in 0..STEPS_PER_BLOCK {
                case.world.step().unwrap();
            }
            let per = 1e6 / (STEPS_PER_BLOCK * case.world.len()) as f64;
            case.per_step.push(t.elapsed().as_secs_f64() * per);
            let after = case.world.profile();
            case.split.push([
                (after.forces_s - before.forces_s) * per,
                (after.langevin_s - before.langevin_s) * per,
                (after.rapier_s - before.rapier_s) * per,
                (after.after_s - before.after_s) * per,
                (after.images_s - before.images_s) * per,
            ]);
        }
    }
    let mut csv = std::fs::File::create("target/bench/solver_scenes.csv").unwrap();
    writeln!(csv, "case,n,dt_s,solvers,us_per_particle_step,forces_us,langevin_us,rapier_us,after_us,images_us").unwrap();
    for case in &cases {
        let names: Vec<String> = case.world.scene().species.iter().enumerate().map(|(k, s)| s.name.clone().unwrap_or(format!("species{k}"))).collect();
        let solvers = case.world.contact_routing().describe(&names);
        let step = median(case.per_step.clone());
        let split: Vec<f64> = (0..5).map(|k| median(case.split.iter().map(|s| s[k]).collect())).collect();
        println!(
            "{:>20}: {step:.3} us per particle-step (forces {:.3} / Langevin {:.3} / Rapier {:.3} / read-back {:.3} / images {:.3}); dt {:.3e} s; {solvers}",
            case.name, split[0], split[1], split[2], split[3], split[4], case.world.dt()
        );
        writeln!(
            csv,
            "{},{},{:e},\"{solvers}\",{step},{},{},{},{},{}",
            case.name,
            case.world.len(),
            case.world.dt(),
            split[0],
            split[1],
            split[2],
            split[3],
            split[4]
        )
        .unwrap();
    }
}
