//! The bridge to Rapier: vector conversions, the contact filter, reading bodies back into our
//! arrays after Rapier's step, the contact list from Rapier's manifolds and the surface forces'
//! bonds, and joining aggregates that touch through periodic ghosts.

use super::*;

pub(super) fn to_rapier(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

pub(super) fn from_rapier(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

impl World {
    /// Reads Rapier's result: positions, and the contact solver's velocity change added to the
    /// physical velocity; folds ghosts' corrections into their particles and wraps periodic positions.
    pub(super) fn read_back(&mut self) -> Result<()> {
        let mut extra_dx = std::mem::take(&mut self.ghost_dx);
        if let Some(images) = &self.images {
            for g in images.ghosts() {
                let i = g.particle as usize;
                let body = &self.physics.bodies[g.body];
                let moved = from_rapier(body.translation()) - g.start;
                extra_dx[i] += moved - self.handed_linvel[i] * self.dt;
                self.end_velocity[i] += from_rapier(body.linvel()) - self.handed_linvel[i];
                let dw = from_rapier(body.angvel()) - self.handed_angvel[i];
                self.end_angular_velocity[i] += dw;
                self.rotations[i] += dw * self.dt;
            }
        }
        let result = self.read_back_particles(&extra_dx);
        if let Some(images) = &self.images {
            for g in images.ghosts() {
                extra_dx[g.particle as usize] = Vec3::zeros();
            }
        }
        self.ghost_dx = extra_dx;
        result
    }

    /// The per-particle part of [`World::read_back`]; `extra_dx` is empty without periodic axes.
    pub(super) fn read_back_particles(&mut self, extra_dx: &[Vec3]) -> Result<()> {
        if !self.colliders() {
            return self.advance_without_rapier();
        }
        for i in 0..self.bodies.len() {
            let body = &mut self.physics.bodies[self.bodies[i]];
            let mut p = from_rapier(body.translation());
            if let Some(dx) = extra_dx.get(i) {
                p += dx;
            }
            let v = self.end_velocity[i] + from_rapier(body.linvel()) - self.handed_linvel[i];
            let dw = from_rapier(body.angvel()) - self.handed_angvel[i];
            let w = self.end_angular_velocity[i] + dw;
            let turn = self.rotations[i] + dw * self.dt;
            let q = (Rotation::from_scaled_axis(to_rapier(&turn)) * self.orientations[i]).normalize();
            self.orientations[i] = q;
            body.set_rotation(q, true);
            if !(p.iter().all(|x| x.is_finite()) && v.iter().all(|x| x.is_finite()) && w.iter().all(|x| x.is_finite())) {
                return Err(self.blow_up(i, "its position or velocity became non-finite".to_string()));
            }
            self.displacements[i] += p - self.unwrapped[i];
            if extra_dx.get(i).is_some_and(|dx| *dx != Vec3::zeros()) {
                body.set_translation(to_rapier(&p), true);
            }
            self.unwrapped[i] = p;
            self.positions[i] = self.sim_box.wrap(&p);
            self.velocities[i] = v;
            self.angular_velocities[i] = w;
        }
        Ok(())
    }

    /// Particle index of a collider: real particles and ghosts both map to the particle.
    pub(super) fn particle_of(&self, collider: ColliderHandle) -> Option<usize> {
        let c = self.physics.colliders.get(collider)?;
        let group = c.collision_groups().memberships;
        if group == WALL {
            return None;
        }
        Some((c.user_data & 0xffff_ffff) as usize)
    }

    pub(super) fn collect_contacts(&mut self) {
        if let Some(spring) = &mut self.spring {
            // Sorted by (i, j) already: the list is.
            self.contacts =
                spring.contacts(&self.positions, &self.velocities, &self.angular_velocities, &self.props, &self.sim_box);
            return;
        }
        self.contacts.clear();
        self.ghost_contacts.clear();
        // Pairs the surface forces constrain: their contact as solved there, first, so that the
        // deduplication below keeps it over Rapier's (which saw no impulse for them).
        if let Some(surface) = &self.surface {
            surface.contacts(&self.positions, &self.sim_box, &mut self.contacts);
            if surface.owns_contacts() {
                return; // listed in (i, j) order
            }
        }
        for pair in self.physics.narrow_phase.contact_pairs() {
            if !pair.has_any_active_contact() {
                continue;
            }
            let (Some(i), Some(j)) = (self.particle_of(pair.collider1), self.particle_of(pair.collider2)) else {
                continue;
            };
            if i == j {
                continue;
            }
            if let Some(images) = &self.images {
                for (real, ghost) in [(pair.collider1, pair.collider2), (pair.collider2, pair.collider1)] {
                    if self.physics.colliders[ghost].user_data & GHOST_FLAG != 0 {
                        let (r, g) = (self.particle_of(real).unwrap(), self.particle_of(ghost).unwrap());
                        let shift = images.shift_between(&self.unwrapped[r], &self.unwrapped[g]);
                        self.ghost_contacts.push((r, g, shift));
                    }
                }
            }
            let d = self.sim_box.minimum_image(&self.positions[i], &self.positions[j]).norm();
            let gap = d - self.props[i].radius - self.props[j].radius;
            let normal_force = pair.total_impulse_magnitude() / self.dt;
            let (i, j) = (i.min(j) as u32, i.max(j) as u32);
            self.contacts.push(Contact { i, j, gap, normal_force });
        }
        // Rapier's pair order depends on its internal storage: sort so outputs are reproducible.
        // Stable: of a pair listed twice, the surface forces' entry comes first and is kept.
        self.contacts.sort_by_key(|c| (c.i, c.j));
        self.contacts.dedup_by(|later, first| (later.i, later.j) == (first.i, first.j));
    }

    /// Makes contacts through ghosts direct: the smaller of the two aggregates is moved by the
    /// lattice vector next to the other (see [`super::periodic`]).
    pub(super) fn join_across_faces(&mut self) {
        if self.ghost_contacts.is_empty() {
            return;
        }
        let n = self.bodies.len();
        let mut sets = UnionFind::new(n);
        let ghost_pairs: std::collections::HashSet<(u32, u32)> =
            self.ghost_contacts.iter().map(|&(a, b, _)| (a.min(b) as u32, a.max(b) as u32)).collect();
        for c in &self.contacts {
            if !ghost_pairs.contains(&(c.i, c.j)) {
                sets.union(c.i as usize, c.j as usize);
            }
        }
        let mut moved = vec![false; n];
        for &(real, ghost, shift) in &self.ghost_contacts.clone() {
            let (a, b) = (sets.find(real), sets.find(ghost));
            if a == b || moved[real] || moved[ghost] {
                continue;
            }
            let (size_a, size_b) = (sets.set_size(a), sets.set_size(b));
            let images = self.images.as_ref().expect("ghost contacts need images");
            let (root, vector) = if size_b <= size_a {
                (b, images.shift_vector(&shift))
            } else {
                (a, -images.shift_vector(&shift))
            };
            for k in 0..n {
                if sets.find(k) == root {
                    self.unwrapped[k] += vector;
                    moved[k] = true;
                    self.physics.bodies[self.bodies[k]].set_translation(to_rapier(&self.unwrapped[k]), true);
                }
            }
            sets.union(a, b);
        }
        if let Some(images) = &mut self.images {
            images.forget(&moved, &mut self.physics);
        }
    }
}

/// Rapier's contact filter: the periodic ghost rule ([`GhostFilter`]), and no impulses for pairs
/// the surface forces constrained this step (bonds and non-penetration guards, solved on the
/// free step with the exact centre distance). Rapier's solver linearises non-penetration along
/// the start-of-step normal, so a pair the guards leave exactly touching after a tangential step
/// t looks t^2/(2 R) deep to it, and its push-out opened bonds by nanometres per step at large
/// dt. The contact manifold is kept (rolling resistance of the pairs Rapier solves reads it);
/// outputs take constrained pairs from the surface forces, with the load solved there.
pub(super) struct PairFilter<'a> {
    pub(super) owned: &'a [(u32, u32)],
}

impl PhysicsHooks for PairFilter<'_> {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let flags = GhostFilter.filter_contact_pair(context)?;
        let a = context.colliders[context.collider1].user_data;
        let b = context.colliders[context.collider2].user_data;
        if a == u128::MAX || b == u128::MAX {
            return Some(flags); // a wall
        }
        let (i, j) = ((a & 0xffff_ffff) as u32, (b & 0xffff_ffff) as u32);
        let key = (i.min(j), i.max(j));
        if self.owned.binary_search(&key).is_ok() { Some(SolverFlags::empty()) } else { Some(flags) }
    }
}
