//! Exact Go-chess surface of a union of spheres (README, "The Go-chess surface").
//!
//! Method (analytic, no grid, no accuracy parameter to tune):
//! 1. On each expanded sphere `S_i` (radius `R_i = r_i + r_p`), every overlapping neighbour `j`
//!    covers a cap (axis towards `c_j`, `cos theta = (R_i^2 + d^2 - R_j^2) / (2 R_i d)`). The
//!    exposed part of `S_i` is the sphere minus the caps.
//! 2. Stereographic projection from an exposed point of `S_i` maps the caps to disks in a plane
//!    (conformally), and the exposed part to the plane minus their union. [`super::trace2d`]
//!    traces that union exactly; its faces are the exposed patches of `S_i` and its cycles their
//!    boundary curves.
//! 3. Each patch's area follows from Gauss-Bonnet on the unit sphere:
//!    `A = 2 pi chi - sum over arcs of k_g ds - sum of turning angles`, `chi = 2 - b` for `b`
//!    boundary cycles; an arc of a circle of angular radius `theta` swept through `dpsi` has
//!    `integral k_g ds = -cos(theta) dpsi` on the side away from the cap. This is exact: the
//!    error is round-off (reported as [`Surface3d::error_estimate`]).
//! 4. Two patches on neighbouring spheres that share an exposed arc of their intersection
//!    circle belong to the same connected component of the boundary of U. Each component of
//!    the boundary faces exactly one component of the free space (R^3 is unicoherent), so the
//!    boundary components are the free-space components: the one holding the top of the
//!    highest sphere faces the bulk, every other one is a cavity. A neck a probe can pass is an
//!    open free region, so the patches on both sides share an exposed arc and join; a closed
//!    neck has no exposed arc. The decision is topological and exact up to round-off at the
//!    threshold itself.
//!
//! Areas map back to the particle by `(r_i / R_i)^2`. The spheres of one aggregate that do not
//! touch form separate pieces; each piece's outer boundary counts as external (a piece inside
//! another piece's cavity would be miscounted as external: not handled).

use super::trace2d::{self, Circle};
use super::{SurfaceResult, TANGENCY_TOLERANCE, candidate_pairs};
use crate::geom::{Dim, UnionFind, Vec3};
use std::f64::consts::{PI, TAU};

/// Exposed surface of one union of spheres, areas in the input's length unit squared.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface3d {
    pub probe_radius: f64,
    /// Particle area not inside another particle (`r_p = 0`).
    pub total_area: f64,
    pub external_area: f64,
    /// Particle area facing closed cavities.
    pub cavity_area: f64,
    /// `total - external - cavity`, clamped at 0 against round-off.
    pub inaccessible_area: f64,
    /// Particle area facing each cavity, largest first.
    pub cavity_areas: Vec<f64>,
    /// External area per input sphere.
    pub per_particle_external: Vec<f64>,
    /// Area facing closed cavities per input sphere.
    pub per_particle_cavity: Vec<f64>,
    /// Area not inside another sphere (`r_p = 0`) per input sphere.
    pub per_particle_total: Vec<f64>,
    /// Bound on the round-off in each area.
    pub error_estimate: f64,
}

impl Surface3d {
    pub fn n_cavities(&self) -> usize {
        self.cavity_areas.len()
    }

    pub fn into_result(self, probe_radius: f64) -> SurfaceResult {
        SurfaceResult {
            dim: Dim::Three,
            probe_radius,
            total_surface: self.total_area,
            external_surface: self.external_area,
            closed_pore_surface: self.cavity_area,
            inaccessible_surface: self.inaccessible_area,
            n_closed_pores: self.cavity_areas.len(),
            pore_sizes: self.cavity_areas.clone(),
            envelope_area: None,
            error_estimate: self.error_estimate,
            per_particle_external: self.per_particle_external,
            per_particle_closed_pore: self.per_particle_cavity,
            per_particle_total: self.per_particle_total,
        }
    }
}

/// Go-chess surface of spheres `(centres, radii)` for a probe of radius `probe_radius >= 0`.
pub fn surface_3d(centres: &[[f64; 3]], radii: &[f64], probe_radius: f64) -> Surface3d {
    let rp = if probe_radius.is_finite() { probe_radius.max(0.0) } else { 0.0 };
    let expanded: Vec<f64> = radii.iter().map(|r| r + rp).collect();
    let boundary = exposed_boundary(centres, &expanded);
    let bare = if rp > 0.0 { exposed_boundary(centres, radii) } else { boundary.clone() };

    let scale = |i: usize| (radii[i] / expanded[i]).powi(2);
    let total_area: f64 = bare.patches.iter().map(|p| p.area).sum();
    let mut per_particle_total = vec![0.0; radii.len()];
    for p in &bare.patches {
        per_particle_total[p.sphere] += p.area;
    }
    let mut external = 0.0;
    let mut per_particle_external = vec![0.0; radii.len()];
    let mut per_particle_cavity = vec![0.0; radii.len()];
    let mut cavity_by_component = std::collections::BTreeMap::<usize, f64>::new();
    for (k, p) in boundary.patches.iter().enumerate() {
        let area = p.area * scale(p.sphere);
        let component = boundary.component[k];
        if boundary.exterior[component] {
            external += area;
            per_particle_external[p.sphere] += area;
        } else {
            *cavity_by_component.entry(component).or_insert(0.0) += area;
            per_particle_cavity[p.sphere] += area;
        }
    }
    let mut cavity_areas: Vec<f64> = cavity_by_component.into_values().collect();
    cavity_areas.sort_by(|a, b| b.total_cmp(a));
    let cavity_area: f64 = cavity_areas.iter().sum();
    let inaccessible = total_area - external - cavity_area;
    let error_estimate = boundary.round_off.max(bare.round_off);
    Surface3d {
        probe_radius: rp,
        total_area,
        external_area: external,
        cavity_area,
        inaccessible_area: if inaccessible < 0.0 { 0.0 } else { inaccessible },
        cavity_areas,
        per_particle_external,
        per_particle_cavity,
        per_particle_total,
        error_estimate,
    }
}

/// One exposed patch: a connected piece of one sphere's surface outside all other balls.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    pub sphere: usize,
    /// Area on the sphere as given (not mapped back).
    pub area: f64,
}

/// The boundary of a union of balls: its patches, grouped into connected components.
#[derive(Debug, Clone, PartialEq)]
pub struct ExposedBoundary {
    pub patches: Vec<Patch>,
    /// Component of each patch.
    pub component: Vec<usize>,
    /// Whether each component faces the unbounded free space.
    pub exterior: Vec<bool>,
    /// Bound on the round-off of the summed areas.
    pub round_off: f64,
}

/// A cap of sphere `i` covered by neighbour `j`, on the unit sphere about `c_i`.
#[derive(Debug, Clone, Copy)]
struct Cap {
    neighbour: usize,
    axis: Vec3,
    cos_theta: f64,
    sin_theta: f64,
}

/// An exposed arc of sphere `i` on its cap from `neighbour`: which patch of `i` it bounds and
/// its midpoint (absolute coordinates), to glue with the matching arc on the neighbour.
struct BoundaryArc {
    patch: usize,
    neighbour: usize,
    midpoint: Vec3,
    /// Angles about the cap axis, walking direction (+1: counter-clockwise about the axis).
    psi_start: f64,
    sweep: f64,
    direction: f64,
}

/// Patches and components of the boundary of the union of balls `B(c_i, R_i)`.
pub fn exposed_boundary(centres: &[[f64; 3]], radii: &[f64]) -> ExposedBoundary {
    let n = centres.len();
    let c: Vec<Vec3> = centres.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
    let mut alive: Vec<bool> = (0..n).map(|i| radii[i] > 0.0 && radii[i].is_finite() && c[i].iter().all(|v| v.is_finite())).collect();
    let pairs = candidate_pairs(centres, &radii.iter().zip(&alive).map(|(&r, &a)| if a { r } else { 0.0 }).collect::<Vec<_>>());
    let mut overlapping = Vec::new();
    for &(i, j) in &pairs {
        if !alive[i] || !alive[j] {
            continue;
        }
        let d = (c[j] - c[i]).norm();
        let tol = TANGENCY_TOLERANCE * (radii[i] + radii[j]);
        if d >= radii[i] + radii[j] - tol {
            continue; // apart or touching: a touching point covers no area
        }
        let j_in_i = d + radii[j] <= radii[i] + tol;
        let i_in_j = d + radii[i] <= radii[j] + tol;
        match (j_in_i, i_in_j) {
            (true, true) => alive[i.max(j)] = false,
            (true, false) => alive[j] = false,
            (false, true) => alive[i] = false,
            (false, false) => overlapping.push((i, j, d)),
        }
    }
    let mut caps: Vec<Vec<Cap>> = vec![Vec::new(); n];
    let mut piece = UnionFind::new(n);
    for &(i, j, d) in &overlapping {
        if !alive[i] || !alive[j] {
            continue;
        }
        piece.union(i, j);
        for (a, b) in [(i, j), (j, i)] {
            let cos_theta = ((radii[a] * radii[a] + d * d - radii[b] * radii[b]) / (2.0 * radii[a] * d)).clamp(-1.0, 1.0);
            caps[a].push(Cap {
                neighbour: b,
                axis: (c[b] - c[a]) / d,
                cos_theta,
                sin_theta: (1.0 - cos_theta * cos_theta).max(0.0).sqrt(),
            });
        }
    }
    // The highest point of each piece lies on the bulk side: project from it on that sphere.
    let mut top_of_piece: Vec<Option<usize>> = vec![None; n];
    for i in (0..n).filter(|&i| alive[i]) {
        let p = piece.find(i);
        if top_of_piece[p].is_none_or(|t| c[i].z + radii[i] > c[t].z + radii[t]) {
            top_of_piece[p] = Some(i);
        }
    }

    let directions = fibonacci_directions(200);
    let mut patches = Vec::new();
    let mut outer_patch_of_top = Vec::new();
    let mut arcs_by_sphere: Vec<Vec<BoundaryArc>> = (0..n).map(|_| Vec::new()).collect();
    let mut round_off = 0.0;
    for i in (0..n).filter(|&i| alive[i]) {
        let is_top = top_of_piece[piece.find(i)] == Some(i);
        let Some(pole) = choose_pole(&caps[i], is_top, &directions) else {
            continue; // buried: no exposed point
        };
        let first_patch = patches.len();
        let (areas, arcs) = sphere_patches(&caps[i], pole);
        let r2 = radii[i] * radii[i];
        for area in &areas {
            patches.push(Patch { sphere: i, area: area * r2 });
        }
        round_off += 256.0 * f64::EPSILON * (1 + arcs.len()) as f64 * 4.0 * PI * r2;
        if is_top {
            outer_patch_of_top.push(first_patch); // face 0 is the one holding the pole
        }
        for (face, cap, mid, psi_start, sweep, direction) in arcs {
            arcs_by_sphere[i].push(BoundaryArc {
                patch: first_patch + face,
                neighbour: caps[i][cap].neighbour,
                midpoint: c[i] + radii[i] * mid,
                psi_start,
                sweep,
                direction,
            });
        }
    }

    // Glue patches across exposed arcs of intersection circles.
    let mut glue = UnionFind::new(patches.len());
    for i in 0..n {
        for arc in &arcs_by_sphere[i] {
            let j = arc.neighbour;
            if j < i {
                continue;
            }
            let axis = (c[i] - c[j]).normalize();
            let (u1, u2) = frame(&axis);
            let m = (arc.midpoint - c[j]) / radii[j];
            let psi = m.dot(&u2).atan2(m.dot(&u1));
            let mut best = (f64::INFINITY, usize::MAX);
            for other in arcs_by_sphere[j].iter().filter(|a| a.neighbour == i) {
                let t = (other.direction * (psi - other.psi_start)).rem_euclid(TAU);
                let miss = if t <= other.sweep { 0.0 } else { (t - other.sweep).min(TAU - t) };
                if miss < best.0 {
                    best = (miss, other.patch);
                }
            }
            if best.1 != usize::MAX {
                glue.union(arc.patch, best.1);
            }
        }
    }
    let mut component_of_root = std::collections::HashMap::new();
    let component: Vec<usize> = (0..patches.len())
        .map(|k| {
            let root = glue.find(k);
            let next = component_of_root.len();
            *component_of_root.entry(root).or_insert(next)
        })
        .collect();
    let mut exterior = vec![false; component_of_root.len()];
    for &k in &outer_patch_of_top {
        exterior[component[k]] = true;
    }
    ExposedBoundary { patches, component, exterior, round_off }
}

/// Two unit vectors completing `axis` to a right-handed frame `(u1, u2, axis)`.
fn frame(axis: &Vec3) -> (Vec3, Vec3) {
    let helper = if axis.x.abs() < 0.6 { Vec3::x() } else { Vec3::y() };
    let u1 = helper.cross(axis).normalize();
    (u1, axis.cross(&u1))
}

/// Angular distance from `p` to the nearest cap edge, negative inside a cap (`thetas`: the
/// caps' angular radii).
fn margin(caps: &[Cap], thetas: &[f64], p: &Vec3) -> f64 {
    caps.iter()
        .zip(thetas)
        .map(|(cap, theta)| p.dot(&cap.axis).clamp(-1.0, 1.0).acos() - theta)
        .fold(PI, f64::min)
}

/// `count` nearly uniform unit vectors (Fibonacci lattice), candidate projection poles.
fn fibonacci_directions(count: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|k| {
            let z = 1.0 - (2 * k + 1) as f64 / count as f64;
            let rho = (1.0 - z * z).sqrt();
            let phi = golden * k as f64;
            Vec3::new(rho * phi.cos(), rho * phi.sin(), z)
        })
        .collect()
}

/// Margin (radians) from every cap edge that makes a pole good enough: the disks' images then
/// stay within a few times the sphere's own scale.
const GOOD_POLE_MARGIN: f64 = 0.05;

/// An exposed point of the unit sphere far from every cap edge, for the projection pole. The
/// top sphere of a piece uses +z (the bulk side) when it is exposed. `None`: no exposed point.
fn choose_pole(caps: &[Cap], is_top: bool, directions: &[Vec3]) -> Option<Vec3> {
    let up = Vec3::z();
    if caps.is_empty() {
        return Some(up);
    }
    let thetas: Vec<f64> = caps.iter().map(|c| c.cos_theta.acos()).collect();
    if is_top {
        let m = margin(caps, &thetas, &up);
        if m > 0.0 {
            return Some(up);
        }
    }
    // Dot products decide "exposed" and "good" (p . a <= cos(theta + margin)); the angular
    // margin itself is computed only for exposed candidates that are not good enough.
    let good: Vec<f64> = thetas.iter().map(|t| if t + GOOD_POLE_MARGIN < PI { (t + GOOD_POLE_MARGIN).cos() } else { -2.0 }).collect();
    let mut best = (f64::NEG_INFINITY, up);
    let mut consider = |p: Vec3| {
        if !p.iter().all(|v| v.is_finite()) {
            return false;
        }
        if caps.iter().zip(&good).all(|(c, g)| p.dot(&c.axis) <= *g) {
            best = (GOOD_POLE_MARGIN, p);
            return true;
        }
        if caps.iter().all(|c| p.dot(&c.axis) < c.cos_theta) {
            let m = margin(caps, &thetas, &p);
            if m > best.0 {
                best = (m, p);
            }
        }
        false
    };
    // First away from the caps' mean axis (usually the most exposed side), then a Fibonacci
    // lattice of directions, then points just outside each cap edge: a patch too small for the
    // lattice still borders some cap.
    let away = -caps.iter().fold(Vec3::zeros(), |s, c| s + c.axis);
    if away.norm() > 1e-9 && consider(away.normalize()) {
        return Some(best.1);
    }
    for p in directions {
        if consider(*p) {
            return Some(best.1);
        }
    }
    for (cap, theta) in caps.iter().zip(&thetas) {
        let (u1, u2) = frame(&cap.axis);
        for eta in [1e-2, 1e-4] {
            let t = theta + eta;
            for s in 0..16 {
                let psi = TAU * s as f64 / 16.0;
                let p = t.cos() * cap.axis + t.sin() * (psi.cos() * u1 + psi.sin() * u2);
                if consider(p) {
                    return Some(best.1);
                }
            }
        }
    }
    (best.0 > 1e-9).then_some(best.1)
}

/// Exposed arc record from [`sphere_patches`]: (face, cap index, unit midpoint, psi start,
/// sweep, direction about the cap axis).
type ArcRecord = (usize, usize, Vec3, f64, f64, f64);

/// Areas (unit sphere) of the exposed patches of a sphere with `caps`, projected from the
/// exposed `pole`; face 0 is the patch holding the pole. Also the exposed arcs per face.
fn sphere_patches(caps: &[Cap], pole: Vec3) -> (Vec<f64>, Vec<ArcRecord>) {
    if caps.is_empty() {
        return (vec![4.0 * PI], Vec::new());
    }
    let (e1, e2) = frame(&pole);
    // Cap {p . a >= cos theta} not holding the pole -> disk centre a_perp / (c - a_z),
    // radius sin theta / (c - a_z) (a_z = a . pole < c).
    let circles: Vec<Circle> = caps
        .iter()
        .map(|cap| {
            let az = cap.axis.dot(&pole);
            let denom = cap.cos_theta - az;
            Circle { centre: [cap.axis.dot(&e1) / denom, cap.axis.dot(&e2) / denom], radius: cap.sin_theta / denom }
        })
        .collect();
    let unproject = |q: [f64; 2]| {
        let s = q[0] * q[0] + q[1] * q[1];
        ((2.0 * q[0]) * e1 + (2.0 * q[1]) * e2 + (s - 1.0) * pole) / (s + 1.0)
    };
    let arrangement = trace2d::trace(&circles);
    let face_of = |c: usize| arrangement.cycle_face[c].map_or(0, |f| f + 1);
    let faces = 1 + arrangement.bounded_faces.len();
    let mut cycle_area_sum = vec![0.0; faces];
    let mut cycle_count = vec![0usize; faces];
    let mut arcs_out = Vec::new();
    for (ci, cycle) in arrangement.cycles.iter().enumerate() {
        let face = face_of(ci);
        // Walk each arc on the sphere: its end points, sweep and direction about its cap axis.
        let mut walked = Vec::with_capacity(cycle.arcs.len());
        for arc in &cycle.arcs {
            let circle = &circles[arc.circle];
            let cap = &caps[arc.circle];
            let (u1, u2) = frame(&cap.axis);
            let psi = |p: &Vec3| p.dot(&u2).atan2(p.dot(&u1));
            let start = unproject(circle.point(arc.start));
            let end = unproject(circle.point(arc.start + arc.sweep));
            let mid = unproject(circle.point(arc.start + 0.5 * arc.sweep));
            let (ps, pm, pe) = (psi(&start), psi(&mid), psi(&end));
            let (sweep, direction) = if arc.sweep >= TAU {
                let quarter = unproject(circle.point(arc.start + 0.25 * arc.sweep));
                let ccw = (psi(&quarter) - ps).rem_euclid(TAU) < PI;
                (TAU, if ccw { 1.0 } else { -1.0 })
            } else {
                let ccw = (pe - ps).rem_euclid(TAU);
                if (pm - ps).rem_euclid(TAU) <= ccw { (ccw, 1.0) } else { (TAU - ccw, -1.0) }
            };
            walked.push((arc.circle, start, end, mid, ps, sweep, direction));
        }
        // Gauss-Bonnet for the region left of the walk (outward normal up).
        let (c0, _, _, m0, _, _, d0) = walked[0];
        let t0 = d0 * caps[c0].axis.cross(&m0);
        let caps_on_left = m0.cross(&t0).dot(&caps[c0].axis) > 0.0;
        let side = if caps_on_left { 1.0 } else { -1.0 };
        let mut geodesic = 0.0;
        let mut turning = 0.0;
        let m = walked.len();
        for k in 0..m {
            let (cap, _, end, _, _, sweep, direction) = walked[k];
            geodesic += side * caps[cap].cos_theta * sweep;
            if m > 1 || sweep < TAU {
                let (next_cap, next_start, _, _, _, _, next_direction) = walked[(k + 1) % m];
                let v = (end + next_start).normalize();
                let t_in = (direction * caps[cap].axis.cross(&v)).normalize();
                let t_out = (next_direction * caps[next_cap].axis.cross(&v)).normalize();
                turning += t_in.cross(&t_out).dot(&v).atan2(t_in.dot(&t_out));
            }
        }
        let left_area = TAU - geodesic - turning;
        let patch_side_area = if caps_on_left { 4.0 * PI - left_area } else { left_area };
        cycle_area_sum[face] += patch_side_area;
        cycle_count[face] += 1;
        for (cap, _, _, mid, ps, sweep, direction) in walked {
            arcs_out.push((face, cap, mid, ps, sweep, direction));
        }
    }
    // A face with b boundary cycles: A = sum of the areas each cycle bounds - 4 pi (b - 1).
    let areas = (0..faces)
        .map(|f| (cycle_area_sum[f] - 4.0 * PI * (cycle_count[f] as f64 - 1.0)).clamp(0.0, 4.0 * PI))
        .collect();
    (areas, arcs_out)
}

