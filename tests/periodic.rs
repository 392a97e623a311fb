//! Periodic boundaries: wrapping, minimum image, and contacts across a face solved as inside.

mod common;

use common::{ConstantForce, scene};
use flocdem::engine::{InitialParticles, World};
use flocdem::forces::{ForceContext, ForceModel};
use flocdem::geom::{SimBox, Vec3};
use std::f64::consts::PI;
use std::path::Path;

const R: f64 = 0.5e-6;
const L: f64 = 2e-5;

fn periodic_scene(planar: bool, brownian: bool) -> flocdem::scene::ResolvedScene {
    let size = if planar { format!("[{L:e}, {L:e}]") } else { format!("[{L:e}, {L:e}, {L:e}]") };
    scene(&format!(
        r#"
        [[species]]
        radius = {R:e}
        density = 1050.0
        volume_fraction = 1e-3
        [brownian]
        enabled = {brownian}
        rotational = {brownian}
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "periodic"
        size = {size}
        [run]
        dt = 1e-4
        steps = 1000
        seed = 11
        "#
    ))
}

fn world(scene: &flocdem::scene::ResolvedScene, positions: Vec<Vec3>) -> World {
    let n = positions.len();
    World::with_particles(
        scene,
        InitialParticles { species: vec![0; n], radii: vec![R; n], positions, velocities: vec![] },
        Path::new("test.toml"),
    )
    .unwrap()
}

#[test]
fn minimum_image_and_wrap_follow_the_box() {
    let b = SimBox { lo: Vec3::new(-1.0, 0.0, 0.0), hi: Vec3::new(1.0, 4.0, 1.0), periodic: [true, true, false] };
    let d = b.minimum_image(&Vec3::new(-0.9, 0.1, 0.2), &Vec3::new(0.9, 3.9, 0.9));
    assert!((d - Vec3::new(-0.2, -0.2, 0.7)).norm() < 1e-12);
    let w = b.wrap(&Vec3::new(1.5, -0.5, 3.0));
    assert!((w - Vec3::new(-0.5, 3.5, 3.0)).norm() < 1e-12, "z is not periodic and stays");
    // A point a hair below lo wraps into [lo, hi), never onto hi.
    let w = b.wrap(&Vec3::new(-1.0 - 1e-17, 0.0, 0.0));
    assert!(w.x >= -1.0 && w.x < 1.0);
}

/// Steady overlap and normal force of a pair pressed together along x, its midpoint at `mid_x`.
fn pressed_pair(mid_x: f64) -> (f64, f64, f64) {
    let s = periodic_scene(false, false);
    let y = L / 2.0;
    let a = Vec3::new(mid_x - R, y, y);
    let b = Vec3::new(mid_x + R, y, y);
    let sim_box = s.domain.sim_box();
    let mut w = world(&s, vec![sim_box.wrap(&a), sim_box.wrap(&b)]);
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let f = 0.02 * R * gamma / w.dt();
    w.add_model(Box::new(ConstantForce {
        on: vec![(0, Vec3::new(f, 0.0, 0.0), Vec3::zeros()), (1, Vec3::new(-f, 0.0, 0.0), Vec3::zeros())],
    }));
    for _ in 0..300 {
        w.step().unwrap();
    }
    let d = sim_box.minimum_image(&w.positions()[0], &w.positions()[1]).norm();
    let contact = w.contacts().first().expect("in contact");
    let mid = w.positions()[0] + sim_box.minimum_image(&w.positions()[0], &w.positions()[1]) / 2.0;
    let drift = sim_box.minimum_image(&sim_box.wrap(&Vec3::new(mid_x, y, y)), &mid).norm();
    (2.0 * R - d, contact.normal_force / f, drift)
}

#[test]
fn a_pair_across_the_boundary_is_held_like_a_pair_inside() {
    let (inside, force_inside, _) = pressed_pair(L / 2.0);
    let (across, force_across, drift) = pressed_pair(0.0);
    assert!(inside > 0.0 && inside < 1e-3 * R, "inside overlap {inside:e}");
    assert!((across / inside - 1.0).abs() < 1e-3, "overlap across the face {across:e} vs inside {inside:e}");
    assert!((force_across - force_inside).abs() < 1e-3, "normal force ratio {force_across} vs {force_inside}");
    assert!(drift < 1e-9 * R, "the pair's midpoint moved by {drift:e} m");
}

/// Pulls every particle toward a fixed point (minimum image), holding a cluster together.
struct Tether {
    centre: Vec3,
    stiffness: f64,
}

impl ForceModel for Tether {
    fn name(&self) -> &'static str {
        "tether"
    }

    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        for (f, p) in forces.iter_mut().zip(ctx.positions) {
            *f += ctx.sim_box.minimum_image(p, &self.centre) * self.stiffness;
        }
    }
}

/// Largest overlap and smallest contact count over a run of a Brownian hexagonal cluster of 7
/// touching particles tethered at `centre`.
fn tethered_cluster(centre: Vec3) -> (f64, usize, usize) {
    let s = periodic_scene(true, true);
    let sim_box = s.domain.sim_box();
    let mut positions = vec![centre];
    for k in 0..6 {
        let a = k as f64 * PI / 3.0;
        positions.push(centre + Vec3::new(2.0 * R * a.cos(), 2.0 * R * a.sin(), 0.0));
    }
    let positions = positions.iter().map(|p| sim_box.wrap(p)).collect();
    let mut w = world(&s, positions);
    // Pull of 100 kT/R on the outer ring: holds the cluster against Brownian forces.
    let stiffness = 100.0 * 4.1e-21 / (2.0 * R * R);
    w.add_model(Box::new(Tether { centre, stiffness }));
    let mut max_overlap: f64 = 0.0;
    let mut min_contacts = usize::MAX;
    // The first steps meet through ghosts and join the pieces; measure after them.
    for _ in 0..10 {
        w.step().unwrap();
    }
    for _ in 0..500 {
        w.step().unwrap();
        for c in w.contacts() {
            max_overlap = max_overlap.max(-c.gap);
        }
        min_contacts = min_contacts.min(w.contacts().len());
    }
    (max_overlap, min_contacts, w.ghost_count())
}

#[test]
fn a_cluster_straddling_a_corner_keeps_its_contacts_without_overlap_growth() {
    let (overlap_inside, contacts_inside, ghosts_inside) = tethered_cluster(Vec3::new(L / 2.0, L / 2.0, 0.0));
    let (overlap_corner, contacts_corner, ghosts_corner) = tethered_cluster(Vec3::new(0.0, 0.0, 0.0));
    // Placed wrapped, the corner cluster starts as four pieces touching through ghosts; once
    // joined, every contact is direct and no ghost is left.
    assert_eq!(ghosts_inside, 0);
    assert_eq!(ghosts_corner, 0, "the pieces were joined across the faces");
    assert!(contacts_inside >= 6, "inside: the ring stays in contact with the centre ({contacts_inside})");
    assert!(contacts_corner >= 6, "corner: contacts lost across the faces ({contacts_corner})");
    // Overlaps stay small and of the same size as inside (tolerance: Brownian noise differs).
    assert!(overlap_inside < 0.01 * R, "inside overlap {overlap_inside:e}");
    assert!(overlap_corner < 2.0 * overlap_inside, "corner overlap {overlap_corner:e}, inside {overlap_inside:e}");
}

#[test]
fn particles_leaving_through_a_face_come_back_through_the_opposite_one() {
    // Drift along +x: after crossing, positions are wrapped, displacements are not.
    let s = periodic_scene(false, false);
    let mut w = world(&s, vec![Vec3::new(L - 0.1 * R, L / 2.0, L / 2.0)]);
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let v = 0.01 * R / w.dt();
    w.add_model(Box::new(ConstantForce { on: vec![(0, Vec3::new(gamma * v, 0.0, 0.0), Vec3::zeros())] }));
    for _ in 0..100 {
        w.step().unwrap();
    }
    let p = w.positions()[0];
    assert!(p.x >= 0.0 && p.x < L);
    assert!((p.x - 0.9 * R).abs() < 1e-3 * R, "x = {:e}", p.x);
    assert!((w.displacements()[0].x - R).abs() < 1e-3 * R);
}
