//! `[run]`: time step, length of the run, seed and output interval.

use super::{KeyError, Scene, check_range};
use serde::{Deserialize, Serialize};

/// The time step: `"auto"` or a value in s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TimeStep {
    Value(f64),
    Rule(String),
}

/// Most steps a run may take: beyond this a run is mis-specified (1e10 steps of 1000 bodies is a year).
pub const MAX_STEPS: u64 = 10_000_000_000;

/// Largest time step a scene may use, s.
pub const MAX_DT: f64 = 1e3;

/// `[run]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Time step, s, or `"auto"` (default): see [`crate::engine::timestep`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<TimeStep>,
    /// Largest step displacement for `dt = "auto"`, as a fraction of the smallest radius (default 0.02).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displacement_fraction: Option<f64>,
    /// Physical time to simulate, s (give this or `steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Number of steps (give this or `duration`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    /// Seed of the random streams (default 1). Same seed, same run, on any machine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Time between snapshots, s (default: duration / 20), rounded to whole steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_interval: Option<f64>,
}

impl RunSection {
    /// The resolved time step, s.
    pub fn dt(&self) -> f64 {
        match self.dt {
            Some(TimeStep::Value(dt)) => dt,
            _ => panic!("run.dt is resolved to a value"),
        }
    }

    /// Steps between snapshots (resolved scenes).
    pub fn output_every(&self) -> u64 {
        ((self.output_interval.expect("resolved") / self.dt()).round() as u64).max(1)
    }

    /// `scene` has every other section resolved.
    pub(super) fn resolve(&self, scene: &Scene) -> Result<RunSection, KeyError> {
        let fraction = self.displacement_fraction.unwrap_or(0.02);
        check_range("run.displacement_fraction", fraction, 0.0, false, 0.5, "(of the smallest radius)")?;
        // The auto rule is capped at the largest dt a scene may give, so that the resolved scene
        // (which records the value) resolves again (found by fuzzing: a 0.5 mm particle got 1e5 s).
        let auto = || {
            let dt = crate::engine::timestep::auto_dt(scene, fraction);
            if dt.is_finite() && dt > 0.0 {
                Ok(dt.min(MAX_DT))
            } else {
                Err(KeyError::new("run.dt", format!("\"auto\" gives {dt:e} s for this scene: give dt in s")))
            }
        };
        let dt = match &self.dt {
            None => auto()?,
            Some(TimeStep::Rule(rule)) if rule == "auto" => auto()?,
            Some(TimeStep::Rule(rule)) => {
                return Err(KeyError::new("run.dt", format!("is \"{rule}\", allowed \"auto\" or a time in s")));
            }
            Some(TimeStep::Value(dt)) => {
                check_range("run.dt", *dt, 0.0, false, MAX_DT, "s")?;
                *dt
            }
        };
        let steps = match (self.duration, self.steps) {
            // A resolved scene carries both; they must agree to the step.
            (Some(t), Some(n)) if ((n as f64) * dt - t).abs() <= 1e-9 * t => n as f64,
            (Some(_), Some(_)) => {
                return Err(KeyError::new("run", "gives duration and steps that disagree: give one"));
            }
            (None, None) => return Err(KeyError::new("run", "needs duration (s) or steps")),
            (Some(t), None) => {
                check_range("run.duration", t, 0.0, false, 1e9, "s")?;
                (t / dt).round().max(1.0)
            }
            (None, Some(n)) => n as f64,
        };
        if steps < 1.0 || steps > MAX_STEPS as f64 {
            return Err(KeyError::new(
                "run",
                format!("needs {steps:e} steps of {dt:e} s, allowed 1 to {MAX_STEPS:e}: shorten duration or raise dt"),
            ));
        }
        let steps = steps as u64;
        let duration = steps as f64 * dt;
        let interval = self.output_interval.unwrap_or(duration / 20.0);
        check_range("run.output_interval", interval, 0.0, false, f64::MAX, "s")?;
        let every = ((interval / dt).round() as u64).clamp(1, steps);
        Ok(RunSection {
            dt: Some(TimeStep::Value(dt)),
            displacement_fraction: Some(fraction),
            duration: Some(duration),
            steps: Some(steps),
            seed: Some(self.seed.unwrap_or(1)),
            output_interval: Some(every as f64 * dt),
        })
    }
}
