//! Structure analysis of a particle file of about 1e5 particles in 2000 tunable aggregates
//! (3D, D_f 1.8, k_f 1.3, N log-uniform in 10..150): time to read the file and to find and
//! measure every aggregate (contacts, union-find, R_g, longest dimension, coordination,
//! per-aggregate D_f, ensemble fit). Also one compact FCC ball of about 1e5 spheres, the worst
//! case for the longest dimension and the correlation integral. Target: file case under 2 s.
//!
//! Run: `cargo bench --bench structure`. Prints medians; writes `target/bench/structure.csv`.

mod common;

use std::io::Write;
use std::time::Instant;

use flocdem::analysis::aggregates::{DEFAULT_CONTACT_TOLERANCE, find_aggregates};
use flocdem::analysis::fractal::fit_mass_radius;
use common::generator::{TunableFractal, arrange_apart, fcc_ball, tunable_ensemble};
use flocdem::analysis::structure::measure_aggregate;
use flocdem::io::particle_file::read_particle_file;
use flocdem::geom::Dim;
use flocdem::snapshot::ParticleSet;

const RUNS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Finds and measures every aggregate; returns (aggregates, fitted D_f).
fn structure(set: &ParticleSet) -> (usize, f64) {
    let aggs = find_aggregates(set, DEFAULT_CONTACT_TOLERANCE).expect("valid set");
    let s: Vec<_> = aggs.iter().map(|a| measure_aggregate(set.dim, a)).collect();
    let sizes: Vec<usize> = s.iter().map(|x| x.n_particles).collect();
    let rg: Vec<f64> = s.iter().map(|x| x.radius_of_gyration).collect();
    let d = fit_mass_radius(&sizes, &rg, 1.0, 10)
        .map(|f| f.fractal_dimension)
        .unwrap_or(f64::NAN);
    (aggs.len(), d)
}

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    let t0 = Instant::now();
    let aggs = tunable_ensemble(2000, 10, 150, &t, 2026).unwrap();
    let set = arrange_apart(Dim::Three, &aggs, 1.0, false);
    let generate_s = t0.elapsed().as_secs_f64();
    let input = dir.join("structure_input.csv");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&input).unwrap());
        writeln!(f, "id,x,y,z,r").unwrap();
        for (i, p) in set.positions.iter().enumerate() {
            writeln!(f, "{i},{},{},{},1", p.x, p.y, p.z).unwrap();
        }
    }
    println!(
        "generated {} particles in {} aggregates in {generate_s:.2} s",
        set.len(),
        aggs.len()
    );

    let mut rows = Vec::new();
    let (mut read, mut analyse, mut total) = (Vec::new(), Vec::new(), Vec::new());
    for run in 0..RUNS {
        let t0 = Instant::now();
        let file_set = read_particle_file(&input, None).unwrap();
        let t1 = Instant::now();
        let (n_agg, d) = structure(&file_set);
        let t2 = Instant::now();
        let (r, s) = ((t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64());
        read.push(r);
        analyse.push(s);
        total.push(r + s);
        rows.push(format!(
            "file_1e5_2000,{run},{},{n_agg},{r},{s},{}",
            file_set.len(),
            r + s
        ));
        assert_eq!(n_agg, 2000);
        assert!((d - 1.8).abs() < 0.05);
    }
    println!(
        "file case: median read {:.3} s, structure {:.3} s, total {:.3} s (target < 2 s)",
        median(read),
        median(analyse),
        median(total.clone())
    );

    let ball = fcc_ball(51.4, 1.0);
    let ball_set = arrange_apart(Dim::Three, &[ball], 1.0, false);
    let mut ball_times = Vec::new();
    for run in 0..RUNS {
        let t0 = Instant::now();
        let (n_agg, _) = structure(&ball_set);
        let s = t0.elapsed().as_secs_f64();
        ball_times.push(s);
        rows.push(format!(
            "fcc_ball,{run},{},{n_agg},0,{s},{s}",
            ball_set.len()
        ));
    }
    println!(
        "compact FCC ball of {} spheres: median structure {:.3} s",
        ball_set.len(),
        median(ball_times)
    );

    let mut out = std::fs::File::create(dir.join("structure.csv")).unwrap();
    writeln!(
        out,
        "case,run,n_particles,n_aggregates,read_s,structure_s,total_s"
    )
    .unwrap();
    for r in rows {
        writeln!(out, "{r}").unwrap();
    }
}
