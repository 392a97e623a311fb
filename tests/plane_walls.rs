//! Plane walls as constraints of the bond solve (walled scenes whose particle contacts the bond
//! solve takes): the sedimentation equilibrium above a floor against the barometric law (and
//! above a vessel's floor, its triangles constraints of the same solve), and a settling,
//! aggregating suspension that never crosses a wall nor overlaps at one.

mod common;

use common::scene;
use flocdem::engine::World;
use flocdem::engine::contacts::ContactSolver;
use std::path::Path;

/// Heavy spheres (0.5 um, 4000 kg/m^3) between a floor and a lid 2.5 um apart, 400 in an 85 um
/// square (`boundary` "walls") or a vessel of the same area ("cylinder"), repelling each other
/// (-50 mV at 1 mM: a barrier of hundreds of kT), so they sediment as independent Brownian
/// particles; van der Waals is on, so the bond solve takes every contact, and the walls (the
/// box's planes, or the vessel's triangles).
fn sediment(boundary: &str) -> World {
    let size = if boundary == "walls" { "[8.5e-5, 8.5e-5, 2.5e-6]" } else { "[9.59e-5, 9.59e-5, 2.5e-6]" };
    let resolved = scene(&format!(
        r#"
        [[species]]
        count = 400
        radius = 0.5e-6
        density = 4000.0
        [domain]
        boundary = "{boundary}"
        size = {size}
        [chemistry]
        ionic_strength_mol_per_l = 1e-3
        [chemistry.species.species0]
        zeta = -0.05
        [interactions]
        [run]
        dt = "auto"
        duration = 1.0
        seed = 7
        "#
    ));
    let world = World::new(&resolved, Path::new("sediment.toml")).unwrap();
    assert_eq!(world.contact_routing().walls(), Some(ContactSolver::BondSolve));
    world
}

/// Mean of h = z - r over the truncated exponential exp(-h/l) on [0, big_l] (closed form).
fn barometric_mean(l: f64, big_l: f64) -> f64 {
    l - big_l / ((big_l / l).exp() - 1.0)
}

#[test]
fn sedimentation_equilibrium_above_a_wall_follows_the_barometric_law() {
    for boundary in ["walls", "cylinder"] {
        barometric(boundary);
    }
}

fn barometric(boundary: &str) {
    let mut world = sediment(boundary);
    let r = 0.5e-6;
    let props = world.props()[0];
    let kt = flocdem::constants::BOLTZMANN * world.scene().fluid.temperature;
    let l = kt / props.body_force.norm();
    let big_l = 2.5e-6 - 2.0 * r;
    let expected = barometric_mean(l, big_l);
    // Relaxation: settling across the gap (big_l / v) and diffusion over l (l^2 / D), both
    // below 0.7 s; 1 s of equilibration, then samples 0.02 s apart over 4 s.
    let dt = world.dt();
    let steps = |t: f64| (t / dt).round() as usize;
    for _ in 0..steps(1.0) {
        world.step().unwrap();
    }
    let (mut sum, mut n, mut lowest, mut highest) = (0.0, 0usize, f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..200 {
        for _ in 0..steps(0.02) {
            world.step().unwrap();
        }
        for p in world.positions() {
            let h = p.z - r;
            (lowest, highest) = (lowest.min(h), highest.max(h));
            sum += h;
            n += 1;
        }
    }
    let mean = sum / n as f64;
    // Statistical error: 2.2 % of the mean for 200 spheres sampled over 3 s (the spread of
    // eight seeds, 22 Dec 2026: their mean -0.1 %), so 1.35 % here; tolerance 5 %, 3.7 standard
    // errors. At 4x the step the eight seeds' mean was -2.4 % +- 1.1 %: a bias of the push to
    // contact on a step of 20 nm rms against l = 0.2 um, not tested here.
    let relative = (mean - expected) / expected;
    eprintln!("{boundary}: mean height {mean:e} m against the barometric {expected:e} m: {relative:+.4}");
    assert!(relative.abs() < 0.05, "{boundary}: mean height {mean:e} m against the barometric {expected:e} m (l = {l:e} m): {relative:+.3}");
    assert!(lowest >= -1e-12, "{boundary}: a particle ended inside the floor by {:e} m", -lowest);
    assert!(highest <= big_l + 1e-12, "{boundary}: a particle ended inside the lid by {:e} m", highest - big_l);
}

#[test]
fn aggregates_settling_on_the_floor_keep_out_of_the_walls_and_each_other() {
    // Adhesive heavy spheres (every pair attracts: 0.1 M, -5 mV) settling 3 um onto the floor
    // of a shallow walled box and aggregating on it: the floor carries aggregates whose bonds
    // the same solve holds.
    let resolved = scene(&common::scenes::settling_adhesive(300, "walls", "[2.4e-5, 2.4e-5, 4e-6]", 3));
    let mut world = World::new(&resolved, Path::new("settling.toml")).unwrap();
    assert_eq!(world.contact_routing().walls(), Some(ContactSolver::BondSolve));
    let (r, hi) = (0.5e-6, world.sim_box().hi);
    let (mut outside, mut overlap) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        world.step().unwrap();
        for p in world.positions() {
            for a in 0..3 {
                outside = outside.max(r - p[a]).max(p[a] + r - hi[a]);
            }
        }
        overlap = world.contacts().iter().fold(overlap, |o, c| o.max(-c.gap));
    }
    let on_floor = world.positions().iter().filter(|p| p.z < r + 1e-8).count();
    let bonds = world.surface_forces().unwrap().bond_count();
    assert!(on_floor > 10 && bonds > 100, "the scene did not settle and aggregate: {on_floor} on the floor, {bonds} bonds");
    // Exact for a lone particle; within an island the sweeps stop at 1e-4 of the bond gap.
    assert!(outside < 1e-12, "a particle ended {outside:e} m inside a wall");
    assert!(overlap < 1e-11, "a pair overlapped by {overlap:e} m");
}
