//! Run time against error across time steps, where the default (`dt = "auto"`, rms step 2 % of
//! the radius) sits:
//! - free diffusion (3D, 1000 particles, MSD per axis at t = 0.02 s) against 2 D t: the exact
//!   Langevin step makes the error purely statistical at every dt, and the cost falls as 1/dt;
//! - crowded diffusion (3D, 30 % volume fraction, 2000 particles, MSD at t = 0.01 s), where
//!   contacts every step make the answer depend on dt: error against the finest step (auto/4).
//!
//! Each point: wall time of the run, relative error, its standard error.
//!
//! Run: `cargo bench --bench accuracy` (about a minute). Writes `target/bench/accuracy.csv`
//! and `target/bench/accuracy.{png,svg}`.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use flocdem::constants::BOLTZMANN;
use flocdem::engine::World;
use flocdem::plots::figure::{Axis, Figure, Series};
use flocdem::scene::{ResolvedScene, Scene, TimeStep};

const RADIUS: f64 = 0.5e-6;

fn scene(n: usize, fraction: f64, dt: Option<f64>, t_end: f64) -> ResolvedScene {
    let text = format!(
        r#"
        [[species]]
        count = {n}
        volume_fraction = {fraction}
        radius = {RADIUS:e}
        density = 1050.0
        [gravity]
        enabled = false
        [run]
        duration = {t_end:e}
        seed = 8
        "#
    );
    let file = Path::new("accuracy.toml");
    let mut s = Scene::parse(&text, file).unwrap();
    if let Some(dt) = dt {
        s.run.dt = Some(TimeStep::Value(dt));
    }
    s.resolve(file).unwrap()
}

/// MSD per axis at the scene's end, its standard error, and the wall time of the steps (placement excluded).
fn msd_run(s: &ResolvedScene) -> (f64, f64, f64) {
    let mut world = World::new(s, Path::new("accuracy.toml")).unwrap();
    let t = Instant::now();
    for _ in 0..s.run.steps {
        world.step().unwrap();
    }
    let wall = t.elapsed().as_secs_f64();
    let samples: Vec<f64> = world.displacements().iter().flat_map(|d| [d.x * d.x, d.y * d.y, d.z * d.z]).collect();
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt(), wall)
}

struct Point {
    case: &'static str,
    factor: f64,
    dt: f64,
    steps: u64,
    wall: f64,
    measured: f64,
    reference: f64,
    std_error: f64,
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let mut points = Vec::new();

    let d = BOLTZMANN * 298.15 / (6.0 * std::f64::consts::PI * 0.89e-3 * RADIUS);
    let t_free = 0.02;
    let auto = scene(1000, 0.01, None, t_free).run.dt();
    for factor in [0.25, 1.0, 4.0, 16.0, 64.0] {
        let s = scene(1000, 0.01, Some(factor * auto), t_free);
        let (msd, err, wall) = msd_run(&s);
        let t = s.run.duration;
        points.push(Point {
            case: "msd_free_3d",
            factor,
            dt: s.run.dt(),
            steps: s.run.steps,
            wall,
            measured: msd,
            reference: 2.0 * d * t,
            std_error: err,
        });
    }

    let t_crowded = 0.01;
    let auto = scene(2000, 0.3, None, t_crowded).run.dt();
    let mut crowded = Vec::new();
    for factor in [0.25, 0.5, 1.0, 2.0, 4.0] {
        let s = scene(2000, 0.3, Some(factor * auto), t_crowded);
        let (msd, err, wall) = msd_run(&s);
        crowded.push((factor, s.run.dt(), s.run.steps, wall, msd, err));
    }
    let reference = crowded[0].4;
    for &(factor, dt, steps, wall, msd, err) in &crowded {
        points.push(Point { case: "msd_crowded_30pc_3d", factor, dt, steps, wall, measured: msd, reference, std_error: err });
    }

    // The approach time, where the step matters: dt against the interaction rule's step, up to
    // the Brownian step's size (about 5e4 x here), against the quadrature.
    let factors = [0.25, 1.0, 4.0, 16.0, 64.0, 1024.0, 16384.0];
    for (&factor, p) in factors.iter().zip(flocdem::validation::surface::vdw_approach_against_step(&factors).unwrap()) {
        points.push(Point {
            case: "approach_vdw_40nm",
            factor,
            dt: p.dt,
            steps: p.steps,
            wall: p.wall_s,
            measured: p.measured,
            reference: p.reference,
            std_error: 0.0,
        });
    }

    let mut csv = std::fs::File::create(dir.join("accuracy.csv")).unwrap();
    // MSD cases in m^2; the approach in s, its dt_over_auto against the interaction rule's step.
    writeln!(csv, "case,dt_over_auto,dt_s,steps,wall_s,measured_si,reference_si,unit,rel_error,rel_std_error").unwrap();
    println!("{:<20} {:>7} {:>10} {:>6} {:>8} {:>10} {:>10}", "case", "dt/auto", "dt_s", "steps", "wall_s", "rel_error", "std_error");
    for p in &points {
        let e = p.measured / p.reference - 1.0;
        let se = p.std_error / p.reference;
        println!("{:<20} {:>7} {:>10.3e} {:>6} {:>8.2} {:>+10.4} {:>10.4}", p.case, p.factor, p.dt, p.steps, p.wall, e, se);
        let unit = if p.case.starts_with("approach") { "s" } else { "m2" };
        writeln!(csv, "{},{},{:e},{},{},{:e},{:e},{unit},{e},{se}", p.case, p.factor, p.dt, p.steps, p.wall, p.measured, p.reference).unwrap();
    }
    let mut fig = Figure::new(
        "Run time against error across time steps (default dt = auto: factor 1)",
        Axis::log("wall time of the run, s"),
        Axis::log("|relative error| (MSD; crowded: against dt = auto/4; approach: quadrature)"),
    );
    for case in ["msd_free_3d", "msd_crowded_30pc_3d", "approach_vdw_40nm"] {
        let sel: Vec<&Point> = points.iter().filter(|p| p.case == case && (p.measured != p.reference)).collect();
        let x: Vec<f64> = sel.iter().map(|p| p.wall).collect();
        let y: Vec<f64> = sel.iter().map(|p| (p.measured / p.reference - 1.0).abs().max(1e-5)).collect();
        let se: Vec<f64> = sel.iter().map(|p| p.std_error / p.reference).collect();
        fig = fig.with(Series::points(case, &x, &y));
        if se.iter().any(|&e| e > 0.0) {
            // Deterministic cases (the approach) have none.
            fig = fig.with(Series::line(format!("{case}: standard error"), &x, &se));
        }
    }
    let files = fig.write(&dir, "accuracy").unwrap();
    println!("wrote {}", files.png.display());
}
