//! flocdem: discrete element simulation of colloidal and microbial aggregation on Rapier,
//! with structure and Go-chess external-surface analysis of the aggregates it grows.
//!
//! The data's way is the layout: [`scene`] (what the user asked for) -> [`engine`] (Rapier
//! bodies and our force models) -> steps -> [`snapshot`] (plain data) -> [`analysis`]
//! (aggregates, structure, surface) -> [`io`] (CSV, JSON, VTK, plots).

pub mod analysis;
pub mod cli;
pub mod constants;
pub mod engine;
pub mod error;
pub mod files;
pub mod geom;
pub mod forces;
pub mod io;
pub mod plots;
pub mod provenance;
pub mod scene;
pub mod simulation;
pub mod snapshot;
pub mod theory;
pub mod threads;
pub mod timestep;
pub mod validation;

pub use error::Error;
