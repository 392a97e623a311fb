//! Per-particle physical properties derived from the scene.

use crate::constants::BOLTZMANN;
use crate::scene::Scene;
use crate::snapshot::Vec3;
use std::f64::consts::PI;

/// Mass, inertia and Stokes friction of one sphere in the scene's fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleProps {
    pub species: u32,
    /// m
    pub radius: f64,
    /// kg
    pub mass: f64,
    /// Moment of inertia of a solid sphere, (2/5) m r^2, kg m^2.
    pub inertia: f64,
    /// Translational Stokes friction 6 pi mu r (= 3 pi mu d), kg/s.
    pub gamma: f64,
    /// Rotational Stokes friction 8 pi mu r^3 (= pi mu d^3), kg m^2/s.
    pub gamma_rot: f64,
    /// Buoyant weight V (rho_p - rho_f) g, N (zero when gravity is off; in-plane part in planar scenes).
    pub body_force: Vec3,
}

impl ParticleProps {
    /// Properties of a sphere of radius `radius` and density `density` in `scene` (resolved fluid and gravity).
    pub fn new(radius: f64, density: f64, scene: &Scene, species: u32) -> Self {
        let mu = scene.fluid.viscosity.expect("resolved fluid");
        let volume = 4.0 / 3.0 * PI * radius.powi(3);
        let mass = density * volume;
        let mut p = ParticleProps {
            species,
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
            gamma: 6.0 * PI * mu * radius,
            gamma_rot: 8.0 * PI * mu * radius.powi(3),
            body_force: Vec3::zeros(),
        };
        p.body_force = p.buoyant_weight(density, scene);
        p
    }

    fn buoyant_weight(&self, density: f64, scene: &Scene) -> Vec3 {
        if !scene.gravity.enabled.unwrap_or(true) {
            return Vec3::zeros();
        }
        let g = scene.gravity.acceleration.expect("resolved gravity");
        let mut g = Vec3::new(g[0], g[1], g[2]);
        if scene.is_planar() {
            g.z = 0.0;
        }
        let rho_f = scene.fluid.density.expect("resolved fluid");
        g * (self.mass / density * (density - rho_f))
    }

    /// Stokes-Einstein D = k_B T / gamma, m^2/s.
    pub fn diffusion_coefficient(&self, temperature: f64) -> f64 {
        BOLTZMANN * temperature / self.gamma
    }

    /// Rotational D_r = k_B T / gamma_rot, 1/s.
    pub fn rotational_diffusion_coefficient(&self, temperature: f64) -> f64 {
        BOLTZMANN * temperature / self.gamma_rot
    }

    /// Momentum relaxation time m / gamma, s.
    pub fn momentum_relaxation_time(&self) -> f64 {
        self.mass / self.gamma
    }
}
