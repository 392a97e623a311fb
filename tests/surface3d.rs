//! The exact 3D Go-chess surface (Gauss-Bonnet patches, cavities from boundary connectivity)
//! against closed forms and against independent numerical quadrature done in the test.

mod common;

use flocdem::analysis::surface::sphere3d::surface_3d;
use std::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

/// Independent quadrature of a sphere's exposed area: midpoint rule in (cos theta, phi) on
/// an `n x 2n` grid (equal-area cells), a cell counted when its centre lies outside every
/// other ball. `keep` filters cells by direction. Error ~ boundary length x cell size.
fn quadrature(centres: &[[f64; 3]], radii: &[f64], i: usize, n: usize, keep: impl Fn([f64; 3]) -> bool) -> f64 {
    let r = radii[i];
    let c = centres[i];
    let cell = 4.0 * PI * r * r / (2 * n * n) as f64;
    let mut area = 0.0;
    for a in 0..n {
        let z = -1.0 + (2.0 * a as f64 + 1.0) / n as f64;
        let s = (1.0 - z * z).sqrt();
        for b in 0..2 * n {
            let phi = PI * (b as f64 + 0.5) / n as f64;
            let u = [s * phi.cos(), s * phi.sin(), z];
            let p = [c[0] + r * u[0], c[1] + r * u[1], c[2] + r * u[2]];
            let covered = centres.iter().zip(radii).enumerate().any(|(j, (cj, rj))| {
                j != i && (p[0] - cj[0]).powi(2) + (p[1] - cj[1]).powi(2) + (p[2] - cj[2]).powi(2) < rj * rj
            });
            if !covered && keep(u) {
                area += cell;
            }
        }
    }
    area
}

#[test]
fn single_sphere_is_all_external() {
    for rp in [0.0, 0.4, 3.0] {
        let s = surface_3d(&[[1.0, -2.0, 5.0]], &[1.3], rp);
        let a = 4.0 * PI * 1.3 * 1.3;
        assert!(close(s.total_area, a, 1e-13) && close(s.external_area, a, 1e-13));
        assert_eq!(s.n_cavities(), 0);
    }
}

#[test]
fn chain_of_touching_spheres_loses_one_cap_per_contact() {
    let r = 0.8;
    let n = 12;
    let centres: Vec<[f64; 3]> = (0..n).map(|i| [0.3, 2.0 * r * i as f64, -1.0]).collect();
    let radii = vec![r; n];
    for rp in [0.0, 0.2, 0.8, 2.5] {
        let s = surface_3d(&centres, &radii, rp);
        // Expanded radius R, neighbours 2r apart: cap with cos theta = r / R, area
        // 2 pi R^2 (1 - cos theta); caps from farther spheres lie inside the nearest one's.
        let big_r = r + rp;
        let cap = 2.0 * PI * big_r * big_r * (1.0 - r / big_r);
        let sphere = 4.0 * PI * big_r * big_r;
        let expanded = 2.0 * (sphere - cap) + (n - 2) as f64 * (sphere - 2.0 * cap);
        let expected = expanded * (r / big_r).powi(2);
        assert!(close(s.external_area, expected, 1e-11), "rp {rp}: {} vs {expected}", s.external_area);
        assert!(close(s.total_area, n as f64 * 4.0 * PI * r * r, 1e-11));
        assert_eq!(s.n_cavities(), 0);
    }
}

/// Six unit spheres at +-a on the axes: an octahedral shell. Neighbours are a sqrt 2 apart;
/// a triangular gate closes for expanded radius R > a sqrt(2/3); the centre holds a probe
/// while R < a.
fn octahedron(a: f64) -> Vec<[f64; 3]> {
    vec![[a, 0.0, 0.0], [-a, 0.0, 0.0], [0.0, a, 0.0], [0.0, -a, 0.0], [0.0, 0.0, a], [0.0, 0.0, -a]]
}

#[test]
fn octahedral_shell_encloses_a_cavity_whose_wall_is_not_external() {
    let a = 3.0;
    let centres = octahedron(a);
    let radii = vec![1.0; 6];
    let rp = 1.5; // R = 2.5: gate circumradius 2.449 < R < 3
    let s = surface_3d(&centres, &radii, rp);
    assert_eq!(s.n_cavities(), 1);
    // Quadrature on the expanded spheres: the ring of four overlapping caps covers the 45
    // degree cone about the direction to the centre, so exposed cells inside that cone face the
    // cavity and the rest the bulk.
    let expanded = vec![1.0 + rp; 6];
    let scale = (1.0 / (1.0 + rp)).powi(2);
    let inward = |u: [f64; 3]| -u[0] > (PI / 4.0).cos();
    let inner = 6.0 * scale * quadrature(&centres, &expanded, 0, 600, inward);
    let outer = 6.0 * scale * quadrature(&centres, &expanded, 0, 600, |u| !inward(u));
    // Cell size 2/600 of the radius times the boundary length: relative error below 5e-3.
    assert!(close(s.cavity_area, inner, 5e-3), "cavity {} vs {inner}", s.cavity_area);
    assert!(close(s.external_area, outer, 5e-3), "external {} vs {outer}", s.external_area);
    let sum = s.external_area + s.cavity_area + s.inaccessible_area;
    assert!(close(sum, s.total_area, 1e-12));
}

#[test]
fn narrow_gate_is_passable_just_below_the_closing_probe_and_sealed_just_above() {
    let a = 3.0;
    let centres = octahedron(a);
    let radii = vec![1.0; 6];
    let closing = a * (2.0f64 / 3.0).sqrt() - 1.0; // probe radius at which the gates close
    for eps in [1e-2, 1e-4, 1e-6] {
        let open = surface_3d(&centres, &radii, closing * (1.0 - eps));
        assert_eq!(open.n_cavities(), 0, "gate open at eps {eps}");
        let sealed = surface_3d(&centres, &radii, closing * (1.0 + eps));
        assert_eq!(sealed.n_cavities(), 1, "gate sealed at eps {eps}");
    }
    // Once the probe no longer fits at the centre (R >= a) the cavity is gone.
    let s = surface_3d(&centres, &radii, a - 1.0 + 0.05);
    assert_eq!(s.n_cavities(), 0);
}

/// Unit spheres on a Fibonacci shell of radius `shell`.
fn fibonacci_shell(count: usize, shell: f64) -> Vec<[f64; 3]> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..count).map(|k| {
        let z = 1.0 - (2 * k + 1) as f64 / count as f64;
        let rho = (1.0 - z * z).sqrt();
        let phi = golden * k as f64;
        [shell * rho * phi.cos(), shell * rho * phi.sin(), shell * z]
    }).collect()
}

#[test]
fn hollow_shell_holds_a_cavity_and_a_shell_with_a_hole_does_not() {
    let centres = fibonacci_shell(80, 4.5);
    let radii = vec![1.0; centres.len()];
    let rp = 0.6;
    let closed = surface_3d(&centres, &radii, rp);
    assert_eq!(closed.n_cavities(), 1);
    assert!(closed.cavity_area > 0.2 * closed.external_area);
    // Cut a cap of the shell away (every sphere with z > 3): a hole far wider than the probe.
    let holed: Vec<[f64; 3]> = centres.iter().copied().filter(|c| c[2] < 3.0).collect();
    let open = surface_3d(&holed, &vec![1.0; holed.len()], rp);
    assert_eq!(open.n_cavities(), 0);
    assert_eq!(open.cavity_area, 0.0);
    // The inner wall becomes external: more external area despite fewer spheres.
    assert!(open.external_area > closed.external_area);
}

/// A deterministic random cluster: each sphere touches or overlaps an earlier one.
fn cluster(n: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut centres = vec![[0.0, 0.0, 0.0]];
    let mut radii = vec![1.0];
    while centres.len() < n {
        let parent = (next() * centres.len() as f64) as usize;
        let r = 0.6 + 0.8 * next();
        let z = 2.0 * next() - 1.0;
        let phi = 2.0 * PI * next();
        let s = (1.0 - z * z).sqrt();
        let d = (radii[parent] + r) * (0.8 + 0.2 * next());
        let p = centres[parent];
        centres.push([p[0] + d * s * phi.cos(), p[1] + d * s * phi.sin(), p[2] + d * z]);
        radii.push(r);
    }
    (centres, radii)
}

#[test]
fn exact_areas_match_converging_quadrature_on_random_clusters() {
    for seed in [1, 2, 3] {
        let (centres, radii) = cluster(15, seed);
        let s = surface_3d(&centres, &radii, 0.0);
        let mut errors = Vec::new();
        for n in [100, 200, 400] {
            let q: f64 = (0..centres.len()).map(|i| quadrature(&centres, &radii, i, n, |_| true)).sum();
            errors.push((q - s.total_area).abs() / s.total_area);
        }
        // Cell counting errs by at most the boundary cells, first order in the cell size
        // (~ perimeter x 2/n relative to area, 0.2/n with margin); it fluctuates below that.
        for (k, n) in [100.0, 200.0, 400.0].iter().enumerate() {
            assert!(errors[k] < 0.2 / n, "seed {seed}: {errors:?}");
        }
        // The reported round-off bound is far below the quadrature's own error.
        assert!(s.error_estimate < 1e-6 * s.total_area);
        // With a probe, exposed area of the expanded spheres by quadrature.
        let rp = 0.3;
        let e = surface_3d(&centres, &radii, rp);
        let expanded: Vec<f64> = radii.iter().map(|r| r + rp).collect();
        let q: f64 = (0..centres.len()).map(|i| quadrature(&centres, &expanded, i, 300, |_| true) * (radii[i] / expanded[i]).powi(2)).sum();
        let exposed = e.external_area + e.cavity_area;
        assert!(close(exposed, q, 3e-3), "seed {seed}: {exposed} vs {q}");
        assert!(e.inaccessible_area >= 0.0);
    }
}

#[test]
fn result_is_invariant_under_rotation_and_translation() {
    let (centres, radii) = cluster(40, 7);
    let a = surface_3d(&centres, &radii, 0.5);
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let moved: Vec<[f64; 3]> = centres.iter().map(|p| [c * p[0] - s * p[2] + 100.0, p[1] - 50.0, s * p[0] + c * p[2] + 7.0]).collect();
    let b = surface_3d(&moved, &radii, 0.5);
    assert!(close(a.external_area, b.external_area, 1e-9), "{} vs {}", a.external_area, b.external_area);
    assert!(close(a.total_area, b.total_area, 1e-9));
    assert_eq!(a.n_cavities(), b.n_cavities());
}

#[test]
fn degenerate_spheres_give_finite_results() {
    // Identical and nested spheres.
    let s = surface_3d(&[[0.0; 3], [0.0; 3], [0.1, 0.0, 0.0]], &[1.0, 1.0, 0.5], 0.2);
    assert!(close(s.total_area, 4.0 * PI, 1e-13));
    // Touching at a point: no area lost at rp = 0.
    let s = surface_3d(&[[0.0; 3], [2.0, 0.0, 0.0]], &[1.0, 1.0], 0.0);
    assert!(close(s.total_area, 8.0 * PI, 1e-13));
    // Four spheres through one point.
    let c = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
    let s = surface_3d(&c, &[1.0; 4], 0.0);
    assert!(s.total_area.is_finite() && s.total_area > 0.0);
    // Empty.
    let s = surface_3d(&[], &[], 1.0);
    assert_eq!(s.total_area, 0.0);
}

#[test]
fn fcc_ball_octahedral_holes_are_cavities_only_while_gates_are_shut_and_the_probe_fits() {
    use common::generator::fcc_ball;
    let positions = fcc_ball(5.5, 1.0);
    let centres: Vec<[f64; 3]> = positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let radii = vec![1.0; centres.len()];
    // Octahedral holes sit at FCC sites shifted by half a cubic edge c/2 = sqrt 2 along x; a
    // hole is enclosed when all six spheres at +-c/2 along the axes exist. Hole radius
    // sqrt 2 - 1 = 0.414; the triangular gates to the neighbouring tetrahedral holes (radius
    // 0.225) shut for probes above 2/sqrt 3 - 1 = 0.155.
    let half = 2f64.sqrt();
    let present = |p: [f64; 3]| centres.iter().any(|c| (0..3).all(|k| (c[k] - p[k]).abs() < 1e-9));
    let enclosed = centres
        .iter()
        .map(|c| [c[0] + half, c[1], c[2]])
        .filter(|h| {
            (0..3).all(|k| [-half, half].iter().all(|&s| {
                let mut n = *h;
                n[k] += s;
                present(n)
            }))
        })
        .count();
    assert!(enclosed > 5, "test ball too small: {enclosed}");
    let s = surface_3d(&centres, &radii, 0.3);
    assert_eq!(s.n_cavities(), enclosed);
    // Every cavity has the same wall: six spherical patches.
    let first = s.cavity_areas[0];
    assert!(s.cavity_areas.iter().all(|a| close(*a, first, 1e-9)), "{:?}", s.cavity_areas);
    for rp in [0.1, 0.45] {
        assert_eq!(surface_3d(&centres, &radii, rp).n_cavities(), 0, "rp {rp}");
    }
}

#[test]
fn overlapping_pair_loses_its_lens_caps_at_zero_probe() {
    // DEM contacts overlap slightly: each sphere loses a cap of height r - d/2.
    let (r, d) = (1.0, 1.97);
    let s = surface_3d(&[[0.0; 3], [d, 0.0, 0.0]], &[r, r], 0.0);
    let expected = 2.0 * 2.0 * PI * r * r * (1.0 + d / (2.0 * r));
    assert!(close(s.total_area, expected, 1e-13));
    assert!(close(s.external_area, expected, 1e-13));
}

#[test]
fn analyze_columns_match_the_direct_computation() {
    use flocdem::analysis::aggregates::{DEFAULT_CONTACT_TOLERANCE, find_aggregates};
    use flocdem::analysis::surface::{surface_columns, surface_of_aggregate};
    use flocdem::geom::{Dim, Vec3};
    use flocdem::snapshot::ParticleSet;
    let centres = octahedron(3.0);
    // Two aggregates: the octahedral shell (its spheres 3 sqrt 2 apart do not touch, so each
    // is its own aggregate without a label) -- give labels instead.
    let mut positions: Vec<Vec3> = centres.iter().map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    positions.push(Vec3::new(50.0, 0.0, 0.0));
    let n = positions.len();
    let set = ParticleSet {
        dim: Dim::Three,
        ids: (0..n as u64).collect(),
        positions,
        radii: vec![1.0; n],
        species: vec![0; n],
        labels: Some(vec![0, 0, 0, 0, 0, 0, 1]),
        sim_box: None,
    };
    let aggregates = find_aggregates(&set, DEFAULT_CONTACT_TOLERANCE).unwrap();
    assert_eq!(aggregates.len(), 2);
    let shell = aggregates.iter().find(|a| a.len() == 6).unwrap();
    let direct = surface_3d(&centres, &[1.0; 6], 1.5);
    let via = surface_of_aggregate(Dim::Three, shell, 1.5);
    assert!(close(via.external_surface, direct.external_area, 1e-12));
    let columns = surface_columns(Dim::Three, shell, 1.5);
    assert_eq!(columns.n_closed_pores, Some(1));
    assert!(close(columns.closed_pore_surface.unwrap(), direct.cavity_area, 1e-12));
}
