//! Cost of the surface-force pair engine (DLVO + JKR, Verlet list with rebuilds) per particle and
//! step, alone (the model's `accumulate`) and in a whole world step, for dilute and aggregated
//! configurations. Writes target/bench/surface_forces.csv
//! (case,n_particles,quantity,us_per_particle_step_median,us_min,us_max) and prints the medians.
//! Run: cargo bench --bench surface_forces

use std::path::Path;
use std::time::Instant;

use flocdem::engine::World;
use flocdem::theory::langevin::LangevinStep;
use flocdem::theory::particle::ParticleProps;
use flocdem::forces::{ForceContext, ForceModel, SurfaceForces};
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::geom::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const R: f64 = 0.5e-6;
const REPEATS: usize = 7;

fn scene(n: usize, fraction: f64, planar: bool) -> ResolvedScene {
    let text = format!(
        r#"
        [[species]]
        radius = {R:e}
        density = 1080.0
        count = {n}
        volume_fraction = {fraction}
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "periodic"
        [chemistry]
        ionic_strength_mol_per_l = 0.1
        pH = 3.0
        [interactions]
        [interactions.jkr]
        work_of_adhesion = 1e-3
        [run]
        steps = 100
        "#
    );
    Scene::parse(&text, Path::new("bench.toml")).unwrap().resolve(Path::new("bench.toml")).unwrap()
}

fn median(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

/// The model alone, with the world's skin: `steps` accumulations with Brownian-size moves (rms
/// 10 nm per axis, uniform) in between, so the list is rebuilt as in a run.
fn model_alone(s: &ResolvedScene, world: &World, steps: usize) -> (f64, f64, f64, f64) {
    let n = world.len();
    let props: Vec<ParticleProps> = world.props().to_vec();
    let lsteps: Vec<LangevinStep> = props.iter().map(|p| LangevinStep::new(p.mass, p.gamma, 0.0, world.dt())).collect();
    let interactions = s.surface_interactions().unwrap().1.unwrap();
    let b = *world.sim_box();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut samples = Vec::new();
    let skin = world.surface_forces().unwrap().skin();
    // As the world's engine: the scene's step, temperature and Brownian motion.
    let settings = flocdem::forces::surface_forces::EncounterSettings {
        dt: world.dt(),
        temperature: s.fluid.temperature,
        planar: s.is_planar(),
        brownian: s.brownian.enabled,
        model: s.run.encounter_model,
    };
    let mut rebuilds_per_step = 0.0;
    for _ in 0..REPEATS {
        let mut model = SurfaceForces::new(&interactions, 1, &props, &lsteps, skin, settings).unwrap();
        let mut positions = world.positions().to_vec();
        let zeros = vec![Vec3::zeros(); n];
        let mut f = vec![Vec3::zeros(); n];
        let mut t = vec![Vec3::zeros(); n];
        let mut elapsed = 0.0;
        for _ in 0..steps {
            for p in positions.iter_mut() {
                let z = if s.is_planar() { 0.0 } else { rng.random::<f64>() - 0.5 };
                *p = b.wrap(&(*p + Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, z) * 3.5e-8));
            }
            let ctx = ForceContext {
                positions: &positions,
                velocities: &zeros,
                angular_velocities: &zeros,
                props: &props,
                contacts: &[],
                sim_box: &b,
                planar: s.is_planar(),
                dt: world.dt(),
            };
            let start = Instant::now();
            model.accumulate(&ctx, &mut f, &mut t);
            elapsed += start.elapsed().as_secs_f64();
        }
        samples.push(1e6 * elapsed / (steps * n) as f64);
        rebuilds_per_step = model.rebuilds() as f64 / steps as f64;
    }
    let (m, lo, hi) = median(samples);
    (m, lo, hi, rebuilds_per_step)
}

/// Whole world steps (Rapier, Langevin, surface forces, bonds).
fn world_steps(s: &ResolvedScene, steps: usize, warmup: usize) -> (f64, f64, f64, World) {
    let mut world = World::new(s, Path::new("bench.toml")).unwrap();
    for _ in 0..warmup {
        world.step().unwrap();
    }
    let mut samples = Vec::new();
    for _ in 0..REPEATS {
        let start = Instant::now();
        for _ in 0..steps {
            world.step().unwrap();
        }
        samples.push(1e6 * start.elapsed().as_secs_f64() / (steps * world.len()) as f64);
    }
    let (m, lo, hi) = median(samples);
    (m, lo, hi, world)
}

fn main() {
    let mut rows = vec!["case,n_particles,quantity,us_per_particle_step_median,us_min,us_max".to_string()];
    for (case, n, fraction, planar, warmup) in [
        ("planar_15pct_fresh", 1000, 0.15, true, 0),
        ("planar_15pct_aggregating", 1000, 0.15, true, 2000),
        ("3d_5pct_fresh", 2000, 0.05, false, 0),
    ] {
        let s = scene(n, fraction, planar);
        let (m, lo, hi, world) = world_steps(&s, 50, warmup);
        let bonds = world.surface_forces().map_or(0, |f| f.bond_count());
        println!("{case:>26} n={n}: world step {m:7.3} us/particle-step (min {lo:.3}, max {hi:.3}), {bonds} bonds");
        rows.push(format!("{case},{n},world_step,{m},{lo},{hi}"));
        let (m, lo, hi, rebuilds) = model_alone(&s, &world, 50);
        println!(
            "{case:>26} n={n}: surface forces {m:7.3} us/particle-step (min {lo:.3}, max {hi:.3}), {rebuilds:.2} list builds per step"
        );
        rows.push(format!("{case},{n},surface_forces_accumulate,{m},{lo},{hi}"));
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let path = dir.join("surface_forces.csv");
    let tmp = dir.join(".surface_forces.csv.partial");
    std::fs::write(&tmp, rows.join("\n") + "\n").expect("write bench CSV");
    std::fs::rename(&tmp, &path).expect("rename bench CSV");
    println!("wrote {}", path.display());
}
