//! Free Brownian motion against its closed forms (physics.md): translational MSD in the
//! overdamped and inertial regimes, equipartition, rotational diffusion, planar motion.

mod common;

use common::{lattice, mean_and_error, scene, world_with};
use flocdem::constants::BOLTZMANN;
use flocdem::geom::Vec3;
use std::f64::consts::PI;

const RADIUS: f64 = 0.5e-6;
const DENSITY: f64 = 1050.0;
const MU: f64 = 0.89e-3;
const T: f64 = 298.15;

/// A periodic box holding `n` particles on a lattice 40 radii apart: no two meet within a test.
fn dilute_scene(n: usize, planar: bool, dt: Option<f64>, steps: u64) -> (flocdem::scene::ResolvedScene, Vec<Vec3>) {
    let spacing = 40.0 * RADIUS;
    let positions = lattice(n, spacing, planar);
    let per_side = if planar { (n as f64).sqrt().ceil() } else { (n as f64).cbrt().ceil() };
    let edge = per_side * spacing;
    let size = if planar { format!("[{edge:e}, {edge:e}]") } else { format!("[{edge:e}, {edge:e}, {edge:e}]") };
    let dt = dt.map_or("\"auto\"".to_string(), |d| format!("{d:e}"));
    let text = format!(
        r#"
        [[species]]
        volume_fraction = 1e-5
        radius = {RADIUS:e}
        density = {DENSITY}
        [fluid]
        viscosity = {MU:e}
        temperature = {T}
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        size = {size}
        [run]
        dt = {dt}
        steps = {steps}
        seed = 7
        "#
    );
    (scene(&text), positions)
}

fn diffusion_coefficient() -> f64 {
    BOLTZMANN * T / (6.0 * PI * MU * RADIUS)
}

fn momentum_relaxation_time() -> f64 {
    DENSITY * 4.0 / 3.0 * PI * RADIUS.powi(3) / (6.0 * PI * MU * RADIUS)
}

/// Squared displacement per axis over consecutive windows of `lag` steps, one sample per particle,
/// axis and window: windows are independent (Markov increments).
fn window_samples(world: &mut flocdem::engine::World, windows: usize, lag: usize, axes: &[usize]) -> Vec<f64> {
    let mut samples = Vec::new();
    for _ in 0..windows {
        let start: Vec<Vec3> = world.displacements().to_vec();
        for _ in 0..lag {
            world.step().unwrap();
        }
        for (d, s) in world.displacements().iter().zip(&start) {
            for &a in axes {
                samples.push((d[a] - s[a]).powi(2));
            }
        }
    }
    samples
}

#[test]
fn overdamped_msd_matches_two_d_t() {
    // 4096 particles x 3 axes x 10 windows: the mean of 122880 chi-square(1) samples has a 0.40 %
    // relative standard error, so the 2 % tolerance is 5 standard errors.
    let (scene, positions) = dilute_scene(4096, false, None, 1000);
    let mut world = world_with(&scene, positions, RADIUS);
    let dt = world.dt();
    let tau = momentum_relaxation_time();
    assert!(dt > 1000.0 * tau, "this test is about dt >> m/gamma");
    world.step().unwrap();
    let lag = 10;
    let samples = window_samples(&mut world, 10, lag, &[0, 1, 2]);
    let (msd, err) = mean_and_error(&samples);
    let t = lag as f64 * dt;
    let expected = 2.0 * diffusion_coefficient() * (t - tau * (1.0 - (-t / tau).exp()));
    assert!(err < 0.005 * expected, "statistical error {err} is small against the tolerance");
    assert!((msd / expected - 1.0).abs() < 0.02, "MSD per axis {msd:e}, expected {expected:e}");
}

#[test]
fn inertial_msd_and_equipartition_match_langevin() {
    // dt = tau/20 resolves inertia. After 10 tau of equilibration, windows of 5 tau each give one
    // sample of the displacement over 1 tau per particle and axis (velocity memory e^-5 between
    // windows). 4096 x 3 x 10 samples: 0.4 % standard error against a 2 % tolerance.
    let tau = momentum_relaxation_time();
    let dt = tau / 20.0;
    let (scene, positions) = dilute_scene(4096, false, Some(dt), 10_000);
    let mut world = world_with(&scene, positions, RADIUS);
    for _ in 0..200 {
        world.step().unwrap();
    }
    let mass = DENSITY * 4.0 / 3.0 * PI * RADIUS.powi(3);
    let kt_over_m = BOLTZMANN * T / mass;
    let mut msd_samples = Vec::new();
    let mut v2_sum = 0.0;
    let mut v2_count = 0usize;
    for _ in 0..10 {
        let start: Vec<Vec3> = world.displacements().to_vec();
        for k in 0..100 {
            world.step().unwrap();
            if k == 19 {
                for (d, s) in world.displacements().iter().zip(&start) {
                    for a in 0..3 {
                        msd_samples.push((d[a] - s[a]).powi(2));
                    }
                }
            }
            // Every 10th step (half a tau apart) for <v^2>.
            if k % 10 == 0 {
                for v in world.velocities() {
                    v2_sum += v.norm_squared() / 3.0;
                    v2_count += 1;
                }
            }
        }
    }
    let (msd, err) = mean_and_error(&msd_samples);
    let t = 20.0 * dt;
    let expected = 2.0 * diffusion_coefficient() * (t - tau * (1.0 - (-t / tau).exp()));
    assert!(err < 0.005 * expected);
    assert!((msd / expected - 1.0).abs() < 0.02, "MSD per axis {msd:e}, Langevin {expected:e}");
    // <v^2> from 12288 components x 100 times, correlated over tau: >= 3e5 effective samples, 0.3 %.
    let v2 = v2_sum / v2_count as f64;
    assert!((v2 / kt_over_m - 1.0).abs() < 0.02, "<v_x^2> = {v2:e}, kT/m = {kt_over_m:e}");
}

/// The body x, y and z axes of a unit quaternion [w, x, y, z].
fn body_axes(q: [f64; 4]) -> [Vec3; 3] {
    let [w, x, y, z] = q;
    [
        Vec3::new(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        Vec3::new(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        Vec3::new(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
    ]
}

#[test]
fn rotational_diffusion_decorrelates_orientation_as_exp_minus_two_dr_t() {
    // <u(t).u(0)> = exp(-2 D_r t) in 3D. At 2 D_r t = 0.2, 1 - u.u has a relative spread of about 1
    // per sample; 4096 particles x 5 windows (x 3 correlated axes, not counted) give a 1.4 %
    // relative standard error of 1 - <u.u>, against a 4 % tolerance on it (0.7 % on <u.u>).
    let dr = BOLTZMANN * T / (8.0 * PI * MU * RADIUS.powi(3));
    let dt = 1e-3;
    let lag = (0.1 / dr / dt).round() as usize;
    let (scene, positions) = dilute_scene(4096, false, Some(dt), 10_000);
    let mut world = world_with(&scene, positions, RADIUS);
    let mut samples = Vec::new();
    for _ in 0..5 {
        let start: Vec<[Vec3; 3]> = (0..world.len()).map(|i| body_axes(world.orientation(i))).collect();
        for _ in 0..lag {
            world.step().unwrap();
        }
        for (i, s) in start.iter().enumerate() {
            let now = body_axes(world.orientation(i));
            let c: f64 = (0..3).map(|k| now[k].dot(&s[k])).sum::<f64>() / 3.0;
            samples.push(1.0 - c);
        }
    }
    let (decorrelation, err) = mean_and_error(&samples);
    let expected = 1.0 - (-2.0 * dr * lag as f64 * dt).exp();
    assert!(err < 0.015 * expected, "standard error {err} vs expected {expected}");
    assert!((decorrelation / expected - 1.0).abs() < 0.04, "1 - <u.u> = {decorrelation}, expected {expected}");
}

#[test]
fn planar_scene_keeps_particles_in_the_plane_and_diffuses_in_two_dimensions() {
    // Gravity along -z and rotational noise must not move anything out of z = 0. MSD per axis
    // over x and y: 4096 x 2 x 10 samples, 0.5 % standard error, 2 % tolerance.
    let (mut scene, positions) = dilute_scene(4096, true, None, 1000);
    scene.gravity.enabled = true;
    let mut world = world_with(&scene, positions, RADIUS);
    let lag = 10;
    let samples = window_samples(&mut world, 10, lag, &[0, 1]);
    for (i, p) in world.positions().iter().enumerate() {
        assert_eq!(p.z, 0.0, "particle {i} left the plane");
        let w = world.angular_velocities()[i];
        assert_eq!((w.x, w.y), (0.0, 0.0), "particle {i} rotates out of the plane");
        assert_eq!(world.velocities()[i].z, 0.0);
    }
    let (msd, _) = mean_and_error(&samples);
    let expected = 2.0 * diffusion_coefficient() * lag as f64 * world.dt();
    assert!((msd / expected - 1.0).abs() < 0.02, "MSD per axis {msd:e}, expected {expected:e}");
}
