//! Thermal restructuring of adhesive bonds with elastic-plastic rolling
//! (`[contact] rolling = "elastic_plastic"`, `src/forces/elastic_rolling.rs`,
//! docs/restructuring.md): a bonded trimer's bending fluctuates with the variance of its rolling
//! stiffness at a quarter, one and four times the default step; a planar chain restructures at
//! the same rate at the three steps, the model's; the plastic-rolling rate the model uses is the
//! one of a finely stepped elastic-plastic bond; and the rigid limit stays reachable.
//!
//! Geometry: planar chains of equal spheres (radius a, R* = a/2) along x, bonded at contact,
//! with friction (no slip). With no slip, a bond's line of centres turns at the mean of its two
//! spheres' angular velocities, so the turning angle tau at an inner sphere (between the
//! directions of its two bonds) changes by (theta_next - theta_previous)/2 = -(rho_1 + rho_2)/2,
//! rho the two bonds' rolling angles (relative rotations). Each bond's elastic rolling angle has
//! variance kT/k in equilibrium (energy k rho^2 / 2, k = 6 pi W R*^2), the two independent, so
//! <tau^2> = kT / (2k); each bond's rest orientation diffuses at D_eff = kT m F(b), m its two
//! branches' relative rotation mobility (2 / gamma_r for two spheres alone, gamma_r =
//! 8 pi mu a^3; less for a bond between branches), so tau diffuses at kT F(b) (m_1 + m_2) / 4.
//!
//! In 3D a chain's bend turns with the whole chain, so there each bond's direction is followed in
//! the body frame of one of its spheres: with no slip it turns there at half the bond's relative
//! rotation (the line of centres at the mean of the two spheres' rotations, the sphere at its
//! own), whatever the chain as a whole does; its mean square displacement grows at kT m F(b).

mod common;

use flocdem::geom::Vec3;
use flocdem::theory::plastic_rolling::plastic_diffusion_factor;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

const A: f64 = 0.5e-6;
const VISCOSITY: f64 = 0.89e-3;
const KT: f64 = 1.380649e-23 * 298.15;
/// Work of adhesion of the scenes (J/m^2), a weak cell-cell adhesion.
const W: f64 = 1e-3;
/// Centre spacing of the chains' starting lattice (m): 20 radii, no two chains meet.
const SPACING: f64 = 20.0 * A;

/// Rolling stiffness of the pair, 6 pi W R*^2, N m/rad.
fn stiffness() -> f64 {
    6.0 * PI * W * (0.5 * A).powi(2)
}

/// The chains' scene, `planar` or in a 3D periodic box.
fn scene_text(chains: usize, length: usize, dt: &str, contact: &str, planar: bool) -> String {
    let per_side = if planar { (chains as f64).sqrt().ceil() } else { (chains as f64).cbrt().ceil() };
    let (edge, count) = (per_side * SPACING, chains * length);
    let size = if planar { format!("[{edge:e}, {edge:e}]") } else { format!("[{edge:e}, {edge:e}, {edge:e}]") };
    format!(
        r#"
        [[species]]
        count = {count}
        radius = {A:e}
        density = 1050.0
        [fluid]
        viscosity = {VISCOSITY:e}
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "periodic"
        size = {size}
        [interactions.vdw]
        enabled = true
        hamaker_constant = 1e-20
        [interactions.edl]
        enabled = false
        [interactions.jkr]
        enabled = true
        zone = "fixed"
        work_of_adhesion = {W:e}
        [contact]
        {contact}
        [run]
        dt = {dt}
        steps = 1
        seed = 5
        "#
    )
}

/// The default (auto) step of the chain scenes.
fn default_dt() -> f64 {
    common::scene(&scene_text(25, 4, "\"auto\"", "rolling = \"elastic_plastic\"", true)).run.dt()
}

/// Runs `chains` straight chains of `length` spheres along x (1 nm gaps, closed in the first
/// step; `planar` or in 3D) at step `dt` over `duration` s, and hands `sample` the world and the
/// start positions every `every_s` s.
#[allow(clippy::too_many_arguments)]
fn run_chains(chains: usize, length: usize, contact: &str, dt: f64, duration: f64, every_s: f64, planar: bool, mut sample: impl FnMut(&flocdem::engine::World, &[Vec3])) {
    let s = common::scene(&scene_text(chains, length, &format!("{dt:e}"), contact, planar));
    let mut start = Vec::new();
    for site in flocdem::validation::scenes::lattice(chains, SPACING, planar) {
        for k in 0..length {
            let x = (k as f64 - 0.5 * (length - 1) as f64) * (2.0 * A + 1e-9);
            start.push(site + Vec3::new(x, 0.0, 0.0));
        }
    }
    let mut w = common::world_with(&s, start.clone(), A);
    let every = ((every_s / dt).round() as usize).max(1);
    let steps = (duration / dt).round() as usize;
    w.step().unwrap(); // the bonds close to contact
    for step in 1..=steps {
        w.step().unwrap();
        if step % every == 0 {
            sample(&w, &start);
        }
    }
}

/// Turning angles of `chains` straight planar chains of `length` spheres ([`run_chains`]): per
/// chain, per inner sphere, the series (rad).
fn turning_angles(chains: usize, length: usize, contact: &str, dt: f64, duration: f64, every_s: f64) -> Vec<Vec<Vec<f64>>> {
    let mut angles = vec![vec![Vec::new(); length - 2]; chains];
    run_chains(chains, length, contact, dt, duration, every_s, true, |w, start| {
        let d = w.displacements();
        let at = |k: usize| start[k] + d[k];
        for (c, chain) in angles.iter_mut().enumerate() {
            for (joint, series) in chain.iter_mut().enumerate() {
                let k = c * length + joint + 1;
                let (before, after) = (at(k) - at(k - 1), at(k + 1) - at(k));
                series.push((before.x * after.y - before.y * after.x).atan2(before.dot(&after)));
            }
        }
    });
    angles
}

/// Variance of a series about its mean.
fn variance(x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (x.len() - 1) as f64
}

/// Mean and standard error of independent values.
fn mean_and_error(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (mean, (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt())
}

#[test]
fn a_bonded_trimers_bending_variance_is_kt_over_twice_the_rolling_stiffness_at_three_steps() {
    // Critical displacement 3 nm: theta_c = 0.012 rad, 6.4 standard deviations of the elastic
    // angle (plastic rolling e^-20 rarer than at the default): the elastic fluctuation alone.
    let contact = "rolling = \"elastic_plastic\"\ncritical_rolling_displacement = 3e-9";
    let expected = KT / (2.0 * stiffness());
    let dt0 = default_dt();
    // 36 trimers for 2500 steps, sampled every step. Each trimer's variance over its run is
    // independent of the others'; the standard error is taken from their spread (so it includes
    // the samples' autocorrelation: the bending mode relaxes in gamma_r / (2k) = 1.2 us, a
    // twentieth of dt/4). Measured 0.3-0.7 %, so the 5 % claim is tested with a chance failure
    // far below 1e-6.
    for factor in [0.25, 1.0, 4.0] {
        let dt = factor * dt0;
        let angles = turning_angles(36, 3, contact, dt, 2500.0 * dt, dt);
        // About each trimer's own mean: its rest angle is set while its bonds close in the first
        // steps, freely bent by the noise (a few hundredths of a radian).
        let per_trimer: Vec<f64> = angles.iter().map(|c| variance(&c[0])).collect();
        let (ms, error) = mean_and_error(&per_trimer);
        eprintln!(
            "dt = {:.3e} s: var tau = {ms:.4e} rad^2 +- {error:.1e}, kT/(2k) = {expected:.4e}: ratio {:.4} +- {:.4}",
            factor * dt0,
            ms / expected,
            error / expected
        );
        assert!(error < 0.015 * expected, "standard error {error:e} too large for the 5 % claim");
        assert!((ms / expected - 1.0).abs() < 0.05, "<tau^2> {ms:e} at dt {:e}, kT/(2k) {expected:e}", factor * dt0);
    }
    // The rigid limit (rigid-plastic rolling, the default) stays: no bending beyond round-off.
    let angles = turning_angles(4, 3, "", dt0, 0.01, dt0);
    let largest = angles.iter().flat_map(|c| c[0].iter().map(|t| t - c[0][0])).fold(0.0f64, |m, t| m.max(t.abs()));
    assert!(largest * largest < 1e-6 * expected, "rigid trimer bent by {largest:e} rad");
}

/// Restructuring rate of the turning angles, rad^2/s: (MSD(lag2) - MSD(lag1)) / (2 (lag2 -
/// lag1)) over all windows, which takes the elastic part (decorrelated within lag1) out; per
/// chain (its joints pooled), mean and standard error over the chains.
fn restructuring_rate(angles: &[Vec<Vec<f64>>], every_s: f64, (lag1, lag2): (usize, usize)) -> (f64, f64) {
    let msd = |s: &[f64], lag: usize| (0..s.len() - lag).map(|t| (s[t + lag] - s[t]).powi(2)).sum::<f64>() / (s.len() - lag) as f64;
    let per_chain: Vec<f64> = angles
        .iter()
        .map(|c| c.iter().map(|s| (msd(s, lag2) - msd(s, lag1)) / (2.0 * (lag2 - lag1) as f64 * every_s)).sum::<f64>() / c.len() as f64)
        .collect();
    mean_and_error(&per_chain)
}

/// Relative rolling mobility (rad/s per N m, free-draining Stokes drag) of the bond between
/// spheres `k` and `k + 1` of a straight planar chain of `length`, the two sides rigid and joined
/// at their contact point P. Written out for this geometry, apart from the code's subtree sums:
/// with P's velocity V (along y, the only one the rolling about z couples to) and the sides'
/// angular velocities, a sphere at x (from P) moves at V + Omega x, so the resistance is
/// [[Z, S_a, S_b], [S_a, J_a, 0], [S_b, 0, J_b]] (Z = sum zeta, S = sum zeta x,
/// J = sum zeta x^2 + zeta_r per sphere); equal and opposite torques give
/// omega_b - omega_a = (R^-1_aa + R^-1_bb - 2 R^-1_ab) tau.
fn straight_chain_bond_mobility(length: usize, k: usize) -> f64 {
    let (zeta, zeta_r) = (6.0 * PI * VISCOSITY * A, 8.0 * PI * VISCOSITY * A.powi(3));
    let side = |range: std::ops::Range<usize>| {
        let x = range.clone().map(|m| 2.0 * A * m as f64 - (2.0 * A * k as f64 + A));
        (zeta * x.clone().sum::<f64>(), zeta * x.map(|v| v * v).sum::<f64>() + zeta_r * range.len() as f64)
    };
    let ((sa, ja), (sb, jb)) = (side(0..k + 1), side(k + 1..length));
    let r = nalgebra::Matrix3::new(zeta * length as f64, sa, sb, sa, ja, 0.0, sb, 0.0, jb);
    let m = r.try_inverse().unwrap();
    m[(1, 1)] + m[(2, 2)] - 2.0 * m[(1, 2)]
}

#[test]
fn a_dimers_bond_rolls_at_the_pairs_counter_rotation() {
    // The straight-chain formula above at length 2 is the pure counter-rotation 2/gamma_r.
    let exact = 2.0 / (8.0 * PI * VISCOSITY * A.powi(3));
    assert!((straight_chain_bond_mobility(2, 0) / exact - 1.0).abs() < 1e-12);
}

/// Restructuring rate of planar chains of `length` (`chains` of them for 0.3 s, sampled every
/// 4 dt0, the coarsest step; lags 5 and 25 samples) at dt0/4, dt0 and 4 dt0, against the model:
/// a bond's rest orientation diffuses at kT F(b) m (m its branches' mobility), and a turning
/// angle is half the sum of its two bonds' rolling, so it restructures at kT F(b) (m_1 + m_2) / 4;
/// pooled over the joints as the measured rate is. The rate's standard error comes from the
/// spread of the chains' (independent) rates.
fn check_chain_restructuring(length: usize, chains: usize) {
    // The default critical displacement, 0.8 nm: theta_c = 3.2e-3 rad, well depth
    // b = k theta_c^2 / (2 kT) = 1.46 kT: cells this weakly adhesive restructure.
    let contact = "rolling = \"elastic_plastic\"";
    let dt0 = default_dt();
    let theta_c = 0.8e-9 / (0.5 * A);
    let depth = stiffness() * theta_c * theta_c / (2.0 * KT);
    let joints = length - 2;
    let pooled = (1..=joints).map(|j| straight_chain_bond_mobility(length, j - 1) + straight_chain_bond_mobility(length, j)).sum::<f64>() / joints as f64;
    let model = KT * plastic_diffusion_factor(depth, true) * pooled / 4.0;
    let pair = KT * plastic_diffusion_factor(depth, true) / (8.0 * PI * VISCOSITY * A.powi(3));
    let every_s = 4.0 * dt0;
    let lags = (5, 25);
    check_rates_at_three_steps(dt0, model, |dt| {
        let angles = turning_angles(chains, length, contact, dt, 0.3, every_s);
        let (rate, error) = restructuring_rate(&angles, every_s, lags);
        eprintln!(
            "chains of {length}, dt = {dt:.3e} s: restructuring rate {rate:.4} +- {error:.4} rad^2/s (model {model:.4}; with the pair's mobility {pair:.4}; b = {depth:.3})"
        );
        (rate, error)
    });
}

/// A rate and its standard error measured by `measure(dt)` at 0.25, 1 and 4 times the default
/// step `dt0`: each error below a tenth of its rate, the three rates within 3 combined standard
/// errors of each other, and the default step's within 3 standard errors of `model`.
fn check_rates_at_three_steps(dt0: f64, model: f64, mut measure: impl FnMut(f64) -> (f64, f64)) {
    let mut rates = Vec::new();
    for factor in [0.25, 1.0, 4.0] {
        let (rate, error) = measure(factor * dt0);
        assert!(error < 0.1 * rate, "standard error {error} of rate {rate} too large");
        rates.push((rate, error));
    }
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let ((ra, ea), (rb, eb)) = (rates[a], rates[b]);
        assert!((ra - rb).abs() < 3.0 * ea.hypot(eb), "rates {ra} +- {ea} and {rb} +- {eb} differ");
    }
    let (rate, error) = rates[1];
    assert!((rate - model).abs() < 3.0 * error, "rate {rate} +- {error} at the default step, model {model}");
}

#[test]
fn a_planar_chain_restructures_at_the_same_rate_at_three_steps() {
    // Chains of 4: each bond's branches are 1 and 3, or 2 and 2, spheres: 0.39 times the rate
    // the pairs' own mobility (2/gamma_r per bond) would give.
    check_chain_restructuring(4, 25);
}

#[test]
fn a_long_chain_restructures_at_its_branches_rate_at_three_steps() {
    // Chains of 8: the inner bonds swing branches of 3 to 4 spheres, whose drag slows their
    // rolling to 0.05-0.24 of the pair's rate (pooled 0.13).
    check_chain_restructuring(8, 16);
}

/// Directions of the bonds of `chains` straight 3D chains of `length` spheres ([`run_chains`]),
/// each in the body frame of its first sphere: per chain, per bond, the series of unit vectors.
fn body_frame_bond_directions(chains: usize, length: usize, contact: &str, dt: f64, duration: f64, every_s: f64) -> Vec<Vec<Vec<Vec3>>> {
    let mut directions = vec![vec![Vec::new(); length - 1]; chains];
    run_chains(chains, length, contact, dt, duration, every_s, false, |w, start| {
        let d = w.displacements();
        for (c, chain) in directions.iter_mut().enumerate() {
            for (bond, series) in chain.iter_mut().enumerate() {
                let k = c * length + bond;
                let [qw, qx, qy, qz] = w.orientation(k);
                let frame = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz));
                let line = (start[k + 1] + d[k + 1] - start[k] - d[k]).normalize();
                series.push(frame.inverse_transform_vector(&line));
            }
        }
    });
    directions
}

#[test]
fn a_3d_chain_restructures_at_its_branches_rate_at_three_steps() {
    // Chains of 4 in 3D, the default critical displacement (b = 1.46): each bond's direction in
    // its first sphere's body frame diffuses at kT F(b) m (two components; the module doc), F
    // the two-component factor and m the straight chain's branch mobility (the axial twist,
    // held, does not couple to rolling on the chain's axis). 27 chains for 0.3 s sampled every
    // 4 dt0, lags 5 and 25 samples; standard error from the spread of the chains' rates.
    let (length, chains) = (4, 27);
    let contact = "rolling = \"elastic_plastic\"";
    let dt0 = default_dt();
    let theta_c = 0.8e-9 / (0.5 * A);
    let depth = stiffness() * theta_c * theta_c / (2.0 * KT);
    let mean_m = (0..length - 1).map(|k| straight_chain_bond_mobility(length, k)).sum::<f64>() / (length - 1) as f64;
    let model = KT * plastic_diffusion_factor(depth, false) * mean_m;
    let every_s = 4.0 * dt0;
    let (lag1, lag2) = (5, 25);
    check_rates_at_three_steps(dt0, model, |dt| {
        let directions = body_frame_bond_directions(chains, length, contact, dt, 0.3, every_s);
        let msd = |s: &[Vec3], lag: usize| (0..s.len() - lag).map(|t| (s[t + lag] - s[t]).norm_squared()).sum::<f64>() / (s.len() - lag) as f64;
        let per_chain: Vec<f64> = directions
            .iter()
            .map(|c| c.iter().map(|s| (msd(s, lag2) - msd(s, lag1)) / ((lag2 - lag1) as f64 * every_s)).sum::<f64>() / c.len() as f64)
            .collect();
        let (rate, error) = mean_and_error(&per_chain);
        eprintln!("3D chains of {length}, dt = {dt:.3e} s: bond direction diffusion {rate:.4} +- {error:.4} rad^2/s (model kT F(b) m = {model:.4}, b = {depth:.3})");
        (rate, error)
    });
}

/// Long-time diffusion of a finely stepped elastic-plastic bond with `components` rolling
/// components, in units kT = k = gamma = 1 (relaxation time 1, D = 1): u steps by
/// Euler-Maruyama at `h`, and where |u| passes theta_c the rest orientation takes the excess
/// (u is put back on the circle of radius theta_c, radially). The total angle's diffusion per
/// component is (MSD(25) - MSD(5)) / 40 (the bounded elastic part cancels), MSDs over all origins
/// of a 1.2e5-long run sampled every unit, in 10 segments whose spread gives the standard error.
fn finely_stepped_plastic_diffusion(depth: f64, components: usize, h: f64, seed: u64) -> (f64, f64) {
    let theta_c = (2.0 * depth).sqrt();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let per_unit = (1.0 / h).round() as usize;
    let (mut u, mut rest) = ([0.0f64; 2], [0.0f64; 2]);
    let noise = (2.0 * h).sqrt();
    let (segments, length) = (10, 12_000);
    let mut rates = Vec::with_capacity(segments);
    for _ in 0..segments {
        let mut series = Vec::with_capacity(length);
        for _ in 0..length {
            for _ in 0..per_unit {
                for c in &mut u[..components] {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    *c += -*c * h + noise * z;
                }
                let size = u[..components].iter().map(|c| c * c).sum::<f64>().sqrt();
                if size > theta_c {
                    let keep = theta_c / size;
                    for c in 0..components {
                        rest[c] += u[c] * (1.0 - keep);
                        u[c] *= keep;
                    }
                }
            }
            series.push([rest[0] + u[0], rest[1] + u[1]]);
        }
        let msd = |lag: usize| {
            let sum: f64 = (0..length - lag).map(|t| (0..components).map(|c| (series[t + lag][c] - series[t][c]).powi(2)).sum::<f64>()).sum();
            sum / ((length - lag) * components) as f64
        };
        rates.push((msd(25) - msd(5)) / 40.0);
    }
    mean_and_error(&rates)
}

#[test]
fn plastic_rolling_diffusion_matches_a_finely_stepped_elastic_plastic_bond() {
    // At h = 1e-3 and 2.5e-4 relaxation times, extrapolated to h = 0 (the projection misses
    // crossings within a step: an O(sqrt h) error, -6 % at h = 1e-3 for b = 0.5), against F(b):
    // one component (planar) and two (the tangent plane in 3D, whose F comes from an ODE).
    // Standard error of the extrapolation 2-4 %.
    for (components, planar) in [(1, true), (2, false)] {
        for depth in [0.5f64, 1.5] {
            let (coarse, ce) = finely_stepped_plastic_diffusion(depth, components, 1e-3, 1);
            let (fine, fe) = finely_stepped_plastic_diffusion(depth, components, 2.5e-4, 2);
            let extrapolated = 2.0 * fine - coarse;
            let error = (2.0 * fe).hypot(ce);
            let f = plastic_diffusion_factor(depth, planar);
            eprintln!(
                "{components} component(s), b = {depth}: D_eff {coarse:.4} +- {ce:.4} (h 1e-3), {fine:.4} +- {fe:.4} (h 2.5e-4), extrapolated {extrapolated:.4} +- {error:.4}; F(b) = {f:.4}"
            );
            assert!(error < 0.06 * f, "b = {depth}: standard error {error} too large");
            assert!((extrapolated - f).abs() < 4.0 * error, "{components} components, b = {depth}: D_eff {extrapolated} +- {error}, F(b) {f}");
        }
    }
}
