//! The `flocdem` command line: one file per command, each a clap `Args` type and a `run` function.

pub mod analyze;
pub mod dlvo;
pub mod fit;
pub mod run;
pub mod surface;
pub mod sweep;
pub mod validate;
