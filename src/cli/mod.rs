//! The `flocdem` command line.

pub mod analyze;
pub mod surface;
