//! Validation against closed forms (README, "Validation and benchmarks"): each case runs the engine on a scene whose
//! answer is known and reports the reference, the measurement, the relative error and the
//! tolerance with its reason. `flocdem validate` prints the table; `--quick` runs each case
//! with fewer samples (wider, still statistically safe, tolerances) to stay under a minute.

pub mod coagulation;
pub mod contact;
pub mod diffusion;
pub mod encounters;
pub mod scenes;
pub mod secondary;
pub mod sedimentation;
pub mod surface;
pub mod wells;
pub mod wide_barriers;

use crate::error::Result;

/// One validation result.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// Short name, e.g. `msd_overdamped_3d`.
    pub case: String,
    /// The closed-form value.
    pub reference: f64,
    /// What the engine gave.
    pub measured: f64,
    /// Allowed |measured/reference - 1|.
    pub tolerance: f64,
    /// Why the tolerance is what it is (statistical error, discretisation).
    pub reason: String,
}

impl CaseResult {
    /// |measured/reference - 1| (absolute error when the reference is zero); NaN counts as failed.
    pub fn relative_error(&self) -> f64 {
        if self.reference == 0.0 {
            self.measured.abs()
        } else {
            (self.measured / self.reference - 1.0).abs()
        }
    }

    pub fn passed(&self) -> bool {
        let e = self.relative_error();
        e.is_finite() && e <= self.tolerance
    }
}

/// Runs every case; `quick` trades samples for time (CI).
pub fn run_all(quick: bool) -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    out.extend(diffusion::overdamped_msd(quick)?);
    out.extend(diffusion::inertial_msd_and_equipartition(quick)?);
    out.extend(diffusion::rotational_diffusion(quick)?);
    out.extend(sedimentation::terminal_velocity(quick)?);
    out.extend(contact::head_on_restitution()?);
    out.extend(contact::steady_contact_under_load()?);
    out.extend(surface::two_particle_cases(quick)?);
    out.extend(coagulation::coagulation_rates(quick)?);
    out.extend(encounters::unresolved_barriers(quick)?);
    out.extend(wells::reversible_wells(quick)?);
    out.extend(wells::crowded_well(quick)?);
    out.extend(secondary::held_fractions(quick)?);
    Ok(out)
}

/// Mean and standard error of the mean of independent samples.
pub fn mean_and_error(samples: &[f64]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}
