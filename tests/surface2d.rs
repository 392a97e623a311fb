//! The exact 2D Go-chess trace against closed forms (gochess.md "Cases with known answers")
//! and against the exact reference values in tests/data/surface2d/reference.csv.

use flocdem::analysis::surface::trace2d::{Surface2d, surface_2d};
use std::f64::consts::{PI, TAU};
use std::path::Path;

fn read_circles(path: &Path) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (x, y, r) = (col("x"), col("y"), col("r"));
    let mut centres = Vec::new();
    let mut radii = Vec::new();
    for rec in reader.records() {
        let rec = rec.unwrap();
        centres.push([rec[x].parse().unwrap(), rec[y].parse().unwrap()]);
        radii.push(rec[r].parse().unwrap());
    }
    (centres, radii)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1.0)
}

fn assert_balance(s: &Surface2d) {
    let sum = s.external_perimeter + s.closed_pore_perimeter + s.inaccessible_perimeter;
    assert!(close(sum, s.total_perimeter, 1e-12), "total {} != sum {}", s.total_perimeter, sum);
    assert!(s.inaccessible_perimeter >= 0.0);
}

#[test]
fn reference_aggregates_match_exact_values_at_every_probe_radius() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surface2d");
    let mut reader = csv::Reader::from_path(dir.join("reference.csv")).unwrap();
    let mut rows = 0;
    for rec in reader.records() {
        let rec = rec.unwrap();
        let (file, rp): (&str, f64) = (&rec[0], rec[1].parse().unwrap());
        let total: f64 = rec[3].parse().unwrap();
        let external: f64 = rec[4].parse().unwrap();
        let closed: f64 = rec[5].parse().unwrap();
        let n_pores: usize = rec[6].parse().unwrap();
        let mut pores: Vec<f64> = rec[7].split(';').filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
        pores.sort_by(|a, b| b.total_cmp(a));
        let (centres, radii) = read_circles(&dir.join(file));
        let s = surface_2d(&centres, &radii, rp);
        // The reference values are exact arc computations: 1e-9 relative leaves room for
        // round-off only.
        assert!(close(s.total_perimeter, total, 1e-9), "{file} rp={rp}: total {} vs {total}", s.total_perimeter);
        assert_balance(&s);
        if rp > 0.0 {
            // At rp = 0 only the total is defined by the reference (degenerate tangency).
            assert!(close(s.external_perimeter, external, 1e-9), "{file} rp={rp}: external {} vs {external}", s.external_perimeter);
            assert!(close(s.closed_pore_perimeter, closed, 1e-9), "{file} rp={rp}: closed {} vs {closed}", s.closed_pore_perimeter);
            assert_eq!(s.n_closed_pores(), n_pores, "{file} rp={rp}: pore count");
            for (a, b) in s.pore_areas.iter().zip(&pores) {
                // Pore areas are given to 10 significant digits.
                assert!((a - b).abs() <= 1e-9 * b.abs() + 1e-12, "{file} rp={rp}: pore area {a} vs {b}");
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 80);
}

#[test]
fn one_particle_has_its_whole_perimeter_external() {
    for rp in [0.0, 0.3, 5.0] {
        let s = surface_2d(&[[3.0, -2.0]], &[1.5], rp);
        assert!(close(s.total_perimeter, TAU * 1.5, 1e-14));
        assert!(close(s.external_perimeter, TAU * 1.5, 1e-14));
        assert_eq!(s.n_closed_pores(), 0);
        // Envelope of a lone particle is the particle itself.
        assert!(close(s.envelope_area, PI * 1.5 * 1.5, 1e-13));
    }
}

#[test]
fn two_touching_circles_lose_the_overlap_arcs() {
    let r = 0.7;
    for rp in [0.0, 0.01, 0.35, 0.7, 3.0] {
        let s = surface_2d(&[[0.0, 0.0], [2.0 * r, 0.0]], &[r, r], rp);
        let t = (r / (r + rp)).acos();
        let expected = 2.0 * (TAU - 2.0 * t) * r;
        assert!(close(s.external_perimeter, expected, 1e-12), "rp {rp}: {} vs {expected}", s.external_perimeter);
        assert!(close(s.total_perimeter, 2.0 * TAU * r, 1e-12));
        assert_eq!(s.n_closed_pores(), 0);
        assert_balance(&s);
        for p in &s.per_particle_external {
            assert!(close(*p, expected / 2.0, 1e-12));
        }
    }
}

#[test]
fn straight_chain_has_no_closed_pore_at_any_probe() {
    let n = 30;
    let centres: Vec<[f64; 2]> = (0..n).map(|i| [2.0 * i as f64, 0.0]).collect();
    let radii = vec![1.0; n];
    for k in 0..=40 {
        let rp = 0.05 * k as f64;
        let s = surface_2d(&centres, &radii, rp);
        assert_eq!(s.n_closed_pores(), 0, "rp {rp}");
        assert!(s.closed_pore_perimeter == 0.0);
        // End particles keep 2 pi - 2t, inner ones 2 pi - 4t (t as for a touching pair).
        let t = (1.0 / (1.0 + rp)).acos();
        let expected = 2.0 * (TAU - 2.0 * t) + (n - 2) as f64 * (TAU - 4.0 * t);
        assert!(close(s.external_perimeter, expected, 1e-11), "rp {rp}: {} vs {expected}", s.external_perimeter);
        assert!(s.external_perimeter.is_finite() && s.envelope_area.is_finite());
    }
}

/// Ring of n touching unit circles: centres on a circle of radius rho = 1/sin(pi/n).
fn ring(n: usize) -> Vec<[f64; 2]> {
    let rho = 1.0 / (PI / n as f64).sin();
    (0..n).map(|k| {
        let a = TAU * k as f64 / n as f64;
        [rho * a.cos(), rho * a.sin()]
    }).collect()
}

#[test]
fn ring_encloses_a_pore_that_closes_when_the_probe_no_longer_fits() {
    let n = 12;
    let centres = ring(n);
    let radii = vec![1.0; n];
    let rho = 1.0 / (PI / n as f64).sin();
    // The probe fits in the hole while rho > 1 + rp, i.e. rp < rho - 1.
    let threshold = rho - 1.0;
    for rp in [0.01, 0.5, threshold - 1e-6] {
        let s = surface_2d(&centres, &radii, rp);
        assert_eq!(s.n_closed_pores(), 1, "rp {rp}");
        // The pore's wall: each particle's inner arc between its two neighbours' covers,
        // 2 pi - 2 pi/... : by symmetry the inner free angle is (pi - 2 pi / n) ... computed from
        // the trace of a single particle: free angle towards the centre = pi - 2 t' with the
        // half-angle t of a touching pair and the inner/outer split at the ring's radial line.
        let t = (1.0 / (1.0 + rp)).acos();
        let inner_half = PI / 2.0 - PI / n as f64; // angle between the radial line and a neighbour
        let inner_free = 2.0 * (inner_half - t).max(0.0);
        assert!(close(s.closed_pore_perimeter, n as f64 * inner_free, 1e-9), "rp {rp}: {} vs {}", s.closed_pore_perimeter, n as f64 * inner_free);
        assert_balance(&s);
    }
    for rp in [threshold + 1e-6, threshold + 0.5, 6.0] {
        let s = surface_2d(&centres, &radii, rp);
        assert_eq!(s.n_closed_pores(), 0, "rp {rp}");
        assert_eq!(s.closed_pore_perimeter, 0.0);
        assert_balance(&s);
    }
}

/// Hexagonal patch of unit circles: all lattice points within `rings` steps of the origin.
fn hex_patch(rings: i32) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for q in -rings..=rings {
        for s in -rings..=rings {
            let t = -q - s;
            if t.abs() <= rings {
                out.push([2.0 * q as f64 + s as f64, 3f64.sqrt() * s as f64]);
            }
        }
    }
    out
}

#[test]
fn hexagonal_patch_keeps_only_its_outer_rim_external_for_large_probes() {
    let centres = hex_patch(3);
    let radii = vec![1.0; centres.len()];
    // A triangular gap admits a probe while 1 + rp < 2/sqrt(3) (its circumradius): rp < 0.1547.
    let gap = 2.0 / 3f64.sqrt() - 1.0;
    let below = surface_2d(&centres, &radii, gap - 1e-4);
    assert_eq!(below.n_closed_pores(), 2 * 3 * 3 * 3, "every triangular gap of a 3-ring patch is a pore");
    for rp in [gap + 1e-4, 0.3, 1.0] {
        let s = surface_2d(&centres, &radii, rp);
        assert_eq!(s.n_closed_pores(), 0, "rp {rp}");
        // Outer rim only: the rim particles alone (a hexagonal ring) have the same external
        // boundary, and no inner particle has external arcs.
        let rim: Vec<[f64; 2]> = centres.iter().copied().filter(|c| (c[0].hypot(c[1])) > 5.0).collect();
        let rim_only = surface_2d(&rim, &vec![1.0; rim.len()], rp);
        assert_eq!(rim.len(), 18);
        assert!(close(s.external_perimeter, rim_only.external_perimeter, 1e-12), "rp {rp}");
        for (c, p) in centres.iter().zip(&s.per_particle_external) {
            if c[0].hypot(c[1]) < 5.0 {
                assert_eq!(*p, 0.0);
            }
        }
        assert_balance(&s);
    }
}

#[test]
fn result_is_invariant_under_rotation_and_translation() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surface2d");
    let (centres, radii) = read_circles(&dir.join("dlca_n100_s1003.csv"));
    for rp in [0.25, 0.6] {
        let a = surface_2d(&centres, &radii, rp);
        let (c, s) = (0.83f64.cos(), 0.83f64.sin());
        let moved: Vec<[f64; 2]> = centres.iter().map(|p| [c * p[0] - s * p[1] + 1234.5, s * p[0] + c * p[1] - 987.25]).collect();
        let b = surface_2d(&moved, &radii, rp);
        assert!(close(a.external_perimeter, b.external_perimeter, 1e-10));
        assert!(close(a.closed_pore_perimeter, b.closed_pore_perimeter, 1e-10));
        assert!(close(a.envelope_area, b.envelope_area, 1e-9));
        assert_eq!(a.n_closed_pores(), b.n_closed_pores());
    }
}

#[test]
fn degenerate_inputs_give_finite_results() {
    // Identical circles count once.
    let s = surface_2d(&[[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], &[1.0, 1.0, 1.0], 0.5);
    assert!(close(s.total_perimeter, TAU, 1e-14) && close(s.external_perimeter, TAU, 1e-14));
    // A circle inside another adds nothing.
    let s = surface_2d(&[[0.0, 0.0], [0.2, 0.1]], &[1.0, 0.3], 0.1);
    assert!(close(s.total_perimeter, TAU, 1e-14));
    // Three circles through one point (centres on a unit circle, radius 1: all pass the origin).
    let c: Vec<[f64; 2]> = (0..3).map(|k| { let a = TAU * k as f64 / 3.0; [a.cos(), a.sin()] }).collect();
    let s = surface_2d(&c, &[1.0; 3], 0.0);
    assert!(s.external_perimeter.is_finite() && s.total_perimeter > 0.0);
    assert_balance(&s);
    // Four circles through one point.
    let c = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    let s = surface_2d(&c, &[1.0; 4], 0.0);
    assert_balance(&s);
    assert_eq!(s.n_closed_pores(), 0);
    // Three mutually touching circles enclose a pore in the r_p -> 0+ limit.
    let c = [[0.0, 0.0], [2.0, 0.0], [1.0, 3f64.sqrt()]];
    let s = surface_2d(&c, &[1.0; 3], 0.0);
    assert_eq!(s.n_closed_pores(), 1);
    assert!(close(s.total_perimeter, 3.0 * TAU, 1e-12));
    // Long chain.
    let c: Vec<[f64; 2]> = (0..5000).map(|i| [2.0 * i as f64, 0.0]).collect();
    let s = surface_2d(&c, &vec![1.0; 5000], 0.3);
    assert_eq!(s.n_closed_pores(), 0);
    // Empty input.
    let s = surface_2d(&[], &[], 1.0);
    assert_eq!(s.total_perimeter, 0.0);
}

#[test]
fn results_are_continuous_in_probe_radius_away_from_topology_changes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surface2d");
    let (centres, radii) = read_circles(&dir.join("bpca_n050_s2002.csv"));
    for k in 0..300 {
        let rp = 0.2 + 0.003 * k as f64;
        let a = surface_2d(&centres, &radii, rp);
        let b = surface_2d(&centres, &radii, rp + 1e-8);
        if a.n_closed_pores() == b.n_closed_pores() {
            // Smooth parts change by O(1e-8); next to a topology change (a channel pinching
            // off) the change is O(sqrt(1e-8)) = 1e-4 times a few. A misclassified cycle
            // would move O(1) of perimeter.
            assert!((a.external_perimeter - b.external_perimeter).abs() < 1e-3, "jump at rp {rp}");
            assert!((a.closed_pore_perimeter - b.closed_pore_perimeter).abs() < 1e-3, "jump at rp {rp}");
        }
    }
}

#[test]
fn disconnected_pieces_each_count_as_external() {
    let s = surface_2d(&[[0.0, 0.0], [10.0, 0.0]], &[1.0, 1.0], 0.5);
    assert!(close(s.external_perimeter, 2.0 * TAU, 1e-14));
    // A lone particle inside a ring's hole: its outer boundary faces the pore.
    let mut c = ring(24);
    c.push([0.0, 0.0]);
    let s = surface_2d(&c, &[1.0; 25], 0.2);
    assert_eq!(s.n_closed_pores(), 1);
    assert!(s.closed_pore_perimeter > TAU, "the inner particle's perimeter is pore surface");
    assert!(close(s.per_particle_external[24], 0.0, 1e-14));
}

fn flocdem(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_flocdem")).args(args).output().unwrap()
}

#[test]
fn surface_command_writes_one_row_per_aggregate_and_a_picture() {
    let dir = tempfile::tempdir().unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surface2d/hand_ring_n024.csv");
    let out = dir.path().join("s.csv");
    let svg = dir.path().join("s.svg");
    let png = dir.path().join("s.png");
    let pp = dir.path().join("pp.csv");
    let o = flocdem(&["surface", data.to_str().unwrap(), "--probe-radius", "0.5", "-o", out.to_str().unwrap(),
        "--svg", svg.to_str().unwrap(), "--png", png.to_str().unwrap(), "--per-particle", pp.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut reader = csv::Reader::from_path(&out).unwrap();
    let headers = reader.headers().unwrap().clone();
    let expected = ["aggregate", "n_particles", "total_surface", "external_surface", "closed_pore_surface", "inaccessible_surface", "n_closed_pores"];
    assert_eq!(headers.iter().take(7).collect::<Vec<_>>(), expected);
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 1);
    let (centres, radii) = read_circles(&data);
    let s = surface_2d(&centres, &radii, 0.5);
    assert_eq!(rows[0][3].parse::<f64>().unwrap(), s.external_perimeter);
    assert_eq!(rows[0][6].parse::<usize>().unwrap(), s.n_closed_pores());
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    assert_eq!(csv::Reader::from_path(&pp).unwrap().records().count(), 24);
}

#[test]
fn surface_command_rejects_bad_flags_with_exit_code_2() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/surface2d/hand_ring_n024.csv");
    let file = data.to_str().unwrap();
    for args in [
        vec!["surface", file, "--probe-radius", "-1"],
        vec!["surface", file, "--slice", "z=0"],
        vec!["surface", file, "--dim", "4"],
    ] {
        let o = flocdem(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.trim().is_empty() && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn slices_and_projections_of_a_3d_chain_are_traced_in_2d() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("chain.csv");
    let mut text = String::from("x,y,z,r\n");
    for i in 0..5 {
        text += &format!("{},0,0,1\n", 2.0 * i as f64);
    }
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("slices.csv");
    let o = flocdem(&["surface", file.to_str().unwrap(), "--probe-radius", "0.2", "--slice", "z=-0.5:0.5:3", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: Vec<csv::StringRecord> = csv::Reader::from_path(&out).unwrap().records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    // The slice at z = 0.5 cuts each sphere in a circle of radius sqrt(1 - 0.25); the circles
    // stay 2 apart, so they do not touch: total perimeter 5 x 2 pi sqrt(0.75).
    assert_eq!(&rows[2][7], "slice z=0.5");
    let total: f64 = rows[2][2].parse().unwrap();
    assert!(close(total, 5.0 * TAU * 0.75f64.sqrt(), 1e-12));
    let o = flocdem(&["surface", file.to_str().unwrap(), "--probe-radius", "0.2", "--project", "z", "-o", out.to_str().unwrap()]);
    assert!(o.status.success());
    let rows: Vec<csv::StringRecord> = csv::Reader::from_path(&out).unwrap().records().map(|r| r.unwrap()).collect();
    assert_eq!(&rows[0][7], "projection z");
    let s = surface_2d(&(0..5).map(|i| [2.0 * i as f64, 0.0]).collect::<Vec<_>>(), &[1.0; 5], 0.2);
    assert!(close(rows[0][3].parse().unwrap(), s.external_perimeter, 1e-14));
}

#[test]
fn envelope_of_two_touching_circles_adds_the_probe_fillets() {
    let r = 1.0;
    for rp in [0.2, 1.0, 3.0] {
        let s = surface_2d(&[[-r, 0.0], [r, 0.0]], &[r, r], rp);
        // Probe touching both at v = (0, h): triangle (c_i, v, c_j) minus the particles'
        // sectors (half-angle a, cos a = r/R) and the probe's sector (pi - 2a).
        let big = r + rp;
        let a = (r / big).acos();
        let h = (big * big - r * r).sqrt();
        let fillet = r * h - r * r * a - 0.5 * rp * rp * (PI - 2.0 * a);
        let expected = 2.0 * PI * r * r + 2.0 * fillet;
        assert!(close(s.envelope_area, expected, 1e-12), "rp {rp}: {} vs {expected}", s.envelope_area);
    }
}

#[test]
fn lattice_holes_at_their_exact_closing_probe_give_consistent_results() {
    // Hexagonal gaps close at rp = 2/sqrt 3 - 1 (three circles through each gap centre);
    // square-lattice holes at rp = sqrt 2 - 1 (four circles through each hole centre). Pores
    // 1e-6 (relative) from closing are resolved; far closer than that they are below the
    // trace's arc-length floor (1e-10 R).
    let hex = hex_patch(3);
    let square: Vec<[f64; 2]> = (0..6).flat_map(|i| (0..6).map(move |j| [2.0 * i as f64, 2.0 * j as f64])).collect();
    for (centres, closing, holes) in [(hex, 2.0 / 3f64.sqrt() - 1.0, 54usize), (square, 2f64.sqrt() - 1.0, 25)] {
        let radii = vec![1.0; centres.len()];
        let below = surface_2d(&centres, &radii, closing * (1.0 - 1e-6));
        assert_eq!(below.n_closed_pores(), holes);
        let above = surface_2d(&centres, &radii, closing * (1.0 + 1e-6));
        assert_eq!(above.n_closed_pores(), 0);
        let at = surface_2d(&centres, &radii, closing);
        assert_balance(&at);
        assert!(at.external_perimeter.is_finite() && at.envelope_area.is_finite());
        // External perimeter does not grow with the probe (coverage only grows), and at the
        // threshold the pores have (almost) no wall left.
        let slack = 1e-12 * at.total_perimeter;
        assert!(below.external_perimeter + slack >= at.external_perimeter);
        assert!(at.external_perimeter + slack >= above.external_perimeter);
        assert!(at.closed_pore_perimeter < 1e-6 && below.closed_pore_perimeter < 1e-2);
    }
}
