//! `[analysis]`: what a run measures on its snapshots, and how often.
//!
//! ```toml
//! [analysis]
//! interval = 0.1               # s between analyses (default: run.output_interval), whole steps
//! probe_radius_factor = 1.0    # Go-chess probe radius as a multiple of the mean particle radius (default 1)
//! # probe_radius = 0.5e-6      # or the probe radius itself, m (excludes probe_radius_factor)
//! contact_tolerance = 1e-3     # contact: surface gap <= this x the smaller radius (default 1e-3)
//! surface = true               # Go-chess surface per aggregate (default true)
//! fit_min_particles = 10       # smallest aggregate in the ensemble fit N = k_f (R_g/a)^D_f (default 10)
//! # 3D scenes only: also trace 2D sections of every aggregate (written to sections.csv)
//! # slice = "z=0"              # the plane AXIS = centroid + OFFSET (m), or AXIS=FROM:TO:COUNT
//! # projection = "z"           # the shadow along AXIS, as a microscope sees it
//! ```

use super::{KeyError, check_range};
use crate::analysis::aggregates::DEFAULT_CONTACT_TOLERANCE;
use crate::analysis::surface::section::{Axis, parse_slices};
use serde::{Deserialize, Serialize};

/// Default smallest aggregate (particles) in the ensemble mass-radius fit (as `flocdem analyze`).
pub const DEFAULT_FIT_MIN_PARTICLES: usize = 10;

/// `[analysis]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSection {
    /// Time between analyses, s (default: `run.output_interval`), rounded to whole steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interval: Option<f64>,
    /// Probe radius, m. Excludes `probe_radius_factor`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe_radius: Option<f64>,
    /// Probe radius as a multiple of the mean particle radius (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe_radius_factor: Option<f64>,
    /// Relative contact gap (default 1e-3, see [`crate::analysis::aggregates`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_tolerance: Option<f64>,
    /// Go-chess surface per aggregate (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<bool>,
    /// Smallest aggregate in the ensemble fractal-dimension fit (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_min_particles: Option<usize>,
    /// 3D only: slice spec `AXIS=OFFSET` or `AXIS=FROM:TO:COUNT` (offsets in m from each
    /// aggregate's centroid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slice: Option<String>,
    /// 3D only: projection axis `x`, `y` or `z`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection: Option<String>,
}

/// `[analysis]` resolved: every default filled in (serializes as the section). Of
/// `probe_radius` and `probe_radius_factor` exactly one is set; `slice` and `projection` only
/// when asked for.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Analysis {
    /// Time between analyses, s, a whole number of steps.
    pub interval: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe_radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe_radius_factor: Option<f64>,
    pub contact_tolerance: f64,
    pub surface: bool,
    pub fit_min_particles: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slice: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projection: Option<String>,
}

impl AnalysisSection {
    /// Fills every default; `output_interval` and `dt` come from the resolved `[run]`.
    pub(super) fn resolve(&self, planar: bool, output_interval: f64, dt: f64) -> Result<Analysis, KeyError> {
        let interval = self.interval.unwrap_or(output_interval);
        check_range("analysis.interval", interval, 0.0, false, f64::MAX, "s")?;
        let given = interval;
        let interval = ((interval / dt).round()).max(1.0) * dt;
        if !interval.is_finite() {
            return Err(KeyError::new(
                "analysis.interval",
                format!("is {given:e} s, which in whole steps of {dt:e} s is not a finite time; allowed a smaller interval"),
            ));
        }
        let (probe_radius, probe_radius_factor) = match (self.probe_radius, self.probe_radius_factor) {
            (Some(_), Some(_)) => {
                return Err(KeyError::new("analysis.probe_radius", "give probe_radius or probe_radius_factor, not both"));
            }
            (Some(r), None) => {
                check_range("analysis.probe_radius", r, 0.0, true, 1.0, "m")?;
                (Some(r), None)
            }
            (None, f) => {
                let f = f.unwrap_or(1.0);
                check_range("analysis.probe_radius_factor", f, 0.0, true, 100.0, "(of the mean radius)")?;
                (None, Some(f))
            }
        };
        let tolerance = self.contact_tolerance.unwrap_or(DEFAULT_CONTACT_TOLERANCE);
        check_range("analysis.contact_tolerance", tolerance, 0.0, true, 1.0, "(of the smaller radius)")?;
        let fit_min = self.fit_min_particles.unwrap_or(DEFAULT_FIT_MIN_PARTICLES);
        if fit_min < 3 {
            return Err(KeyError::new("analysis.fit_min_particles", format!("is {fit_min}, allowed at least 3")));
        }
        for (key, given) in [("analysis.slice", &self.slice), ("analysis.projection", &self.projection)] {
            if planar && given.is_some() {
                return Err(KeyError::new(key, "applies to 3D scenes only (domain.planar = true here)"));
            }
        }
        if let Some(spec) = &self.slice {
            parse_slices(spec).map_err(|e| KeyError::new("analysis.slice", e.replace("--slice", "is")))?;
        }
        if let Some(axis) = &self.projection
            && Axis::parse(axis).is_none()
        {
            return Err(KeyError::new("analysis.projection", format!("is \"{axis}\", allowed \"x\", \"y\" or \"z\"")));
        }
        Ok(Analysis {
            interval,
            probe_radius,
            probe_radius_factor,
            contact_tolerance: tolerance,
            surface: self.surface.unwrap_or(true),
            fit_min_particles: fit_min,
            slice: self.slice.clone(),
            projection: self.projection.clone(),
        })
    }
}

impl Analysis {
    /// Steps between analyses.
    pub fn every(&self, dt: f64) -> u64 {
        ((self.interval / dt).round() as u64).max(1)
    }

    /// The probe radius for particles of mean radius `mean_radius`.
    pub fn probe_radius_for(&self, mean_radius: f64) -> f64 {
        self.probe_radius.unwrap_or_else(|| self.probe_radius_factor.unwrap_or(1.0) * mean_radius)
    }
}
