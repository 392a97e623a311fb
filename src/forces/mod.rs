//! Force models added to each step.
//!
//! Every model is one type implementing [`ForceModel`]; the world holds only the models a scene
//! switches on, so a model that is off costs nothing. Models add forces and torques to the
//! accumulators; drag and Brownian forces are not models but part of the exact integrator
//! ([`crate::theory::langevin`]), contact forces come from Rapier's solver (or, under
//! `[contact] model = "spring_dashpot"`, from [`spring_dashpot`], which the world runs after every
//! other model), and rolling resistance acts implicitly on the step's rotations ([`rolling`]).

mod bond_solve;
mod container_walls;
mod disjoint;
mod branch_mobility;
mod gravity;
mod normal_projection;
pub mod plane_walls;
mod sweep_islands;
pub mod elastic_rolling;
pub mod rolling;
pub mod spring_dashpot;
pub mod surface_forces;
pub mod tangential;


pub use gravity::BuoyantWeight;
pub use rolling::RollingResistance;
pub use bond_solve::StepMotion;
pub use surface_forces::SurfaceForces;

use crate::theory::particle::ParticleProps;
use crate::snapshot::Contact;
use crate::geom::{SimBox, Vec3};

/// What a force model may read: the state at the start of the step.
pub struct ForceContext<'a> {
    pub positions: &'a [Vec3],
    pub velocities: &'a [Vec3],
    pub angular_velocities: &'a [Vec3],
    pub props: &'a [ParticleProps],
    /// Touching pairs with their contact normal force from the previous step.
    pub contacts: &'a [Contact],
    pub sim_box: &'a SimBox,
    pub planar: bool,
    /// Length of the step being taken, s.
    pub dt: f64,
}

/// One force model: adds its forces (N) and torques (N m) for the coming step.
pub trait ForceModel: Send {
    /// Short name used in blow-up messages and benchmarks.
    fn name(&self) -> &'static str;
    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], torques: &mut [Vec3]);
}

/// Per-pair state a contact model carries from one step to the next, as the model declares it:
/// its name, the number of values per pair, and the pairs' records. Checkpoints save and restore
/// every declared history alike, so a model with new per-pair state declares it here instead of
/// needing its own checkpoint field.
#[derive(Debug, Clone, PartialEq)]
pub struct PairHistory {
    /// Unique among the models of a world; names the record in the checkpoint.
    pub name: String,
    /// Values per pair.
    pub width: usize,
    /// (i, j, values), i != j, sorted by pair; every `values` has `width` entries.
    pub records: Vec<(u32, u32, Vec<f64>)>,
}

/// A contact model with per-pair history ([`PairHistory`]).
pub trait HasPairHistory {
    /// The history's name ([`PairHistory::name`]), known without building the records.
    fn history_name(&self) -> &'static str;
    /// Values per pair ([`PairHistory::width`]), known without building the records.
    fn history_width(&self) -> usize;
    /// The history now (between steps).
    fn pair_history(&self) -> PairHistory;
    /// Restores a history of this model's name and width (checked by the caller).
    fn set_pair_history(&mut self, history: &PairHistory);
}
