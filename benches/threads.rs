//! Thread scaling: the engine step of 1e4 adhesive spheres at 1 % (periodic, `dt = "auto"`,
//! dilute and aggregated starts), the neighbour list's cell grid alone, a loop of pure arithmetic
//! (the machine's ceiling) and the
//! analysis (structure and Go-chess surface) of 200 3D aggregates of 100 spheres, each with 1
//! thread and with every core, in one process.
//!
//! Blocks of the two thread counts alternate (1, N, 1, N, ...) so that a load that comes and goes
//! on a shared machine falls on both; each line quotes the medians of each thread count and the
//! speed-up as the median over the pairs of adjacent blocks of their ratio, with the quartiles of
//! those ratios (a load that lasts a pair's second or so cancels in its ratio; over whole runs
//! the ratio of the medians moved by 0.3 between runs of one build, and single pairs' ratios of
//! one run span 1.2-2.3 for the dilute step on this shared 2-core machine). Shorter blocks
//! (a step or a few) do not help: a pool that sat idle while the other ran must first wake its
//! threads, which then dominates.
//!
//! Run: `cargo bench --bench threads` (about two minutes). Writes `target/bench/threads.csv` and
//! the plot `target/bench/threads.{png,svg}` (copied by hand into docs/).

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use common::generator::{TunableFractal, tunable_aggregate};
use flocdem::analysis::population::{PopulationSettings, analyse, label_particles};
use flocdem::geom::{Dim, Vec3};
use flocdem::plots::figure::{Axis, Figure, Series};
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::snapshot::ParticleSet;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

mod common;
use common::ADHESIVE;

const BLOCKS: usize = 21;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn scene(n: usize) -> ResolvedScene {
    let text = format!(
        "[[species]]\ncount = {n}\nvolume_fraction = 0.01\nradius = 0.5e-6\ndensity = 1050.0\n[gravity]\nenabled = false\n[domain]\nboundary = \"periodic\"\n{ADHESIVE}\n[run]\ndt = \"auto\"\nduration = 1.0\nseed = 1\n"
    );
    let file = Path::new("threads.toml");
    Scene::parse(&text, file).unwrap().resolve(file).unwrap()
}

/// 200 tunable aggregates (D_f 1.8, k_f 1.3, 100 spheres each) set apart on a grid.
fn many_aggregates() -> ParticleSet {
    let radius = 1.0;
    let target = TunableFractal { dim: Dim::Three, fractal_dimension: 1.8, prefactor: 1.3, radius };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut positions = Vec::new();
    for k in 0..200 {
        let aggregate = tunable_aggregate(100, &target, &mut rng).unwrap();
        let at = Vec3::new((k % 10) as f64, ((k / 10) % 10) as f64, (k / 100) as f64) * 100.0 * radius;
        positions.extend(aggregate.iter().map(|p| p + at));
    }
    let n = positions.len();
    ParticleSet {
        dim: Dim::Three,
        ids: (0..n as u64).collect(),
        positions,
        radii: vec![radius; n],
        species: vec![0; n],
        labels: None,
        sim_box: None,
    }
}

/// The value at fraction `q` of the sorted `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Median time of one unit of `work` in each of `BLOCKS` blocks per thread count, blocks of 1
/// thread and `all` threads alternating, and the median and quartiles of each adjacent pair's
/// ratio.
fn alternate(all: usize, mut work: impl FnMut() -> f64 + Send) -> (f64, f64, [f64; 3]) {
    let pools: Vec<rayon::ThreadPool> =
        [1, all].iter().map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap()).collect();
    let (mut one, mut many) = (Vec::new(), Vec::new());
    for _ in 0..BLOCKS {
        one.push(pools[0].install(&mut work));
        many.push(pools[1].install(&mut work));
    }
    let ratios: Vec<f64> = one.iter().zip(&many).map(|(a, b)| a / b).collect();
    (median(one), median(many), [quantile(&ratios, 0.25), quantile(&ratios, 0.5), quantile(&ratios, 0.75)])
}

fn main() {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::fs::create_dir_all("target/bench").unwrap();
    let mut csv = std::fs::File::create("target/bench/threads.csv").unwrap();
    writeln!(csv, "case,threads,median_s_per_unit,unit,speedup,speedup_q25,speedup_q75").unwrap();
    let mut rows = Vec::new();

    for aggregated in [false, true] {
        let n = 10_000;
        let mut world = common::build(&scene(n), false, aggregated, 0.5e-6);
        for _ in 0..5 {
            world.step().unwrap();
        }
        let steps = 20;
        let (one, many, speedup) = alternate(all, || {
            let t = Instant::now();
            for _ in 0..steps {
                world.step().unwrap();
            }
            t.elapsed().as_secs_f64() * 1e6 / (steps * n) as f64
        });
        let case = if aggregated { "step_aggregated_1e4" } else { "step_dilute_1e4" };
        rows.push((case, one, many, speedup, "us per particle-step"));
    }

    // The neighbour list's cell grid alone: built over 1e4 random centres at 1 % volume (0.5 um
    // spheres) in a periodic box, and its pairs within the list's reach visited.
    let centres: Vec<Vec3> = {
        use rand::RngExt;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..10_000).map(|_| Vec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * 80.6e-6).collect()
    };
    let periodic = flocdem::geom::SimBox { lo: Vec3::zeros(), hi: Vec3::new(80.6e-6, 80.6e-6, 80.6e-6), periodic: [true; 3] };
    let (one, many, speedup) = alternate(all, || {
        let t = Instant::now();
        for _ in 0..20 {
            let grid = flocdem::geom::CellGrid::new(&centres, 1.2e-6, Some(&periodic));
            let pairs = grid.collect_pairs(&centres, 1.2e-6, |i, j, d| (d.norm() < 1.2e-6).then_some((i as u32, j as u32)));
            std::hint::black_box(pairs);
        }
        t.elapsed().as_secs_f64() / 20.0
    });
    rows.push(("cell_grid_1e4", one, many, speedup, "s per grid and pair visit"));

    // The machine's own ceiling: a loop of pure arithmetic, split as finely as rayon likes, in
    // blocks as long as the steps' (what two threads give when nothing is serial or shared).
    let (one, many, speedup) = alternate(all, || {
        use rayon::prelude::*;
        let t = Instant::now();
        let sum: f64 = (0..20_000u32)
            .into_par_iter()
            .map(|i| (0..200).fold(f64::from(i), |x, _| (x * 1.000_000_1).sin() + 1.0))
            .sum();
        std::hint::black_box(sum);
        t.elapsed().as_secs_f64()
    });
    rows.push(("arithmetic_loop", one, many, speedup, "s per loop"));

    let set = many_aggregates();
    let labelled = label_particles(&set, 1e-3).unwrap();
    let settings = PopulationSettings {
        probe_radius: 1.0,
        contact_tolerance: 1e-3,
        surface: true,
        fit_min_particles: 10,
        sections: Vec::new(),
    };
    let (one, many, speedup) = alternate(all, || {
        let t = Instant::now();
        let population = analyse(&set, labelled.clone(), &settings);
        assert_eq!(population.rows.len(), 200);
        t.elapsed().as_secs_f64()
    });
    rows.push(("analysis_200x100_3d", one, many, speedup, "s per analysis"));

    let (mut xs, mut ys, mut quartiles) = (Vec::new(), Vec::new(), Vec::new());
    for (k, &(case, one, many, [q25, speedup, q75], unit)) in rows.iter().enumerate() {
        println!("{case:>22}: {one:.4} ({unit}) with 1 thread, {many:.4} with {all}: {speedup:.2}x (median of the pairs' ratios; quartiles {q25:.2}-{q75:.2})");
        writeln!(csv, "{case},1,{one},{unit},1,1,1").unwrap();
        writeln!(csv, "{case},{all},{many},{unit},{speedup},{q25},{q75}").unwrap();
        xs.push(k as f64);
        ys.push(speedup);
        quartiles.extend([q25, q75]);
    }
    let quartile_xs: Vec<f64> = xs.iter().flat_map(|&x| [x, x]).collect();
    let figure = Figure::new(
        format!("Speed-up with {all} threads over 1 (median ratio of {BLOCKS} pairs of alternating blocks)"),
        Axis::linear("case: 0 dilute step, 1 aggregated step, 2 cell grid, 3 arithmetic loop, 4 analysis (1e4 spheres; 200 aggregates)"),
        Axis::linear("speed-up"),
    )
    .with(Series::points(format!("{all} threads"), &xs, &ys))
    .with(Series::points("quartiles of the pairs' ratios", &quartile_xs, &quartiles))
    .with(Series::line("ideal", &[0.0, 4.0], &[all as f64, all as f64]));
    figure.write(Path::new("target/bench"), "threads").unwrap();
}
