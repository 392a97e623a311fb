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
//! Both regimes apply forces as equal and opposite pairs: total momentum is conserved to round-off.
//!
//! **Contact mechanics of bonds.** With the constraint contact, the bond solve also gives each
//! bond and guard Coulomb friction and rolling and twisting resistance on its load (compression
//! plus, for a bond, its strength). A bond closes to contact in the steps it forms and then
//! sticks: it holds its length, and clusters of sticking bonds start the solve moved rigidly
//! ([`SurfaceForces::weld_sticking_clusters`]); a bond yields (breaks, slides, rolls) only to the
//! deterministic part of its load. When every pair of the scene attracts, this engine takes all
//! particle contacts ([`SurfaceForces::take_all_contacts`]) and Rapier sees no particle pair.

use super::dlvo::DlvoPair;
use super::pair::PairLaw;
use super::vdw::CONTACT_SEPARATION;
use super::{ForceContext, ForceModel};
use crate::engine::langevin::LangevinStep;
use crate::engine::particle::ParticleProps;
use crate::analysis::cell_grid::CellGrid;
use crate::scene::interactions::{ResolvedInteractions, pair_index};
use crate::snapshot::{Contact, SimBox, Vec3};

/// Most projected Gauss-Seidel sweeps over the bonds and guards per step. One sweep is exact for
/// an isolated pair; a particle with several constraints needs them solved together. Sweeps stop
/// when no correction in a sweep moves its pair by more than [`BOND_TOLERANCE`] x its bond gap,
/// or when they stall ([`STALLED_SWEEPS`]). Sticking clusters start at their rigid step, so a
/// sweep or two usually does (the flocculation example: 2.9 sweeps a step on average, 2.8 % of
/// steps stopped here); without that start compact planar clusters took the full 60 every step.
/// What a capped solve leaves is taken back next step (overlap pushed out).
const MAX_BOND_SWEEPS: usize = 60;

/// A bond sticks (friction and rolling resistance act on it) once its gap is below this
/// fraction of its bond gap: 40 pm for h_c = 4 nm, a hundred times what a converged solve leaves.
const STICKING_GAP: f64 = 1e-2;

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
/// radius beyond its noise ([`crate::engine::world::MAX_DRIFT_FRACTION`]).
const WATCH_DRIFT_FRACTION: f64 = 0.5;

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
}

/// A pair constraint found at the start of the step, solved on the free step: particles, centre
/// offset from i to j (minimum image, m), and the range its end-of-step centre distance must
/// stay in. A bond keeps the distance from growing (`max_length` = the start distance) with a
/// cohesive force up to `strength`; every constraint keeps it from falling below `min_length`
/// (contact) with whatever repulsion that takes.
#[derive(Debug, Clone, Copy)]
struct Bond {
    i: u32,
    j: u32,
    /// Radii of i and j (m): lever arms of the friction force and the rolling torque.
    ri: f64,
    rj: f64,
    offset: Vec3,
    /// Largest cohesive force (N): the bond strength, 0 for a non-penetration guard.
    strength: f64,
    /// Force accumulated over the sweeps (N): cohesive positive, repulsive negative, <= strength.
    force: f64,
    /// Bond gap of the pair's law (m): the scale of the convergence test.
    bond_gap: f64,
    /// Shortest allowed end distance (m): r_i + r_j, so an overlap left by an unconverged solve
    /// is pushed out by the next step (the pair is out of Rapier's solver, which would do it).
    min_length: f64,
    /// Longest allowed end distance (m): for a bond contact plus half the start gap (or, with an
    /// explicit contact force, the start distance); infinite for a guard.
    max_length: f64,
    /// Friction force on j at the contact point, accumulated over the sweeps (N; -it on i).
    friction: Vec3,
    /// Rolling-resistance torque on i, accumulated over the sweeps (N m; -it on j).
    rolling: Vec3,
    /// Twisting-resistance torque on i about the line of centres (N m; -it on j).
    twist: f64,
    /// Whether friction and rolling resistance act on it (all but a bond still closing to contact).
    sticks: bool,
    /// Whether it holds at any load this step: its deterministic load is within its caps
    /// (see [`SurfaceForces::weld_sticking_clusters`]).
    held: bool,
}

impl Bond {
    /// The constraint's force for a free end distance `free` (its own force removed) and the
    /// pair's relative displacement per force `mobility`: cohesion (capped at the strength)
    /// when the pair would end beyond `max_length`, repulsion when it would end inside
    /// `min_length`, none between. Exact for an isolated pair.
    fn new(pair: (u32, u32), radii: (f64, f64), offset: Vec3, strength: f64, bond_gap: f64, lengths: (f64, f64)) -> Bond {
        let ((i, j), (ri, rj), (min_length, max_length)) = (pair, radii, lengths);
        let (friction, rolling, force) = (Vec3::zeros(), Vec3::zeros(), 0.0);
        Bond { i, j, ri, rj, offset, strength, force, bond_gap, min_length, max_length, friction, rolling, twist: 0.0, sticks: true, held: false }
    }

    /// The normal load the contact carries (N), which caps its friction and rolling torque: the
    /// compression, plus for a bond its strength (the pull-off force). An adhesive contact at
    /// zero external load is pressed together by its own adhesion: JKR's zero-load contact
    /// carries a Hertz force of 4 F_c against an adhesive 4 F_c; the load counted here, F_c plus
    /// the compression, falls to zero as a tensile load reaches pull-off.
    fn load(&self) -> f64 {
        (self.strength - self.force).max(0.0)
    }

    fn force_for(&self, free: f64, mobility: f64) -> f64 {
        if free > self.max_length {
            ((free - self.max_length) / mobility).min(if self.held { f64::INFINITY } else { self.strength })
        } else if free < self.min_length {
            (free - self.min_length) / mobility
        } else {
            0.0
        }
    }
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
    /// Listed pairs without a constraint that could still overlap by the end of the step
    /// (own contacts only): neighbour index and start offset.
    watch: Vec<(u32, Vec3)>,
    /// Each bond's force at the end of the last step (N), for the warm start.
    last_bond_forces: std::collections::HashMap<(u32, u32), f64>,
    species: Vec<u32>,
    /// Steps whose bond solve stopped at [`MAX_BOND_SWEEPS`] before converging.
    capped_solves: u64,
    /// Sweeps of the bond solve so far.
    sweeps: u64,
    rebuilds: u64,
    capture_limited: u64,
    repulsion_limited: u64,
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
    ) -> Option<Self> {
        let laws: Vec<Option<SpeciesPairLaw>> = interactions
            .pairs
            .iter()
            .map(|p| {
                let cutoff_gap = p.cutoff_gap_m?;
                p.law.is_active().then(|| SpeciesPairLaw {
                    law: p.law,
                    cutoff_gap,
                    bond_gap: p.law.attraction.and_then(|a| a.jkr_cutoff_gap()).unwrap_or(CONTACT_SEPARATION),
                    repulsion_range: p.law.double_layer.map_or(f64::INFINITY, |e| e.debye_length()),
                })
            })
            .collect();
        if laws.iter().all(Option::is_none) {
            return None;
        }
        let r_max = props.iter().map(|p| p.radius).fold(0.0, f64::max);
        let present: Vec<bool> = (0..n_species).map(|s| props.iter().any(|p| p.species == s as u32)).collect();
        let mut max_cut: f64 = 0.0;
        for a in 0..n_species {
            for b in a..n_species {
                if present[a] && present[b] {
                    if let Some(l) = &laws[pair_index(a, b, n_species)] {
                        max_cut = max_cut.max(l.cutoff_gap);
                    }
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
            capped_solves: 0,
            sweeps: 0,
            slot: Vec::new(),
            watch: Vec::new(),
            last_bond_forces: std::collections::HashMap::new(),
            rebuilds: 0,
            capture_limited: 0,
            repulsion_limited: 0,
        })
    }

    /// Leaves contact to an explicit contact force: bonds then only hold against separation, and
    /// no non-penetration guard is set (the spring-dashpot model needs its overlap).
    pub fn leave_contact_to_forces(&mut self) {
        self.solve_contact = false;
    }

    /// Coulomb friction `mu` and rolling resistance `mu_r` ([`super::RollingResistance`]) on the
    /// bonds and guards: solved in the same sweeps as their normal constraint, on the load each
    /// carries ([`Bond::load`]). Off (0, 0) until set; not used when contact is left to forces.
    pub fn set_contact_friction(&mut self, mu: f64, mu_r: f64) {
        (self.friction, self.rolling) = (mu, mu_r);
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

    /// Whether this engine takes every particle contact.
    pub fn owns_contacts(&self) -> bool {
        self.owns_contacts
    }

    /// Appends the listed pairs touching at `positions` (gap at most the pair's bond gap), each
    /// with the load its constraint carried in the last step (0 for a pair without one).
    pub fn contacts(&self, positions: &[Vec3], sim_box: &SimBox, out: &mut Vec<Contact>) {
        for (k, &(i, j)) in self.neighbours.iter().enumerate() {
            let (iu, ju) = (i as usize, j as usize);
            let gap = sim_box.minimum_image(&positions[iu], &positions[ju]).norm() - self.radii[iu] - self.radii[ju];
            let bond_gap = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)]
                .map_or(0.0, |l| l.bond_gap);
            if gap > bond_gap {
                continue;
            }
            let normal_force = self.constraint(k).map_or(0.0, Bond::load);
            out.push(Contact { i: i.min(j), j: i.max(j), gap, normal_force });
        }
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

    /// Neighbour-list builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Pair-steps in which the capture limiter reduced an attraction (the step did not resolve
    /// that pair's approach; it landed in the bond zone instead).
    pub fn capture_limited_pairs(&self) -> u64 {
        self.capture_limited
    }

    /// Steps whose bond solve stopped at its sweep cap before converging (what it left is taken
    /// back over the next steps; see [`MAX_BOND_SWEEPS`]).
    pub fn capped_solves(&self) -> u64 {
        self.capped_solves
    }

    /// Sweeps of the bond solve so far (over all steps).
    pub fn sweeps(&self) -> u64 {
        self.sweeps
    }

    /// Pair-steps in which a repulsion was reduced to one Debye length of drift.
    pub fn repulsion_limited_pairs(&self) -> u64 {
        self.repulsion_limited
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
        positions.iter().zip(&self.built_at).any(|(p, q)| sim_box.minimum_image(q, p).norm_squared() > limit2)
    }

    fn rebuild(&mut self, ctx: &ForceContext) {
        self.neighbours.clear();
        let (props, positions, skin) = (ctx.props, ctx.positions, self.skin);
        let (laws, n_species) = (&self.laws, self.n_species);
        let neighbours = &mut self.neighbours;
        let search = self.max_reach + skin;
        let grid = CellGrid::new(positions, search, Some(ctx.sim_box));
        grid.for_each_pair(positions, search, |i, j, _| {
            let (pi, pj) = (&props[i], &props[j]);
            let Some(law) = &laws[pair_index(pi.species as usize, pj.species as usize, n_species)] else { return };
            let reach = pi.radius + pj.radius + law.cutoff_gap + skin;
            if ctx.sim_box.minimum_image(&positions[i], &positions[j]).norm_squared() < reach * reach {
                neighbours.push((i as u32, j as u32));
            }
        });
        self.built_at = positions.to_vec();
        self.rebuilds += 1;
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
    /// the last step, swept until converged to [`BOND_TOLERANCE`]). The forces move the particles
    /// by their displacement per force, as [`super::RollingResistance::apply`] does for rotations.
    /// With both friction and rolling resistance on, clusters of sticking bonds start the sweeps
    /// moved rigidly, and `loads` (the force models' forces and torques) decide which bonds may
    /// yield ([`Self::weld_sticking_clusters`]).
    pub fn hold_bonds(
        &mut self,
        steps: &[LangevinStep],
        rotation_steps: &[LangevinStep],
        dt: f64,
        loads: (&[Vec3], &[Vec3]),
        motion: &mut StepMotion,
    ) {
        let apply = |b: &Bond, delta: f64, end: &Vec3, motion: &mut StepMotion| {
            let (i, j) = (b.i as usize, b.j as usize);
            // Cohesion along the end-of-step line of centres: shortens it by delta (ai + aj).
            let f = end * (delta / end.norm());
            motion.handed[i] += f * (steps[i].displacement_per_force() / dt);
            motion.handed[j] -= f * (steps[j].displacement_per_force() / dt);
            motion.end_velocity[i] += f * steps[i].velocity_per_force();
            motion.end_velocity[j] -= f * steps[j].velocity_per_force();
        };
        // Watched pairs (all contacts taken here) that the free step would overlap get a guard.
        for &(k, d) in &self.watch {
            let (i, j) = self.neighbours[k as usize];
            let (iu, ju) = (i as usize, j as usize);
            let contact = self.radii[iu] + self.radii[ju];
            if (d + (motion.handed[ju] - motion.handed[iu]) * dt).norm() >= contact {
                continue;
            }
            let bond_gap = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)]
                .map_or(CONTACT_SEPARATION, |l| l.bond_gap);
            self.slot[k as usize] = (self.bonds.len() + self.guards.len()) as u32;
            self.guards.push(Bond::new((i, j), (self.radii[iu], self.radii[ju]), d, 0.0, bond_gap, (contact, f64::INFINITY)));
        }
        let (mu, mu_r) = if self.solve_contact { (self.friction, self.rolling) } else { (0.0, 0.0) };
        let weld = mu > 0.0 && mu_r > 0.0;
        if weld {
            self.weld_sticking_clusters(steps, rotation_steps, dt, loads.0, loads.1, motion);
        }
        // Warm start: last step's force on each bond that persists (a welded bond has its own).
        for b in &mut self.bonds {
            if weld && b.sticks {
                continue;
            }
            let Some(&last) = self.last_bond_forces.get(&(b.i, b.j)) else { continue };
            let end = b.offset + (motion.handed[b.j as usize] - motion.handed[b.i as usize]) * dt;
            if end.norm() == 0.0 {
                continue;
            }
            b.force = last.min(b.strength);
            apply(b, b.force, &end, motion);
        }
        let mut converged = self.bonds.is_empty() && self.guards.is_empty();
        let (mut best, mut stalled) = (f64::INFINITY, 0);
        for _ in 0..MAX_BOND_SWEEPS {
            self.sweeps += 1;
            let mut largest = 0.0f64;
            for b in self.bonds.iter_mut().chain(self.guards.iter_mut()) {
                let (i, j) = (b.i as usize, b.j as usize);
                let mobility = steps[i].displacement_per_force() + steps[j].displacement_per_force();
                // The end-of-step offset and centre distance: exact, so tangential motion
                // (noise, sliding) cannot open a bond at second order.
                let end = b.offset + (motion.handed[j] - motion.handed[i]) * dt;
                let length = end.norm();
                if length == 0.0 {
                    continue;
                }
                let total = b.force_for(length + b.force * mobility, mobility);
                let delta = total - b.force;
                if delta != 0.0 {
                    b.force = total;
                    largest = largest.max(delta.abs() * mobility / b.bond_gap);
                    apply(b, delta, &end, motion);
                }
                if b.sticks && (mu > 0.0 || mu_r > 0.0) {
                    largest = largest.max(hold_tangential(b, mu, mu_r, steps, rotation_steps, dt, motion));
                }
            }
            if largest <= BOND_TOLERANCE {
                converged = true;
                break;
            }
            // A solve that stopped improving will not converge: stop it (see STALLED_SWEEPS).
            if largest < STALL_RATIO * best {
                (best, stalled) = (largest, 0);
            } else {
                stalled += 1;
                if stalled == STALLED_SWEEPS {
                    break;
                }
            }
        }
        self.capped_solves += u64::from(!converged);
        self.last_bond_forces.clear();
        self.last_bond_forces.extend(self.bonds.iter().map(|b| ((b.i, b.j), b.force.max(0.0))));
    }
}

/// A rigid step of a cluster: translation (m) and rotation vector (rad) over the step.
struct RigidStep {
    shift: Vec3,
    turn: Vec3,
    rotation: nalgebra::Rotation3<f64>,
}

/// The rigid step of the cluster `members` (positions `relative`, m, any origin) that particles'
/// free displacements `u` and rotations `theta` imply: their displacement-equivalent forces
/// u / (displacement per force) and torques summed over the cluster, on its friction and
/// rotational friction tensor about its centre of friction (free-draining). `None` if the
/// tensor cannot be inverted. Also returns the centre. Without `rotates` (a cluster joined to its
/// own periodic image) the step is a translation.
fn rigid_step(
    members: &[u32],
    relative: &[Vec3],
    (steps, rotation_steps): (&[LangevinStep], &[LangevinStep]),
    rotates: bool,
    u: impl Fn(usize) -> Vec3,
    theta: impl Fn(usize) -> Vec3,
) -> Option<(RigidStep, Vec3)> {
    let (mut zeta, mut centre) = (0.0, Vec3::zeros());
    for &k in members {
        let z = 1.0 / steps[k as usize].displacement_per_force();
        zeta += z;
        centre += relative[k as usize] * z;
    }
    centre /= zeta;
    let (mut force, mut torque, mut resistance) = (Vec3::zeros(), Vec3::zeros(), nalgebra::Matrix3::<f64>::zeros());
    for &k in members {
        let k = k as usize;
        let (z, zr) = (1.0 / steps[k].displacement_per_force(), 1.0 / rotation_steps[k].displacement_per_force());
        let r = relative[k] - centre;
        let f = u(k) * z;
        force += f;
        torque += theta(k) * zr + r.cross(&f);
        resistance += nalgebra::Matrix3::identity() * (zr + z * r.norm_squared()) - r * r.transpose() * z;
    }
    let turn = if rotates { resistance.try_inverse()? * torque } else { Vec3::zeros() };
    Some((RigidStep { shift: force / zeta, turn, rotation: nalgebra::Rotation3::new(turn) }, centre))
}

/// What a bond of a spanning tree carries when its child's subtree needs the constraint force
/// `fs` and torque `ts` (about the child's centre): (normal force, cohesive positive; friction
/// on j; rolling torque on i; twisting torque on i), in the conventions of [`Bond`], with `m` the
/// mid line of centres, `nhat` the end one and `arm` the child's lever arm.
fn tree_bond_loads(fs: Vec3, ts: Vec3, child_is_j: bool, m: Vec3, nhat: Vec3, arm: f64) -> (f64, Vec3, Vec3, f64) {
    // Force on j = -force nhat + friction; on i the opposite.
    let on_j = if child_is_j { fs } else { -fs };
    let force = -on_j.dot(&nhat);
    let friction = on_j - m * m.dot(&on_j);
    // The friction's torque on either end is -arm m x friction; the rest of ts is the pure
    // torque: -(rolling + twist m) on j, +(rolling + twist m) on i.
    let pure = (ts + m.cross(&friction) * arm) * if child_is_j { -1.0 } else { 1.0 };
    let twist = m.dot(&pure);
    (force, friction, pure - m * twist, twist)
}

impl SurfaceForces {
    /// Rigid start of the bond solve. Each cluster joined by sticking bonds is moved as one rigid
    /// body: the translation and finite rotation its particles' free steps imply
    /// ([`rigid_step`]). The constraint forces that hold it rigid are put on the bonds of a
    /// spanning tree (each edge carries what its subtree needs: force, rolling and twisting
    /// torque), the other bonds none: the sweeps' fixed point, which they then check. Without it
    /// the sweeps pass corrections along a cluster one bond per sweep and do not converge in a
    /// compact cluster of a few hundred particles.
    ///
    /// A bond yields (breaks, slides, rolls, twists) only to the deterministic part of its load:
    /// the tree loads of the rigid step of the force models' forces `forces` and `torques` alone.
    /// A bond whose deterministic load is within its caps is held at any load this step
    /// ([`Bond::held`]). The Brownian part of the constraint force per step grows as
    /// 1/sqrt(dt): checked against the caps, it would make rigid-plastic bonds slide and roll at
    /// a rate set by the step (any cap is exceeded at small enough dt), while a real contact's
    /// thermal fluctuations are elastic and would have to climb M_c^2/(2 k_r), many kT for any
    /// bond that holds at all, to yield.
    #[allow(clippy::too_many_arguments)]
    fn weld_sticking_clusters(
        &mut self,
        steps: &[LangevinStep],
        rotation_steps: &[LangevinStep],
        dt: f64,
        forces: &[Vec3],
        torques: &[Vec3],
        motion: &mut StepMotion,
    ) {
        let n = self.radii.len();
        // Adjacency of the sticking bonds (compressed rows).
        let mut start = vec![0u32; n + 1];
        for b in self.bonds.iter().filter(|b| b.sticks) {
            start[b.i as usize + 1] += 1;
            start[b.j as usize + 1] += 1;
        }
        if start.iter().all(|&c| c == 0) {
            return;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut edges = vec![0u32; start[n] as usize];
        for (index, b) in self.bonds.iter().enumerate().filter(|(_, b)| b.sticks) {
            for end in [b.i, b.j] {
                edges[fill[end as usize] as usize] = index as u32;
                fill[end as usize] += 1;
            }
        }
        // Bonds in a loop carry nothing of the rigid step: held.
        for b in self.bonds.iter_mut().filter(|b| b.sticks) {
            b.held = true;
        }
        const NONE: u32 = u32::MAX;
        let mut parent_bond = vec![NONE; n];
        let mut seen = vec![false; n];
        let mut relative = vec![Vec3::zeros(); n];
        let mut order: Vec<u32> = Vec::new();
        let zero = || vec![Vec3::zeros(); n];
        let (mut sub_force, mut sub_torque, mut det_force, mut det_torque) = (zero(), zero(), zero(), zero());
        for root in 0..n {
            if seen[root] || start[root] == start[root + 1] {
                continue;
            }
            // Breadth-first tree: order, each particle's bond to its parent, positions relative
            // to the root through the bonds' minimum-image offsets (so unwrapped).
            let first = order.len();
            seen[root] = true;
            order.push(root as u32);
            let mut head = first;
            while head < order.len() {
                let k = order[head] as usize;
                head += 1;
                for &e in &edges[start[k] as usize..start[k + 1] as usize] {
                    let b = &self.bonds[e as usize];
                    let (other, offset) = if b.i as usize == k { (b.j as usize, b.offset) } else { (b.i as usize, -b.offset) };
                    if !seen[other] {
                        seen[other] = true;
                        parent_bond[other] = e;
                        relative[other] = relative[k] + offset;
                        order.push(other as u32);
                    }
                }
            }
            let members = &order[first..];
            // A bond whose offset is not the tree's path between its ends closes a loop round the
            // periodic box: the cluster is joined to its own image and cannot turn.
            let rotates = members.iter().all(|&k| {
                edges[start[k as usize] as usize..start[k as usize + 1] as usize].iter().all(|&e| {
                    let b = &self.bonds[e as usize];
                    (relative[b.j as usize] - relative[b.i as usize] - b.offset).norm() < 0.5 * (b.ri + b.rj)
                })
            });
            let mobilities = (steps, rotation_steps);
            let full = rigid_step(members, &relative, mobilities, rotates, |k| motion.handed[k] * dt, |k| motion.rotations[k]);
            let det = rigid_step(
                members,
                &relative,
                mobilities,
                rotates,
                |k| forces[k] * steps[k].displacement_per_force(),
                |k| torques[k] * rotation_steps[k].displacement_per_force(),
            );
            let (Some((full, centre)), Some((det, _))) = (full, det) else { continue };
            // First the deterministic loads: a cluster is welded only if every tree bond holds
            // them (loop bonds carry none). One that does not is left to the sweeps, bond by
            // bond with their caps: held bonds next to yielding ones (unbounded against bounded
            // forces) made a stalled solve leave corrections of the order of a radius.
            for &k in members {
                let k = k as usize;
                let r = relative[k] - centre;
                let det_moved = det.shift + det.turn.cross(&r);
                det_force[k] = (det_moved - forces[k] * steps[k].displacement_per_force()) / steps[k].displacement_per_force();
                det_torque[k] = (det.turn - torques[k] * rotation_steps[k].displacement_per_force()) / rotation_steps[k].displacement_per_force();
            }
            let mut holds = true;
            for &k in members.iter().rev() {
                let k = k as usize;
                let e = parent_bond[k];
                if e == NONE {
                    continue;
                }
                let b = &self.bonds[e as usize];
                let child_is_j = b.j as usize == k;
                let p = if child_is_j { b.i as usize } else { b.j as usize };
                let (dfs, dts) = (det_force[k], det_torque[k]);
                det_force[p] += dfs;
                det_torque[p] += dts + (relative[k] - relative[p]).cross(&dfs);
                let Some(n) = b.offset.try_normalize(0.0) else { continue };
                let (force, friction, rolling, twist) = tree_bond_loads(dfs, dts, child_is_j, n, n, if child_is_j { b.rj } else { b.ri });
                let load = (b.strength - force).max(0.0);
                let torque_cap = self.rolling * b.ri * b.rj / (b.ri + b.rj) * load;
                holds &= force <= b.strength
                    && friction.norm() <= self.friction * load
                    && rolling.norm() <= torque_cap
                    && twist.abs() <= torque_cap;
            }
            if !holds {
                for &k in members {
                    for &e in &edges[start[k as usize] as usize..start[k as usize + 1] as usize] {
                        self.bonds[e as usize].held = false;
                    }
                }
                continue;
            }
            for &k in members {
                let k = k as usize;
                let r = relative[k] - centre;
                let moved = full.shift + full.rotation * r - r;
                let f = (moved - motion.handed[k] * dt) / steps[k].displacement_per_force();
                let t = (full.turn - motion.rotations[k]) / rotation_steps[k].displacement_per_force();
                motion.handed[k] = moved / dt;
                motion.rotations[k] = full.turn;
                motion.end_velocity[k] += f * steps[k].velocity_per_force();
                motion.end_angular_velocity[k] += t * rotation_steps[k].velocity_per_force();
                (sub_force[k], sub_torque[k]) = (f, t);
            }
            // What each tree bond carries: its subtree's constraint force, and torque about the
            // child's centre (children before parents).
            for &k in members.iter().rev() {
                let k = k as usize;
                let e = parent_bond[k];
                if e == NONE {
                    continue;
                }
                let b = &mut self.bonds[e as usize];
                let child_is_j = b.j as usize == k;
                let p = if child_is_j { b.i as usize } else { b.j as usize };
                let (fs, ts) = (sub_force[k], sub_torque[k]);
                sub_force[p] += fs;
                sub_torque[p] += ts + (relative[k] - relative[p]).cross(&fs);
                let end = b.offset + (motion.handed[b.j as usize] - motion.handed[b.i as usize]) * dt;
                let mid = (b.offset + end) * 0.5;
                let (Some(nhat), Some(m)) = (end.try_normalize(0.0), mid.try_normalize(0.0)) else { continue };
                let scale = mid.norm() / (b.ri + b.rj);
                let arm = if child_is_j {
                    b.rj * scale * turn_factor(&motion.rotations[b.j as usize])
                } else {
                    b.ri * scale * turn_factor(&motion.rotations[b.i as usize])
                };
                (b.force, b.friction, b.rolling, b.twist) = tree_bond_loads(fs, ts, child_is_j, m, nhat, arm);
            }
        }
    }
}

/// The step's motion the implicit stages correct, per particle.
pub struct StepMotion<'a> {
    /// Displacement over the step divided by dt (the velocity handed to Rapier), m/s.
    pub handed: &'a mut [Vec3],
    /// Velocity at the end of the step, m/s.
    pub end_velocity: &'a mut [Vec3],
    /// Rotation over the step, rad.
    pub rotations: &'a mut [Vec3],
    /// Angular velocity at the end of the step, rad/s.
    pub end_angular_velocity: &'a mut [Vec3],
}

/// One Gauss-Seidel update of a constraint's friction and rolling resistance: the tangential
/// force at the contact point that stops the pair's slip over the step (relative displacement of
/// the two surface points, rotations included), and the torque that stops its relative rolling
/// (relative rotation without its twist, as [`super::RollingResistance`]), each accumulated and
/// kept within mu x load and mu_r R* x load. Returns the largest correction, in units of the
/// pair's bond gap, for the convergence test.
///
/// The slip is measured so that a rigid motion of the pair by a finite rotation has none: the
/// centre offset of a pair turned by R about rotation vector theta (angle phi) changes by
/// (R - I) d = (2 tan(phi/2)/phi) theta x (d + R d)/2, so the rotations enter with the
/// step's mid offset and that factor. Measured on the start normal instead, a rigid turn of
/// 0.02 rad (a Brownian step of a cell) would look like a slip of 1e-10 m against a bond that
/// keeps the exact centre distance, and the sweeps would chase the two for ever.
fn hold_tangential(
    b: &mut Bond,
    mu: f64,
    mu_r: f64,
    steps: &[LangevinStep],
    rotation_steps: &[LangevinStep],
    dt: f64,
    motion: &mut StepMotion,
) -> f64 {
    let load = if b.held { f64::INFINITY } else { b.load() };
    let (i, j) = (b.i as usize, b.j as usize);
    let moved = (motion.handed[j] - motion.handed[i]) * dt;
    let mid = b.offset + moved * 0.5;
    // Tangential: across the step's mid line of centres, about which a twist then leaves no slip.
    let Some(m) = mid.try_normalize(0.0) else { return 0.0 };
    let tangential = |v: Vec3| v - m * m.dot(&v);
    let capped = |v: Vec3, cap: f64| {
        let size = v.norm();
        if size > cap { v * (cap / size) } else { v }
    };
    let (ti, tj, qi, qj) = (&steps[i], &steps[j], &rotation_steps[i], &rotation_steps[j]);
    let mut largest = 0.0f64;
    if mu > 0.0 {
        // Lever arms: each radius, scaled so a rigid finite turn has no slip (see above).
        let scale = mid.norm() / (b.ri + b.rj);
        let (ei, ej) = (b.ri * scale * turn_factor(&motion.rotations[i]), b.rj * scale * turn_factor(&motion.rotations[j]));
        let slip = tangential(moved - (motion.rotations[i] * ei + motion.rotations[j] * ej).cross(&m));
        let mobility = ti.displacement_per_force()
            + tj.displacement_per_force()
            + ei * ei * qi.displacement_per_force()
            + ej * ej * qj.displacement_per_force();
        let total = capped(tangential(b.friction) - slip / mobility, mu * load);
        let delta = total - b.friction;
        b.friction = total;
        // delta on j and -delta on i at the contact point: torques -e_j m x delta and -e_i m x delta.
        motion.handed[j] += delta * (tj.displacement_per_force() / dt);
        motion.handed[i] -= delta * (ti.displacement_per_force() / dt);
        motion.end_velocity[j] += delta * tj.velocity_per_force();
        motion.end_velocity[i] -= delta * ti.velocity_per_force();
        let arm = m.cross(&delta);
        motion.rotations[j] -= arm * (ej * qj.displacement_per_force());
        motion.rotations[i] -= arm * (ei * qi.displacement_per_force());
        motion.end_angular_velocity[j] -= arm * (ej * qj.velocity_per_force());
        motion.end_angular_velocity[i] -= arm * (ei * qi.velocity_per_force());
        largest = delta.norm() * mobility;
    }
    if mu_r > 0.0 {
        let rolling = tangential(motion.rotations[i] - motion.rotations[j]);
        let mobility = qi.displacement_per_force() + qj.displacement_per_force();
        let r_star = b.ri * b.rj / (b.ri + b.rj);
        let total = capped(tangential(b.rolling) - rolling / mobility, mu_r * r_star * load);
        let delta = total - b.rolling;
        b.rolling = total;
        motion.rotations[i] += delta * qi.displacement_per_force();
        motion.rotations[j] -= delta * qj.displacement_per_force();
        motion.end_angular_velocity[i] += delta * qi.velocity_per_force();
        motion.end_angular_velocity[j] -= delta * qj.velocity_per_force();
        largest = largest.max(delta.norm() * mobility * r_star);
        // Twisting about the line of centres, with the same coefficient.
        let twist = m.dot(&(motion.rotations[i] - motion.rotations[j]));
        let cap = mu_r * r_star * load;
        let total = (b.twist - twist / mobility).clamp(-cap, cap);
        let delta = m * (total - b.twist);
        b.twist = total;
        motion.rotations[i] += delta * qi.displacement_per_force();
        motion.rotations[j] -= delta * qj.displacement_per_force();
        motion.end_angular_velocity[i] += delta * qi.velocity_per_force();
        motion.end_angular_velocity[j] -= delta * qj.velocity_per_force();
        largest = largest.max(delta.norm() * mobility * r_star);
    }
    largest / b.bond_gap
}

/// 2 tan(phi/2)/phi for the rotation vector `theta` of angle phi (1 + phi^2/12 + ... near 0).
fn turn_factor(theta: &Vec3) -> f64 {
    let phi = theta.norm();
    if phi < 1e-4 { 1.0 + phi * phi / 12.0 } else { 2.0 * (0.5 * phi).tan() / phi }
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
        self.watch.clear();
        self.slot.clear();
        self.slot.resize(self.neighbours.len(), u32::MAX);
        let mut guard_slots: Vec<usize> = Vec::new();
        for (k, &(i, j)) in self.neighbours.iter().enumerate() {
            let (iu, ju) = (i as usize, j as usize);
            let (pi, pj) = (&ctx.props[iu], &ctx.props[ju]);
            let Some(law) = self.laws[pair_index(pi.species as usize, pj.species as usize, self.n_species)] else {
                continue;
            };
            let (ri, rj) = (pi.radius, pj.radius);
            let d = ctx.sim_box.minimum_image(&ctx.positions[iu], &ctx.positions[ju]);
            let s = d.norm();
            let h = s - ri - rj;
            let noise = 8.0 * (self.displacement_noise[iu] + self.displacement_noise[ju]);
            if self.owns_contacts && h >= law.bond_gap + noise && h < WATCH_DRIFT_FRACTION * (ri + rj) + noise {
                // No guard from the rule below, but a step's drift could still close it.
                self.watch.push((k as u32, d));
            }
            if h > law.cutoff_gap || s == 0.0 {
                continue;
            }
            let normal = d / s;
            let mut f = law.law.force(h, ri, rj);
            let contact = ri + rj;
            if h < law.bond_gap && f < 0.0 {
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
                    && h <= STICKING_GAP * law.bond_gap
                    && self.last_bond_forces.contains_key(&(i, j));
                let lengths = if !self.solve_contact {
                    (0.0, s)
                } else if sticks {
                    (contact, s.max(contact))
                } else if self.friction > 0.0 || self.rolling > 0.0 {
                    (contact, contact)
                } else {
                    (contact, contact.max(contact + 0.5 * h))
                };
                self.slot[k] = self.bonds.len() as u32;
                let mut bond = Bond::new((i, j), (ri, rj), d, -f, law.bond_gap, lengths);
                bond.sticks = sticks;
                self.bonds.push(bond);
                continue;
            }
            // A pair that may touch by the end of the step (8 rms steps each) is kept from
            // overlapping here, with the bonds, rather than by Rapier's contact solver afterwards:
            // Rapier knows no bonds, and its push-out would open them (a third particle pressing
            // on a bonded pair pulled bonds apart by nanometres per step).
            if self.solve_contact && (law.law.attraction.is_some() || self.owns_contacts) && h < law.bond_gap + noise {
                guard_slots.push(k);
                self.guards.push(Bond::new((i, j), (ri, rj), d, 0.0, law.bond_gap, (contact, f64::INFINITY)));
            }
            // Relative displacement per unit pair force over the step, m/N.
            let mobility = self.displacement_per_force[iu] + self.displacement_per_force[ju];
            if f < 0.0 {
                let room = (h - 0.5 * law.bond_gap).max(0.0);
                if -f * mobility > room {
                    f = -room / mobility;
                    self.capture_limited += 1;
                }
            } else if f * mobility > law.repulsion_range {
                f = law.repulsion_range / mobility;
                self.repulsion_limited += 1;
            }
            let on_j = normal * f;
            forces[ju] += on_j;
            forces[iu] -= on_j;
        }
        let first_guard = self.bonds.len();
        for (g, k) in guard_slots.into_iter().enumerate() {
            self.slot[k] = (first_guard + g) as u32;
        }
    }
}
