//! Contacts through Rapier's solver and the caps set from the physics: restitution, a steady
//! overlap under load, overlap push-out, rolling resistance, and no clipping of fast motion.

mod common;

use common::{ConstantForce, scene, world_with};
use flocdem::geom::Vec3;
use std::f64::consts::PI;

const R: f64 = 0.5e-6;

fn pair_scene(extra: &str, planar: bool) -> flocdem::scene::ResolvedScene {
    let size = if planar { "[2e-5, 2e-5]" } else { "[2e-5, 2e-5, 2e-5]" };
    scene(&format!(
        r#"
        [[species]]
        radius = {R:e}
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

fn centre() -> Vec3 {
    Vec3::new(1e-5, 1e-5, 0.0)
}

fn head_on_restitution(e: f64) -> f64 {
    // Viscosity 1e-9 Pa s: tau = m/gamma = 0.065 s, so drag changes the speed by 1e-6 over the
    // 20 steps of approach and the impact is purely inertial.
    let s = pair_scene(
        &format!("[fluid]\nviscosity = 1e-9\n[contact]\nrestitution = {e}\n[run]\ndt = 1e-7\nsteps = 100"),
        true,
    );
    let c = centre();
    let gap = 2e-9;
    let mut world = world_with(&s, vec![c - Vec3::new(R + gap / 2.0, 0.0, 0.0), c + Vec3::new(R + gap / 2.0, 0.0, 0.0)], R);
    let v0 = 1e-3;
    world.set_velocity(0, Vec3::new(v0, 0.0, 0.0));
    world.set_velocity(1, Vec3::new(-v0, 0.0, 0.0));
    let mut before = 0.0;
    for _ in 0..100 {
        let rel = world.velocities()[1].x - world.velocities()[0].x;
        world.step().unwrap();
        let after = world.velocities()[1].x - world.velocities()[0].x;
        if rel < 0.0 && after >= 0.0 {
            before = rel;
            return -after / before;
        }
    }
    panic!("no impact within 100 steps (last relative velocity {before})");
}

#[test]
fn head_on_impact_restitution_equals_the_set_value() {
    for e in [0.3, 0.9] {
        let measured = head_on_restitution(e);
        assert!((measured - e).abs() < 1e-3 * e, "set {e}, measured {measured}");
    }
}

#[test]
fn pair_pressed_by_a_constant_force_holds_a_steady_small_overlap() {
    // Overdamped at the default step: each step the force would close the gap by F dt/gamma;
    // the contact holds it at a fraction of that, the same every step.
    let s = pair_scene("[run]\ndt = 1e-4\nduration = 0.1", false);
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let mut world = world_with(&s, vec![c - Vec3::new(R, 0.0, 0.0), c + Vec3::new(R, 0.0, 0.0)], R);
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let f = 0.02 * R * gamma / world.dt();
    world.add_model(Box::new(ConstantForce {
        on: vec![(0, Vec3::new(f, 0.0, 0.0), Vec3::zeros()), (1, Vec3::new(-f, 0.0, 0.0), Vec3::zeros())],
    }));
    let mut overlaps = Vec::new();
    for _ in 0..400 {
        world.step().unwrap();
        let d = (world.positions()[1] - world.positions()[0]).norm();
        overlaps.push(2.0 * R - d);
    }
    let last = &overlaps[300..];
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    let spread = last.iter().map(|o| (o - mean).abs()).fold(0.0, f64::max);
    let drift_per_step = f * world.dt() / gamma;
    assert!(mean > 0.0 && mean < 0.05 * drift_per_step, "overlap {mean:e} vs drift per step {drift_per_step:e}");
    assert!(spread < 1e-6 * mean, "overlap varies by {spread:e} around {mean:e}");
    // Equal and opposite: the pair's centre stays put.
    let mid = (world.positions()[0] + world.positions()[1]) / 2.0;
    assert!((mid - c).norm() < 1e-12 * R);
    // The contact's normal force balances the load.
    let contact = world.contacts().first().expect("the pair is in contact");
    assert!((contact.normal_force / f - 1.0).abs() < 1e-3, "normal force {:e} vs load {f:e}", contact.normal_force);
}

#[test]
fn initial_overlap_is_pushed_out_within_a_few_steps() {
    // The corrective-speed cap is 0.1 r per step. Rapier's default (3 length units/s, here
    // 3 r/s) would push 3e-4 r per step and take about 40 steps for this 1.25 % overlap.
    let s = pair_scene("[run]\ndt = 1e-4\nduration = 0.01", false);
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let overlap = 0.0125 * R;
    let mut world = world_with(&s, vec![c - Vec3::new(R - overlap / 2.0, 0.0, 0.0), c + Vec3::new(R - overlap / 2.0, 0.0, 0.0)], R);
    let ip = world.integration_parameters();
    assert!(ip.max_corrective_velocity() * world.dt() >= 0.1 * R * 0.999);
    for _ in 0..5 {
        world.step().unwrap();
    }
    let d = (world.positions()[1] - world.positions()[0]).norm();
    assert!(2.0 * R - d < 1e-3 * R, "overlap left: {:e} m", 2.0 * R - d);
}

/// Relative rolling rate of a pair pressed by `load` under opposite torques `torque` about z.
fn rolling_rate(torque_over_limit: f64) -> (f64, f64) {
    let mu_r = 0.1;
    let s = pair_scene(&format!("[contact]\nrolling_friction = {mu_r}\n[run]\ndt = 1e-4\nduration = 0.1"), false);
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let mut world = world_with(&s, vec![c - Vec3::new(R, 0.0, 0.0), c + Vec3::new(R, 0.0, 0.0)], R);
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let load = 0.01 * R * gamma / world.dt();
    let limit = mu_r * (R / 2.0) * load;
    let t = torque_over_limit * limit;
    world.add_model(Box::new(ConstantForce {
        on: vec![(0, Vec3::new(load, 0.0, 0.0), Vec3::new(0.0, 0.0, t)), (1, Vec3::new(-load, 0.0, 0.0), Vec3::new(0.0, 0.0, -t))],
    }));
    // Let the contact and its normal force settle, then measure rotation about z.
    for _ in 0..50 {
        world.step().unwrap();
    }
    let angle = |w: &flocdem::engine::World, i: usize| {
        let q = w.orientation(i);
        2.0 * q[3].atan2(q[0])
    };
    let a0 = angle(&world, 0) - angle(&world, 1);
    let steps = 20;
    for _ in 0..steps {
        world.step().unwrap();
    }
    let a1 = angle(&world, 0) - angle(&world, 1);
    let gamma_r = 8.0 * PI * 0.89e-3 * R.powi(3);
    // Overdamped: each particle turns at (T - T_r)/gamma_r, the pair at twice that.
    let expected = 2.0 * (t - limit).max(0.0) / gamma_r;
    ((a1 - a0) / (steps as f64 * world.dt()), expected)
}

#[test]
fn rolling_resistance_holds_torques_below_the_limit_and_yields_above() {
    let (held, _) = rolling_rate(0.9);
    let (rolling, expected) = rolling_rate(1.5);
    assert!(held.abs() < 1e-6 * expected, "held pair rolls at {held:e} rad/s (yielding pair: {expected:e})");
    assert!((rolling / expected - 1.0).abs() < 0.01, "rolls at {rolling:e} rad/s, expected {expected:e}");
}

#[test]
fn fast_sedimentation_in_a_centrifuge_is_not_clipped_by_a_speed_cap() {
    // Silica-like spheres at 1000 g: terminal velocity 1e-3 m/s = 2000 radii/s, five times
    // Rapier's default cap of 400 length units/s with the length unit set to the radius.
    // Brownian motion on: its mean over 1000 particles is 1e-4 of the drift, far below 0.5 %.
    let text = r#"
        [[species]]
        count = 1000
        volume_fraction = 1e-4
        radius = 0.5e-6
        density = 2650.0
        [gravity]
        acceleration = [0.0, 0.0, -9806.65]
        [run]
        steps = 200
        seed = 3
    "#;
    let s = scene(text);
    let mut world = flocdem::engine::World::new(&s, std::path::Path::new("test.toml")).unwrap();
    let v_t = (2650.0 - 997.0) * 9806.65 * (2.0 * R).powi(2) / (18.0 * 0.89e-3);
    let default_cap = 400.0 * world.integration_parameters().length_unit;
    assert!(v_t > 4.0 * default_cap, "the case must exceed Rapier's default cap");
    for _ in 0..200 {
        world.step().unwrap();
    }
    let t = world.time();
    let mean_dz = world.displacements().iter().map(|d| d.z).sum::<f64>() / world.len() as f64;
    let tau = 2650.0 * 4.0 / 3.0 * PI * R.powi(3) / (6.0 * PI * 0.89e-3 * R);
    let expected = -v_t * (t - tau * (1.0 - (-t / tau).exp()));
    assert!((mean_dz / expected - 1.0).abs() < 0.005, "fell {mean_dz:e} m, expected {expected:e} m");
}

#[test]
fn a_particle_may_turn_more_than_a_quarter_turn_in_one_step() {
    // Rapier clamps rotation to pi/4 per step unless fast rotation is allowed, and its linearised
    // quaternion update falls short at large angles. Overdamped (dt = 5000 tau_r): a torque T
    // turns the sphere by T (dt - tau_r (1 - e^(-dt/tau_r)))/gamma_r.
    let s = pair_scene("[run]\ndt = 1e-4\nduration = 0.01", true);
    let mut world = world_with(&s, vec![centre()], R);
    let gamma_r = 8.0 * PI * 0.89e-3 * R.powi(3);
    let turn = 1.2;
    let dt = world.dt();
    let tau_r = 0.4 * 1050.0 * 4.0 / 3.0 * PI * R.powi(5) / gamma_r;
    let t = turn * gamma_r / (dt - tau_r * (1.0 - (-dt / tau_r).exp()));
    world.add_model(Box::new(ConstantForce { on: vec![(0, Vec3::zeros(), Vec3::new(0.0, 0.0, t))] }));
    world.step().unwrap();
    let q = world.orientation(0);
    let angle = 2.0 * q[3].atan2(q[0]);
    assert!((angle - turn).abs() < 1e-6, "turned {angle} rad, expected {turn}");
}

#[test]
fn an_overlap_is_pushed_out_in_the_ratio_of_mobilities_in_the_overdamped_limit() {
    // Radii 0.5 and 1 um: friction ratio 2, mass ratio 8. Overdamped, the small sphere must take
    // two thirds of the correction (mobility 1/gamma), not eight ninths (inverse mass).
    let s = scene(
        r#"
        [[species]]
        radius = 0.5e-6
        density = 1050.0
        volume_fraction = 1e-3
        [[species]]
        radius = 1e-6
        density = 1050.0
        volume_fraction = 1e-3
        [brownian]
        enabled = false
        rotational = false
        [gravity]
        enabled = false
        [domain]
        boundary = "walls"
        size = [2e-5, 2e-5, 2e-5]
        [run]
        dt = 1e-4
        steps = 10
        "#,
    );
    let (r1, r2) = (0.5e-6, 1e-6);
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let overlap = 0.01 * r1;
    let start = [c - Vec3::new(r1 - overlap / 2.0, 0.0, 0.0), c + Vec3::new(r2 - overlap / 2.0, 0.0, 0.0)];
    let mut world = flocdem::engine::World::with_particles(
        &s,
        flocdem::engine::InitialParticles { species: vec![0, 1], radii: vec![r1, r2], positions: start.to_vec(), velocities: vec![] },
        std::path::Path::new("test.toml"),
    )
    .unwrap();
    for _ in 0..10 {
        world.step().unwrap();
    }
    let d1 = (world.positions()[0] - start[0]).norm();
    let d2 = (world.positions()[1] - start[1]).norm();
    assert!((d1 + d2 - overlap).abs() < 1e-3 * overlap, "overlap removed: moved {:e} of {overlap:e}", d1 + d2);
    assert!((d1 / d2 - r2 / r1).abs() < 0.01 * r2 / r1, "shares {:.4} : 1, mobility ratio {} : 1", d1 / d2, r2 / r1);
}
