//! What the encounter model costs (issue 14, item 7), and the time-to-solution scene behind a
//! ~20 kT barrier.
//!
//! 1. Cost per particle-step, interleaved: blocks of [`BLOCK`] steps of each scene in turn,
//!    [`ROUNDS`] rounds, so that the shared machine's load falls on all of them alike; medians of
//!    the blocks. The scenes, all 4000 spheres of 0.5 um at 1 % in a periodic box at their auto
//!    step (1.02e-4 s), dilute (the first ~0.2 s):
//!    - `barrier`: data/scenes/time_to_solution_barrier.toml (1 mM, -11 mV, a 19.4 kT barrier:
//!      every approach decided by the encounter model);
//!    - `barrier_free`: data/scenes/time_to_solution.toml (10.3 mM, -10 mV, no barrier: the
//!      explicit step and the bond solve), at the auto step here (the scene itself takes 6.25x it);
//!    - `repulsion_only`: the barrier scene without van der Waals and JKR (the same double layer,
//!      no well, so no encounter model: Rapier takes the rare contacts).
//! 2. The barrier scene run to its end (8.5 s, 83 427 steps): the expected captures (the sum of
//!    the capture probabilities drawn) over the two-body rate (1/2) N (N - 1) / V x K(t), K the
//!    radial problem's cumulative rate from the model's start, k_fast / W x t at long times
//!    (`validation::encounters::rate_ratio`, W by the Fuchs quadrature of the scene's own law),
//!    its wall time and cost per particle-step. Skipped with `FLOCDEM_ENCOUNTER_COST=cost`.
//!
//! Run: `cargo bench --bench encounter_cost` (about 5 minutes alone on one core). Prints the
//! table; writes `target/bench/encounter_cost.csv`.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use flocdem::engine::World;
use flocdem::scene::Scene;
use flocdem::validation::encounters::rate_ratio;

const BLOCK: usize = 250;
const ROUNDS: usize = 8;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn scene_file(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn world(text: &str) -> World {
    let file = Path::new("bench.toml");
    let scene = Scene::parse(text, file).unwrap().resolve(file).unwrap();
    World::new(&scene, file).unwrap()
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let barrier = scene_file("time_to_solution_barrier.toml");
    // At the barrier scene's step: the shipped scene takes a longer one (its `displacement_fraction`).
    let barrier_free: String =
        scene_file("time_to_solution.toml").lines().filter(|l| !l.starts_with("displacement_fraction")).map(|l| format!("{l}\n")).collect();
    let repulsion_only = format!("{barrier}\n[interactions.vdw]\nenabled = false\n[interactions.jkr]\nenabled = false\n");
    let mut cases: Vec<(&str, World, Vec<f64>)> = [("barrier", &barrier), ("barrier_free", &barrier_free), ("repulsion_only", &repulsion_only)]
        .into_iter()
        .map(|(name, text)| (name, world(text), Vec::new()))
        .collect();
    for (_, w, _) in &mut cases {
        for _ in 0..10 {
            w.step().unwrap(); // neighbour lists and warm starts built
        }
    }
    for _ in 0..ROUNDS {
        for (_, w, blocks) in &mut cases {
            let t = Instant::now();
            for _ in 0..BLOCK {
                w.step().unwrap();
            }
            blocks.push(t.elapsed().as_secs_f64() / (BLOCK * w.len()) as f64 * 1e6);
        }
    }
    let mut out = std::fs::File::create(dir.join("encounter_cost.csv")).unwrap();
    writeln!(out, "case,n_particles,steps,dt_s,us_per_particle_step,ratio_to_barrier_free,unresolved_approaches,encounter_expected_captures").unwrap();
    let reference = median(cases[1].2.clone());
    println!("{:>15} {:>9} {:>10} {:>8} {:>12}", "case", "median us", "/ no barr.", "approach", "expected cap");
    for (name, w, blocks) in &cases {
        let us = median(blocks.clone());
        let counts = w.encounter_counts();
        println!("{name:>15} {us:>9.3} {:>10.3} {:>8} {:>12.3e}", us / reference, counts.approaches, counts.expected_captures);
        writeln!(out, "{name},{},{},{:e},{us},{},{},{:e}", w.len(), ROUNDS * BLOCK, w.dt(), us / reference, counts.approaches, counts.expected_captures).unwrap();
    }
    if std::env::var("FLOCDEM_ENCOUNTER_COST").as_deref() == Ok("cost") {
        return;
    }
    let started = Instant::now();
    let (ratio, w, _, world) = rate_ratio(&barrier, 4000, 0.01).unwrap();
    let wall = started.elapsed().as_secs_f64();
    let steps = (world.time() / world.dt()).round();
    let counts = world.encounter_counts();
    println!(
        "time to solution behind the barrier: {steps} steps to {:.2} s in {wall:.1} s ({:.3} us per particle-step); W {w:.4e}; expected captures / two-body {ratio:.4}; approaches {}, captures {}",
        world.time(),
        wall / steps / world.len() as f64 * 1e6,
        counts.approaches,
        counts.captures
    );
    writeln!(
        out,
        "time_to_solution_barrier,{},{steps},{:e},{},,{},{:e}",
        world.len(),
        world.dt(),
        wall / steps / world.len() as f64 * 1e6,
        counts.approaches,
        counts.expected_captures
    )
    .unwrap();
    println!("expected captures / two-body rate: {ratio:.4} (W {w:.4e})");
}
