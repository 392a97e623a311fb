//! The scene's surface forces (van der Waals, double layer, JKR adhesion) in the step loop: a
//! generic pair engine (HOOMD style) owning the neighbour list and per-species-pair cutoffs, and
//! calling the stateless [`DlvoPair`] laws.
//!
//! **Neighbour list.** Pairs whose centre distance is below r_i + r_j + cutoff_ij + skin, found
//! on the wrapped positions with the minimum image ([`CellGrid`]); rebuilt only when
//! the largest displacement since the last build exceeds half the skin (then no pair can have
//! come from beyond the listed distance to inside its cutoff: each of the two moved less than
//! skin/2). Pairs beyond their cutoff gap are skipped before any law is evaluated.
//!
//! **Two regimes per pair**, because the run's step is set by Brownian motion (1e-5..1e-4 s for
//! 0.5 um cells) while the force near contact changes over nanometres:
//!
//! * *Bonded* (gap below the contact gap h_b: the JKR cutoff h_c when JKR is on, else the vdW
//!   contact separation 0.165 nm, and the total law attractive there). The adhesive force is NOT
//!   applied explicitly: pushed into a contact it would make an overlap of about F dt/gamma per
//!   step, and blow up at large dt. Instead [`SurfaceForces::hold_bonds`] acts implicitly on the
//!   step, like rolling resistance ([`super::rolling`]): from the pair's relative normal
//!   separation over the free step (all other forces and the noise; measured as the change of
//!   the centre distance, so tangential noise cannot open a bond at second order), the cohesive
//!   force along the line of centres that cancels it, capped at the bond strength |F(h)| (= the JKR pull-off force (3/2) pi R* W when
//!   the double layer is off). A separating load below pull-off is then held with no drift at any
//!   dt, and one above it breaks the bond, which then separates at the rate set by the excess.
//!   Approach within the bond is left to the contact solver.
//! * *Explicit* (between h_b and the cutoff): F(h) along the line of centres, equal and opposite.
//!   **Capture limiter**: when the attraction would close a pair's gap by more than
//!   h - h_b/2 in one step (its displacement per force times F, for both particles), the step does
//!   not resolve that pair's approach: its force is reduced so the pair lands at h_b/2, inside
//!   the bond zone, where the bond takes over next step. Without it a large step would carry the
//!   pair deep into overlap (tunnelling through the contact). The same holds for repulsion: a
//!   double-layer push of more than one Debye length per step is reduced to one Debye length (the
//!   range over which the force changes by e), so a barrier cannot fling a pair across the box.
//!   Each reduction is counted ([`SurfaceForces::capture_limited_pairs`],
//!   [`SurfaceForces::repulsion_limited_pairs`]): non-zero counts say that the step did not
//!   resolve those approaches (their rate then rests on the limiter, not on the force law;
//!   `[run] resolve_interactions = true` picks a step that does).
//!
//! * *Substepped* (species pairs with a barrier several rms steps wide, which the explicit step
//!   crosses): a pair within the barrier's range walks its relative step again in substeps after
//!   the free step (`flank_substeps`, [`crate::timestep::substeps`]), so that it crosses at the
//!   radial problem's rate; the force above is its first substep's.
//!
//! * *Encounter zone* (species pairs whose barrier the step does not resolve,
//!   [`crate::timestep::encounter`]): inside the zone's edge gap no force is applied; after the
//!   free step, a pair that ends inside the edge is captured with the zone's probability (a
//!   constraint lands it at half its bond gap) or else reflected about the edge, and every
//!   watched pair is kept clear of its barrier unless captured (`decide_encounters`), so the
//!   two-body capture rate is the radial problem's k_fast / W at any step.
//!
//! Both regimes apply forces as equal and opposite pairs: total momentum is conserved to round-off.
//!
//! **Contact mechanics of bonds.** With the constraint contact, the bond solve also gives each
//! bond and guard Coulomb friction and rolling and twisting resistance on its load (compression
//! plus, for a bond, its strength). A bond closes to contact in the steps it forms and then
//! sticks: it holds its length, and clusters of sticking bonds start the solve moved rigidly
//! (`bond_solve::weld_sticking_clusters`); a bond yields (breaks, slides, rolls) only to the
//! deterministic part of its load. When every pair of the scene attracts, this engine takes all
//! particle contacts ([`SurfaceForces::take_all_contacts`]) and Rapier sees no particle pair;
//! in a walled box it then takes the walls too, as one-body guards in the same sweeps
//! ([`super::plane_walls`], [`SurfaceForces::set_walls`]).
//!
//! Length: over 500 lines because the pair engine keeps its neighbour list, capture limiter, watch
//! list and bond bookkeeping together (they share the pair arrays); the bond solve itself is in
//! `bond_solve.rs`.

use rayon::prelude::*;

mod flank_substeps;
use crate::timestep::substeps::{self, FlankSubsteps};
use crate::threads::{join_if, par_filter_map_into};
use super::bond_solve::{Bond, StepMotion, WeldScratch, hold_tangential, weld_sticking_clusters};
use super::disjoint::Disjoint;
use super::sweep_islands::SweepIslands;
use super::container_walls::ContainerWalls;
use super::plane_walls::{PlaneWalls, WALL_GAP, WallGuard};
use super::normal_projection::{Constraints, PROJECTION_TOLERANCE, ProjectionScratch, project_normals};
use super::elastic_rolling::{ElasticRolling, RollingBonds};
use crate::theory::dlvo::{Attraction, DlvoPair, fuchs_stability_ratio};
use crate::theory::pair::PairLaw;
use crate::theory::vdw::CONTACT_SEPARATION;
use super::{ForceContext, ForceModel, HasPairHistory, PairHistory};
use crate::theory::langevin::LangevinStep;
use crate::theory::particle::ParticleProps;
use crate::geom::{CellGrid, SimBox, UnionFind, Vec3};
use crate::scene::interactions::{ResolvedInteractions, pair_index};
use crate::snapshot::Contact;
use crate::timestep::encounter::{Encounter, EncounterZone, LoadedRelease, PairMotion, SecondaryZone, SecondaryMinimum, capture_from_inside, fate_from_inside, judge, release_distance, unmodelled_secondary, zone_at};
use crate::timestep::max_step_displacement;

/// Most projected Gauss-Seidel sweeps over an island of bonds and guards per step (`sweep_islands`:
/// constraints joined through shared particles). One sweep is exact for an isolated pair; a
/// particle with several constraints needs them solved together. An island's sweeps stop when
/// no correction in a sweep moves its pair by more than [`BOND_TOLERANCE`] x its bond gap, or
/// when they stall ([`STALLED_SWEEPS`]). Sticking clusters start at their rigid step, so a sweep
/// or two usually does; without that start compact planar clusters took the full 60 every step.
/// An island stopped here gets the normal projection.
const MAX_BOND_SWEEPS: usize = 60;

/// Listed pairs per rayon task in the pair evaluation (a few microseconds of work each).
const PAIRS_PER_TASK: usize = 1024;

/// Pairs (or constraints) from which two serial jobs of the step are run beside each other
/// (`threads::join_if`): enough for two tasks, below which waking a second thread costs more
/// than it gains.
const JOIN_PAIRS: usize = 2 * PAIRS_PER_TASK;

/// A bond sticks (friction and rolling resistance act on it) once its gap is below this (m):
/// 40 pm, a hundred times what a converged solve leaves of a 4 nm bond gap and a fifth of the
/// continuous JKR zone's 0.19 nm. It was 1 % of the bond gap; with the 0.19 nm zone that is 1.9
/// pm, which bonds closing under friction took many steps to reach, unwelded meanwhile: the
/// flocculation example's 6 s took 44 s instead of 17 s.
const STICKING_GAP: f64 = 40e-12;

/// A solve whose largest correction has not fallen below STALL_RATIO x its best for
/// STALLED_SWEEPS sweeps is stopped: closed loops of bonds with friction and rolling resistance
/// (a triangle of sticking particles) settle on a correction of a few hundredths of the bond
/// gap that further sweeps only pass round the loop (measured: constant to nine digits over
/// 2000 sweeps). What such a solve leaves is bounded by that and taken back next step.
const STALL_RATIO: f64 = 0.999;
const STALLED_SWEEPS: usize = 10;

/// Largest opening per step a bond may keep, as a fraction of its bond gap (4 pm for h_c = 4 nm):
/// a thousand steps under a constant load open it by at most a tenth of h_c.
const BOND_TOLERANCE: f64 = 1e-4;

/// Listed pairs within this fraction of their contact distance (plus 8 rms steps each) are
/// checked for overlap on the free step when this engine takes all contacts: the most a step's
/// drift can close, since the world refuses a step moving a particle by more than half its
/// radius beyond its noise ([`crate::timestep::MAX_DRIFT_FRACTION`]).
const WATCH_DRIFT_FRACTION: f64 = 0.5;

/// How far beyond its barrier's top (or bond gap) a pair inside an encounter zone is kept, as a
/// fraction of that gap.
const INSIDE_MARGIN: f64 = 0.05;
/// No bond on a listed pair last step ([`SurfaceForces::neighbour_bond_forces`]).
const NO_BOND: f64 = -1.0;

/// The law of one species pair as the engine uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeciesPairLaw {
    pub law: DlvoPair,
    /// Gap (m) beyond which the pair is not evaluated.
    pub cutoff_gap: f64,
    /// Gap (m) below which an attractive pair is bonded (h_c with JKR, else 0.165 nm).
    pub bond_gap: f64,
    /// Largest repulsive drift per step (m) before the repulsion limiter acts: the Debye length.
    pub repulsion_range: f64,
    /// The encounter zone's gaps, when the encounter model decides this species pair
    /// ([`crate::timestep::encounter`]; found at the species' largest radii).
    pub zone: Option<ZoneGaps>,
    /// The substeps of pairs on a barrier the explicit step crosses ([`crate::timestep::substeps`]).
    pub substeps: Option<FlankSubsteps>,
}

/// The gaps (m) of a species pair's encounter zone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZoneGaps {
    /// Edge gap h_o.
    pub edge: f64,
    /// Barrier top (the capture gap for a barrier-free well).
    pub barrier: f64,
    /// Closest gap at which a watched pair not captured is kept: just beyond the barrier (a
    /// margin of [`INSIDE_MARGIN`]), or the edge for a barrier-free well (whose inside holds
    /// only bonded pairs: a pair left inside unbonded would leave again unreflected, and
    /// detailed balance would fail; keeping such pairs beyond the bond gap only lowered the
    /// weak-well scene's pair count of `tests/reversible_wells.rs` to 0.91 of mass action,
    /// 17 Dec 2026). In dense clusters these guards, the captures and the releases can ask more
    /// than the bond solve meets sanely (400 spheres at 3 % in a 3 kT well 20 nm wide: a release
    /// between rigid dimers, put off a step since: [`SurfaceForces::hold_bonds`]).
    pub keep_clear: f64,
}

/// What the encounter model needs beyond the laws: the step and how the particles move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncounterSettings {
    pub dt: f64,
    pub temperature: f64,
    pub planar: bool,
    /// Brownian motion on: without it there is no diffusive encounter and no zone.
    pub brownian: bool,
    /// The encounter model on (`run.encounter_model`, default true): off, its pairs are left to
    /// the explicit step ([`Encounter::Off`]).
    pub model: bool,
}

/// Counts of the encounter model and the limiters so far (pair-steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EncounterCounts {
    /// Steps in which a pair from outside an encounter zone ended inside its edge (approaches the
    /// step did not resolve, decided by the encounter model).
    pub approaches: u64,
    /// Of those and of the pairs found inside, captured by the encounter model.
    pub captures: u64,
    /// Approaches reflected at the edge (escapes).
    pub escapes: u64,
    /// Sum of the capture probabilities drawn at the approaches: their expected number of
    /// captures (an unbiased estimate with far less noise when captures are rare), the steady
    /// two-body rate's measure.
    pub expected_captures: f64,
    /// Pair-steps in which the capture limiter reduced an attraction.
    pub capture_limited: u64,
    /// Pair-steps in which a repulsion was reduced to one Debye length of drift.
    pub repulsion_limited: u64,
    /// Bonded pairs of reversible wells released by the encounter model (where the zone holds a
    /// secondary minimum, into that minimum: also counted in `secondary_captures`).
    pub releases: u64,
    /// Sum of the release probabilities drawn: the expected number of releases.
    pub expected_releases: f64,
    /// Pairs found inside a zone's edge without having crossed it (a random start, a push by a
    /// third particle), each decided once by its splitting probability.
    #[serde(default)]
    pub inside: u64,
    /// Of those, captured (also counted in `captures`).
    #[serde(default)]
    pub inside_captures: u64,
    /// Sum of their splitting probabilities: the start's transient and the pushes, apart from
    /// the approaches' rate.
    #[serde(default)]
    pub inside_expected_captures: f64,
    /// Pair-steps walked in substeps on a barrier the explicit step crosses
    /// ([`crate::timestep::substeps`]).
    #[serde(default)]
    pub substepped: u64,
    /// Of those, steps that ended captured (a substep reached the bond gap).
    #[serde(default)]
    pub substep_captures: u64,
    /// Pairs that entered a secondary minimum held as a state of its own (from outside its
    /// zone's edge, found inside, or released into it from the primary minimum;
    /// `timestep::encounter`, "Secondary minima").
    #[serde(default)]
    pub secondary_captures: u64,
    /// Sum of the probabilities drawn for those entries from outside the edge (approaches): their
    /// expected number, the entry rate's measure.
    #[serde(default)]
    pub secondary_expected_captures: f64,
    /// Pairs that left a secondary minimum through the zone's edge.
    #[serde(default)]
    pub secondary_releases: u64,
    /// Pairs that crossed from a secondary minimum over the barrier into the primary minimum
    /// (also counted in `captures`).
    #[serde(default)]
    pub secondary_transfers: u64,
    /// Pairs held in secondary minima now (not a count since the previous row: the number at it).
    #[serde(default)]
    pub secondary_held: u64,
    /// Of the pairs that left a secondary minimum, those pulled off by a steady load above the
    /// well's steepest attraction (also counted in `secondary_releases`).
    #[serde(default)]
    pub secondary_pull_offs: u64,
}

impl EncounterCounts {
    /// Names of [`Self::values`], for timeseries.csv: counts since the previous row.
    pub const COLUMNS: [&'static str; 19] = [
        "unresolved_approaches",
        "encounter_captures",
        "encounter_escapes",
        "encounter_expected_captures",
        "capture_limited_pairs",
        "repulsion_limited_pairs",
        "encounter_releases",
        "encounter_expected_releases",
        "encounter_inside",
        "encounter_inside_captures",
        "encounter_inside_expected_captures",
        "substepped_pairs",
        "substep_captures",
        "secondary_captures",
        "secondary_expected_captures",
        "secondary_releases",
        "secondary_transfers",
        "secondary_held_pairs",
        "secondary_pull_offs",
    ];

    /// The counts as numbers, in [`Self::COLUMNS`] order.
    pub fn values(&self) -> [f64; 19] {
        [
            self.approaches as f64,
            self.captures as f64,
            self.escapes as f64,
            self.expected_captures,
            self.capture_limited as f64,
            self.repulsion_limited as f64,
            self.releases as f64,
            self.expected_releases,
            self.inside as f64,
            self.inside_captures as f64,
            self.inside_expected_captures,
            self.substepped as f64,
            self.substep_captures as f64,
            self.secondary_captures as f64,
            self.secondary_expected_captures,
            self.secondary_releases as f64,
            self.secondary_transfers as f64,
            self.secondary_held as f64,
            self.secondary_pull_offs as f64,
        ]
    }

    /// The counts as words, the expected counts as their bits: a checkpoint keeps them exactly
    /// (JSON's decimal floats may not parse back to the same bits).
    pub fn to_words(&self) -> Vec<u64> {
        vec![
            self.approaches,
            self.captures,
            self.escapes,
            self.expected_captures.to_bits(),
            self.capture_limited,
            self.repulsion_limited,
            self.releases,
            self.expected_releases.to_bits(),
            self.inside,
            self.inside_captures,
            self.inside_expected_captures.to_bits(),
            self.substepped,
            self.substep_captures,
            self.secondary_captures,
            self.secondary_expected_captures.to_bits(),
            self.secondary_releases,
            self.secondary_transfers,
            self.secondary_held,
            self.secondary_pull_offs,
        ]
    }

    /// The counts of [`Self::to_words`]; words missing at the end (a checkpoint written before
    /// the releases, the pairs found inside, the substeps or the secondary minima were counted)
    /// are zero.
    pub fn from_words(w: &[u64]) -> EncounterCounts {
        let at = |k: usize| w.get(k).copied().unwrap_or(0);
        EncounterCounts {
            approaches: at(0),
            captures: at(1),
            escapes: at(2),
            expected_captures: f64::from_bits(at(3)),
            capture_limited: at(4),
            repulsion_limited: at(5),
            releases: at(6),
            expected_releases: f64::from_bits(at(7)),
            inside: at(8),
            inside_captures: at(9),
            inside_expected_captures: f64::from_bits(at(10)),
            substepped: at(11),
            substep_captures: at(12),
            secondary_captures: at(13),
            secondary_expected_captures: f64::from_bits(at(14)),
            secondary_releases: at(15),
            secondary_transfers: at(16),
            secondary_held: at(17),
            secondary_pull_offs: at(18),
        }
    }

    /// What was counted since `earlier` (`secondary_held`: the number now).
    pub fn since(&self, earlier: &EncounterCounts) -> EncounterCounts {
        EncounterCounts {
            approaches: self.approaches - earlier.approaches,
            captures: self.captures - earlier.captures,
            escapes: self.escapes - earlier.escapes,
            expected_captures: self.expected_captures - earlier.expected_captures,
            capture_limited: self.capture_limited - earlier.capture_limited,
            repulsion_limited: self.repulsion_limited - earlier.repulsion_limited,
            releases: self.releases - earlier.releases,
            expected_releases: self.expected_releases - earlier.expected_releases,
            inside: self.inside - earlier.inside,
            inside_captures: self.inside_captures - earlier.inside_captures,
            inside_expected_captures: self.inside_expected_captures - earlier.inside_expected_captures,
            substepped: self.substepped - earlier.substepped,
            substep_captures: self.substep_captures - earlier.substep_captures,
            secondary_captures: self.secondary_captures - earlier.secondary_captures,
            secondary_expected_captures: self.secondary_expected_captures - earlier.secondary_expected_captures,
            secondary_releases: self.secondary_releases - earlier.secondary_releases,
            secondary_transfers: self.secondary_transfers - earlier.secondary_transfers,
            secondary_held: self.secondary_held,
            secondary_pull_offs: self.secondary_pull_offs - earlier.secondary_pull_offs,
        }
    }
}

/// The implicit bond solve's counts over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondSolveCounts {
    /// Steps on which the Gauss-Seidel sweeps of some island stopped (at [`MAX_BOND_SWEEPS`], or
    /// stalled) before converging; those islands then get the normal projection
    /// (`normal_projection`).
    pub steps_unconverged: u64,
    /// Sweeps over all steps, counting each step's slowest island (its constraints joined
    /// through shared particles, swept to their own convergence: `sweep_islands`).
    pub sweeps: u64,
    /// Conjugate-gradient iterations of the projections.
    pub projection_iterations: u64,
    /// Projections that still left a bond open or a contact overlapping beyond their tolerance
    /// (the non-penetration sweeps then push pairs apart; the bond closes over the next steps).
    pub projections_left_violated: u64,
    /// Releases of reversible wells' bonds put off to a later step: the solve met them only by
    /// moving a particle farther than the drift check allows, and was solved again without them.
    #[serde(default)]
    pub releases_put_off: u64,
}

/// The surface-force pair engine (see the module doc).
pub struct SurfaceForces {
    n_species: usize,
    /// Per unordered species pair ([`pair_index`]); `None` when no model acts on that pair.
    laws: Vec<Option<SpeciesPairLaw>>,
    /// Verlet skin (m).
    skin: f64,
    /// Largest r_i + r_j + cutoff_ij over the particles' species pairs (m).
    max_reach: f64,
    neighbours: Vec<(u32, u32)>,
    /// Each particle's displacement per unit force over the step (its Langevin step's), m/N.
    displacement_per_force: Vec<f64>,
    /// Wrapped positions at the last build.
    built_at: Vec<Vec3>,
    bonds: Vec<Bond>,
    /// Non-penetration guards: attractive pairs near contact but not bonded (see [`Self::hold_bonds`]).
    guards: Vec<Bond>,
    /// Each particle's rms Brownian displacement per axis over a step (m): sets which pairs get a guard.
    displacement_noise: Vec<f64>,
    /// Whether non-penetration is solved here with the bonds (Rapier's constraint contact), or
    /// left to an explicit contact force (the spring-dashpot model), which must be free to overlap.
    solve_contact: bool,
    /// Whether every particle pair's contact is solved here ([`Self::take_all_contacts`]):
    /// Rapier then never sees particle pairs.
    owns_contacts: bool,
    /// Coulomb friction coefficient and rolling-resistance coefficient of the constraints.
    friction: f64,
    rolling: f64,
    radii: Vec<f64>,
    /// Each neighbour's constraint this step (index into bonds, then guards), or `u32::MAX`.
    slot: Vec<u32>,
    /// Each listed pair's decision this step (`decide_pair`), kept to reuse its storage.
    decisions: Vec<Option<(u32, PairDecision)>>,
    /// Listed pairs without a constraint that could still overlap by the end of the step
    /// (own contacts only): neighbour index and start offset.
    watch: Vec<(u32, Vec3)>,
    /// Each listed pair's bond force at the end of the last step (N, >= 0), or NO_BOND: whether
    /// a bond sticks, and its warm start. Carried through a list rebuild by pair.
    neighbour_bond_forces: Vec<f64>,
    /// Bond forces by pair from a checkpoint, taken by the next list rebuild.
    restored_bond_forces: Option<rustc_hash::FxHashMap<(u32, u32), f64>>,
    species: Vec<u32>,
    /// Buffers of the rigid start, kept between steps.
    weld: WeldScratch,
    projection: ProjectionScratch,
    islands: SweepIslands,
    /// The particle pairs of the step's constraints (bonds, guards, wall guards as (i, i)).
    pairs: Vec<(u32, u32)>,
    /// Per constraint, whether its island's sweeps stopped unconverged (it is projected).
    projected: Vec<bool>,
    solve_counts: BondSolveCounts,
    rebuilds: u64,
    /// The encounter model's inputs, and each radii pair's zone (keyed by the radii's bits).
    encounter: EncounterSettings,
    zones: rustc_hash::FxHashMap<(u64, u64), Option<EncounterZone>>,
    /// This step's offset and law force of each listed pair ([`SurfaceForces::evaluate_pairs`]).
    evaluations: Vec<(Vec3, f64)>,
    /// Listed pairs of zone laws that may end a step inside their edge: neighbour index, start
    /// offset, and whether they started inside.
    zone_watch: Vec<(u32, Vec3, bool)>,
    /// Listed pairs of laws with flank substeps and an unlimited law force this step: neighbour
    /// index and the force on j (N) ([`flank_substeps`]).
    flank: Vec<(u32, Vec3)>,
    counts: EncounterCounts,
    /// Pairs (smaller, larger index) held in a secondary minimum (`decide_held`).
    held: rustc_hash::FxHashSet<(u32, u32)>,
    /// How a load speeds the release from each zone's secondary minimum, per pair of radii in bins
    /// of 2 % ([`LOADED_RELEASE_BIN`]), computed at the first loaded hold in the bin.
    loaded_releases: rustc_hash::FxHashMap<(i64, i64), LoadedRelease>,
    /// How the step treats each present species pair's barrier (at the species' largest radii).
    judgements: Vec<SpeciesJudgement>,
    /// Elastic-plastic rolling of the bonds, when the scene asks for it.
    rolling_bonds: Option<RollingBonds>,
    /// Plane walls solved here ([`Self::set_walls`]), and this step's wall guards.
    walls: Option<PlaneWalls>,
    /// A closed container's surface solved here ([`Self::set_container`]).
    container: Option<ContainerWalls>,
    wall_guards: Vec<WallGuard>,
}

/// How the step treats one species pair's barrier, for the start of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeciesJudgement {
    pub species: (u32, u32),
    pub encounter: Encounter,
    pub motion: PairMotion,
    /// Fuchs stability ratio of the pair (from contact), when it has a barrier.
    pub stability_ratio: Option<f64>,
    /// The substeps of its pairs on a barrier the explicit step crosses.
    pub substeps: Option<FlankSubsteps>,
    /// A secondary minimum its zone holds and does not model (`encounter::unmodelled_secondary`).
    pub secondary: Option<SecondaryMinimum>,
}

/// The pair motion of radii `radii` with per-axis rms steps `noise` (m) for `law`'s zone.
fn pair_motion(law: &SpeciesPairLaw, radii: (f64, f64), noise: (f64, f64), s: EncounterSettings) -> PairMotion {
    PairMotion {
        ri: radii.0,
        rj: radii.1,
        diffusivity: (noise.0 * noise.0 + noise.1 * noise.1) / (2.0 * s.dt),
        temperature: s.temperature,
        dt: s.dt,
        planar: s.planar,
        capture_gap: law.bond_gap,
        cutoff_gap: law.cutoff_gap,
    }
}

/// Judges every present species pair's barrier at the species' largest radii and gives the laws
/// whose barrier the step does not resolve their zone.
fn set_zones(
    laws: &mut [Option<SpeciesPairLaw>],
    n_species: usize,
    props: &[ParticleProps],
    steps: &[LangevinStep],
    settings: EncounterSettings,
) -> Vec<SpeciesJudgement> {
    // Each species' largest particle: radius and rms step.
    let mut largest: Vec<Option<(f64, f64)>> = vec![None; n_species];
    for (p, s) in props.iter().zip(steps) {
        let slot = &mut largest[p.species as usize];
        if slot.is_none_or(|(r, _)| p.radius > r) {
            *slot = Some((p.radius, s.displacement_noise()));
        }
    }
    let mut out = Vec::new();
    for a in 0..n_species {
        for b in a..n_species {
            let (Some((ra, na)), Some((rb, nb))) = (largest[a], largest[b]) else { continue };
            let Some(law) = laws[pair_index(a, b, n_species)].as_mut() else { continue };
            let motion = pair_motion(law, (ra, rb), (na, nb), settings);
            let e = judge(&law.law, &motion, settings.model);
            law.zone = match e {
                Encounter::Zone(barrier, zone) => Some(ZoneGaps {
                    edge: zone.edge_gap_m,
                    barrier: barrier.gap_m,
                    keep_clear: barrier.gap_m.max(law.bond_gap) * (1.0 + INSIDE_MARGIN),
                }),
                Encounter::Well(_, zone) => Some(ZoneGaps { edge: zone.edge_gap_m, barrier: law.bond_gap, keep_clear: zone.edge_gap_m }),
                _ => None,
            };
            law.substeps = substeps::for_encounter(&law.law, &motion, &e);
            let stability_ratio = e.barrier().and_then(|b| {
                let energy = |h: f64| law.law.energy(h, ra, rb);
                fuchs_stability_ratio(&energy, ra + rb, settings.temperature, &[b.gap_m], 1e-8).ok().map(|w| w.w)
            }).filter(|w| w.is_finite());
            let secondary = unmodelled_secondary(&law.law, &motion, &e);
            out.push(SpeciesJudgement { species: (a as u32, b as u32), encounter: e, motion, stability_ratio, substeps: law.substeps, secondary });
        }
    }
    out
}

/// The zone of a pair of radii `radii` and rms steps `noise` under `law`, from the `cache`
/// (keyed by the radii's bits) or computed into it.
fn zone_for(
    cache: &mut rustc_hash::FxHashMap<(u64, u64), Option<EncounterZone>>,
    settings: EncounterSettings,
    law: &SpeciesPairLaw,
    radii: (f64, f64),
    noise: (f64, f64),
) -> Option<EncounterZone> {
    let gaps = law.zone?;
    let (ri, rj) = (radii.0.min(radii.1), radii.0.max(radii.1));
    *cache.entry((ri.to_bits(), rj.to_bits())).or_insert_with(|| {
        let m = pair_motion(law, (ri, rj), noise, settings);
        zone_at(&law.law, &m, gaps.barrier, gaps.edge)
    })
}

impl SurfaceForces {
    /// The engine for `interactions` (per species pair, in [`pair_index`] order of `n_species`),
    /// particles `props` with their translational Langevin `steps`, and Verlet skin `skin` (m).
    /// `None` when no species pair has a model on: the world then leaves it out of the loop.
    pub fn new(
        interactions: &ResolvedInteractions,
        n_species: usize,
        props: &[ParticleProps],
        steps: &[LangevinStep],
        skin: f64,
        settings: EncounterSettings,
    ) -> Option<Self> {
        let mut laws: Vec<Option<SpeciesPairLaw>> = interactions
            .pairs
            .iter()
            .map(|p| {
                let cutoff_gap = p.cutoff_gap_m?;
                p.law.is_active().then(|| SpeciesPairLaw {
                    law: p.law,
                    cutoff_gap,
                    bond_gap: p.law.bond_gap(),
                    repulsion_range: p.law.double_layer.map_or(f64::INFINITY, |e| e.debye_length()),
                    zone: None,
                    substeps: None,
                })
            })
            .collect();
        if laws.iter().all(Option::is_none) {
            return None;
        }
        let r_max = props.iter().map(|p| p.radius).fold(0.0, f64::max);
        let judgements = if settings.brownian { set_zones(&mut laws, n_species, props, steps, settings) } else { Vec::new() };
        let present: Vec<bool> = (0..n_species).map(|s| props.iter().any(|p| p.species == s as u32)).collect();
        let mut max_cut: f64 = 0.0;
        for a in 0..n_species {
            for b in a..n_species {
                if present[a] && present[b]
                    && let Some(l) = &laws[pair_index(a, b, n_species)] {
                    max_cut = max_cut.max(l.cutoff_gap);
                }
            }
        }
        Some(SurfaceForces {
            n_species,
            laws,
            skin,
            max_reach: 2.0 * r_max + max_cut,
            neighbours: Vec::new(),
            displacement_per_force: steps.iter().map(LangevinStep::displacement_per_force).collect(),
            built_at: Vec::new(),
            bonds: Vec::new(),
            guards: Vec::new(),
            displacement_noise: steps.iter().map(LangevinStep::displacement_noise).collect(),
            solve_contact: true,
            owns_contacts: false,
            friction: 0.0,
            rolling: 0.0,
            radii: props.iter().map(|p| p.radius).collect(),
            species: props.iter().map(|p| p.species).collect(),
            weld: WeldScratch::default(),
            projection: ProjectionScratch::default(),
            islands: SweepIslands::default(),
            pairs: Vec::new(),
            projected: Vec::new(),
            solve_counts: BondSolveCounts::default(),
            slot: Vec::new(),
            decisions: Vec::new(),
            watch: Vec::new(),
            neighbour_bond_forces: Vec::new(),
            restored_bond_forces: None,
            rebuilds: 0,
            encounter: settings,
            zones: rustc_hash::FxHashMap::default(),
            evaluations: Vec::new(),
            zone_watch: Vec::new(),
            flank: Vec::new(),
            counts: EncounterCounts::default(),
            held: rustc_hash::FxHashSet::default(),
            loaded_releases: rustc_hash::FxHashMap::default(),
            judgements,
            rolling_bonds: None,
            walls: None,
            container: None,
            wall_guards: Vec::new(),
        })
    }

    /// How the step treats each present species pair's barrier (empty without Brownian motion).
    pub fn judgements(&self) -> &[SpeciesJudgement] {
        &self.judgements
    }

    /// The encounter model's counts so far, with the limiters'.
    pub fn encounter_counts(&self) -> EncounterCounts {
        self.counts
    }

    /// The pairs (i < j) held in secondary minima, in increasing order.
    pub fn held_pairs(&self) -> Vec<(u32, u32)> {
        let mut pairs: Vec<(u32, u32)> = self.held.iter().copied().collect();
        pairs.sort_unstable();
        pairs
    }

    /// Restores the counts of a checkpoint.
    pub fn set_encounter_counts(&mut self, counts: EncounterCounts) {
        self.counts = counts;
    }

    /// The zone of particles `i` and `j` (their radii's, cached), if their law has one.
    fn zone_of(&mut self, law: &SpeciesPairLaw, i: usize, j: usize) -> Option<EncounterZone> {
        let radii = (self.radii[i], self.radii[j]);
        let noise = (self.displacement_noise[i], self.displacement_noise[j]);
        zone_for(&mut self.zones, self.encounter, law, radii, noise)
    }

    /// Leaves contact to an explicit contact force: bonds then only hold against separation, and
    /// no non-penetration guard is set (the spring-dashpot model needs its overlap).
    pub fn leave_contact_to_forces(&mut self) {
        self.solve_contact = false;
    }

    /// Coulomb friction `mu` and rolling resistance `mu_r` ([`super::RollingResistance`]) on the
    /// bonds and guards: solved in the same sweeps as their normal constraint, on the load each
    /// carries (`Bond::load`). Off (0, 0) until set; not used when contact is left to forces.
    pub fn set_contact_friction(&mut self, mu: f64, mu_r: f64) {
        (self.friction, self.rolling) = (mu, mu_r);
    }

    /// Elastic-plastic rolling on the bonds of adhesive (JKR) pairs ([`super::elastic_rolling`]),
    /// in place of the rigid-plastic cap of `mu_r`; guards keep that cap.
    pub fn set_elastic_rolling(&mut self, model: ElasticRolling) {
        self.rolling_bonds = Some(RollingBonds::new(model));
    }

    /// Whether every pair of particles present has a law with van der Waals attraction, so that
    /// every pair near contact gets a bond or a guard here: then this engine can take all
    /// particle contacts ([`Self::take_all_contacts`]).
    pub fn can_take_all_contacts(&self, props: &[ParticleProps]) -> bool {
        let mut present = vec![false; self.n_species];
        props.iter().for_each(|p| present[p.species as usize] = true);
        self.solve_contact
            && (0..self.n_species).all(|a| {
                (a..self.n_species).all(|b| {
                    !(present[a] && present[b])
                        || self.laws[pair_index(a, b, self.n_species)].is_some_and(|l| l.law.attraction.is_some())
                })
            })
    }

    /// Takes every particle contact: listed pairs that would overlap by the end of a step get a
    /// guard too, whatever their law, and [`Self::contacts`] is the whole contact list. The
    /// world then leaves particle pairs out of Rapier (no narrow phase, no periodic ghosts).
    pub fn take_all_contacts(&mut self) {
        self.owns_contacts = true;
    }

    /// Solves the particle-wall contacts of `walls` with the bonds ([`super::plane_walls`]):
    /// for an engine that takes every particle contact, so that Rapier has nothing to solve.
    pub fn set_walls(&mut self, walls: PlaneWalls) {
        self.walls = Some(walls);
    }

    /// Solves the particle-wall contacts of a closed container's surface with the bonds
    /// (`container_walls`): `vertices` (m) and `triangles` as the domain gives them.
    /// A particle's reach is the most the drift check lets its step move it, as for plane walls.
    pub fn set_container(&mut self, vertices: &[[f64; 3]], triangles: &[[u32; 3]]) {
        let largest = self.radii.iter().copied().fold(0.0, f64::max);
        let noise = self.displacement_noise.iter().copied().fold(0.0, f64::max);
        self.container = Some(ContainerWalls::new(vertices, triangles, largest, max_step_displacement(largest, noise)));
    }

    /// Whether the walls' contacts are solved here.
    pub fn owns_walls(&self) -> bool {
        self.walls.is_some() || self.container.is_some()
    }

    /// Whether this engine takes every particle contact.
    pub fn owns_contacts(&self) -> bool {
        self.owns_contacts
    }

    /// Appends the listed pairs touching at `positions` (gap at most the pair's bond gap), in
    /// increasing (i, j) (the list's order), each with the load its constraint carried in the
    /// last step (0 for a pair without one).
    pub fn contacts(&self, positions: &[Vec3], sim_box: &SimBox, out: &mut Vec<Contact>) {
        out.par_extend((0..self.neighbours.len()).into_par_iter().with_min_len(PAIRS_PER_TASK).filter_map(|k| {
            let (i, j) = self.neighbours[k];
            let (iu, ju) = (i as usize, j as usize);
            let gap = sim_box.minimum_image(&positions[iu], &positions[ju]).norm() - self.radii[iu] - self.radii[ju];
            let bond_gap = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)]
                .map_or(0.0, |l| l.bond_gap);
            if gap > bond_gap {
                return None;
            }
            let normal_force = self.constraint(k).map_or(0.0, Bond::load);
            Some(Contact { i, j, gap, normal_force })
        }));
    }

    /// The constraint of neighbour `k` this step, if it has one.
    fn constraint(&self, k: usize) -> Option<&Bond> {
        let s = *self.slot.get(k)? as usize;
        self.bonds.get(s).or_else(|| self.guards.get(s.checked_sub(self.bonds.len())?))
    }

    /// The law of species `a` and `b`, if any model acts between them.
    pub fn law(&self, a: u32, b: u32) -> Option<&SpeciesPairLaw> {
        self.laws[pair_index(a as usize, b as usize, self.n_species)].as_ref()
    }

    /// Largest centre distance (m) at which the list can hold a pair: it must stay below half
    /// every periodic box length for the minimum image to be the only image in reach.
    pub fn list_reach(&self) -> f64 {
        self.max_reach + self.skin
    }

    /// Verlet skin (m).
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Drops the neighbour list: the next step builds it afresh. Called at every checkpoint by
    /// the run that writes it and by the run that resumes from it, so both build it from the same
    /// positions at the same step. (Its order, which decides the order of the bond solve and of
    /// the encounter model's draws, is that of the pairs' indices whenever it is built: a run
    /// without the checkpoint takes the same steps too.)
    pub fn forget_neighbours(&mut self) {
        self.built_at.clear();
    }

    /// Neighbour-list builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Pair-steps in which the capture limiter reduced an attraction (the step did not resolve
    /// that pair's approach; it landed in the bond zone instead).
    pub fn capture_limited_pairs(&self) -> u64 {
        self.counts.capture_limited
    }

    /// The bond solve's counts so far (summary.json `bond_solve`; a checkpoint keeps them).
    pub fn bond_solve_counts(&self) -> BondSolveCounts {
        self.solve_counts
    }

    /// Restores what [`Self::bond_solve_counts`] gave.
    pub fn set_bond_solve_counts(&mut self, counts: BondSolveCounts) {
        self.solve_counts = counts;
    }

    /// Pair-steps in which a repulsion was reduced to one Debye length of drift.
    pub fn repulsion_limited_pairs(&self) -> u64 {
        self.counts.repulsion_limited
    }

    /// The bonded pairs (i < j) of the last step: gap below the bond gap and attractive. These are
    /// the touching pairs of aggregates, whether or not Rapier reports a contact for them.
    pub fn bonded_pairs(&self) -> Vec<(u32, u32)> {
        self.bonds.iter().map(|b| (b.i, b.j)).collect()
    }

    /// Appends the pairs (i < j) this step's bonds and non-penetration guards constrain: their
    /// normal contact is solved here, not by Rapier.
    pub fn constrained_pairs(&self, out: &mut Vec<(u32, u32)>) {
        out.extend(self.bonds.iter().chain(&self.guards).map(|b| (b.i.min(b.j), b.i.max(b.j))));
    }

    /// Number of bonds held in the last step.
    pub fn bond_count(&self) -> usize {
        self.bonds.len()
    }

    /// Pairs currently in the neighbour list.
    pub fn listed_pairs(&self) -> usize {
        self.neighbours.len()
    }

    fn needs_rebuild(&self, positions: &[Vec3], sim_box: &SimBox) -> bool {
        if self.built_at.len() != positions.len() {
            return true;
        }
        let limit2 = (0.5 * self.skin).powi(2);
        positions
            .par_iter()
            .zip(&self.built_at)
            .with_min_len(PAIRS_PER_TASK)
            .any(|(p, q)| sim_box.minimum_image(q, p).norm_squared() > limit2)
    }

    /// Each listed pair's minimum-image offset and, within its law's cutoff, the law's force:
    /// the costly part of the step's pair loop, computed in parallel into `evaluations` (in list
    /// order, so what [`ForceModel::accumulate`] then decides pair by pair does not depend on the
    /// threads).
    fn evaluate_pairs(&mut self, ctx: &ForceContext) {
        let (laws, n_species) = (&self.laws, self.n_species);
        self.neighbours
            .par_iter()
            .with_min_len(PAIRS_PER_TASK)
            .map(|&(i, j)| {
                let (pi, pj) = (&ctx.props[i as usize], &ctx.props[j as usize]);
                let d = ctx.sim_box.minimum_image(&ctx.positions[i as usize], &ctx.positions[j as usize]);
                let Some(law) = &laws[pair_index(pi.species as usize, pj.species as usize, n_species)] else {
                    return (d, 0.0);
                };
                // As the pair loop computes it, to the bit.
                let s = d.norm();
                let h = s - pi.radius - pj.radius;
                let f = if h > law.cutoff_gap || s == 0.0 { 0.0 } else { law.law.force(h, pi.radius, pj.radius) };
                (d, f)
            })
            .collect_into_vec(&mut self.evaluations);
    }

    /// What the step's pair loop does with listed pair `k` (its evaluation done), from the
    /// start of the step: `None` if nothing.
    fn decide_pair(&self, k: usize, props: &[ParticleProps]) -> Option<PairDecision> {
        let (i, j) = self.neighbours[k];
        let (iu, ju) = (i as usize, j as usize);
        let (pi, pj) = (&props[iu], &props[ju]);
        let law = self.laws[pair_index(pi.species as usize, pj.species as usize, self.n_species)].as_ref()?;
        let (ri, rj) = (pi.radius, pj.radius);
        let (d, law_force) = self.evaluations[k];
        let s = d.norm();
        let h = s - ri - rj;
        let noise = 8.0 * (self.displacement_noise[iu] + self.displacement_noise[ju]);
        let mut decision = PairDecision { watch: false, zone_watch: None, action: PairAction::Nothing };
        // No guard from the rule below, but a step's drift could still close it.
        decision.watch = self.owns_contacts && h >= law.bond_gap + noise && h < WATCH_DRIFT_FRACTION * (ri + rj) + noise;
        // A zone pair that may end the step inside its edge is decided after the free step.
        let zone_edge = law.zone.map(|z| z.edge);
        if let Some(edge) = zone_edge
            && h < edge + noise && s > 0.0 {
            decision.zone_watch = Some(h < edge);
        }
        let done = |d: PairDecision| (d.watch || d.zone_watch.is_some() || !matches!(d.action, PairAction::Nothing)).then_some(d);
        if h > law.cutoff_gap || s == 0.0 {
            return done(decision);
        }
        let normal = d / s;
        let mut f = law_force;
        let contact = ri + rj;
        // A pair held in a secondary minimum gets neither a bond nor a guard here: its hold keeps
        // it nanometres apart, and pushes it back there if something else (a capture's landing,
        // a third particle, Rapier's contacts with a bouncing vessel) pushed it into its partner.
        let held = !self.held.is_empty() && self.held.contains(&(i, j));
        if h < law.bond_gap && f < 0.0 && !held {
            // The bond keeps its pair from overlapping and lets it open by at most half its
            // gap: the adhesion closes a gap of h_c in ~1e-8 s, far below a step, and an
            // opening a capped solve leaves is taken back over the next steps, not added up.
            // With friction or rolling resistance a bond of the last step holds its length
            // instead (it may not open, nor be pulled in): pulling in the bonds of a closed
            // loop would need them to slip or roll, which their friction forbids, and the
            // sweeps would chase the two. So a bond closes to contact in the step it forms
            // (free of friction until it touches: a pull near pull-off, or inertia, can take
            // several steps), then sticks.
            let sticks = self.solve_contact
                && (self.friction > 0.0 || self.rolling > 0.0)
                && h <= STICKING_GAP
                && self.neighbour_bond_forces[k] >= 0.0;
            let lengths = if !self.solve_contact {
                (0.0, s)
            } else if sticks {
                (contact, s.max(contact))
            } else if self.friction > 0.0 || self.rolling > 0.0 {
                (contact, contact)
            } else {
                (contact, contact.max(contact + 0.5 * h))
            };
            decision.action = PairAction::Bond { lengths, sticks };
            return done(decision);
        }
        // A pair that may touch by the end of the step (8 rms steps each) is kept from
        // overlapping here, with the bonds, rather than by Rapier's contact solver afterwards:
        // Rapier knows no bonds, and its push-out would open them (a third particle pressing
        // on a bonded pair pulled bonds apart by nanometres per step).
        let guard = self.solve_contact && (law.law.attraction.is_some() || self.owns_contacts) && h < law.bond_gap + noise && !held;
        // Inside an encounter zone the profile is the encounter model's, not a force.
        if zone_edge.is_some_and(|edge| h < edge) {
            decision.action = PairAction::Force { guard, on_j: None, limited: Limited::No, substepped: false };
            return done(decision);
        }
        // Relative displacement per unit pair force over the step, m/N.
        let mobility = self.displacement_per_force[iu] + self.displacement_per_force[ju];
        let mut limited = Limited::No;
        if f < 0.0 {
            let room = (h - 0.5 * law.bond_gap).max(0.0);
            if -f * mobility > room {
                f = -room / mobility;
                limited = Limited::Capture;
            }
        } else if f * mobility > law.repulsion_range {
            f = law.repulsion_range / mobility;
            limited = Limited::Repulsion;
        }
        let substepped = matches!(limited, Limited::No) && law.substeps.is_some();
        decision.action = PairAction::Force { guard, on_j: Some(normal * f), limited, substepped };
        done(decision)
    }

    /// The bond that `decision` (listed pair `k`'s) makes, if any.
    fn new_bond(&self, k: usize, decision: &PairDecision, props: &[ParticleProps]) -> Option<Bond> {
        let PairAction::Bond { lengths, sticks } = decision.action else { return None };
        let (i, j) = self.neighbours[k];
        let (pi, pj) = (&props[i as usize], &props[j as usize]);
        let law = self.law(pi.species, pj.species).expect("a decided pair has a law");
        let (d, law_force) = self.evaluations[k];
        let mut bond = Bond::new((i, j), (pi.radius, pj.radius), d, -law_force, law.bond_gap, lengths);
        bond.sticks = sticks;
        bond.last_force = self.neighbour_bond_forces[k];
        Some(bond)
    }

    /// The non-penetration guard that `decision` (listed pair `k`'s) sets, if any.
    fn new_guard(&self, k: usize, decision: &PairDecision, props: &[ParticleProps]) -> Option<Bond> {
        let PairAction::Force { guard: true, .. } = decision.action else { return None };
        let (i, j) = self.neighbours[k];
        let (pi, pj) = (&props[i as usize], &props[j as usize]);
        let law = self.law(pi.species, pj.species).expect("a decided pair has a law");
        let contact = pi.radius + pj.radius;
        Some(Bond::new((i, j), (pi.radius, pj.radius), self.evaluations[k].0, 0.0, law.bond_gap, (contact, f64::INFINITY)))
    }

    /// What of the step's `decisions` is applied in list order: each particle's forces (added
    /// in list order, so the same sums for any thread count), the watch lists, the limiter's
    /// counts and the bonds' and guards' slots (the guards after all the bonds).
    fn apply_decisions(&self, decisions: &[Option<(u32, PairDecision)>], forces: &mut [Vec3], lists: &mut AppliedLists) {
        let mut next_bond = 0u32;
        let mut guard_pairs = Vec::new();
        for &(k, decision) in decisions.iter().flatten() {
            let (i, j) = self.neighbours[k as usize];
            let (iu, ju) = (i as usize, j as usize);
            let d = self.evaluations[k as usize].0;
            if decision.watch {
                lists.watch.push((k, d));
            }
            if let Some(inside) = decision.zone_watch {
                lists.zone_watch.push((k, d, inside));
            }
            match decision.action {
                PairAction::Nothing => {}
                PairAction::Bond { .. } => {
                    lists.slot[k as usize] = next_bond;
                    next_bond += 1;
                }
                PairAction::Force { guard, on_j, limited, substepped } => {
                    if guard {
                        guard_pairs.push(k);
                    }
                    match limited {
                        Limited::No => {}
                        Limited::Capture => lists.counts.0 += 1,
                        Limited::Repulsion => lists.counts.1 += 1,
                    }
                    if let Some(on_j) = on_j {
                        forces[ju] += on_j;
                        forces[iu] -= on_j;
                        if substepped {
                            lists.flank.push((k, on_j));
                        }
                    }
                }
            }
        }
        for (g, k) in guard_pairs.into_iter().enumerate() {
            lists.slot[k as usize] = next_bond + g as u32;
        }
    }

    fn rebuild(&mut self, ctx: &ForceContext) {
        let last_forces = self.restored_bond_forces.take().unwrap_or_else(|| self.bond_forces_by_pair());
        self.neighbours.clear();
        let (props, positions, skin) = (ctx.props, ctx.positions, self.skin);
        let (laws, n_species) = (&self.laws, self.n_species);
        let neighbours = &mut self.neighbours;
        let search = self.max_reach + skin;
        let grid = CellGrid::new(positions, search, Some(ctx.sim_box));
        *neighbours = grid.collect_pairs(positions, search, |i, j, _| {
            let (pi, pj) = (&props[i], &props[j]);
            let law = laws[pair_index(pi.species as usize, pj.species as usize, n_species)].as_ref()?;
            let reach = pi.radius + pj.radius + law.cutoff_gap + skin;
            (ctx.sim_box.minimum_image(&positions[i], &positions[j]).norm_squared() < reach * reach).then_some((i.min(j) as u32, i.max(j) as u32))
        });
        // Each pair once, in increasing (smaller, larger) index, whatever the cells at the build:
        // that is the order of [`Self::contacts`], and the order of the pair loop, of the bond
        // solve and of the encounter model's draws then does not depend on when the list was
        // built, so a run resumed from a checkpoint (whose list is built afresh) takes the
        // uninterrupted run's steps to the bit.
        neighbours.par_sort_unstable();
        self.neighbour_bond_forces.clear();
        self.neighbour_bond_forces.extend(self.neighbours.iter().map(|p| last_forces.get(p).copied().unwrap_or(NO_BOND)));
        self.built_at = positions.to_vec();
        self.rebuilds += 1;
    }

    /// The last step's bond forces by pair (N).
    fn bond_forces_by_pair(&self) -> rustc_hash::FxHashMap<(u32, u32), f64> {
        if let Some(restored) = &self.restored_bond_forces {
            return restored.clone();
        }
        self.neighbours.iter().zip(&self.neighbour_bond_forces).filter(|(_, f)| **f >= 0.0).map(|(&p, &f)| (p, f)).collect()
    }

    /// Implicit bond stage, after the free step is known: `steps` and `rotation_steps` are the
    /// particles' translational and rotational Langevin steps, `motion` the step's displacements
    /// and rotations and the end-of-step velocities, corrected here. Each bond gets the cohesive
    /// force, along the line of centres, that cancels the growth of its centre distance over the
    /// step (its relative normal separation), capped at its strength; every constraint the
    /// repulsion that keeps its pair from overlapping; and, with friction on, the tangential force
    /// at the contact point that stops its slip, capped at mu x load, and the rolling torque that
    /// stops its relative rolling, capped at mu_r R* x load (projected Gauss-Seidel: each
    /// constraint's accumulated forces kept in their bounds, the normal force warm-started from
    /// the last step, each island of constraints swept until it converges to [`BOND_TOLERANCE`]).
    /// The forces move the particles by their displacement per force, as
    /// [`super::RollingResistance::apply`] does for rotations. With both friction and rolling
    /// resistance on, clusters of sticking bonds start the sweeps moved rigidly, and `loads` (the
    /// force models' forces and torques) decide which bonds may yield
    /// (`bond_solve::weld_sticking_clusters`). An island whose sweeps do not converge gets its
    /// normal constraints solved together (`normal_projection`), so that no bond is left open.
    pub fn hold_bonds(
        &mut self,
        steps: &[LangevinStep],
        rotation_steps: &[LangevinStep],
        dt: f64,
        loads: (&[Vec3], &[Vec3]),
        motion: &mut StepMotion,
        rng: &mut dyn rand::Rng,
    ) {
        let (substepped, captured) = self.substep_flank_pairs(steps, dt, motion, rng);
        self.counts.substepped += substepped;
        self.counts.substep_captures += captured;
        // Watched pairs (all contacts taken here) that the free step would overlap get a guard.
        for &(k, d) in &self.watch {
            let (i, j) = self.neighbours[k as usize];
            let (iu, ju) = (i as usize, j as usize);
            let contact = self.radii[iu] + self.radii[ju];
            if (d + (motion.handed(ju) - motion.handed(iu)) * dt).norm() >= contact {
                continue;
            }
            let bond_gap = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)]
                .map_or(CONTACT_SEPARATION, |l| l.bond_gap);
            self.slot[k as usize] = (self.bonds.len() + self.guards.len()) as u32;
            self.guards.push(Bond::new((i, j), (self.radii[iu], self.radii[ju]), d, 0.0, bond_gap, (contact, f64::INFINITY)));
        }
        let releases = self.decide_encounters(motion, dt, (loads.0, steps), rng);
        // A solve that meets a release by moving a particle farther than the drift check allows
        // (a bond released between rigid, welded clusters: the sweeps converged to a 0.26 um
        // move in the crowded weak well, 25 Dec 2026) is solved again from its start with those
        // releases put off to a later step. Not with elastic-plastic rolling, whose state the
        // solve moves on.
        let retry = (!releases.is_empty() && self.rolling_bonds.is_none())
            .then(|| (motion.saved(), self.bonds.clone(), self.guards.clone(), self.wall_guards.clone(), self.solve_counts));
        self.solve(steps, rotation_steps, dt, loads, motion, rng);
        if let Some((start, bonds, guards, wall_guards, counts)) = retry
            && self.moves_too_far(motion, dt) {
            motion.restore(&start);
            (self.bonds, self.guards, self.wall_guards, self.solve_counts) = (bonds, guards, wall_guards, counts);
            for r in &releases {
                let bond = &mut self.bonds[r.bond];
                ((bond.min_length, bond.max_length), bond.sticks) = (r.lengths, r.sticks);
                if let Some(pair) = r.held {
                    self.held.remove(&pair);
                    self.counts.secondary_captures -= 1;
                }
            }
            self.counts.releases -= releases.len() as u64;
            self.solve_counts.releases_put_off += releases.len() as u64;
            self.solve(steps, rotation_steps, dt, loads, motion, rng);
        }
    }

    /// Whether the step's motion carries a particle farther than the drift check lets it
    /// ([`max_step_displacement`]).
    fn moves_too_far(&self, motion: &StepMotion, dt: f64) -> bool {
        (0..self.radii.len()).any(|i| motion.handed(i).norm() * dt > max_step_displacement(self.radii[i], self.displacement_noise[i]))
    }

    /// The step's constraints solved: sticking clusters welded, each island swept, the islands
    /// left unconverged projected, and the bond forces kept for the next step's warm start.
    fn solve(
        &mut self,
        steps: &[LangevinStep],
        rotation_steps: &[LangevinStep],
        dt: f64,
        loads: (&[Vec3], &[Vec3]),
        motion: &mut StepMotion,
        rng: &mut dyn rand::Rng,
    ) {
        let (mu, mu_r) = if self.solve_contact { (self.friction, self.rolling) } else { (0.0, 0.0) };
        let mut rolling_bonds = if self.solve_contact { self.rolling_bonds.take() } else { None };
        if let Some(r) = &mut rolling_bonds {
            let (laws, species, n_species) = (&self.laws, &self.species, self.n_species);
            r.assign(&mut self.bonds, |b| work_of_adhesion(laws[pair_index(species[b.i as usize] as usize, species[b.j as usize] as usize, n_species)].as_ref()?, b));
        }
        let weld = mu > 0.0 && (mu_r > 0.0 || rolling_bonds.is_some());
        // Each island of constraints (joined through shared particles) warm-started and swept to
        // its own convergence (`sweep_islands`).
        // A wall guard joins its particle's island.
        self.pairs.clear();
        self.pairs.par_extend(self.bonds.par_iter().chain(&self.guards).with_min_len(PAIRS_PER_TASK).map(|b| (b.i, b.j)));
        self.pairs.extend(self.wall_guards.iter().map(|w| (w.i, w.i)));
        // The islands (a serial union-find of the pairs) are found while the sticking clusters
        // are welded: the weld changes no constraint's pair.
        let n = self.radii.len();
        let (islands, pairs) = (&mut self.islands, &self.pairs);
        let (bonds, scratch) = (&mut self.bonds, &mut self.weld);
        let coefficients = (self.friction, self.rolling);
        join_if(
            weld && pairs.len() >= JOIN_PAIRS,
            || islands.group(n, pairs),
            || {
                if weld {
                    weld_sticking_clusters(bonds, n, coefficients, (steps, rotation_steps), dt, loads, motion, scratch);
                }
            },
        );
        if let Some(r) = &rolling_bonds {
            r.set_targets(&mut self.bonds, rotation_steps, mu_r > 0.0, rng);
        }
        // Islands share no constraint and no particle, so they are solved in parallel, each on
        // its own (the same result for any thread count): a bond's warm start moves only its
        // pair, so warm-starting island by island is warm-starting every bond in order.
        let outcomes: Vec<(usize, bool)> = {
            let islands = &self.islands;
            let constraints = (Disjoint::new(&mut self.bonds), Disjoint::new(&mut self.guards), Disjoint::new(&mut self.wall_guards));
            let shared = &*motion;
            (0..islands.len())
                .into_par_iter()
                .map(|island| {
                    // SAFETY: an island's constraints and particles are its own (`sweep_islands`).
                    let mut own = unsafe { shared.part() };
                    let members = islands.members(island);
                    for &c in members.iter().take_while(|&&c| (c as usize) < constraints.0.len()) {
                        // SAFETY: as above.
                        warm_start(unsafe { constraints.0.get(c as usize) }, weld, steps, dt, &mut own);
                    }
                    // SAFETY: as above.
                    unsafe { sweep_island(&constraints, members, (mu, mu_r), (steps, rotation_steps), dt, &mut own) }
                })
                .collect()
        };
        let (mut converged, mut most_sweeps) = (true, 0);
        self.projected.clear();
        self.projected.resize(self.bonds.len() + self.guards.len() + self.wall_guards.len(), false);
        for (island, &(sweeps, done)) in outcomes.iter().enumerate() {
            converged &= done;
            most_sweeps = most_sweeps.max(sweeps);
            if !done {
                for &c in self.islands.members(island) {
                    self.projected[c as usize] = true;
                }
            }
        }
        self.solve_counts.sweeps += most_sweeps as u64;
        self.solve_counts.steps_unconverged += u64::from(!converged);
        if !converged {
            // The normal constraints solved together (`normal_projection`): the sweeps pass a
            // correction one bond per sweep and leave the bonds of a large free-rolling
            // aggregate open by nanometres. What it cannot meet (constraints asking more than
            // they can give, as when a capture lands a third particle on a bonded pair) may
            // leave pairs overlapping, by tens of nm: sweeps of non-penetration alone, which
            // spheres can always meet, then push every constrained pair back out to contact,
            // and its bonds close over the next steps.
            let taken = &self.projected[..self.bonds.len() + self.guards.len()];
            let done = project_normals(Constraints { bonds: &self.bonds, guards: &self.guards, taken: Some(taken) }, steps, dt, motion, &mut self.projection);
            self.solve_counts.projection_iterations += done.cg as u64;
            self.solve_counts.projections_left_violated += u64::from(done.worst > PROJECTION_TOLERANCE);
            for _ in 0..MAX_BOND_SWEEPS {
                let mut deepest = 0.0f64;
                for b in self.bonds.iter_mut().chain(self.guards.iter_mut()) {
                    let (mobility, end, length) = end_of_step(b, steps, motion, dt);
                    if length == 0.0 || length >= b.min_length {
                        continue;
                    }
                    let delta = (length - b.min_length) / mobility;
                    b.force += delta;
                    deepest = deepest.max((b.min_length - length) / b.bond_gap);
                    pull(b, delta, &end, steps, dt, motion);
                }
                for w in &mut self.wall_guards {
                    let depth = w.radius - w.end_distance(motion, dt);
                    if depth > 0.0 {
                        deepest = deepest.max(depth / WALL_GAP);
                        w.hold_normal(steps, dt, motion);
                    }
                }
                if deepest <= BOND_TOLERANCE {
                    break;
                }
            }
        }
        let bonds = &self.bonds;
        self.neighbour_bond_forces.clear();
        self.neighbour_bond_forces.par_extend(
            self.slot.par_iter().with_min_len(PAIRS_PER_TASK).map(|&s| bonds.get(s as usize).map_or(NO_BOND, |b| b.force.max(0.0))),
        );
        if let Some(r) = &mut rolling_bonds {
            r.keep(&self.bonds);
        }
        if rolling_bonds.is_some() {
            self.rolling_bonds = rolling_bonds;
        }
    }
}

/// What the step's pair loop does with one listed pair ([`SurfaceForces::decide_pair`]).
#[derive(Debug, Clone, Copy)]
struct PairDecision {
    /// Watched: no guard, but the step's drift could close it (checked after the free step).
    watch: bool,
    /// In reach of its encounter zone's edge: `Some(whether inside it at the start)`.
    zone_watch: Option<bool>,
    action: PairAction,
}

#[derive(Debug, Clone, Copy)]
enum PairAction {
    Nothing,
    /// A bond of (min, max) end lengths, sticking or not; strength minus the law's force.
    Bond { lengths: (f64, f64), sticks: bool },
    /// A non-penetration guard if `guard`, and the law's force on j (N; none inside an
    /// encounter zone), after the step's limiter; `substepped` if the pair's step is walked again
    /// in substeps (`flank_substeps`: an unlimited force of a law with substeps).
    Force { guard: bool, on_j: Option<Vec3>, limited: Limited, substepped: bool },
}

/// A bond [`SurfaceForces::release_bonds`] released this step, and what it was before; `held`
/// when it was released into its zone's secondary minimum (the pair, smaller index first).
struct Released {
    bond: usize,
    lengths: (f64, f64),
    sticks: bool,
    held: Option<(u32, u32)>,
}

/// What [`SurfaceForces::decide_held`] did: per watched pair whether it was held (and so
/// decided), and the pairs released and those that crossed into the primary minimum.
struct HeldOutcome {
    decided: Vec<bool>,
    freed: Vec<(usize, usize)>,
    transferred: Vec<(usize, usize)>,
}

/// The step's lists that [`SurfaceForces::apply_decisions`] fills in list order.
struct AppliedLists {
    slot: Vec<u32>,
    watch: Vec<(u32, Vec3)>,
    zone_watch: Vec<(u32, Vec3, bool)>,
    flank: Vec<(u32, Vec3)>,
    /// Forces reduced by the capture limiter and by the repulsion limiter.
    counts: (u64, u64),
}

/// Whether the step's limiter reduced a pair's force.
#[derive(Debug, Clone, Copy)]
enum Limited {
    No,
    Capture,
    Repulsion,
}

/// The end distances a capture into the primary minimum lands a pair of contact distance
/// `contact` in (m): from contact to half the `law`'s bond gap beyond, where its bond forms.
fn capture_landing(contact: f64, law: &SpeciesPairLaw) -> (f64, f64) {
    (contact, contact + 0.5 * law.bond_gap)
}

/// The JKR work of adhesion of bond `b` under its pair's `law` (J/m^2), if the law is adhesive.
fn work_of_adhesion(law: &SpeciesPairLaw, b: &Bond) -> Option<f64> {
    match law.law.attraction {
        Some(Attraction::Adhesive(a)) => Some(a.work_of_adhesion(b.ri, b.rj)),
        _ => None,
    }
}

impl SurfaceForces {
    /// The encounter model on the free step (`crate::timestep::encounter`): each watched zone
    /// pair whose step ends inside its edge is captured with its zone's probability (a constraint
    /// lands it at half its bond gap, where it bonds next step), and otherwise, if it came from
    /// outside, reflected about the edge (a constraint sets its end distance to the mirror
    /// image). A free pair that started inside (placed there, or pushed there by its neighbours)
    /// is captured with the splitting probability of its gap, else put at the edge; one joined
    /// through bonds (two members of one aggregate) is drawn at the crossing probability and kept
    /// beyond its barrier's top, not pushed out, which would fight the bonds that hold it.
    fn decide_encounters(&mut self, motion: &StepMotion, dt: f64, (forces, steps): (&[Vec3], &[LangevinStep]), rng: &mut dyn rand::Rng) -> Vec<Released> {
        let releases = self.release_bonds(rng);
        let released: Vec<usize> = releases.iter().map(|r| r.bond).collect();
        let watch = std::mem::take(&mut self.zone_watch);
        // Pairs held in secondary minima first: each leaves, crosses into the primary minimum or
        // stays held.
        let held = self.decide_held(&watch, forces, steps, rng);
        // In reversible wells (bonds that hold at any load until released), particles already
        // joined by bonds (those held this step) are not captured by each other: the capture
        // would close a ring that their bonds, welded rigid, cannot bend to (a chain of five in a
        // 20 nm-wide well blew up this way: docs/benchmarks.md, "Many particles far from the
        // monomer limit"). Permanent bonds behind a barrier keep their ring closures: their
        // finite strength lets the solve yield. A particle whose bond is released this step is
        // not captured in the same step either: the release's distance and a capture's contact,
        // with the welded bonds around them, asked for more than one solve could meet. The same
        // holds for pairs held in secondary minima (held at any load until released).
        // Built at the first reversible-well pair of the step (barrier zones never need it),
        // with the captures decided before it.
        let mut linked: Option<(UnionFind, Vec<bool>)> = None;
        let mut captured: Vec<(usize, usize)> = held.transferred.clone();
        for (w, &(k, d, inside)) in watch.iter().enumerate() {
            if held.decided[w] || (self.slot[k as usize] as usize) < self.bonds.len() {
                continue; // held in a secondary minimum, or bonded this step: decided already
            }
            let (i, j) = self.neighbours[k as usize];
            let (iu, ju) = (i as usize, j as usize);
            let Some(law) = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)] else {
                continue;
            };
            let Some(gaps) = law.zone else { continue };
            let edge = gaps.edge;
            let contact = self.radii[iu] + self.radii[ju];
            let end = (d + (motion.handed(ju) - motion.handed(iu)) * dt).norm();
            // Every watched pair keeps clear of its barrier unless captured: a capture elsewhere
            // in the solve can drag a particle onto it. A bond forms inside the bond gap: only a
            // capture may make one.
            let beyond_barrier = contact + gaps.keep_clear;
            let keep_clear = |shortest: f64, this: &mut Self| {
                if let Some(guard) = this.guard_of(k) {
                    guard.min_length = guard.min_length.max(shortest);
                    guard.sticks = false;
                    return;
                }
                let mut guard = Bond::new((i, j), (this.radii[iu], this.radii[ju]), d, 0.0, law.bond_gap, (shortest, f64::INFINITY));
                guard.sticks = false; // no friction between surfaces apart
                this.slot[k as usize] = (this.bonds.len() + this.guards.len()) as u32;
                this.guards.push(guard);
            };
            // Found inside while joined through bonds (two members of one aggregate), a pair is
            // treated as before: drawn at the crossing probability while its step ends inside, and
            // kept beyond its barrier, not pushed to the edge, which would fight the bonds.
            let joined = inside && {
                let (sets, _) = linked.get_or_insert_with(|| self.bonded_sets(&released, &held.freed, &captured));
                sets.find(iu) == sets.find(ju)
            };
            let free_inside = inside && !joined;
            if end >= contact + edge && !free_inside {
                keep_clear(beyond_barrier, self);
                continue;
            }
            let Some(zone) = self.zone_of(&law, iu, ju) else { continue };
            if zone.release_probability > 0.0 || zone.secondary.is_some() {
                let (sets, busy) = linked.get_or_insert_with(|| self.bonded_sets(&released, &held.freed, &captured));
                if busy[iu] || busy[ju] || sets.find(iu) == sets.find(ju) {
                    let shortest = if zone.secondary.is_some() { beyond_barrier } else { contact + law.bond_gap * (1.0 + INSIDE_MARGIN) };
                    keep_clear(shortest, self);
                    continue;
                }
            }
            // From outside, the crossing's probability; found inside and free (a random start, a
            // push by a third particle), the chance to be captured before leaving from where it
            // is, decided once: if not captured it is put at the edge. With a secondary minimum
            // held as a state, a crossing enters that minimum, and a pair found inside goes to
            // either minimum by its splitting probabilities.
            let motion_of = |this: &Self| pair_motion(&law, (this.radii[iu], this.radii[ju]), (this.displacement_noise[iu], this.displacement_noise[ju]), this.encounter);
            let start = d.norm() - contact;
            let (p, p_secondary) = match zone.secondary {
                None if free_inside => (capture_from_inside(&law.law, &motion_of(self), &zone, gaps.barrier, start).unwrap_or(zone.capture_probability), 0.0),
                None => (zone.capture_probability, 0.0),
                Some(s) if free_inside => fate_from_inside(&law.law, &motion_of(self), &zone, gaps.barrier, start).map_or((0.0, s.capture_probability), |f| (f.primary, f.secondary)),
                Some(s) => (0.0, s.capture_probability),
            };
            if inside {
                self.counts.inside += 1;
                self.counts.inside_expected_captures += p;
            } else {
                self.counts.approaches += 1;
                self.counts.expected_captures += p;
            }
            if !inside {
                self.counts.secondary_expected_captures += p_secondary;
            }
            let u = rand::RngExt::random::<f64>(rng);
            if u < p {
                self.counts.captures += 1;
                self.counts.inside_captures += u64::from(inside);
                match linked.as_mut() {
                    Some((sets, _)) => _ = sets.union(iu, ju),
                    None => captured.push((iu, ju)),
                }
                self.constrain(k, d, capture_landing(contact, &law));
            } else if let Some(s) = zone.secondary.filter(|_| u < p + p_secondary) {
                self.counts.secondary_captures += 1;
                if let Some((sets, _)) = linked.as_mut() {
                    sets.union(iu, ju);
                }
                self.held.insert((i.min(j), i.max(j)));
                self.constrain(k, d, (contact + s.hold_gaps_m.0, contact + s.hold_gaps_m.1));
            } else if free_inside {
                keep_clear(contact + edge, self);
            } else if joined {
                keep_clear(beyond_barrier, self);
            } else {
                // From outside: the mirror image about the edge.
                self.counts.escapes += 1;
                keep_clear(2.0 * (contact + edge) - end, self);
            }
        }
        // Released into their secondary minima: held from the next step (decided there).
        self.held.extend(releases.iter().filter_map(|r| r.held));
        self.counts.secondary_held = self.held.len() as u64;
        self.zone_watch = watch;
        releases
    }

    /// A constraint of listed pair `k` (start offset `d`) that sets its end distance within
    /// `lengths` at any load and without friction: a capture, a pair held in a secondary minimum
    /// or one released from it. It takes the pair's slot, replacing its guard if it has one. Its
    /// solve's tolerance is a fraction of the gap it sets (of the bond gap for a capture): a hold
    /// in a secondary minimum at 15 nm need not be met to the 19 fm of a 0.19 nm bond gap.
    fn constrain(&mut self, k: u32, d: Vec3, lengths: (f64, f64)) {
        let (i, j) = self.neighbours[k as usize];
        let (iu, ju) = (i as usize, j as usize);
        let bond_gap = self.law(self.species[iu], self.species[ju]).map_or(CONTACT_SEPARATION, |l| l.bond_gap);
        let scale = bond_gap.max(lengths.0 - self.radii[iu] - self.radii[ju]);
        let mut c = Bond::new((i, j), (self.radii[iu], self.radii[ju]), d, f64::INFINITY, scale, lengths);
        c.sticks = false;
        match self.guard_of(k) {
            Some(guard) => *guard = c,
            None => {
                self.slot[k as usize] = (self.bonds.len() + self.guards.len()) as u32;
                self.guards.push(c);
            }
        }
    }

    /// The non-penetration guard that listed pair `k` already has this step (from the pair loop,
    /// or as a watched pair the free step would overlap), if any. A constraint the encounter
    /// model sets on that pair replaces it or narrows it: the projection solves one row per pair
    /// (`normal_projection`), so a second constraint on the pair would go unmet. The encounter
    /// model's ranges all lie within the guard's (contact and beyond).
    fn guard_of(&mut self, k: u32) -> Option<&mut Bond> {
        let g = (self.slot[k as usize] as usize).checked_sub(self.bonds.len())?;
        self.guards.get_mut(g)
    }

    /// The pairs held in secondary minima, among the watched `watch`: each leaves through its
    /// zone's edge with the release probability (put beyond it at a distance drawn by
    /// [`release_distance`], as a reversible well's bond is), crosses the barrier into the
    /// primary minimum with the transfer probability (landed at half its bond gap, as a capture
    /// is), or stays held within the well's width (`timestep::encounter`, "Secondary minima"). A
    /// steady load pulling the pair apart (`forces`: the force models' forces on the particles,
    /// without the Brownian part; `steps` their Langevin steps) speeds the release by the tilted
    /// well's passage time ([`LoadedRelease`]), and beyond the well's steepest attraction pulls
    /// it off: it leaves through the edge as a released pair does. The load is what the two
    /// particles' own forces do to their separation: a pull carried to them through the bonds of
    /// the aggregates they are in is not counted. A held pair no longer watched (its zone gone,
    /// or pushed out by the solve) is no longer held.
    fn decide_held(&mut self, watch: &[(u32, Vec3, bool)], forces: &[Vec3], steps: &[LangevinStep], rng: &mut dyn rand::Rng) -> HeldOutcome {
        let mut out = HeldOutcome { decided: vec![false; watch.len()], freed: Vec::new(), transferred: Vec::new() };
        if self.held.is_empty() {
            return out;
        }
        let mut still = rustc_hash::FxHashSet::default();
        for (w, &(k, d, _)) in watch.iter().enumerate() {
            let (i, j) = self.neighbours[k as usize];
            let key = (i.min(j), i.max(j));
            if !self.held.contains(&key) {
                continue;
            }
            let (iu, ju) = (i as usize, j as usize);
            let Some(law) = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)] else {
                continue;
            };
            let Some((zone, s)) = self.zone_of(&law, iu, ju).and_then(|z| z.secondary.map(|s| (z, s))) else { continue };
            out.decided[w] = true;
            let contact = self.radii[iu] + self.radii[ju];
            let u = rand::RngExt::random::<f64>(rng);
            // The force that holds the pair's separation against the two particles' deterministic
            // drifts along their line of centres: the load pulling them apart (N).
            let n = d.normalize();
            let (mi, mj) = (steps[iu].displacement_per_force(), steps[ju].displacement_per_force());
            let load = (mj * forces[ju].dot(&n) - mi * forces[iu].dot(&n)) / (mi + mj);
            // A pulling load speeds the release (`LoadedRelease`); beyond the pull-off it is sure.
            // One too small to change the rate by 1 % (the tilt's work across the well's outer
            // flank under 0.01 kT) is left out, and its table not computed.
            let kt = crate::constants::BOLTZMANN * self.encounter.temperature;
            let (release, pulled_off) = if load * (zone.edge_gap_m - s.gap_m) > 0.01 * kt {
                match self.loaded_release(&law, iu, ju, &zone, &s).ln_speedup(load) {
                    Some(x) => ((s.ln_release_probability + x).exp().min(1.0), false),
                    None => (1.0, true),
                }
            } else {
                (s.release_probability, false)
            };
            let lengths = if pulled_off || u < release {
                self.counts.secondary_releases += 1;
                self.counts.secondary_pull_offs += u64::from(pulled_off);
                out.freed.push((iu, ju));
                let sigma = self.displacement_noise[iu].hypot(self.displacement_noise[ju]);
                let length = release_distance(contact + zone.edge_gap_m, sigma, self.encounter.planar, rng);
                (length, length)
            } else if u < release + s.transfer_probability {
                self.counts.secondary_transfers += 1;
                self.counts.captures += 1;
                out.transferred.push((iu, ju));
                capture_landing(contact, &law)
            } else {
                still.insert(key);
                (contact + s.hold_gaps_m.0, contact + s.hold_gaps_m.1)
            };
            self.constrain(k, d, lengths);
        }
        self.held = still;
        out
    }

    /// How a load speeds the release of pair (`i`, `j`) from the secondary minimum `s` of its
    /// `zone` under `law`, from the cache (the first pair of its bin of radii) or computed into it.
    fn loaded_release(&mut self, law: &SpeciesPairLaw, i: usize, j: usize, zone: &EncounterZone, s: &SecondaryZone) -> LoadedRelease {
        let (ri, rj) = (self.radii[i].min(self.radii[j]), self.radii[i].max(self.radii[j]));
        let noise = (self.displacement_noise[i], self.displacement_noise[j]);
        let settings = self.encounter;
        let bin = |r: f64| (r.ln() / LOADED_RELEASE_BIN).round() as i64;
        *self.loaded_releases.entry((bin(ri), bin(rj))).or_insert_with(|| {
            let m = pair_motion(law, (ri, rj), noise, settings);
            let barrier = law.zone.map_or(law.bond_gap, |g| g.barrier);
            LoadedRelease::new(&law.law, &m, barrier, s, zone.edge_gap_m)
        })
    }

    /// The particles joined by this step's bonds (less the `released` ones), by the pairs held
    /// in secondary minima and by the `captured` pairs, and those in a released bond or a pair
    /// `freed` from a secondary minimum (`decide_encounters`).
    fn bonded_sets(&self, released: &[usize], freed: &[(usize, usize)], captured: &[(usize, usize)]) -> (UnionFind, Vec<bool>) {
        let mut sets = UnionFind::new(self.radii.len());
        let mut busy = vec![false; self.radii.len()];
        for (b, bond) in self.bonds.iter().enumerate() {
            if released.contains(&b) {
                (busy[bond.i as usize], busy[bond.j as usize]) = (true, true);
            } else {
                sets.union(bond.i as usize, bond.j as usize);
            }
        }
        for &(i, j) in freed {
            (busy[i], busy[j]) = (true, true);
        }
        for &(i, j) in &self.held {
            sets.union(i as usize, j as usize);
        }
        for &(i, j) in captured {
            sets.union(i, j);
        }
        (sets, busy)
    }

    /// Releases bonds of reversible wells (zones whose release probability is above 0; their
    /// bonds hold at any load meanwhile): each leaves with its zone's probability this step, its
    /// constraint then setting the end distance beyond the edge at a distance drawn by
    /// [`crate::timestep::encounter::release_distance`] (module doc there), or, in a zone with a
    /// secondary minimum, within that minimum's width, where the pair is then held
    /// (`decide_encounters` adds it to the held pairs). Returns the bonds released, with what
    /// they were.
    fn release_bonds(&mut self, rng: &mut dyn rand::Rng) -> Vec<Released> {
        let mut released = Vec::new();
        for b in 0..self.bonds.len() {
            let (i, j) = (self.bonds[b].i as usize, self.bonds[b].j as usize);
            if self.bonds[b].strength.is_finite() {
                continue; // not a reversible well's bond
            }
            let Some(law) = self.laws[pair_index(self.species[i] as usize, self.species[j] as usize, self.n_species)] else {
                continue;
            };
            let Some(zone) = self.zone_of(&law, i, j).filter(|z| z.release_probability > 0.0) else { continue };
            let p = zone.release_probability;
            self.counts.expected_releases += p;
            if rand::RngExt::random::<f64>(rng) >= p {
                continue;
            }
            self.counts.releases += 1;
            let contact = self.radii[i] + self.radii[j];
            let (lengths, held) = match zone.secondary {
                Some(s) => {
                    self.counts.secondary_captures += 1;
                    ((contact + s.hold_gaps_m.0, contact + s.hold_gaps_m.1), Some((i.min(j) as u32, i.max(j) as u32)))
                }
                None => {
                    let sigma = self.displacement_noise[i].hypot(self.displacement_noise[j]);
                    let length = release_distance(contact + zone.edge_gap_m, sigma, self.encounter.planar, rng);
                    ((length, length), None)
                }
            };
            let bond = &mut self.bonds[b];
            released.push(Released { bond: b, lengths: (bond.min_length, bond.max_length), sticks: bond.sticks, held });
            (bond.min_length, bond.max_length, bond.sticks) = (lengths.0, lengths.1, false);
        }
        released
    }
}

impl ForceModel for SurfaceForces {
    fn name(&self) -> &'static str {
        "surface_forces"
    }

    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        if self.needs_rebuild(ctx.positions, ctx.sim_box) {
            self.rebuild(ctx);
        }
        self.bonds.clear();
        self.guards.clear();
        self.wall_guards.clear();
        // Every wall a particle's step may reach: the most the drift check lets it move.
        let (radii, noise) = (&self.radii, &self.displacement_noise);
        let reach = |k: usize| max_step_displacement(radii[k], noise[k]);
        if let Some(walls) = &self.walls {
            walls.guards(ctx.positions, radii, reach, &mut self.wall_guards);
        }
        if let Some(container) = &self.container {
            container.guards(ctx.positions, radii, reach, &mut self.wall_guards);
        }
        self.watch.clear();
        self.zone_watch.clear();
        self.flank.clear();
        self.slot.clear();
        self.slot.resize(self.neighbours.len(), u32::MAX);
        self.evaluate_pairs(ctx);
        // Each pair's decision from the start of the step, in parallel and in list order.
        // (Into the reused slot per listed pair: no list of pieces to join.)
        let mut decisions = std::mem::take(&mut self.decisions);
        {
            let this = &*self;
            (0..this.neighbours.len())
                .into_par_iter()
                .with_min_len(PAIRS_PER_TASK)
                .map(|k| this.decide_pair(k, ctx.props).map(|d| (k as u32, d)))
                .collect_into_vec(&mut decisions);
        }
        // Then applied: the bonds and guards built in parallel (in list order), while one
        // thread walks the decisions in list order for what must be serial (each particle's
        // forces added in list order, the watch lists, the counts, the slots).
        let (mut bonds, mut guards) = (std::mem::take(&mut self.bonds), std::mem::take(&mut self.guards));
        let mut lists = AppliedLists {
            slot: std::mem::take(&mut self.slot),
            watch: std::mem::take(&mut self.watch),
            zone_watch: std::mem::take(&mut self.zone_watch),
            flank: std::mem::take(&mut self.flank),
            counts: (0, 0),
        };
        {
            let this = &*self;
            let props = ctx.props;
            join_if(
                decisions.len() >= JOIN_PAIRS,
                || {
                    let is_bond = |d: &Option<(u32, PairDecision)>| d.is_some_and(|(_, d)| matches!(d.action, PairAction::Bond { .. }));
                    let is_guard = |d: &Option<(u32, PairDecision)>| d.is_some_and(|(_, d)| matches!(d.action, PairAction::Force { guard: true, .. }));
                    par_filter_map_into(&decisions, &mut bonds, is_bond, |d| d.and_then(|(k, d)| this.new_bond(k as usize, &d, props)));
                    par_filter_map_into(&decisions, &mut guards, is_guard, |d| d.and_then(|(k, d)| this.new_guard(k as usize, &d, props)));
                },
                || this.apply_decisions(&decisions, forces, &mut lists),
            );
        }
        let AppliedLists { slot, watch, zone_watch, flank, counts } = lists;
        (self.slot, self.watch, self.zone_watch, self.flank) = (slot, watch, zone_watch, flank);
        self.counts.capture_limited += counts.0;
        self.counts.repulsion_limited += counts.1;
        // A reversible well's bond leaves only when the encounter model releases it
        // (`release_bonds`): a strength would let the noise break it at a rate set by dt.
        if self.laws.iter().flatten().any(|l| l.zone.is_some()) {
            for b in &mut bonds {
                let (iu, ju) = (b.i as usize, b.j as usize);
                let law = *self.law(self.species[iu], self.species[ju]).expect("a bond has a law");
                if self.zone_of(&law, iu, ju).is_some_and(|z| z.release_probability > 0.0) {
                    b.strength = f64::INFINITY;
                }
            }
        }
        (self.bonds, self.guards, self.decisions) = (bonds, guards, decisions);
    }
}

/// The bonds of the last step with their normal force (N), one value per pair: which bonds
/// stick and their warm start.
impl HasPairHistory for SurfaceForces {
    fn history_name(&self) -> &'static str {
        BOND_HISTORY
    }

    fn history_width(&self) -> usize {
        // With elastic-plastic rolling, also each bond's elastic angle (rad, x y z).
        if self.rolling_bonds.is_some() { 4 } else { 1 }
    }

    fn pair_history(&self) -> PairHistory {
        let angle = |i: u32, j: u32| self.rolling_bonds.as_ref().map(|r| r.angles.get(&(i, j)).copied().unwrap_or_else(Vec3::zeros));
        let record = |i: u32, j: u32, f: f64| match angle(i, j) {
            Some(u) => vec![f, u.x, u.y, u.z],
            None => vec![f],
        };
        let mut records: Vec<(u32, u32, Vec<f64>)> = self.bond_forces_by_pair().into_iter().map(|((i, j), f)| (i, j, record(i, j, f))).collect();
        // Pairs held in secondary minima, marked by their value (no bond force is negative).
        records.extend(self.held.iter().map(|&(i, j)| (i, j, vec![HELD_RECORD; self.history_width()])));
        records.sort_by_key(|r| (r.0, r.1));
        PairHistory { name: self.history_name().to_string(), width: self.history_width(), records }
    }

    fn set_pair_history(&mut self, history: &PairHistory) {
        let (held, bonds): (Vec<_>, Vec<_>) = history.records.iter().partition(|(_, _, v)| v[0] == HELD_RECORD);
        self.held = held.iter().map(|(i, j, _)| (*i.min(j), *i.max(j))).collect();
        // Keyed as the list orders its pairs (a checkpoint written before it did may hold either).
        self.restored_bond_forces = Some(bonds.iter().map(|(i, j, f)| ((*i.min(j), *i.max(j)), f[0])).collect());
        self.forget_neighbours();
        if let Some(r) = &mut self.rolling_bonds {
            r.angles = bonds.iter().filter(|(_, _, v)| v.len() == 4).map(|(i, j, v)| ((*i, *j), Vec3::new(v[1], v[2], v[3]))).collect();
        }
    }
}

/// Width in ln r of the bins of radii that share a [`LoadedRelease`] table: a polydisperse
/// scene has a pair of radii of its own for nearly every held pair (the cylindrical vessel's
/// lognormal cells: about 35 000 entries in a run), and each table is 17 passage quadratures,
/// so tables per pair of radii would grow with the run. The speed-up varies with the radii about
/// as the well's depth does, so 2 % in radius changes its ln by about 2 %.
const LOADED_RELEASE_BIN: f64 = 0.02;

/// Name of the surface forces' [`PairHistory`].
pub const BOND_HISTORY: &str = "surface_forces.bonds";

/// The value of a [`PairHistory`] record of a pair held in a secondary minimum.
const HELD_RECORD: f64 = -2.0;

/// Projected Gauss-Seidel sweeps over one island's constraints (`members`: indices into the
/// bonds, then the guards, then the wall guards), each correcting its normal force and, on a sticking bond with
/// friction or rolling resistance, its tangential ones, until no correction moves its pair by
/// more than [`BOND_TOLERANCE`] x its bond gap, the sweeps stall ([`STALLED_SWEEPS`]) or
/// [`MAX_BOND_SWEEPS`] are done. Returns the sweeps made and whether they converged.
///
/// # Safety
/// Nothing else reaches the constraints `members` (indices into bonds, guards and walls in
/// turn) or their particles while it runs.
unsafe fn sweep_island(
    (bonds, guards, walls): &(Disjoint<Bond>, Disjoint<Bond>, Disjoint<WallGuard>),
    members: &[u32],
    (mu, mu_r): (f64, f64),
    (steps, rotation_steps): (&[LangevinStep], &[LangevinStep]),
    dt: f64,
    motion: &mut StepMotion,
) -> (usize, bool) {
    let (n_bonds, n_pairs) = (bonds.len(), bonds.len() + guards.len());
    let (mut best, mut stalled) = (f64::INFINITY, 0);
    for sweep in 1..=MAX_BOND_SWEEPS {
        let mut largest = 0.0f64;
        for &c in members {
            let c = c as usize;
            if c >= n_pairs {
                // SAFETY: the caller's.
                let w = unsafe { walls.get(c - n_pairs) };
                largest = largest.max(w.hold_normal(steps, dt, motion)).max(w.hold_friction(mu, steps, rotation_steps, dt, motion));
                continue;
            }
            // SAFETY: the caller's.
            let b = unsafe { if c < n_bonds { bonds.get(c) } else { guards.get(c - n_bonds) } };
            let (mobility, end, length) = end_of_step(b, steps, motion, dt);
            if length == 0.0 {
                continue;
            }
            let total = b.force_for(length + b.force * mobility, mobility);
            let delta = total - b.force;
            if delta != 0.0 {
                b.force = total;
                largest = largest.max(delta.abs() * mobility / b.bond_gap);
                pull(b, delta, &end, steps, dt, motion);
            }
            if b.sticks && (mu > 0.0 || mu_r > 0.0 || b.elastic.is_some()) {
                largest = largest.max(hold_tangential(b, mu, mu_r, steps, rotation_steps, dt, motion));
            }
        }
        if largest <= BOND_TOLERANCE {
            return (sweep, true);
        }
        // A solve that stopped improving will not converge: stop it (see STALLED_SWEEPS).
        if largest < STALL_RATIO * best {
            (best, stalled) = (largest, 0);
        } else {
            stalled += 1;
            if stalled == STALLED_SWEEPS {
                return (sweep, false);
            }
        }
    }
    (MAX_BOND_SWEEPS, false)
}

/// Warm start of bond `b`: last step's force, if it persists (a welded bond, `weld` and sticking,
/// has its own), pulled along its end-of-step line of centres.
fn warm_start(b: &mut Bond, weld: bool, steps: &[LangevinStep], dt: f64, motion: &mut StepMotion) {
    if (weld && b.sticks) || b.last_force < 0.0 {
        return;
    }
    let last = b.last_force;
    let end = b.offset + (motion.handed(b.j as usize) - motion.handed(b.i as usize)) * dt;
    if end.norm() == 0.0 {
        return;
    }
    b.force = last.min(b.strength);
    pull(b, b.force, &end, steps, dt, motion);
}

/// Adds the cohesive force `delta` (N; negative pushes) of bond `b` along its end-of-step line of
/// centres `end`, on i and its opposite on j: it shortens the centre distance by delta (ai + aj).
fn pull(b: &Bond, delta: f64, end: &Vec3, steps: &[LangevinStep], dt: f64, motion: &mut StepMotion) {
    let (i, j) = (b.i as usize, b.j as usize);
    let f = end * (delta / end.norm());
    motion.push(i, f, &steps[i], dt);
    motion.push(j, -f, &steps[j], dt);
}

/// A constrained pair's mobility along its line (the sum of the two particles' displacement per
/// force, m/N), its end-of-step offset and centre distance. Exact, so tangential motion (noise,
/// sliding) cannot open a bond at second order.
fn end_of_step(b: &Bond, steps: &[LangevinStep], motion: &StepMotion, dt: f64) -> (f64, Vec3, f64) {
    let (i, j) = (b.i as usize, b.j as usize);
    let mobility = steps[i].displacement_per_force() + steps[j].displacement_per_force();
    let end = b.offset + (motion.handed(j) - motion.handed(i)) * dt;
    (mobility, end, end.norm())
}
