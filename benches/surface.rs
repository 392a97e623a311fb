//! Go-chess surface timings.
//! - 2D exact trace of tunable fractal aggregates (D_f 1.6, k_f 1.3) of 500 and 10 000
//!   particles at r_p = r: microseconds per particle.
//! - 3D exact (Gauss-Bonnet) surface of a 500-sphere fractal aggregate (D_f 1.8, k_f 1.3) at
//!   r_p = r, with its error measured against an independent cell quadrature of the exposed
//!   area (n x 2n equal-area cells per sphere; its own error ~ 1/n).
//!
//! Writes the aggregates to `target/bench/surface2d_n*.csv` and `target/bench/surface3d_n500.csv`
//! for the comparison scripts in `benches/compare/` (shapely, FreeSASA), and the timings to
//! `target/bench/surface.csv`.
//!
//! Run: `cargo bench --bench surface`.

mod common;

use std::f64::consts::PI;
use std::io::Write;
use std::time::Instant;

use common::generator::{TunableFractal, tunable_aggregate};
use flocdem::analysis::surface::sphere3d::surface_3d;
use flocdem::analysis::surface::trace2d::surface_2d;
use flocdem::geom::Dim;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    (median(times), last.unwrap())
}

/// Cell quadrature of the exposed area of sphere i (midpoint cells in (cos theta, phi)).
fn quadrature(centres: &[[f64; 3]], radii: &[f64], neighbours: &[usize], i: usize, n: usize) -> f64 {
    let (r, c) = (radii[i], centres[i]);
    let cell = 4.0 * PI * r * r / (2 * n * n) as f64;
    let mut area = 0.0;
    for a in 0..n {
        let z = -1.0 + (2.0 * a as f64 + 1.0) / n as f64;
        let s = (1.0 - z * z).sqrt();
        for b in 0..2 * n {
            let phi = PI * (b as f64 + 0.5) / n as f64;
            let p = [c[0] + r * s * phi.cos(), c[1] + r * s * phi.sin(), c[2] + r * z];
            let covered = neighbours.iter().any(|&j| {
                let q = centres[j];
                (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2) < radii[j] * radii[j]
            });
            if !covered {
                area += cell;
            }
        }
    }
    area
}

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let mut report = std::fs::File::create(dir.join("surface.csv")).unwrap();
    writeln!(report, "case,n_particles,probe_radius,median_s,us_per_particle,external_surface,n_closed_pores,measured_relative_error").unwrap();

    for n in [500usize, 10_000] {
        let target = TunableFractal { dim: Dim::Two, fractal_dimension: 1.6, prefactor: 1.3, radius: 1.0 };
        let mut rng = ChaCha8Rng::seed_from_u64(5 + n as u64);
        let positions = tunable_aggregate(n, &target, &mut rng).expect("generator");
        let centres: Vec<[f64; 2]> = positions.iter().map(|p| [p.x, p.y]).collect();
        let radii = vec![1.0; n];
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join(format!("surface2d_n{n}.csv"))).unwrap());
        writeln!(f, "id,x,y,r").unwrap();
        for (i, c) in centres.iter().enumerate() {
            writeln!(f, "{i},{},{},1", c[0], c[1]).unwrap();
        }
        drop(f);
        let runs = if n > 1000 { 7 } else { 31 };
        let (t, s) = time(runs, || surface_2d(&centres, &radii, 1.0));
        let per = 1e6 * t / n as f64;
        let a = &s.arrangement;
        let expanded_external: f64 = (0..a.cycles.len()).filter(|&c| a.cycle_face[c].is_none())
            .flat_map(|c| a.cycles[c].arcs.iter()).map(|arc| a.circles[arc.circle].radius * arc.sweep).sum();
        println!("2d n={n}: expanded union external boundary {expanded_external:.9} (compare with shapely)");
        println!("2d trace n={n:>6} rp=1: median {:.3} ms, {per:.2} us/particle, external {:.6}, pores {}", 1e3 * t, s.external_perimeter, s.n_closed_pores());
        writeln!(report, "trace2d,{n},1,{t},{per},{},{},", s.external_perimeter, s.n_closed_pores()).unwrap();
    }

    let n = 500;
    let target = TunableFractal { dim: Dim::Three, fractal_dimension: 1.8, prefactor: 1.3, radius: 1.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let positions = tunable_aggregate(n, &target, &mut rng).expect("generator");
    let centres: Vec<[f64; 3]> = positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let radii = vec![1.0; n];
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("surface3d_n500.csv")).unwrap());
    writeln!(f, "id,x,y,z,r").unwrap();
    for (i, c) in centres.iter().enumerate() {
        writeln!(f, "{i},{},{},{},1", c[0], c[1], c[2]).unwrap();
    }
    drop(f);
    for rp in [0.0, 1.0] {
        let (t, s) = time(11, || surface_3d(&centres, &radii, rp));
        // Independent check: exposed area of the expanded spheres, mapped back.
        let big: Vec<f64> = radii.iter().map(|r| r + rp).collect();
        let neighbours: Vec<Vec<usize>> = (0..n)
            .map(|i| (0..n).filter(|&j| j != i && {
                let d2: f64 = (0..3).map(|k| (centres[i][k] - centres[j][k]).powi(2)).sum();
                d2 < (big[i] + big[j]).powi(2)
            }).collect())
            .collect();
        let cells = 300;
        let exposed_q: f64 = (0..n).map(|i| quadrature(&centres, &big, &neighbours[i], i, cells) * (radii[i] / big[i]).powi(2)).sum();
        let exposed = s.external_area + s.cavity_area;
        let err = (exposed - exposed_q).abs() / exposed_q;
        let per = 1e6 * t / n as f64;
        let accessible: f64 = flocdem::analysis::surface::sphere3d::exposed_boundary(&centres, &big).patches.iter().map(|p| p.area).sum();
        println!("3d n={n} rp={rp}: accessible area of the expanded spheres {accessible:.9} (compare with FreeSASA)");
        println!("3d exact n={n} rp={rp}: median {:.3} ms, {per:.1} us/sphere, external {:.6}, cavities {}, exposed {exposed:.6} vs quadrature({cells}) {exposed_q:.6}: rel diff {err:.2e}", 1e3 * t, s.external_area, s.n_cavities());
        writeln!(report, "sphere3d,{n},{rp},{t},{per},{},{},{err}", s.external_area, s.n_cavities()).unwrap();
    }
}
