//! `[[species]]`: one kind of particle: how many, how large, how dense.

use super::{Domain, KeyError, check_range};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Largest particle count a scene may ask for: below what the memory limit allows
/// ([`super::limits::MAX_BYTES`] / [`super::limits::BYTES_PER_PARTICLE`] = 8.4e6), so that a
/// count the key accepts is not refused by the estimate; a run stepping 8e6 bodies at ~2 us each
/// already takes 16 s per step.
pub const MAX_PARTICLES: u64 = 8_000_000;

/// Particle densities a scene may give, kg/m^3: from the lightest solids (aerogels, ~1) to
/// beyond the densest metals (osmium, 2.26e4). A density far below that gives particles of no
/// mass, whose step cannot be taken.
pub const DENSITY_RANGE: (f64, f64) = (1.0, 1e5);

/// One `[[species]]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesSection {
    /// Name used in outputs (default `species<i>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Number of particles of this species.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Solids volume fraction of this species (area fraction in planar scenes), dimensionless.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume_fraction: Option<f64>,
    /// Particle radius, m: a value or a distribution.
    pub radius: RadiusSpec,
    /// Particle density, kg/m^3.
    pub density: f64,
}

/// A radius: one value (m) or a distribution table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RadiusSpec {
    Value(f64),
    Distribution(RadiusDistribution),
}

/// Radius distributions, all in m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "lowercase", deny_unknown_fields)]
pub enum RadiusDistribution {
    /// ln r normal with median `median` and standard deviation `sigma` (of ln r, dimensionless).
    Lognormal { median: f64, sigma: f64 },
    /// Normal with `mean` and `std`; `std` at most mean/4, so that r > 0 in all but 3e-5 of draws (redrawn).
    Normal { mean: f64, std: f64 },
    /// Uniform on [min, max].
    Uniform { min: f64, max: f64 },
}

/// Smallest and largest radius a scene may use, m: below 1 nm a particle is a molecule, above 1 cm
/// it is no colloid (Stokes drag and Brownian motion lose their meaning).
const RADIUS_RANGE: (f64, f64) = (1e-9, 1e-2);

impl RadiusSpec {
    /// E[r^k], from the distribution's closed-form moments.
    pub fn moment(&self, k: i32) -> f64 {
        let k = k as f64;
        match *self {
            RadiusSpec::Value(r) => r.powf(k),
            RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma }) => {
                median.powf(k) * (k * k * sigma * sigma / 2.0).exp()
            }
            RadiusSpec::Distribution(RadiusDistribution::Normal { mean, std }) => {
                // Raw moments of a normal; truncation at r > 0 is negligible for std <= mean/4.
                match k as i32 {
                    1 => mean,
                    2 => mean * mean + std * std,
                    3 => mean.powi(3) + 3.0 * mean * std * std,
                    _ => unreachable!("only moments 1 to 3 are used"),
                }
            }
            RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
                if max == min {
                    min.powf(k)
                } else {
                    (max.powf(k + 1.0) - min.powf(k + 1.0)) / ((k + 1.0) * (max - min))
                }
            }
        }
    }

    /// Largest radius a draw can reach (for box and cell sizes): lognormal is cut at 4 sigma.
    pub fn upper_bound(&self) -> f64 {
        match *self {
            RadiusSpec::Value(r) => r,
            RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma }) => median * (4.0 * sigma).exp(),
            RadiusSpec::Distribution(RadiusDistribution::Normal { mean, std }) => mean + 4.0 * std,
            RadiusSpec::Distribution(RadiusDistribution::Uniform { max, .. }) => max,
        }
    }

    /// Smallest radius a draw can reach.
    pub fn lower_bound(&self) -> f64 {
        match *self {
            RadiusSpec::Value(r) => r,
            RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma }) => median * (-4.0 * sigma).exp(),
            RadiusSpec::Distribution(RadiusDistribution::Normal { mean, std }) => mean - 4.0 * std,
            RadiusSpec::Distribution(RadiusDistribution::Uniform { min, .. }) => min,
        }
    }

    fn check(&self, key: &str) -> Result<(), KeyError> {
        let (lo, hi) = RADIUS_RANGE;
        match *self {
            RadiusSpec::Value(r) => check_range(key, r, lo, true, hi, "m"),
            RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma }) => {
                check_range(&format!("{key}.median"), median, lo, true, hi, "m")?;
                check_range(&format!("{key}.sigma"), sigma, 0.0, true, 1.0, "(of ln r)")?;
                check_range(&format!("{key} (median x exp(4 sigma))"), self.upper_bound(), lo, true, hi, "m")?;
                check_range(&format!("{key} (median x exp(-4 sigma))"), self.lower_bound(), lo, true, hi, "m")
            }
            RadiusSpec::Distribution(RadiusDistribution::Normal { mean, std }) => {
                check_range(&format!("{key}.mean"), mean, lo, true, hi, "m")?;
                check_range(&format!("{key}.std"), std, 0.0, true, mean / 4.0, "m (at most mean/4)")
            }
            RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
                check_range(&format!("{key}.min"), min, lo, true, hi, "m")?;
                check_range(&format!("{key}.max"), max, min, true, hi, "m (at least min)")
            }
        }
    }
}

/// Refuses two species with one name (names fill in as `species<i>` where not given): outputs and
/// `[chemistry.species.NAME]` tell species apart by name.
pub(super) fn check_unique_names(species: &[SpeciesSection]) -> Result<(), KeyError> {
    for (j, s) in species.iter().enumerate() {
        if let Some(i) = species[..j].iter().position(|t| t.name == s.name) {
            let name = s.name.as_deref().unwrap_or_default();
            return Err(KeyError::new(
                format!("species[{j}].name"),
                format!("is \"{name}\", the name of species[{i}] too; every species needs its own name"),
            ));
        }
    }
    Ok(())
}

impl SpeciesSection {
    /// Mean volume of one particle, m^3 (planar scenes: mean disc area, m^2).
    pub fn mean_solid_measure(&self, planar: bool) -> f64 {
        if planar { PI * self.radius.moment(2) } else { 4.0 / 3.0 * PI * self.radius.moment(3) }
    }

    /// Checks the species' own keys and fills the name in; counts come in [`Self::with_count`].
    pub(super) fn resolve(&self, index: usize) -> Result<SpeciesSection, KeyError> {
        let key = |k: &str| format!("species[{index}].{k}");
        self.radius.check(&key("radius"))?;
        check_range(&key("density"), self.density, DENSITY_RANGE.0, true, DENSITY_RANGE.1, "kg/m^3")?;
        if let Some(n) = self.count
            && (n == 0 || n > MAX_PARTICLES) {
            return Err(KeyError::new(key("count"), format!("is {n}, allowed 1 to {MAX_PARTICLES:e}")));
        }
        if let Some(f) = self.volume_fraction {
            check_range(&key("volume_fraction"), f, 0.0, false, 1.0, "")?;
        }
        if self.count.is_none() && self.volume_fraction.is_none() {
            return Err(KeyError::new(format!("species[{index}]"), "needs count, volume_fraction, or both"));
        }
        if let Some(name) = &self.name
            && name.chars().any(crate::error::is_control_or_bidi)
        {
            return Err(KeyError::new(
                key("name"),
                format!("is {name:?}, allowed: a name without control or bidirectional-control characters (it labels output columns and `[chemistry.species.NAME]`)"),
            ));
        }
        let mut s = self.clone();
        s.name = Some(self.name.clone().unwrap_or_else(|| format!("species{index}")));
        Ok(s)
    }

    /// Fills `count` from `volume_fraction` once the domain is known, and `volume_fraction` from
    /// `count` (the fraction the rounded count fills, when the count came from a fraction).
    pub(super) fn with_count(&self, index: usize, domain: &Domain) -> Result<SpeciesSection, KeyError> {
        let planar = domain.planar;
        let measure = domain.measure();
        let mut s = self.clone();
        match (self.count, self.volume_fraction) {
            (None, Some(f)) => {
                let n = (f * measure / self.mean_solid_measure(planar)).round();
                if n < 1.0 || n > MAX_PARTICLES as f64 {
                    return Err(KeyError::new(
                        format!("species[{index}].volume_fraction"),
                        format!("gives {n:e} particles in this box, allowed 1 to {MAX_PARTICLES:e}"),
                    ));
                }
                s.count = Some(n as u64);
                // The fraction the rounded count fills, so that scene.resolved.toml (count and
                // fraction both) resolves again in a box or container of given size.
                s.volume_fraction = Some(n * self.mean_solid_measure(planar) / measure);
            }
            (Some(n), _) => {
                s.volume_fraction = Some(n as f64 * self.mean_solid_measure(planar) / measure);
            }
            (None, None) => unreachable!("checked in resolve"),
        }
        Ok(s)
    }
}
