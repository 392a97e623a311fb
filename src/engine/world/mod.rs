//! The world: one dynamic Rapier body per particle (with a ball collider when Rapier has
//! contacts to solve for it), our force models, and the step that joins them.
//!
//! Who solves particle contacts is decided once, when the world is built, by
//! [`ContactRouting`] (per species pair and for the walls: Rapier's constraint, the surface
//! forces' bond solve or the spring-dashpot). When no pair is Rapier's, particle pairs never enter
//! Rapier; with no walls either, particles have no collider and the bodies are moved by their
//! velocity without Rapier's pipeline.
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
use crate::forces::{BuoyantWeight, HasPairHistory, ForceContext, ForceModel, RollingResistance, StepMotion, SurfaceForces};
use crate::forces::surface_forces::{BondSolveCounts, EncounterCounts, EncounterSettings, SpeciesJudgement};
use crate::scene::contact::{WALL_DAMPING_RATIO, WALL_NATURAL_PERIOD_STEPS};
use crate::scene::{Boundary, ResolvedScene};
use crate::snapshot::{Contact, ParticleSet, Snapshot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rapier3d_f64::prelude::*;
use std::path::Path;

mod build;
pub mod checkpoint;
mod diagnostics;
mod rapier_bridge;
mod step;

use super::contacts::{ContactRouting, ContactSolver, Walls};
use build::{add_walls, all_models, insert_particle, particle_body, particle_groups};
use rapier_bridge::{PairFilter, to_rapier};

/// Random streams drawn from the scene seed: one for placement, one for the Brownian forces.
const PLACEMENT_STREAM: u64 = 1;
const BROWNIAN_STREAM: u64 = 2;

/// Verlet skin of the periodic images' candidate list, in rms steps (of the most mobile
/// particle, per axis). The list is rebuilt when a particle has moved half the skin; over K steps
/// the farthest of N particles moves about x_N sqrt(K) rms steps, with x_N = 4.0 / 4.6 / 5.1 at
/// N = 1e3 / 1e4 / 1e5 (the 1 - 1/N quantile of a chi distribution with 3 degrees of freedom),
/// so 40 rms steps rebuild every (40 / (2 x_N))^2 = 25 / 19 / 15 steps in free diffusion.
const IMAGE_SKIN_RMS_STEPS: f64 = 40.0;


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
    scene: ResolvedScene,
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
    /// Who solves each contact, decided when the world was built.
    routing: ContactRouting,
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
    /// The bond solve's draws (encounters decided, wells released), in the solve's order.
    rng: ChaCha8Rng,
    /// The scene seed's key, from which each particle's Brownian draws come
    /// ([`step::block_noise`]: a stream per block of particles).
    noise_key: ChaCha8Rng,
    profile: StepProfile,
}


impl World {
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
    /// The encounter model's and the limiters' counts so far (zero without surface forces).
    pub fn encounter_counts(&self) -> EncounterCounts {
        self.surface.as_ref().map_or_else(EncounterCounts::default, |s| s.encounter_counts())
    }

    /// The pairs (i < j) held in secondary minima by the encounter model (empty without).
    pub fn held_pairs(&self) -> Vec<(u32, u32)> {
        self.surface.as_ref().map_or_else(Vec::new, |s| s.held_pairs())
    }

    /// The bond solve's counters ([`SurfaceForces::bond_solve_counts`]; zero without surface
    /// forces).
    pub fn bond_solve_counts(&self) -> BondSolveCounts {
        self.surface.as_ref().map_or_else(BondSolveCounts::default, |s| s.bond_solve_counts())
    }

    /// Restores the bond solve's counters a checkpoint's recorder kept.
    pub fn set_bond_solve_counts(&mut self, counts: BondSolveCounts) {
        if let Some(s) = &mut self.surface {
            s.set_bond_solve_counts(counts);
        }
    }

    /// Restores the encounter counts a checkpoint's recorder kept.
    pub fn set_encounter_counts(&mut self, counts: EncounterCounts) {
        if let Some(s) = &mut self.surface {
            s.set_encounter_counts(counts);
        }
    }

    /// How the step treats each species pair's barrier (empty without surface forces or
    /// Brownian motion).
    pub fn encounter_judgements(&self) -> &[SpeciesJudgement] {
        self.surface.as_ref().map_or(&[], |s| s.judgements())
    }

    pub fn capture_limited_pairs(&self) -> u64 {
        self.surface.as_ref().map_or(0, |s| s.capture_limited_pairs())
    }

    /// The contact models with per-pair history, in a fixed order (the checkpoint's).
    fn history_models(&self) -> Vec<&dyn HasPairHistory> {
        let spring = self.spring.as_ref().map(|m| m as &dyn HasPairHistory);
        spring.into_iter().chain(self.surface.as_ref().map(|m| m as &dyn HasPairHistory)).collect()
    }

    fn history_models_mut(&mut self) -> Vec<&mut dyn HasPairHistory> {
        let spring = self.spring.as_mut().map(|m| m as &mut dyn HasPairHistory);
        spring.into_iter().chain(self.surface.as_mut().map(|m| m as &mut dyn HasPairHistory)).collect()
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

    pub fn scene(&self) -> &ResolvedScene {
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

    /// Who solves each contact ([`ContactRouting`]).
    pub fn contact_routing(&self) -> &ContactRouting {
        &self.routing
    }

    /// Whether Rapier sees particle pairs (no engine of ours solves their contact).
    pub(super) fn rapier_pairs(&self) -> bool {
        self.routing.rapier_pairs()
    }

    /// Whether particles have Rapier colliders (particle pairs or walls need them).
    pub(super) fn colliders(&self) -> bool {
        self.routing.colliders()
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
