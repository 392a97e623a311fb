//! Exact projection of the bond solve's normal constraints, for the steps whose Gauss-Seidel
//! sweeps did not converge ([`super::SurfaceForces::hold_bonds`]).
//!
//! Gauss-Seidel passes a correction along a chain of bonds one bond per sweep: its error on a
//! branched aggregate of N particles falls by about 1 - c/N^2 per sweep, so 60 sweeps leave
//! bonds of an aggregate of a hundred cells open by a good part of a Brownian step. With
//! rolling resistance the cluster starts the sweeps moved rigidly
//! ([`super::bond_solve`]'s weld) and little is left to pass on; with free rolling there is no
//! rigid start, and on the main example's scene (300 cells, 35 % area, rolling_friction 0) 1990
//! of 2000 steps ended unconverged and lost 5511 bonds, 1333 of them opened beyond 10 nm by one
//! step (`h_c` is 0.19 nm), which the analysis then counted as broken aggregates (22 Dec 2026).
//!
//! Here the normal constraints, whose forces act along the line of centres and so move only
//! translations, are solved together: Newton iterations on the end-of-step centre distances,
//! each a linear system J M J^T x = g over the active constraints (J the unit normals, M the
//! particles' displacements per force), solved by conjugate gradients with the Jacobi
//! preconditioner, matrix-free, in O(constraints) per iteration and at most a few times the
//! aggregate's size in iterations, with loops of bonds handled as well as trees.
//!
//! A constraint is active when its end distance is outside its range [min_length, max_length],
//! or when it sits at a bound holding a force of that bound's sign (one row per pair). A row
//! whose solution would leave its force's bounds (a guard pulling; a bond that does not hold at
//! any load pulled past its strength, which then opens) is let go and the rest solved again.
//! A small compliance keeps the rows that depend on each other (a hexagonally packed planar
//! patch) from driving their forces apart; the projection's forces are not added to the
//! constraints' own, which warm-start the next step.
//!
//! Measured on the example scene, bonds lost between consecutive steps (a bonded pair not
//! bonded a step later; no bond of that scene can break physically): 277 in its first 600
//! steps before, none in 800 after (`tests/bond_projection.rs`); over all 6250 steps 82 600
//! before and none after (the same count by a throwaway probe, 22 Dec 2026). Cost: the
//! projection was ~10 % of the step's CPU in a profile of that scene (perf, 3000 steps); the
//! rest of the bond solve (the 60 Gauss-Seidel sweeps of friction, which still stop
//! unconverged on nearly every step) is most of it.

use super::bond_solve::{Bond, StepMotion};
use crate::geom::{UnionFind, Vec3};
use crate::theory::langevin::LangevinStep;

/// Newton iterations at most: the normals turn by a Brownian step over a centre distance
/// (~2.5e-2 rad), so each iteration cuts the error by about that factor.
const MAX_NEWTON: usize = 12;

/// Largest violation left, as a fraction of a constraint's bond gap (0.19 pm for h_c = 0.19 nm).
pub(super) const PROJECTION_TOLERANCE: f64 = 1e-3;

/// Largest displacement a Newton iteration may ask of a pair, as a multiple of the largest
/// violation it corrects: a chain moved as a whole to close one bond needs about 1. With
/// [`REGULARIZATION`] a linear solve amplifies by at most about 1 / (2 sqrt(2e-7)) = 1.1e3, so
/// this catches mainly a non-finite solve (the bent chain in the tests reaches 476).
const MAX_AMPLIFICATION: f64 = 1e3;

/// Compliance added to each row, as a fraction of its diagonal: rows that depend on each other
/// (a planar cluster packed hexagonally has more contacts than internal motions) make J M J^T
/// singular, and with violations the rows cannot all meet, the forces along the dependence
/// would grow without bound. The softest motions of a branched aggregate of 400 bonds sit near
/// pi^2/400^2 = 6e-5 of the diagonal, well above it.
const REGULARIZATION: f64 = 1e-7;

/// A Newton iteration leaving its largest violation more than this many times what it found is
/// undone, and the projection stops.
const DIVERGED: f64 = 4.0;

/// Conjugate gradients stop at this residual, relative to the largest force asked for.
const CG_TOLERANCE: f64 = 1e-6;

/// Re-solves after letting go of the rows beyond their bounds, at most.
const MAX_RELEASES: usize = 4;

/// Buffers kept between steps, so that a projection does not allocate.
#[derive(Debug, Default)]
pub(super) struct ProjectionScratch {
    active: Vec<u32>,
    pairs: rustc_hash::FxHashSet<(u32, u32)>,
    normal: Vec<Vec3>,
    /// Per active constraint: violation g, solution x and the CG vectors.
    g: Vec<f64>,
    x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    ap: Vec<f64>,
    diagonal: Vec<f64>,
    /// Per constraint: the force this projection added (N). Kept apart from the constraint's own
    /// force, which warm-starts the next step: forces along a dependence of the rows cancel on
    /// every particle now, and would not once a pair of them is gone.
    added: Vec<f64>,
    /// The last Newton iteration's forces: constraint, force vector on i, its size (N).
    applied: Vec<(u32, Vec3, f64)>,
    /// Per particle: displacement of a trial force set (m), and the groups the active rows
    /// join (only the rows' particles are reset and used).
    shift: Vec<Vec3>,
    groups_of: UnionFind,
    /// The active set's rows before [`group_rows`] sorts them (kept to reuse their buffers).
    unsorted: (Vec<u32>, Vec<Vec3>, Vec<f64>),
    /// (group root, row) of the active rows, sorted; where each group's rows start.
    order: Vec<(u32, u32)>,
    groups: Vec<u32>,
}

/// What a projection did: Newton iterations, CG iterations in all, and the largest violation
/// left (in units of the constraint's bond gap).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Projection {
    pub(super) newton: usize,
    pub(super) cg: usize,
    pub(super) worst: f64,
}

/// The constraints of one solve: the bonds, then the non-penetration guards, numbered on.
pub(super) struct Constraints<'a> {
    pub(super) bonds: &'a [Bond],
    pub(super) guards: &'a [Bond],
    /// Per constraint, whether the projection takes it (`None`: all). Those left out must share
    /// no particle with those taken (whole islands of the sweeps, `super::sweep_islands`).
    pub(super) taken: Option<&'a [bool]>,
}

impl Constraints<'_> {
    fn len(&self) -> usize {
        self.bonds.len() + self.guards.len()
    }

    fn get(&self, c: usize) -> &Bond {
        if c < self.bonds.len() { &self.bonds[c] } else { &self.guards[c - self.bonds.len()] }
    }
}

/// Projects the end-of-step motion onto the normal constraints of `constraints`, adding the
/// forces to `motion` (module doc). `steps` are the particles' translational Langevin steps.
pub(super) fn project_normals(constraints: Constraints, steps: &[LangevinStep], dt: f64, motion: &mut StepMotion, scratch: &mut ProjectionScratch) -> Projection {
    let mut outcome = Projection::default();
    if scratch.shift.len() < motion.len() {
        scratch.shift.resize(motion.len(), Vec3::zeros());
        scratch.groups_of = UnionFind::new(motion.len());
    }
    scratch.added.clear();
    scratch.added.resize(constraints.len(), 0.0);
    let mut worst = collect_active(&constraints, motion, dt, scratch);
    for newton in 0..MAX_NEWTON {
        outcome.newton = newton;
        if worst <= PROJECTION_TOLERANCE || scratch.active.is_empty() {
            break;
        }
        // Rows whose force the solution would take beyond its bounds (a guard pulling, a bond
        // pulled past its strength) are let go and the rest solved again: clamped instead, a
        // force would break the cancellation of the forces along a dependence of the rows.
        outcome.cg += solve(&constraints, steps, scratch);
        for _ in 0..MAX_RELEASES {
            if !release_beyond_bounds(&constraints, scratch) || scratch.active.is_empty() {
                break;
            }
            outcome.cg += solve(&constraints, steps, scratch);
        }
        // A solution that moves particles by far more than the pairs are asked to move is a
        // system the rows do not determine: not used.
        let asked = scratch.g.iter().map(|g| g.abs()).fold(0.0, f64::max);
        scratch.p.copy_from_slice(&scratch.x);
        apply_operator(&constraints, steps, scratch, 0..scratch.active.len());
        let moved = scratch.active.iter().map(|&c| {
            let b = constraints.get(c as usize);
            scratch.shift[b.i as usize].norm().max(scratch.shift[b.j as usize].norm())
        }).fold(0.0, f64::max);
        if moved.is_nan() || moved > MAX_AMPLIFICATION * asked {
            break;
        }
        scratch.applied.clear();
        for (a, &c) in scratch.active.iter().enumerate() {
            let delta = scratch.x[a];
            if delta != 0.0 {
                scratch.added[c as usize] += delta;
                scratch.applied.push((c, scratch.normal[a] * delta, delta));
                push_pair(constraints.get(c as usize), scratch.normal[a] * delta, steps, dt, motion);
            }
        }
        let next = collect_active(&constraints, motion, dt, scratch);
        // A step may press a pair not yet in the active set (a guard): the next iteration takes
        // it in. One that leaves things far worse is undone.
        if next > DIVERGED * worst {
            for &(c, f, delta) in &scratch.applied {
                scratch.added[c as usize] -= delta;
                push_pair(constraints.get(c as usize), -f, steps, dt, motion);
            }
            break;
        }
        worst = next;
    }
    outcome.worst = worst;
    outcome
}

/// Drops from the active set the rows whose total force with the solution x would leave its
/// bounds: a guard only pushes; a bond pushes or pulls up to its strength (or any force while
/// it holds at any load). A bond's range [min_length, max_length] is within 40 pm (sticking)
/// or a point (closing): it is held to a length either way.
/// Returns whether it dropped any (x is then stale).
fn release_beyond_bounds(constraints: &Constraints, s: &mut ProjectionScratch) -> bool {
    let mut kept = 0;
    for a in 0..s.active.len() {
        let c = s.active[a] as usize;
        let b = constraints.get(c);
        let most = if b.held { f64::INFINITY } else { b.strength };
        if b.force + s.added[c] + s.x[a] > most {
            continue;
        }
        s.active[kept] = s.active[a];
        s.normal[kept] = s.normal[a];
        s.g[kept] = s.g[a];
        kept += 1;
    }
    let dropped = kept < s.active.len();
    s.g.truncate(kept);
    s.active.truncate(kept);
    s.normal.truncate(kept);
    dropped
}

/// Adds the cohesive force `f` (along i to j, N) to the pair of `b`: on i, and its opposite on j.
fn push_pair(b: &Bond, f: Vec3, steps: &[LangevinStep], dt: f64, motion: &mut StepMotion) {
    motion.push(b.i as usize, f, &steps[b.i as usize], dt);
    motion.push(b.j as usize, -f, &steps[b.j as usize], dt);
}

/// Fills the active set with its unit normals and violations (m, against the bound each is held
/// to) at the current motion;
/// returns the largest violation in units of the bond gap.
fn collect_active(constraints: &Constraints, motion: &StepMotion, dt: f64, s: &mut ProjectionScratch) -> f64 {
    s.active.clear();
    s.normal.clear();
    s.g.clear();
    s.pairs.clear();
    let mut worst = 0.0f64;
    for c in 0..constraints.len() {
        if constraints.taken.is_some_and(|taken| !taken[c]) {
            continue;
        }
        let b = constraints.get(c);
        let end = b.offset + (motion.handed(b.j as usize) - motion.handed(b.i as usize)) * dt;
        let length = end.norm();
        if length == 0.0 {
            continue;
        }
        let near = PROJECTION_TOLERANCE * b.bond_gap;
        let can_pull = b.strength > 0.0;
        // Held at max_length by cohesion, or at min_length by repulsion.
        let target = if can_pull && length > b.max_length {
            worst = worst.max((length - b.max_length) / b.bond_gap);
            b.max_length
        } else if length < b.min_length {
            worst = worst.max((b.min_length - length) / b.bond_gap);
            b.min_length
        } else if can_pull && b.force + s.added[c] > 0.0 && length >= b.max_length - near {
            b.max_length
        } else if b.force + s.added[c] < 0.0 && length <= b.min_length + near {
            b.min_length
        } else {
            continue;
        };
        // One row per pair: a second constraint on a pair (a guard beside its bond, a capture
        // beside a watch guard) would make the system singular, its two forces growing apart.
        if !s.pairs.insert((b.i, b.j)) {
            continue;
        }
        s.active.push(c as u32);
        s.normal.push(end / length);
        s.g.push(length - target);
    }
    worst
}

/// Solves (J M J^T + compliance) x = g over the active set (x: cohesive force increments, N),
/// one connected group of rows at a time (an aggregate's take as many iterations as its size
/// needs, not the largest one's), by Jacobi-preconditioned conjugate gradients; returns the
/// iterations taken. Reorders the active set so that each group is contiguous.
fn solve(constraints: &Constraints, steps: &[LangevinStep], s: &mut ProjectionScratch) -> usize {
    group_rows(constraints, s);
    let n = s.active.len();
    for v in [&mut s.x, &mut s.r, &mut s.z, &mut s.p, &mut s.ap, &mut s.diagonal] {
        v.clear();
        v.resize(n, 0.0);
    }
    for (a, &c) in s.active.iter().enumerate() {
        let b = constraints.get(c as usize);
        s.diagonal[a] = (steps[b.i as usize].displacement_per_force() + steps[b.j as usize].displacement_per_force()) * (1.0 + REGULARIZATION);
    }
    let mut iterations = 0;
    for k in 0..s.groups.len().saturating_sub(1) {
        let rows = s.groups[k] as usize..s.groups[k + 1] as usize;
        iterations += solve_group(constraints, steps, s, rows);
    }
    iterations
}

/// Sorts the active rows by the connected group of particles they join, and records where each
/// group starts in `groups` (closed by the row count).
fn group_rows(constraints: &Constraints, s: &mut ProjectionScratch) {
    for &c in &s.active {
        let b = constraints.get(c as usize);
        s.groups_of.isolate(b.i as usize);
        s.groups_of.isolate(b.j as usize);
    }
    for &c in &s.active {
        let b = constraints.get(c as usize);
        s.groups_of.union(b.i as usize, b.j as usize);
    }
    s.order.clear();
    for (a, &c) in s.active.iter().enumerate() {
        let root = s.groups_of.find(constraints.get(c as usize).i as usize);
        s.order.push((root as u32, a as u32));
    }
    s.order.sort_unstable();
    s.groups.clear();
    // The rows in their old order move to the spare buffers, and come back sorted.
    let old = &mut s.unsorted;
    std::mem::swap(&mut old.0, &mut s.active);
    std::mem::swap(&mut old.1, &mut s.normal);
    std::mem::swap(&mut old.2, &mut s.g);
    s.active.clear();
    s.normal.clear();
    s.g.clear();
    let mut last = u32::MAX;
    for (k, &(root, a)) in s.order.iter().enumerate() {
        if root != last {
            s.groups.push(k as u32);
            last = root;
        }
        let a = a as usize;
        s.active.push(old.0[a]);
        s.normal.push(old.1[a]);
        s.g.push(old.2[a]);
    }
    s.groups.push(s.order.len() as u32);
}

/// Conjugate gradients over the contiguous `rows` of one group (see [`solve`]).
fn solve_group(constraints: &Constraints, steps: &[LangevinStep], s: &mut ProjectionScratch, rows: std::ops::Range<usize>) -> usize {
    let scale = rows.clone().map(|a| (s.g[a] / s.diagonal[a]).abs()).fold(0.0, f64::max);
    if scale == 0.0 {
        return 0;
    }
    for a in rows.clone() {
        s.r[a] = s.g[a];
        s.z[a] = s.r[a] / s.diagonal[a];
        s.p[a] = s.z[a];
    }
    let dot = |u: &[f64], v: &[f64]| -> f64 { rows.clone().map(|a| u[a] * v[a]).sum() };
    let mut rz = dot(&s.r, &s.z);
    let limit = 4 * rows.len() + 20;
    for it in 0..limit {
        apply_operator(constraints, steps, s, rows.clone());
        let pap = dot(&s.p, &s.ap);
        if pap <= 0.0 || !pap.is_finite() {
            return it;
        }
        let alpha = rz / pap;
        let mut largest = 0.0f64;
        for a in rows.clone() {
            s.x[a] += alpha * s.p[a];
            s.r[a] -= alpha * s.ap[a];
            s.z[a] = s.r[a] / s.diagonal[a];
            largest = largest.max(s.z[a].abs());
        }
        // The residual as a force: converged when it is a millionth of the largest asked for
        // (the Newton iterations take up what is left).
        if largest <= CG_TOLERANCE * scale {
            return it + 1;
        }
        let rz_next = dot(&s.r, &s.z);
        let beta = rz_next / rz;
        rz = rz_next;
        for a in rows.clone() {
            s.p[a] = s.z[a] + beta * s.p[a];
        }
    }
    limit
}

/// ap = (J M J^T + compliance) p over `rows`: the shortening of each of those constraints'
/// centre distance when each carries the cohesive force p.
fn apply_operator(constraints: &Constraints, steps: &[LangevinStep], s: &mut ProjectionScratch, rows: std::ops::Range<usize>) {
    for a in rows.clone() {
        let b = constraints.get(s.active[a] as usize);
        s.shift[b.i as usize] = Vec3::zeros();
        s.shift[b.j as usize] = Vec3::zeros();
    }
    for a in rows.clone() {
        let b = constraints.get(s.active[a] as usize);
        let f = s.normal[a] * s.p[a];
        s.shift[b.i as usize] += f * steps[b.i as usize].displacement_per_force();
        s.shift[b.j as usize] -= f * steps[b.j as usize].displacement_per_force();
    }
    for a in rows {
        let b = constraints.get(s.active[a] as usize);
        s.ap[a] = s.normal[a].dot(&(s.shift[b.i as usize] - s.shift[b.j as usize])) + REGULARIZATION * s.diagonal[a] * s.p[a];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    const A: f64 = 0.5e-6;
    const DT: f64 = 6.4e-4;
    const GAP: f64 = 0.19e-9;

    /// A cell's translational step in water at 25 C (a = 0.5 um, 1080 kg/m^3).
    fn cell_step() -> LangevinStep {
        let mass = 4.0 / 3.0 * std::f64::consts::PI * A.powi(3) * 1080.0;
        LangevinStep::new(mass, 6.0 * std::f64::consts::PI * 0.89e-3 * A, 4.1e-21, DT)
    }

    /// Bonds held at contact (closing: min = max = 2a) between `pairs` of particles at `centres`.
    fn bonds(centres: &[Vec3], pairs: &[(usize, usize)]) -> Vec<Bond> {
        pairs.iter().map(|&(i, j)| Bond::new((i as u32, j as u32), (A, A), centres[j] - centres[i], 1e-8, GAP, (2.0 * A, 2.0 * A))).collect()
    }

    /// Runs the projection on free displacements `free` (m) of cells bonded at contact along
    /// `pairs`, with `guards`; returns the projected displacements and what it reported.
    fn project_guarded(centres: &[Vec3], pairs: &[(usize, usize)], guards: &[Bond], free: &[Vec3]) -> (Vec<Vec3>, Projection) {
        let n = centres.len();
        let steps = vec![cell_step(); n];
        let b = bonds(centres, pairs);
        let mut handed: Vec<Vec3> = free.iter().map(|u| u / DT).collect();
        let (mut v, mut r, mut w) = (vec![Vec3::zeros(); n], vec![Vec3::zeros(); n], vec![Vec3::zeros(); n]);
        let mut motion = StepMotion::new(&mut handed, &mut v, &mut r, &mut w);
        let done = project_normals(Constraints { bonds: &b, guards, taken: None }, &steps, DT, &mut motion, &mut ProjectionScratch::default());
        ((0..n).map(|k| motion.handed(k) * DT).collect(), done)
    }

    /// [`project_guarded`] without guards.
    fn project(centres: &[Vec3], pairs: &[(usize, usize)], free: &[Vec3]) -> (Vec<Vec3>, Projection) {
        project_guarded(centres, pairs, &[], free)
    }

    /// A straight chain of 200 touching cells pulled along its axis by random steps of up to
    /// 10 nm: held at contact, it can only move as a whole, and with equal mobilities the
    /// closed form is every cell moving by the mean free step. Gauss-Seidel passes a correction
    /// one bond per sweep and would need of order 200^2 sweeps. The tolerance is what the
    /// projection promises per bond (1e-3 of the bond gap) summed along the chain.
    #[test]
    fn a_long_chain_moves_as_a_whole_by_the_mean_step() {
        let n = 200;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let centres: Vec<Vec3> = (0..n).map(|k| Vec3::new(2.0 * A * k as f64, 0.0, 0.0)).collect();
        let pairs: Vec<(usize, usize)> = (0..n - 1).map(|k| (k, k + 1)).collect();
        let free: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.random_range(-10e-9..10e-9), 0.0, 0.0)).collect();
        let mean = free.iter().map(|u| u.x).sum::<f64>() / n as f64;
        let (moved, done) = project(&centres, &pairs, &free);
        assert!(done.worst <= PROJECTION_TOLERANCE, "{done:?}");
        let tolerance = n as f64 * PROJECTION_TOLERANCE * GAP;
        for (k, u) in moved.iter().enumerate() {
            assert!((u.x - mean).abs() < tolerance, "cell {k}: {:e} against the mean {mean:e} ({done:?})", u.x);
        }
        let moved_mean = moved.iter().map(|u| u.x).sum::<f64>() / n as f64;
        assert!((moved_mean - mean).abs() < 1e-12 * mean.abs().max(1e-9), "internal forces moved the chain's centre");
    }

    /// Constraints that cannot all be met: three cells in a row bonded at contact (A-B, B-C)
    /// and a guard that keeps A and C 10 nm further apart than the bonds allow. The projection
    /// must not chase them (no cell moved by more than the 10 nm the rows disagree by, nothing
    /// non-finite), and says it left a violation (measured: the guard is met, A and C pushed
    /// 5 nm out each, the bonds left 5 nm open).
    #[test]
    fn contradicting_constraints_are_left_violated_not_chased() {
        let centres = [Vec3::zeros(), Vec3::new(2.0 * A, 0.0, 0.0), Vec3::new(4.0 * A, 0.0, 0.0)];
        let guard = Bond::new((0, 2), (A, A), centres[2] - centres[0], 0.0, GAP, (4.0 * A + 10e-9, f64::INFINITY));
        let free = [Vec3::new(1e-9, 0.0, 0.0), Vec3::zeros(), Vec3::new(-1e-9, 0.0, 0.0)];
        let (moved, done) = project_guarded(&centres, &[(0, 1), (1, 2)], &[guard], &free);
        assert!(done.worst > PROJECTION_TOLERANCE, "{done:?}");
        for (k, u) in moved.iter().enumerate() {
            assert!(u.iter().all(|c| c.is_finite()) && u.norm() <= 1.01e-8, "cell {k} moved by {u:?} ({done:?})");
        }
    }

    /// Rows the geometry barely determines: three cells bonded at contact (A-B, B-C) bent by
    /// 0.2 nm out of line, and a guard asking A-C 10 pm longer. Straightening the chain gains
    /// A-C only 2 y0 / (2a) = 4e-4 per unit of B's sideways motion, so meeting all three rows
    /// exactly would move B by about 25 nm, and each Newton iteration's linearisation is off by
    /// more than it corrects. The projection must stay bounded: no cell moved by more than the
    /// 10 nm that 1000 times the 10 pm asked allows, nothing non-finite, and no larger violation
    /// left than it found (measured: B moved 0.12 nm, A and C 0.06 nm, and the projection stopped
    /// at its fourth iteration with 0.026 of the bond gap left, from 0.053).
    #[test]
    fn rows_the_geometry_barely_determines_are_not_chased() {
        let y0 = 0.2e-9;
        let half = ((2.0 * A).powi(2) - y0 * y0).sqrt();
        let centres = [Vec3::zeros(), Vec3::new(half, y0, 0.0), Vec3::new(2.0 * half, 0.0, 0.0)];
        let asked = 10e-12;
        let guard = Bond::new((0, 2), (A, A), centres[2] - centres[0], 0.0, GAP, (2.0 * half + asked, f64::INFINITY));
        let (moved, done) = project_guarded(&centres, &[(0, 1), (1, 2)], &[guard], &[Vec3::zeros(); 3]);
        assert!(done.worst <= asked / GAP + 1e-12, "{done:?}");
        for (k, u) in moved.iter().enumerate() {
            assert!(u.iter().all(|c| c.is_finite()) && u.norm() <= MAX_AMPLIFICATION * asked, "cell {k} moved by {u:?} ({done:?})");
        }
    }

    /// A hexagonal patch of 37 touching cells in the plane has 90 contacts and 71 internal
    /// motions: its rows depend on each other, and held at contact it can only move rigidly.
    /// With equal mobilities the closed form is the least-squares rigid motion of the free
    /// steps (mean translation; rotation sum r x u / sum r^2 about the centroid). Steps of up
    /// to 1 nm turn it by ~2e-4 rad, so the linear closed form is exact to ~1e-13 m; the
    /// tolerance, 1 pm, is five times the projection's tolerance per bond.
    #[test]
    fn an_over_constrained_planar_patch_moves_rigidly() {
        let mut centres = Vec::new();
        for q in -3i32..=3 {
            for r in -3i32..=3 {
                if (q + r).abs() <= 3 {
                    centres.push(Vec3::new(2.0 * A * (q as f64 + 0.5 * r as f64), 2.0 * A * (0.75f64.sqrt() * r as f64), 0.0));
                }
            }
        }
        let n = centres.len();
        let mut pairs = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if ((centres[j] - centres[i]).norm() - 2.0 * A).abs() < 1e-12 {
                    pairs.push((i, j));
                }
            }
        }
        assert_eq!((n, pairs.len()), (37, 90));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let free: Vec<Vec3> = (0..n).map(|_| Vec3::new(rng.random_range(-1e-9..1e-9), rng.random_range(-1e-9..1e-9), 0.0)).collect();
        let centroid = centres.iter().sum::<Vec3>() / n as f64;
        let mean = free.iter().sum::<Vec3>() / n as f64;
        let (mut torque, mut inertia) = (0.0, 0.0);
        for (c, u) in centres.iter().zip(&free) {
            let r = c - centroid;
            torque += r.x * (u.y - mean.y) - r.y * (u.x - mean.x);
            inertia += r.norm_squared();
        }
        let omega = torque / inertia;
        let (moved, done) = project(&centres, &pairs, &free);
        assert!(done.worst <= PROJECTION_TOLERANCE, "{done:?}");
        for (k, (c, u)) in centres.iter().zip(&moved).enumerate() {
            let r = c - centroid;
            let rigid = mean + Vec3::new(-omega * r.y, omega * r.x, 0.0);
            assert!((u - rigid).norm() < 1e-12, "cell {k}: {u:?} against the rigid motion {rigid:?} ({done:?})");
        }
    }
}
