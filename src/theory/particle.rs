//! A sphere's mass, inertia and Stokes friction in a fluid, and its buoyant weight.

use crate::constants::BOLTZMANN;
use crate::geom::Vec3;
use std::f64::consts::PI;

/// The fluid and field a particle moves in (the scene resolves it: `Scene::medium`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Medium {
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Fluid density, kg/m^3.
    pub fluid_density: f64,
    /// Gravitational acceleration, m/s^2 (in-plane part in planar scenes); `None` with gravity off.
    pub gravity: Option<Vec3>,
}

/// Mass, inertia and Stokes friction of one sphere in a fluid.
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
    /// Properties of a sphere of radius `radius` and density `density` in `medium`.
    pub fn new(radius: f64, density: f64, medium: &Medium, species: u32) -> Self {
        let mu = medium.viscosity;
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
        p.body_force = p.buoyant_weight(density, medium);
        p
    }

    fn buoyant_weight(&self, density: f64, medium: &Medium) -> Vec3 {
        match medium.gravity {
            Some(g) => g * (self.mass / density * (density - medium.fluid_density)),
            None => Vec3::zeros(),
        }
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
