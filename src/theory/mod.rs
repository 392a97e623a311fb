//! The theory wing: closed forms and numerical results the engine, the scene's resolution and the
//! validation stand on, none of which steps a particle. Pair laws (van der Waals, double layer,
//! JKR, their DLVO sum), solution chemistry (Debye length, zeta from pH), a sphere's Stokes
//! properties and the exact Langevin step, quadrature, the approach time, the radial Smoluchowski
//! problem (encounter) and coagulation kinetics (Fuchs W, Smoluchowski time).

pub mod approach;
pub mod chemistry;
pub mod contact;
pub mod dlvo;
pub mod edl;
pub mod encounter;
pub mod jkr;
pub mod kinetics;
pub mod langevin;
pub mod pair;
pub mod particle;
pub mod plastic_rolling;
pub mod quadrature;
pub mod vdw;
