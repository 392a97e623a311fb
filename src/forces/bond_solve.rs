//! The bond solve's parts, used by [`super::SurfaceForces::hold_bonds`]: the pair constraint
//! ([`Bond`]), one Gauss-Seidel update of its friction, rolling and twisting resistance
//! ([`hold_tangential`]), and the rigid start of clusters of sticking bonds
//! ([`weld_sticking_clusters`]).

use super::branch_mobility::{relative_rotation_mobility, DragSums};
use super::disjoint::Disjoint;
use rayon::prelude::*;
use super::elastic_rolling::BondRolling;
use super::tangential::{rolling_cap, tangential_part, within};
use crate::theory::langevin::LangevinStep;
use crate::geom::Vec3;

/// A pair constraint found at the start of the step, solved on the free step: particles, centre
/// offset from i to j (minimum image, m), and the range its end-of-step centre distance must
/// stay in. A bond keeps the distance from growing (`max_length` = the start distance) with a
/// cohesive force up to `strength`; every constraint keeps it from falling below `min_length`
/// (contact) with whatever repulsion that takes.
#[derive(Debug, Clone)]
pub(super) struct Bond {
    pub(super) i: u32,
    pub(super) j: u32,
    /// Radii of i and j (m): lever arms of the friction force and the rolling torque.
    pub(super) ri: f64,
    pub(super) rj: f64,
    pub(super) offset: Vec3,
    /// Largest cohesive force (N): the bond strength, 0 for a non-penetration guard.
    pub(super) strength: f64,
    /// Force accumulated over the sweeps (N): cohesive positive, repulsive negative, <= strength.
    pub(super) force: f64,
    /// Bond gap of the pair's law (m): the scale of the convergence test.
    pub(super) bond_gap: f64,
    /// Shortest allowed end distance (m): r_i + r_j, so an overlap left by an unconverged solve
    /// is pushed out by the next step (the pair is out of Rapier's solver, which would do it).
    pub(super) min_length: f64,
    /// Longest allowed end distance (m), for a bond: the start distance once it sticks (or with an
    /// explicit contact force); contact while it closes under friction; contact plus half the
    /// start gap without friction. Infinite for a guard.
    pub(super) max_length: f64,
    /// Friction force on j at the contact point, accumulated over the sweeps (N; -it on i).
    pub(super) friction: Vec3,
    /// Rolling-resistance torque on i, accumulated over the sweeps (N m; -it on j).
    pub(super) rolling: Vec3,
    /// Twisting-resistance torque on i about the line of centres (N m; -it on j).
    pub(super) twist: f64,
    /// Whether friction and rolling resistance act on it (all but a bond still closing to contact).
    pub(super) sticks: bool,
    /// Whether it holds at any load this step: its deterministic load is within its caps
    /// (see [`weld_sticking_clusters`]).
    pub(super) held: bool,
    /// Whether it is in its sticking cluster's spanning tree (set by [`weld_sticking_clusters`]).
    pub(super) tree: bool,
    /// Elastic-plastic rolling ([`super::elastic_rolling`]); `None`: rigid-plastic. Boxed: the
    /// bond solve walks the bonds many times a step, and most scenes have none.
    pub(super) elastic: Option<Box<ElasticBond>>,
    /// The pair's bond force at the end of the last step (N, >= 0), for the warm start;
    /// negative if the pair was not bonded then.
    pub(super) last_force: f64,
}

/// An elastic-plastic bond's rolling: its law, the deterministic rolling load of its cluster's
/// rigid step (torque on i, N m), the relative rolling the solve holds the pair to over the step
/// (rad), the elastic angle at its end (rad) and, for a spanning-tree bond, the relative
/// rotation per torque over the step of the two branches it joins, rad/(N m)
/// ([`super::branch_mobility`]; set by [`weld_sticking_clusters`]).
#[derive(Debug, Clone)]
pub(super) struct ElasticBond {
    pub(super) law: BondRolling,
    pub(super) rolling_load: Vec3,
    pub(super) rolling_target: Vec3,
    pub(super) elastic_angle: Vec3,
    pub(super) branch_mobility: Option<nalgebra::Matrix3<f64>>,
}

impl ElasticBond {
    /// A bond of rolling law `law`, at rest.
    pub(super) fn new(law: BondRolling) -> Self {
        ElasticBond { law, rolling_load: Vec3::zeros(), rolling_target: Vec3::zeros(), elastic_angle: Vec3::zeros(), branch_mobility: None }
    }
}

impl Bond {
    /// A constraint between `pair` of radii `radii` at centre offset `offset` (i to j), of
    /// strength `strength` (0 for a guard), with `lengths` = (min_length, max_length).
    pub(super) fn new(pair: (u32, u32), radii: (f64, f64), offset: Vec3, strength: f64, bond_gap: f64, lengths: (f64, f64)) -> Bond {
        let ((i, j), (ri, rj), (min_length, max_length)) = (pair, radii, lengths);
        let (friction, rolling, force) = (Vec3::zeros(), Vec3::zeros(), 0.0);
        Bond { i, j, ri, rj, offset, strength, force, bond_gap, min_length, max_length, friction, rolling, twist: 0.0, sticks: true, held: false, tree: false, elastic: None, last_force: -1.0 }
    }

    /// The pair's effective radius R* = r_i r_j / (r_i + r_j), m: the lever arm of its rolling cap.
    pub(super) fn r_star(&self) -> f64 {
        self.ri * self.rj / (self.ri + self.rj)
    }

    /// The normal load the contact carries (N), which caps its friction and rolling torque: the
    /// compression, plus for a bond its strength (the pull-off force). An adhesive contact at
    /// zero external load is pressed together by its own adhesion: JKR's zero-load contact
    /// carries a Hertz force of 4 F_c against an adhesive 4 F_c; the load counted here, F_c plus
    /// the compression, falls to zero as a tensile load reaches pull-off.
    pub(super) fn load(&self) -> f64 {
        // A capture of the encounter model holds at any strength: its load is its compression.
        let strength = if self.strength.is_finite() { self.strength } else { 0.0 };
        (strength - self.force).max(0.0)
    }

    /// The constraint's force for a free end distance `free` (its own force removed) and the
    /// pair's relative displacement per force `mobility`: cohesion (capped at the strength,
    /// uncapped while held) when the pair would end beyond `max_length`, repulsion when it would
    /// end inside `min_length`, none between. Exact for an isolated pair.
    pub(super) fn force_for(&self, free: f64, mobility: f64) -> f64 {
        if free > self.max_length {
            ((free - self.max_length) / mobility).min(if self.held { f64::INFINITY } else { self.strength })
        } else if free < self.min_length {
            (free - self.min_length) / mobility
        } else {
            0.0
        }
    }
}

/// The step's motion the implicit stages correct, per particle: displacement over the step
/// divided by dt (the velocity handed to Rapier, m/s), velocity at the end of the step (m/s),
/// rotation over the step (rad) and angular velocity at its end (rad/s).
///
/// Views of the four arrays it was made from: [`StepMotion::part`] gives threads copies, each
/// moving its own particles (the bond solve's islands).
pub struct StepMotion<'a> {
    handed: Disjoint<'a, Vec3>,
    end_velocity: Disjoint<'a, Vec3>,
    rotations: Disjoint<'a, Vec3>,
    end_angular_velocity: Disjoint<'a, Vec3>,
}

impl<'a> StepMotion<'a> {
    /// The motion held in `handed`, `end_velocity`, `rotations` and `end_angular_velocity`
    /// (equal lengths).
    pub fn new(handed: &'a mut [Vec3], end_velocity: &'a mut [Vec3], rotations: &'a mut [Vec3], end_angular_velocity: &'a mut [Vec3]) -> Self {
        let n = handed.len();
        assert!(end_velocity.len() == n && rotations.len() == n && end_angular_velocity.len() == n, "motion arrays of unequal lengths");
        StepMotion {
            handed: Disjoint::new(handed),
            end_velocity: Disjoint::new(end_velocity),
            rotations: Disjoint::new(rotations),
            end_angular_velocity: Disjoint::new(end_angular_velocity),
        }
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.handed.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A copy for a thread that moves its own particles.
    ///
    /// # Safety
    /// While copies live, each particle is read and written through one of them only (this
    /// one included): the threads partition the particles.
    pub(super) unsafe fn part(&self) -> StepMotion<'_> {
        StepMotion {
            handed: self.handed.clone(),
            end_velocity: self.end_velocity.clone(),
            rotations: self.rotations.clone(),
            end_angular_velocity: self.end_angular_velocity.clone(),
        }
    }

    /// The four arrays as they are now, for [`StepMotion::restore`].
    pub(super) fn saved(&self) -> [Vec<Vec3>; 4] {
        // SAFETY: as in `handed`.
        let copy = |d: &Disjoint<'a, Vec3>| (0..self.len()).map(|k| unsafe { *d.get(k) }).collect();
        [copy(&self.handed), copy(&self.end_velocity), copy(&self.rotations), copy(&self.end_angular_velocity)]
    }

    /// Sets the four arrays back to `saved` ([`StepMotion::saved`] of this motion).
    pub(super) fn restore(&mut self, saved: &[Vec<Vec3>; 4]) {
        for k in 0..self.len() {
            // SAFETY: as in `set_rigid`.
            unsafe {
                *self.handed.get(k) = saved[0][k];
                *self.end_velocity.get(k) = saved[1][k];
                *self.rotations.get(k) = saved[2][k];
                *self.end_angular_velocity.get(k) = saved[3][k];
            }
        }
    }

    /// Particle `k`'s displacement over the step divided by dt, m/s.
    pub fn handed(&self, k: usize) -> Vec3 {
        // SAFETY: copies share no particle (`part`), so nothing else reaches k now.
        unsafe { *self.handed.get(k) }
    }

    /// Particle `k`'s rotation over the step, rad.
    pub fn rotation(&self, k: usize) -> Vec3 {
        // SAFETY: as in `handed`.
        unsafe { *self.rotations.get(k) }
    }

    /// Moves particle `k` rigidly: displacement `handed` x dt and rotation `rotation` over the
    /// step, with `end_velocity` and `end_angular_velocity` added to its end velocities.
    pub(super) fn set_rigid(&mut self, k: usize, handed: Vec3, rotation: Vec3, end_velocity: Vec3, end_angular_velocity: Vec3) {
        // SAFETY: as in `handed`, and `&mut self` keeps this copy's own uses apart.
        unsafe {
            *self.handed.get(k) = handed;
            *self.rotations.get(k) = rotation;
            *self.end_velocity.get(k) += end_velocity;
            *self.end_angular_velocity.get(k) += end_angular_velocity;
        }
    }

    /// Adds the force `f` (N) on particle `k` over the step of `step`: its displacement and end
    /// velocity.
    pub(super) fn push(&mut self, k: usize, f: Vec3, step: &LangevinStep, dt: f64) {
        // SAFETY: as in `set_rigid`.
        unsafe {
            *self.handed.get(k) += f * (step.displacement_per_force() / dt);
            *self.end_velocity.get(k) += f * step.velocity_per_force();
        }
    }

    /// Adds the torque `t` x `lever` (N m) on particle `k` over the step of its rotational
    /// `step`: its rotation and end angular velocity.
    pub(super) fn turn(&mut self, k: usize, t: Vec3, lever: f64, step: &LangevinStep) {
        // SAFETY: as in `set_rigid`.
        unsafe {
            *self.rotations.get(k) += t * (lever * step.displacement_per_force());
            *self.end_angular_velocity.get(k) += t * (lever * step.velocity_per_force());
        }
    }
}

/// One Gauss-Seidel update of a constraint's friction, rolling and twisting resistance: the
/// tangential force at the contact point that stops the pair's slip over the step (relative
/// displacement of the two surface points, rotations included), the torque that stops its
/// relative rolling (relative rotation without its twist, as [`super::RollingResistance`]) and
/// the one that stops its twist, each accumulated and kept within mu x load and mu_r R* x load. Returns the largest correction, in units of the
/// pair's bond gap, for the convergence test.
///
/// The slip is measured so that a rigid motion of the pair by a finite rotation has none: the
/// centre offset of a pair turned by R about rotation vector theta (angle phi) changes by
/// (R - I) d = (2 tan(phi/2)/phi) theta x (d + R d)/2, so the rotations enter with the
/// step's mid offset and that factor. Measured on the start normal instead, a rigid turn of
/// 0.02 rad (a Brownian step of a cell) would look like a slip of 1e-10 m against a bond that
/// keeps the exact centre distance, and the sweeps would chase the two for ever.
pub(super) fn hold_tangential(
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
    let moved = (motion.handed(j) - motion.handed(i)) * dt;
    let mid = b.offset + moved * 0.5;
    // Tangential: across the step's mid line of centres, about which a twist then leaves no slip.
    let Some(m) = mid.try_normalize(0.0) else { return 0.0 };
    let tangential = |v: Vec3| tangential_part(v, &m);
    let (ti, tj, qi, qj) = (&steps[i], &steps[j], &rotation_steps[i], &rotation_steps[j]);
    let mut largest = 0.0f64;
    if mu > 0.0 {
        // Lever arms: each radius, scaled so a rigid finite turn has no slip (see above).
        let scale = mid.norm() / (b.ri + b.rj);
        let (ei, ej) = (b.ri * scale * turn_factor(&motion.rotation(i)), b.rj * scale * turn_factor(&motion.rotation(j)));
        let slip = tangential(moved - (motion.rotation(i) * ei + motion.rotation(j) * ej).cross(&m));
        let mobility = ti.displacement_per_force()
            + tj.displacement_per_force()
            + ei * ei * qi.displacement_per_force()
            + ej * ej * qj.displacement_per_force();
        let total = within(tangential(b.friction) - slip / mobility, mu * load);
        let delta = total - b.friction;
        b.friction = total;
        // delta on j and -delta on i at the contact point: torques -e_j m x delta and -e_i m x delta.
        motion.push(j, delta, tj, dt);
        motion.push(i, -delta, ti, dt);
        let arm = m.cross(&delta);
        motion.turn(j, -arm, ej, qj);
        motion.turn(i, -arm, ei, qi);
        largest = delta.norm() * mobility;
    }
    let mobility = qi.displacement_per_force() + qj.displacement_per_force();
    let r_star = b.r_star();
    if mu_r > 0.0 || b.elastic.is_some() {
        let mut rolling = tangential(motion.rotation(i) - motion.rotation(j));
        // An elastic-plastic bond is held to its step's target, up to M_c unless held.
        let cap = match &b.elastic {
            Some(e) => {
                rolling -= tangential(e.rolling_target);
                if b.held { f64::INFINITY } else { e.law.critical_moment }
            }
            None => rolling_cap(mu_r, r_star, load),
        };
        let total = within(tangential(b.rolling) - rolling / mobility, cap);
        let delta = total - b.rolling;
        b.rolling = total;
        motion.turn(i, delta, 1.0, qi);
        motion.turn(j, -delta, 1.0, qj);
        largest = largest.max(delta.norm() * mobility * r_star);
    }
    if mu_r > 0.0 {
        // Twisting about the line of centres, with the same coefficient.
        let twist = m.dot(&(motion.rotation(i) - motion.rotation(j)));
        let cap = rolling_cap(mu_r, r_star, load);
        let total = (b.twist - twist / mobility).clamp(-cap, cap);
        let delta = m * (total - b.twist);
        b.twist = total;
        motion.turn(i, delta, 1.0, qi);
        motion.turn(j, -delta, 1.0, qj);
        largest = largest.max(delta.norm() * mobility * r_star);
    }
    largest / b.bond_gap
}

/// 2 tan(phi/2)/phi for the rotation vector `theta` of angle phi. Below 0.1 rad (a cell's
/// Brownian turn per step is ~0.04 rad) its Taylor series to phi^8, whose next term is below
/// 1e-15 there: `tan` was a tenth of a free-rolling step's CPU time (perf, the example scene).
fn turn_factor(theta: &Vec3) -> f64 {
    let p2 = theta.norm_squared();
    if p2 < 1e-2 {
        // tan(x)/x = 1 + x^2/3 + 2x^4/15 + 17x^6/315 + 62x^8/2835 at x = phi/2.
        1.0 + p2 * (1.0 / 12.0 + p2 * (1.0 / 120.0 + p2 * (17.0 / 20160.0 + p2 * (62.0 / 725760.0))))
    } else {
        let phi = p2.sqrt();
        2.0 * (0.5 * phi).tan() / phi
    }
}

/// A rigid step of a cluster: translation (m) and rotation vector (rad) over the step.
struct RigidStep {
    shift: Vec3,
    turn: Vec3,
    rotation: nalgebra::Rotation3<f64>,
}

/// How a cluster moves as one rigid body: its centre of friction (m, in the frame of the
/// members' `relative` positions), total friction (N s/m) and inverse rotational friction tensor
/// about the centre; no inverse for a cluster that cannot turn (joined to its own periodic image).
struct ClusterMobility {
    centre: Vec3,
    zeta: f64,
    inverse: Option<nalgebra::Matrix3<f64>>,
}

impl ClusterMobility {
    /// The mobility of the cluster `members` (free-draining); `None` if it should turn and its
    /// rotational friction tensor cannot be inverted.
    fn of(members: &[u32], relative: &[Vec3], (steps, rotation_steps): (&[LangevinStep], &[LangevinStep]), rotates: bool) -> Option<Self> {
        let (mut zeta, mut centre) = (0.0, Vec3::zeros());
        for &k in members {
            let z = 1.0 / steps[k as usize].displacement_per_force();
            zeta += z;
            centre += relative[k as usize] * z;
        }
        centre /= zeta;
        let inverse = if rotates {
            let mut resistance = nalgebra::Matrix3::<f64>::zeros();
            for &k in members {
                let k = k as usize;
                let (z, zr) = (1.0 / steps[k].displacement_per_force(), 1.0 / rotation_steps[k].displacement_per_force());
                let r = relative[k] - centre;
                resistance += nalgebra::Matrix3::identity() * (zr + z * r.norm_squared()) - r * r.transpose() * z;
            }
            Some(resistance.try_inverse()?)
        } else {
            None
        };
        Some(ClusterMobility { centre, zeta, inverse })
    }

    /// The rigid step that particles' free displacements `u` and rotations `theta` imply: their
    /// displacement-equivalent forces u / (displacement per force) and torques, summed.
    fn step(
        &self,
        members: &[u32],
        relative: &[Vec3],
        (steps, rotation_steps): (&[LangevinStep], &[LangevinStep]),
        u: impl Fn(usize) -> Vec3,
        theta: impl Fn(usize) -> Vec3,
    ) -> RigidStep {
        let (mut force, mut torque) = (Vec3::zeros(), Vec3::zeros());
        for &k in members {
            let k = k as usize;
            let (z, zr) = (1.0 / steps[k].displacement_per_force(), 1.0 / rotation_steps[k].displacement_per_force());
            let f = u(k) * z;
            force += f;
            torque += theta(k) * zr + (relative[k] - self.centre).cross(&f);
        }
        let turn = self.inverse.map_or_else(Vec3::zeros, |inverse| inverse * torque);
        RigidStep { shift: force / self.zeta, turn, rotation: nalgebra::Rotation3::new(turn) }
    }
}

/// Walks the spanning tree of `members` (breadth-first order, each particle's bond to its parent
/// in `parent_bond`) from the leaves up: `force` and `torque` hold each member's constraint force
/// and torque (about its centre) on entry and are summed into the parents' in place; `visit`
/// gets each tree bond with whether its child is its `j`, and the child subtree's force and
/// torque about the child's centre.
///
/// # Safety
/// Nothing else reaches the tree's bonds or its members' `force` and `torque` while it runs.
unsafe fn for_tree_bonds(
    members: &[u32],
    parent_bond: &[u32],
    bonds: &Disjoint<Bond>,
    relative: &[Vec3],
    (force, torque): (&Disjoint<Vec3>, &Disjoint<Vec3>),
    mut visit: impl FnMut(&mut Bond, bool, Vec3, Vec3),
) {
    for &k in members.iter().rev() {
        let k = k as usize;
        let e = parent_bond[k];
        if e == NONE {
            continue;
        }
        // SAFETY (here and below): the caller's; b, k and its parent p are the tree's.
        let b = unsafe { bonds.get(e as usize) };
        let child_is_j = b.j as usize == k;
        let p = if child_is_j { b.i as usize } else { b.j as usize };
        let (fs, ts) = unsafe { (*force.get(k), *torque.get(k)) };
        unsafe {
            *force.get(p) += fs;
            *torque.get(p) += ts + (relative[k] - relative[p]).cross(&fs);
        }
        visit(b, child_is_j, fs, ts);
    }
}

/// Gives each elastic-plastic bond of the spanning tree of `members` (breadth-first order, each
/// particle's bond to its parent in `parent_bond`, positions `relative`) the relative rotation
/// mobility of the two branches it joins, from subtree drag sums accumulated from the leaves up
/// in `sums`.
///
/// # Safety
/// Nothing else reaches the tree's bonds or its members' `sums` while it runs.
unsafe fn set_branch_mobilities(
    members: &[u32],
    parent_bond: &[u32],
    bonds: &Disjoint<Bond>,
    relative: &[Vec3],
    (steps, rotation_steps): (&[LangevinStep], &[LangevinStep]),
    sums: &Disjoint<DragSums>,
) {
    // SAFETY (every `get` below): the caller's; the indices are the tree's members and bonds.
    for &k in members {
        let k = k as usize;
        *unsafe { sums.get(k) } = DragSums::particle(relative[k], 1.0 / steps[k].displacement_per_force(), 1.0 / rotation_steps[k].displacement_per_force());
    }
    // Breadth-first order reversed: a member's children are summed into it before it is read.
    for &k in members.iter().rev() {
        let e = parent_bond[k as usize];
        if e == NONE {
            continue;
        }
        let b = unsafe { bonds.get(e as usize) };
        let p = if b.j == k { b.i } else { b.j } as usize;
        let child = *unsafe { sums.get(k as usize) };
        unsafe { sums.get(p) }.add(&child);
    }
    let total = *unsafe { sums.get(members[0] as usize) };
    for &k in &members[1..] {
        let b = unsafe { bonds.get(parent_bond[k as usize] as usize) };
        let Some(n) = b.offset.try_normalize(0.0) else { continue };
        let contact = relative[b.i as usize] + n * b.ri;
        let Some(e) = &mut b.elastic else { continue };
        let child = *unsafe { sums.get(k as usize) };
        e.branch_mobility = relative_rotation_mobility(&child, &total.without(&child), &contact);
    }
}

/// A sticking bond seen from one of its particles: the bond, the particle at its other end and
/// the centre offset to it (m). The rows hold what the trees are walked by, so that the walk does
/// not read the bonds themselves (a few hundred bytes each, far apart).
#[derive(Debug, Clone, Copy)]
struct Edge {
    bond: u32,
    other: u32,
    offset: Vec3,
}

/// No parent: a tree's root.
const NONE: u32 = u32::MAX;

/// Per-particle buffers of [`weld_sticking_clusters`], kept between steps so that a step does
/// not allocate them: each entry is written for a cluster's members before it is read.
#[derive(Debug, Default)]
pub(super) struct WeldScratch {
    /// The sticking bonds: (bond, i, j, offset).
    sticking: Vec<(u32, u32, u32, Vec3)>,
    /// Compressed rows of the sticking bonds: particle k's are edges[start[k]..start[k + 1]].
    start: Vec<u32>,
    /// Each row's next free slot while the rows are filled.
    fill: Vec<u32>,
    edges: Vec<Edge>,
    parent_bond: Vec<u32>,
    seen: Vec<bool>,
    relative: Vec<Vec3>,
    order: Vec<u32>,
    /// Cluster c's members (breadth-first): order[clusters[c]..clusters[c + 1]].
    clusters: Vec<usize>,
    force: Vec<Vec3>,
    torque: Vec<Vec3>,
    /// Each member's subtree drag sums ([`set_branch_mobilities`]).
    sums: Vec<DragSums>,
}

/// What a bond of a spanning tree carries when its child's subtree needs the constraint force
/// `fs` and torque `ts` (about the child's centre): (normal force, cohesive positive; friction
/// on j; rolling torque on i; twisting torque on i), in the conventions of [`Bond`], with `m` the
/// mid line of centres, `nhat` the end one and `arm` the child's lever arm.
fn tree_bond_loads(fs: Vec3, ts: Vec3, child_is_j: bool, m: Vec3, nhat: Vec3, arm: f64) -> (f64, Vec3, Vec3, f64) {
    // Force on j = -force nhat + friction; on i the opposite.
    let on_j = if child_is_j { fs } else { -fs };
    let force = -on_j.dot(&nhat);
    let friction = tangential_part(on_j, &m);
    // The friction's torque on either end is -arm m x friction; the rest of ts is the pure
    // torque: -(rolling + twist m) on j, +(rolling + twist m) on i.
    let pure = (ts + m.cross(&friction) * arm) * if child_is_j { -1.0 } else { 1.0 };
    let twist = m.dot(&pure);
    (force, friction, pure - m * twist, twist)
}

/// Rigid start of the bond solve. Each cluster joined by sticking bonds is moved as one rigid
/// body: the translation and finite rotation its particles' free steps imply
/// ([`ClusterMobility`]). The constraint forces that hold it rigid are put on the bonds of a
/// spanning tree (each edge carries what its subtree needs: force, rolling and twisting
/// torque), the other bonds none: the sweeps' fixed point, which they then check. Without it
/// the sweeps pass corrections along a cluster one bond per sweep and do not converge in a
/// compact cluster of a few hundred particles.
///
/// A bond yields (breaks, slides, rolls, twists) only to the deterministic part of its load:
/// the tree loads of the rigid step of the force models' forces `forces` and `torques` alone.
/// A bond whose deterministic load is within its caps is held at any load this step
/// ([`Bond::held`]) for `n` particles, with friction and rolling-resistance coefficients `mu` and `mu_r`. The Brownian part of the constraint force per step grows as
/// 1/sqrt(dt): checked against the caps, it would make rigid-plastic bonds slide and roll at
/// a rate set by the step (any cap is exceeded at small enough dt), while a real contact's
/// thermal fluctuations are elastic and would have to climb M_c^2/(2 k_r), many kT for any
/// bond that holds at all, to yield.
#[allow(clippy::too_many_arguments)]
pub(super) fn weld_sticking_clusters(
    bonds: &mut [Bond],
    n: usize,
    (mu, mu_r): (f64, f64),
    mobilities: (&[LangevinStep], &[LangevinStep]),
    dt: f64,
    (forces, torques): (&[Vec3], &[Vec3]),
    motion: &mut StepMotion,
    scratch: &mut WeldScratch,
) {
    let WeldScratch { sticking, start, fill, edges, parent_bond, seen, relative, order, clusters, force, torque, sums } = scratch;
    // Adjacency of the sticking bonds (compressed rows).
    // The sticking bonds, read from the bonds in parallel (in order) into compact records;
    // bonds in a loop carry nothing of the rigid step: held.
    sticking.clear();
    sticking.par_extend(bonds.par_iter_mut().enumerate().filter(|(_, b)| b.sticks).map(|(index, b)| {
        b.held = true;
        (index as u32, b.i, b.j, b.offset)
    }));
    if sticking.is_empty() {
        return;
    }
    start.clear();
    start.resize(n + 1, 0);
    for &(_, i, j, _) in sticking.iter() {
        start[i as usize + 1] += 1;
        start[j as usize + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    fill.clone_from(start);
    edges.clear();
    edges.resize(start[n] as usize, Edge { bond: 0, other: 0, offset: Vec3::zeros() });
    for &(bond, i, j, offset) in sticking.iter() {
        for (end, other, offset) in [(i, j, offset), (j, i, -offset)] {
            edges[fill[end as usize] as usize] = Edge { bond, other, offset };
            fill[end as usize] += 1;
        }
    }
    for buffer in [&mut *relative, &mut *force, &mut *torque] {
        buffer.resize(n, Vec3::zeros());
    }
    sums.resize(n, DragSums::zero());
    parent_bond.resize(n, NONE);
    seen.clear();
    seen.resize(n, false);
    order.clear();
    clusters.clear();
    for root in 0..n {
        if seen[root] || start[root] == start[root + 1] {
            continue;
        }
        // Breadth-first tree: order, each particle's bond to its parent, positions relative
        // to the root through the bonds' minimum-image offsets (so unwrapped).
        let first = order.len();
        clusters.push(first);
        seen[root] = true;
        parent_bond[root] = NONE;
        relative[root] = Vec3::zeros();
        order.push(root as u32);
        let mut head = first;
        while head < order.len() {
            let k = order[head] as usize;
            head += 1;
            for e in &edges[start[k] as usize..start[k + 1] as usize] {
                let (other, offset) = (e.other as usize, e.offset);
                if !seen[other] {
                    seen[other] = true;
                    parent_bond[other] = e.bond;
                    relative[other] = relative[k] + offset;
                    order.push(other as u32);
                }
            }
        }
        for &k in &order[first + 1..] {
            bonds[parent_bond[k as usize] as usize].tree = true;
        }
    }
    clusters.push(order.len());
    // The clusters share no particle and no bond (a sticking bond joins two particles of one
    // cluster): each is welded on its own, in parallel, the same for any thread count.
    let cluster = WeldedCluster {
        mobilities,
        dt,
        coefficients: (mu, mu_r),
        loads: (forces, torques),
        tree: (&start[..], &edges[..], &parent_bond[..], &relative[..]),
    };
    let (bonds, force, torque, sums) = (Disjoint::new(bonds), Disjoint::new(force), Disjoint::new(torque), Disjoint::new(sums));
    let shared = &*motion;
    (0..clusters.len() - 1).into_par_iter().for_each(|c| {
        let members = &order[clusters[c]..clusters[c + 1]];
        // SAFETY: a cluster's particles and sticking bonds are its own (above).
        let mut own = unsafe { shared.part() };
        // SAFETY: as above.
        unsafe { cluster.weld(members, &bonds, (&force, &torque), &sums, &mut own) };
    });
}

/// What welding one cluster reads besides its members: the particles' mobilities, the step,
/// the friction and rolling-resistance coefficients, the force models' forces and torques, and
/// the spanning trees (rows of the sticking bonds, each particle's bond to its parent, positions
/// relative to its root).
struct WeldedCluster<'a> {
    mobilities: (&'a [LangevinStep], &'a [LangevinStep]),
    dt: f64,
    coefficients: (f64, f64),
    loads: (&'a [Vec3], &'a [Vec3]),
    tree: (&'a [u32], &'a [Edge], &'a [u32], &'a [Vec3]),
}

impl WeldedCluster<'_> {
    /// Welds the cluster `members` (its tree's breadth-first order) if every tree bond holds
    /// its deterministic load, else leaves its bonds to the sweeps (`weld_sticking_clusters`).
    ///
    /// # Safety
    /// Nothing else reaches the members' particles (in `motion`, `force`, `torque`, `sums`) or
    /// their sticking bonds while it runs.
    unsafe fn weld(&self, members: &[u32], bonds: &Disjoint<Bond>, (force, torque): (&Disjoint<Vec3>, &Disjoint<Vec3>), sums: &Disjoint<DragSums>, motion: &mut StepMotion) {
        let (mobilities, dt, (mu, mu_r), (forces, torques)) = (self.mobilities, self.dt, self.coefficients, self.loads);
        let (steps, rotation_steps) = mobilities;
        let (start, edges, parent_bond, relative) = self.tree;
        // SAFETY (every `get` below): the caller's; the indices are the members and their bonds.
        let bond = |e: u32| unsafe { bonds.get(e as usize) };
        if members[1..].iter().any(|&k| bond(parent_bond[k as usize]).elastic.is_some()) {
            // SAFETY: as above.
            unsafe { set_branch_mobilities(members, parent_bond, bonds, relative, mobilities, sums) };
        }
        let rows = |k: u32| &edges[start[k as usize] as usize..start[k as usize + 1] as usize];
        // A bond whose offset is not the tree's path between its ends closes a loop round the
        // periodic box: the cluster is joined to its own image and cannot turn.
        let rotates = members.iter().all(|&k| {
            rows(k).iter().all(|e| {
                let b = bond(e.bond);
                (relative[b.j as usize] - relative[b.i as usize] - b.offset).norm() < 0.5 * (b.ri + b.rj)
            })
        });
        let Some(mobility) = ClusterMobility::of(members, relative, mobilities, rotates) else { return };
        // First the deterministic loads: a cluster is welded only if every tree bond holds
        // them (loop bonds carry none). One that does not is left to the sweeps, bond by
        // bond with their caps: held bonds next to yielding ones (unbounded against bounded
        // forces) made a stalled solve leave corrections of the order of a radius.
        let det = mobility.step(
            members,
            relative,
            mobilities,
            |k| forces[k] * steps[k].displacement_per_force(),
            |k| torques[k] * rotation_steps[k].displacement_per_force(),
        );
        for &k in members {
            let k = k as usize;
            let det_moved = det.shift + det.turn.cross(&(relative[k] - mobility.centre));
            // SAFETY: as above.
            unsafe {
                *force.get(k) = (det_moved - forces[k] * steps[k].displacement_per_force()) / steps[k].displacement_per_force();
                *torque.get(k) = (det.turn - torques[k] * rotation_steps[k].displacement_per_force()) / rotation_steps[k].displacement_per_force();
            }
        }
        let mut holds = true;
        // SAFETY: as above.
        unsafe {
            for_tree_bonds(members, parent_bond, bonds, relative, (force, torque), |b, child_is_j, fs, ts| {
                let Some(n) = b.offset.try_normalize(0.0) else { return };
                let (normal, friction, rolling, twist) = tree_bond_loads(fs, ts, child_is_j, n, n, if child_is_j { b.rj } else { b.ri });
                let load = (b.strength - normal).max(0.0);
                let torque_cap = rolling_cap(mu_r, b.r_star(), load);
                // An elastic-plastic bond rolls plastically beyond M_c, and twists freely without mu_r.
                let rolling_limit = b.elastic.as_ref().map_or(torque_cap, |e| e.law.critical_moment);
                if let Some(e) = &mut b.elastic {
                    e.rolling_load = rolling;
                }
                holds &= normal <= b.strength
                    && friction.norm() <= mu * load
                    && rolling.norm() <= rolling_limit
                    && (twist.abs() <= torque_cap || mu_r == 0.0);
            });
        }
        if !holds {
            for &k in members {
                for e in rows(k) {
                    bond(e.bond).held = false;
                }
            }
            return;
        }
        let full = mobility.step(members, relative, mobilities, |k| motion.handed(k) * dt, |k| motion.rotation(k));
        for &k in members {
            let k = k as usize;
            let r = relative[k] - mobility.centre;
            let moved = full.shift + full.rotation * r - r;
            let f = (moved - motion.handed(k) * dt) / steps[k].displacement_per_force();
            let t = (full.turn - motion.rotation(k)) / rotation_steps[k].displacement_per_force();
            motion.set_rigid(k, moved / dt, full.turn, f * steps[k].velocity_per_force(), t * rotation_steps[k].velocity_per_force());
            // SAFETY: as above.
            unsafe { (*force.get(k), *torque.get(k)) = (f, t) };
        }
        // What each tree bond carries: its subtree's constraint force, and torque about the
        // child's centre.
        // SAFETY: as above.
        unsafe {
            for_tree_bonds(members, parent_bond, bonds, relative, (force, torque), |b, child_is_j, fs, ts| {
                let end = b.offset + (motion.handed(b.j as usize) - motion.handed(b.i as usize)) * dt;
                let mid = (b.offset + end) * 0.5;
                let (Some(nhat), Some(m)) = (end.try_normalize(0.0), mid.try_normalize(0.0)) else { return };
                let scale = mid.norm() / (b.ri + b.rj);
                let arm = if child_is_j {
                    b.rj * scale * turn_factor(&motion.rotation(b.j as usize))
                } else {
                    b.ri * scale * turn_factor(&motion.rotation(b.i as usize))
                };
                (b.force, b.friction, b.rolling, b.twist) = tree_bond_loads(fs, ts, child_is_j, m, nhat, arm);
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_turn_factor_series_matches_tan() {
        for phi in [1e-8, 1e-3, 0.02, 0.05, 0.0999, 0.1001, 0.3, 1.0] {
            let exact = 2.0 * (0.5f64 * phi).tan() / phi;
            let got = turn_factor(&Vec3::new(0.0, phi * 0.6, phi * 0.8));
            assert!((got - exact).abs() <= 2e-15 * exact, "phi {phi}: {got} against {exact}");
        }
    }
}
