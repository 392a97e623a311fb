//! Engine cost: microseconds per particle-step for N = 1e3, 1e4, 3e4 at 1 % and 10 % volume
//! (planar: area) fraction, dilute (random placement) and aggregated (compact touching clusters:
//! FCC balls of 43 spheres in 3D, hexagonal patches of 37 discs in planar scenes), periodic box,
//! Brownian motion on, gravity off, `dt = "auto"`. Each case also reports the split of the step:
//! force models, exact Langevin update, Rapier's step, read-back (contacts, periodic images).
//!
//! A second table measures Rapier's integration parameters one at a time (N = 1e4, 1 %, 3D and
//! planar, dilute and aggregated): solver iterations, stabilization iterations, contact
//! recycling, contact clustering, CCD, prediction distance; and the force models (gravity,
//! rolling resistance) on and off.
//!
//! Run: `cargo bench --bench engine` (about 2 minutes). Prints medians; writes
//! `target/bench/engine.csv` and `target/bench/engine_settings.csv`.

mod common;

use common::{ADHESIVE, build};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

use flocdem::engine::{StepProfile, World};
use flocdem::scene::{ResolvedScene, Scene};

const RADIUS: f64 = 0.5e-6;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}


fn scene(n: usize, fraction: f64, planar: bool, extra: &str) -> ResolvedScene {
    written_scene(n, fraction, planar, extra).resolve(Path::new("bench.toml")).unwrap()
}

/// The bench scene as written (before resolution), for variants that change its keys.
fn written_scene(n: usize, fraction: f64, planar: bool, extra: &str) -> Scene {
    let text = format!(
        r#"
        [[species]]
        count = {n}
        volume_fraction = {fraction}
        radius = {RADIUS:e}
        density = 1050.0
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "periodic"
        [run]
        steps = 1000
        seed = 5
        {extra}
        "#
    );
    Scene::parse(&text, Path::new("bench.toml")).unwrap()
}

/// Steps so that a case takes about `budget_particle_steps` particle-steps (at least 5).
fn steps_for(n: usize, budget_particle_steps: f64) -> usize {
    ((budget_particle_steps / n as f64) as usize).max(5)
}

struct Measured {
    us_per_particle_step: f64,
    mean_us_per_particle_step: f64,
    split: StepProfile,
    contacts: usize,
    /// Steps per build of the periodic images' candidate list.
    steps_per_image_build: f64,
}

/// Median cost of `steps` steps after 3 warm-up steps, with the split of the whole measured span.
fn measure(world: &mut World, steps: usize) -> Measured {
    for _ in 0..3 {
        world.step().unwrap();
    }
    let before = world.profile();
    let builds_before = world.image_list_rebuilds();
    let n = world.len() as f64;
    let mut per_step = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        world.step().unwrap();
        per_step.push(t.elapsed().as_secs_f64() / n * 1e6);
    }
    let after = world.profile();
    let total_steps = steps as f64;
    let per = |a: f64, b: f64| (a - b) / total_steps / n * 1e6;
    Measured {
        mean_us_per_particle_step: per_step.iter().sum::<f64>() / per_step.len() as f64,
        us_per_particle_step: median(per_step),
        split: StepProfile {
            forces_s: per(after.forces_s, before.forces_s),
            langevin_s: per(after.langevin_s, before.langevin_s),
            rapier_s: per(after.rapier_s, before.rapier_s),
            after_s: per(after.after_s, before.after_s),
            images_s: per(after.images_s, before.images_s),
        },
        contacts: world.contacts().len(),
        steps_per_image_build: steps as f64 / (world.image_list_rebuilds() - builds_before).max(1) as f64,
    }
}

fn dim_name(planar: bool) -> &'static str {
    if planar { "planar" } else { "3d" }
}

fn state_name(aggregated: bool) -> &'static str {
    if aggregated { "aggregated" } else { "dilute" }
}

/// A Rapier setting (or a model switch) to measure against the engine's defaults.
struct Variant {
    name: &'static str,
    scene_extra: &'static str,
    apply: fn(&mut rapier3d_f64::prelude::IntegrationParameters),
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let started = Instant::now();

    let mut out = std::fs::File::create(dir.join("engine.csv")).unwrap();
    writeln!(
        out,
        "dim,volume_fraction,state,n_particles,steps,dt_s,contacts,us_per_particle_step,mean_us_per_particle_step,forces_us,langevin_us,rapier_us,after_us,images_us,steps_per_image_build"
    )
    .unwrap();
    println!(
        "{:>6} {:>5} {:>10} {:>6} {:>5} {:>8} {:>9} {:>9} | mean split us: {:>6} {:>8} {:>6} {:>6} {:>6} | steps/build",
        "dim", "phi", "state", "N", "steps", "contacts", "median us", "mean us", "forces", "langevin", "rapier", "after", "images"
    );
    for planar in [false, true] {
        for fraction in [0.01, 0.1] {
            for aggregated in [false, true] {
                for n in [1000usize, 10_000, 30_000] {
                    let s = scene(n, fraction, planar, "");
                    let mut world = build(&s, planar, aggregated, RADIUS);
                    let budget = if aggregated { 5.0e4 } else { 1.0e5 };
                    // Dilute: at least 20 steps, so that the periodic images' cost averages over
                    // list builds (one every 15-25 steps) instead of catching one or none.
                    let steps = steps_for(n, budget).max(if aggregated { 5 } else { 20 });
                    let m = measure(&mut world, steps);
                    let p = m.split;
                    println!(
                        "{:>6} {:>5} {:>10} {:>6} {:>5} {:>8} {:>9.3} {:>9.3} | {:>20.3} {:>8.3} {:>6.3} {:>6.3} {:>6.3} | {:>5.1}",
                        dim_name(planar),
                        fraction,
                        state_name(aggregated),
                        world.len(),
                        steps,
                        m.contacts,
                        m.us_per_particle_step,
                        m.mean_us_per_particle_step,
                        p.forces_s,
                        p.langevin_s,
                        p.rapier_s,
                        p.after_s,
                        p.images_s,
                        m.steps_per_image_build
                    );
                    writeln!(
                        out,
                        "{},{fraction},{},{},{steps},{:e},{},{},{},{},{},{},{},{},{}",
                        dim_name(planar),
                        state_name(aggregated),
                        world.len(),
                        world.dt(),
                        m.contacts,
                        m.us_per_particle_step,
                        m.mean_us_per_particle_step,
                        p.forces_s,
                        p.langevin_s,
                        p.rapier_s,
                        p.after_s,
                        p.images_s,
                        m.steps_per_image_build
                    )
                    .unwrap();
                }
            }
        }
    }

    // Rapier settings and model switches, one at a time, against the engine's choice.
    let variants = [
        Variant { name: "engine_default", scene_extra: "", apply: |_| {} },
        Variant { name: "solver_iterations_1", scene_extra: "", apply: |ip| ip.num_solver_iterations = 1 },
        Variant { name: "solver_iterations_2", scene_extra: "", apply: |ip| ip.num_solver_iterations = 2 },
        Variant { name: "stabilization_iterations_0", scene_extra: "", apply: |ip| ip.num_internal_stabilization_iterations = 0 },
        Variant { name: "contact_recycling_off", scene_extra: "", apply: |ip| ip.contact_recycling = false },
        Variant { name: "contact_clustering_off", scene_extra: "", apply: |ip| ip.contact_clustering = false },
        Variant { name: "ccd_substeps_1", scene_extra: "", apply: |ip| ip.max_ccd_substeps = 1 },
        Variant { name: "warmstart_0", scene_extra: "", apply: |ip| ip.warmstart_coefficient = 0.0 },
        Variant {
            name: "solver_1_stabilization_0",
            scene_extra: "",
            apply: |ip| {
                ip.num_solver_iterations = 1;
                ip.num_internal_stabilization_iterations = 0;
            },
        },
        Variant { name: "rolling_resistance_off", scene_extra: "[contact]\nrolling_friction = 0.0", apply: |_| {} },
        Variant { name: "gravity_on", scene_extra: "", apply: |_| {} },
        Variant { name: "brownian_off", scene_extra: "[brownian]\nenabled = false\nrotational = false", apply: |_| {} },
        // Van der Waals, double layer and JKR bonds on (no barrier): every pair attracts, so the
        // surface forces take all particle contacts (bonds, friction, rolling; rigid clusters)
        // and Rapier sees no particle pair.
        Variant { name: "adhesive_bonds_own_contacts", scene_extra: ADHESIVE, apply: |_| {} },
    ];
    let mut settings = std::fs::File::create(dir.join("engine_settings.csv")).unwrap();
    writeln!(settings, "variant,dim,state,n_particles,steps,us_per_particle_step,rapier_us,ratio_to_default").unwrap();
    // The machine is shared: variants run interleaved, a few steps each per round, so that a
    // change in load hits them all alike; the median over rounds is compared.
    let n = 3000;
    println!("\nRapier settings and model switches (N = {n}, 1 %, interleaved; ratio = median cost / engine default):");
    for planar in [false, true] {
        for aggregated in [false, true] {
            let mut worlds: Vec<World> = variants
                .iter()
                .map(|v| {
                    let mut s = written_scene(n, 0.01, planar, v.scene_extra);
                    if v.name == "gravity_on" {
                        s.gravity.enabled = Some(true);
                    }
                    if v.name == "brownian_off" {
                        // Without noise nothing moves: a drift so that Rapier still has motion to resolve.
                        s.gravity.enabled = Some(true);
                        s.gravity.acceleration = Some([1e4, 3e3, if planar { 0.0 } else { 2e3 }]);
                        s.run.dt = Some(flocdem::scene::TimeStep::Value(world_dt(n, planar)));
                        s.run.duration = None;
                        s.run.output_interval = None;
                    }
                    let s = s.resolve(Path::new("bench.toml")).unwrap();
                    let mut w = build(&s, planar, aggregated, RADIUS);
                    (v.apply)(w.integration_parameters_mut());
                    for _ in 0..3 {
                        w.step().unwrap();
                    }
                    w
                })
                .collect();
            let rounds = 7;
            let per_round = if aggregated { 2 } else { 8 };
            let mut costs = vec![Vec::new(); variants.len()];
            let mut rapier = vec![Vec::new(); variants.len()];
            for _ in 0..rounds {
                for (k, w) in worlds.iter_mut().enumerate() {
                    let before = w.profile().rapier_s;
                    let t = Instant::now();
                    for _ in 0..per_round {
                        w.step().unwrap();
                    }
                    let per = 1e6 / (per_round * w.len()) as f64;
                    costs[k].push(t.elapsed().as_secs_f64() * per);
                    rapier[k].push((w.profile().rapier_s - before) * per);
                }
            }
            let base = median(costs[0].clone());
            for (k, v) in variants.iter().enumerate() {
                let (c, r) = (median(costs[k].clone()), median(rapier[k].clone()));
                let ratio = c / base;
                println!(
                    "  {:>6} {:>10} {:<28} {:>7.3} us/p-step (rapier {:>6.3})  x{ratio:.2}",
                    dim_name(planar),
                    state_name(aggregated),
                    v.name,
                    c,
                    r
                );
                writeln!(
                    settings,
                    "{},{},{},{},{},{c},{r},{ratio}",
                    v.name,
                    dim_name(planar),
                    state_name(aggregated),
                    worlds[k].len(),
                    rounds * per_round
                )
                .unwrap();
            }
        }
    }
    println!("\ntotal bench time {:.0} s", started.elapsed().as_secs_f64());
}

/// The automatic time step of the default bench scene (Brownian on).
fn world_dt(n: usize, planar: bool) -> f64 {
    scene(n, 0.01, planar, "").run.dt()
}
