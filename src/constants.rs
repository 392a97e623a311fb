//! Physical constants (SI, CODATA 2018 exact values where defined).

/// Boltzmann constant, J/K.
pub const BOLTZMANN: f64 = 1.380649e-23;
/// Elementary charge, C.
pub const ELEMENTARY_CHARGE: f64 = 1.602176634e-19;
/// Avogadro constant, 1/mol.
pub const AVOGADRO: f64 = 6.02214076e23;
/// Vacuum permittivity, F/m.
pub const VACUUM_PERMITTIVITY: f64 = 8.8541878128e-12;
/// Faraday constant, C/mol.
pub const FARADAY: f64 = 96485.33212;
/// Molar gas constant, J/(mol K).
pub const GAS_CONSTANT: f64 = 8.314462618;
/// Standard gravity, m/s^2.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Water at 25 C: relative permittivity.
pub const WATER_RELATIVE_PERMITTIVITY: f64 = 78.5;
/// Water at 25 C: dynamic viscosity, Pa s.
pub const WATER_VISCOSITY: f64 = 0.89e-3;
/// Water at 25 C: density, kg/m^3.
pub const WATER_DENSITY: f64 = 997.0;
/// 25 C in kelvin.
pub const ROOM_TEMPERATURE: f64 = 298.15;
