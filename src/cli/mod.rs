//! The `flocdem` command line.
pub mod progress;
