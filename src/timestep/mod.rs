//! Every time-step rule and every step refusal, below the scene and the engine: the scene's
//! resolution asks these rules for `dt = "auto"` and the engine checks the chosen step against
//! them before the first step. The rules take plain numbers (particle properties, pair laws), not
//! scenes.
//!
//! - [`brownian`]: the Brownian rule (rms step a fraction of the smallest radius), the largest rms
//!   and drift steps a run accepts, the crowded-scene limit.
//! - [`interaction`]: the step resolving the surface forces' interaction range at every gap.
//! - [`contact`]: the spring-dashpot contact's rule and refusal.
//! - [`choice`]: which rule chose a scene's step, as scene.resolved.toml records it.
//! - [`encounter`]: whether the step resolves a pair's barrier, and the encounter model's zone and
//!   capture probability where it does not.
//! - [`substeps`]: the substeps of pairs on a barrier the explicit step crosses.

pub mod brownian;
pub mod choice;
pub mod contact;
pub mod encounter;
pub mod interaction;
pub mod substeps;

pub use brownian::{
    MAX_DRIFT_FRACTION, MAX_RMS_STEP_FRACTION, MAX_RMS_STEP_PER_GAP, brownian_dt, check_step_size, max_step_displacement,
    mean_gap_in_radii, rms_step,
};
pub use choice::{TimeStepChoice, auto_choice};
pub use contact::{AUTO_DT_FRACTION, MAX_DT_FRACTION, check_contact_step, shortest_contact_time, step_refusal};
