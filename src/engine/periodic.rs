//! Periodic boundaries on top of Rapier, which has none.
//!
//! Rapier's bodies live in unwrapped coordinates; outputs and pair forces use the wrapped
//! positions and the minimum image. Two particles whose unwrapped offset is not their minimum
//! image meet through a *ghost*: a dynamic copy of one of them shifted by a lattice vector, with
//! the same mass, radius and handed velocity, whose contact correction is added to the particle
//! it copies after the step. That first contact is solved like any other, but a ghost cannot
//! share its particle's other contacts within Rapier's solver; so once the pair touches, the
//! smaller of the two aggregates is moved by the lattice vector (a periodic identity) and the
//! contact becomes direct, solved exactly as inside the box from the next step on. Only contacts
//! of an aggregate with itself across the box (a percolating network) stay on ghosts.

use crate::analysis::cell_grid::CellGrid;
use crate::snapshot::{SimBox, Vec3};
use rapier3d_f64::prelude::*;
use std::collections::BTreeMap;

/// Collision group of real particles.
pub const REAL: Group = Group::GROUP_1;
/// Collision group of ghosts.
pub const GHOST: Group = Group::GROUP_2;
/// Collision group of walls.
pub const WALL: Group = Group::GROUP_3;

/// Marks a collider's user data as a ghost's: the low 32 bits hold the particle index.
pub const GHOST_FLAG: u128 = 1 << 64;

/// Lattice shift in whole box lengths per axis.
pub type Shift = [i32; 3];

/// The ghost of particle `particle` shifted by `shift` box lengths.
#[derive(Debug, Clone, Copy)]
pub struct Ghost {
    pub particle: u32,
    pub shift: Shift,
    pub body: RigidBodyHandle,
    /// Translation at the start of the step, before Rapier moved it.
    pub start: Vec3,
}

/// The ghosts of one periodic world.
pub struct PeriodicImages {
    sim_box: SimBox,
    /// Pairs closer than their radii plus this gap get a ghost when they need one.
    margin: f64,
    /// Sorted, so that ghosts enter Rapier (and their corrections are summed) in the same order in
    /// every process: a HashMap's random order made runs differ from one process to the next.
    ghosts: BTreeMap<(u32, Shift), Ghost>,
}

/// Lets a ghost of particle j touch real particle i only when i < j: a pair across the box is
/// then solved once, whichever ghosts stand near it.
pub struct GhostFilter;

impl PhysicsHooks for GhostFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let a = context.colliders[context.collider1].user_data;
        let b = context.colliders[context.collider2].user_data;
        let (real, ghost) = match (a & GHOST_FLAG != 0, b & GHOST_FLAG != 0) {
            (false, true) => (a, b),
            (true, false) => (b, a),
            _ => return Some(SolverFlags::COMPUTE_RIGID_IMPULSES),
        };
        let (i, j) = (real & 0xffff_ffff, ghost & 0xffff_ffff);
        (i < j).then_some(SolverFlags::COMPUTE_RIGID_IMPULSES)
    }
}

impl PeriodicImages {
    /// `margin`: the largest gap at which two particles may touch by the end of the next step
    /// (what both can move in a step plus Rapier's prediction distance).
    pub fn new(sim_box: &SimBox, margin: f64) -> Self {
        PeriodicImages { sim_box: *sim_box, margin, ghosts: BTreeMap::new() }
    }

    /// The gap within which pairs get a ghost, m.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// The centre distance within which pairs are searched for ghosts: two largest radii plus the
    /// margin with its 20 % hysteresis. The box must be at least twice this along periodic axes.
    pub fn search_reach(&self, r_max: f64) -> f64 {
        2.0 * r_max + 1.2 * self.margin
    }

    pub fn ghosts(&self) -> impl Iterator<Item = &Ghost> {
        self.ghosts.values()
    }

    pub fn len(&self) -> usize {
        self.ghosts.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ghosts.is_empty()
    }

    /// The lattice vector of a shift, m.
    pub fn shift_vector(&self, s: &Shift) -> Vec3 {
        let l = self.sim_box.lengths();
        Vec3::new(s[0] as f64 * l.x, s[1] as f64 * l.y, s[2] as f64 * l.z)
    }

    /// The shift that brings `b` (unwrapped) next to `a` (unwrapped): the minimum image minus the
    /// unwrapped offset, in box lengths.
    pub fn shift_between(&self, a: &Vec3, b: &Vec3) -> Shift {
        let d = b - a;
        let image = self.sim_box.minimum_image(a, b);
        let l = self.sim_box.lengths();
        let mut s = [0; 3];
        for k in 0..3 {
            if self.sim_box.periodic[k] {
                s[k] = ((image[k] - d[k]) / l[k]).round() as i32;
            }
        }
        s
    }

    /// Creates the ghosts that pairs now need and removes those no longer needed. `unwrapped`
    /// are Rapier's translations; `make` builds a ghost body for particle `j` at a translation.
    pub fn update(
        &mut self,
        unwrapped: &[Vec3],
        radii: &[f64],
        world: &mut PhysicsWorld,
        mut make: impl FnMut(usize, Vec3, &mut PhysicsWorld) -> RigidBodyHandle,
    ) {
        let mut needed: BTreeMap<(u32, Shift), ()> = BTreeMap::new();
        // Remove with 20 % hysteresis so pairs hovering at the margin do not churn ghosts.
        let reach = self.search_reach(radii.iter().copied().fold(0.0, f64::max));
        let wrapped: Vec<Vec3> = unwrapped.iter().map(|p| self.sim_box.wrap(p)).collect();
        let grid = CellGrid::new(&wrapped, reach, Some(&self.sim_box));
        grid.for_each_pair(&wrapped, reach, |i, j, _| {
            let s = self.shift_between(&unwrapped[i], &unwrapped[j]);
            if s == [0; 3] {
                return;
            }
            let gap = self.sim_box.minimum_image(&wrapped[i], &wrapped[j]).norm() - radii[i] - radii[j];
            let key = (j as u32, s);
            if gap < self.margin || (gap < 1.2 * self.margin && self.ghosts.contains_key(&key)) {
                needed.insert(key, ());
            }
        });
        self.ghosts.retain(|key, g| {
            let keep = needed.contains_key(key);
            if !keep {
                world.remove_body(g.body);
            }
            keep
        });
        for key in needed.into_keys() {
            if !self.ghosts.contains_key(&key) {
                let (j, s) = key;
                let start = unwrapped[j as usize] + self.shift_vector(&s);
                let body = make(j as usize, start, world);
                self.ghosts.insert(key, Ghost { particle: j, shift: s, body, start });
            }
        }
    }

    /// Puts every ghost at its particle's translation plus its shift, with the particle's handed
    /// velocities, ready for the step.
    pub fn sync(&mut self, world: &mut PhysicsWorld, particles: &[RigidBodyHandle]) {
        for g in self.ghosts.values_mut() {
            let real = &world.bodies[particles[g.particle as usize]];
            let pose = *real.position();
            let (linvel, angvel) = (real.linvel(), real.angvel());
            let l = self.sim_box.lengths();
            let shift = Vec3::new(g.shift[0] as f64 * l.x, g.shift[1] as f64 * l.y, g.shift[2] as f64 * l.z);
            let start = Vec3::new(pose.translation.x, pose.translation.y, pose.translation.z) + shift;
            g.start = start;
            let body = &mut world.bodies[g.body];
            body.set_position(Pose::from_parts(Vector::new(start.x, start.y, start.z), pose.rotation), true);
            body.set_linvel(linvel, true);
            body.set_angvel(angvel, true);
        }
    }

    /// Removes the ghosts of the particles in `moved` (their shifts change when they are moved).
    pub fn forget(&mut self, moved: &[bool], world: &mut PhysicsWorld) {
        self.ghosts.retain(|&(j, _), g| {
            let keep = !moved[j as usize];
            if !keep {
                world.remove_body(g.body);
            }
            keep
        });
    }
}
