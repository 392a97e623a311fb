//! A closed cylindrical vessel (`boundary = "cylinder"`, its triangles constraints of the bond
//! solve) and a container mesh: placement inside
//! it, its volume in the fractions, and particles kept inside while they settle and aggregate.

mod common;

use common::scene;
use flocdem::engine::World;
use flocdem::engine::contacts::ContactSolver;
use std::path::Path;

#[test]
fn particles_settling_in_a_cylindrical_vessel_stay_inside_it() {
    // Heavy adhesive spheres (every pair attracts: the bond solve takes the pairs and the
    // vessel) in a vessel 12 um across and 6 um tall.
    let resolved = scene(&common::scenes::settling_adhesive(150, "cylinder", "[1.2e-5, 1.2e-5, 6e-6]", 5));
    let (r, vessel) = (0.5e-6f64, resolved.domain.vessel().unwrap());
    assert_eq!((vessel.radius, vessel.height), (6e-6, 6e-6));
    // The fraction counts the vessel's volume, pi R^2 H, not the box's.
    let fraction = 150.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / (std::f64::consts::PI * 36e-12 * 6e-6);
    let resolved_fraction = resolved.species[0].volume_fraction.unwrap();
    assert!((resolved_fraction - fraction).abs() < 1e-12 * fraction, "{resolved_fraction} against {fraction}");
    let mut world = World::new(&resolved, Path::new("vessel.toml")).unwrap();
    assert_eq!(world.contact_routing().walls(), Some(ContactSolver::BondSolve));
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
    // stopped by the floor), and the lowest particles of the aggregates rest on the floor.
    // Resting on the floor: within one rms Brownian step of it (Stokes-Einstein), the height a
    // particle held at contact regains in a step.
    let fluid = &resolved.fluid;
    let diffusivity = 1.380649e-23 * fluid.temperature / (6.0 * std::f64::consts::PI * fluid.viscosity * r);
    let rms_step = (2.0 * diffusivity * world.dt()).sqrt();
    let on_floor = world.positions().iter().filter(|p| p.z < r + rms_step).count();
    let fall = start_z - mean_height(&world);
    assert!(on_floor > 5 && fall > 0.7e-6, "{on_floor} particles on the floor, mean height down by {fall:e} m: the scene did not settle");
    // The side is a polygon of 128 staves tangent to the cylinder: between staves a particle
    // can sit R (1/cos(pi/128) - 1) = 1.8 nm beyond the circle. Rapier's soft contact alone left
    // a penetration below its allowed linear error (1e-3 of the mean radius, 0.5 nm); the bond
    // solve keeps particles off the staves, floor and lid (1.7 pm into the floor at most with
    // Rapier's contact after it, an island whose sweeps stop unconverged; 1e-22 m without it,
    // and 1.66 nm beyond the circle). Bounded at 10 pm.
    let joints = vessel.radius * (1.0 / (std::f64::consts::PI / 128.0).cos() - 1.0);
    eprintln!("beyond the side's circle {beyond_side:e} m (joints {joints:e} m), into the floor or lid {beyond_ends:e} m");
    assert!(beyond_side < joints + 1e-11, "a particle went {beyond_side:e} m beyond the vessel's side");
    assert!(beyond_ends < 1e-11, "a particle went {beyond_ends:e} m into the floor or the lid");
}

#[test]
fn the_shipped_vessel_scene_runs() {
    // data/scenes/cylindrical_vessel.toml, cut to 20 steps: it resolves, places its 1900
    // particles inside the vessel and finishes.
    // container.vtp: the stave polygon's prism, pi-free: M R^2 tan(pi / M) H, outward-wound.
    let (points, triangles) = shipped_scene_container("cylindrical_vessel.toml", 1900);
    assert_eq!((points.len(), triangles.len()), (2 * 128 + 2, 4 * 128));
    let prism = 128.0 * 1.5e-5f64.powi(2) * (std::f64::consts::PI / 128.0).tan() * 3e-5;
    let enclosed = enclosed_volume(&points, &triangles);
    assert!((enclosed - prism).abs() < 1e-9 * prism, "container.vtp encloses {enclosed:e} m^3, the vessel {prism:e}");
}

/// Runs the shipped scene `name` (data/scenes/) for 20 steps: it must finish with `particles`
/// particles; returns its container.vtp.
fn shipped_scene_container(name: &str, particles: u64) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let tmp = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes").join(name);
    let summary = common::run_scene(&file, tmp.path(), &["--steps", "20"]);
    assert_eq!(summary["status"], "finished", "{name}");
    assert_eq!(summary["n_particles"], particles, "{name}");
    container_vtp(&tmp.path().join("container.vtp"))
}

/// The points and triangles of a container.vtp (XML PolyData of triangles).
fn container_vtp(path: &Path) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let array = |name: &str| -> Vec<f64> {
        let node = doc.descendants().find(|n| n.attribute("Name") == Some(name)).unwrap();
        node.text().unwrap().split_whitespace().map(|x| x.parse().unwrap()).collect()
    };
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    let points: Vec<[f64; 3]> = array("Points").chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let triangles: Vec<[usize; 3]> = array("connectivity").chunks(3).map(|c| [c[0] as usize, c[1] as usize, c[2] as usize]).collect();
    assert_eq!(piece.attribute("NumberOfPolys").unwrap().parse::<usize>().unwrap(), triangles.len());
    assert_eq!(array("offsets").last().copied(), Some(3.0 * triangles.len() as f64));
    (points, triangles)
}

/// The volume a closed, outward-wound triangle surface encloses (tetrahedra from the origin).
fn enclosed_volume(points: &[[f64; 3]], triangles: &[[usize; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| flocdem::geom::Vec3::from(points[k]));
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// The shipped settling tank's geometry, as tools/settling_tank_mesh.py builds it, written here
/// apart from the mesh: a regular 96-gon prism (circumradius 15 um, z 10-40 um) on a frustum
/// narrowing to a 3 um floor at z = 0, moved so that its bounding box starts at the origin.
mod tank {
    use flocdem::geom::Vec3;
    pub const SEGMENTS: usize = 96;
    pub const RADIUS: f64 = 15e-6;
    pub const FLOOR_RADIUS: f64 = 3e-6;
    pub const HOPPER: f64 = 10e-6;
    pub const HEIGHT: f64 = 40e-6;

    fn polygon_area(r: f64) -> f64 {
        0.5 * SEGMENTS as f64 * r * r * (2.0 * std::f64::consts::PI / SEGMENTS as f64).sin()
    }

    /// A prism on a frustum of regular polygons.
    pub fn volume() -> f64 {
        let (lid, floor) = (polygon_area(RADIUS), polygon_area(FLOOR_RADIUS));
        lid * (HEIGHT - HOPPER) + HOPPER / 3.0 * (lid + floor + (lid * floor).sqrt())
    }

    /// The faces' outward unit normals and offsets (inside: n . p <= d), the hopper's second.
    pub fn planes() -> (Vec<(Vec3, f64)>, Vec<(Vec3, f64)>) {
        let centre = Vec3::new(RADIUS, RADIUS, 0.0);
        let inscribed = (std::f64::consts::PI / SEGMENTS as f64).cos();
        let slope = inscribed * (RADIUS - FLOOR_RADIUS) / HOPPER;
        let mut walls = vec![(Vec3::new(0.0, 0.0, -1.0), 0.0), (Vec3::new(0.0, 0.0, 1.0), HEIGHT)];
        let mut hopper = Vec::new();
        for k in 0..SEGMENTS {
            let phi = (k as f64 + 0.5) * 2.0 * std::f64::consts::PI / SEGMENTS as f64;
            let n = Vec3::new(phi.cos(), phi.sin(), 0.0);
            walls.push((n, RADIUS * inscribed + n.dot(&centre)));
            // rho . n_xy = inscribed (R_f + (R - R_f) z / H_hopper)
            let raw = Vec3::new(phi.cos(), phi.sin(), -slope);
            let norm = raw.norm();
            hopper.push((raw / norm, (FLOOR_RADIUS * inscribed + raw.dot(&centre)) / norm));
        }
        (walls, hopper)
    }

    /// How far a sphere of radius `r` at `p` reaches beyond the tank's faces (negative: clear).
    pub fn beyond(p: &Vec3, r: f64) -> f64 {
        let (walls, hopper) = planes();
        walls.iter().chain(&hopper).map(|(n, d)| n.dot(p) - d + r).fold(f64::NEG_INFINITY, f64::max)
    }

    /// How far a sphere of radius `r` at `p` is from the nearest hopper face.
    pub fn gap_to_hopper(p: &Vec3, r: f64) -> f64 {
        planes().1.iter().map(|(n, d)| d - n.dot(p) - r).fold(f64::INFINITY, f64::min)
    }
}

fn tank_scene(text: &str) -> flocdem::scene::ResolvedScene {
    // Resolved as if it lay in data/scenes/, beside meshes/settling_tank.stl.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/test_tank.toml");
    flocdem::scene::Scene::parse(text, &file).unwrap().resolve(&file).unwrap()
}

#[test]
fn particles_settling_in_a_mesh_tank_stay_inside_it_and_gather_on_its_hopper() {
    // Heavy adhesive spheres (the bond solve takes the pairs and the tank's triangles).
    let resolved = tank_scene(&common::scenes::settling_adhesive_in(
        150,
        "boundary = \"mesh\"\nmesh = \"meshes/settling_tank.stl\"\nmesh_unit_m = 1e-6",
        3,
    ));
    let r = 0.5e-6f64;
    let box_edges = [2.0 * tank::RADIUS, 2.0 * tank::RADIUS, tank::HEIGHT];
    assert!((0..3).all(|a| (resolved.domain.size[a] - box_edges[a]).abs() < 1e-12), "box {:?}", resolved.domain.size);
    // The fraction counts the tank's volume by the prism and frustum formulas (the mesh's
    // corners are single precision: 1e-7 relative).
    let fraction = 150.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / tank::volume();
    let resolved_fraction = resolved.species[0].volume_fraction.unwrap();
    assert!((resolved_fraction - fraction).abs() < 1e-6 * fraction, "{resolved_fraction} against {fraction}");
    let mut world = World::new(&resolved, Path::new("tank.toml")).unwrap();
    assert_eq!(world.contact_routing().walls(), Some(ContactSolver::BondSolve));
    assert!(world.contact_routing().all_pairs(ContactSolver::BondSolve));
    let placed = world.positions().iter().map(|p| tank::beyond(p, r)).fold(f64::NEG_INFINITY, f64::max);
    assert!(placed <= 1e-12, "placed {placed:e} m beyond the tank's faces");
    let mean_height = |w: &World| w.positions().iter().map(|p| p.z).sum::<f64>() / w.len() as f64;
    // Within two gravitational lengths (kT / (m_b g cos 50 deg) = 0.15 um) of a hopper face.
    let near_hopper = |w: &World| w.positions().iter().filter(|p| tank::gap_to_hopper(p, r) < 0.3e-6).count();
    let (start_z, near_at_start) = (mean_height(&world), near_hopper(&world));
    let mut beyond = f64::NEG_INFINITY;
    for _ in 0..10000 {
        world.step().unwrap();
        for p in world.positions() {
            beyond = beyond.max(tank::beyond(p, r));
        }
    }
    // Settling at 1.8 um/s for 1 s: the mean height falls by up to 1.8 um (less for those the
    // hopper stops), and the spheres that started within about that of the hopper (some 6 % of
    // the volume) gather in its sedimentation layer.
    let (fall, near) = (start_z - mean_height(&world), near_hopper(&world));
    assert!(fall > 1.0e-6, "mean height down by {fall:e} m: the scene did not settle");
    assert!(near >= 6 && near >= 3 * near_at_start, "{near_at_start} -> {near} spheres near the hopper: they did not gather on it");
    // Rapier's soft contact against a triangle alone let a sphere in by up to 2.1 nm for a step
    // after a Brownian kick toward it (seed 3, on the floor, side and hopper alike). The bond
    // solve now keeps spheres off the triangles (forces::container_walls): 0.08 nm at most with
    // Rapier's contact after it, 0.4 pm without it (the faces' corners are single precision,
    // 1e-7 of 20 um). Bounded at 10 pm.
    eprintln!("beyond the tank's faces by {beyond:e} m at most");
    assert!(beyond < 1e-11, "a sphere went {beyond:e} m beyond the tank's faces");
}

#[test]
fn a_container_mesh_reads_alike_from_binary_stl_ascii_stl_and_obj() {
    // A cube of 10 file units (10 um), written three ways here by hand; OBJ with quads.
    let dir = tempfile::tempdir().unwrap();
    let corners: Vec<[f32; 3]> = (0..8).map(|k| [(k & 1) as f32 * 10.0, ((k >> 1) & 1) as f32 * 10.0, ((k >> 2) & 1) as f32 * 10.0]).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let triangles: Vec<[usize; 3]> = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    let mut ascii = String::from("solid cube\n");
    let mut binary = vec![0u8; 80];
    binary.extend((triangles.len() as u32).to_le_bytes());
    for t in &triangles {
        ascii.push_str("facet normal 0 0 0\nouter loop\n");
        binary.extend([0u8; 12]);
        for &k in t {
            let c = corners[k];
            ascii.push_str(&format!("vertex {} {} {}\n", c[0], c[1], c[2]));
            binary.extend(c.iter().flat_map(|x| x.to_le_bytes()));
        }
        ascii.push_str("endloop\nendfacet\n");
        binary.extend([0u8; 2]);
    }
    ascii.push_str("endsolid cube\n");
    let mut obj: String = corners.iter().map(|c| format!("v {} {} {}\n", c[0], c[1], c[2])).collect();
    obj.extend(quads.iter().map(|q| format!("f {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1)));
    std::fs::write(dir.path().join("ascii.stl"), ascii).unwrap();
    std::fs::write(dir.path().join("binary.stl"), binary).unwrap();
    std::fs::write(dir.path().join("cube.obj"), obj).unwrap();
    for name in ["ascii.stl", "binary.stl", "cube.obj"] {
        let text = format!("[[species]]\ncount = 10\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nboundary = \"mesh\"\nmesh = \"{name}\"\nmesh_unit_m = 1e-6\n[run]\nsteps = 2\n");
        let file = dir.path().join("scene.toml");
        let resolved = flocdem::scene::Scene::parse(&text, &file).unwrap().resolve(&file).unwrap();
        let mesh = resolved.domain.mesh.as_ref().unwrap();
        assert_eq!((mesh.vertices.len(), mesh.triangles.len()), (8, 12), "{name}");
        assert!((resolved.domain.measure() - 1e-15).abs() < 1e-12 * 1e-15, "{name}: volume {:e}", resolved.domain.measure());
        assert!(resolved.domain.size.iter().all(|l| (l - 1e-5).abs() < 1e-15), "{name}: box {:?}", resolved.domain.size);
    }
}

#[test]
fn a_mesh_scene_resolves_again_from_its_resolved_form() {
    // scene.resolved.toml writes the mesh inline (a resumed run reads no mesh file).
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/settling_tank.toml");
    let scene = flocdem::scene::Scene::load(&file).unwrap();
    let resolved = scene.resolve(&file).unwrap();
    let text = resolved.to_toml();
    assert!(text.contains("mesh_vertices_m") && text.contains("mesh_triangles") && !text.contains("settling_tank.stl"));
    let elsewhere = Path::new("/nonexistent/folder/scene.resolved.toml");
    let again = flocdem::scene::Scene::parse(&text, elsewhere).unwrap().resolve(elsewhere).unwrap();
    assert_eq!(again, resolved);
    assert_eq!(again.to_toml(), text);
}

#[test]
fn the_shipped_settling_tank_scene_runs() {
    // data/scenes/settling_tank.toml, cut to 20 steps: it resolves, places its cells and clay
    // inside the tank and finishes.
    // container.vtp: the tank's 576 triangles, enclosing its volume by the prism and frustum
    // formulas (single-precision corners: 1e-6).
    let (points, triangles) = shipped_scene_container("settling_tank.toml", 577);
    assert_eq!(triangles.len(), 576);
    let enclosed = enclosed_volume(&points, &triangles);
    assert!((enclosed - tank::volume()).abs() < 1e-6 * tank::volume(), "container.vtp encloses {enclosed:e} m^3");
}

#[test]
fn pairs_held_in_secondary_minima_stay_apart_while_clay_settles_through_them() {
    // Cells at 10 mM and -18 mV hold each other in a 4.3 kT secondary minimum at 14.7 nm (held
    // within 11-23 nm, behind a 39 kT barrier at 1.8 nm); clay at +20 mV attracts them and
    // settles through at 4 um/s, pressing cells onto the vessel's floor. A held pair must end
    // every step apart, and no constraint may be left violated. Rapier's push-out of a particle
    // off the vessel, solved after the bond solve, once moved it into its held partner: 26
    // times in these 3000 steps pairs ended within 5 nm, overlapping by up to 5.4 nm. The bond
    // solve now keeps particles off the vessel itself (forces::container_walls), and Rapier has
    // no vessel.
    let resolved = scene(&(common::scenes::cells_and_clay_in_a_vessel("held_in_a_vessel", 60, 6, 8e-6) + "[run]\nsteps = 3000\nseed = 1\n"));
    let mut world = World::new(&resolved, Path::new("held.toml")).unwrap();
    let (mut most_held, mut closest, mut touching) = (0, f64::INFINITY, 0);
    for _ in 0..3000 {
        world.step().unwrap();
        let held = world.held_pairs();
        most_held = most_held.max(held.len());
        for (i, j) in held {
            let gap = (world.positions()[j as usize] - world.positions()[i as usize]).norm() - 1e-6;
            closest = closest.min(gap);
            touching += usize::from(gap < 5e-9);
        }
    }
    let counts = world.bond_solve_counts();
    eprintln!("held at most {most_held} pairs, the closest {closest:e} m apart; {counts:?}");
    assert!(most_held >= 5, "{most_held} pairs held at most: the test would not see a hold");
    assert_eq!(touching, 0, "held pairs ended a step within 5 nm {touching} times, the closest {closest:e} m apart");
    assert_eq!(counts.projections_left_violated, 0, "{counts:?}");
}
