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
//!
//! **Candidate list.** Which pairs need a ghost is decided each step from the pairs closer than
//! the search reach; finding those by a cell-list search over all particles every step cost more
//! than the rest of our step. Instead a Verlet-style list of neighbour pairs is built with the
//! reach plus a skin and rebuilt only when some particle has moved by more than half the skin
//! since the last build (so no pair can have come from beyond the listed distance to within the
//! reach: each of the two moved less than skin/2). The list only filters: every step the same
//! per-pair test as the full search decides, on the same numbers, so the ghosts are exactly
//! those the full search would give, whatever the list's history (a resumed run rebuilds it).
//! Only the listed pairs with a non-zero shift (unwrapped offset not the minimum image) are
//! tested each step. A listed pair's shift changes only when one of the two is moved by a lattice
//! vector (a join across faces): the skin is clipped so that reach + 2 skin <= half of every
//! periodic length, so a listed pair stays closer than half a box length along every axis until
//! the next build, and its minimum image moves with its offset. After a lattice move the shifted
//! pairs are picked from the neighbour list again ([`PeriodicImages::forget`]).

use crate::geom::{CellGrid, SimBox, Vec3};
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
    /// Verlet skin of the candidate list, m.
    skin: f64,
    /// Neighbour pairs `(i, j)`, `i < j`, in the order the build found them: within the reach
    /// plus the skin at the last build. Stale when `built` is false.
    neighbours: Vec<(u32, u32)>,
    /// The neighbour pairs with a non-zero shift: the ones tested each step. Stale when
    /// `shifts_stale` (a particle was moved by a lattice vector since they were picked).
    candidates: Vec<(u32, u32)>,
    built: bool,
    shifts_stale: bool,
    /// Each particle's displacement since the start (the world's) at the last build, m.
    built_at: Vec<Vec3>,
    /// Search reach at the last build, m.
    reach: f64,
    rebuilds: u64,
    /// Scratch: the keys needed this step, and wrapped positions for a build.
    needed: Vec<(u32, Shift)>,
    wrapped: Vec<Vec3>,
}

/// Relative rounding allowance of the skin test, in box lengths: wrapping and minimum images
/// round at about 1e-16 of the box; a thousand times that is still far below any skin.
const ROUNDING: f64 = 1e-13;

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
    /// (what both can move in a step plus Rapier's prediction distance). `skin`: the candidate
    /// list's Verlet skin (0 searches every step); [`PeriodicImages::update`] clips it so that
    /// the reach plus the skin stays within half of every periodic box length.
    pub fn new(sim_box: &SimBox, margin: f64, skin: f64) -> Self {
        PeriodicImages {
            sim_box: *sim_box,
            margin,
            ghosts: BTreeMap::new(),
            skin: skin.max(0.0),
            neighbours: Vec::new(),
            candidates: Vec::new(),
            built: false,
            shifts_stale: false,
            built_at: Vec::new(),
            reach: 0.0,
            rebuilds: 0,
            needed: Vec::new(),
            wrapped: Vec::new(),
        }
    }

    /// The gap within which pairs get a ghost, m.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// The candidate list's Verlet skin as given, m.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Candidate-list builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Pairs in the current neighbour list, and those of them tested each step (non-zero shift).
    pub fn list_sizes(&self) -> (usize, usize) {
        (self.neighbours.len(), self.candidates.len())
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
    /// are Rapier's translations; `displacements` each particle's displacement since the start
    /// without lattice moves (what the skin test measures); `make` builds a ghost body for
    /// particle `j` at a translation.
    pub fn update(
        &mut self,
        unwrapped: &[Vec3],
        displacements: &[Vec3],
        radii: &[f64],
        world: &mut PhysicsWorld,
        mut make: impl FnMut(usize, Vec3, &mut PhysicsWorld) -> RigidBodyHandle,
    ) {
        if !self.built || self.moved_beyond_half_skin(displacements) {
            self.build(unwrapped, displacements, radii);
        } else if self.shifts_stale {
            self.pick_shifted(unwrapped);
        }
        // The full search's test on each candidate: centre distance (wrapped, minimum image)
        // within the reach, a non-zero shift, and the gap within the margin, or within it plus
        // 20 % hysteresis for a ghost that exists (so pairs hovering at the margin do not churn).
        let reach2 = self.reach * self.reach;
        self.needed.clear();
        for &(i, j) in &self.candidates {
            let (i, j) = (i as usize, j as usize);
            let (wi, wj) = (self.sim_box.wrap(&unwrapped[i]), self.sim_box.wrap(&unwrapped[j]));
            let d = self.sim_box.minimum_image(&wi, &wj);
            if d.norm_squared() >= reach2 {
                continue;
            }
            let s = self.shift_between(&unwrapped[i], &unwrapped[j]);
            if s == [0; 3] {
                continue;
            }
            let gap = d.norm() - radii[i] - radii[j];
            let key = (j as u32, s);
            if gap < self.margin || (gap < 1.2 * self.margin && self.ghosts.contains_key(&key)) {
                self.needed.push(key);
            }
        }
        // Sorted and unique, like the keys of a BTreeMap: ghosts are made in key order.
        self.needed.sort_unstable();
        self.needed.dedup();
        let needed = &self.needed;
        self.ghosts.retain(|key, g| {
            let keep = needed.binary_search(key).is_ok();
            if !keep {
                world.remove_body(g.body);
            }
            keep
        });
        for &key in needed {
            if !self.ghosts.contains_key(&key) {
                let (j, s) = key;
                let start = unwrapped[j as usize] + self.shift_vector(&s);
                let body = make(j as usize, start, world);
                self.ghosts.insert(key, Ghost { particle: j, shift: s, body, start });
            }
        }
    }

    /// Whether some particle has moved by half the skin (less a rounding allowance) since the
    /// last build: then a pair outside the list may have come within the reach.
    fn moved_beyond_half_skin(&self, displacements: &[Vec3]) -> bool {
        let l = self.sim_box.lengths();
        let limit = 0.5 * self.skin_used() - ROUNDING * l.max();
        let limit2 = if limit > 0.0 { limit * limit } else { return true };
        displacements.iter().zip(&self.built_at).any(|(d, b)| (d - b).norm_squared() > limit2)
    }

    /// The skin clipped so that the list's reach plus one more skin stays within half of every
    /// periodic length: listed pairs then keep their minimum image until the next build (see the
    /// module doc), and the cell grid's minimum image is the only image within its cutoff.
    fn skin_used(&self) -> f64 {
        let l = self.sim_box.lengths();
        let half = (0..3).filter(|&k| self.sim_box.periodic[k]).map(|k| 0.5 * l[k]).fold(f64::INFINITY, f64::min);
        self.skin.min(0.5 * (half - self.reach)).max(0.0)
    }

    /// Lists the pairs within the reach plus the skin, and picks those with a non-zero shift.
    fn build(&mut self, unwrapped: &[Vec3], displacements: &[Vec3], radii: &[f64]) {
        self.reach = self.search_reach(radii.iter().copied().fold(0.0, f64::max));
        let cutoff = self.reach + self.skin_used();
        self.wrapped.clear();
        self.wrapped.extend(unwrapped.iter().map(|p| self.sim_box.wrap(p)));
        let grid = CellGrid::new(&self.wrapped, cutoff, Some(&self.sim_box));
        let mut neighbours = std::mem::take(&mut self.neighbours);
        neighbours.clear();
        grid.for_each_pair(&self.wrapped, cutoff, |i, j, _| neighbours.push((i as u32, j as u32)));
        self.neighbours = neighbours;
        self.built_at.clear();
        self.built_at.extend_from_slice(displacements);
        self.built = true;
        self.rebuilds += 1;
        self.pick_shifted(unwrapped);
    }

    /// The neighbour pairs whose unwrapped offset is not their minimum image.
    fn pick_shifted(&mut self, unwrapped: &[Vec3]) {
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.clear();
        candidates.extend(
            self.neighbours
                .iter()
                .filter(|&&(i, j)| self.shift_between(&unwrapped[i as usize], &unwrapped[j as usize]) != [0; 3]),
        );
        self.candidates = candidates;
        self.shifts_stale = false;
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

    /// Removes the ghosts of the particles in `moved` (their shifts change when they are moved)
    /// and, when any moved, has the next update pick the shifted pairs afresh.
    pub fn forget(&mut self, moved: &[bool], world: &mut PhysicsWorld) {
        if moved.iter().any(|&m| m) {
            self.shifts_stale = true;
        }
        self.ghosts.retain(|&(j, _), g| {
            let keep = !moved[j as usize];
            if !keep {
                world.remove_body(g.body);
            }
            keep
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};
    use std::collections::BTreeSet;

    /// The rule of the full search, by brute force over all pairs: the keys `(j, shift)` of the
    /// pairs `i < j` within the reach with a non-zero shift and a gap below the margin, or below
    /// 1.2 margins for a key in `existing`.
    fn brute_force_keys(
        b: &SimBox,
        margin: f64,
        unwrapped: &[Vec3],
        radii: &[f64],
        existing: &BTreeSet<(u32, Shift)>,
    ) -> BTreeSet<(u32, Shift)> {
        let reach = 2.0 * radii.iter().copied().fold(0.0, f64::max) + 1.2 * margin;
        let l = b.lengths();
        let mut out = BTreeSet::new();
        for i in 0..unwrapped.len() {
            for j in i + 1..unwrapped.len() {
                let (wi, wj) = (b.wrap(&unwrapped[i]), b.wrap(&unwrapped[j]));
                let image = b.minimum_image(&wi, &wj);
                if image.norm() >= reach {
                    continue;
                }
                // Shift: the lattice vector from the unwrapped offset to the minimum image.
                let d = unwrapped[j] - unwrapped[i];
                let s: Shift = std::array::from_fn(|k| ((image[k] - d[k]) / l[k]).round() as i32);
                if s == [0; 3] {
                    continue;
                }
                let gap = image.norm() - radii[i] - radii[j];
                let key = (j as u32, s);
                if gap < margin || (gap < 1.2 * margin && existing.contains(&key)) {
                    out.insert(key);
                }
            }
        }
        out
    }

    /// Updates `images` for the particles (`unwrapped` positions, `displacements`, `radii`), a
    /// ghost being a unit ball, and checks their ghosts against the brute-force rule at `step`;
    /// `reference` carries the rule's keys from step to step. Returns the ghosts' keys.
    fn update_and_check(
        images: &mut PeriodicImages,
        b: &SimBox,
        margin: f64,
        (unwrapped, displacements, radii): (&[Vec3], &[Vec3], &[f64]),
        world: &mut PhysicsWorld,
        reference: &mut BTreeSet<(u32, Shift)>,
        step: usize,
    ) -> BTreeSet<(u32, Shift)> {
        let ball = |_: usize, at: Vec3, w: &mut PhysicsWorld| {
            w.insert(RigidBodyBuilder::dynamic().translation(Vector::new(at.x, at.y, at.z)), ColliderBuilder::ball(1.0)).0
        };
        images.update(unwrapped, displacements, radii, world, ball);
        *reference = brute_force_keys(b, margin, unwrapped, radii, reference);
        let got: BTreeSet<(u32, Shift)> = images.ghosts.keys().copied().collect();
        assert_eq!(&got, reference, "step {step}");
        got
    }

    #[test]
    fn candidate_list_gives_the_ghosts_of_a_full_search_every_step() {
        // 400 spheres of radius 1 at 6 % in a periodic cube, Gaussian steps of 0.02 per axis:
        // many pairs cross faces (unwrapped offsets drift from minimum images) within 600 steps.
        let (n, r, sigma) = (400, 1.0, 0.02);
        let l = 30.0;
        let b = SimBox { lo: Vec3::zeros(), hi: Vec3::new(l, l, l), periodic: [true; 3] };
        let margin = 17.0 * sigma;
        let mut images = PeriodicImages::new(&b, margin, 40.0 * sigma);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let radii: Vec<f64> = (0..n).map(|k| r * (0.8 + 0.4 * (k % 5) as f64 / 4.0)).collect();
        // Start near a corner-heavy spread so ghosts are needed from the first steps.
        let mut unwrapped: Vec<Vec3> = (0..n)
            .map(|k| Vec3::new((k % 20) as f64 * 1.5 - 1.0, ((k / 20) % 20) as f64 * 1.5 - 1.0, (k % 7) as f64 * 4.3))
            .collect();
        let mut displacements = vec![Vec3::zeros(); n];
        let mut world = PhysicsWorld::new();
        let mut reference = BTreeSet::new();
        let (mut steps_with_ghosts, steps) = (0, 600);
        for step in 0..steps {
            let got = update_and_check(&mut images, &b, margin, (&unwrapped, &displacements, &radii), &mut world, &mut reference, step);
            assert_eq!(world.bodies.len(), images.len(), "bodies of removed ghosts are removed");
            steps_with_ghosts += usize::from(!got.is_empty());
            for k in 0..n {
                let dx = Vec3::from_fn(|_, _| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    sigma * z
                });
                unwrapped[k] += dx;
                displacements[k] += dx;
            }
            // Now and then a particle is moved by a lattice vector, as a join across faces does.
            if step % 97 == 50 {
                let mut moved = vec![false; n];
                let k = step % n;
                unwrapped[k].x += l;
                moved[k] = true;
                images.forget(&moved, &mut world);
                reference.retain(|&(j, _)| j as usize != k);
            }
        }
        assert!(steps_with_ghosts > steps / 2, "the test exercised ghosts in {steps_with_ghosts} steps");
        // The list must actually be reused: 40 sigma of skin lasts about (40/(2*4.3))^2 = 20 steps
        // for the farthest of 400 particles (joins only re-pick the shifted pairs).
        let builds = images.rebuilds();
        assert!((10..=steps as u64 / 5).contains(&builds), "{builds} builds in {steps} steps");
    }

    #[test]
    fn a_pair_approaching_from_beyond_the_list_gets_its_ghost_when_it_needs_it() {
        // Reach 2.6 (2 radii + 1.2 margins), skin 4: the list holds pairs within 6.6. Particle 1
        // starts 7 away across the x face (not listed) and closes by 1.2 per step: it has moved
        // past half the skin after two steps (4.6 away, listed at that rebuild) and needs its
        // ghost from gap < 0.5 (distance 2.2, step 4). A list rebuilt later would miss it.
        let l = 40.0;
        let b = SimBox { lo: Vec3::zeros(), hi: Vec3::new(l, l, l), periodic: [true; 3] };
        let margin = 0.5;
        let mut images = PeriodicImages::new(&b, margin, 4.0);
        let radii = vec![1.0; 2];
        let mut unwrapped = vec![Vec3::new(1.0, 20.0, 20.0), Vec3::new(1.0 - 7.0 + l, 20.0, 20.0)];
        let mut displacements = vec![Vec3::zeros(); 2];
        let mut world = PhysicsWorld::new();
        let mut reference = BTreeSet::new();
        let mut ghost_steps = Vec::new();
        for step in 0..6 {
            let got = update_and_check(&mut images, &b, margin, (&unwrapped, &displacements, &radii), &mut world, &mut reference, step);
            if !got.is_empty() {
                ghost_steps.push(step);
            }
            unwrapped[1].x += 1.2;
            displacements[1].x += 1.2;
        }
        // Distances 7, 5.8, 4.6, 3.4, 2.2, 1.0: ghost at gap -0.2 and below 0.5.
        assert_eq!(ghost_steps, vec![4, 5]);
        assert_eq!(images.rebuilds(), 3, "builds at steps 0, 2 and 4");
    }

    #[test]
    fn a_skin_the_box_cannot_hold_is_clipped_and_the_list_rebuilt_every_step() {
        // Half the box (2.6) is the reach (2 radii + 1.2 margins): no skin fits, so the list is
        // rebuilt every step. Particle 1 walks away along x until the pair meets the other way
        // round, through the face: a ghost appears at offset 2.7 (gap 0.5 across the face).
        let b = SimBox { lo: Vec3::zeros(), hi: Vec3::new(5.2, 5.2, 5.2), periodic: [true; 3] };
        let margin = 0.5;
        let mut images = PeriodicImages::new(&b, margin, 10.0);
        let radii = vec![1.0; 2];
        let mut unwrapped = vec![Vec3::new(0.1, 2.0, 2.0), Vec3::new(2.5, 2.0, 2.0)];
        let mut displacements = vec![Vec3::zeros(); 2];
        let mut world = PhysicsWorld::new();
        let mut reference = BTreeSet::new();
        for step in 0..20 {
            update_and_check(&mut images, &b, margin, (&unwrapped, &displacements, &radii), &mut world, &mut reference, step);
            unwrapped[1].x += 0.02;
            displacements[1].x += 0.02;
        }
        assert_eq!(images.rebuilds(), 20, "no skin fits: a build every step");
        assert!(!reference.is_empty());
    }
}
