//! Building a world from a resolved scene: Rapier's parameters, the particles' bodies (and
//! colliders where Rapier has contacts to solve), walls, the force models the scene switches on,
//! who solves particle contacts, and the refusals of a step or a start the run could not resolve.

use super::*;
use crate::forces::elastic_rolling::ElasticRolling;
use crate::forces::plane_walls::PlaneWalls;
use crate::scene::CYLINDER_SEGMENTS;

impl World {
    /// Builds the world of a resolved scene, placing particles at random without overlap.
    pub fn new(scene: &ResolvedScene, file: &Path) -> Result<World> {
        let sim_box = scene.domain.sim_box();
        let seed = scene.run.seed;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(PLACEMENT_STREAM);
        let p = placement::place(scene, &sim_box, &mut rng, file)?;
        Self::with_particles(
            scene,
            InitialParticles { species: p.species, radii: p.radii, positions: p.positions, velocities: Vec::new() },
            file,
        )
    }

    /// Builds the world of a resolved scene with the particles given.
    pub fn with_particles(scene: &ResolvedScene, init: InitialParticles, file: &Path) -> Result<World> {
        let sim_box = scene.domain.sim_box();
        let planar = scene.is_planar();
        let dt = scene.run.dt();
        let kt = BOLTZMANN * scene.fluid.temperature;
        let brownian = scene.brownian.enabled;
        let rotational_brownian = scene.brownian.rotational;
        let n = init.positions.len();
        let medium = scene.medium();
        let props: Vec<ParticleProps> = (0..n)
            .map(|i| {
                let s = init.species[i];
                ParticleProps::new(init.radii[i], scene.species[s as usize].density, &medium, s)
            })
            .collect();
        let volume_fraction: f64 = scene.species.iter().map(|s| s.volume_fraction.unwrap_or(0.0)).sum();
        let temperature = scene.fluid.temperature;
        timestep::check_step_size(&props, dt, brownian, temperature, volume_fraction, scene.is_planar())
            .map_err(|e| Error::input(file, e))?;
        if let Some(stiffness) = scene.contact.normal_stiffness() {
            timestep::check_contact_step(&stiffness, &props, scene.species.len() as u32, dt).map_err(|e| Error::input(file, e))?;
        }
        check_start_positions(&sim_box, &init, contact_max_overlap(scene), file)?;
        let translation_steps: Vec<LangevinStep> = props
            .iter()
            .map(|p| LangevinStep::new(p.mass, p.gamma, if brownian { kt } else { 0.0 }, dt))
            .collect();
        let rotation_steps: Vec<LangevinStep> = props
            .iter()
            .map(|p| LangevinStep::new(p.inertia, p.gamma_rot, if rotational_brownian { kt } else { 0.0 }, dt))
            .collect();

        let r_min = props.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min);
        let r_max = props.iter().map(|p| p.radius).fold(0.0, f64::max);
        let r_mean = props.iter().map(|p| p.radius).sum::<f64>() / n.max(1) as f64;
        let contact = &scene.contact;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        let ip = &mut physics.integration_parameters;
        ip.dt = dt;
        ip.length_unit = r_mean;
        // Caps set from the physics, not Rapier's game defaults: a step moves a body
        // by at most a few rms steps (<= 0.2 r, refused above), so a cap of 2 r_min per step never
        // clips physical motion; overlap is pushed out at up to 0.1 r_min per step.
        ip.normalized_max_linear_velocity = 2.0 * r_min / dt / r_mean;
        ip.normalized_max_corrective_velocity = 0.1 * r_min / dt / r_mean;
        // Speculative contacts reach a few rms steps ahead.
        let rms_step = rms_step(&props, dt, brownian, temperature).max(1e-3 * r_min);
        ip.normalized_prediction_distance = (5.0 * rms_step / r_mean).max(0.002);
        ip.normalized_allowed_linear_error = 1e-3;
        // Under the spring-dashpot model only walls are Rapier contacts: they keep the defaults.
        let period = contact.natural_period_steps.unwrap_or(WALL_NATURAL_PERIOD_STEPS) * dt;
        let softness = SpringCoefficients::new(1.0 / period, contact.damping_ratio.unwrap_or(WALL_DAMPING_RATIO));
        ip.contact_softness = softness;
        ip.static_contact_softness = softness;
        ip.max_ccd_substeps = 0;

        let spring_dashpot = contact.normal_stiffness().is_some();
        let mut surface = surface_forces(scene, &props, &translation_steps, &sim_box, rms_step, file)?;
        // Our guards are inelastic: a restitution above 0 keeps particle pairs in Rapier.
        let bonds_take_all = surface.as_ref().is_some_and(|s| s.can_take_all_contacts(&props)) && contact.restitution == 0.0;
        let walls = match scene.domain.boundary {
            Boundary::Periodic => Walls::None,
            Boundary::Walls => Walls::Planes,
            Boundary::Cylinder | Boundary::Mesh => Walls::Vessel,
        };
        let routing = ContactRouting::decide(scene.species.len(), spring_dashpot, bonds_take_all, walls);
        if let Some(surface) = surface.as_mut() {
            if routing.all_pairs(ContactSolver::SpringDashpot) {
                // The spring-dashpot contact needs its overlap: bonds only hold against separation.
                surface.leave_contact_to_forces();
            } else {
                surface.set_contact_friction(contact.friction, contact.rolling_friction);
                if let Some(critical_displacement) = contact.critical_rolling_displacement {
                    let kt = if rotational_brownian { kt } else { 0.0 };
                    surface.set_elastic_rolling(ElasticRolling { critical_displacement, kt, planar });
                }
                if routing.all_pairs(ContactSolver::BondSolve) {
                    surface.take_all_contacts();
                }
                // The walls in the same solve: a container's triangles (a cylinder's staves,
                // floor and lid, or a mesh), else the box's planes.
                if routing.walls() == Some(ContactSolver::BondSolve) {
                    if let Some((vertices, triangles)) = scene.domain.container_surface() {
                        surface.set_container(&vertices, &triangles);
                    } else if let Some(walls) = PlaneWalls::of_box(&sim_box, planar) {
                        surface.set_walls(walls);
                    }
                }
            }
        }
        // Without Rapier's particle pairs and without walls a particle needs no collider (Rapier
        // then only integrates).
        let (rapier_pairs, colliders) = (routing.rapier_pairs(), routing.colliders());

        let mut bodies = Vec::with_capacity(n);
        for i in 0..n {
            let v0 = init.velocities.get(i).copied().unwrap_or_else(Vec3::zeros);
            let (body, collider) = particle_body(
                &props[i],
                &translation_steps[i],
                &rotation_steps[i],
                init.positions[i],
                planar,
                scene,
                i as u128,
                particle_groups(!rapier_pairs),
            );
            bodies.push(insert_particle(&mut physics, body.linvel(to_rapier(&v0)), collider, colliders));
        }
        if routing.walls() == Some(ContactSolver::Rapier) {
            add_walls(&mut physics, &sim_box, planar, r_max, scene);
        }

        let mut models: Vec<Box<dyn ForceModel>> = Vec::new();
        if props.iter().any(|p| p.body_force != Vec3::zeros()) {
            models.push(Box::new(BuoyantWeight));
        }
        let mu_r = contact.rolling_friction;
        let rolling = (mu_r > 0.0).then_some(RollingResistance { mu_r });
        let spring = contact.normal_stiffness().map(|k| {
            // Skin as for the surface forces; at the spring's small steps the fifth of a radius rules.
            let skin = (20.0 * rms_step).max(0.2 * r_min);
            SpringDashpot::new(k, contact.restitution, contact.friction, &props, dt, skin)
        });

        let velocities: Vec<Vec3> = (0..n).map(|i| init.velocities.get(i).copied().unwrap_or_else(Vec3::zeros)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(scene.run.seed);
        rng.set_stream(BROWNIAN_STREAM);
        if let Some(spring) = &spring {
            let l = sim_box.lengths();
            if let Some(k) = (0..3).find(|&k| sim_box.periodic[k] && l[k] < 2.0 * spring.list_reach()) {
                return Err(Error::input(
                    file,
                    format!(
                        "domain.size[{k}]: {:.3e} m is too small for a periodic box with the spring-dashpot contact: allowed at least {:.3e} m (twice the largest diameter plus the neighbour skin)",
                        l[k],
                        2.0 * spring.list_reach()
                    ),
                ));
            }
        }
        // Our own contact engines take pairs across faces by the minimum image: no ghosts.
        let images = if rapier_pairs && sim_box.periodic.iter().any(|&p| p) {
            // A pair can touch by the end of the next step from a gap of what both can move in a
            // step (6 rms steps each: a 6-sigma Gaussian step) plus Rapier's prediction distance.
            let margin = physics.integration_parameters.prediction_distance() + 12.0 * rms_step;
            let images = PeriodicImages::new(&sim_box, margin, IMAGE_SKIN_RMS_STEPS * rms_step);
            let reach = images.search_reach(r_max);
            let l = sim_box.lengths();
            if let Some(k) = (0..3).find(|&k| sim_box.periodic[k] && l[k] < 2.0 * reach) {
                return Err(Error::input(
                    file,
                    format!(
                        "domain.size[{k}]: {:.3e} m is too small for a periodic box at this step: allowed at least {:.3e} m (twice the largest diameter plus what a pair can move in a step)",
                        l[k],
                        2.0 * reach
                    ),
                ));
            }
            Some(images)
        } else {
            None
        };
        let mut world = World {
            scene: scene.clone(),
            physics,
            bodies,
            radii: props.iter().map(|p| p.radius).collect(),
            props,
            translation_steps,
            rotation_steps,
            positions: init.positions.clone(),
            unwrapped: init.positions.clone(),
            velocities,
            angular_velocities: vec![Vec3::zeros(); n],
            displacements: vec![Vec3::zeros(); n],
            handed_linvel: vec![Vec3::zeros(); n],
            handed_angvel: vec![Vec3::zeros(); n],
            rotations: vec![Vec3::zeros(); n],
            orientations: vec![Rotation::IDENTITY; n],
            end_velocity: vec![Vec3::zeros(); n],
            end_angular_velocity: vec![Vec3::zeros(); n],
            forces: vec![Vec3::zeros(); n],
            torques: vec![Vec3::zeros(); n],
            models,
            surface,
            rolling,
            spring,
            routing,
            contacts: Vec::new(),
            ghost_contacts: Vec::new(),
            ghost_dx: if images.is_some() { vec![Vec3::zeros(); n] } else { Vec::new() },
            images,
            owned_pairs: Vec::new(),
            sim_box,
            planar,
            brownian,
            rotational_brownian,
            kt,
            dt,
            step: 0,
            max_overlap_fraction: contact.max_overlap,
            rng,
            noise_key: ChaCha8Rng::seed_from_u64(scene.run.seed),
            profile: StepProfile::default(),
        };
        world.update_images();
        Ok(world)
    }
}

/// The scene's force models and the surface forces, as one sequence of models.
pub(super) fn all_models<'a>(
    models: &'a mut [Box<dyn ForceModel>],
    surface: &'a mut Option<SurfaceForces>,
) -> impl Iterator<Item = &'a mut dyn ForceModel> {
    models.iter_mut().map(|m| &mut **m as &mut dyn ForceModel).chain(surface.as_mut().map(|s| s as &mut dyn ForceModel))
}

/// The scene's surface-force engine, or `None` when the scene has no surface force on (it is then
/// not in the step loop at all). Verlet skin: 20 rms steps or a fifth of the smallest radius,
/// whichever is larger: the fastest of a thousand particles moves about 4.5 rms steps per step
/// (3D), so the list lasts about (10/4.5)^2 = 5 steps at least, longer at smaller steps.
pub(super) fn surface_forces(
    scene: &ResolvedScene,
    props: &[ParticleProps],
    steps: &[LangevinStep],
    sim_box: &SimBox,
    rms_step: f64,
    file: &Path,
) -> Result<Option<SurfaceForces>> {
    if scene.interactions.is_none() {
        return Ok(None);
    }
    let (_, interactions) =
        scene.surface_interactions().map_err(|e| Error::input(file, format!("{}: {}", e.key, e.message)))?;
    let Some(interactions) = interactions else { return Ok(None) };
    let r_min = props.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min);
    let skin = (20.0 * rms_step).max(0.2 * r_min);
    let settings = EncounterSettings {
        dt: scene.run.dt(),
        temperature: scene.fluid.temperature,
        planar: scene.is_planar(),
        brownian: scene.brownian.enabled,
        model: scene.run.encounter_model,
    };
    let Some(surface) = SurfaceForces::new(&interactions, scene.species.len(), props, steps, skin, settings) else {
        return Ok(None);
    };
    let l = sim_box.lengths();
    for k in 0..3 {
        if sim_box.periodic[k] && surface.list_reach() > 0.5 * l[k] {
            return Err(Error::input(
                file,
                format!(
                    "domain.size: the periodic box ({:.3e} m along axis {k}) must be at least twice the surface forces' reach ({:.3e} m: two radii plus the cutoff gap plus the neighbour skin)",
                    l[k],
                    surface.list_reach()
                ),
            ));
        }
    }
    Ok(Some(surface))
}

pub(super) fn contact_max_overlap(scene: &ResolvedScene) -> f64 {
    scene.contact.max_overlap
}

/// Refuses start positions that are not finite or overlap beyond what a run would stop at, before
/// the run starts (Rapier would otherwise push such pairs apart at the corrective-speed cap, or
/// the first step would stop as a blow-up).
pub(super) fn check_start_positions(sim_box: &SimBox, init: &InitialParticles, max_overlap: f64, file: &Path) -> Result<()> {
    if let Some(i) = init.positions.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(Error::input(file, format!("initial positions: particle {i} has a non-finite coordinate")));
    }
    let r_max = init.radii.iter().copied().fold(0.0, f64::max);
    let wrapped: Vec<Vec3> = init.positions.iter().map(|p| sim_box.wrap(p)).collect();
    let mut worst: Option<(usize, usize, f64, f64)> = None;
    let grid = CellGrid::new(&wrapped, 2.0 * r_max, Some(sim_box));
    grid.for_each_pair(&wrapped, 2.0 * r_max, |i, j, _| {
        let (ri, rj) = (init.radii[i], init.radii[j]);
        let overlap = ri + rj - sim_box.minimum_image(&wrapped[i], &wrapped[j]).norm();
        let r_star = ri * rj / (ri + rj);
        if overlap > max_overlap * r_star && worst.is_none_or(|w| overlap / r_star > w.3) {
            worst = Some((i, j, overlap, overlap / r_star));
        }
    });
    if let Some((i, j, overlap, fraction)) = worst {
        return Err(Error::input(
            file,
            format!(
                "initial positions: particles {i} and {j} overlap by {overlap:.3e} m = {:.1} % of R*; contact.max_overlap allows {:.1} %: move them apart",
                100.0 * fraction,
                100.0 * max_overlap
            ),
        ));
    }
    Ok(())
}

/// Collision groups of a real particle: with walls, ghosts and each other, or (spring-dashpot
/// contact, which takes particle pairs out of Rapier's solver) with walls only. Groups rather
/// than a contact hook returning `SolverFlags::empty()`: that keeps the pair in Rapier's narrow
/// phase (manifolds computed, impulses dropped), work the spring's own neighbour list makes useless.
pub(super) fn particle_groups(spring_dashpot: bool) -> InteractionGroups {
    let with = if spring_dashpot { WALL } else { REAL | GHOST | WALL };
    InteractionGroups::new(REAL, with, InteractionTestMode::And)
}

/// A particle's body and ball collider. Rapier's mass and inertia are the Langevin step's effective
/// ones; sleeping is off; fast rotation is allowed (rotational Brownian steps can exceed pi/4).
#[allow(clippy::too_many_arguments)]
pub(super) fn particle_body(
    props: &ParticleProps,
    translation: &LangevinStep,
    rotation: &LangevinStep,
    at: Vec3,
    planar: bool,
    scene: &ResolvedScene,
    user_data: u128,
    groups: InteractionGroups,
) -> (RigidBodyBuilder, ColliderBuilder) {
    let inertia = rotation.effective_mass;
    let mut body = RigidBodyBuilder::dynamic()
        .translation(to_rapier(&at))
        .can_sleep(false)
        .allow_fast_rotation(true)
        .linear_damping(0.0)
        .angular_damping(0.0)
        .additional_mass_properties(MassProperties::new(Vector::ZERO, translation.effective_mass, Vector::splat(inertia)))
        .user_data(user_data);
    if planar {
        body = body.enabled_translations(true, true, false).enabled_rotations(false, false, true);
    }
    let contact = &scene.contact;
    let collider = ColliderBuilder::ball(props.radius)
        .density(0.0)
        .friction(contact.friction)
        .restitution(contact.restitution)
        .collision_groups(groups)
        // Every particle pair passes the engine's filter: ghost rules, and pairs whose normal
        // contact the surface forces solve themselves (see `PairFilter`).
        .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS)
        .user_data(user_data);
    (body, collider)
}

/// Inserts a particle's body, with its collider when `with_collider`.
pub(super) fn insert_particle(
    physics: &mut PhysicsWorld,
    body: RigidBodyBuilder,
    collider: ColliderBuilder,
    with_collider: bool,
) -> RigidBodyHandle {
    if with_collider { physics.insert(body, collider).0 } else { physics.insert_body(body) }
}

/// Static walls at the box faces (x and y in planar scenes), thick enough that no step crosses
/// them; for a cylindrical vessel, its floor and lid at the z faces and
/// [`CYLINDER_SEGMENTS`] flat staves whose inner faces are tangent to its side; for a container
/// mesh, one triangle-mesh collider (its contacts with a ball are two-sided, by the closest
/// point of a triangle: a particle a step cannot carry through the surface stays inside).
pub(super) fn add_walls(physics: &mut PhysicsWorld, sim_box: &SimBox, planar: bool, r_max: f64, scene: &ResolvedScene) {
    let wall = |c: ColliderBuilder| {
        c.friction(scene.contact.friction)
            .restitution(scene.contact.restitution)
            .collision_groups(InteractionGroups::new(WALL, REAL, InteractionTestMode::And))
            .user_data(u128::MAX)
    };
    let t = 2.0 * r_max;
    if let Some(mesh) = &scene.domain.mesh {
        let vertices = mesh.vertices.iter().map(|v| to_rapier(&Vec3::from(*v))).collect();
        let container = ColliderBuilder::trimesh(vertices, mesh.triangles.clone()).expect("a checked container mesh");
        physics.colliders.insert(wall(container));
        return;
    }
    if let Some(v) = scene.domain.vessel() {
        let (r, h) = (v.radius, v.height);
        let half_height = h / 2.0 + 2.0 * t;
        let half_width = (r + t) * (std::f64::consts::PI / CYLINDER_SEGMENTS as f64).tan();
        for k in 0..CYLINDER_SEGMENTS {
            let angle = 2.0 * std::f64::consts::PI * k as f64 / CYLINDER_SEGMENTS as f64;
            let (sin, cos) = angle.sin_cos();
            let c = Vec3::new(v.centre[0] + (r + t / 2.0) * cos, v.centre[1] + (r + t / 2.0) * sin, h / 2.0);
            let stave = ColliderBuilder::cuboid(t / 2.0, half_width, half_height)
                .translation(to_rapier(&c))
                .rotation(to_rapier(&Vec3::new(0.0, 0.0, angle)));
            physics.colliders.insert(wall(stave));
        }
        for z in [-t / 2.0, h + t / 2.0] {
            let c = Vec3::new(v.centre[0], v.centre[1], z);
            let plate = ColliderBuilder::cuboid(r + 2.0 * t, r + 2.0 * t, t / 2.0).translation(to_rapier(&c));
            physics.colliders.insert(wall(plate));
        }
        return;
    }
    let l = sim_box.lengths();
    let centre = (sim_box.lo + sim_box.hi) / 2.0;
    let thick = Vec3::new(l.x / 2.0 + 2.0 * t, l.y / 2.0 + 2.0 * t, if planar { 2.0 * t } else { l.z / 2.0 + 2.0 * t });
    let axes = if planar { 2 } else { 3 };
    for a in 0..axes {
        for side in [-1.0, 1.0] {
            let mut half = thick;
            half[a] = t / 2.0;
            let mut c = centre;
            c[a] += side * (l[a] / 2.0 + t / 2.0);
            physics.colliders.insert(wall(ColliderBuilder::cuboid(half.x, half.y, half.z).translation(to_rapier(&c))));
        }
    }
}
