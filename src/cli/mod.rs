//! The `flocdem` command line.
pub mod fit;
pub mod progress;
