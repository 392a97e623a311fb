//! Free Brownian motion against its closed forms (README, "Validation and benchmarks"): MSD per axis 2 D t in the
//! overdamped limit, 2 D [t - tau_m (1 - exp(-t/tau_m))] and <v_x^2> = kT/m with inertia
//! resolved, and the orientation correlation exp(-2 D_r t) of rotational diffusion.

use super::scenes::{DENSITY, RADIUS, TEMPERATURE, VISCOSITY, dilute, world_with};
use super::{CaseResult, mean_and_error};
use crate::constants::BOLTZMANN;
use crate::engine::World;
use crate::error::Result;
use crate::geom::Vec3;
use std::f64::consts::PI;

fn diffusion_coefficient() -> f64 {
    BOLTZMANN * TEMPERATURE / (6.0 * PI * VISCOSITY * RADIUS)
}

fn mass() -> f64 {
    DENSITY * 4.0 / 3.0 * PI * RADIUS.powi(3)
}

fn momentum_relaxation_time() -> f64 {
    mass() / (6.0 * PI * VISCOSITY * RADIUS)
}

/// Langevin MSD per axis after time t.
fn langevin_msd(t: f64) -> f64 {
    let tau = momentum_relaxation_time();
    2.0 * diffusion_coefficient() * (t - tau * (1.0 - (-t / tau).exp()))
}

fn statistical_reason(err: f64, reference: f64, what: &str) -> String {
    format!("{what}; standard error of the mean {:.2} %", 100.0 * err / reference)
}

/// Squared displacements per axis over consecutive windows of `lag` steps (independent: Markov increments).
fn window_samples(world: &mut World, windows: usize, lag: usize, axes: &[usize]) -> Result<Vec<f64>> {
    let mut samples = Vec::new();
    for _ in 0..windows {
        let start: Vec<Vec3> = world.displacements().to_vec();
        for _ in 0..lag {
            world.step()?;
        }
        for (d, s) in world.displacements().iter().zip(&start) {
            for &a in axes {
                samples.push((d[a] - s[a]).powi(2));
            }
        }
    }
    Ok(samples)
}

/// MSD at dt = auto (dt >> tau_m), 3D and planar.
pub fn overdamped_msd(quick: bool) -> Result<Vec<CaseResult>> {
    // Samples: n x axes x 10 windows of chi-square(1) variables (relative spread sqrt 2):
    // 30000 (quick, 3D) give 0.8 %, 122880 give 0.4 %: tolerances are 5 standard errors.
    let (n, tolerance) = if quick { (1000, 0.04) } else { (4096, 0.02) };
    let mut out = Vec::new();
    for planar in [false, true] {
        let (scene, positions) = dilute(n, planar, None, "")?;
        let mut world = world_with(&scene, positions, RADIUS)?;
        let lag = 10;
        let axes: &[usize] = if planar { &[0, 1] } else { &[0, 1, 2] };
        let samples = window_samples(&mut world, 10, lag, axes)?;
        let (msd, err) = mean_and_error(&samples);
        let reference = langevin_msd(lag as f64 * world.dt());
        out.push(CaseResult {
            case: format!("msd_overdamped_{}", if planar { "planar" } else { "3d" }),
            reference,
            measured: msd,
            tolerance,
            reason: statistical_reason(err, reference, &format!("{} samples, 5 standard errors", samples.len())),
        });
    }
    Ok(out)
}

/// MSD over one tau_m and <v_x^2> at dt = tau_m/20.
pub fn inertial_msd_and_equipartition(quick: bool) -> Result<Vec<CaseResult>> {
    // MSD: n x 3 x windows samples, chi-square(1) spread: quick 1000 x 3 x 5 = 15000 -> 1.2 %
    // (tolerance 6 %), full 4096 x 3 x 10 -> 0.4 % (2 %). <v^2>: the same particles every half
    // tau_m, correlated over tau_m: several times more effective samples, tolerance half the MSD's.
    let (n, windows, tolerance) = if quick { (1000, 5, 0.06) } else { (4096, 10, 0.02) };
    let tau = momentum_relaxation_time();
    let dt = tau / 20.0;
    let (scene, positions) = dilute(n, false, Some(dt), "")?;
    let mut world = world_with(&scene, positions, RADIUS)?;
    for _ in 0..200 {
        world.step()?;
    }
    let mut msd_samples = Vec::new();
    let mut v2_samples = Vec::new();
    for _ in 0..windows {
        let start: Vec<Vec3> = world.displacements().to_vec();
        for k in 0..100 {
            world.step()?;
            if k == 19 {
                for (d, s) in world.displacements().iter().zip(&start) {
                    for a in 0..3 {
                        msd_samples.push((d[a] - s[a]).powi(2));
                    }
                }
            }
            if k % 10 == 0 {
                v2_samples.extend(world.velocities().iter().map(|v| v.norm_squared() / 3.0));
            }
        }
    }
    let (msd, err) = mean_and_error(&msd_samples);
    let reference = langevin_msd(20.0 * dt);
    let (v2, v2_err) = mean_and_error(&v2_samples);
    let kt_over_m = BOLTZMANN * TEMPERATURE / mass();
    Ok(vec![
        CaseResult {
            case: "msd_inertial_3d".into(),
            reference,
            measured: msd,
            tolerance,
            reason: statistical_reason(err, reference, &format!("{} samples at t = tau_m, 5 standard errors", msd_samples.len())),
        },
        CaseResult {
            case: "equipartition_v2_3d".into(),
            reference: kt_over_m,
            measured: v2,
            tolerance: tolerance / 2.0,
            reason: statistical_reason(
                v2_err,
                kt_over_m,
                "samples half a tau_m apart (naive error shown; correlation over tau_m doubles it)",
            ),
        },
    ])
}

/// The body axes of a unit quaternion [w, x, y, z].
fn body_axes(q: [f64; 4]) -> [Vec3; 3] {
    let [w, x, y, z] = q;
    [
        Vec3::new(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        Vec3::new(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        Vec3::new(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)),
    ]
}

/// 1 - <u(t).u(0)> against 1 - exp(-2 D_r t) at 2 D_r t = 0.2, 3D.
pub fn rotational_diffusion(quick: bool) -> Result<Vec<CaseResult>> {
    // 1 - u.u has a relative spread of about 1 per particle and window: quick 1000 x 5 -> 1.4 %
    // (tolerance 7 %), full 4096 x 5 -> 0.7 % (4 %).
    let (n, tolerance) = if quick { (1000, 0.07) } else { (4096, 0.04) };
    let dr = BOLTZMANN * TEMPERATURE / (8.0 * PI * VISCOSITY * RADIUS.powi(3));
    let dt = 1e-3;
    let lag = (0.1 / dr / dt).round() as usize;
    let (scene, positions) = dilute(n, false, Some(dt), "")?;
    let mut world = world_with(&scene, positions, RADIUS)?;
    let mut samples = Vec::new();
    for _ in 0..5 {
        let start: Vec<[Vec3; 3]> = (0..world.len()).map(|i| body_axes(world.orientation(i))).collect();
        for _ in 0..lag {
            world.step()?;
        }
        for (i, s) in start.iter().enumerate() {
            let now = body_axes(world.orientation(i));
            let c: f64 = (0..3).map(|k| now[k].dot(&s[k])).sum::<f64>() / 3.0;
            samples.push(1.0 - c);
        }
    }
    let (decorrelation, err) = mean_and_error(&samples);
    let reference = 1.0 - (-2.0 * dr * lag as f64 * dt).exp();
    Ok(vec![CaseResult {
        case: "rotational_diffusion_3d".into(),
        reference,
        measured: decorrelation,
        tolerance,
        reason: statistical_reason(err, reference, &format!("{} particle-windows, 5 standard errors", samples.len())),
    }])
}
