//! Run time against error for a whole flocculation run: the default example scene
//! (data/scenes/flocculation.toml: 300 cells, planar, 35 %, 4 s, bonds rolling freely since issue 16) at dt = auto/2, auto and
//! 2x auto (4x moves a cell 10 % of its radius per step, which the scene's 35 % refuses: a
//! refused step is reported and skipped), several seeds each. Per run: final aggregate count, mean coordination number,
//! ensemble fractal dimension, external surface fraction, wall time of the steps. The fine step
//! (auto/2) is the reference; the spread over seeds is the statistical error of each mean.
//!
//! `cargo bench --bench flocculation_steps` (about 10 minutes at 4 seeds); writes
//! target/bench/flocculation_steps.csv. `FLOCDEM_FLOC_SEEDS=n` sets the number of seeds (4),
//! `FLOCDEM_FLOC_FACTORS=0.25,0.5` the steps (in units of auto; the first is the reference),
//! `FLOCDEM_FLOC_FIRST_SEED=k` the first seed (1).

use flocdem::analysis::population::{analyse, label_particles};
use flocdem::simulation::population_settings;
use flocdem::engine::world::World;
use flocdem::scene::{Scene, TimeStep};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

struct Outcome {
    factor: f64,
    seed: u64,
    dt: f64,
    steps: u64,
    wall_s: f64,
    aggregates: usize,
    coordination: f64,
    fractal_dimension: f64,
    external_fraction: f64,
}

/// One run at `factor` x the auto step, or the scene's refusal of that step.
fn run(file: &Path, factor: f64, seed: u64) -> Result<Outcome, String> {
    let mut s = Scene::load(file).unwrap();
    s.run.seed = Some(seed);
    let auto = s.clone().resolve(file).unwrap().run.dt();
    s.run.dt = Some(TimeStep::Value(factor * auto));
    s.run.output_interval = None;
    let s = s.resolve(file).map_err(|e| e.to_string())?;
    let mut w = World::new(&s, file).unwrap();
    let steps = s.run.steps;
    let t = Instant::now();
    for _ in 0..steps {
        w.step().unwrap();
    }
    let wall_s = t.elapsed().as_secs_f64();
    let snap = w.snapshot();
    let mean_radius = w.props().iter().map(|p| p.radius).sum::<f64>() / w.len() as f64;
    let settings = population_settings(&s, mean_radius);
    let labelled = label_particles(&snap.particles, settings.contact_tolerance).unwrap();
    let p = analyse(&snap.particles, labelled, &settings);
    let totals = &p.totals;
    Ok(Outcome {
        factor,
        seed,
        dt: s.run.dt(),
        steps,
        wall_s,
        aggregates: p.rows.len(),
        coordination: totals.mean_coordination_number,
        fractal_dimension: totals.mass_radius.as_ref().map_or(f64::NAN, |f| f.fractal_dimension),
        external_fraction: totals.fraction(totals.external_surface).unwrap_or(f64::NAN),
    })
}

/// A CSV cell: empty where the quantity is undefined (a D_f fit over fewer than 3 aggregates).
fn cell(v: f64) -> String {
    if v.is_finite() { v.to_string() } else { String::new() }
}

/// One measured quantity of a run.
type Quantity<'a> = &'a dyn Fn(&Outcome) -> f64;

fn mean_and_error(x: &[f64]) -> (f64, f64) {
    let x: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("data/scenes/flocculation.toml");
    let dir = root.join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let seeds: u64 = std::env::var("FLOCDEM_FLOC_SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(4);
    let first: u64 = std::env::var("FLOCDEM_FLOC_FIRST_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut out = std::fs::File::create(dir.join("flocculation_steps.csv")).unwrap();
    writeln!(out, "dt_over_auto,seed,dt_s,steps,wall_s,n_aggregates,mean_coordination_number,fractal_dimension,external_surface_fraction").unwrap();
    let factors: Vec<f64> = std::env::var("FLOCDEM_FLOC_FACTORS")
        .ok()
        .map(|s| s.split(',').map(|f| f.trim().parse().expect("FLOCDEM_FLOC_FACTORS: numbers")).collect())
        .unwrap_or_else(|| vec![0.5, 1.0, 2.0]);
    let mut all = Vec::new();
    for &factor in &factors {
        for seed in first..first + seeds {
            let o = match run(&file, factor, seed) {
                Ok(o) => o,
                Err(refused) => {
                    println!("dt/auto {factor:>4}: refused by the scene: {refused}");
                    break;
                }
            };
            println!(
                "dt/auto {:>4} seed {} : {:>6} steps {:>7.1} s  aggregates {:>3}  C {:.3}  D_f {:.3}  external {:.3}",
                o.factor, o.seed, o.steps, o.wall_s, o.aggregates, o.coordination, o.fractal_dimension, o.external_fraction
            );
            writeln!(
                out,
                "{},{},{:e},{},{:.3},{},{},{},{}",
                o.factor, o.seed, o.dt, o.steps, o.wall_s, o.aggregates, cell(o.coordination), cell(o.fractal_dimension), cell(o.external_fraction)
            )
            .unwrap();
            all.push(o);
        }
    }
    println!("\nmeans over seeds (+- standard error), and each against dt/auto = {}:", factors[0]);
    let of = |f: f64, q: &dyn Fn(&Outcome) -> f64| -> Vec<f64> { all.iter().filter(|o| o.factor == f).map(q).collect() };
    let quantities: [(&str, Quantity); 5] = [
        ("wall_s", &|o| o.wall_s),
        ("n_aggregates", &|o| o.aggregates as f64),
        ("coordination", &|o| o.coordination),
        ("fractal_dimension", &|o| o.fractal_dimension),
        ("external_fraction", &|o| o.external_fraction),
    ];
    for &factor in &factors {
        if of(factor, &|o| o.wall_s).is_empty() {
            continue;
        }
        let mut line = format!("dt/auto {factor:>4}:");
        for (name, q) in &quantities {
            let (m, e) = mean_and_error(&of(factor, q));
            let (r, re) = mean_and_error(&of(factors[0], q));
            line += &format!("  {name} {m:.3} +- {e:.3} (diff {:+.3} +- {:.3})", m - r, (e * e + re * re).sqrt());
        }
        println!("{line}");
    }
}
