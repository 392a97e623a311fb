//! Periodic boundaries on top of Rapier, which has none.
//!
//! Pair forces use the minimum image ([`crate::snapshot::SimBox::minimum_image`]). Contacts
//! across a face are solved by Rapier itself, between a particle and a *ghost*: a dynamic copy of
//! another particle shifted by a lattice vector, with the same mass, radius and (handed) velocity.
//! The ghost takes its share of the contact correction exactly as the particle would inside the
//! box; after the step its velocity change and extra displacement are added to the particle it
//! copies. Ghosts collide only with real particles, and only the shifts of one half-lattice
//! (first non-zero component positive) get ghosts, so every pair across a face is solved once.

use crate::snapshot::{SimBox, Vec3};
use rapier3d_f64::prelude::*;
use std::collections::HashMap;

/// Collision group of real particles.
pub const REAL: Group = Group::GROUP_1;
/// Collision group of ghosts.
pub const GHOST: Group = Group::GROUP_2;
/// Collision group of walls.
pub const WALL: Group = Group::GROUP_3;

/// Marks a collider's user data as a ghost's: the low 32 bits hold the particle index.
pub const GHOST_FLAG: u128 = 1 << 64;

/// The ghost of particle `particle` shifted by `shift`.
#[derive(Debug, Clone, Copy)]
pub struct Ghost {
    pub particle: u32,
    pub shift: Vec3,
    pub body: RigidBodyHandle,
    /// Translation at the start of the step, before Rapier moved it.
    pub start: Vec3,
}

/// The ghosts of one periodic world.
pub struct PeriodicImages {
    /// Lattice shifts (in m) of the half-lattice that gets ghosts, with their sign pattern.
    shifts: Vec<([i8; 3], Vec3)>,
    /// A ghost exists while its image is within this distance of the box.
    margin: f64,
    ghosts: HashMap<(u32, u8), Ghost>,
}

impl PeriodicImages {
    /// `margin`: the largest distance from the box at which an image can touch a real particle,
    /// i.e. the largest diameter plus the largest displacement in a step plus Rapier's prediction.
    pub fn new(sim_box: &SimBox, margin: f64) -> Self {
        let l = sim_box.lengths();
        let axes: Vec<usize> = (0..3).filter(|&a| sim_box.periodic[a]).collect();
        let mut shifts = Vec::new();
        let n = axes.len() as u32;
        for code in 0..3i32.pow(n) {
            let mut s = [0i8; 3];
            let mut c = code;
            for &a in &axes {
                s[a] = (c % 3) as i8 - 1;
                c /= 3;
            }
            // Half lattice: the first non-zero component is positive.
            if s.iter().find(|&&v| v != 0).is_some_and(|&v| v > 0) {
                let shift = Vec3::new(s[0] as f64 * l[0], s[1] as f64 * l[1], s[2] as f64 * l[2]);
                shifts.push((s, shift));
            }
        }
        PeriodicImages { shifts, margin, ghosts: HashMap::new() }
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

    /// Whether the image of `p` by shift pattern `s` is within `margin` of the box.
    fn image_near_box(sim_box: &SimBox, p: &Vec3, s: &[i8; 3], margin: f64) -> bool {
        (0..3).all(|a| match s[a] {
            1 => p[a] - sim_box.lo[a] < margin,
            -1 => sim_box.hi[a] - p[a] < margin,
            _ => true,
        })
    }

    /// Creates the ghosts that particles now need and removes those no longer needed.
    /// `make` builds a ghost body and collider for particle `i` at a translation.
    pub fn update(
        &mut self,
        sim_box: &SimBox,
        positions: &[Vec3],
        world: &mut PhysicsWorld,
        mut make: impl FnMut(usize, Vec3, &mut PhysicsWorld) -> RigidBodyHandle,
    ) {
        // Remove with 20 % hysteresis so particles hovering at the margin do not churn ghosts.
        let keep = 1.2 * self.margin;
        self.ghosts.retain(|&(i, k), g| {
            let s = &self.shifts[k as usize].0;
            let near = Self::image_near_box(sim_box, &positions[i as usize], s, keep);
            if !near {
                world.remove_body(g.body);
            }
            near
        });
        for (i, p) in positions.iter().enumerate() {
            let near_face = (0..3).any(|a| {
                sim_box.periodic[a] && (p[a] - sim_box.lo[a] < self.margin || sim_box.hi[a] - p[a] < self.margin)
            });
            if !near_face {
                continue;
            }
            for (k, (s, shift)) in self.shifts.iter().enumerate() {
                let key = (i as u32, k as u8);
                if self.ghosts.contains_key(&key) || !Self::image_near_box(sim_box, p, s, self.margin) {
                    continue;
                }
                let start = p + shift;
                let body = make(i, start, world);
                self.ghosts.insert(key, Ghost { particle: i as u32, shift: *shift, body, start });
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
            let start = Vec3::new(pose.translation.x, pose.translation.y, pose.translation.z) + g.shift;
            g.start = start;
            let body = &mut world.bodies[g.body];
            body.set_position(Pose::from_parts(Vector::new(start.x, start.y, start.z), pose.rotation), true);
            body.set_linvel(linvel, true);
            body.set_angvel(angvel, true);
        }
    }

    /// Removes every ghost (before a rebuild).
    pub fn clear(&mut self, world: &mut PhysicsWorld) {
        for g in self.ghosts.values() {
            world.remove_body(g.body);
        }
        self.ghosts.clear();
    }
}
