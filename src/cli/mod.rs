//! The `flocdem` command line.

pub mod analyze;
