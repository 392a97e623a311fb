//! Substeps of pairs on a barrier the explicit step crosses (issue 14 item 1: barriers several
//! rms steps wide, left to the explicit step by [`super::encounter`]): how many, and within
//! which gap. The engine's part is `forces::surface_forces::flank_substeps`.
//!
//! **Why.** Stepped at the run's step, such pairs cross too rarely: forward-flux sampling of the
//! engine (`validation::wide_barriers`) gave 0.85 of the radial problem's crossing probability for
//! a 7.3 kT barrier 2.8 rms steps wide, 0.81 for 17.2 kT at 3.0. A walk of the pair's relative
//! coordinate alone (`tools/pair_walk.py`, numpy, the same profile, 4e5 pairs; the numbers are
//! in docs/benchmarks.md, "Barriers the step resolves") gives the same 0.90 +- 0.013 (a scratch
//! version: converging as the step shrinks, 0.93 at a quarter, 0.98 at a sixteenth), and places the loss: with the
//! crossings of the top between the steps' ends counted (a Brownian bridge), the outer flank is
//! climbed at the right rate (1.035 +- 0.010); what is lost is on the inner side, where the van der Waals
//! attraction steepens within one rms step of the top and a step's start force holds pairs near
//! the top, to be carried back out. In the scratch version a Heun (predictor-corrector) drift barely changed it (0.93),
//! and a Metropolis-adjusted step made it worse (the reverse move out of the steep well is
//! refused, so inward moves are too).
//!
//! **What.** A pair of such a law whose step starts or ends within the barrier's range (out to
//! the gap where its energy is [`WINDOW_BELOW_TOP_KT`] below the top) has its relative motion over the step
//! integrated again in `count` substeps: the step's own free relative displacement less the
//! pair's own force (the other forces and the noise) is split into a Brownian bridge of `count`
//! increments (the same end, the noise's variance between), and the pair's force is evaluated
//! at each substep's start. A substep that reaches the bond gap, or that the capture limiter
//! would land inside it, ends the pair's step at half the bond gap (captured, as the limiter
//! does). The pair's end moves by the difference, shared between its two particles by their
//! displacement per force (a force over the step, so end velocities follow). `count` makes one
//! substep's rms move [`SUBSTEP_RESOLUTION`] times smaller than the barrier's width.
//!
//! A scene without such a barrier computes nothing for it.

use super::encounter::{Barrier, Encounter, PairMotion, energy_kt, gap_at_level};
use crate::theory::dlvo::DlvoPair;

/// A substep's rms relative move is the barrier's width (within 1 kT of its top) over this.
/// The pair walk above on the 7.3 kT barrier within 4 kT of the top: 64 substeps (a resolution
/// of 23) 0.955 +- 0.013 of the radial problem, 51 0.97 +- 0.013. The engine with 20:
/// docs/benchmarks.md.
pub const SUBSTEP_RESOLUTION: f64 = 20.0;

/// Most substeps per step: 400 for a barrier one rms step wide (the 11.7 kT barrier at four
/// times the default step, sampled with the encounter model off: 0.972 +- 0.020).
pub const MAX_SUBSTEPS: u32 = 400;

/// A pair is substepped within the gap on the barrier's outer flank where its energy is this
/// far (kT) below the top, or falls to [`WINDOW_FLOOR_KT`] if that is higher. In the pair walk
/// (7.3 kT barrier, 64 substeps): out to 4 kT below the top 0.955 +- 0.013, to 1.5 kT 0.966 +-
/// 0.013 (its scratch version: 0.999, 1.002, to 0.5 kT 0.997, and only within three rms steps
/// of the top 1.05: the outer flank's curvature is stepped too coarsely there as well).
pub const WINDOW_BELOW_TOP_KT: f64 = 4.0;
pub const WINDOW_FLOOR_KT: f64 = 0.5;

/// How a law's pairs on its barrier are substepped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlankSubsteps {
    /// Substeps per step.
    pub count: u32,
    /// Pairs whose gap at the step's start or free end is below this (m) are substepped.
    pub window_gap: f64,
}

impl FlankSubsteps {
    /// The substeps for barrier `b` of `law` under pair motion `m`, or `None` if one substep
    /// would already resolve it.
    pub fn for_barrier(law: &DlvoPair, m: &PairMotion, b: &Barrier) -> Option<FlankSubsteps> {
        let ratio = SUBSTEP_RESOLUTION * m.rms_step() / b.width_m;
        let count = (ratio * ratio).ceil().min(f64::from(MAX_SUBSTEPS)) as u32;
        if count < 2 {
            return None;
        }
        let level = (b.height_kt - WINDOW_BELOW_TOP_KT).max(WINDOW_FLOOR_KT);
        let window_gap = if energy_kt(law, m, m.cutoff_gap) >= level {
            m.cutoff_gap
        } else {
            gap_at_level(law, m, level, b.gap_m, m.cutoff_gap)
        };
        Some(FlankSubsteps { count, window_gap })
    }
}

/// The substeps of a pair judged `e` (barriers the explicit step crosses: resolved, too weak
/// for the encounter model, or left to the step with the model off), if it needs any.
pub fn for_encounter(law: &DlvoPair, m: &PairMotion, e: &Encounter) -> Option<FlankSubsteps> {
    match e {
        Encounter::Resolved(b) | Encounter::Weak(b, _) | Encounter::Off(Some(b)) => FlankSubsteps::for_barrier(law, m, b),
        _ => None,
    }
}
