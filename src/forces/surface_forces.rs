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

use super::dlvo::DlvoPair;
use super::pair::PairLaw;
use super::vdw::CONTACT_SEPARATION;
use super::{ForceContext, ForceModel};
use crate::engine::langevin::LangevinStep;
use crate::engine::particle::ParticleProps;
use crate::analysis::cell_grid::CellGrid;
use crate::scene::interactions::{ResolvedInteractions, pair_index};
use crate::snapshot::{SimBox, Vec3};

/// Most projected Gauss-Seidel sweeps over the bonds and guards per step. One sweep is exact for
/// an isolated pair; a particle with several constraints needs them solved together. Sweeps stop
/// when no correction in a sweep moves its pair by more than [`BOND_TOLERANCE`] x its bond gap;
/// constraints start from the previous step's forces (warm start), so a steady load converges in
/// one or two sweeps. Compact planar clusters (closed loops of two-sided constraints) converge
/// slowly; what a capped solve leaves is taken back next step (overlap pushed out, opening pulled
/// in). Measured on the flocculation example: 500 sweeps, largest overlap 0.4 nm and 160 s of
/// run; 60 sweeps (here), see docs/benchmarks.md.
const MAX_BOND_SWEEPS: usize = 60;

/// Largest opening per step a bond may keep, as a fraction of its bond gap (4 pm for h_c = 4 nm):
/// a thousand steps under a constant load open it by at most a tenth of h_c.
const BOND_TOLERANCE: f64 = 1e-4;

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
}

impl Bond {
    /// The constraint's force for a free end distance `free` (its own force removed) and the
    /// pair's relative displacement per force `mobility`: cohesion (capped at the strength)
    /// when the pair would end beyond `max_length`, repulsion when it would end inside
    /// `min_length`, none between. Exact for an isolated pair.
    fn force_for(&self, free: f64, mobility: f64) -> f64 {
        if free > self.max_length {
            ((free - self.max_length) / mobility).min(self.strength)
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
    /// Each bond's force at the end of the last step (N), for the warm start.
    last_bond_forces: std::collections::HashMap<(u32, u32), f64>,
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

    /// Implicit bond stage, after the free step is known: `steps` are the particles'
    /// translational Langevin steps, `handed` the step's displacements divided by `dt` (the
    /// velocities handed to Rapier), `end_velocity` the velocities at the end of the step. Each
    /// bond gets the cohesive force, along the line of centres, that cancels the growth of its
    /// centre distance over the step (its relative normal separation), capped at its strength
    /// (projected Gauss-Seidel, each bond's accumulated force kept in [0, strength], warm-started from the last step, swept until
    /// converged to [`BOND_TOLERANCE`]); that force moves the particles by their
    /// displacement per force, as [`super::RollingResistance::apply`] does for rotations.
    pub fn hold_bonds(&mut self, steps: &[LangevinStep], dt: f64, handed: &mut [Vec3], end_velocity: &mut [Vec3]) {
        let apply = |b: &Bond, delta: f64, end: &Vec3, handed: &mut [Vec3], end_velocity: &mut [Vec3]| {
            let (i, j) = (b.i as usize, b.j as usize);
            // Cohesion along the end-of-step line of centres: shortens it by delta (ai + aj).
            let f = end * (delta / end.norm());
            handed[i] += f * (steps[i].displacement_per_force() / dt);
            handed[j] -= f * (steps[j].displacement_per_force() / dt);
            end_velocity[i] += f * steps[i].velocity_per_force();
            end_velocity[j] -= f * steps[j].velocity_per_force();
        };
        // Warm start: last step's force on each bond that persists.
        for b in &mut self.bonds {
            let Some(&last) = self.last_bond_forces.get(&(b.i, b.j)) else { continue };
            let end = b.offset + (handed[b.j as usize] - handed[b.i as usize]) * dt;
            if end.norm() == 0.0 {
                continue;
            }
            b.force = last.min(b.strength);
            apply(b, b.force, &end, handed, end_velocity);
        }
        for _ in 0..MAX_BOND_SWEEPS {
            let mut largest = 0.0f64;
            for b in self.bonds.iter_mut().chain(self.guards.iter_mut()) {
                let (i, j) = (b.i as usize, b.j as usize);
                let mobility = steps[i].displacement_per_force() + steps[j].displacement_per_force();
                // The end-of-step offset and centre distance: exact, so tangential motion
                // (noise, sliding) cannot open a bond at second order.
                let end = b.offset + (handed[j] - handed[i]) * dt;
                let length = end.norm();
                if length == 0.0 {
                    continue;
                }
                let total = b.force_for(length + b.force * mobility, mobility);
                let delta = total - b.force;
                if delta == 0.0 {
                    continue;
                }
                b.force = total;
                largest = largest.max(delta.abs() * mobility / b.bond_gap);
                apply(b, delta, &end, handed, end_velocity);
            }
            if largest <= BOND_TOLERANCE {
                break;
            }
        }
        self.last_bond_forces.clear();
        self.last_bond_forces.extend(self.bonds.iter().map(|b| ((b.i, b.j), b.force.max(0.0))));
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
        for &(i, j) in &self.neighbours {
            let (iu, ju) = (i as usize, j as usize);
            let (pi, pj) = (&ctx.props[iu], &ctx.props[ju]);
            let Some(law) = self.laws[pair_index(pi.species as usize, pj.species as usize, self.n_species)] else {
                continue;
            };
            let (ri, rj) = (pi.radius, pj.radius);
            let d = ctx.sim_box.minimum_image(&ctx.positions[iu], &ctx.positions[ju]);
            let s = d.norm();
            let h = s - ri - rj;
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
                let (min_length, max_length) =
                    if self.solve_contact { (contact, contact.max(contact + 0.5 * h)) } else { (0.0, s) };
                self.bonds.push(Bond { i, j, offset: d, strength: -f, force: 0.0, bond_gap: law.bond_gap, min_length, max_length });
                continue;
            }
            // A pair that may touch by the end of the step (8 rms steps each) is kept from
            // overlapping here, with the bonds, rather than by Rapier's contact solver afterwards:
            // Rapier knows no bonds, and its push-out would open them (a third particle pressing
            // on a bonded pair pulled bonds apart by nanometres per step).
            if self.solve_contact
                && law.law.attraction.is_some()
                && h < law.bond_gap + 8.0 * (self.displacement_noise[iu] + self.displacement_noise[ju])
            {
                let (min_length, max_length) = (contact, f64::INFINITY);
                self.guards.push(Bond { i, j, offset: d, strength: 0.0, force: 0.0, bond_gap: law.bond_gap, min_length, max_length });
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
    }
}
