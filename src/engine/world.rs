//! The world: one dynamic Rapier body per particle (with a ball collider when Rapier has
//! contacts to solve for it), our force models, and the step that joins them.
//!
//! Who solves particle contacts: Rapier's constraint (default), unless an engine of ours does.
//! The spring-dashpot model takes them all. So do the surface forces when every pair of the scene
//! attracts (bonds and guards with friction and rolling resistance, [`SurfaceForces`]). Then
//! particle pairs never enter Rapier; with no walls either, particles have no collider and the
//! bodies are moved by their velocity without Rapier's pipeline.
//!
//! Each step: the force models add their forces; the exact Langevin update ([`LangevinStep`])
//! turns force, drag and Brownian noise into the step's displacement, handed to Rapier as the
//! velocity it integrates (Rapier's own damping and gravity are off); Rapier moves the bodies and
//! resolves contacts; the contact's velocity change is added to the physical velocity. Rapier's
//! masses are the Langevin step's effective masses, so contact corrections are shared by mobility
//! in the overdamped limit and by mass in the inertial one.

use crate::theory::langevin::LangevinStep;
use crate::timestep::{self, MAX_DRIFT_FRACTION, rms_step};
use crate::theory::particle::ParticleProps;
use super::periodic::{GHOST, GHOST_FLAG, GhostFilter, PeriodicImages, REAL, Shift, WALL};
use super::placement;
use crate::geom::{CellGrid, Dim, SimBox, UnionFind, Vec3};
use crate::constants::BOLTZMANN;
use crate::error::{Error, Result};
use crate::forces::spring_dashpot::SpringDashpot;
use crate::forces::{BuoyantWeight, ForceContext, ForceModel, RollingResistance, StepMotion, SurfaceForces};
use crate::scene::contact::{WALL_DAMPING_RATIO, WALL_NATURAL_PERIOD_STEPS};
use crate::scene::{Boundary, Scene};
use crate::snapshot::{Contact, ParticleSet, Snapshot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::prelude::*;
use std::path::Path;

/// State capture and restore (a child module, so that it sees the world's fields).
#[path = "checkpoint.rs"]
pub mod checkpoint;

/// Random streams drawn from the scene seed: one for placement, one for the Brownian forces.
const PLACEMENT_STREAM: u64 = 1;
const BROWNIAN_STREAM: u64 = 2;

/// Verlet skin of the periodic images' candidate list, in rms steps (of the most mobile
/// particle, per axis). The list is rebuilt when a particle has moved half the skin; over K steps
/// the farthest of N particles moves about x_N sqrt(K) rms steps, with x_N = 4.0 / 4.6 / 5.1 at
/// N = 1e3 / 1e4 / 1e5 (the 1 - 1/N quantile of a chi distribution with 3 degrees of freedom),
/// so 40 rms steps rebuild every (40 / (2 x_N))^2 = 25 / 19 / 15 steps in free diffusion.
const IMAGE_SKIN_RMS_STEPS: f64 = 40.0;

fn to_rapier(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn from_rapier(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// Initial state of the particles, for worlds built from given positions (tests, resumed runs).
#[derive(Debug, Clone, Default)]
pub struct InitialParticles {
    pub species: Vec<u32>,
    pub radii: Vec<f64>,
    pub positions: Vec<Vec3>,
    /// Optional initial velocities (zero when empty).
    pub velocities: Vec<Vec3>,
}

/// Wall time spent in each part of the step since the world was built, s (benchmarks read it to
/// see what dominates; four clock reads per step, nothing per particle).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepProfile {
    /// Force models.
    pub forces_s: f64,
    /// Exact Langevin update, rolling resistance, velocities handed to Rapier.
    pub langevin_s: f64,
    /// Rapier's step (broad and narrow phase, contact solver, integration), ghosts' sync included.
    pub rapier_s: f64,
    /// Reading back positions and velocities, contact list, overlap check.
    pub after_s: f64,
    /// Periodic ghosts: joins across faces and the search for pairs that need ghosts.
    pub images_s: f64,
}

/// A running simulation.
pub struct World {
    scene: Scene,
    physics: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    props: Vec<ParticleProps>,
    radii: Vec<f64>,
    translation_steps: Vec<LangevinStep>,
    rotation_steps: Vec<LangevinStep>,
    /// Wrapped positions (outputs, pair forces with the minimum image), m.
    positions: Vec<Vec3>,
    /// Rapier's translations: unwrapped, so aggregates stay whole across periodic faces, m.
    unwrapped: Vec<Vec3>,
    velocities: Vec<Vec3>,
    angular_velocities: Vec<Vec3>,
    /// Displacement since the start, not wrapped, m (for mean square displacements).
    displacements: Vec<Vec3>,
    handed_linvel: Vec<Vec3>,
    handed_angvel: Vec<Vec3>,
    /// The step's rotation per particle, rad (before it is handed to Rapier as a velocity).
    rotations: Vec<Vec3>,
    /// Orientations, integrated exactly here: Rapier's linearised quaternion update turns a body
    /// by 2 atan(w dt/2) per substep, short of w dt at large angles (spheres' contacts do not
    /// depend on orientation, so only outputs and rotational diffusion see it).
    orientations: Vec<Rotation>,
    end_velocity: Vec<Vec3>,
    end_angular_velocity: Vec<Vec3>,
    forces: Vec<Vec3>,
    torques: Vec<Vec3>,
    models: Vec<Box<dyn ForceModel>>,
    /// The scene's surface forces, when any is on: explicit beyond contact, implicit bonds at it.
    surface: Option<SurfaceForces>,
    rolling: Option<RollingResistance>,
    /// The explicit spring-dashpot contact between particles (`[contact] model = "spring_dashpot"`):
    /// Rapier then never sees particle pairs (collision groups) and solves walls only.
    spring: Option<SpringDashpot>,
    contacts: Vec<Contact>,
    /// Contacts through ghosts in the last step: (real particle, ghost's particle, ghost's shift).
    ghost_contacts: Vec<(usize, usize, Shift)>,
    /// Scratch for the read-back: each particle's displacement through its ghosts' contacts, m.
    /// All zero between steps (only ghosts' particles are touched, and reset), so a periodic step
    /// neither allocates nor clears it whole.
    ghost_dx: Vec<Vec3>,
    images: Option<PeriodicImages>,
    /// Particle pairs (i < j) whose normal contact this step's surface forces solved with the
    /// bonds; Rapier's solver leaves them alone ([`PairFilter`]).
    owned_pairs: Vec<(u32, u32)>,
    sim_box: SimBox,
    planar: bool,
    brownian: bool,
    rotational_brownian: bool,
    kt: f64,
    dt: f64,
    step: u64,
    max_overlap_fraction: f64,
    rng: ChaCha8Rng,
    profile: StepProfile,
}

impl World {
    /// Builds the world of a resolved scene, placing particles at random without overlap.
    pub fn new(scene: &Scene, file: &Path) -> Result<World> {
        let sim_box = scene.domain.sim_box();
        let seed = scene.run.seed.expect("resolved seed");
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
    pub fn with_particles(scene: &Scene, init: InitialParticles, file: &Path) -> Result<World> {
        let sim_box = scene.domain.sim_box();
        let planar = scene.is_planar();
        let dt = scene.run.dt();
        let kt = BOLTZMANN * scene.fluid.temperature.expect("resolved");
        let brownian = scene.brownian.enabled.unwrap_or(true);
        let rotational_brownian = scene.brownian.rotational.unwrap_or(true);
        let n = init.positions.len();
        let medium = scene.medium();
        let props: Vec<ParticleProps> = (0..n)
            .map(|i| {
                let s = init.species[i];
                ParticleProps::new(init.radii[i], scene.species[s as usize].density, &medium, s)
            })
            .collect();
        let volume_fraction: f64 = scene.species.iter().map(|s| s.volume_fraction.unwrap_or(0.0)).sum();
        let temperature = scene.fluid.temperature.expect("resolved");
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
        // Caps set from the physics, not Rapier's game defaults (engine.md): a step moves a body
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
        if let Some(surface) = surface.as_mut() {
            if spring_dashpot {
                // The spring-dashpot contact needs its overlap: bonds only hold against separation.
                surface.leave_contact_to_forces();
            } else {
                surface.set_contact_friction(contact.friction.expect("resolved"), contact.rolling_friction.expect("resolved"));
                // Our guards are inelastic: a restitution above 0 keeps particle pairs in Rapier.
                if surface.can_take_all_contacts(&props) && contact.restitution == Some(0.0) {
                    surface.take_all_contacts();
                }
            }
        }
        // Particle pairs are Rapier contacts only when no engine of ours solves them; without
        // them and without walls a particle needs no collider (Rapier then only integrates).
        let rapier_pairs = rapier_solves_pairs(spring_dashpot, surface.as_ref());
        let colliders = needs_colliders(rapier_pairs, scene);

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
        if scene.domain.boundary == Some(Boundary::Walls) {
            add_walls(&mut physics, &sim_box, planar, r_max, scene);
        }

        let mut models: Vec<Box<dyn ForceModel>> = Vec::new();
        if props.iter().any(|p| p.body_force != Vec3::zeros()) {
            models.push(Box::new(BuoyantWeight));
        }
        let mu_r = contact.rolling_friction.expect("resolved");
        let rolling = (mu_r > 0.0).then_some(RollingResistance { mu_r });
        let spring = contact.normal_stiffness().map(|k| {
            // Skin as for the surface forces; at the spring's small steps the fifth of a radius rules.
            let skin = (20.0 * rms_step).max(0.2 * r_min);
            SpringDashpot::new(k, contact.restitution.expect("resolved"), contact.friction.expect("resolved"), &props, dt, skin)
        });

        let velocities: Vec<Vec3> = (0..n).map(|i| init.velocities.get(i).copied().unwrap_or_else(Vec3::zeros)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(scene.run.seed.expect("resolved"));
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
            max_overlap_fraction: contact.max_overlap.expect("resolved"),
            rng,
            profile: StepProfile::default(),
        };
        world.update_images();
        Ok(world)
    }

    /// Adds a force model to the step loop (scene-driven models are added by [`World::new`]).
    pub fn add_model(&mut self, model: Box<dyn ForceModel>) {
        self.models.push(model);
    }

    /// The names of the force models in the step loop.
    pub fn model_names(&self) -> Vec<&'static str> {
        let surface = self.surface.as_ref().map(|s| s.name());
        let spring = self.spring.as_ref().map(|s| s.name());
        self.models.iter().map(|m| m.name()).chain(surface).chain(spring).collect()
    }

    /// Pair-steps so far in which the surface forces' capture limiter acted: the step did not
    /// resolve that pair's approach (see [`crate::forces::surface_forces`]). 0 without surface forces.
    pub fn capture_limited_pairs(&self) -> u64 {
        self.surface.as_ref().map_or(0, |s| s.capture_limited_pairs())
    }

    /// The surface-force engine, if the scene has surface forces on.
    pub fn surface_forces(&self) -> Option<&SurfaceForces> {
        self.surface.as_ref()
    }

    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    pub fn step_count(&self) -> u64 {
        self.step
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn props(&self) -> &[ParticleProps] {
        &self.props
    }

    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    pub fn velocities(&self) -> &[Vec3] {
        &self.velocities
    }

    pub fn angular_velocities(&self) -> &[Vec3] {
        &self.angular_velocities
    }

    /// Displacements since the start, unwrapped across periodic faces, m.
    pub fn displacements(&self) -> &[Vec3] {
        &self.displacements
    }

    /// Orientation of particle `i` as a unit quaternion `[w, x, y, z]`.
    pub fn orientation(&self, i: usize) -> [f64; 4] {
        let q = self.orientations[i];
        [q.w, q.x, q.y, q.z]
    }

    /// Touching pairs at the end of the last step.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    pub fn sim_box(&self) -> &SimBox {
        &self.sim_box
    }

    /// Number of ghost bodies standing in for particles across periodic faces.
    pub fn ghost_count(&self) -> usize {
        self.images.as_ref().map_or(0, |g| g.len())
    }

    /// Builds of the periodic images' candidate list so far (0 without periodic axes).
    pub fn image_list_rebuilds(&self) -> u64 {
        self.images.as_ref().map_or(0, |g| g.rebuilds())
    }

    /// Pairs in the periodic images' neighbour list, and those of them tested each step.
    pub fn image_list_sizes(&self) -> (usize, usize) {
        self.images.as_ref().map_or((0, 0), |g| g.list_sizes())
    }

    /// Rapier's integration parameters, as set from the physics.
    pub fn integration_parameters(&self) -> &IntegrationParameters {
        &self.physics.integration_parameters
    }

    /// Sets particle `i`'s velocity, m/s (tests and initial conditions).
    pub fn set_velocity(&mut self, i: usize, v: Vec3) {
        self.velocities[i] = v;
    }

    /// Rapier's integration parameters, for benchmarks that measure what each setting costs.
    pub fn integration_parameters_mut(&mut self) -> &mut IntegrationParameters {
        &mut self.physics.integration_parameters
    }

    /// Wall time spent in each part of the step so far.
    pub fn profile(&self) -> StepProfile {
        self.profile
    }

    /// Whether Rapier sees particle pairs (no engine of ours solves their contact).
    pub(super) fn rapier_pairs(&self) -> bool {
        rapier_solves_pairs(self.spring.is_some(), self.surface.as_ref())
    }

    /// Whether particles have Rapier colliders (particle pairs or walls need them).
    pub(super) fn colliders(&self) -> bool {
        needs_colliders(self.rapier_pairs(), &self.scene)
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<()> {
        let t0 = std::time::Instant::now();
        self.accumulate_forces();
        let t1 = std::time::Instant::now();
        self.owned_pairs.clear();
        if let Some(surface) = &self.surface {
            surface.constrained_pairs(&mut self.owned_pairs);
            self.owned_pairs.sort_unstable();
        }
        self.advance_langevin();
        self.check_drift()?;
        let t2 = std::time::Instant::now();
        if let Some(images) = &mut self.images {
            images.sync(&mut self.physics, &self.bodies);
        }
        // Without colliders (our engines solve every contact, and there are no walls) a Rapier
        // step would only move each body by its velocity: the read-back does that from our own
        // arrays ([`World::read_back_particles`]). The bodies are left where they were; a
        // checkpoint's rebuild places them afresh.
        if self.colliders() {
            if self.images.is_some() || self.surface.is_some() {
                let filter = PairFilter { owned: &self.owned_pairs };
                self.physics.step_with_events(&filter, &());
            } else {
                self.physics.step();
            }
        }
        let t3 = std::time::Instant::now();
        self.read_back()?;
        self.step += 1;
        self.collect_contacts();
        let checked = self.check_overlaps();
        let t4 = std::time::Instant::now();
        self.join_across_faces();
        self.update_images();
        let t5 = std::time::Instant::now();
        let p = &mut self.profile;
        p.forces_s += (t1 - t0).as_secs_f64();
        p.langevin_s += (t2 - t1).as_secs_f64();
        p.rapier_s += (t3 - t2).as_secs_f64();
        p.after_s += (t4 - t3).as_secs_f64();
        p.images_s += (t5 - t4).as_secs_f64();
        checked
    }

    /// What force models read: the state at the start of the step.
    fn force_context(&self) -> ForceContext<'_> {
        ForceContext {
            positions: &self.positions,
            velocities: &self.velocities,
            angular_velocities: &self.angular_velocities,
            props: &self.props,
            contacts: &self.contacts,
            sim_box: &self.sim_box,
            planar: self.planar,
            dt: self.dt,
        }
    }

    fn accumulate_forces(&mut self) {
        let mut forces = std::mem::take(&mut self.forces);
        let mut torques = std::mem::take(&mut self.torques);
        let mut models = std::mem::take(&mut self.models);
        let mut surface = self.surface.take();
        let mut spring = self.spring.take();
        forces.iter_mut().for_each(|f| *f = Vec3::zeros());
        torques.iter_mut().for_each(|t| *t = Vec3::zeros());
        let ctx = self.force_context();
        for model in all_models(&mut models, &mut surface) {
            model.accumulate(&ctx, &mut forces, &mut torques);
        }
        // Last: its predictor reads the forces of the others.
        if let Some(spring) = &mut spring {
            spring.accumulate(&ctx, &mut forces, &mut torques);
        }
        (self.forces, self.torques, self.models, self.surface, self.spring) = (forces, torques, models, surface, spring);
    }

    /// Stops the run when a step would move a particle by more than half its radius beyond what
    /// its thermal noise can (8 standard deviations): the step cannot resolve its forces, and
    /// contacts would be passed through. Checked on the final step, after the implicit bonds.
    fn check_drift(&mut self) -> Result<()> {
        for i in 0..self.bodies.len() {
            let moved = self.handed_linvel[i].norm() * self.dt;
            let allowed = MAX_DRIFT_FRACTION * self.radii[i] + 8.0 * self.translation_steps[i].displacement_noise();
            if moved > allowed || !moved.is_finite() {
                let what = if moved.is_finite() {
                    format!(
                        "its forces would move it by {moved:.3e} m in one step, {:.0} % of its radius (allowed {:.0} % plus its thermal step): lower dt",
                        100.0 * moved / self.radii[i],
                        100.0 * MAX_DRIFT_FRACTION
                    )
                } else {
                    "its force became non-finite".to_string()
                };
                return Err(self.blow_up(i, what));
            }
        }
        Ok(())
    }

    /// The exact drag + Brownian update, then the implicit stages on the free step: adhesive
    /// bonds on the displacements, rolling resistance on the rotations; each body gets the step's
    /// displacement and rotation as its velocities.
    fn advance_langevin(&mut self) {
        let (translation_axes, rotation_axes): (&[usize], &[usize]) =
            if self.planar { (&[0, 1], &[2]) } else { (&[0, 1, 2], &[0, 1, 2]) };
        for i in 0..self.bodies.len() {
            let mut dx = Vec3::zeros();
            let mut v = Vec3::zeros();
            let ts = &self.translation_steps[i];
            for &a in translation_axes {
                let (z1, z2) = normals(&mut self.rng, self.brownian);
                (dx[a], v[a]) = ts.advance(self.velocities[i][a], self.forces[i][a], z1, z2);
            }
            let mut dtheta = Vec3::zeros();
            let mut w = Vec3::zeros();
            let rs = &self.rotation_steps[i];
            for &a in rotation_axes {
                let (z1, z2) = normals(&mut self.rng, self.rotational_brownian);
                (dtheta[a], w[a]) = rs.advance(self.angular_velocities[i][a], self.torques[i][a], z1, z2);
            }
            self.handed_linvel[i] = dx / self.dt;
            self.rotations[i] = dtheta;
            self.end_velocity[i] = v;
            self.end_angular_velocity[i] = w;
        }
        if let Some(surface) = &mut self.surface {
            let mut motion = StepMotion {
                handed: &mut self.handed_linvel,
                end_velocity: &mut self.end_velocity,
                rotations: &mut self.rotations,
                end_angular_velocity: &mut self.end_angular_velocity,
            };
            surface.hold_bonds(&self.translation_steps, &self.rotation_steps, self.dt, (&self.forces, &self.torques), &mut motion);
        }
        // Pairs the surface forces constrained this step had their rolling resistance there.
        let skip: &[(u32, u32)] = if self.spring.is_some() { &[] } else { &self.owned_pairs };
        if let Some(rolling) = &self.rolling {
            rolling.apply(
                &self.contacts,
                skip,
                &self.positions,
                &self.radii,
                &self.sim_box,
                &self.rotation_steps,
                &mut self.rotations,
                &mut self.end_angular_velocity,
            );
        }
        for i in 0..self.bodies.len() {
            self.handed_angvel[i] = self.rotations[i] / self.dt;
            if self.colliders() {
                let body = &mut self.physics.bodies[self.bodies[i]];
                body.set_linvel(to_rapier(&self.handed_linvel[i]), true);
                body.set_angvel(to_rapier(&self.handed_angvel[i]), true);
            }
        }
    }

    /// Reads Rapier's result: positions, and the contact solver's velocity change added to the
    /// physical velocity; folds ghosts' corrections into their particles and wraps periodic positions.
    fn read_back(&mut self) -> Result<()> {
        let mut extra_dx = std::mem::take(&mut self.ghost_dx);
        if let Some(images) = &self.images {
            for g in images.ghosts() {
                let i = g.particle as usize;
                let body = &self.physics.bodies[g.body];
                let moved = from_rapier(body.translation()) - g.start;
                extra_dx[i] += moved - self.handed_linvel[i] * self.dt;
                self.end_velocity[i] += from_rapier(body.linvel()) - self.handed_linvel[i];
                let dw = from_rapier(body.angvel()) - self.handed_angvel[i];
                self.end_angular_velocity[i] += dw;
                self.rotations[i] += dw * self.dt;
            }
        }
        let result = self.read_back_particles(&extra_dx);
        if let Some(images) = &self.images {
            for g in images.ghosts() {
                extra_dx[g.particle as usize] = Vec3::zeros();
            }
        }
        self.ghost_dx = extra_dx;
        result
    }

    /// The per-particle part of [`World::read_back`]; `extra_dx` is empty without periodic axes.
    fn read_back_particles(&mut self, extra_dx: &[Vec3]) -> Result<()> {
        if !self.colliders() {
            return self.advance_without_rapier();
        }
        for i in 0..self.bodies.len() {
            let body = &mut self.physics.bodies[self.bodies[i]];
            let mut p = from_rapier(body.translation());
            if let Some(dx) = extra_dx.get(i) {
                p += dx;
            }
            let v = self.end_velocity[i] + from_rapier(body.linvel()) - self.handed_linvel[i];
            let dw = from_rapier(body.angvel()) - self.handed_angvel[i];
            let w = self.end_angular_velocity[i] + dw;
            let turn = self.rotations[i] + dw * self.dt;
            let q = (Rotation::from_scaled_axis(to_rapier(&turn)) * self.orientations[i]).normalize();
            self.orientations[i] = q;
            body.set_rotation(q, true);
            if !(p.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite()) && w.iter().all(|x| x.is_finite())) {
                return Err(self.blow_up(i, "its position or velocity became non-finite".to_string()));
            }
            self.displacements[i] += p - self.unwrapped[i];
            if extra_dx.get(i).is_some_and(|dx| *dx != Vec3::zeros()) {
                body.set_translation(to_rapier(&p), true);
            }
            self.unwrapped[i] = p;
            self.positions[i] = self.sim_box.wrap(&p);
            self.velocities[i] = v;
            self.angular_velocities[i] = w;
        }
        Ok(())
    }

    /// The read-back when Rapier holds the bodies only: each particle moves by its step's
    /// displacement and turns by its rotation, as a Rapier step without contacts would move it.
    fn advance_without_rapier(&mut self) -> Result<()> {
        for i in 0..self.bodies.len() {
            let p = self.unwrapped[i] + self.handed_linvel[i] * self.dt;
            let (v, w) = (self.end_velocity[i], self.end_angular_velocity[i]);
            if !(p.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite()) && w.iter().all(|x| x.is_finite())) {
                return Err(self.blow_up(i, "its position or velocity became non-finite".to_string()));
            }
            self.orientations[i] = (Rotation::from_scaled_axis(to_rapier(&self.rotations[i])) * self.orientations[i]).normalize();
            self.displacements[i] += p - self.unwrapped[i];
            self.unwrapped[i] = p;
            self.positions[i] = self.sim_box.wrap(&p);
            self.velocities[i] = v;
            self.angular_velocities[i] = w;
        }
        Ok(())
    }

    fn update_images(&mut self) {
        let Some(images) = &mut self.images else { return };
        let (props, rsteps, tsteps, planar, scene) =
            (&self.props, &self.rotation_steps, &self.translation_steps, self.planar, &self.scene);
        images.update(&self.unwrapped, &self.displacements, &self.radii, &mut self.physics, |i, at, physics| {
            let (body, collider) = particle_body(
                &props[i],
                &tsteps[i],
                &rsteps[i],
                at,
                planar,
                scene,
                GHOST_FLAG | i as u128,
                InteractionGroups::new(GHOST, REAL, InteractionTestMode::And),
            );
            physics.insert(body, collider.active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS)).0
        });
    }

    /// Particle index of a collider: real particles and ghosts both map to the particle.
    fn particle_of(&self, collider: ColliderHandle) -> Option<usize> {
        let c = self.physics.colliders.get(collider)?;
        let group = c.collision_groups().memberships;
        if group == WALL {
            return None;
        }
        Some((c.user_data & 0xffff_ffff) as usize)
    }

    fn collect_contacts(&mut self) {
        if let Some(spring) = &mut self.spring {
            // Sorted by (i, j) already: the list is.
            self.contacts =
                spring.contacts(&self.positions, &self.velocities, &self.angular_velocities, &self.props, &self.sim_box);
            return;
        }
        self.contacts.clear();
        self.ghost_contacts.clear();
        // Pairs the surface forces constrain: their contact as solved there, first, so that the
        // deduplication below keeps it over Rapier's (which saw no impulse for them).
        if let Some(surface) = &self.surface {
            surface.contacts(&self.positions, &self.sim_box, &mut self.contacts);
            if surface.owns_contacts() {
                self.contacts.sort_by_key(|c| (c.i, c.j));
                return;
            }
        }
        for pair in self.physics.narrow_phase.contact_pairs() {
            if !pair.has_any_active_contact() {
                continue;
            }
            let (Some(i), Some(j)) = (self.particle_of(pair.collider1), self.particle_of(pair.collider2)) else {
                continue;
            };
            if i == j {
                continue;
            }
            if let Some(images) = &self.images {
                for (real, ghost) in [(pair.collider1, pair.collider2), (pair.collider2, pair.collider1)] {
                    if self.physics.colliders[ghost].user_data & GHOST_FLAG != 0 {
                        let (r, g) = (self.particle_of(real).unwrap(), self.particle_of(ghost).unwrap());
                        let shift = images.shift_between(&self.unwrapped[r], &self.unwrapped[g]);
                        self.ghost_contacts.push((r, g, shift));
                    }
                }
            }
            let d = self.sim_box.minimum_image(&self.positions[i], &self.positions[j]).norm();
            let gap = d - self.props[i].radius - self.props[j].radius;
            let normal_force = pair.total_impulse_magnitude() / self.dt;
            let (i, j) = (i.min(j) as u32, i.max(j) as u32);
            self.contacts.push(Contact { i, j, gap, normal_force });
        }
        // Rapier's pair order depends on its internal storage: sort so outputs are reproducible.
        // Stable: of a pair listed twice, the surface forces' entry comes first and is kept.
        self.contacts.sort_by_key(|c| (c.i, c.j));
        self.contacts.dedup_by(|later, first| (later.i, later.j) == (first.i, first.j));
    }

    /// Makes contacts through ghosts direct: the smaller of the two aggregates is moved by the
    /// lattice vector next to the other (see [`super::periodic`]).
    fn join_across_faces(&mut self) {
        if self.ghost_contacts.is_empty() {
            return;
        }
        let n = self.bodies.len();
        let mut sets = UnionFind::new(n);
        let ghost_pairs: std::collections::HashSet<(u32, u32)> =
            self.ghost_contacts.iter().map(|&(a, b, _)| (a.min(b) as u32, a.max(b) as u32)).collect();
        for c in &self.contacts {
            if !ghost_pairs.contains(&(c.i, c.j)) {
                sets.union(c.i as usize, c.j as usize);
            }
        }
        let mut moved = vec![false; n];
        for &(real, ghost, shift) in &self.ghost_contacts.clone() {
            let (a, b) = (sets.find(real), sets.find(ghost));
            if a == b || moved[real] || moved[ghost] {
                continue;
            }
            let (size_a, size_b) = (sets.set_size(a), sets.set_size(b));
            let images = self.images.as_ref().expect("ghost contacts need images");
            let (root, vector) = if size_b <= size_a {
                (b, images.shift_vector(&shift))
            } else {
                (a, -images.shift_vector(&shift))
            };
            for k in 0..n {
                if sets.find(k) == root {
                    self.unwrapped[k] += vector;
                    moved[k] = true;
                    self.physics.bodies[self.bodies[k]].set_translation(to_rapier(&self.unwrapped[k]), true);
                }
            }
            sets.union(a, b);
        }
        if let Some(images) = &mut self.images {
            images.forget(&moved, &mut self.physics);
        }
    }

    fn check_overlaps(&mut self) -> Result<()> {
        for k in 0..self.contacts.len() {
            let c = self.contacts[k];
            let (ri, rj) = (self.props[c.i as usize].radius, self.props[c.j as usize].radius);
            let r_star = ri * rj / (ri + rj);
            if -c.gap > self.max_overlap_fraction * r_star {
                return Err(self.blow_up(
                    c.i as usize,
                    format!(
                        "it overlaps particle {} by {:.3e} m = {:.1} % of R* (contact.max_overlap allows {:.1} %)",
                        c.j,
                        -c.gap,
                        -100.0 * c.gap / r_star,
                        100.0 * self.max_overlap_fraction
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The run-stopping error for particle `i`, naming the step and the largest force term on it.
    fn blow_up(&mut self, i: usize, what: String) -> Error {
        let mut terms: Vec<(String, f64)> = Vec::new();
        let mut models = std::mem::take(&mut self.models);
        let mut surface = self.surface.take();
        let ctx = self.force_context();
        let n = self.bodies.len();
        for model in all_models(&mut models, &mut surface) {
            // Each model alone, into scratch buffers: the failing state is left as it is.
            let mut f = vec![Vec3::zeros(); n];
            let mut t = vec![Vec3::zeros(); n];
            model.accumulate(&ctx, &mut f, &mut t);
            terms.push((model.name().to_string(), f[i].norm()));
        }
        (self.models, self.surface) = (models, surface);
        if let Some(spring) = &self.spring {
            // A copy: its pass updates the tangential history, which stays as it failed.
            let mut model = spring.clone();
            let mut f = vec![Vec3::zeros(); n];
            let mut t = vec![Vec3::zeros(); n];
            model.accumulate(&self.force_context(), &mut f, &mut t);
            terms.push((model.name().to_string(), f[i].norm()));
        }
        let p = &self.props[i];
        terms.push(("drag".to_string(), p.gamma * self.velocities[i].norm()));
        if self.brownian {
            terms.push(("brownian (rms)".to_string(), (2.0 * p.gamma * self.kt / self.dt).sqrt()));
        }
        let contact = self
            .contacts
            .iter()
            .filter(|c| c.i as usize == i || c.j as usize == i)
            .map(|c| c.normal_force)
            .fold(0.0, f64::max);
        terms.push(("contact".to_string(), contact));
        // A non-finite term is the culprit; otherwise the largest.
        let (name, value) = terms
            .iter()
            .find(|t| !t.1.is_finite())
            .or_else(|| terms.iter().max_by(|a, b| a.1.total_cmp(&b.1)))
            .cloned()
            .unwrap_or_else(|| ("none".to_string(), 0.0));
        Error::Runtime(format!(
            "blow-up at step {} (t = {:.6e} s): particle {i}: {what}; largest force term on it: {name} {value:.3e} N",
            self.step,
            self.time()
        ))
    }

    /// The plain-data state now.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            step: self.step,
            time: self.time(),
            particles: ParticleSet {
                dim: if self.planar { Dim::Two } else { Dim::Three },
                ids: (0..self.bodies.len() as u64).collect(),
                positions: self.positions.clone(),
                radii: self.radii.clone(),
                species: self.props.iter().map(|p| p.species).collect(),
                labels: None,
                sim_box: Some(self.sim_box),
            },
            velocities: self.velocities.clone(),
            angular_velocities: self.angular_velocities.clone(),
            contacts: self.contacts.clone(),
        }
    }
}

/// Rapier's contact filter: the periodic ghost rule ([`GhostFilter`]), and no impulses for pairs
/// the surface forces constrained this step (bonds and non-penetration guards, solved on the
/// free step with the exact centre distance). Rapier's solver linearises non-penetration along
/// the start-of-step normal, so a pair the guards leave exactly touching after a tangential step
/// t looks t^2/(2 R) deep to it, and its push-out opened bonds by nanometres per step at large
/// dt. The contact manifold is kept (rolling resistance of the pairs Rapier solves reads it);
/// outputs take constrained pairs from the surface forces, with the load solved there.
struct PairFilter<'a> {
    owned: &'a [(u32, u32)],
}

impl PhysicsHooks for PairFilter<'_> {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let flags = GhostFilter.filter_contact_pair(context)?;
        let a = context.colliders[context.collider1].user_data;
        let b = context.colliders[context.collider2].user_data;
        if a == u128::MAX || b == u128::MAX {
            return Some(flags); // a wall
        }
        let (i, j) = ((a & 0xffff_ffff) as u32, (b & 0xffff_ffff) as u32);
        let key = (i.min(j), i.max(j));
        if self.owned.binary_search(&key).is_ok() { Some(SolverFlags::empty()) } else { Some(flags) }
    }
}

/// The scene's force models and the surface forces, as one sequence of models.
fn all_models<'a>(
    models: &'a mut [Box<dyn ForceModel>],
    surface: &'a mut Option<SurfaceForces>,
) -> impl Iterator<Item = &'a mut dyn ForceModel> {
    models.iter_mut().map(|m| &mut **m as &mut dyn ForceModel).chain(surface.as_mut().map(|s| s as &mut dyn ForceModel))
}

fn normals(rng: &mut ChaCha8Rng, on: bool) -> (f64, f64) {
    if on {
        (StandardNormal.sample(rng), StandardNormal.sample(rng))
    } else {
        (0.0, 0.0)
    }
}

/// The scene's surface-force engine, or `None` when the scene has no surface force on (it is then
/// not in the step loop at all). Verlet skin: 20 rms steps or a fifth of the smallest radius,
/// whichever is larger: the fastest of a thousand particles moves about 4.5 rms steps per step
/// (3D), so the list lasts about (10/4.5)^2 = 5 steps at least, longer at smaller steps.
fn surface_forces(
    scene: &Scene,
    props: &[ParticleProps],
    steps: &[LangevinStep],
    sim_box: &SimBox,
    rms_step: f64,
    file: &Path,
) -> Result<Option<SurfaceForces>> {
    if scene.interactions.is_none() {
        return Ok(None);
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let (_, interactions) =
        scene.surface_interactions(dir).map_err(|e| Error::input(file, format!("{}: {}", e.key, e.message)))?;
    let Some(interactions) = interactions else { return Ok(None) };
    let r_min = props.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min);
    let skin = (20.0 * rms_step).max(0.2 * r_min);
    let Some(surface) = SurfaceForces::new(&interactions, scene.species.len(), props, steps, skin) else {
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

fn contact_max_overlap(scene: &Scene) -> f64 {
    scene.contact.max_overlap.expect("resolved")
}

/// Refuses start positions that are not finite or overlap beyond what a run would stop at, before
/// the run starts (Rapier would otherwise push such pairs apart at the corrective-speed cap, or
/// the first step would stop as a blow-up).
fn check_start_positions(sim_box: &SimBox, init: &InitialParticles, max_overlap: f64, file: &Path) -> Result<()> {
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
fn particle_body(
    props: &ParticleProps,
    translation: &LangevinStep,
    rotation: &LangevinStep,
    at: Vec3,
    planar: bool,
    scene: &Scene,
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
        .friction(contact.friction.expect("resolved"))
        .restitution(contact.restitution.expect("resolved"))
        .collision_groups(groups)
        // Every particle pair passes the engine's filter: ghost rules, and pairs whose normal
        // contact the surface forces solve themselves (see `PairFilter`).
        .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS)
        .user_data(user_data);
    (body, collider)
}

/// Whether Rapier solves particle pairs: not under the spring-dashpot contact, nor when the
/// surface forces take every contact.
fn rapier_solves_pairs(spring_dashpot: bool, surface: Option<&SurfaceForces>) -> bool {
    !spring_dashpot && !surface.is_some_and(SurfaceForces::owns_contacts)
}

/// Whether particles need Rapier colliders: for Rapier's particle pairs, or for walls.
fn needs_colliders(rapier_pairs: bool, scene: &Scene) -> bool {
    rapier_pairs || scene.domain.boundary == Some(Boundary::Walls)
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

/// Static walls at the box faces (x and y in planar scenes), thick enough that no step crosses them.
fn add_walls(physics: &mut PhysicsWorld, sim_box: &SimBox, planar: bool, r_max: f64, scene: &Scene) {
    let l = sim_box.lengths();
    let centre = (sim_box.lo + sim_box.hi) / 2.0;
    let t = 2.0 * r_max;
    let thick = Vec3::new(l.x / 2.0 + 2.0 * t, l.y / 2.0 + 2.0 * t, if planar { 2.0 * t } else { l.z / 2.0 + 2.0 * t });
    let axes = if planar { 2 } else { 3 };
    for a in 0..axes {
        for side in [-1.0, 1.0] {
            let mut half = thick;
            half[a] = t / 2.0;
            let mut c = centre;
            c[a] += side * (l[a] / 2.0 + t / 2.0);
            let collider = ColliderBuilder::cuboid(half.x, half.y, half.z)
                .translation(to_rapier(&c))
                .friction(scene.contact.friction.expect("resolved"))
                .restitution(scene.contact.restitution.expect("resolved"))
                .collision_groups(InteractionGroups::new(WALL, REAL, InteractionTestMode::And))
                .user_data(u128::MAX);
            physics.colliders.insert(collider);
        }
    }
}
