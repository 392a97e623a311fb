//! Aggregate structure against closed forms and independent computations: chains, compact
//! patches and packings, Vicsek fractals, lattices, the tunable generator, periodic unwrapping,
//! and the analyze command end to end.

mod common;

use std::process::Command;

use flocdem::analysis::aggregates::{Aggregate, DEFAULT_CONTACT_TOLERANCE, find_aggregates};
use flocdem::analysis::fractal::{correlation_dimension, fit_mass_radius};
use common::generator::{TunableFractal, arrange_apart, fcc_ball, hexagonal_patch, ring, simple_lattice, straight_chain, tunable_aggregate, tunable_ensemble, vicsek};
use flocdem::analysis::structure::{AggregateStructure, longest_dimension, measure_aggregate};
use flocdem::geom::{Dim, SimBox, Vec3};
use flocdem::snapshot::ParticleSet;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn single(dim: Dim, positions: Vec<Vec3>, r: f64) -> ParticleSet {
    let n = positions.len();
    ParticleSet {
        dim,
        ids: (0..n as u64).collect(),
        positions,
        radii: vec![r; n],
        species: vec![0; n],
        labels: None,
        sim_box: None,
    }
}

/// The aggregates of `set` at the default tolerance with their structure.
fn analyse(set: &ParticleSet) -> Vec<(Aggregate, AggregateStructure)> {
    find_aggregates(set, DEFAULT_CONTACT_TOLERANCE)
        .unwrap()
        .into_iter()
        .map(|a| {
            let s = measure_aggregate(set.dim, &a);
            (a, s)
        })
        .collect()
}

fn one_aggregate(dim: Dim, positions: Vec<Vec3>, r: f64) -> (Aggregate, AggregateStructure) {
    let mut all = analyse(&single(dim, positions, r));
    assert_eq!(all.len(), 1, "expected one connected aggregate");
    all.pop().unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Ensemble fit of ln N on ln(R_g/a) over a family of aggregates built by `build`.
fn family_fit(dim: Dim, r: f64, shapes: Vec<Vec<Vec3>>) -> f64 {
    let (sizes, rg): (Vec<usize>, Vec<f64>) = shapes
        .into_iter()
        .map(|p| {
            let (_, s) = one_aggregate(dim, p, r);
            (s.n_particles, s.radius_of_gyration)
        })
        .unzip();
    fit_mass_radius(&sizes, &rg, r, 3)
        .unwrap()
        .fractal_dimension
}

#[test]
fn straight_chain_matches_closed_forms_in_2d_and_3d() {
    let r = 0.7;
    for dim in [Dim::Two, Dim::Three] {
        for n in [1usize, 2, 3, 10, 57] {
            let (agg, s) = one_aggregate(dim, straight_chain(n, r), r);
            let nf = n as f64;
            assert_eq!(s.n_particles, n);
            assert_eq!(agg.contacts.len(), n - 1);
            assert!(rel(s.coordination_number, 2.0 * (nf - 1.0) / nf) < 1e-14 || n == 1);
            // Centres 2r apart: R_g^2 = (2r)^2 (N^2 - 1)/12.
            let rg = r * ((nf * nf - 1.0) / 3.0).sqrt();
            assert!((s.radius_of_gyration - rg).abs() < 1e-12 * (1.0 + rg));
            let own = if dim == Dim::Three { 0.6 } else { 0.5 };
            assert!(
                rel(
                    s.radius_of_gyration_with_primaries,
                    (rg * rg + own * r * r).sqrt()
                ) < 1e-12
            );
            assert!(rel(s.longest_dimension, 2.0 * nf * r) < 1e-12);
            let deq = if dim == Dim::Three {
                2.0 * r * nf.cbrt()
            } else {
                2.0 * r * nf.sqrt()
            };
            assert!(rel(s.equivalent_diameter, deq) < 1e-12);
        }
    }
}

#[test]
fn long_chain_has_fractal_dimension_near_one() {
    let (_, s) = one_aggregate(Dim::Three, straight_chain(200, 1.0), 1.0);
    // Pair counts of a line grow as r (1 - r/L): the outer end of the fit at 1.2 R_g = 0.35 L
    // lowers the slope a little, the contact shell raises it; 0.1 covers both.
    assert!(
        (s.fractal_dimension.unwrap() - 1.0).abs() < 0.1,
        "{:?}",
        s.fractal_dimension
    );
    let (_, small) = one_aggregate(Dim::Three, straight_chain(20, 1.0), 1.0);
    assert_eq!(
        small.fractal_dimension, None,
        "below 30 particles no per-aggregate D_f"
    );
}

#[test]
fn hexagonal_patches_have_exact_contacts_and_ensemble_dimension_two() {
    let r = 1.0;
    for k in [1usize, 2, 5, 9] {
        let (agg, s) = one_aggregate(Dim::Two, hexagonal_patch(k, r), r);
        let n = 3 * k * (k + 1) + 1;
        let contacts = 9 * k * k + 3 * k;
        assert_eq!(s.n_particles, n);
        assert_eq!(agg.contacts.len(), contacts);
        assert!(rel(s.coordination_number, 2.0 * contacts as f64 / n as f64) < 1e-14);
        // Corner to opposite corner of the hexagon: 2k centre spacings plus two radii.
        assert!(rel(s.longest_dimension, 4.0 * k as f64 * r + 2.0 * r) < 1e-12);
    }
    // Compact: N grows as R_g^2; boundary corrections O(1/k) make the slope of rings 6..24
    // differ from 2 by about 0.02.
    let d = family_fit(
        Dim::Two,
        r,
        (6..=24).step_by(3).map(|k| hexagonal_patch(k, r)).collect(),
    );
    assert!((d - 2.0).abs() < 0.05, "hexagonal patch ensemble D_f = {d}");
}

#[test]
fn fcc_balls_have_twelve_neighbours_inside_and_ensemble_dimension_three() {
    let r = 0.5;
    let p = fcc_ball(6.0, r);
    let (agg, s) = one_aggregate(Dim::Three, p.clone(), r);
    // Independent count: all pairs at the contact distance, and 12 for a site far from the edge.
    let mut pairs = 0;
    let mut centre_neighbours = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if ((p[i] - p[j]).norm() - 2.0 * r).abs() < 1e-9 {
                pairs += 1;
                if p[i].norm() < 1e-12 || p[j].norm() < 1e-12 {
                    centre_neighbours += 1;
                }
            }
        }
    }
    assert_eq!(centre_neighbours, 12);
    assert_eq!(agg.contacts.len(), pairs);
    assert!(rel(s.coordination_number, 2.0 * pairs as f64 / p.len() as f64) < 1e-14);
    // A ball: N ~ R_g^3, with surface corrections of a few per cent over these radii.
    let d = family_fit(
        Dim::Three,
        r,
        [3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
            .iter()
            .map(|&b| fcc_ball(b, r))
            .collect(),
    );
    assert!((d - 3.0).abs() < 0.1, "FCC ensemble D_f = {d}");
}

#[test]
fn vicsek_fractals_have_exact_size_gyration_and_dimension() {
    let r = 1.0;
    for (dim, arms, generations, last_tolerance) in [
        (Dim::Two, 4u32, 2..=6u32, 0.06),
        (Dim::Three, 6, 2..=5, 0.15),
    ] {
        let exact = ((arms + 1) as f64).ln() / 3f64.ln();
        let mut sizes = Vec::new();
        let mut gyration = Vec::new();
        let mut per_aggregate = Vec::new();
        for g in generations {
            let (agg, s) = one_aggregate(dim, vicsek(dim, g, r), r);
            let n = (arms as usize + 1).pow(g);
            assert_eq!(s.n_particles, n);
            assert_eq!(agg.contacts.len(), n - 1, "the Vicsek fractal is a tree");
            // R_{g+1}^2 = R_g^2 + arms/(arms+1) (2r 3^g)^2, so R_g^2 = arms/(arms+1) 4 r^2 (9^g - 1)/8.
            let rg =
                ((arms as f64 / (arms + 1) as f64) * 4.0 * r * r * (9f64.powi(g as i32) - 1.0)
                    / 8.0)
                    .sqrt();
            assert!(rel(s.radius_of_gyration, rg) < 1e-10);
            assert!(rel(s.longest_dimension, 2.0 * r * 3f64.powi(g as i32)) < 1e-12);
            sizes.push(n);
            gyration.push(s.radius_of_gyration);
            per_aggregate.extend(s.fractal_dimension_correlation_integral);
        }
        // The -1 in 9^g - 1 bends the smallest generations slightly: slope within 0.02 of exact.
        let fit = fit_mass_radius(&sizes, &gyration, r, 3).unwrap();
        assert!(
            (fit.fractal_dimension - exact).abs() < 0.02,
            "{dim:?}: ensemble {} vs {exact}",
            fit.fractal_dimension
        );
        // Per aggregate (the correlation integral) the dense central cross raises the slope; the excess shrinks with every
        // generation (2D g3..g6: 1.70, 1.62, 1.57, 1.51; 3D g3..g5: 2.07, 1.96, 1.91).
        let errors: Vec<f64> = per_aggregate.iter().map(|d| d - exact).collect();
        assert!(
            errors.windows(2).all(|w| w[1] < w[0] && w[1] > 0.0),
            "{dim:?}: {per_aggregate:?} vs {exact}"
        );
        assert!(
            errors.last().unwrap().abs() < last_tolerance,
            "{dim:?}: {per_aggregate:?} vs {exact}"
        );
    }
}

#[test]
fn simple_lattices_have_exact_coordination_open_and_periodic() {
    let r = 1.0;
    for (dim, side) in [(Dim::Two, 7usize), (Dim::Three, 5)] {
        let d = dim.count();
        let (agg, s) = one_aggregate(dim, simple_lattice(dim, side, r), r);
        let contacts = d * side.pow(d as u32 - 1) * (side - 1);
        assert_eq!(agg.contacts.len(), contacts);
        assert!(
            rel(
                s.coordination_number,
                2.0 * contacts as f64 / side.pow(d as u32) as f64
            ) < 1e-14
        );
        // Periodic box of exactly side spacings: every particle has 2d neighbours.
        let mut set = single(dim, simple_lattice(dim, side, r), r);
        let l = 2.0 * r * side as f64;
        let hi = if dim == Dim::Three {
            Vec3::new(l, l, l)
        } else {
            Vec3::new(l, l, 1.0)
        };
        set.sim_box = Some(SimBox {
            lo: Vec3::zeros(),
            hi,
            periodic: [true, true, dim == Dim::Three],
        });
        let all = analyse(&set);
        assert_eq!(all.len(), 1);
        assert!(
            rel(all[0].1.coordination_number, 2.0 * d as f64) < 1e-14,
            "{dim:?} periodic"
        );
    }
}

#[test]
fn longest_dimension_equals_brute_force_on_polydisperse_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    for trial in 0..12 {
        let positions: Vec<Vec3> = if trial % 2 == 0 {
            tunable_aggregate(300, &t, &mut rng).unwrap()
        } else {
            (0..400)
                .map(|_| Vec3::new(rng.random(), rng.random(), rng.random()) * 20.0)
                .collect()
        };
        let radii: Vec<f64> = positions
            .iter()
            .map(|_| 0.2 + 3.0 * rng.random::<f64>())
            .collect();
        let mut brute = 0.0f64;
        for i in 0..positions.len() {
            for j in i..positions.len() {
                brute = brute.max((positions[i] - positions[j]).norm() + radii[i] + radii[j]);
            }
        }
        assert!(
            rel(longest_dimension(&positions, &radii), brute) < 1e-14,
            "trial {trial}"
        );
    }
}

/// Independent check of a generated aggregate: one contact graph, no overlap.
fn assert_touching_without_overlap(p: &[Vec3], r: f64) {
    let n = p.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            x = parent[x];
        }
        x
    }
    for i in 0..n {
        for j in i + 1..n {
            let d = (p[i] - p[j]).norm();
            assert!(d >= 2.0 * r * (1.0 - 1e-9), "overlap {i}-{j}: {d}");
            if d <= 2.0 * r * (1.0 + 1e-9) {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    let r0 = root(&mut parent, 0);
    assert!(
        (0..n).all(|i| root(&mut parent, i) == r0),
        "not one touching aggregate"
    );
}

#[test]
fn tunable_aggregates_touch_exactly_and_never_overlap() {
    for (dim, df, kf) in [
        (Dim::Three, 1.8, 1.3),
        (Dim::Two, 1.45, 1.1),
        (Dim::Three, 2.5, 0.8),
    ] {
        let t = TunableFractal {
            dim,
            fractal_dimension: df,
            prefactor: kf,
            radius: 0.3,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let p = tunable_aggregate(250, &t, &mut rng).unwrap();
        assert_eq!(p.len(), 250);
        if dim == Dim::Two {
            assert!(p.iter().all(|q| q.z == 0.0));
        }
        assert_touching_without_overlap(&p, 0.3);
    }
}

#[test]
fn tunable_generator_is_reproducible_from_its_seed() {
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    let a = tunable_ensemble(3, 20, 60, &t, 5).unwrap();
    let b = tunable_ensemble(3, 20, 60, &t, 5).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, tunable_ensemble(3, 20, 60, &t, 6).unwrap());
}

/// Generates an ensemble, writes it as one particle set (aggregates apart, found from contacts)
/// and fits it: (D_f, k_f, per-aggregate correlation-integral estimates for N >= 200). These
/// per-aggregate checks pin the correlation integral's behaviour on this project's own
/// generator (a regression); the reported `fractal_dimension` is checked against independent
/// generators in tests/fractal_dimension.rs.
fn ensemble_recovery(
    t: &TunableFractal,
    count: usize,
    n_min: usize,
    n_max: usize,
    seed: u64,
) -> (f64, f64, Vec<f64>) {
    let aggs = tunable_ensemble(count, n_min, n_max, t, seed).unwrap();
    let set = arrange_apart(t.dim, &aggs, t.radius, false);
    let found = analyse(&set);
    assert_eq!(
        found.len(),
        count,
        "aggregates must be found from contacts, none merged"
    );
    let sizes: Vec<usize> = found.iter().map(|f| f.1.n_particles).collect();
    let rg: Vec<f64> = found.iter().map(|f| f.1.radius_of_gyration).collect();
    let fit = fit_mass_radius(&sizes, &rg, t.radius, 10).unwrap();
    let per: Vec<f64> = found
        .iter()
        .filter(|f| f.1.n_particles >= 200)
        .map(|f| f.1.fractal_dimension_correlation_integral.unwrap())
        .collect();
    (fit.fractal_dimension, fit.prefactor, per)
}

#[test]
fn ensemble_fit_recovers_prescribed_3d_fractal_dimension_and_prefactor() {
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    let (d, k, _) = ensemble_recovery(&t, 30, 10, 300, 21);
    // The generator keeps N = k_f (R_g/a)^D_f exactly from N = 10 on, so only the analysis
    // (contacts, unwrapping, R_g, fit) can move the result: 0.05 is the requirement.
    assert!((d - 1.8).abs() < 0.05, "D_f = {d}");
    assert!((k - 1.3).abs() < 0.1, "k_f = {k}");
}

#[test]
fn ensemble_fit_recovers_prescribed_2d_fractal_dimension_and_prefactor() {
    let t = TunableFractal {
        dim: Dim::Two,
        fractal_dimension: 1.45,
        prefactor: 1.1,
        radius: 2.0,
    };
    let (d, k, _) = ensemble_recovery(&t, 30, 10, 300, 22);
    assert!((d - 1.45).abs() < 0.05, "D_f = {d}");
    assert!((k - 1.1).abs() < 0.1, "k_f = {k}");
}

/// Per-aggregate estimates against the prescribed D_f for N = 200-400. Measured (30 aggregates
/// per case, another seed): bias +0.044, sd 0.032 in 3D at 1.8; bias -0.069, sd 0.018 in 2D at
/// 1.45. So about 96 % of aggregates fall within 0.1 and the mean of 20 has sd < 0.01: the mean
/// must be within 0.1 (three or more sd of margin beyond the bias), at least 16 of 20 within 0.1
/// (expected 19), and none beyond 0.2 (four sd beyond the bias).
fn assert_per_aggregate_dimension_near(t: &TunableFractal, seed: u64) {
    let df = t.fractal_dimension;
    let (_, _, per) = ensemble_recovery(t, 20, 200, 400, seed);
    assert_eq!(per.len(), 20);
    let mean = per.iter().sum::<f64>() / per.len() as f64;
    assert!(
        (mean - df).abs() < 0.1,
        "mean {mean} vs {df} (all: {per:?})"
    );
    assert!(
        per.iter().filter(|d| (*d - df).abs() < 0.1).count() >= 16,
        "{per:?}"
    );
    assert!(per.iter().all(|d| (d - df).abs() < 0.2), "{per:?}");
}

#[test]
fn per_aggregate_dimension_is_within_a_tenth_of_prescribed_in_3d_for_n_at_least_200() {
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    assert_per_aggregate_dimension_near(&t, 31);
}

#[test]
fn per_aggregate_dimension_is_within_a_tenth_of_prescribed_in_2d_for_n_at_least_200() {
    let t = TunableFractal {
        dim: Dim::Two,
        fractal_dimension: 1.45,
        prefactor: 1.1,
        radius: 1.0,
    };
    assert_per_aggregate_dimension_near(&t, 31);
}

#[test]
fn per_aggregate_dimension_follows_the_prescribed_value_across_the_range() {
    // The estimator must rank aggregates by D_f: 3D 1.8 / 2.2 / 2.5 and 2D 1.3 / 1.7, each mean
    // within 0.1 (measured biases at most 0.07, sd of a mean of 8 about 0.012).
    for (dim, df, kf) in [
        (Dim::Three, 2.2, 1.0),
        (Dim::Three, 2.5, 0.8),
        (Dim::Two, 1.3, 1.2),
        (Dim::Two, 1.7, 1.0),
    ] {
        let t = TunableFractal {
            dim,
            fractal_dimension: df,
            prefactor: kf,
            radius: 1.0,
        };
        let (_, _, per) = ensemble_recovery(&t, 8, 200, 300, 41);
        let mean = per.iter().sum::<f64>() / per.len() as f64;
        assert!(
            (mean - df).abs() < 0.1,
            "{dim:?} {df}: mean {mean} (all: {per:?})"
        );
    }
}

#[test]
fn aggregate_straddling_periodic_boundaries_keeps_its_structure() {
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = tunable_aggregate(300, &t, &mut rng).unwrap();
    let (agg0, s0) = one_aggregate(Dim::Three, p.clone(), 1.0);
    let l = 200.0;
    let sim_box = SimBox {
        lo: Vec3::zeros(),
        hi: Vec3::new(l, l, l),
        periodic: [true, true, true],
    };
    // Put the centre of mass on a box corner, so the aggregate is cut along all three axes.
    let cm = p.iter().fold(Vec3::zeros(), |s, q| s + q) / p.len() as f64;
    let wrapped: Vec<Vec3> = p.iter().map(|q| sim_box.wrap(&(q - cm))).collect();
    let crossing = wrapped.iter().filter(|q| q.x > l / 2.0).count();
    assert!(
        crossing > 0 && crossing < p.len(),
        "the aggregate must straddle the boundary"
    );
    let mut set = single(Dim::Three, wrapped, 1.0);
    set.sim_box = Some(sim_box);
    let all = analyse(&set);
    assert_eq!(all.len(), 1, "one aggregate across the boundary");
    let (agg, s) = &all[0];
    assert_eq!(agg.contacts.len(), agg0.contacts.len());
    assert!(rel(s.radius_of_gyration, s0.radius_of_gyration) < 1e-9);
    assert!(rel(s.longest_dimension, s0.longest_dimension) < 1e-9);
    assert!(rel(s.fractal_dimension.unwrap(), s0.fractal_dimension.unwrap()) < 1e-9);
    // Without the box the pieces fall apart.
    let mut open = set.clone();
    open.sim_box = None;
    assert!(analyse(&open).len() > 1);
}

#[test]
fn file_labels_define_aggregates_even_when_they_touch() {
    let mut set = single(Dim::Two, straight_chain(6, 1.0), 1.0);
    set.labels = Some(vec![4, 4, 4, 9, 9, 9]);
    let all = analyse(&set);
    assert_eq!(all.len(), 2);
    assert_eq!(all[0].0.label, 4);
    assert_eq!(all[1].0.label, 9);
    assert_eq!(
        all[0].0.contacts.len(),
        2,
        "the contact between labels is not kept"
    );
    assert!(rel(all[1].1.longest_dimension, 6.0) < 1e-12);
}

#[test]
fn contact_tolerance_decides_whether_a_small_gap_joins_particles() {
    // Gap 5e-4 r: joined at the default 1e-3, separate at 1e-4.
    let set = single(
        Dim::Three,
        vec![Vec3::zeros(), Vec3::new(2.0005, 0.0, 0.0)],
        1.0,
    );
    assert_eq!(find_aggregates(&set, 1e-3).unwrap().len(), 1);
    assert_eq!(find_aggregates(&set, 1e-4).unwrap().len(), 2);
    assert!(find_aggregates(&set, -1.0).is_err());
}

#[test]
fn per_aggregate_estimator_needs_thirty_particles() {
    let p = vicsek(Dim::Two, 2, 1.0);
    assert_eq!(
        correlation_dimension(Dim::Two, &p, &vec![1.0; p.len()]),
        None
    );
}

#[test]
fn analyze_writes_interface_columns_and_a_summary_with_the_fit() {
    let dir = tempfile::tempdir().unwrap();
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    let aggs = tunable_ensemble(12, 10, 80, &t, 9).unwrap();
    let set = arrange_apart(Dim::Three, &aggs, 1.0, false);
    let input = dir.path().join("particles.csv");
    let mut text = String::from("id,x,y,z,r\n");
    for (i, p) in set.positions.iter().enumerate() {
        text.push_str(&format!("{i},{:.17e},{:.17e},{:.17e},1\n", p.x, p.y, p.z));
    }
    std::fs::write(&input, text).unwrap();
    let out = dir.path().join("agg.csv");
    let status = Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .args([
            "analyze",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let table = std::fs::read_to_string(&out).unwrap();
    let mut lines = table.lines();
    assert_eq!(
        lines.next().unwrap(),
        "aggregate,n_particles,radius_of_gyration,equivalent_diameter,longest_dimension,coordination_number,\
         fractal_dimension,total_surface,external_surface,closed_pore_surface,inaccessible_surface,n_closed_pores,\
         radius_of_gyration_with_primaries,fractal_prefactor,fractal_dimension_correlation_integral,\
         fractal_dimension_mass_radius,fractal_dimension_gyration,fractal_dimension_even_cuts"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 12);
    let sizes: Vec<usize> = aggs.iter().map(|a| a.len()).collect();
    for row in &rows {
        let n: usize = row[1].parse().unwrap();
        assert!(sizes.contains(&n));
        // Surface columns are filled: total = external + closed-pore + inaccessible.
        let surface: Vec<f64> = row[7..11].iter().map(|c| c.parse().unwrap()).collect();
        assert!(surface.iter().all(|v| v.is_finite() && *v >= -1e-9 * surface[0]));
        assert!((surface[0] - surface[1] - surface[2] - surface[3]).abs() < 1e-9 * surface[0]);
        let _pores: usize = row[11].parse().unwrap();
        assert_eq!(
            row[6].is_empty(),
            n < 30,
            "fractal_dimension empty exactly below 30 particles"
        );
        assert!(!table.contains("NaN"));
    }
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("agg.summary.json")).unwrap(),
    )
    .unwrap();
    let d = summary["ensemble_fit"]["fractal_dimension"]
        .as_f64()
        .unwrap();
    assert!((d - 1.8).abs() < 0.05, "summary D_f {d}");
    assert!(
        summary["ensemble_fit"]["fractal_dimension_se"]
            .as_f64()
            .unwrap()
            >= 0.0
    );
    assert_eq!(summary["n_aggregates"], 12);
}

#[test]
fn aggregate_table_leaves_undefined_cells_empty_and_fails_without_partial_file() {
    use flocdem::analysis::measured::AggregateRow;
    use flocdem::io::aggregate_table::{COLUMNS, write_aggregate_table};
    let dir = tempfile::tempdir().unwrap();
    let (_, s) = one_aggregate(Dim::Two, straight_chain(3, 1.0), 1.0);
    let mut row = AggregateRow::from_structure(5, s);
    row.structure.radius_of_gyration_with_primaries = f64::NAN; // must never reach the file
    let path = dir.path().join("t.csv");
    write_aggregate_table(&path, &[row]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], COLUMNS.join(","));
    let cells: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(cells.len(), COLUMNS.len());
    assert_eq!(cells[0], "5");
    assert_eq!(cells[1], "3");
    assert_eq!(cells[6], "", "no D_f below 30 particles");
    assert_eq!(
        cells[12], "",
        "a non-finite value is an empty cell, not NaN"
    );
    // Only the finished file appears in the folder: no temporary left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let missing = dir.path().join("no/such/dir/t.csv");
    let err = write_aggregate_table(&missing, &[]).unwrap_err();
    assert_eq!(err.exit_code(), 1);
    assert!(!missing.exists());
}

#[test]
fn ring_of_touching_particles_has_n_contacts_and_its_circle_as_gyration() {
    for n in [3usize, 6, 40] {
        let r = 0.5;
        let (agg, s) = one_aggregate(Dim::Two, ring(n, r), r);
        assert_eq!(agg.contacts.len(), n);
        assert!(rel(s.coordination_number, 2.0) < 1e-14);
        // Every centre on the circle of radius r / sin(pi/n) about the centre of mass.
        let big = r / (std::f64::consts::PI / n as f64).sin();
        assert!(rel(s.radius_of_gyration, big) < 1e-12);
    }
}

#[test]
fn tunable_aggregates_obey_the_prescribed_mass_radius_relation_at_every_size_from_ten() {
    // Each prefix of a grown aggregate is the aggregate at that stage of growth.
    for (dim, df, kf) in [(Dim::Three, 1.8, 1.3), (Dim::Two, 1.45, 1.1)] {
        let a = 0.5;
        let t = TunableFractal {
            dim,
            fractal_dimension: df,
            prefactor: kf,
            radius: a,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let p = tunable_aggregate(120, &t, &mut rng).unwrap();
        for n in 10..=120 {
            let q = &p[..n];
            let cm = q.iter().fold(Vec3::zeros(), |s, x| s + x) / n as f64;
            let rg = (q.iter().map(|x| (x - cm).norm_squared()).sum::<f64>() / n as f64).sqrt();
            let prescribed = a * (n as f64 / kf).powf(1.0 / df);
            assert!(
                rel(rg, prescribed) < 1e-9,
                "{dim:?} N = {n}: R_g {rg} vs {prescribed}"
            );
        }
    }
}

#[test]
fn tunable_cluster_aggregates_touch_without_overlap_and_obey_the_relation() {
    use common::generator::tunable_cluster_aggregate;
    for (dim, df, kf) in [(Dim::Three, 1.8, 1.3), (Dim::Two, 1.45, 1.1)] {
        let a = 0.4;
        let t = TunableFractal {
            dim,
            fractal_dimension: df,
            prefactor: kf,
            radius: a,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for n in [13usize, 100, 250] {
            let p = tunable_cluster_aggregate(n, &t, &mut rng).unwrap();
            assert_eq!(p.len(), n);
            assert_touching_without_overlap(&p, a);
            let cm = p.iter().fold(Vec3::zeros(), |s, x| s + x) / n as f64;
            let rg = (p.iter().map(|x| (x - cm).norm_squared()).sum::<f64>() / n as f64).sqrt();
            let prescribed = a * (n as f64 / kf).powf(1.0 / df);
            assert!(
                rel(rg, prescribed) < 1e-9,
                "{dim:?} N = {n}: R_g {rg} vs {prescribed}"
            );
        }
    }
}

#[test]
fn ensemble_of_cluster_cluster_aggregates_recovers_prescribed_dimension() {
    use common::generator::tunable_cluster_aggregate;
    let t = TunableFractal {
        dim: Dim::Three,
        fractal_dimension: 1.8,
        prefactor: 1.3,
        radius: 1.0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let aggs: Vec<Vec<Vec3>> = [20usize, 35, 60, 100, 150, 220, 300]
        .iter()
        .map(|&n| tunable_cluster_aggregate(n, &t, &mut rng).unwrap())
        .collect();
    let set = arrange_apart(Dim::Three, &aggs, 1.0, false);
    let found = analyse(&set);
    assert_eq!(found.len(), aggs.len());
    let sizes: Vec<usize> = found.iter().map(|f| f.1.n_particles).collect();
    let rg: Vec<f64> = found.iter().map(|f| f.1.radius_of_gyration).collect();
    let fit = fit_mass_radius(&sizes, &rg, 1.0, 10).unwrap();
    // Exact by construction at every size, so the analysis alone could move it: 0.05 required.
    assert!((fit.fractal_dimension - 1.8).abs() < 0.05, "{fit:?}");
}
