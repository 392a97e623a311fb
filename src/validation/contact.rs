//! Contacts through Rapier's solver: head-on restitution equals the set coefficient; a pair
//! pressed by a constant force holds a steady overlap whose contact force balances the load.
//! The explicit spring-dashpot contact (`model = "spring_dashpot"`): head-on restitution and
//! contact time against the linear closed forms of [`crate::theory::contact`].

use super::CaseResult;
use super::scenes::{DENSITY, RADIUS, VISCOSITY, scene, world_with};
use crate::error::{Error, Result};
use crate::forces::{ForceContext, ForceModel};
use crate::geom::Vec3;
use std::f64::consts::PI;

/// Equal and opposite constant forces on particles 0 and 1 along x.
struct Squeeze(f64);

impl ForceModel for Squeeze {
    fn name(&self) -> &'static str {
        "validation_squeeze"
    }

    fn accumulate(&mut self, _ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        forces[0].x += self.0;
        forces[1].x -= self.0;
    }
}

fn pair_scene(extra: &str, planar: bool) -> Result<crate::scene::ResolvedScene> {
    let size = if planar { "[2e-5, 2e-5]" } else { "[2e-5, 2e-5, 2e-5]" };
    scene(&format!(
        r#"
        [[species]]
        radius = {RADIUS:e}
        density = 1050.0
        volume_fraction = 1e-3
        [brownian]
        enabled = false
        rotational = false
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "walls"
        size = {size}
        {extra}
        "#
    ))
}

/// Restitution of a head-on impact at e = 0.3 and 0.9 (inertial: viscosity 1e-9 Pa s).
pub fn head_on_restitution() -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    for e in [0.3, 0.9] {
        let s = pair_scene(&format!("[fluid]\nviscosity = 1e-9\n[contact]\nrestitution = {e}\n[run]\ndt = 1e-7\nsteps = 100"), true)?;
        let c = Vec3::new(1e-5, 1e-5, 0.0);
        let gap = 2e-9;
        let mut world = world_with(
            &s,
            vec![c - Vec3::new(RADIUS + gap / 2.0, 0.0, 0.0), c + Vec3::new(RADIUS + gap / 2.0, 0.0, 0.0)],
            RADIUS,
        )?;
        let v0 = 1e-3;
        world.set_velocity(0, Vec3::new(v0, 0.0, 0.0));
        world.set_velocity(1, Vec3::new(-v0, 0.0, 0.0));
        let mut measured = f64::NAN;
        for _ in 0..100 {
            let rel = world.velocities()[1].x - world.velocities()[0].x;
            world.step()?;
            let after = world.velocities()[1].x - world.velocities()[0].x;
            if rel < 0.0 && after >= 0.0 {
                measured = -after / rel;
                break;
            }
        }
        out.push(CaseResult {
            case: format!("restitution_e{e}"),
            reference: e,
            measured,
            tolerance: 1e-3,
            reason: "deterministic; Rapier's impulse solver meets the set value to 4 digits, drag changes the speed by 1e-6".into(),
        });
    }
    out.extend(spring_dashpot_impacts()?);
    Ok(out)
}

/// Normal stiffness of the spring-dashpot cases, N/m: undamped contact time 5.2e-7 s for RADIUS.
const SPRING_STIFFNESS: f64 = 1e-2;

/// Head-on impacts under the spring-dashpot contact at e = 0.3, 0.6, 0.9 (planar, viscosity
/// 1e-9 Pa s: m/gamma = 0.06 s, vacuum-like), at the auto step t_c0/50: restitution and contact
/// time against e and pi/(omega_0 sqrt(1 - zeta^2)), omega_0 = sqrt(k/m*).
pub fn spring_dashpot_impacts() -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    for e in [0.3, 0.6, 0.9] {
        let s = pair_scene(
            &format!(
                "[fluid]\nviscosity = 1e-9\n[contact]\nmodel = \"spring_dashpot\"\nstiffness = {SPRING_STIFFNESS:e}\nrestitution = {e}\nrolling_friction = 0.0\n[run]\nsteps = 1000"
            ),
            true,
        )?;
        let c = Vec3::new(1e-5, 1e-5, 0.0);
        let gap = 2e-9;
        let mut world = world_with(
            &s,
            vec![c - Vec3::new(RADIUS + gap / 2.0, 0.0, 0.0), c + Vec3::new(RADIUS + gap / 2.0, 0.0, 0.0)],
            RADIUS,
        )?;
        let v0 = 1e-3;
        world.set_velocity(0, Vec3::new(v0, 0.0, 0.0));
        world.set_velocity(1, Vec3::new(-v0, 0.0, 0.0));
        let dt = world.dt();
        let overlap = |p: &[Vec3]| 2.0 * RADIUS - (p[1] - p[0]).norm();
        let (mut t_in, mut t_out, mut before) = (f64::NAN, f64::NAN, f64::NAN);
        let (mut restitution, mut last) = (f64::NAN, overlap(world.positions()));
        for step in 0..5000 {
            let v = world.velocities()[1].x - world.velocities()[0].x;
            world.step()?;
            let now = overlap(world.positions());
            // Entry and exit from the overlap linear between the ends of a step.
            if last <= 0.0 && now > 0.0 && t_in.is_nan() {
                t_in = dt * (step as f64 - last / (now - last));
                before = v;
            }
            if last > 0.0 && now <= 0.0 && !t_in.is_nan() {
                t_out = dt * (step as f64 + last / (last - now));
            }
            last = now;
            if !t_out.is_nan() && now < -2.0 * v0 * dt {
                restitution = -(world.velocities()[1].x - world.velocities()[0].x) / before;
                break;
            }
        }
        let mass = DENSITY * 4.0 / 3.0 * PI * RADIUS.powi(3);
        let zeta = crate::theory::contact::damping_ratio(e);
        let omega_0 = (SPRING_STIFFNESS / (mass / 2.0)).sqrt();
        let reason = "deterministic; second-order update at t_c0/50: measured within 0.4 % of e, 0.1 % of t_c (forces/spring_dashpot.rs); the issue's bound";
        out.push(CaseResult { case: format!("spring_dashpot_restitution_e{e}"), reference: e, measured: restitution, tolerance: 0.02, reason: reason.into() });
        out.push(CaseResult {
            case: format!("spring_dashpot_contact_time_e{e}"),
            reference: PI / (omega_0 * (1.0 - zeta * zeta).sqrt()),
            measured: t_out - t_in,
            tolerance: 0.02,
            reason: reason.into(),
        });
    }
    Ok(out)
}

/// A pair pressed by F = 0.02 r gamma/dt: normal force against the load, overlap steadiness.
pub fn steady_contact_under_load() -> Result<Vec<CaseResult>> {
    let s = pair_scene("[run]\ndt = 1e-4\nduration = 0.1", false)?;
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let mut world = world_with(&s, vec![c - Vec3::new(RADIUS, 0.0, 0.0), c + Vec3::new(RADIUS, 0.0, 0.0)], RADIUS)?;
    let gamma = 6.0 * PI * VISCOSITY * RADIUS;
    let f = 0.02 * RADIUS * gamma / world.dt();
    world.add_model(Box::new(Squeeze(f)));
    let mut overlaps = Vec::new();
    for _ in 0..400 {
        world.step()?;
        overlaps.push(2.0 * RADIUS - (world.positions()[1] - world.positions()[0]).norm());
    }
    let last = &overlaps[300..];
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    let spread = last.iter().map(|o| (o - mean).abs()).fold(0.0, f64::max);
    let normal_force = world
        .contacts()
        .first()
        .map(|c| c.normal_force)
        .ok_or_else(|| Error::Runtime("steady contact: the pressed pair is not in contact".into()))?;
    let drift_per_step = f * world.dt() / gamma;
    Ok(vec![
        CaseResult {
            case: "steady_contact_force_balance".into(),
            reference: f,
            measured: normal_force,
            tolerance: 1e-3,
            reason: "deterministic; the solver's impulse balances the load to its convergence".into(),
        },
        CaseResult {
            case: "steady_contact_overlap_over_step_drift".into(),
            reference: 0.0,
            measured: mean / drift_per_step,
            tolerance: 0.05,
            reason: "overlap held below 5 % of the load's drift per step (absolute; reference 0)".into(),
        },
        CaseResult {
            case: "steady_contact_overlap_variation".into(),
            reference: 0.0,
            measured: spread / mean,
            tolerance: 1e-6,
            reason: "steady: largest deviation over the last 100 steps relative to the mean overlap (absolute)".into(),
        },
    ])
}
