//! `[output]`: how often the run writes a checkpoint to resume from.

use super::{KeyError, Run, check_range};
use serde::{Deserialize, Serialize};

/// Checkpoints a run writes when `[output]` gives no interval: this many over the run.
pub const DEFAULT_CHECKPOINTS_PER_RUN: u64 = 10;

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Physical time between checkpoints, s, rounded to whole steps (default: the run's
    /// duration / 10). Give this or `checkpoint_interval_steps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval: Option<f64>,
    /// Steps between checkpoints (the resolved form of `checkpoint_interval`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval_steps: Option<u64>,
}

/// `[output]` resolved: the interval in whole steps (serializes as the section).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Output {
    /// Steps between checkpoints, at least 1.
    pub checkpoint_interval_steps: u64,
}

impl Output {
    /// Steps between checkpoints.
    pub fn checkpoint_every(&self) -> u64 {
        self.checkpoint_interval_steps.max(1)
    }
}

impl OutputSection {
    pub(super) fn resolve(&self, run: &Run) -> Result<Output, KeyError> {
        let steps = run.steps;
        let every = match (self.checkpoint_interval, self.checkpoint_interval_steps) {
            (Some(_), Some(_)) => {
                return Err(KeyError::new(
                    "output",
                    "gives checkpoint_interval and checkpoint_interval_steps: give one",
                ));
            }
            (Some(t), None) => {
                check_range("output.checkpoint_interval", t, 0.0, false, f64::MAX, "s")?;
                ((t / run.dt).round() as u64).max(1)
            }
            (None, Some(0)) => {
                return Err(KeyError::new("output.checkpoint_interval_steps", "is 0, allowed at least 1"));
            }
            (None, Some(n)) => n,
            (None, None) => steps.div_ceil(DEFAULT_CHECKPOINTS_PER_RUN).max(1),
        };
        Ok(Output { checkpoint_interval_steps: every })
    }
}
