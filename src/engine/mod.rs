//! The world: Rapier bodies, our force models and the step loop.
