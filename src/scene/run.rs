//! `[run]`: time step, length of the run, seed and output interval.
//!
//! **Why `dt = "auto"` is the Brownian step by default.** The Brownian rule (rms step a
//! fraction of the smallest radius, [`crate::timestep`]) gives 1e-5..1e-4 s for 0.5 um
//! cells; resolving the surface forces' range (a tenth of the Debye length, h_c or the vdW decay
//! length per step, [`crate::timestep::interaction`]) needs 1e-8..1e-7 s, a thousand times more steps
//! for the whole run although only pairs inside the range need it. At the Brownian step the
//! approach inside the range is not resolved, but what decides aggregation still holds: capture
//! cannot tunnel through contact (the capture limiter lands the pair in contact) and a bond holds
//! any load below JKR pull-off at any step (implicit bonds); see
//! [`crate::forces::surface_forces`]. `resolve_interactions = true` takes the smaller of the two
//! rules instead, for runs whose result depends on the approach itself (barrier crossing rates,
//! approach times). `resolve_encounters = true` resolves the range only at the gaps whose outcome
//! is still open (capture probability below 0.999, see [`crate::timestep::interaction::auto_time_step`]):
//! what encounter and barrier-crossing *rates* need, without resolving the fall into the primary
//! minimum that decides nothing.

use super::{KeyError, ResolvedScene, check_range};
use crate::theory::particle::ParticleProps;
use crate::timestep::interaction::{DEFAULT_COMMITTED_CAPTURE, DEFAULT_STEP_FRACTION};
use crate::timestep::{self, TimeStepChoice};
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
    /// Time step, s, or `"auto"` (default): see [`crate::timestep`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<TimeStep>,
    /// Largest step displacement for `dt = "auto"`, as a fraction of the smallest radius (default 0.02).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub displacement_fraction: Option<f64>,
    /// With `dt = "auto"`: also resolve the surface forces' interaction range (the smaller of
    /// the Brownian step and [`crate::scene::interactions::interaction_time_step`]); default false
    /// (see the module doc for why).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolve_interactions: Option<bool>,
    /// With `dt = "auto"`: resolve the interaction range where a pair's outcome (capture or
    /// escape) is still open; default false. `resolve_interactions = true` takes precedence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolve_encounters: Option<bool>,
    /// The encounter model for barriers and wells the step does not resolve (default true).
    /// `false` leaves them to the explicit step, for comparison: the capture rate is then the
    /// step's, not the pair's k_fast / W, and the run's start line says so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encounter_model: Option<bool>,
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

/// `[run]` resolved (serializes as the section): the step chosen, the length in steps and in
/// time (`duration` = `steps` x `dt`), the seed, and the output interval in whole steps.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Run {
    /// Time step, s.
    pub dt: f64,
    pub displacement_fraction: f64,
    pub resolve_interactions: bool,
    pub resolve_encounters: bool,
    /// Written only when off, so that scenes without the key resolve to the same text.
    #[serde(skip_serializing_if = "is_true")]
    pub encounter_model: bool,
    /// s.
    pub duration: f64,
    pub steps: u64,
    pub seed: u64,
    /// Time between snapshots, s, a whole number of steps.
    pub output_interval: f64,
}

impl Run {
    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps between snapshots.
    pub fn output_every(&self) -> u64 {
        ((self.output_interval / self.dt).round() as u64).max(1)
    }
}

impl RunSection {
    /// The time step this section asks for in `scene` (every other section resolved: its
    /// `run`, `output` and `analysis` are not read), with the rule that chose it.
    pub fn time_step_choice(&self, scene: &ResolvedScene) -> Result<TimeStepChoice, KeyError> {
        let fraction = self.displacement_fraction.unwrap_or(0.02);
        check_range("run.displacement_fraction", fraction, 0.0, false, 0.5, "(of the smallest radius)")?;
        let resolve_interactions = self.resolve_interactions.unwrap_or(false);
        let resolve_encounters = self.resolve_encounters.unwrap_or(false) && !resolve_interactions;
        // The auto rule is capped at the largest dt a scene may give, so that the resolved scene
        // (which records the value) resolves again (found by fuzzing: a 0.5 mm particle got 1e5 s).
        let smallest = smallest_particles(scene);
        let brownian_dt = timestep::brownian_dt(&smallest, scene.brownian.enabled, scene.fluid.temperature, fraction);
        if !(brownian_dt.is_finite() && brownian_dt > 0.0) {
            return Err(KeyError::new("run.dt", format!("\"auto\" gives {brownian_dt:e} s for this scene: give dt in s")));
        }
        let brownian_dt = brownian_dt.min(MAX_DT);
        let contact_time = scene.contact.normal_stiffness().map(|stiffness| {
            let smallest: Vec<(f64, f64)> = smallest.iter().map(|p| (p.mass, p.radius)).collect();
            timestep::shortest_contact_time(&stiffness, &smallest)
        });
        if let Some(t) = contact_time
            && !(t.is_finite() && t > 0.0) {
            return Err(KeyError::new("contact.stiffness", format!("gives a contact time of {t:e} s: allowed a positive finite time")));
        }
        let contact_dt = contact_time.map(|t| timestep::AUTO_DT_FRACTION * t);
        let interaction_dt = match &scene.interactions {
            Some(_) => {
                let (_, interactions) = scene.surface_interactions()?;
                let committed = resolve_encounters.then_some(DEFAULT_COMMITTED_CAPTURE);
                interactions.and_then(|i| {
                    crate::scene::interactions::interaction_time_step(scene, &i, DEFAULT_STEP_FRACTION, committed)
                })
            }
            None => None,
        };
        let auto = || {
            let (dt, rule) = timestep::auto_choice(brownian_dt, interaction_dt, resolve_interactions || resolve_encounters);
            match contact_dt {
                Some(c) if c < dt => (c, "contact"),
                _ => (dt, rule),
            }
        };
        let (dt, rule) = match &self.dt {
            None => auto(),
            Some(TimeStep::Rule(rule)) if rule == "auto" => auto(),
            Some(TimeStep::Rule(rule)) => {
                return Err(KeyError::new("run.dt", format!("is \"{rule}\", allowed \"auto\" or a time in s")));
            }
            Some(TimeStep::Value(dt)) => {
                check_range("run.dt", *dt, 0.0, false, MAX_DT, "s")?;
                if let Some(t_c0) = contact_time
                    && *dt > timestep::MAX_DT_FRACTION * t_c0 {
                    let message = timestep::step_refusal(*dt, t_c0);
                    let message = message.strip_prefix("run.dt: ").unwrap_or(&message).to_string();
                    return Err(KeyError::new("run.dt", message));
                }
                (*dt, "given")
            }
        };
        Ok(TimeStepChoice { dt, rule, brownian_dt, interaction_dt, contact_dt, resolve_interactions, resolve_encounters })
    }

    /// `scene` has every other section resolved (as [`RunSection::time_step_choice`] needs).
    pub(super) fn resolve(&self, scene: &ResolvedScene) -> Result<Run, KeyError> {
        let fraction = self.displacement_fraction.unwrap_or(0.02);
        let choice = self.time_step_choice(scene)?;
        let dt = choice.dt;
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
        Ok(Run {
            dt,
            displacement_fraction: fraction,
            resolve_interactions: choice.resolve_interactions,
            resolve_encounters: choice.resolve_encounters,
            encounter_model: self.encounter_model.unwrap_or(true),
            duration,
            steps,
            seed: self.seed.unwrap_or(1),
            output_interval: every as f64 * dt,
        })
    }
}

fn is_true(b: &bool) -> bool {
    *b
}

/// One particle per species at its smallest radius: the particles the step rules are set by.
fn smallest_particles(scene: &ResolvedScene) -> Vec<ParticleProps> {
    let medium = scene.medium();
    scene.species.iter().map(|s| ParticleProps::new(s.radius.lower_bound(), s.density, &medium, 0)).collect()
}
