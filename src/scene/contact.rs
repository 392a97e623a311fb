//! `[contact]`: the contact model solved by Rapier, plus rolling resistance.

use super::{KeyError, check_range};
use serde::{Deserialize, Serialize};

/// `[contact]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// Normal restitution coefficient e_n in [0, 1] (default 0: colloidal impacts are overdamped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// Coulomb friction coefficient (default 0.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Rolling resistance coefficient mu_r: |T_r| <= mu_r R* |F_n| (default 0.1; 0 switches it off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
    /// Contact softness: the constraint's natural period in time steps (default 1). Larger is softer;
    /// the steady overlap under a load F is about F (T dt)^2 / (4 pi^2 M), M Rapier's effective mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub natural_period_steps: Option<f64>,
    /// Contact damping ratio (default 1, critically damped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Overlap, as a fraction of R* = r_i r_j/(r_i + r_j), beyond which the run stops as blown up (default 0.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_overlap: Option<f64>,
}

impl ContactSection {
    pub(super) fn resolve(&self) -> Result<ContactSection, KeyError> {
        let r = ContactSection {
            restitution: Some(self.restitution.unwrap_or(0.0)),
            friction: Some(self.friction.unwrap_or(0.3)),
            rolling_friction: Some(self.rolling_friction.unwrap_or(0.1)),
            natural_period_steps: Some(self.natural_period_steps.unwrap_or(1.0)),
            damping_ratio: Some(self.damping_ratio.unwrap_or(1.0)),
            max_overlap: Some(self.max_overlap.unwrap_or(0.2)),
        };
        check_range("contact.restitution", r.restitution.unwrap(), 0.0, true, 1.0, "")?;
        check_range("contact.friction", r.friction.unwrap(), 0.0, true, 10.0, "")?;
        check_range("contact.rolling_friction", r.rolling_friction.unwrap(), 0.0, true, 10.0, "")?;
        check_range("contact.natural_period_steps", r.natural_period_steps.unwrap(), 1.0, true, 1e6, "steps")?;
        check_range("contact.damping_ratio", r.damping_ratio.unwrap(), 0.0, true, 100.0, "")?;
        check_range("contact.max_overlap", r.max_overlap.unwrap(), 0.0, false, 1.0, "(fraction of R*)")?;
        Ok(r)
    }
}
