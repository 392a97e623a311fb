//! Contact models' cost: Rapier's constraint contact (the default) against the explicit
//! spring-dashpot (`[contact] model = "spring_dashpot"`), microseconds per particle-step, N = 2000
//! at 1 % volume (planar: area) fraction, 3D and planar, dilute (random placement) and aggregated
//! (compact touching clusters: FCC balls in 3D, hexagonal patches planar), periodic box, Brownian
//! motion on, gravity off, cells of radius 0.5 um with E = 1 MPa (spring: Hertz secant stiffness,
//! 0.019 N/m, shortest undamped contact time 3.5e-7 s).
//!
//! Two comparisons per case: at the same dt (the spring's automatic step, t_c0/50, for both: the
//! cost of the step itself), and at each model's own automatic dt (constraint: the Brownian rule;
//! spring: t_c0/50): the honest one, since what a run pays is the cost to reach a physical time,
//! reported as us per particle per simulated millisecond.
//!
//! Run: `cargo bench --bench contact_models` (about 20 s). Prints medians; writes
//! `target/bench/contact_models.csv`.

mod common;

use common::build;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

use flocdem::engine::World;
use flocdem::scene::{ResolvedScene, Scene};

const RADIUS: f64 = 0.5e-6;
const N: usize = 2000;
const STEPS: usize = 200;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// `contact`: the `[contact]` table's keys; `dt`: a value in s or `"auto"`.
fn scene(planar: bool, contact: &str, dt: &str) -> ResolvedScene {
    let text = format!(
        r#"
        [[species]]
        count = {N}
        volume_fraction = 0.01
        radius = {RADIUS:e}
        density = 1050.0
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "periodic"
        [contact]
        {contact}
        [run]
        dt = {dt}
        steps = 1000
        seed = 5
        "#
    );
    let file = Path::new("bench.toml");
    Scene::parse(&text, file).unwrap().resolve(file).unwrap()
}


/// Median us per particle-step over STEPS steps after 3 warm-up steps, and the contacts at the end.
fn measure(world: &mut World) -> (f64, usize) {
    for _ in 0..3 {
        world.step().unwrap();
    }
    let n = world.len() as f64;
    let per_step: Vec<f64> = (0..STEPS)
        .map(|_| {
            let t = Instant::now();
            world.step().unwrap();
            t.elapsed().as_secs_f64() / n * 1e6
        })
        .collect();
    (median(per_step), world.contacts().len())
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let started = Instant::now();
    let mut out = std::fs::File::create(dir.join("contact_models.csv")).unwrap();
    writeln!(out, "dim,state,model,dt_rule,dt_s,n_particles,steps,contacts,us_per_particle_step,us_per_particle_per_simulated_ms")
        .unwrap();
    println!(
        "{:>6} {:>10} {:>14} {:>6} {:>10} {:>8} {:>12} {:>16}",
        "dim", "state", "model", "dt", "dt_s", "contacts", "us/p-step", "us/p/sim-ms"
    );
    let spring = "model = \"spring_dashpot\"\nyoungs_modulus = 1e6";
    for planar in [false, true] {
        let spring_dt = scene(planar, spring, "\"auto\"").run.dt();
        for aggregated in [false, true] {
            for (model, contact) in [("constraint", ""), ("spring_dashpot", spring)] {
                for (rule, dt) in [("same", format!("{spring_dt:e}")), ("own", "\"auto\"".to_string())] {
                    if model == "spring_dashpot" && rule == "own" {
                        continue; // its own auto step is the "same" one
                    }
                    let s = scene(planar, contact, &dt);
                    let mut world = build(&s, planar, aggregated, RADIUS);
                    let (us, contacts) = measure(&mut world);
                    let dt = world.dt();
                    let per_ms = us * 1e-3 / dt;
                    let rule = if model == "spring_dashpot" { "own=same" } else { rule };
                    let (dim, state) = (if planar { "planar" } else { "3d" }, if aggregated { "aggregated" } else { "dilute" });
                    println!("{dim:>6} {state:>10} {model:>14} {rule:>6} {dt:>10.3e} {contacts:>8} {us:>12.3} {per_ms:>16.3e}");
                    writeln!(out, "{dim},{state},{model},{rule},{dt:e},{},{STEPS},{contacts},{us},{per_ms}", world.len()).unwrap();
                }
            }
        }
    }
    println!("total {:.1} s; wrote {}", started.elapsed().as_secs_f64(), dir.join("contact_models.csv").display());
}
