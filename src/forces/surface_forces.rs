//! The scene's surface forces (van der Waals, double layer, JKR adhesion) in the step loop: a
//! generic pair engine (HOOMD style) owning the neighbour list and per-species-pair cutoffs, and
//! calling the stateless [`DlvoPair`] laws.
//!
//! **Neighbour list.** Pairs whose centre distance is below r_i + r_j + cutoff_ij + skin, found
//! on the wrapped positions with the minimum image ([`for_each_close_pair`]); rebuilt only when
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
//!   separation over the free step (all other forces and the noise), the cohesive force that
//!   cancels it, capped at the bond strength |F(h)| (= the JKR pull-off force (3/2) pi R* W when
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
use crate::engine::periodic::for_each_close_pair;
use crate::scene::interactions::{ResolvedInteractions, pair_index};
use crate::snapshot::{SimBox, Vec3};

/// Gauss-Seidel sweeps over the bonds per step: a particle with several bonds needs its bonds
/// solved together; four sweeps bring the residual separation of a chain below 1e-3 of a free one.
const BOND_SWEEPS: usize = 4;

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

/// A bond found at the start of the step: particles, unit normal from i to j, strength (N).
#[derive(Debug, Clone, Copy)]
struct Bond {
    i: u32,
    j: u32,
    normal: Vec3,
    strength: f64,
    /// Cohesive force accumulated over the sweeps (N), in [0, strength].
    force: f64,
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
            rebuilds: 0,
            capture_limited: 0,
            repulsion_limited: 0,
        })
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
        for_each_close_pair(ctx.sim_box, positions, self.max_reach + skin, |i, j| {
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
    /// bond gets the cohesive force that cancels its relative normal separation over the step,
    /// capped at its strength (projected Gauss-Seidel over [`BOND_SWEEPS`] sweeps, each bond's
    /// accumulated force kept in [0, strength]); that force moves the particles by their
    /// displacement per force, as [`super::RollingResistance::apply`] does for rotations.
    pub fn hold_bonds(&mut self, steps: &[LangevinStep], dt: f64, handed: &mut [Vec3], end_velocity: &mut [Vec3]) {
        for _ in 0..BOND_SWEEPS {
            for b in &mut self.bonds {
                let (i, j) = (b.i as usize, b.j as usize);
                let (ai, aj) = (steps[i].displacement_per_force(), steps[j].displacement_per_force());
                let separation = b.normal.dot(&(handed[j] - handed[i])) * dt;
                let total = (b.force + separation / (ai + aj)).clamp(0.0, b.strength);
                let delta = total - b.force;
                if delta == 0.0 {
                    continue;
                }
                b.force = total;
                // Cohesion: pulls j towards i (-normal) and i towards j.
                let f = b.normal * delta;
                handed[i] += f * (ai / dt);
                handed[j] -= f * (aj / dt);
                end_velocity[i] += f * steps[i].velocity_per_force();
                end_velocity[j] -= f * steps[j].velocity_per_force();
            }
        }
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
            if h < law.bond_gap && f < 0.0 {
                self.bonds.push(Bond { i, j, normal, strength: -f, force: 0.0 });
                continue;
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

