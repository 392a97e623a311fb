//! A closed cylindrical vessel (`boundary = "cylinder"`, Rapier's colliders): placement inside
//! it, its volume in the fractions, and particles kept inside while they settle and aggregate.

mod common;

use common::scene;
use flocdem::engine::World;
use flocdem::engine::contacts::ContactSolver;
use std::path::Path;

#[test]
fn particles_settling_in_a_cylindrical_vessel_stay_inside_it() {
    // Heavy adhesive spheres (every pair attracts: the bond solve takes the pairs, Rapier the
    // vessel) in a vessel 12 um across and 6 um tall.
    let resolved = scene(&common::scenes::settling_adhesive(150, "cylinder", "[1.2e-5, 1.2e-5, 6e-6]", 5));
    let (r, vessel) = (0.5e-6f64, resolved.domain.vessel().unwrap());
    assert_eq!((vessel.radius, vessel.height), (6e-6, 6e-6));
    // The fraction counts the vessel's volume, pi R^2 H, not the box's.
    let fraction = 150.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / (std::f64::consts::PI * 36e-12 * 6e-6);
    let resolved_fraction = resolved.species[0].volume_fraction.unwrap();
    assert!((resolved_fraction - fraction).abs() < 1e-12 * fraction, "{resolved_fraction} against {fraction}");
    let mut world = World::new(&resolved, Path::new("vessel.toml")).unwrap();
    assert_eq!(world.contact_routing().walls(), Some(ContactSolver::Rapier));
    assert!(world.contact_routing().all_pairs(ContactSolver::BondSolve));
    let radial = |p: &flocdem::geom::Vec3| ((p.x - vessel.centre[0]).powi(2) + (p.y - vessel.centre[1]).powi(2)).sqrt();
    assert!(world.positions().iter().all(|p| vessel.holds(p, r) && p.z >= r && p.z <= 6e-6 - r), "placed outside the vessel");
    let mean_height = |w: &World| w.positions().iter().map(|p| p.z).sum::<f64>() / w.len() as f64;
    let start_z = mean_height(&world);
    let (mut beyond_side, mut beyond_ends) = (0.0f64, 0.0f64);
    for _ in 0..6000 {
        world.step().unwrap();
        for p in world.positions() {
            beyond_side = beyond_side.max(radial(p) + r - vessel.radius);
            beyond_ends = beyond_ends.max(r - p.z).max(p.z + r - vessel.height);
        }
    }
    // Settling at 2.4 um/s for 0.6 s: the mean height falls by up to 1.5 um (less for those
    // stopped by the floor), and the lowest particles of the aggregates rest on the floor (12
    // at seed 5).
    let on_floor = world.positions().iter().filter(|p| p.z < r + 5e-9).count();
    let fall = start_z - mean_height(&world);
    assert!(on_floor > 5 && fall > 0.7e-6, "{on_floor} particles on the floor, mean height down by {fall:e} m: the scene did not settle");
    // The side is a polygon of 128 staves tangent to the cylinder: between staves a particle
    // can sit R (1/cos(pi/128) - 1) = 1.8 nm beyond the circle; Rapier's soft contact leaves
    // a penetration below its allowed linear error (1e-3 of the mean radius, 0.5 nm).
    let joints = vessel.radius * (1.0 / (std::f64::consts::PI / 128.0).cos() - 1.0);
    assert!(beyond_side < joints + 1e-9, "a particle went {beyond_side:e} m beyond the vessel's side");
    assert!(beyond_ends < 1e-9, "a particle went {beyond_ends:e} m into the floor or the lid");
}

#[test]
fn the_shipped_vessel_scene_runs() {
    // data/scenes/cylindrical_vessel.toml, cut to 20 steps: it resolves, places its 1900
    // particles inside the vessel and finishes.
    let tmp = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/cylindrical_vessel.toml");
    let summary = common::run_scene(&file, tmp.path(), &["--steps", "20"]);
    assert_eq!(summary["status"], "finished");
    assert_eq!(summary["n_particles"], 1900);
}
