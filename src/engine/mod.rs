//! The world: Rapier bodies, our force models and the step loop.

pub mod contacts;
pub mod periodic;
pub mod placement;
pub mod world;

pub use world::checkpoint::{Checkpoint, WorldState};
pub use world::{InitialParticles, StepProfile, World};
