//! Aggregates with known structure, for tests, benchmarks and validation: a tunable fractal
//! generator and deterministic builders. Every aggregate is made of equal primaries of radius
//! `radius` that touch exactly (centre distance 2 radius, to round-off) and never overlap.
//! Planar (2D) aggregates lie in z = 0.
//!
//! The tunable generator is particle-cluster aggregation in the manner of Filippov, Zurita and
//! Rosner (J. Colloid Interface Sci. 229, 2000, 261) and FracVAL (Moran et al., Comput. Phys.
//! Commun. 239, 2019, 225): particle N+1 is put at exactly the distance from the centre of mass
//! that makes the new radius of gyration obey N+1 = k_f (R_g/a)^D_f, touching one particle and
//! overlapping none. [`tunable_cluster_aggregate`] joins such seed clusters two at a time at the
//! distance that keeps the relation (Filippov's cluster-cluster variant). The radius of gyration here is that of the centres (point masses), the
//! convention of [`crate::analysis::structure`]'s `radius_of_gyration` column and of the
//! ensemble fit.

use std::collections::HashMap;

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::Error;
use crate::geom::{Dim, Vec3};
use crate::snapshot::ParticleSet;

/// A prescribed mass-radius relation N = k_f (R_g/a)^D_f.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TunableFractal {
    pub dim: Dim,
    /// D_f; must be below the dimension (2 or 3) and at least 1.
    pub fractal_dimension: f64,
    /// k_f.
    pub prefactor: f64,
    /// Primary particle radius a.
    pub radius: f64,
}

/// Tries per aggregate before giving up (a try fails when no touching, non-overlapping place
/// exists at the required distance).
const MAX_RESTARTS: usize = 200;
/// Random positions tried on each candidate's circle of allowed places (3D).
const ANGLES_PER_CANDIDATE: usize = 24;

/// Grows one aggregate of `n` particles obeying `target` exactly from the third particle on
/// (the first two touch, so R_g = a at N = 2 whatever k_f and D_f say).
///
/// Where the prescribed R_g is out of reach of a small aggregate (three touching particles have
/// R_g <= sqrt(8/3) a) the particle goes as far out as contact allows and later steps return to
/// the relation; for the literature values (3D 1.8/1.3, 2D 1.45/1.1) it holds from N = 10 on.
/// Cost O(N^2) (every step scans all particles for candidates): about 0.05 s at N = 600.
///
/// Errors ([`Error::Input`]) when the parameters are out of range, or ([`Error::Runtime`])
/// when no placement was found in `MAX_RESTARTS` tries (very low D_f with large k_f).
pub fn tunable_aggregate(
    n: usize,
    target: &TunableFractal,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Vec3>, Error> {
    let d = target.dim.count() as f64;
    let valid = (1.0..d).contains(&target.fractal_dimension)
        && target.prefactor > 0.0
        && target.radius > 0.0;
    if !valid {
        return Err(Error::Input(format!(
            "tunable aggregate: need 1 <= D_f < {d}, k_f > 0 and radius > 0, got D_f = {}, k_f = {}, radius = {}",
            target.fractal_dimension, target.prefactor, target.radius
        )));
    }
    for _ in 0..MAX_RESTARTS {
        if let Some(p) = try_grow(n, target, rng) {
            return Ok(p);
        }
    }
    Err(Error::Runtime(format!(
        "tunable aggregate: no placement found for N = {n}, D_f = {}, k_f = {} after {MAX_RESTARTS} tries",
        target.fractal_dimension, target.prefactor
    )))
}

/// Random unit vector in the plane (2D) or in space (3D).
fn random_direction(dim: Dim, rng: &mut ChaCha8Rng) -> Vec3 {
    match dim {
        Dim::Two => {
            let phi = rng.random::<f64>() * std::f64::consts::TAU;
            Vec3::new(phi.cos(), phi.sin(), 0.0)
        }
        Dim::Three => {
            let z = 2.0 * rng.random::<f64>() - 1.0;
            let phi = rng.random::<f64>() * std::f64::consts::TAU;
            let s = (1.0 - z * z).sqrt();
            Vec3::new(s * phi.cos(), s * phi.sin(), z)
        }
    }
}

/// Centres binned in cells of one diameter, for overlap checks while growing.
struct GrowthGrid {
    edge: f64,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl GrowthGrid {
    fn key(&self, p: &Vec3) -> [i64; 3] {
        std::array::from_fn(|k| (p[k] / self.edge).floor() as i64)
    }
    fn insert(&mut self, p: &Vec3, i: usize) {
        self.cells.entry(self.key(p)).or_default().push(i as u32);
    }
    /// True when `p` is closer than `min_dist` to any stored centre.
    fn overlaps(&self, positions: &[Vec3], p: &Vec3, min_dist: f64) -> bool {
        let k = self.key(p);
        let md2 = min_dist * min_dist;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(c) = self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        if c.iter()
                            .any(|&j| (positions[j as usize] - p).norm_squared() < md2)
                        {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

fn try_grow(n: usize, t: &TunableFractal, rng: &mut ChaCha8Rng) -> Option<Vec<Vec3>> {
    let a = t.radius;
    let contact = 2.0 * a;
    // Neighbours must not come closer than contact; the slack absorbs round-off only.
    let min_dist = contact * (1.0 - 1e-9);
    let mut positions = Vec::with_capacity(n);
    let mut grid = GrowthGrid {
        edge: contact,
        cells: HashMap::new(),
    };
    if n == 0 {
        return Some(positions);
    }
    positions.push(Vec3::zeros());
    grid.insert(&positions[0], 0);
    if n == 1 {
        return Some(positions);
    }
    let second = random_direction(t.dim, rng) * contact;
    positions.push(second);
    grid.insert(&second, 1);
    let mut sum = second;
    let mut sum2 = second.norm_squared();
    let mut candidates: Vec<usize> = Vec::new();
    while positions.len() < n {
        let m = positions.len() as f64;
        let cm = sum / m;
        let rg2 = sum2 / m - cm.norm_squared();
        let rg_next = a * ((m + 1.0) / t.prefactor).powf(1.0 / t.fractal_dimension);
        // (N+1) R'^2 = N R^2 + N/(N+1) gamma^2 for the centre-of-mass distance gamma of the new
        // particle (parallel axis theorem over N+1 equal masses).
        let gamma2 = (m + 1.0) / m * ((m + 1.0) * rg_next * rg_next - m * rg2);
        // Small aggregates cannot always reach the prescribed R_g (three touching particles
        // have R_g <= sqrt(8/3) a, a straight line): then extend as far out as contact allows,
        // and the following steps return to the prescribed relation.
        let reach = positions
            .iter()
            .map(|p| (p - cm).norm())
            .fold(0.0, f64::max)
            + contact;
        let gamma = gamma2.max(0.0).sqrt().min(reach * (1.0 - 1e-9));
        let gamma2 = gamma * gamma;
        candidates.clear();
        candidates.extend(
            (0..positions.len()).filter(|&j| ((positions[j] - cm).norm() - gamma).abs() < contact),
        );
        candidates.shuffle(rng);
        let mut placed = None;
        'search: for &j in &candidates {
            let cj = positions[j];
            let dj = (cj - cm).norm();
            if dj < 1e-12 * a {
                continue;
            }
            let e = (cj - cm) / dj;
            // Intersection of the sphere |p - cm| = gamma with |p - c_j| = 2a: a circle (3D)
            // or two points (2D) at distance x along e from cm, radius rho around that axis.
            let x = (gamma2 - contact * contact + dj * dj) / (2.0 * dj);
            let rho2 = gamma2 - x * x;
            if rho2 < 0.0 {
                continue;
            }
            let rho = rho2.sqrt();
            let centre = cm + e * x;
            match t.dim {
                Dim::Two => {
                    let perp = Vec3::new(-e.y, e.x, 0.0);
                    let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                    for s in [sign, -sign] {
                        let p = snap_to_contact(centre + perp * (rho * s), cj, contact);
                        if !grid.overlaps(&positions, &p, min_dist) {
                            placed = Some(p);
                            break 'search;
                        }
                    }
                }
                Dim::Three => {
                    let helper = if e.x.abs() < 0.9 {
                        Vec3::x()
                    } else {
                        Vec3::y()
                    };
                    let u = e.cross(&helper).normalize();
                    let v = e.cross(&u);
                    for _ in 0..ANGLES_PER_CANDIDATE {
                        let phi = rng.random::<f64>() * std::f64::consts::TAU;
                        let p = snap_to_contact(
                            centre + (u * phi.cos() + v * phi.sin()) * rho,
                            cj,
                            contact,
                        );
                        if !grid.overlaps(&positions, &p, min_dist) {
                            placed = Some(p);
                            break 'search;
                        }
                    }
                }
            }
        }
        let p = placed?;
        grid.insert(&p, positions.len());
        positions.push(p);
        sum += p;
        sum2 += p.norm_squared();
    }
    Some(positions)
}

/// `p` moved along the line from `c` so that it sits at exactly `contact` from `c`.
fn snap_to_contact(p: Vec3, c: Vec3, contact: f64) -> Vec3 {
    let d = p - c;
    c + d * (contact / d.norm())
}

/// Particles per particle-cluster seed of [`tunable_cluster_aggregate`].
const SEED_CLUSTER_SIZE: usize = 12;
/// Tries to join two clusters before the whole aggregate is restarted.
const JOIN_ATTEMPTS: usize = 400;

/// Grows one aggregate of `n` particles obeying `target` by tunable cluster-cluster aggregation
/// (Filippov, Zurita and Rosner 2000): seed clusters of about 12 particles grown by
/// [`tunable_aggregate`], then joined two at a time, smallest first. Joining clusters of N1 and
/// N2 particles puts their centres of mass at the distance Gamma given by
/// Gamma^2 = N/(N1 N2) (N R_g^2 - N1 R_g1^2 - N2 R_g2^2), N = N1 + N2, R_g from the prescribed
/// relation (parallel axis theorem), rotated at random, touching in one pair of particles and
/// overlapping nowhere. Every join keeps the relation exactly, so the aggregate obeys it at its
/// final size (and at every intermediate cluster size). Cost about O(N log N) joins of O(N)
/// checks each.
///
/// Errors as [`tunable_aggregate`].
pub fn tunable_cluster_aggregate(
    n: usize,
    target: &TunableFractal,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Vec3>, Error> {
    if n <= SEED_CLUSTER_SIZE {
        return tunable_aggregate(n, target, rng);
    }
    'restart: for _ in 0..MAX_RESTARTS {
        let seeds = n.div_ceil(SEED_CLUSTER_SIZE);
        let mut clusters: Vec<Vec<Vec3>> = Vec::with_capacity(seeds);
        for k in 0..seeds {
            // Sizes as equal as possible, summing to n.
            let size = n / seeds + usize::from(k < n % seeds);
            clusters.push(tunable_aggregate(size, target, rng)?);
        }
        while clusters.len() > 1 {
            clusters.sort_by_key(|c| std::cmp::Reverse(c.len()));
            let second = clusters.pop().expect("two clusters");
            let first = clusters.pop().expect("two clusters");
            match join_clusters(&first, &second, target, rng) {
                Some(joined) => clusters.push(joined),
                None => continue 'restart,
            }
        }
        return Ok(clusters.pop().unwrap_or_default());
    }
    Err(Error::Runtime(format!(
        "tunable cluster aggregate: no join found for N = {n}, D_f = {}, k_f = {} after {MAX_RESTARTS} tries",
        target.fractal_dimension, target.prefactor
    )))
}

/// Centre of mass and squared radius of gyration of equal particles.
fn centre_and_gyration2(p: &[Vec3]) -> (Vec3, f64) {
    let m = p.len() as f64;
    let cm = p.iter().fold(Vec3::zeros(), |s, q| s + q) / m;
    let rg2 = p.iter().map(|q| (q - cm).norm_squared()).sum::<f64>() / m;
    (cm, rg2)
}

/// A random point at distance `ra` from `a` and `rb` from `b` (a circle in 3D, two points in
/// 2D), or `None` when the spheres do not meet.
fn point_on_intersection(
    dim: Dim,
    a: Vec3,
    ra: f64,
    b: Vec3,
    rb: f64,
    rng: &mut ChaCha8Rng,
) -> Option<Vec3> {
    let ab = b - a;
    let d = ab.norm();
    if d < 1e-300 {
        return None;
    }
    let e = ab / d;
    let x = (ra * ra - rb * rb + d * d) / (2.0 * d);
    let rho2 = ra * ra - x * x;
    if rho2 < 0.0 {
        return None;
    }
    let rho = rho2.sqrt();
    let around = match dim {
        Dim::Two => {
            let perp = Vec3::new(-e.y, e.x, 0.0);
            if rng.random::<bool>() { perp } else { -perp }
        }
        Dim::Three => {
            let helper = if e.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let u = e.cross(&helper).normalize();
            let v = e.cross(&u);
            let phi = rng.random::<f64>() * std::f64::consts::TAU;
            u * phi.cos() + v * phi.sin()
        }
    };
    Some(a + e * x + around * rho)
}

/// Rotation taking unit direction `from` to `to`, then a random spin about `to` (3D), or the
/// plane rotation taking `from` to `to` (2D).
fn rotation_onto(
    dim: Dim,
    from: &Vec3,
    to: &Vec3,
    rng: &mut ChaCha8Rng,
) -> nalgebra::Rotation3<f64> {
    use nalgebra::{Rotation3, Unit};
    match dim {
        Dim::Two => {
            Rotation3::from_axis_angle(&Vec3::z_axis(), to.y.atan2(to.x) - from.y.atan2(from.x))
        }
        Dim::Three => {
            let align = Rotation3::rotation_between(from, to).unwrap_or_else(|| {
                // Antiparallel: half a turn about any axis perpendicular to `from`.
                let helper = if from.x.abs() < 0.9 {
                    Vec3::x()
                } else {
                    Vec3::y()
                };
                Rotation3::from_axis_angle(
                    &Unit::new_normalize(from.cross(&helper)),
                    std::f64::consts::PI,
                )
            });
            let spin = Rotation3::from_axis_angle(
                &Unit::new_normalize(*to),
                rng.random::<f64>() * std::f64::consts::TAU,
            );
            spin * align
        }
    }
}

/// Joins `b` to `a` at the prescribed centre-of-mass distance (see
/// [`tunable_cluster_aggregate`]); `None` when no touching, non-overlapping placement was found.
fn join_clusters(
    a: &[Vec3],
    b: &[Vec3],
    t: &TunableFractal,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<Vec3>> {
    let contact = 2.0 * t.radius;
    let min_dist = contact * (1.0 - 1e-9);
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let n = n1 + n2;
    let (cm1, rg1) = centre_and_gyration2(a);
    let (cm2, rg2) = centre_and_gyration2(b);
    let rg = t.radius * (n / t.prefactor).powf(1.0 / t.fractal_dimension);
    let d1: Vec<f64> = a.iter().map(|p| (p - cm1).norm()).collect();
    let rel2: Vec<Vec3> = b.iter().map(|p| p - cm2).collect();
    let d2: Vec<f64> = rel2.iter().map(|p| p.norm()).collect();
    // Two clusters cannot sit farther apart than their reaches plus a contact.
    let reach =
        d1.iter().cloned().fold(0.0, f64::max) + d2.iter().cloned().fold(0.0, f64::max) + contact;
    let gamma2 = n / (n1 * n2) * (n * rg * rg - n1 * rg1 - n2 * rg2);
    let gamma = gamma2.max(0.0).sqrt().min(reach * (1.0 - 1e-9));
    let mut grid = GrowthGrid {
        edge: contact,
        cells: HashMap::new(),
    };
    for (i, p) in a.iter().enumerate() {
        grid.insert(p, i);
    }
    let mut feasible: Vec<usize> = Vec::new();
    for _ in 0..JOIN_ATTEMPTS {
        let j = rng.random_range(0..b.len());
        // Particle i of `a` can touch particle j of `b` when some centre cm2' at gamma from cm1
        // lies within d2_j +- 2a of c_i.
        feasible.clear();
        feasible.extend((0..a.len()).filter(|&i| {
            (gamma - d1[i]).abs() <= d2[j] + contact && d2[j] - contact <= gamma + d1[i]
        }));
        let Some(&i) = feasible.get(rng.random_range(0..feasible.len().max(1))) else {
            continue;
        };
        let lo = (d2[j] - contact).max((gamma - d1[i]).abs());
        let hi = (d2[j] + contact).min(gamma + d1[i]);
        if lo > hi {
            continue;
        }
        let rho = lo + (hi - lo) * rng.random::<f64>();
        let Some(centre) = point_on_intersection(t.dim, cm1, gamma, a[i], rho, rng) else {
            continue;
        };
        let Some(target_j) = point_on_intersection(t.dim, a[i], contact, centre, d2[j], rng) else {
            continue;
        };
        if d2[j] < 1e-12 * t.radius {
            continue; // j at its cluster's centre: orientation undefined, try another pair
        }
        // Rigid motion of `b`: j lands on target_j (touching i), the rest follows.
        let rot = rotation_onto(
            t.dim,
            &(rel2[j] / d2[j]),
            &((target_j - centre) / d2[j]),
            rng,
        );
        let placed: Vec<Vec3> = rel2.iter().map(|q| centre + rot * q).collect();
        if placed.iter().any(|p| grid.overlaps(a, p, min_dist)) {
            continue;
        }
        let mut out = a.to_vec();
        out.extend(placed);
        if t.dim == Dim::Two {
            for p in &mut out {
                p.z = 0.0;
            }
        }
        return Some(out);
    }
    None
}

/// An ensemble of tunable aggregates with sizes drawn log-uniformly from `n_min..=n_max`, each
/// from its own stream of one ChaCha8 seed (portable across platforms).
pub fn tunable_ensemble(
    count: usize,
    n_min: usize,
    n_max: usize,
    target: &TunableFractal,
    seed: u64,
) -> Result<Vec<Vec<Vec3>>, Error> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n_max = n_max.max(n_min);
    let (lo, hi) = ((n_min.max(1) as f64).ln(), (n_max.max(1) as f64).ln());
    (0..count)
        .map(|_| {
            let n = (lo + (hi - lo) * rng.random::<f64>()).exp().round() as usize;
            tunable_aggregate(n.clamp(n_min, n_max), target, &mut rng)
        })
        .collect()
}

/// `n` particles in a straight line along x, touching, the first at the origin.
pub fn straight_chain(n: usize, radius: f64) -> Vec<Vec3> {
    (0..n)
        .map(|i| Vec3::new(2.0 * radius * i as f64, 0.0, 0.0))
        .collect()
}

/// A ring of `n >= 3` touching particles in the z = 0 plane around the origin, centres on a
/// circle of radius r / sin(pi/n) (neighbours 2r apart); it encloses a hole of radius
/// r (1/sin(pi/n) - 1). n contacts, coordination exactly 2.
pub fn ring(n: usize, radius: f64) -> Vec<Vec3> {
    let big = radius / (std::f64::consts::PI / n as f64).sin();
    (0..n)
        .map(|k| {
            let phi = std::f64::consts::TAU * k as f64 / n as f64;
            Vec3::new(big * phi.cos(), big * phi.sin(), 0.0)
        })
        .collect()
}

/// A compact hexagonal patch of discs (2D, triangular lattice): every site within `rings` steps
/// of the centre, 3 rings (rings + 1) + 1 discs, 9 rings^2 + 3 rings contacts.
pub fn hexagonal_patch(rings: usize, radius: f64) -> Vec<Vec3> {
    let k = rings as i64;
    let a1 = Vec3::new(2.0 * radius, 0.0, 0.0);
    let a2 = Vec3::new(radius, 3f64.sqrt() * radius, 0.0);
    let mut out = Vec::new();
    for i in -k..=k {
        for j in -k..=k {
            if (i + j).abs() <= k {
                out.push(a1 * i as f64 + a2 * j as f64);
            }
        }
    }
    out
}

/// A ball cut from the face-centred cubic packing of touching spheres (packing fraction 0.74):
/// every FCC site within `ball_radius` of a site at the origin.
pub fn fcc_ball(ball_radius: f64, radius: f64) -> Vec<Vec3> {
    // Conventional cubic cell of edge 2 sqrt(2) r holds 4 sites; nearest neighbours 2r apart.
    let c = 2.0 * 2f64.sqrt() * radius;
    let basis = [
        Vec3::zeros(),
        Vec3::new(0.0, 0.5, 0.5),
        Vec3::new(0.5, 0.0, 0.5),
        Vec3::new(0.5, 0.5, 0.0),
    ];
    let m = (ball_radius / c).ceil() as i64 + 1;
    let mut out = Vec::new();
    for i in -m..=m {
        for j in -m..=m {
            for k in -m..=m {
                for b in &basis {
                    let p = (Vec3::new(i as f64, j as f64, k as f64) + b) * c;
                    if p.norm() <= ball_radius * (1.0 + 1e-12) {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// A simple square (2D) or cubic (3D) lattice of `side` particles per edge, touching
/// neighbours: contacts d side^(d-1) (side - 1).
pub fn simple_lattice(dim: Dim, side: usize, radius: f64) -> Vec<Vec3> {
    let s = 2.0 * radius;
    let nz = if dim == Dim::Three { side } else { 1 };
    let mut out = Vec::with_capacity(side * side * nz);
    for k in 0..nz {
        for j in 0..side {
            for i in 0..side {
                out.push(Vec3::new(i as f64, j as f64, k as f64) * s);
            }
        }
    }
    out
}

/// The Vicsek fractal of touching particles: generation 0 is one particle; generation g + 1 is
/// a copy of generation g at the centre and one copy at each end of the axes (4 in 2D, 6 in
/// 3D), shifted by 3^g diameters so the arms touch. N = 5^g (2D) or 7^g (3D); similarity
/// dimension ln 5/ln 3 (2D) or ln 7/ln 3 (3D). A tree: N - 1 contacts.
pub fn vicsek(dim: Dim, generation: u32, radius: f64) -> Vec<Vec3> {
    let mut out = vec![Vec3::zeros()];
    let axes: &[Vec3] = match dim {
        Dim::Two => &[Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
        Dim::Three => &[
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ],
    };
    for g in 0..generation {
        let shift = 2.0 * radius * 3f64.powi(g as i32);
        let base = out.clone();
        for axis in axes {
            for sign in [1.0, -1.0] {
                out.extend(base.iter().map(|p| p + axis * (sign * shift)));
            }
        }
    }
    out
}

/// A particle file's worth of aggregates: each aggregate shifted onto its own site of a square
/// (2D) or cubic (3D) grid, sites at least two diameters apart surface to surface, so that no
/// two aggregates touch. `labelled`: store each aggregate's index as its label (as a file with
/// an `aggregate` column would); otherwise analysis finds them from contacts.
pub fn arrange_apart(
    dim: Dim,
    aggregates: &[Vec<Vec3>],
    radius: f64,
    labelled: bool,
) -> ParticleSet {
    let centred: Vec<(Vec3, f64)> = aggregates
        .iter()
        .map(|a| {
            let cm = a.iter().fold(Vec3::zeros(), |s, p| s + p) / a.len().max(1) as f64;
            let reach = a.iter().map(|p| (p - cm).norm()).fold(0.0, f64::max) + radius;
            (cm, reach)
        })
        .collect();
    let spacing = 2.0 * centred.iter().map(|c| c.1).fold(0.0, f64::max) + 4.0 * radius;
    let per_side = match dim {
        Dim::Two => (aggregates.len() as f64).sqrt().ceil() as usize,
        Dim::Three => (aggregates.len() as f64).cbrt().ceil() as usize,
    }
    .max(1);
    let mut set = ParticleSet {
        dim,
        ids: Vec::new(),
        positions: Vec::new(),
        radii: Vec::new(),
        species: Vec::new(),
        labels: labelled.then(Vec::new),
        sim_box: None,
    };
    for (k, (agg, (cm, _))) in aggregates.iter().zip(&centred).enumerate() {
        let site = Vec3::new(
            (k % per_side) as f64,
            ((k / per_side) % per_side) as f64,
            if dim == Dim::Three {
                (k / (per_side * per_side)) as f64
            } else {
                0.0
            },
        ) * spacing;
        for p in agg {
            set.ids.push(set.positions.len() as u64);
            let mut q = p - cm + site;
            if dim == Dim::Two {
                q.z = 0.0;
            }
            set.positions.push(q);
            set.radii.push(radius);
            set.species.push(0);
            if let Some(l) = &mut set.labels {
                l.push(k as u64);
            }
        }
    }
    set
}
