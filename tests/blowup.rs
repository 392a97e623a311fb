//! A blow-up stops the run with one message naming the particle, the step and the largest force
//! term on it.

mod common;

use common::{ConstantForce, scene, world_with};
use flocdem::Error;
use flocdem::geom::Vec3;
use std::f64::consts::PI;

const R: f64 = 0.5e-6;

fn pair_scene() -> flocdem::scene::ResolvedScene {
    scene(
        r#"
        [[species]]
        radius = 0.5e-6
        density = 1050.0
        volume_fraction = 1e-3
        [brownian]
        enabled = false
        [gravity]
        enabled = false
        [domain]
        size = [2e-5, 2e-5, 2e-5]
        [run]
        dt = 1e-4
        steps = 100
        "#,
    )
}

fn pair() -> flocdem::engine::World {
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    world_with(&pair_scene(), vec![c - Vec3::new(1.01 * R, 0.0, 0.0), c + Vec3::new(1.01 * R, 0.0, 0.0)], R)
}

#[test]
fn a_non_finite_force_stops_the_run_naming_particle_step_and_force() {
    let mut w = pair();
    w.step().unwrap();
    w.add_model(Box::new(ConstantForce { on: vec![(1, Vec3::new(f64::NAN, 0.0, 0.0), Vec3::zeros())] }));
    let Err(Error::Runtime(message)) = w.step() else { panic!("a NaN force must stop the run") };
    assert!(message.contains("step 1"), "{message}");
    assert!(message.contains("particle 1"), "{message}");
    assert!(message.contains("non-finite"), "{message}");
    assert!(message.contains("constant_test_force"), "names the force: {message}");
    assert!(!message.contains('\n'));
}

#[test]
fn a_force_the_step_cannot_resolve_stops_the_run_before_particles_pass_through() {
    // A squeeze that would move each particle by ten radii in one step.
    let mut w = pair();
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let f = 10.0 * R * gamma / w.dt();
    w.add_model(Box::new(ConstantForce {
        on: vec![(0, Vec3::new(f, 0.0, 0.0), Vec3::zeros()), (1, Vec3::new(-f, 0.0, 0.0), Vec3::zeros())],
    }));
    let Err(Error::Runtime(message)) = w.step() else { panic!("the squeeze must stop the run") };
    assert!(message.contains("step 0") && message.contains("particle 0"), "{message}");
    assert!(message.contains("lower dt") && message.contains("constant_test_force"), "{message}");
}

#[test]
fn an_overlap_beyond_the_bound_stops_the_run_naming_the_largest_force() {
    // A squeeze of 0.45 radii per step: just inside what a step may move a particle, far more
    // than the contact can hold within the 20 % of R* overlap bound.
    let mut w = pair();
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let f = 0.45 * R * gamma / w.dt();
    w.add_model(Box::new(ConstantForce {
        on: vec![(0, Vec3::new(f, 0.0, 0.0), Vec3::zeros()), (1, Vec3::new(-f, 0.0, 0.0), Vec3::zeros())],
    }));
    let mut error = None;
    for _ in 0..20 {
        if let Err(e) = w.step() {
            error = Some(e);
            break;
        }
    }
    let Some(Error::Runtime(message)) = error else { panic!("the squeeze must blow up") };
    assert!(message.contains("overlaps particle"), "{message}");
    // The squeeze and the contact resisting it are about equal: either is the largest term.
    assert!(
        message.contains("largest force term on it: constant_test_force") || message.contains("largest force term on it: contact"),
        "{message}"
    );
    // The state at the failure is still finite and can be written.
    let snapshot = w.snapshot();
    assert!(snapshot.particles.positions.iter().all(|p| p.iter().all(|x| x.is_finite())));
}
