//! Scaling: engine step cost for N = 1e3 to 1e5 (3D at 1 % and planar at 10 %, dilute, periodic,
//! Brownian, `dt = "auto"`) and Go-chess surface cost against aggregate size N (tunable fractal
//! aggregates: 3D D_f 1.8, k_f 1.3, N = 100 to 2000; 2D D_f 1.45, k_f 1.1, N = 100 to 10 000,
//! probe radius = particle radius). Linear scaling shows as a flat cost per particle.
//!
//! Run: `cargo bench --bench scaling` (about two minutes). Writes `target/bench/scaling.csv` and
//! the plots `target/bench/scaling.{png,svg}` (copied by hand into docs/).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use common::generator::{TunableFractal, tunable_aggregate};
use flocdem::analysis::surface::sphere3d::surface_3d;
use flocdem::analysis::surface::trace2d::surface_2d;
use flocdem::engine::World;
use flocdem::plots::figure::{Axis, Figure, Series};

mod common;
use common::ADHESIVE;
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::geom::Dim;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn scene(n: usize, fraction: f64, planar: bool, adhesive: bool) -> ResolvedScene {
    let extra = if adhesive { ADHESIVE } else { "" };
    let text = format!(
        r#"
        [[species]]
        count = {n}
        volume_fraction = {fraction}
        radius = 0.5e-6
        density = 1050.0
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        [run]
        steps = 100
        seed = 4
        {extra}
        "#
    );
    let file = Path::new("scaling.toml");
    Scene::parse(&text, file).unwrap().resolve(file).unwrap()
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = std::fs::File::create(dir.join("scaling.csv")).unwrap();
    writeln!(csv, "what,dim,n_particles,runs,us_per_particle,rapier_us,images_us,langevin_us,after_us,steps_per_image_build")
        .unwrap();
    let mut engine_series = Vec::new();
    for (planar, fraction, adhesive) in [(false, 0.01, false), (true, 0.1, false), (false, 0.01, true)] {
        let (mut xs, mut ys, mut rapier_ys) = (Vec::new(), Vec::new(), Vec::new());
        for n in [1000usize, 3000, 10_000, 30_000, 100_000] {
            let mut world = World::new(&scene(n, fraction, planar, adhesive), Path::new("scaling.toml")).unwrap();
            for _ in 0..3 {
                world.step().unwrap();
            }
            // At least 20 steps: the periodic images' list is rebuilt every 15-25 steps, and its
            // cost per step is an average over builds.
            let steps = (300_000 / n).max(20);
            let before = world.profile();
            let builds_before = world.image_list_rebuilds();
            let mut per = Vec::new();
            for _ in 0..steps {
                let t = Instant::now();
                world.step().unwrap();
                per.push(t.elapsed().as_secs_f64() * 1e6 / n as f64);
            }
            let after = world.profile();
            let split = |a: f64, b: f64| (a - b) * 1e6 / (steps * n) as f64;
            let steps_per_build = steps as f64 / (world.image_list_rebuilds() - builds_before).max(1) as f64;
            let mean = per.iter().sum::<f64>() / per.len() as f64;
            let cost = median(per);
            let dim = match (planar, adhesive) {
                (true, _) => "planar",
                (false, false) => "3d",
                (false, true) => "3d_adhesive",
            };
            let rapier = split(after.rapier_s, before.rapier_s);
            println!(
                "engine {dim:>6} N = {n:>6}: {cost:.3} us per particle-step (rapier {rapier:.3}, periodic images {:.3}, langevin {:.3}, read-back {:.3}; {steps_per_build:.1} steps per list build)",
                split(after.images_s, before.images_s),
                split(after.langevin_s, before.langevin_s),
                split(after.after_s, before.after_s),
            );
            writeln!(
                csv,
                "engine_step,{dim},{n},{steps},{cost},{rapier},{},{},{},{steps_per_build}",
                split(after.images_s, before.images_s),
                split(after.langevin_s, before.langevin_s),
                split(after.after_s, before.after_s),
            )
            .unwrap();
            xs.push(n as f64);
            ys.push(cost);
            // Rapier's share of the mean step applied to the median (the split is a mean: load
            // spikes on the shared machine would otherwise put it above the median step).
            rapier_ys.push(cost * rapier / mean);
        }
        let label = match (planar, adhesive) {
            (true, _) => "planar 10 %",
            (false, false) => "3D 1 %",
            (false, true) => "3D 1 %, adhesive bonds (own contacts)",
        };
        engine_series.push(Series::points(format!("engine step, {label}"), &xs, &ys));
        if !adhesive {
            // With own contacts Rapier is not stepped: its share is the clock's resolution.
            engine_series.push(Series::points(format!("of which Rapier's step, {label}"), &xs, &rapier_ys));
        }
    }

    let mut surface_series = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    for dim in [Dim::Three, Dim::Two] {
        let (sizes, target): (&[usize], TunableFractal) = match dim {
            Dim::Three => (&[100, 300, 1000, 2000], TunableFractal { dim, fractal_dimension: 1.8, prefactor: 1.3, radius: 1.0 }),
            Dim::Two => (&[100, 1000, 3000, 10_000], TunableFractal { dim, fractal_dimension: 1.45, prefactor: 1.1, radius: 1.0 }),
        };
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for &n in sizes {
            let agg = tunable_aggregate(n, &target, &mut rng).unwrap();
            let radii = vec![1.0; n];
            let runs = if n >= 2000 { 3 } else { 5 };
            let mut times = Vec::new();
            for _ in 0..runs {
                let t = Instant::now();
                match dim {
                    Dim::Three => {
                        let c: Vec<[f64; 3]> = agg.iter().map(|p| [p.x, p.y, p.z]).collect();
                        std::hint::black_box(surface_3d(&c, &radii, 1.0));
                    }
                    Dim::Two => {
                        let c: Vec<[f64; 2]> = agg.iter().map(|p| [p.x, p.y]).collect();
                        std::hint::black_box(surface_2d(&c, &radii, 1.0));
                    }
                }
                times.push(t.elapsed().as_secs_f64() * 1e6 / n as f64);
            }
            let cost = median(times);
            let name = if dim == Dim::Three { "3d" } else { "2d" };
            println!("surface {name} N = {n:>6}: {cost:.2} us per particle");
            writeln!(csv, "surface,{name},{n},{runs},{cost},,,,,").unwrap();
            xs.push(n as f64);
            ys.push(cost);
        }
        surface_series.push(Series::points(
            if dim == Dim::Three { "Go-chess surface 3D (D_f 1.8)" } else { "Go-chess surface 2D (D_f 1.45)" },
            &xs,
            &ys,
        ));
    }

    let mut fig = Figure::new(
        "Cost per particle against N (flat = linear scaling)",
        Axis::log("N (particles in the world / in the aggregate)"),
        Axis::log("cost per particle, us (engine: per step)"),
    )
    .with_legend_room(0.4);
    for s in engine_series.into_iter().chain(surface_series) {
        fig = fig.with(s);
    }
    let files = fig.write(&dir, "scaling").unwrap();
    println!("wrote {} and {}", files.png.display(), dir.join("scaling.csv").display());
}
