//! `[contact]`: which contact model acts between particles, its parameters, and rolling resistance.
//!
//! Two models (`model`):
//! * `"constraint"` (default): Rapier's impulse-based contact constraint. Restitution is met to
//!   4 digits, the impact lasts one step, and it stays stable at the Brownian time steps that reach
//!   aggregation times. Its softness keys (`natural_period_steps`, `damping_ratio`) belong to it alone.
//! * `"spring_dashpot"`: an explicit linear spring-dashpot normal force with a Cundall-Strack
//!   tangential spring capped by Coulomb friction ([`crate::forces::spring_dashpot`]), Rapier's
//!   solver off for particle pairs. Finite contact time and the analytic restitution, at the price
//!   of a step of a fraction of the contact time. The normal stiffness k_n is given either directly
//!   (`stiffness`, N/m, the same for every pair) or from `youngs_modulus` and `poisson_ratio`, as the
//!   secant stiffness of a Hertz contact at an overlap of 1 % of R* (see [`crate::theory::contact::hertz_secant_stiffness`]):
//!   the contact stays linear, so the linear closed forms ([`crate::theory::contact`]) hold for each pair.
//!
//! Keys of one model are refused under the other (a scene that sets a key that does nothing is
//! mis-specified); walls stay Rapier constraints under both models, with the constraint's default
//! softness (period one step, critically damped) under `spring_dashpot`.

use super::{KeyError, check_range};
use crate::theory::contact::NormalStiffness;
use serde::{Deserialize, Serialize};

/// The contact model between particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactModel {
    /// Rapier's contact constraint.
    #[default]
    Constraint,
    /// Explicit linear spring-dashpot with a tangential Cundall-Strack spring.
    SpringDashpot,
}

/// How adhesive bonds resist rolling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RollingModel {
    /// Rigid up to mu_r R* F_n, rolling beyond it (`rolling_friction`).
    #[default]
    RigidPlastic,
    /// Elastic up to the critical rolling moment 6 pi W R* xi_c, rolling plastically beyond it,
    /// thermally activated ([`crate::forces::elastic_rolling`]).
    ElasticPlastic,
}

impl RollingModel {
    fn is_rigid_plastic(&self) -> bool {
        *self == RollingModel::RigidPlastic
    }
}

/// Default critical rolling displacement xi_c (m): 0.8 nm, as Wada et al. (Astrophys. J. 661
/// (2007) 320) took it, within the 0.2-1 nm of Dominik and Tielens (Astrophys. J. 480 (1997)
/// 647) and below the 3.2 nm Heim et al. (Phys. Rev. Lett. 83 (1999) 3328) measured for silica
/// microspheres; no measurement for cells is known to us (docs/restructuring.md).
pub const DEFAULT_CRITICAL_ROLLING_DISPLACEMENT: f64 = 0.8e-9;

/// Constraint softness that walls keep under `spring_dashpot` (the constraint model's defaults).
pub const WALL_NATURAL_PERIOD_STEPS: f64 = 1.0;
pub const WALL_DAMPING_RATIO: f64 = 1.0;

/// `[contact]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// `"constraint"` (default) or `"spring_dashpot"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ContactModel>,
    /// Normal restitution coefficient e_n in [0, 1] (default 0: colloidal impacts are overdamped).
    /// Under `spring_dashpot` it sets the normal damping ratio zeta = -ln e / sqrt(pi^2 + ln^2 e).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// Coulomb friction coefficient (default 0.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Rolling resistance coefficient mu_r: |T_r| <= mu_r R* |F_n| (default 0.1; 0 switches it off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
    /// How adhesive bonds resist rolling: `"rigid_plastic"` (default, `rolling_friction`) or
    /// `"elastic_plastic"` (constraint model with JKR adhesion and friction only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling: Option<RollingModel>,
    /// `elastic_plastic` only: critical rolling displacement xi_c, m (default 0.8 nm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub critical_rolling_displacement: Option<f64>,
    /// Constraint only. Contact softness: the constraint's natural period in time steps (default 1).
    /// Larger is softer; the steady overlap under a load F is about F (T dt)^2 / (4 pi^2 M), M
    /// Rapier's effective mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub natural_period_steps: Option<f64>,
    /// Constraint only. Contact damping ratio (default 1, critically damped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Spring-dashpot only: linear normal stiffness k_n, N/m (give this or `youngs_modulus`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Spring-dashpot only: Young's modulus of the particles, Pa; k_n is then the Hertz secant
    /// stiffness at 1 % of R* ([`crate::theory::contact::hertz_secant_stiffness`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    /// Spring-dashpot with `youngs_modulus` only: Poisson ratio in [0, 0.5] (default 0.5, cells
    /// are nearly incompressible).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Overlap, as a fraction of R* = r_i r_j/(r_i + r_j), beyond which the run stops as blown up (default 0.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_overlap: Option<f64>,
}

/// `[contact]` resolved (serializes as the section): the common keys filled in; the
/// constraint's softness (`natural_period_steps`, `damping_ratio`) set under `constraint` only,
/// the stiffness (`stiffness`, or `youngs_modulus` with `poisson_ratio`) under `spring_dashpot` only.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contact {
    pub model: ContactModel,
    pub restitution: f64,
    pub friction: f64,
    pub rolling_friction: f64,
    #[serde(skip_serializing_if = "RollingModel::is_rigid_plastic")]
    pub rolling: RollingModel,
    /// Set under `elastic_plastic` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub critical_rolling_displacement: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub natural_period_steps: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    pub max_overlap: f64,
}

impl ContactSection {
    pub(super) fn resolve(&self) -> Result<Contact, KeyError> {
        let model = self.model.unwrap_or_default();
        let common = Contact {
            model,
            restitution: self.restitution.unwrap_or(0.0),
            friction: self.friction.unwrap_or(0.3),
            rolling_friction: self.rolling_friction.unwrap_or(0.1),
            rolling: self.rolling.unwrap_or_default(),
            critical_rolling_displacement: None,
            natural_period_steps: None,
            damping_ratio: None,
            stiffness: None,
            youngs_modulus: None,
            poisson_ratio: None,
            max_overlap: self.max_overlap.unwrap_or(0.2),
        };
        check_range("contact.restitution", common.restitution, 0.0, true, 1.0, "")?;
        check_range("contact.friction", common.friction, 0.0, true, 10.0, "")?;
        check_range("contact.rolling_friction", common.rolling_friction, 0.0, true, 10.0, "")?;
        check_range("contact.max_overlap", common.max_overlap, 0.0, false, 1.0, "(fraction of R*)")?;
        let common = self.with_rolling(common)?;
        let only = |key: &str, given: bool, other: &str| -> Result<(), KeyError> {
            if given {
                return Err(KeyError::new(
                    format!("contact.{key}"),
                    format!("is only allowed with model = \"{other}\" (this scene's model is \"{}\")", model.name()),
                ));
            }
            Ok(())
        };
        match model {
            ContactModel::Constraint => {
                only("stiffness", self.stiffness.is_some(), "spring_dashpot")?;
                only("youngs_modulus", self.youngs_modulus.is_some(), "spring_dashpot")?;
                only("poisson_ratio", self.poisson_ratio.is_some(), "spring_dashpot")?;
                let (period, damping) = (self.natural_period_steps.unwrap_or(1.0), self.damping_ratio.unwrap_or(1.0));
                check_range("contact.natural_period_steps", period, 1.0, true, 1e6, "steps")?;
                check_range("contact.damping_ratio", damping, 0.0, true, 100.0, "")?;
                Ok(Contact { natural_period_steps: Some(period), damping_ratio: Some(damping), ..common })
            }
            ContactModel::SpringDashpot => {
                only("natural_period_steps", self.natural_period_steps.is_some(), "constraint")?;
                only("damping_ratio", self.damping_ratio.is_some(), "constraint")?;
                match (self.stiffness, self.youngs_modulus) {
                    (Some(_), Some(_)) => Err(KeyError::new(
                        "contact.youngs_modulus",
                        "is given with contact.stiffness: give one of them (stiffness in N/m, or youngs_modulus in Pa with poisson_ratio)",
                    )),
                    (None, None) => Err(KeyError::new(
                        "contact.stiffness",
                        "is missing: model = \"spring_dashpot\" needs stiffness (N/m) or youngs_modulus (Pa, with poisson_ratio)",
                    )),
                    (Some(k), None) => {
                        if self.poisson_ratio.is_some() {
                            return Err(KeyError::new(
                                "contact.poisson_ratio",
                                "is only allowed with contact.youngs_modulus (the given stiffness does not use it)",
                            ));
                        }
                        check_range("contact.stiffness", k, 0.0, false, 1e12, "N/m")?;
                        Ok(Contact { stiffness: Some(k), ..common })
                    }
                    (None, Some(e)) => {
                        let nu = self.poisson_ratio.unwrap_or(0.5);
                        check_range("contact.youngs_modulus", e, 0.0, false, 1e13, "Pa")?;
                        check_range("contact.poisson_ratio", nu, 0.0, true, 0.5, "")?;
                        Ok(Contact { youngs_modulus: Some(e), poisson_ratio: Some(nu), ..common })
                    }
                }
            }
        }
    }

    /// `common` with the rolling model's keys checked and filled in.
    fn with_rolling(&self, common: Contact) -> Result<Contact, KeyError> {
        if common.rolling == RollingModel::RigidPlastic {
            if self.critical_rolling_displacement.is_some() {
                return Err(KeyError::new(
                    "contact.critical_rolling_displacement",
                    "is only allowed with contact.rolling = \"elastic_plastic\"",
                ));
            }
            return Ok(common);
        }
        if common.model != ContactModel::Constraint {
            return Err(KeyError::new(
                "contact.rolling",
                "= \"elastic_plastic\" needs model = \"constraint\" (its bonds are solved in the bond solve)",
            ));
        }
        if common.friction == 0.0 {
            return Err(KeyError::new(
                "contact.friction",
                "is 0: rolling = \"elastic_plastic\" needs friction above 0 (its rolling angle is that of contacts without slip)",
            ));
        }
        let xi = self.critical_rolling_displacement.unwrap_or(DEFAULT_CRITICAL_ROLLING_DISPLACEMENT);
        check_range("contact.critical_rolling_displacement", xi, 0.0, false, 1e-7, "m")?;
        Ok(Contact { critical_rolling_displacement: Some(xi), ..common })
    }
}

impl Contact {
    /// The normal stiffness under `spring_dashpot` (`None` under `constraint`).
    pub fn normal_stiffness(&self) -> Option<NormalStiffness> {
        if self.model != ContactModel::SpringDashpot {
            return None;
        }
        match (self.stiffness, self.youngs_modulus) {
            (Some(k), _) => Some(NormalStiffness::Given(k)),
            (None, Some(e)) => {
                Some(NormalStiffness::Hertz { youngs_modulus: e, poisson_ratio: self.poisson_ratio.unwrap_or(0.5) })
            }
            (None, None) => None,
        }
    }
}

impl ContactModel {
    /// The name as written in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            ContactModel::Constraint => "constraint",
            ContactModel::SpringDashpot => "spring_dashpot",
        }
    }
}
