//! The `flocdem` command line: one file per command, each a clap `Args` type and a `run` function.

pub mod dlvo;
pub mod run;
