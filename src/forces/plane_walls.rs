//! Plane walls as constraints of the bond solve ([`super::SurfaceForces::hold_bonds`]), for
//! walled scenes whose particle contacts the bond solve takes: the box faces of the
//! non-periodic axes, each a half-space a particle's centre must stay at least its radius
//! inside, with Coulomb friction at the contact point.
//!
//! A wall guard is a one-body constraint, solved on the free step with the bonds and guards
//! (the same Gauss-Seidel sweeps, in the island of its particle): its push is exact for a lone
//! particle (the wall does not move), and a bonded aggregate pressed on a wall is solved with its
//! bonds, where Rapier's wall contact, solved after the bonds, pushed particles back into their
//! neighbours. Walls are not adhesive (no surface force acts between a particle and a wall) and
//! carry no rolling resistance, as Rapier's walls did not.

use super::bond_solve::StepMotion;
use super::tangential::{tangential_part, within};
use crate::geom::{SimBox, Vec3};
use crate::theory::langevin::LangevinStep;
use crate::theory::vdw::CONTACT_SEPARATION;

/// A particle's centre must stay `n . x >= offset + r`: `normal` is the wall's unit normal into
/// the box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: Vec3,
    pub offset: f64,
}

/// The walls of a box: both faces of every non-periodic axis of motion (x and y in planar
/// scenes).
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneWalls {
    planes: Vec<Plane>,
}

/// A wall constraint of one particle this step.
#[derive(Debug, Clone, Copy)]
pub(super) struct WallGuard {
    pub(super) i: u32,
    pub(super) radius: f64,
    pub(super) normal: Vec3,
    /// Distance of the centre from the plane at the start of the step, m.
    pub(super) start: f64,
    /// Push accumulated over the sweeps (N, >= 0).
    pub(super) push: f64,
    /// Friction force at the contact point, accumulated over the sweeps (N).
    pub(super) friction: Vec3,
}

/// The scale of a wall guard's convergence test (m): the van der Waals contact separation, the
/// smallest bond gap of any law.
pub(super) const WALL_GAP: f64 = CONTACT_SEPARATION;

impl PlaneWalls {
    /// The faces of `sim_box`'s non-periodic axes of motion; `None` when every axis is periodic.
    pub fn of_box(sim_box: &SimBox, planar: bool) -> Option<PlaneWalls> {
        let axes = if planar { 2 } else { 3 };
        let mut planes = Vec::new();
        for a in (0..axes).filter(|&a| !sim_box.periodic[a]) {
            let mut normal = Vec3::zeros();
            normal[a] = 1.0;
            planes.push(Plane { normal, offset: sim_box.lo[a] });
            planes.push(Plane { normal: -normal, offset: -sim_box.hi[a] });
        }
        (!planes.is_empty()).then_some(PlaneWalls { planes })
    }

    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// Appends a guard for each particle and wall that the particle may reach by the end of the
    /// step: its start gap below `reach(k)` (m), the most its step can move it.
    pub(super) fn guards(&self, positions: &[Vec3], radii: &[f64], reach: impl Fn(usize) -> f64, out: &mut Vec<WallGuard>) {
        for (k, x) in positions.iter().enumerate() {
            let (r, far) = (radii[k], reach(k));
            for p in &self.planes {
                let start = p.normal.dot(x) - p.offset;
                if start - r < far {
                    out.push(WallGuard { i: k as u32, radius: r, normal: p.normal, start, push: 0.0, friction: Vec3::zeros() });
                }
            }
        }
    }
}

impl WallGuard {
    /// The centre's distance from the plane at the end of the step, m.
    pub(super) fn end_distance(&self, motion: &StepMotion, dt: f64) -> f64 {
        self.start + self.normal.dot(&motion.handed(self.i as usize)) * dt
    }

    /// Pushes the particle out to contact if the step ends it inside the wall, accumulating the
    /// push (a push already given is taken back where the particle ends clear). Returns the
    /// correction in units of [`WALL_GAP`].
    pub(super) fn hold_normal(&mut self, steps: &[LangevinStep], dt: f64, motion: &mut StepMotion) -> f64 {
        let i = self.i as usize;
        let mobility = steps[i].displacement_per_force();
        let free = self.end_distance(motion, dt) - self.push * mobility;
        let total = ((self.radius - free) / mobility).max(0.0);
        let delta = total - self.push;
        if delta == 0.0 {
            return 0.0;
        }
        self.push = total;
        motion.push(i, self.normal * delta, &steps[i], dt);
        delta.abs() * mobility / WALL_GAP
    }

    /// One Gauss-Seidel update of the Coulomb friction at the contact point: the tangential force
    /// that stops its slip over the step (translation and rotation), within mu x push. Returns
    /// the correction in units of [`WALL_GAP`].
    pub(super) fn hold_friction(&mut self, mu: f64, steps: &[LangevinStep], rotation_steps: &[LangevinStep], dt: f64, motion: &mut StepMotion) -> f64 {
        if mu == 0.0 || (self.push == 0.0 && self.friction == Vec3::zeros()) {
            return 0.0;
        }
        let i = self.i as usize;
        let (t, q) = (&steps[i], &rotation_steps[i]);
        let n = self.normal;
        // The contact point sits at -r n from the centre: it moves by u + theta x (-r n).
        let slip = tangential_part(motion.handed(i) * dt - motion.rotation(i).cross(&n) * self.radius, &n);
        let mobility = t.displacement_per_force() + self.radius * self.radius * q.displacement_per_force();
        let total = within(tangential_part(self.friction, &n) - slip / mobility, mu * self.push);
        let delta = total - self.friction;
        if delta == Vec3::zeros() {
            return 0.0;
        }
        self.friction = total;
        motion.push(i, delta, t, dt);
        // Torque (-r n) x delta.
        motion.turn(i, -n.cross(&delta), self.radius, q);
        delta.norm() * mobility / WALL_GAP
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::SimBox;

    fn step(inertia: f64, drag: f64, dt: f64) -> LangevinStep {
        // No noise; overdamped when inertia / drag is far below dt.
        LangevinStep::new(inertia, drag, 0.0, dt)
    }

    /// Runs the sweeps of one wall guard until nothing changes; returns them.
    fn solve(w: &mut WallGuard, mu: f64, steps: (&[LangevinStep], &[LangevinStep]), dt: f64, motion: &mut StepMotion) -> usize {
        for sweep in 1..100 {
            let largest = w.hold_normal(steps.0, dt, motion).max(w.hold_friction(mu, steps.0, steps.1, dt, motion));
            if largest < 1e-9 {
                return sweep;
            }
        }
        panic!("wall guard did not converge");
    }

    #[test]
    fn a_box_has_two_walls_per_closed_axis() {
        let lo = Vec3::zeros();
        let hi = Vec3::new(1.0, 2.0, 3.0);
        let walled = SimBox { lo, hi, periodic: [false; 3] };
        assert_eq!(PlaneWalls::of_box(&walled, false).unwrap().planes().len(), 6);
        assert_eq!(PlaneWalls::of_box(&walled, true).unwrap().planes().len(), 4);
        assert!(PlaneWalls::of_box(&SimBox { lo, hi, periodic: [true; 3] }, false).is_none());
        let top = PlaneWalls::of_box(&walled, false).unwrap().planes()[5];
        assert_eq!((top.normal, top.offset), (Vec3::new(0.0, 0.0, -1.0), -3.0));
    }

    #[test]
    fn a_particle_driven_into_a_wall_ends_at_contact_and_slides_only_beyond_its_friction() {
        let dt = 1e-4;
        let (r, eta) = (1e-6, 1e-3);
        let pi = std::f64::consts::PI;
        // Stokes drag and rotational drag of a sphere: rolling takes 3/7 of a tangential
        // drive's slip, so friction stops the rest while the drive is below 1.75 x 0.9 mu x push.
        let (s, q) = (step(4e-15, 6.0 * pi * eta * r, dt), step(2e-27, 8.0 * pi * eta * r.powi(3), dt));
        let (steps, rotation_steps) = (vec![s], vec![q]);
        let walls = PlaneWalls::of_box(&SimBox { lo: Vec3::zeros(), hi: Vec3::repeat(1e-5), periodic: [false; 3] }, false).unwrap();
        let start = Vec3::new(5e-6, 5e-6, r + 1e-9);
        for (tangential, sticks) in [(0.3, true), (0.9, false)] {
            // A free step 9 nm into the floor, and `tangential` x 10 nm along x.
            let down = 1e-8;
            let mut handed = vec![Vec3::new(down * tangential, 0.0, -down) / dt];
            let (mut end_v, mut rot, mut end_w) = (vec![Vec3::zeros()], vec![Vec3::zeros()], vec![Vec3::zeros()]);
            let mut motion = StepMotion::new(&mut handed, &mut end_v, &mut rot, &mut end_w);
            let mut guards = Vec::new();
            walls.guards(&[start], &[r], |_| 2e-8, &mut guards);
            assert_eq!(guards.len(), 1, "only the floor is within reach");
            let mut w = guards[0];
            solve(&mut w, 0.3, (&steps, &rotation_steps), dt, &mut motion);
            let end = start + motion.handed(0) * dt;
            assert!((end.z - r).abs() < 1e-15, "ends at contact: gap {:e}", end.z - r);
            // The push is the force that stops the normal motion beyond contact.
            let expected_push = (down - 1e-9) / s.displacement_per_force();
            assert!((w.push - expected_push).abs() < 1e-9 * expected_push);
            // The contact point's slip: zero while the tangential drive is within mu x push
            let slip = (motion.handed(0) * dt - motion.rotation(0).cross(&Vec3::z()) * r).x;
            if sticks {
                assert!(slip.abs() < 1e-18, "sticks: slip {slip:e}");
                assert!(w.friction.norm() < 0.3 * w.push);
            } else {
                assert!((w.friction.norm() - 0.3 * w.push).abs() < 1e-9 * w.push, "slides at the cap");
                assert!(slip > 0.0);
            }
        }
    }
}
