//! Force models added to each step.

pub mod approach;
pub mod dlvo;
pub mod edl;
pub mod jkr;
pub mod pair;
pub mod quadrature;
pub mod timestep;
pub mod vdw;
