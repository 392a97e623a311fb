//! Gravity with buoyancy: V (rho_p - rho_f) g on every particle.

use super::{ForceContext, ForceModel};
use crate::geom::Vec3;

/// Adds each particle's buoyant weight ([`crate::theory::particle::ParticleProps::body_force`]).
pub struct BuoyantWeight;

impl ForceModel for BuoyantWeight {
    fn name(&self) -> &'static str {
        "gravity"
    }

    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        for (f, p) in forces.iter_mut().zip(ctx.props) {
            *f += p.body_force;
        }
    }
}
