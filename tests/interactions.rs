//! Colloidal interactions: chemistry, the pair laws, the DLVO analysis, the time-step rule and the
//! approach references, each against a closed form or an independent computation in the test.

use std::f64::consts::PI;
use std::path::Path;

use flocdem::theory::chemistry::{ZetaTable, debye_length, symmetric_salt_ionic_strength};
use flocdem::constants::*;
use flocdem::theory::approach::*;
use flocdem::theory::dlvo::*;
use flocdem::theory::edl::DoubleLayer;
use flocdem::theory::jkr::{AdhesiveVdw, WorkOfAdhesion};
use flocdem::theory::pair::{PairLaw, effective_radius, force_on_j};
use flocdem::timestep::interaction::*;
use flocdem::theory::vdw::{CONTACT_SEPARATION, VanDerWaals};
use flocdem::scene::KeyError;
use flocdem::scene::chemistry::*;
use flocdem::scene::interactions::*;
use flocdem::geom::Vec3;

const T: f64 = ROOM_TEMPERATURE;
const KT: f64 = BOLTZMANN * ROOM_TEMPERATURE;
const RI: f64 = 0.5e-6;
const RJ: f64 = 0.2e-6;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Central difference of V at h with step 1e-5 h: truncation error ~ (1e-5)^2 h^2 V''' / 6, far
/// below the 1e-6 tolerance for laws varying on the scale h; round-off ~ 1e-16/1e-5 = 1e-11.
fn assert_force_is_minus_energy_gradient(law: &dyn PairLaw, gaps: &[f64], ri: f64, rj: f64) {
    for &h in gaps {
        let d = 1e-5 * h;
        let fd = -(law.energy(h + d, ri, rj) - law.energy(h - d, ri, rj)) / (2.0 * d);
        let f = law.force(h, ri, rj);
        assert!(rel(fd, f) < 1e-6, "gap {h}: -dV/dh = {fd:e}, F = {f:e}");
    }
}

fn water_edl(zeta_i: f64, zeta_j: f64, ionic_strength: f64) -> DoubleLayer {
    let kappa = 1.0 / debye_length(ionic_strength, T, WATER_RELATIVE_PERMITTIVITY);
    DoubleLayer::new(zeta_i, zeta_j, 1, kappa, WATER_RELATIVE_PERMITTIVITY, T)
}

// ---------------------------------------------------------------- chemistry

#[test]
fn debye_length_is_0_304_nm_over_root_ionic_strength_in_water_at_25_c() {
    for (i, expected) in [(1e-3, 9.6e-9), (1e-2, 3.04e-9), (1e-1, 0.96e-9)] {
        let l = debye_length(i, T, WATER_RELATIVE_PERMITTIVITY);
        // 0.304 nm is quoted to 3 digits; eps_r = 78.5 gives 0.3042.
        assert!(rel(l, 0.304e-9 / i.sqrt()) < 2e-3, "I = {i}: {l:e}");
        assert!(rel(l, expected) < 1e-2, "I = {i}: {l:e}");
        // Independently, from the Bjerrum length l_B = e^2/(4 pi eps kT): kappa^2 = 8 pi l_B n, n = 1000 N_A I.
        let l_b = ELEMENTARY_CHARGE.powi(2) / (4.0 * PI * WATER_RELATIVE_PERMITTIVITY * VACUUM_PERMITTIVITY * KT);
        let kappa = (8.0 * PI * l_b * 1000.0 * AVOGADRO * i).sqrt();
        assert!(rel(l, 1.0 / kappa) < 1e-12);
    }
    // A 2:2 salt at concentration c has I = 4c: half the Debye length of a 1:1 salt at c.
    let c = 1e-3;
    assert!(rel(debye_length(symmetric_salt_ionic_strength(c, 2), T, 78.5), 0.5 * debye_length(c, T, 78.5)) < 1e-12);
}

#[test]
fn zeta_interpolates_linearly_between_table_points() {
    let t = ZetaTable::new(&[(2.0, 0.01), (4.0, -0.02), (9.0, -0.04)]).unwrap();
    assert!(rel(t.zeta_at(3.0).unwrap(), -0.005) < 1e-12);
    assert!(rel(t.zeta_at(7.0).unwrap(), -0.02 - 0.02 * 3.0 / 5.0) < 1e-12);
    assert_eq!(t.zeta_at(2.0).unwrap(), 0.01);
    assert_eq!(t.zeta_at(9.0).unwrap(), -0.04);
    assert_eq!(t.zeta_at(4.0).unwrap(), -0.02);
}

#[test]
fn zeta_outside_the_table_is_an_error_not_an_extrapolation() {
    let t = ZetaTable::new(&[(3.0, -0.01), (8.0, -0.03)]).unwrap();
    assert!(t.zeta_at(2.9).unwrap_err().contains("outside"));
    assert!(t.zeta_at(8.1).is_err());
    assert!(t.zeta_at(f64::NAN).is_err());
}

#[test]
fn a_non_increasing_ph_column_is_rejected() {
    assert!(ZetaTable::new(&[(3.0, -0.01), (8.0, -0.03), (7.0, -0.02)]).unwrap_err().contains("strictly increasing"));
    assert!(ZetaTable::new(&[(3.0, -0.01), (3.0, -0.02)]).is_err());
    assert!(ZetaTable::from_csv("pH,zeta_V\n3,-0.01\n2,-0.02\n").is_err());
}

#[test]
fn the_shipped_microbial_table_file_parses_and_matches_the_compiled_copy() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/zeta/microbial_cells.csv")).unwrap();
    assert_eq!(ZetaTable::from_csv(&text).unwrap(), ZetaTable::microbial_cells());
    assert!(text.lines().next().unwrap().starts_with('#'), "the file starts with its provenance comment");
}

// ---------------------------------------------------------------- van der Waals

#[test]
fn vdw_force_is_minus_the_energy_gradient() {
    let v = VanDerWaals::new(1e-20);
    let gaps = [0.3e-9, 1e-9, 4e-9, 30e-9, 300e-9, 3e-6, 30e-6];
    assert_force_is_minus_energy_gradient(&v, &gaps, RI, RJ);
    assert_force_is_minus_energy_gradient(&v, &gaps, RI, RI);
}

#[test]
fn vdw_matches_the_hamaker_closed_form_in_centre_distance() {
    // The formula exactly as physics.md writes it, in s; fine where nothing cancels badly.
    let a = 1e-20;
    let v = VanDerWaals::new(a);
    for h in [0.5e-9, 5e-9, 50e-9, 500e-9] {
        let s = h + RI + RJ;
        let p = s * s - (RI + RJ).powi(2);
        let m = s * s - (RI - RJ).powi(2);
        let energy = -(a / 6.0) * (2.0 * RI * RJ / p + 2.0 * RI * RJ / m + (p / m).ln());
        let force = -(a / 6.0) * 64.0 * (RI * RJ).powi(3) * s / (p * p * m * m);
        // p = s^2 - (ri+rj)^2 loses ~ log10((ri+rj)/h) digits to cancellation here: 1e-9 is safe.
        assert!(rel(v.energy(h, RI, RJ), energy) < 1e-9, "h {h}");
        assert!(rel(v.force(h, RI, RJ), force) < 1e-9, "h {h}");
    }
}

#[test]
fn vdw_tends_to_the_derjaguin_limit_at_small_gaps() {
    let a = 1e-20;
    let v = VanDerWaals::new(a);
    let r_star = effective_radius(RI, RJ);
    let mut last_error = f64::INFINITY;
    for k in 1..=4 {
        let h = r_star * 10f64.powi(-k - 1); // 1e-2 .. 1e-5 R*
        // The exact law (the regularised one is held constant below 0.165 nm).
        let energy_error = rel(v.exact_energy(h, RI, RJ), -a * r_star / (6.0 * h));
        let force_error = rel(v.exact_force(h, RI, RJ), -a * r_star / (6.0 * h * h));
        // Corrections are O(h/R ln(R/h)): each decade must shrink them.
        assert!(energy_error < 20.0 * h / r_star * (r_star / h).ln() && force_error < 20.0 * h / r_star);
        assert!(energy_error < last_error / 5.0);
        last_error = energy_error;
    }
}

#[test]
fn vdw_tends_to_the_london_limit_far_apart() {
    // s >> r: V -> -(16/9) A ri^3 rj^3 / s^6, relative correction O((r/s)^2). This is where the
    // naive formula cancels to nothing, so it checks the series branch.
    let a = 1e-20;
    let v = VanDerWaals::new(a);
    for factor in [1e2, 1e3, 1e4] {
        let s = factor * RI;
        let london = -(16.0 / 9.0) * a * (RI * RJ).powi(3) / s.powi(6);
        let e = v.energy(s - RI - RJ, RI, RJ);
        assert!(rel(e, london) < 10.0 / (factor * factor), "s = {factor} ri: {e:e} vs {london:e}");
    }
}

#[test]
fn vdw_is_held_constant_below_the_minimum_gap_with_consistent_energy() {
    let v = VanDerWaals::new(1e-20);
    let h0 = v.minimum_gap;
    assert_eq!(v.force(0.5 * h0, RI, RJ), v.force(h0, RI, RJ));
    assert_eq!(v.force(-1e-9, RI, RJ), v.force(h0, RI, RJ));
    assert_force_is_minus_energy_gradient(&v, &[0.3 * h0, 0.6 * h0], RI, RJ);
    assert!(rel(v.energy(h0 * (1.0 - 1e-12), RI, RJ), v.energy(h0, RI, RJ)) < 1e-9);
}

// ---------------------------------------------------------------- double layer

#[test]
fn edl_force_is_minus_the_energy_gradient() {
    let e = water_edl(-0.03, -0.02, 0.01);
    assert_force_is_minus_energy_gradient(&e, &[0.2e-9, 1e-9, 5e-9, 30e-9], RI, RJ);
}

#[test]
fn edl_matches_the_derjaguin_integral_of_the_plate_interaction() {
    // Independent route: LSA plate energy per area E(x) = 64 n kT g_i g_j exp(-kappa x)/kappa
    // (Gregory 1975), n the number density of each ion; Derjaguin: F_sphere(h) = 2 pi R* E(h).
    let (zi, zj, ionic_strength) = (-0.025, -0.04, 0.005);
    let e = water_edl(zi, zj, ionic_strength);
    let n = 1000.0 * AVOGADRO * ionic_strength;
    let kappa = 1.0 / debye_length(ionic_strength, T, WATER_RELATIVE_PERMITTIVITY);
    let g = |z: f64| (ELEMENTARY_CHARGE * z / (4.0 * KT)).tanh();
    for h in [0.5e-9, 3e-9, 20e-9] {
        let plate = 64.0 * n * KT * g(zi) * g(zj) * (-kappa * h).exp() / kappa;
        let force = 2.0 * PI * effective_radius(RI, RJ) * plate;
        assert!(rel(e.force(h, RI, RJ), force) < 1e-12, "h {h}");
        assert!(rel(e.energy(h, RI, RJ), force / kappa) < 1e-12);
    }
}

#[test]
fn edl_repels_like_charges_and_attracts_opposite_ones() {
    assert!(water_edl(-0.03, -0.02, 0.01).force(2e-9, RI, RJ) > 0.0);
    assert!(water_edl(-0.03, 0.02, 0.01).force(2e-9, RI, RJ) < 0.0);
    assert_eq!(water_edl(-0.03, 0.0, 0.01).force(2e-9, RI, RJ), 0.0);
}

// ---------------------------------------------------------------- JKR

fn adhesive(work: WorkOfAdhesion) -> AdhesiveVdw {
    AdhesiveVdw::fixed(Some(VanDerWaals::new(1e-20)), 4e-9, work)
}

#[test]
fn jkr_force_is_minus_the_energy_gradient_on_both_sides_of_h_c() {
    for work in [WorkOfAdhesion::ContinuousWithVdw, WorkOfAdhesion::Given(1e-3)] {
        assert_force_is_minus_energy_gradient(&adhesive(work), &[0.3e-9, 1e-9, 3e-9, 5e-9, 40e-9], RI, RJ);
    }
}

#[test]
fn jkr_gives_the_pull_off_force_below_h_c_and_continuous_energy_at_h_c() {
    let w = 2e-3;
    let a = adhesive(WorkOfAdhesion::Given(w));
    let pull_off = 1.5 * PI * effective_radius(RI, RJ) * w;
    for h in [-1e-9, 0.0, 1e-9, 3.9e-9] {
        assert!(rel(a.force(h, RI, RJ), -pull_off) < 1e-15);
    }
    let hc = a.cutoff_gap;
    assert!(rel(a.energy(hc * (1.0 - 1e-12), RI, RJ), a.energy(hc, RI, RJ)) < 1e-9);
}

#[test]
fn jkr_default_work_makes_the_attraction_continuous_at_h_c() {
    let a = adhesive(WorkOfAdhesion::ContinuousWithVdw);
    let hc = a.cutoff_gap;
    let below = a.force(hc * (1.0 - 1e-12), RI, RJ);
    let above = a.force(hc, RI, RJ);
    assert!(rel(below, above) < 1e-9, "{below:e} vs {above:e}");
    let v = VanDerWaals::new(1e-20);
    let w = -v.exact_force(hc, RI, RJ) / (1.5 * PI * effective_radius(RI, RJ));
    assert!(rel(a.work_of_adhesion(RI, RJ), w) < 1e-12);
    // Derjaguin estimate of that W: A/(9 pi h_c^2), good to O(h_c/R*).
    assert!(rel(w, 1e-20 / (9.0 * PI * hc * hc)) < 0.05);
}

// ---------------------------------------------------------------- the pair as a whole

fn example_pair(ionic_strength: f64, zeta: f64, jkr: bool) -> DlvoPair {
    let v = VanDerWaals::new(1e-20);
    DlvoPair {
        attraction: Some(if jkr {
            Attraction::Adhesive(AdhesiveVdw::fixed(Some(v), 4e-9, WorkOfAdhesion::ContinuousWithVdw))
        } else {
            Attraction::Vdw(v)
        }),
        double_layer: Some(water_edl(zeta, zeta, ionic_strength)),
    }
}

#[test]
fn the_pair_force_is_equal_and_opposite_and_symmetric_in_the_two_spheres() {
    let law = example_pair(0.01, -0.02, true);
    let xi = Vec3::new(1.3e-6, -0.2e-6, 0.7e-6);
    let xj = xi + Vec3::new(0.4e-6, 0.5e-6, -0.1e-6);
    let on_j = force_on_j(&law, &(xj - xi), RI, RJ);
    let on_i = force_on_j(&law, &(xi - xj), RJ, RI); // the same pair seen from j
    assert!((on_i + on_j).norm() <= 1e-12 * on_j.norm(), "{on_i} vs {on_j}");
    // Central: along the line of centres.
    assert!(on_j.cross(&(xj - xi)).norm() <= 1e-12 * on_j.norm() * (xj - xi).norm());
}

#[test]
fn dlvo_total_force_is_minus_the_energy_gradient() {
    let law = example_pair(0.05, -0.02, true);
    assert_force_is_minus_energy_gradient(&law, &[0.3e-9, 1e-9, 3e-9, 6e-9, 20e-9, 200e-9], RI, RJ);
}

/// Golden-section search for an extremum of V on [a, b]: independent of the force and of the
/// sign-change search the library uses.
fn golden_extremum(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, maximum: bool) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let sign = if maximum { -1.0 } else { 1.0 };
    for _ in 0..200 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if sign * f(c) < sign * f(d) { b = d } else { a = c }
    }
    0.5 * (a + b)
}

#[test]
fn barrier_and_secondary_minimum_agree_with_an_independent_search_of_the_energy() {
    // vdW down to 0.165 nm (no JKR), 0.1 M, zeta -40 mV: a barrier and an outer minimum.
    let law = example_pair(0.1, -0.04, false);
    let features = profile_features(&law, RI, RI, T, 0.165e-9, 200e-9);
    let (barrier, minimum) = (features.barrier.expect("a barrier"), features.secondary_minimum.expect("a secondary minimum"));
    assert!(!features.barrier_at_contact && features.primary_minimum.unwrap().gap_m == 0.165e-9, "vdW wins at contact");
    let v = |h: f64| law.energy(h, RI, RI);
    // Bracket each on a dense sample of V, then refine by golden section.
    let grid: Vec<f64> = (0..20000).map(|k| 0.165e-9 * (200e-9 / 0.165e-9f64).powf(k as f64 / 19999.0)).collect();
    let kmax = (1..grid.len() - 1).max_by(|&a, &b| v(grid[a]).total_cmp(&v(grid[b]))).unwrap();
    let hb = golden_extremum(&v, grid[kmax - 1], grid[kmax + 1], true);
    let kmin = (kmax..grid.len() - 1).min_by(|&a, &b| v(grid[a]).total_cmp(&v(grid[b]))).unwrap();
    let hm = golden_extremum(&v, grid[kmin - 1], grid[kmin + 1], false);
    // Golden section on V locates a smooth extremum only to ~sqrt(eps) relative.
    assert!(rel(barrier.gap_m, hb) < 1e-6, "barrier gap {} vs {hb}", barrier.gap_m);
    assert!(rel(minimum.gap_m, hm) < 1e-6, "minimum gap {} vs {hm}", minimum.gap_m);
    assert!(rel(barrier.energy_j, v(hb)) < 1e-10 && rel(minimum.energy_j, v(hm)) < 1e-10);
    assert!(barrier.energy_kt > 1.0 && minimum.energy_kt < 0.0 && minimum.gap_m > barrier.gap_m);
}

#[test]
fn fuchs_ratio_is_one_without_interaction() {
    let w = fuchs_stability_ratio(&|_h| 0.0, RI + RJ, T, &[], 1e-10).unwrap();
    assert!((w.w - 1.0).abs() < 1e-12 && w.ln_w.abs() < 1e-12);
}

#[test]
fn fuchs_ratio_matches_the_closed_form_for_an_inverse_distance_repulsion() {
    // V(s) = c kT (ri+rj)/s gives W = integral_0^1 e^{c u} du = (e^c - 1)/c.
    let sum = RI + RJ;
    for c in [0.5, 5.0, 40.0] {
        let w = fuchs_stability_ratio(&|h| c * KT * sum / (h + sum), sum, T, &[], 1e-10).unwrap();
        let exact = (c.exp() - 1.0) / c;
        assert!(rel(w.w, exact) < 1e-9, "c {c}: {} vs {exact}", w.w);
    }
}

/// Composite Simpson in s on [S, S + L] with n panels, plus the exact tail S/(S+L) where V ~ 0.
fn simpson_fuchs(v: &dyn Fn(f64) -> f64, sum: f64, length: f64, n: usize) -> f64 {
    let f = |s: f64| (v(s - sum) / KT).exp() / (s * s);
    let dx = length / n as f64;
    let mut total = f(sum) + f(sum + length);
    for k in 1..n {
        total += if k % 2 == 1 { 4.0 } else { 2.0 } * f(sum + k as f64 * dx);
    }
    sum * (total * dx / 3.0) + sum / (sum + length)
}

#[test]
fn fuchs_ratio_of_an_exponential_repulsion_matches_simpson_quadrature() {
    let sum = 2.0 * RI;
    let kappa = 1.0 / 3e-9;
    for b in [1.0, 10.0] {
        let v = |h: f64| b * KT * (-kappa * h).exp();
        let w = fuchs_stability_ratio(&v, sum, T, &[3e-9], 1e-10).unwrap();
        // Beyond 60 Debye lengths V < 1e-25 kT; 4e5 panels of 0.45 pm: Simpson error ~ 1e-15.
        let reference = simpson_fuchs(&v, sum, 60.0 / kappa, 400_000);
        assert!(rel(w.w, reference) < 1e-8, "b {b}: {} vs {reference}", w.w);
    }
}

#[test]
fn fuchs_ratio_of_a_dlvo_profile_matches_simpson_quadrature() {
    // -20 mV at 0.1 M: attraction wins (W < 1); -30 mV: more repulsion, larger W.
    let mut last = 0.0;
    for zeta in [-0.02, -0.03] {
        let law = example_pair(0.1, zeta, false);
        let v = |h: f64| law.energy(h, RI, RI);
        let barrier = profile_features(&law, RI, RI, T, 0.165e-9, 200e-9).barrier;
        let breaks: Vec<f64> = barrier.map(|b| b.gap_m).into_iter().collect();
        let w = fuchs_stability_ratio(&v, 2.0 * RI, T, &breaks, 1e-10).unwrap();
        // Beyond 20 um the tail S/(S+L) is exact to 1e-14 (V ~ s^-6); 2e6 panels of 10 pm
        // resolve the 1 nm Debye length and the 0.165 nm contact region.
        let reference = simpson_fuchs(&v, 2.0 * RI, 20e-6, 2_000_000);
        assert!(rel(w.w, reference) < 1e-7, "zeta {zeta}: {} vs {reference}", w.w);
        assert!(w.w > last, "a larger |zeta| stabilises");
        last = w.w;
    }
}

#[test]
fn cutoff_gap_of_a_pure_double_layer_is_the_closed_form() {
    // F = F0 exp(-kappa h) = tol at h = ln(F0/tol)/kappa.
    let e = water_edl(-0.03, -0.03, 0.01);
    let law = DlvoPair { attraction: None, double_layer: Some(e) };
    let tol = default_force_tolerance(T, e.debye_length());
    let f0 = e.force(0.0, RI, RJ);
    let h = cutoff_gap(&law, RI, RJ, tol).unwrap();
    assert!(rel(h, (f0 / tol).ln() / e.kappa) < 1e-9);
}

#[test]
fn beyond_the_cutoff_gap_the_force_stays_below_the_tolerance() {
    let law = example_pair(0.01, -0.03, true);
    let tol = default_force_tolerance(T, 3.04e-9);
    let h = cutoff_gap(&law, RI, RJ, tol).unwrap();
    assert!(rel(law.force_bound(h, RI, RJ), tol) < 1e-9);
    for k in 0..2000 {
        let g = h * (1.0 + 1e-6) * 1.005f64.powi(k);
        assert!(law.force(g, RI, RJ).abs() < tol, "gap {g}");
    }
    // The cutoff is a property of the parameters: tighter tolerance, longer range.
    assert!(cutoff_gap(&law, RI, RJ, tol / 10.0).unwrap() > h);
    assert!(cutoff_gap(&DlvoPair { attraction: None, double_layer: None }, RI, RJ, tol).is_none());
}

// ---------------------------------------------------------------- report and profile

fn context() -> PairContext {
    PairContext {
        species_i: "cell".into(),
        species_j: "cell".into(),
        zeta_i_v: -0.04,
        zeta_j_v: -0.04,
        debye_length_m: debye_length(0.1, T, WATER_RELATIVE_PERMITTIVITY),
    }
}

#[test]
fn dlvo_profile_resolves_the_barrier_and_is_written_whole() {
    let law = example_pair(0.1, -0.04, false);
    let tol = default_force_tolerance(T, context().debye_length_m);
    let report = dlvo_report(&law, RI, RI, T, tol, context()).unwrap();
    let barrier = report.features.barrier.expect("barrier");
    // Neighbouring grid points sit within 0.5 % of the barrier's height: the grid resolves it.
    let k = report.profile.iter().position(|p| p.gap_m == barrier.gap_m).expect("barrier gap on the grid");
    for p in [&report.profile[k - 1], &report.profile[k + 1]] {
        assert!(rel(p.energy_kt, barrier.energy_kt) < 5e-3, "{} vs {}", p.energy_kt, barrier.energy_kt);
    }
    assert!(report.profile.windows(2).all(|w| w[1].gap_m > w[0].gap_m));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("profile.csv");
    write_profile_csv(&path, &report.profile).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().next().unwrap(), "gap_m,force_N,energy_kT");
    assert_eq!(text.lines().count(), report.profile.len() + 1);
    assert!(!text.contains("NaN") && !text.contains("inf"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left behind");
    let printed = report.to_string();
    for needle in ["Debye length: 0.96", "zeta: -40.00 mV", "barrier:", "secondary minimum:", "stability ratio W"] {
        assert!(printed.contains(needle), "report lacks `{needle}`:\n{printed}");
    }
}

#[test]
fn a_profile_repulsive_down_to_contact_is_reported_as_such() {
    // JKR with the continuous (weak) W cannot beat a -33 mV double layer at 10 mM near contact.
    let law = example_pair(0.01, -0.033, true);
    let report = dlvo_report(&law, RI, RI, T, 1e-15, PairContext { zeta_i_v: -0.033, zeta_j_v: -0.033, ..context() }).unwrap();
    let ft = report.features;
    assert!(ft.barrier_at_contact && ft.primary_minimum.is_none());
    assert!(ft.barrier.unwrap().energy_kt > 100.0 && ft.secondary_minimum.unwrap().energy_kt < 0.0);
    assert!(report.stability_ratio.ln_w.is_finite() && report.stability_ratio.ln_w > 100.0);
    assert!(report.to_string().contains("at contact"));
}

#[test]
fn a_deep_well_short_of_contact_is_the_primary_minimum_not_a_barrier() {
    // Strong JKR adhesion (W = 1e-3 J/m2) against a double layer that still wins in the last few
    // tenths of a nm: V has its deepest well just short of contact and rises (while staying far
    // below zero) to contact; there is no barrier on the way in.
    let a = AdhesiveVdw::fixed(Some(VanDerWaals::new(1e-20)), 4e-9, WorkOfAdhesion::Given(1e-3));
    let law = DlvoPair { attraction: Some(Attraction::Adhesive(a)), double_layer: Some(water_edl(-0.025, -0.03, 0.1)) };
    let ft = profile_features(&law, RI, 0.25e-6, T, 0.165e-9, 200e-9);
    assert!(law.force(0.165e-9, RI, 0.25e-6) > 0.0, "the premise: repulsive at contact");
    let well = ft.primary_minimum.expect("a primary well");
    assert!(well.gap_m > 0.165e-9 && well.energy_kt < -100.0);
    assert!(ft.barrier.is_none() && ft.secondary_minimum.is_none() && !ft.barrier_at_contact);
}

// ---------------------------------------------------------------- time step

#[test]
fn the_largest_step_moves_the_pair_exactly_the_allowed_fraction() {
    let (v, d, l, f) = (1e-4, 1e-12, 3e-9, 0.1);
    let dt = largest_step(v, d, l, f);
    assert!(rel(v * dt + (2.0 * d * dt).sqrt(), f * l) < 1e-12);
    assert!(rel(largest_step(0.0, d, l, f), (f * l).powi(2) / (2.0 * d)) < 1e-12);
    assert!(rel(largest_step(v, 0.0, l, f), f * l / v) < 1e-12);
}

#[test]
fn the_interaction_length_is_the_shortest_of_debye_length_h_c_and_the_vdw_scale() {
    let law = example_pair(0.001, -0.03, true); // Debye length 9.6 nm
    // Above h_c the vdW scale (about h/2 at small gaps) competes with h_c = 4 nm.
    assert!(rel(interaction_length(&law, 5e-9, RI, RI).unwrap(), VanDerWaals::new(1e-20).force_decay_length(5e-9, RI, RI)) < 1e-12);
    assert_eq!(interaction_length(&law, 20e-9, RI, RI).unwrap(), 4e-9);
    let salty = example_pair(0.1, -0.03, true); // 0.96 nm
    assert!(rel(interaction_length(&salty, 20e-9, RI, RI).unwrap(), debye_length(0.1, T, 78.5)) < 1e-12);
    // The vdW scale from its derivative matches a finite-difference estimate.
    let v = VanDerWaals::new(1e-20);
    let h = 7e-9;
    let d = 1e-6 * h;
    let fd = v.force(h, RI, RJ) / ((v.force(h + d, RI, RJ) - v.force(h - d, RI, RJ)) / (2.0 * d));
    assert!(rel(v.force_decay_length(h, RI, RJ), fd.abs()) < 1e-6);
}

fn stokes_gamma(r: f64) -> f64 {
    6.0 * PI * WATER_VISCOSITY * r
}

#[test]
fn the_auto_step_keeps_the_overdamped_euler_approach_time_within_one_percent() {
    // Deterministic overdamped approach under vdW + JKR from 40 nm to 1 nm by forward Euler at
    // the auto step (the step the engine's drift would take), against quadrature.
    let law = DlvoPair { double_layer: None, ..example_pair(0.01, -0.03, true) };
    let (gi, gj) = (stokes_gamma(RI), stokes_gamma(RJ));
    let cut = cutoff_gap(&law, RI, RJ, default_force_tolerance(T, 3e-9)).unwrap();
    let dt = auto_time_step(&law, RI, RJ, gi, gj, T, DEFAULT_STEP_FRACTION, cut, DEFAULT_ACCESSIBLE_ENERGY_KT, None).unwrap();
    let (h0, h1) = (40e-9, 1e-9);
    let reference = overdamped_approach_time(&|h| law.force(h, RI, RJ), h0, h1, gi, gj, &[4e-9], 1e-12).unwrap();
    let mobility = 1.0 / gi + 1.0 / gj;
    let (mut h, mut t) = (h0, 0.0);
    while h > h1 {
        let step_dt = dt.min((h - h1) / (law.force(h, RI, RJ).abs() * mobility)); // land on h1
        h += law.force(h, RI, RJ) * mobility * step_dt;
        t += step_dt;
    }
    assert!(rel(t, reference) < 0.01, "Euler {t:e} s vs quadrature {reference:e} s at dt {dt:e}");
    // The step is a real bound: every gap's own limit is at least as long.
    for k in 0..100 {
        let g = 0.2e-9 * (cut / 0.2e-9f64).powf(k as f64 / 99.0);
        assert!(pair_time_step(&law, g, RI, RJ, gi, gj, T, 0.1).unwrap() >= dt * (1.0 - 1e-12) || law.energy(g, RI, RJ) > 30.0 * KT);
    }
}

// ---------------------------------------------------------------- approach references

#[test]
fn overdamped_approach_time_matches_the_closed_form_for_an_inverse_square_force() {
    // F = -c/h^2: t = integral h^2/(c mu) dh = (h0^3 - h1^3)/(3 c mu).
    let c = 1e-20 * 2.5e-7 / 6.0;
    let (gi, gj) = (stokes_gamma(RI), stokes_gamma(RJ));
    let mu = 1.0 / gi + 1.0 / gj;
    let (h0, h1) = (50e-9, 0.5e-9);
    let t = overdamped_approach_time(&|h| -c / (h * h), h0, h1, gi, gj, &[], 1e-12).unwrap();
    assert!(rel(t, (h0.powi(3) - h1.powi(3)) / (3.0 * c * mu)) < 1e-10);
}

#[test]
fn overdamped_approach_refuses_a_force_that_is_repulsive_on_the_way() {
    let law = example_pair(0.01, -0.033, true);
    let (gi, gj) = (stokes_gamma(RI), stokes_gamma(RJ));
    let err = overdamped_approach_time(&|h| law.force(h, RI, RJ), 50e-9, 1e-9, gi, gj, &[4e-9], 1e-10).unwrap_err();
    assert!(err.contains("not attractive"));
}

fn line_pair(mass_factor: f64) -> LinePair {
    let mass = |r: f64| 1050.0 * 4.0 / 3.0 * PI * r.powi(3) * mass_factor;
    LinePair {
        radius_i: RI,
        radius_j: RJ,
        mass_i: mass(RI),
        mass_j: mass(RJ),
        gamma_i: stokes_gamma(RI),
        gamma_j: stokes_gamma(RJ),
        external_i: 0.0,
        external_j: 0.0,
    }
}

#[test]
fn inertial_reference_matches_the_exact_drag_solution_under_constant_forces() {
    // Constant force: each sphere follows x(t) = x0 + v0 tau (1-E) + (F/gamma)(t - tau (1-E)),
    // v(t) = v0 E + (F/gamma)(1 - E), E = exp(-t/tau) (physics.md).
    let mut p = line_pair(1.0);
    p.external_i = 3e-14;
    p.external_j = -1e-14;
    let central = -2e-14;
    let start = LineState { t: 0.0, x_i: 0.0, v_i: 1e-3, x_j: 2e-6, v_j: -4e-4 };
    let t_end = 5.0 * p.mass_i / p.gamma_i;
    let out = integrate_line_pair(&p, &|_h| central, start, t_end, None, 1e-11).unwrap();
    let exact = |x0: f64, v0: f64, f: f64, m: f64, g: f64| {
        let tau = m / g;
        let e = (-t_end / tau).exp();
        (x0 + v0 * tau * (1.0 - e) + (f / g) * (t_end - tau * (1.0 - e)), v0 * e + (f / g) * (1.0 - e))
    };
    let (xi, vi) = exact(0.0, 1e-3, -central + p.external_i, p.mass_i, p.gamma_i);
    let (xj, vj) = exact(2e-6, -4e-4, central + p.external_j, p.mass_j, p.gamma_j);
    let s = out.state;
    assert!((s.x_i - xi).abs() < 1e-9 * (xi - 0.0).abs() && (s.x_j - xj).abs() < 1e-9 * (xj - 2e-6).abs());
    assert!(rel(s.v_i, vi) < 1e-8 && rel(s.v_j, vj) < 1e-8, "{} {vi} {} {vj}", s.v_i, s.v_j);
}

#[test]
fn inertial_approach_tends_to_the_overdamped_quadrature_when_momentum_relaxes_fast() {
    // Masses scaled so tau_m ~ 7e-10 s against an approach of ~3e-4 s. Starting at rest, the
    // pair lags the overdamped motion by a time of order tau_m (the velocity relaxes over tau_m),
    // so the two must agree to within 10 tau_m: about 2.5e-5 relative.
    let law = DlvoPair { double_layer: None, ..example_pair(0.01, -0.03, true) };
    let force = |h: f64| law.force(h, RI, RJ);
    let p = line_pair(1e-2);
    let (h0, h1) = (40e-9, 1e-9);
    let overdamped = overdamped_approach_time(&force, h0, h1, p.gamma_i, p.gamma_j, &[4e-9], 1e-12).unwrap();
    let start = LineState { t: 0.0, x_i: 0.0, v_i: 0.0, x_j: RI + RJ + h0, v_j: 0.0 };
    let inertial = inertial_approach_time(&p, &force, start, h1, 10.0 * overdamped, 1e-10).unwrap();
    let tau = (p.mass_i / p.gamma_i).max(p.mass_j / p.gamma_j);
    assert!(tau / overdamped < 1e-5);
    assert!((inertial - overdamped).abs() < 10.0 * tau, "inertial {inertial:e} vs overdamped {overdamped:e}, tau {tau:e}");
    assert!(inertial > overdamped, "starting at rest, inertia can only delay the approach");
}

#[test]
fn a_bonded_pair_reference_holds_below_the_pull_off_force_and_separates_above() {
    // A pair at 1 nm pulled apart by external forces just below / above the JKR pull-off force.
    let a = adhesive(WorkOfAdhesion::Given(1e-3));
    let law = DlvoPair { attraction: Some(Attraction::Adhesive(a)), double_layer: None };
    let pull_off = a.pull_off_force(RI, RJ);
    let force = |h: f64| law.force(h, RI, RJ);
    for (factor, separates) in [(0.99, false), (1.01, true)] {
        let mut p = line_pair(1.0);
        p.external_i = -factor * pull_off;
        p.external_j = factor * pull_off;
        let start = LineState { t: 0.0, x_i: 0.0, v_i: 0.0, x_j: RI + RJ + 1e-9, v_j: 0.0 };
        let out = integrate_line_pair(&p, &force, start, 1e-5, None, 1e-10).unwrap();
        assert_eq!(out.state.gap(&p) > a.cutoff_gap, separates, "factor {factor}: gap {}", out.state.gap(&p));
    }
}

// ---------------------------------------------------------------- scene sections

/// The error as the scene loader prints it after the file name.
fn line(e: KeyError) -> String {
    format!("{}: {}", e.key, e.message)
}

fn cells() -> Vec<SpeciesRadii> {
    vec![
        SpeciesRadii { name: "cell".into(), radius_m: 0.5e-6, max_radius_m: 0.6e-6 },
        SpeciesRadii { name: "clay".into(), radius_m: 0.2e-6, max_radius_m: 0.2e-6 },
    ]
}

#[test]
fn chemistry_section_resolves_debye_length_and_zetas_from_given_values_and_tables() {
    let chem: ChemistrySection = toml::from_str(
        r#"
        ionic_strength_mol_per_l = 0.001
        pH = 6.5
        [species.clay]
        zeta_table = [[3.0, -0.01], [9.0, -0.04]]
        "#,
    )
    .unwrap();
    let r = chem.resolve(&["cell", "clay"], T).unwrap();
    assert!(rel(r.debye_length_m, debye_length(0.001, T, WATER_RELATIVE_PERMITTIVITY)) < 1e-15);
    // cell: the built-in table at pH 6.5, between its 6.0 and 7.0 points.
    let builtin = ZetaTable::microbial_cells();
    assert_eq!(r.zeta_v["cell"], builtin.zeta_at(6.5).unwrap());
    assert!(r.zeta_source["cell"].contains(BUILTIN_MICROBIAL_CELLS));
    assert!(rel(r.zeta_v["clay"], -0.01 - 0.03 * 3.5 / 6.0) < 1e-12);
    assert_eq!((r.valence, r.relative_permittivity), (1, WATER_RELATIVE_PERMITTIVITY));
    // Both the filled section and the derived record serialize to TOML, and the filled section
    // reads back to the same resolution.
    let filled = chem.with_defaults(&["cell", "clay"]);
    let text = toml::to_string(&filled).unwrap();
    let again: ChemistrySection = toml::from_str(&text).unwrap();
    assert_eq!(again.resolve(&["cell", "clay"], T).unwrap(), r);
    assert!(toml::to_string(&r).unwrap().contains("debye_length_m"));
}

#[test]
fn chemistry_reads_a_zeta_table_file_relative_to_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("z.csv"), "# measured\npH,zeta_V\n4,-0.02\n8,-0.03\n").unwrap();
    let chem: ChemistrySection = toml::from_str("pH = 5\n[species.cell]\nzeta_table = \"z.csv\"\n").unwrap();
    let r = chem.with_tables_inline(dir.path()).unwrap().resolve(&["cell"], T).unwrap();
    assert!(rel(r.zeta_v["cell"], -0.0225) < 1e-12);
}

#[test]
fn chemistry_errors_name_the_key_and_the_allowed_range() {
    let bad = |text: &str| {
        let chem: ChemistrySection = toml::from_str(text).unwrap();
        line(chem.resolve(&["cell"], T).unwrap_err())
    };
    assert_eq!(bad("ionic_strength_mol_per_l = -1"), "chemistry.ionic_strength_mol_per_l: is -1, allowed [1e-7, 5e0] mol/L");
    assert!(bad("pH = 15").contains("chemistry.pH"));
    assert!(bad("valence = 0").contains("chemistry.valence"));
    assert!(bad("[species.cell]\nzeta = 0.5").contains("chemistry.species.cell.zeta"));
    assert!(bad("[species.cell]\nzeta = -0.01\nzeta_table = \"builtin:microbial_cells\"").contains("not both"));
    assert!(bad("[species.dog]\nzeta = -0.01").contains("chemistry.species.dog"));
    assert!(bad("pH = 12").contains("outside the zeta table's range"));
    assert!(bad("[species.cell]\nzeta_table = [[7.0, -0.01], [6.0, -0.02]]").contains("strictly increasing"));
    assert!(toml::from_str::<ChemistrySection>("ionic_strength = 0.1").unwrap_err().to_string().contains("unknown field"));
}

#[test]
fn interactions_section_resolves_every_species_pair_with_its_cutoff_and_work_of_adhesion() {
    let chem = ChemistrySection::default().resolve(&["cell", "clay"], T).unwrap();
    let section: InteractionsSection = toml::from_str("[vdw]\nhamaker_constant = 5e-21\n").unwrap();
    let r = section.resolve(&chem, &cells()).unwrap();
    assert_eq!(r.pairs.len(), 3);
    // The default (zone "continuous"): W = A/(12 pi D0^2), h_c per pair where JKR meets vdW.
    assert_eq!(r.work_of_adhesion_source, "hamaker_surface_energy");
    assert_eq!(r.jkr_zone, "continuous");
    assert!(rel(r.force_tolerance_n, default_force_tolerance(T, chem.debye_length_m)) < 1e-15);
    let cell_clay = &r.pairs[pair_index(0, 1, 2)];
    assert_eq!((cell_clay.species_i.as_str(), cell_clay.species_j.as_str()), ("cell", "clay"));
    assert_eq!(pair_index(1, 0, 2), pair_index(0, 1, 2));
    assert_eq!(r.pairs[pair_index(1, 1, 2)].species_i, "clay");
    let w = 5e-21 / (12.0 * PI * CONTACT_SEPARATION * CONTACT_SEPARATION);
    assert!(rel(cell_clay.work_of_adhesion_j_per_m2.unwrap(), w) < 1e-12);
    let hc = cell_clay.jkr_cutoff_gap_m.unwrap();
    let pull_off = 1.5 * PI * effective_radius(0.5e-6, 0.2e-6) * w;
    assert!(rel(-VanDerWaals::new(5e-21).exact_force(hc, 0.5e-6, 0.2e-6), pull_off) < 1e-9);
    assert_eq!(cell_clay.law.attraction.unwrap().jkr_cutoff_gap(), Some(hc));
    // The fixed zone (the old default): W recorded = |F_vdW(h_c)| / ((3/2) pi R*) at the nominal radii.
    let fixed: InteractionsSection = toml::from_str("[vdw]\nhamaker_constant = 5e-21\n[jkr]\nzone = \"fixed\"\n").unwrap();
    let rf = fixed.resolve(&chem, &cells()).unwrap();
    assert_eq!((rf.work_of_adhesion_source.as_str(), rf.jkr_zone.as_str()), ("continuous_with_vdw", "fixed"));
    let cell_clay_fixed = &rf.pairs[pair_index(0, 1, 2)];
    assert_eq!(cell_clay_fixed.jkr_cutoff_gap_m, Some(4e-9));
    let w = -VanDerWaals::new(5e-21).exact_force(4e-9, 0.5e-6, 0.2e-6) / (1.5 * PI * effective_radius(0.5e-6, 0.2e-6));
    assert!(rel(cell_clay_fixed.work_of_adhesion_j_per_m2.unwrap(), w) < 1e-12);
    // The cutoff uses the largest radii.
    let h = cutoff_gap(&cell_clay.law, 0.6e-6, 0.2e-6, r.force_tolerance_n).unwrap();
    assert_eq!(cell_clay.cutoff_gap_m.unwrap(), h);
    assert!(toml::to_string(&r).unwrap().contains("cutoff_gap_m"));
    // Switched off: not in the law at all.
    let off: InteractionsSection = toml::from_str("[edl]\nenabled = false\n[jkr]\nenabled = false\n").unwrap();
    let law = off.resolve(&chem, &cells()).unwrap().pairs[0].law;
    assert!(law.double_layer.is_none() && matches!(law.attraction, Some(Attraction::Vdw(_))));
}

#[test]
fn interactions_errors_name_the_key_and_the_allowed_range() {
    let chem = ChemistrySection::default().resolve(&["cell", "clay"], T).unwrap();
    let bad = |text: &str| line(toml::from_str::<InteractionsSection>(text).unwrap().resolve(&chem, &cells()).unwrap_err());
    assert_eq!(bad("[vdw]\nhamaker_constant = 1e-15"), "interactions.vdw.hamaker_constant: is 1e-15, allowed (0e0, 1e-18] J");
    assert!(bad("[jkr]\ncutoff_gap = -1e-9").contains("interactions.jkr.cutoff_gap"));
    assert!(bad("[jkr]\nzone = \"continuous\"\ncutoff_gap = 4e-9").contains("interactions.jkr.cutoff_gap"));
    assert!(bad("[jkr]\nzone = \"near\"").contains("interactions.jkr.zone"));
    assert!(bad("[jkr]\nwork_of_adhesion = 2.0").contains("interactions.jkr.work_of_adhesion"));
    // The default continuous zone needs vdW; the fixed zone needs a W without it.
    assert!(bad("[vdw]\nenabled = false").contains("interactions.jkr.zone"));
    assert!(bad("[vdw]\nenabled = false\n[jkr]\nzone = \"fixed\"").contains("required when interactions.vdw.enabled = false"));
    assert!(bad("force_tolerance = 0").contains("interactions.force_tolerance"));
    assert!(toml::from_str::<InteractionsSection>("[jkr]\nh_c = 4e-9").unwrap_err().to_string().contains("unknown field"));
}

// ---------------------------------------------------------------- whole scenes and the command

const SCENE: &str = r#"
name = "cells"
[[species]]
name = "cell"
radius = 0.5e-6
density = 1050
count = 100
[[species]]
name = "clay"
radius = { distribution = "uniform", min = 0.1e-6, max = 0.3e-6 }
density = 2600
count = 100
[domain]
size = [2e-5, 2e-5, 2e-5]
[run]
steps = 10
[chemistry]
ionic_strength_mol_per_l = 0.1
pH = 7
[chemistry.species.cell]
zeta = -0.04
[interactions.jkr]
enabled = false
"#;

#[test]
fn a_scene_with_chemistry_and_interactions_resolves_and_repeats_from_its_resolved_file() {
    let file = Path::new("scene.toml");
    let scene = flocdem::scene::Scene::parse(SCENE, file).unwrap().resolve(file).unwrap();
    let text = scene.to_toml();
    // The resolved file carries both sections, filled in, and filling them again changes nothing.
    // (Only these sections: the whole resolved scene's re-resolution is the loader's own test.)
    let again = flocdem::scene::Scene::parse(&text, file).unwrap();
    assert_eq!((again.chemistry.as_ref(), &again.interactions), (Some(&scene.chemistry), &scene.interactions));
    let names = ["cell", "clay"];
    assert_eq!(again.chemistry.as_ref().unwrap().with_defaults(&names), scene.chemistry);
    let inter_section = again.interactions.as_ref().unwrap();
    assert_eq!(inter_section.with_defaults(T, 1.0), *inter_section, "force_tolerance is filled, so the Debye length no longer matters");
    let (chem, inter) = scene.surface_interactions().unwrap();
    let inter = inter.unwrap();
    assert!(rel(chem.debye_length_m, debye_length(0.1, T, WATER_RELATIVE_PERMITTIVITY)) < 1e-15);
    assert_eq!(chem.zeta_v["cell"], -0.04);
    assert_eq!(chem.zeta_v["clay"], ZetaTable::microbial_cells().zeta_at(7.0).unwrap());
    // clay-clay cutoff at the largest clay radius, 0.3 um.
    let clay = &inter.pairs[pair_index(1, 1, 2)];
    assert_eq!(clay.cutoff_gap_m, cutoff_gap(&clay.law, 0.3e-6, 0.3e-6, inter.force_tolerance_n));
    // Without [interactions] no surface force is set up.
    let bare = SCENE.split("[chemistry]").next().unwrap();
    let bare = flocdem::scene::Scene::parse(bare, file).unwrap().resolve(file).unwrap();
    assert!(bare.interactions.is_none() && bare.surface_interactions().unwrap().1.is_none());
}

#[test]
fn dlvo_command_prints_the_report_and_writes_the_profile() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let csv = dir.path().join("profile.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .args(["dlvo", scene.to_str().unwrap(), "-o", csv.to_str().unwrap(), "--pair", "cell,cell"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed = String::from_utf8(out.stdout).unwrap();
    assert!(printed.contains("Debye length: 0.96") && printed.contains("barrier: ") && printed.contains("kT at gap"));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next().unwrap(), "gap_m,force_N,energy_kT");
    let first_gap: f64 = text.lines().nth(1).unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(first_gap >= 0.165e-9 * (1.0 - 1e-12), "profile starts at the contact separation, not {first_gap}");
    // Bad input: exit 2, one line naming the file and the key.
    std::fs::write(&scene, SCENE.replace("pH = 7", "pH = 15")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_flocdem")).args(["dlvo", scene.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1);
    assert!(err.contains("scene.toml") && err.contains("chemistry.pH"), "{err}");
}

#[test]
fn the_shipped_example_scene_runs_through_dlvo_for_every_pair() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dlvo_cells.toml");
    for pair in ["cell,cell", "cell,small_cell", "small_cell,small_cell"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_flocdem"))
            .args(["dlvo", scene.to_str().unwrap(), "--pair", pair])
            .output()
            .unwrap();
        assert!(out.status.success(), "{pair}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8(out.stdout).unwrap().contains("Fuchs stability ratio W"));
    }
}

#[test]
fn the_resolved_scene_records_derived_values_and_still_loads() {
    let file = Path::new("scene.toml");
    let scene = flocdem::scene::Scene::parse(SCENE, file).unwrap().resolve(file).unwrap();
    let (chem, inter) = scene.surface_interactions().unwrap();
    let text = scene.to_toml() + &derived_values_as_comments(&chem, inter.as_ref());
    assert!(text.contains("# debye_length_m = ") && text.contains("cutoff_gap_m"), "{text}");
    assert_eq!(flocdem::scene::Scene::parse(&text, file).unwrap().chemistry, Some(scene.chemistry));
}

#[test]
fn the_scene_interaction_step_is_the_smallest_over_pairs_and_radii() {
    let file = Path::new("scene.toml");
    let scene = flocdem::scene::Scene::parse(SCENE, file).unwrap().resolve(file).unwrap();
    let inter = scene.surface_interactions().unwrap().1.unwrap();
    let dt = interaction_time_step(&scene, &inter, DEFAULT_STEP_FRACTION, None).unwrap();
    // Independently: the cell-cell pair alone at 0.5 um, and the clay pair at its extremes.
    let g = |r: f64| stokes_gamma(r);
    let one = |i: usize, j: usize, ri: f64, rj: f64| {
        let p = &inter.pairs[pair_index(i, j, 2)];
        auto_time_step(&p.law, ri, rj, g(ri), g(rj), T, DEFAULT_STEP_FRACTION, p.cutoff_gap_m.unwrap(), DEFAULT_ACCESSIBLE_ENERGY_KT, None).unwrap()
    };
    // The scene's radii: cell 0.5 um; clay uniform on [0.1, 0.3] um, mean 0.2 um.
    let (cell, clay) = ([0.5e-6], [0.1e-6, 0.2e-6, 0.3e-6]);
    let mut expected = f64::INFINITY;
    for &a in &cell {
        expected = expected.min(one(0, 0, a, a));
        for &b in &clay {
            expected = expected.min(one(0, 1, a, b));
        }
    }
    for &a in &clay {
        for &b in &clay {
            expected = expected.min(one(1, 1, a, b));
        }
    }
    assert!(rel(dt, expected) < 1e-15, "{dt:e} vs {expected:e}");
    assert!(dt > 0.0 && dt < 1e-6);
}
