//! `[fluid]`, `[brownian]` and `[gravity]`: the medium and the body forces it brings.

use super::{KeyError, check_range};
use crate::constants::{ROOM_TEMPERATURE, STANDARD_GRAVITY, WATER_DENSITY, WATER_VISCOSITY};
use serde::{Deserialize, Serialize};

/// `[fluid]`: defaults are water at 25 C.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSection {
    /// Dynamic viscosity, Pa s (default 0.89e-3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
    /// Density, kg/m^3 (default 997).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Temperature, K (default 298.15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<f64>,
}

/// `[fluid]` resolved: every value filled in (serializes as the section).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fluid {
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Temperature, K.
    pub temperature: f64,
}

impl FluidSection {
    pub(super) fn resolve(&self) -> Result<Fluid, KeyError> {
        let viscosity = self.viscosity.unwrap_or(WATER_VISCOSITY);
        let density = self.density.unwrap_or(WATER_DENSITY);
        let temperature = self.temperature.unwrap_or(ROOM_TEMPERATURE);
        check_range("fluid.viscosity", viscosity, 0.0, false, 1e3, "Pa s")?;
        check_range("fluid.density", density, 0.0, true, 2e4, "kg/m^3")?;
        check_range("fluid.temperature", temperature, 0.0, false, 1e4, "K")?;
        Ok(Fluid { viscosity, density, temperature })
    }
}

/// `[brownian]`: thermal forces (translational and rotational).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrownianSection {
    /// Translational Brownian force on (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    /// Rotational Brownian torque on (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational: Option<bool>,
}

/// `[brownian]` resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Brownian {
    /// Translational Brownian force on.
    pub enabled: bool,
    /// Rotational Brownian torque on.
    pub rotational: bool,
}

impl BrownianSection {
    pub(super) fn resolve(&self) -> Result<Brownian, KeyError> {
        Ok(Brownian { enabled: self.enabled.unwrap_or(true), rotational: self.rotational.unwrap_or(true) })
    }
}

/// `[gravity]`: gravity with buoyancy, V (rho_p - rho_f) g.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySection {
    /// On or off (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    /// Acceleration vector, m/s^2 (default [0, 0, -9.80665]; in planar scenes only x and y act).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<[f64; 3]>,
}

/// `[gravity]` resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gravity {
    /// On or off.
    pub enabled: bool,
    /// Acceleration vector, m/s^2 (in planar scenes only x and y act).
    pub acceleration: [f64; 3],
}

impl GravitySection {
    pub(super) fn resolve(&self) -> Result<Gravity, KeyError> {
        let g = self.acceleration.unwrap_or([0.0, 0.0, -STANDARD_GRAVITY]);
        for (k, &gk) in g.iter().enumerate() {
            check_range(&format!("gravity.acceleration[{k}]"), gk, -1e7, true, 1e7, "m/s^2")?;
        }
        Ok(Gravity { enabled: self.enabled.unwrap_or(true), acceleration: g })
    }
}
