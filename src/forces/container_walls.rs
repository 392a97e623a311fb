//! A closed container's surface (a cylindrical vessel's staves, floor and lid; a container mesh)
//! as one-body constraints of the bond solve ([`super::SurfaceForces::hold_bonds`]), for
//! scenes whose particle pairs and walls the bond solve takes ([`crate::engine::contacts`]).
//!
//! Each triangle of the container's surface that a particle's step may reach gives a wall guard
//! ([`WallGuard`], as a box's plane walls do, with their Coulomb friction): the plane through the
//! triangle's point closest to the centre, normal to the line from it to the centre. For a point
//! of the triangle's face that is the face's plane; at an edge or a corner it is a plane that
//! separates the triangle from the centre, so a centre kept on its side by the radius is kept off
//! the triangle. At an edge that bulges toward the particle (a baffle's rim) a guard errs only by
//! holding a sphere that slides past it up to s^2 / (2 r) too far out for a step s: 0.1 nm for a
//! 10 nm step of a 0.5 um sphere, and none inside a convex vessel. A face's plane keeps the sphere off
//! every triangle coplanar with it (a vessel's floor is a fan of 128), so those are not queried
//! again.
//!
//! These guards replaced Rapier's contacts with the container, which were solved after the bond
//! solve and knew no bonds: their push-out of a particle that the free step carried into the
//! container moved it into its bonded neighbours, or into a partner held nanometres away in a
//! secondary minimum (in data/scenes/settling_tank.toml, held pairs ended steps overlapping by up
//! to 8 nm). With the guards first and Rapier after them, Rapier found nothing left to correct
//! and cost 1.3 us per particle-step in the 1e4-particle vessel of `cargo bench --bench
//! solver_scenes`, 5 times the rest of the step. A restitution above 0 keeps the container Rapier's.

use super::plane_walls::WallGuard;
use crate::geom::Vec3;
use rapier3d_f64::parry::query::PointQuery;
use rapier3d_f64::parry::shape::Triangle;
use rayon::prelude::*;

/// Two planes of one particle closer in direction than this (1 - cos) are one: a face split
/// into triangles (a vessel's floor fan) gives the same plane from each triangle near a
/// shared edge.
const SAME_PLANE: f64 = 1e-9;

/// Particles per parallel task of [`ContainerWalls::guards`].
const PARTICLES_PER_TASK: usize = 256;

/// Cells of the grid along its longest edge, at most.
const MAX_CELLS_PER_AXIS: usize = 64;

/// The container's triangles and a grid over its bounding box, each cell listing the triangles
/// that a particle centred in it may reach.
#[derive(Debug, Clone)]
pub struct ContainerWalls {
    triangles: Vec<Triangle>,
    /// Each triangle's plane, unit normal and offset: its distance bounds the triangle's below.
    planes: Vec<(Vec3, f64)>,
    /// Each triangle's corners.
    corners: Vec<[Vec3; 3]>,
    /// Triangles in one plane (a vessel's floor fan) make a group, whose plane keeps a sphere
    /// off all of them. Each group's plane (its first triangle's) and the most any of its triangles' planes is
    /// off it inside the container's box (m): 0 for a flat fan, picometres for a mesh's
    /// single-precision corners.
    group_planes: Vec<(Vec3, f64, f64)>,
    lo: Vec3,
    cell: f64,
    dims: [usize; 3],
    /// Cell c's runs are `runs[starts[c]..starts[c + 1]]`: each a coplanar group's triangles
    /// listed in the cell, `listed[run.first..run.end]`.
    starts: Vec<u32>,
    runs: Vec<Run>,
    listed: Vec<u32>,
    /// Bit c set when cell c lists a triangle: most particles are far from the surface, and
    /// this bitset stays in cache where the cells' starts (4 bytes a cell, a megabyte at 65^3
    /// cells) do not.
    listing: Vec<u64>,
}

/// One coplanar group's triangles in a grid cell.
#[derive(Debug, Clone, Copy)]
struct Run {
    group: u32,
    first: u32,
    end: u32,
}

impl ContainerWalls {
    /// The surface given as `vertices` (m) and `triangles` (indices), for particles of radius
    /// at most `largest_radius` whose step moves them by at most `largest_reach` (m).
    pub fn new(vertices: &[[f64; 3]], triangles: &[[u32; 3]], largest_radius: f64, largest_reach: f64) -> ContainerWalls {
        let corner = |k: u32| {
            let v = vertices[k as usize];
            rapier3d_f64::parry::math::Vector::new(v[0], v[1], v[2])
        };
        let triangles: Vec<Triangle> = triangles.iter().map(|t| Triangle::new(corner(t[0]), corner(t[1]), corner(t[2]))).collect();
        let margin = largest_radius + largest_reach;
        let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
        for v in vertices {
            let v = Vec3::from(*v);
            lo = lo.inf(&v);
            hi = hi.sup(&v);
        }
        let longest = (hi - lo).max();
        let cell = (longest / MAX_CELLS_PER_AXIS as f64).max(margin).max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|a| (((hi[a] - lo[a]) / cell).floor() as usize + 1).min(MAX_CELLS_PER_AXIS + 1));
        // Each triangle goes into every cell within the margin of it: among the cells its box,
        // widened by the margin, overlaps, those whose centre is within the margin and half the
        // cell's diagonal of it (a floor's fan of long thin triangles has boxes over the whole
        // floor).
        let mut per_cell: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let grid = GridIndex { lo, cell, dims };
        let near = margin + 0.5 * 3f64.sqrt() * cell;
        for (t, tri) in triangles.iter().enumerate() {
            let points = [tri.a, tri.b, tri.c].map(|p| Vec3::new(p.x, p.y, p.z));
            let (a, b) = points.iter().fold((Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)), |(a, b), p| (a.inf(p), b.sup(p)));
            let (from, to) = (grid.cell_of(&(a - Vec3::repeat(margin))), grid.cell_of(&(b + Vec3::repeat(margin))));
            for x in from[0]..=to[0] {
                for y in from[1]..=to[1] {
                    for z in from[2]..=to[2] {
                        let centre = lo + Vec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5) * cell;
                        if distance(tri, &centre) <= near {
                            per_cell[grid.index([x, y, z])].push(t as u32);
                        }
                    }
                }
            }
        }
        let corners: Vec<[Vec3; 3]> = triangles.iter().map(|t| [t.a, t.b, t.c].map(|p| Vec3::new(p.x, p.y, p.z))).collect();
        let planes: Vec<(Vec3, f64)> = corners
            .iter()
            .map(|[a, b, c]| {
                let n = (b - a).cross(&(c - a)).normalize();
                (n, n.dot(a))
            })
            .collect();
        // Coplanar: the same normal, and offsets within a millionth of the container's size.
        let mut group = Vec::with_capacity(planes.len());
        let mut group_planes: Vec<(Vec3, f64, f64)> = Vec::new();
        for &(n, offset) in &planes {
            let same = group_planes.iter().position(|&(m, o, _)| 1.0 - n.dot(&m) < SAME_PLANE && (offset - o).abs() < 1e-6 * longest);
            group.push(same.unwrap_or_else(|| {
                group_planes.push((n, offset, 0.0));
                group_planes.len() - 1
            }) as u32);
        }
        // A triangle's signed distance differs from its group plane's by at most
        // |offset - o| + |n - m| |x| (|x| bounded over the box, margin included).
        let farthest = (0..8)
            .map(|k| Vec3::new([lo.x, hi.x][k & 1], [lo.y, hi.y][(k >> 1) & 1], [lo.z, hi.z][k >> 2]).norm() + margin)
            .fold(0.0, f64::max);
        for (t, &(n, offset)) in planes.iter().enumerate() {
            let (m, o, off) = &mut group_planes[group[t] as usize];
            *off = off.max((offset - *o).abs() + (n - *m).norm() * farthest);
        }
        // Each cell's triangles in runs of one group, in the order of their first triangle.
        let mut starts = Vec::with_capacity(per_cell.len() + 1);
        let (mut runs, mut listed) = (Vec::new(), Vec::new());
        starts.push(0);
        for c in per_cell {
            let mut order: Vec<u32> = Vec::new();
            for &t in &c {
                if !order.contains(&group[t as usize]) {
                    order.push(group[t as usize]);
                }
            }
            for g in order {
                let first = listed.len() as u32;
                listed.extend(c.iter().copied().filter(|&t| group[t as usize] == g));
                runs.push(Run { group: g, first, end: listed.len() as u32 });
            }
            starts.push(runs.len() as u32);
        }
        let mut listing = vec![0u64; starts.len().div_ceil(64)];
        for c in 0..starts.len() - 1 {
            if starts[c + 1] > starts[c] {
                listing[c / 64] |= 1 << (c % 64);
            }
        }
        ContainerWalls { triangles, planes, corners, group_planes, lo, cell, dims, starts, runs, listed, listing }
    }

    /// Appends a guard for each particle and each triangle that the particle may reach by the
    /// end of the step: its start gap below `reach(k)` (m). One guard per plane of a particle;
    /// in particle order, whatever the threads.
    pub(super) fn guards(&self, positions: &[Vec3], radii: &[f64], reach: impl Fn(usize) -> f64 + Sync, out: &mut Vec<WallGuard>) {
        let found: Vec<Vec<WallGuard>> = positions
            .par_chunks(PARTICLES_PER_TASK)
            .enumerate()
            .map(|(chunk, xs)| {
                let mut v = Vec::new();
                for (o, x) in xs.iter().enumerate() {
                    let k = chunk * PARTICLES_PER_TASK + o;
                    self.guards_of(k, x, radii[k], reach(k), &mut v);
                }
                v
            })
            .collect();
        out.extend(found.into_iter().flatten());
    }

    /// The guards of particle `k` at `x`, radius `r`, whose step reaches `far` (m).
    fn guards_of(&self, k: usize, x: &Vec3, r: f64, far: f64, out: &mut Vec<WallGuard>) {
        let grid = GridIndex { lo: self.lo, cell: self.cell, dims: self.dims };
        let c = grid.index(grid.cell_of(x));
        if self.listing[c / 64] & (1 << (c % 64)) == 0 {
            return;
        }
        let first = out.len();
        let runs = &self.runs[self.starts[c] as usize..self.starts[c + 1] as usize];
        // A group whose plane is beyond reach has every triangle beyond reach (a triangle's
        // distance bounds its plane's, which is within `off` of the group's).
        let reachable = |run: &Run| {
            let (n, offset, off) = self.group_planes[run.group as usize];
            (n.dot(x) - offset).abs() - off - r < far
        };
        let triangles = |run: &Run| &self.listed[run.first as usize..run.end as usize];
        // First the planes over whose triangles the centre lies: each keeps the sphere off its
        // whole coplanar group, whose other triangles then need no query.
        let mut covered = [u32::MAX; 8];
        let mut n_covered = 0;
        for run in runs.iter().filter(|run| reachable(run)) {
            for &t in triangles(run) {
                let (n, offset) = self.planes[t as usize];
                let d = n.dot(x) - offset;
                if d.abs() - r >= far || d == 0.0 || !over(&self.corners[t as usize], &n, x) {
                    continue;
                }
                if n_covered < covered.len() {
                    covered[n_covered] = run.group;
                    n_covered += 1;
                }
                push_merged(out, first, WallGuard { i: k as u32, radius: r, normal: n * d.signum(), start: d.abs(), push: 0.0, friction: Vec3::zeros() });
                break;
            }
        }
        for run in runs.iter().filter(|run| !covered[..n_covered].contains(&run.group) && reachable(run)) {
            for &t in triangles(run) {
                let (n, offset) = self.planes[t as usize];
                if (n.dot(x) - offset).abs() - r >= far {
                    continue; // beyond reach of the triangle's plane, so of the triangle
                }
                let away = x - closest_point(&self.triangles[t as usize], x);
                let start = away.norm();
                if start == 0.0 || start - r >= far {
                    continue;
                }
                push_merged(out, first, WallGuard { i: k as u32, radius: r, normal: away / start, start, push: 0.0, friction: Vec3::zeros() });
            }
        }
    }
}

/// Appends `guard` to `out`, or merges it into one of `out[first..]` (the same particle's) with
/// the same plane direction, keeping the nearer plane.
fn push_merged(out: &mut Vec<WallGuard>, first: usize, guard: WallGuard) {
    match out[first..].iter_mut().find(|w| 1.0 - w.normal.dot(&guard.normal) < SAME_PLANE) {
        Some(same) => same.start = same.start.min(guard.start),
        None => out.push(guard),
    }
}

/// Whether `x` projects along the unit normal `n` into the triangle of `corners` (its edges
/// included).
fn over(corners: &[Vec3; 3], n: &Vec3, x: &Vec3) -> bool {
    (0..3).all(|e| {
        let (a, b) = (corners[e], corners[(e + 1) % 3]);
        (b - a).cross(&(x - a)).dot(n) >= 0.0
    })
}

/// The point of `triangle` closest to `x`.
fn closest_point(triangle: &Triangle, x: &Vec3) -> Vec3 {
    let p = triangle.project_local_point(rapier3d_f64::parry::math::Vector::new(x.x, x.y, x.z), false).point;
    Vec3::new(p.x, p.y, p.z)
}

fn distance(triangle: &Triangle, x: &Vec3) -> f64 {
    (x - closest_point(triangle, x)).norm()
}

/// Cell arithmetic of the grid (clamped to it: a centre outside the container's box uses the
/// nearest cell, whose lists cover the margin).
struct GridIndex {
    lo: Vec3,
    cell: f64,
    dims: [usize; 3],
}

impl GridIndex {
    fn cell_of(&self, x: &Vec3) -> [usize; 3] {
        // `as` truncates, which is the floor at or above 0 (and maps below 0 and NaN to 0):
        // `f64::floor` is a libm call on the baseline x86-64 target, most of a lookup's time.
        [0, 1, 2].map(|a| (((x[a] - self.lo[a]) / self.cell).max(0.0) as usize).min(self.dims[a] - 1))
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box [0, 1e-5]^3 as twelve outward-wound triangles.
    fn cube() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        crate::scene::test_cube(1e-5)
    }

    #[test]
    fn a_particle_near_a_face_gets_its_plane_and_one_in_a_corner_gets_three() {
        let (vertices, triangles) = cube();
        let (r, reach) = (1e-6, 5e-8);
        let walls = ContainerWalls::new(&vertices, &triangles, r, reach);
        let positions = [
            Vec3::new(5e-6, 5e-6, r + 2e-8),       // over the floor, near the diagonal its two triangles share
            Vec3::new(r + 1e-8, r + 1e-8, r + 1e-8), // in a corner
            Vec3::new(5e-6, 5e-6, 5e-6),           // in the middle: no wall within reach
            Vec3::new(5e-6, 5e-6, r + 6e-8),       // over the floor, beyond reach
        ];
        let mut out = Vec::new();
        walls.guards(&positions, &[r; 4], |_| reach, &mut out);
        let of = |i: u32| out.iter().filter(|w| w.i == i).collect::<Vec<_>>();
        let floor = of(0);
        assert_eq!(floor.len(), 1, "one plane from the floor's two triangles: {out:?}");
        assert!((floor[0].normal - Vec3::z()).norm() < 1e-12 && (floor[0].start - (r + 2e-8)).abs() < 1e-18);
        let corner = of(1);
        assert_eq!(corner.len(), 3, "{corner:?}");
        for axis in [Vec3::x(), Vec3::y(), Vec3::z()] {
            assert!(corner.iter().any(|w| (w.normal - axis).norm() < 1e-12 && (w.start - (r + 1e-8)).abs() < 1e-18));
        }
        assert!(of(2).is_empty() && of(3).is_empty());
    }

    #[test]
    fn a_fan_of_coplanar_triangles_gives_one_plane_over_its_centre() {
        // A floor of 16 triangles round one centre corner (as a vessel's floor is): a sphere just
        // above the centre is within reach of all of them, and gets the floor's plane alone.
        let m = 16;
        let mut vertices = vec![[0.0, 0.0, 0.0]];
        for k in 0..m {
            let angle = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            vertices.push([1e-5 * angle.cos(), 1e-5 * angle.sin(), 0.0]);
        }
        let triangles: Vec<[u32; 3]> = (0..m as u32).map(|k| [0, 1 + k, 1 + (k + 1) % m as u32]).collect();
        let (r, reach) = (1e-6, 5e-8);
        let walls = ContainerWalls::new(&vertices, &triangles, r, reach);
        for x in [Vec3::new(1e-9, 2e-9, r + 1e-8), Vec3::new(0.0, 0.0, r + 1e-8), Vec3::new(3e-6, 1e-6, r + 1e-8)] {
            let mut out = Vec::new();
            walls.guards(&[x], &[r], |_| reach, &mut out);
            assert_eq!(out.len(), 1, "at {x:?}: {out:?}");
            assert!((out[0].normal - Vec3::z()).norm() < 1e-12 && (out[0].start - x.z).abs() < 1e-18, "{out:?}");
        }
    }

    #[test]
    fn near_an_edge_the_plane_separates_the_triangle_from_the_centre() {
        // One triangle in z = 0 with an edge along x = 0; a centre beyond that edge (x < 0) and
        // above it: the closest point is on the edge, and the plane through it normal to the line
        // to the centre leaves every corner of the triangle on the far side.
        let vertices = vec![[0.0, 0.0, 0.0], [0.0, 1e-5, 0.0], [1e-5, 0.0, 0.0]];
        let walls = ContainerWalls::new(&vertices, &[[0, 1, 2]], 1e-6, 1e-7);
        let x = Vec3::new(-3e-7, 5e-6, 9.5e-7);
        let mut out = Vec::new();
        walls.guards(&[x], &[1e-6], |_| 1e-7, &mut out);
        assert_eq!(out.len(), 1);
        let w = out[0];
        assert!((w.start - (0.3e-6f64.hypot(0.95e-6))).abs() < 1e-15, "{w:?}");
        for v in &vertices {
            let v = Vec3::from(*v);
            assert!(w.normal.dot(&(x - v)) >= w.start - 1e-15, "corner {v:?} on the particle's side");
        }
    }

    #[test]
    fn a_group_within_tolerance_of_one_plane_is_not_skipped_by_that_plane() {
        // A square floor of two triangles, one corner raised by 0.2 nm: the two planes are one
        // group (1 - cos 4e-10, offsets 0), whose plane is the flat triangle's. A sphere over the
        // raised triangle with its gap to the flat plane just beyond reach is within reach of the
        // raised one: the group's plane must not rule it out (its tilt bound `off`).
        let (l, lift) = (1e-5, 2e-10);
        let vertices = vec![[0.0, 0.0, 0.0], [l, 0.0, 0.0], [l, l, 0.0], [0.0, l, lift]];
        let walls = ContainerWalls::new(&vertices, &[[0, 1, 2], [0, 2, 3]], 1e-6, 5e-8);
        let (r, reach) = (1e-6, 5e-8);
        let raised = 0.7 * lift; // the raised plane's height at (0.1 l, 0.8 l)
        let x = Vec3::new(0.1 * l, 0.8 * l, r + reach + 0.5 * raised);
        let mut out = Vec::new();
        walls.guards(&[x], &[r], |_| reach, &mut out);
        assert_eq!(out.len(), 1, "{out:?}");
        let n = Vec3::new(lift / l, -lift / l, 1.0).normalize();
        assert!((out[0].normal - n).norm() < 1e-12, "{out:?}");
        assert!((out[0].start - n.dot(&x)).abs() < 1e-18 && out[0].start - r < reach, "{out:?}");
    }
}
