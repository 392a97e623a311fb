//! Sedimentation: mean fall of Brownian spheres under their buoyant weight against the terminal
//! velocity (rho_p - rho_f) g d^2/(18 mu) with the inertial start, x = v_t [t - tau_m (1 - e^(-t/tau_m))].

use super::scenes::{TEMPERATURE, VISCOSITY, file, scene};
use super::{CaseResult, mean_and_error};
use crate::engine::World;
use crate::error::Result;
use std::f64::consts::PI;

/// Silica-like spheres at 1000 g (v_t = 1e-3 m/s, above Rapier's default speed cap).
pub fn terminal_velocity(quick: bool) -> Result<Vec<CaseResult>> {
    let (n, steps) = if quick { (500, 100) } else { (2000, 200) };
    let (radius, density, g): (f64, f64, f64) = (0.5e-6, 2650.0, 9806.65);
    let text = format!(
        r#"
        [[species]]
        count = {n}
        volume_fraction = 1e-4
        radius = {radius:e}
        density = {density}
        [fluid]
        viscosity = {VISCOSITY:e}
        temperature = {TEMPERATURE}
        [gravity]
        acceleration = [0.0, 0.0, -{g}]
        [run]
        steps = {steps}
        seed = 3
        "#
    );
    let s = scene(&text)?;
    let mut world = World::new(&s, file())?;
    for _ in 0..steps {
        world.step()?;
    }
    let t = world.time();
    let v_t = (density - 997.0) * g * (2.0 * radius).powi(2) / (18.0 * VISCOSITY);
    let tau = density * 4.0 / 3.0 * PI * radius.powi(3) / (6.0 * PI * VISCOSITY * radius);
    let reference = v_t * (t - tau * (1.0 - (-t / tau).exp()));
    let falls: Vec<f64> = world.displacements().iter().map(|d| -d.z).collect();
    let (fall, err) = mean_and_error(&falls);
    Ok(vec![CaseResult {
        case: "sedimentation_1000g".into(),
        reference,
        measured: fall,
        tolerance: 0.005,
        reason: format!(
            "the engine's 0.5 % claim; Brownian scatter of the mean fall {:.3} % (standard error)",
            100.0 * err / reference
        ),
    }])
}
