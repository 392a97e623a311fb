//! Exact trace of the boundary of a union of circles (README, "The Go-chess surface").
//!
//! Each circle loses the arcs covered by its neighbours (found with a parry BVH); the free
//! arcs that remain are the boundary of the union U. A stone rolling around U walks a free arc
//! until it meets the next circle and switches to it; the closed walks are the boundary cycles.
//! Walked with U on the left, the outer boundary of a piece of U has positive signed area and
//! the boundary of a hole (a bounded component of the free space F) negative. Lengths and
//! areas come from angles and Green's theorem, so they are exact to round-off.
//!
//! Degenerate input: identical circles and circles inside another are dropped; pairs touching
//! within [`super::TANGENCY_TOLERANCE`] cover a single point, which splits the free arc there
//! so the walk switches circles at the contact (the `r_p -> 0+` limit). Where several free
//! arcs start at the same vertex (three circles through one point, touching circles), the
//! walk takes the sharpest right turn, which keeps the face of F on its right.

use super::{SurfaceResult, TANGENCY_TOLERANCE, candidate_pairs};
use crate::geom::Dim;
use std::f64::consts::TAU;

/// A circle in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub centre: [f64; 2],
    pub radius: f64,
}

impl Circle {
    /// The point at polar angle `angle` on this circle.
    pub fn point(&self, angle: f64) -> [f64; 2] {
        [self.centre[0] + self.radius * angle.cos(), self.centre[1] + self.radius * angle.sin()]
    }
}

/// A free arc of one circle, walked counter-clockwise from `start` through `sweep` radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Index of the circle in the input slice.
    pub circle: usize,
    pub start: f64,
    pub sweep: f64,
}

/// A closed walk along the boundary of U, with U on its left.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    pub arcs: Vec<Arc>,
    /// Green's-theorem area enclosed: positive for the outer boundary of a piece of U,
    /// negative for the boundary of a hole.
    pub signed_area: f64,
}

/// A bounded component of the free space (a closed pore): one hole cycle and the outer cycles
/// of any pieces of U lying inside it.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedFace {
    pub cycles: Vec<usize>,
    pub area: f64,
}

/// The traced boundary of a union of circles.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrangement {
    pub circles: Vec<Circle>,
    pub cycles: Vec<Cycle>,
    /// For each cycle, the bounded face it borders, or `None` for the unbounded face.
    pub cycle_face: Vec<Option<usize>>,
    pub bounded_faces: Vec<BoundedFace>,
}

/// Free arcs shorter than this (relative to the largest radius) are dropped: they are
/// round-off at vertices shared by three or more circles. Dropping a genuine arc that short
/// changes a perimeter by at most 1e-10 R.
const MIN_ARC_LENGTH: f64 = 1e-10;

/// One free arc during the trace, with its end points (in shifted coordinates).
struct FreeArc {
    arc: Arc,
    from: [f64; 2],
    to: [f64; 2],
    full: bool,
}

/// Traces the boundary of the union of `circles`. Circles with a non-positive or non-finite
/// radius are ignored.
pub fn trace(circles: &[Circle]) -> Arrangement {
    let n = circles.len();
    // Work about the mean centre so large offsets do not cost precision.
    let (mut mx, mut my) = (0.0, 0.0);
    for c in circles {
        mx += c.centre[0];
        my += c.centre[1];
    }
    if n > 0 {
        mx /= n as f64;
        my /= n as f64;
    }
    let local: Vec<Circle> = circles
        .iter()
        .map(|c| Circle { centre: [c.centre[0] - mx, c.centre[1] - my], radius: c.radius })
        .collect();
    let mut alive: Vec<bool> = local
        .iter()
        .map(|c| c.radius > 0.0 && c.radius.is_finite() && c.centre.iter().all(|v| v.is_finite()))
        .collect();
    let max_radius = local.iter().zip(&alive).filter(|(_, a)| **a).map(|(c, _)| c.radius).fold(0.0, f64::max);

    let centres3: Vec<[f64; 3]> = local.iter().map(|c| [c.centre[0], c.centre[1], 0.0]).collect();
    let radii: Vec<f64> = local.iter().zip(&alive).map(|(c, &a)| if a { c.radius } else { 0.0 }).collect();
    let mut overlapping = Vec::new();
    for (i, j) in candidate_pairs(&centres3, &radii) {
        if !alive[i] || !alive[j] {
            continue;
        }
        let (ci, cj) = (&local[i], &local[j]);
        let d = (cj.centre[0] - ci.centre[0]).hypot(cj.centre[1] - ci.centre[1]);
        let tol = TANGENCY_TOLERANCE * (ci.radius + cj.radius);
        if d > ci.radius + cj.radius + tol {
            continue;
        }
        let j_inside_i = d + cj.radius <= ci.radius + tol;
        let i_inside_j = d + ci.radius <= cj.radius + tol;
        match (j_inside_i, i_inside_j) {
            (true, true) => overlapping.push((i, j, f64::NAN)), // identical: settled below
            (true, false) => overlapping.push((j, i, f64::INFINITY)),
            (false, true) => overlapping.push((i, j, f64::INFINITY)),
            (false, false) => overlapping.push((i, j, d)),
        }
    }
    // Drop circles inside another (first element of an INFINITY pair) and the higher index of
    // identical pairs; a circle inside a dropped circle is inside its container too.
    for &(i, j, d) in &overlapping {
        if d.is_nan() {
            alive[i.max(j)] = false;
        } else if d.is_infinite() {
            alive[i] = false;
        }
    }
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut covered: Vec<Vec<(f64, f64)>> = vec![Vec::new(); n];
    for &(i, j, d) in &overlapping {
        if !d.is_finite() || !alive[i] || !alive[j] {
            continue;
        }
        neighbours[i].push(j);
        neighbours[j].push(i);
        for (a, b) in [(i, j), (j, i)] {
            let (ca, cb) = (&local[a], &local[b]);
            let phi = (cb.centre[1] - ca.centre[1]).atan2(cb.centre[0] - ca.centre[0]);
            let tol = TANGENCY_TOLERANCE * (ca.radius + cb.radius);
            // Half-angle of the arc of `a` inside `b`: law of cosines; touching covers a point.
            let alpha = if d >= ca.radius + cb.radius - tol {
                0.0
            } else {
                ((ca.radius * ca.radius + d * d - cb.radius * cb.radius) / (2.0 * ca.radius * d))
                    .clamp(-1.0, 1.0)
                    .acos()
            };
            covered[a].push((phi - alpha, 2.0 * alpha));
        }
    }

    let mut arcs: Vec<FreeArc> = Vec::new();
    let mut arcs_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        if !alive[i] {
            continue;
        }
        let c = &local[i];
        if covered[i].is_empty() {
            let p = c.point(0.0);
            arcs_of[i].push(arcs.len());
            arcs.push(FreeArc { arc: Arc { circle: i, start: 0.0, sweep: TAU }, from: p, to: p, full: true });
            continue;
        }
        for (start, end) in free_intervals(&mut covered[i]) {
            // Arcs of round-off length sit at vertices where three or more circles meet;
            // their neighbours link across them by position.
            if (end - start) * c.radius < MIN_ARC_LENGTH * max_radius {
                continue;
            }
            arcs_of[i].push(arcs.len());
            arcs.push(FreeArc {
                arc: Arc { circle: i, start, sweep: end - start },
                from: c.point(start),
                to: c.point(end),
                full: false,
            });
        }
    }

    // Successor of each arc: the free arc starting where it ends, on its own circle or a neighbour.
    let match_tol = 1e-8 * max_radius;
    let mut next = vec![usize::MAX; arcs.len()];
    let mut candidates: Vec<usize> = Vec::new();
    for (k, a) in arcs.iter().enumerate() {
        if a.full {
            next[k] = k;
            continue;
        }
        let i = a.arc.circle;
        candidates.clear();
        let mut nearest = (f64::INFINITY, usize::MAX);
        for &m in std::iter::once(&i).chain(neighbours[i].iter()) {
            for &b in &arcs_of[m] {
                if b == k || arcs[b].full {
                    continue;
                }
                let (dx, dy) = (arcs[b].from[0] - a.to[0], arcs[b].from[1] - a.to[1]);
                let dist = dx * dx + dy * dy;
                if dist <= match_tol * match_tol {
                    candidates.push(b);
                }
                if dist < nearest.0 {
                    nearest = (dist, b);
                }
            }
        }
        next[k] = match candidates.len() {
            0 => nearest.1,
            1 => candidates[0],
            _ => sharpest_right_turn(&local, &arcs, k, &candidates),
        };
    }

    let mut used = vec![false; arcs.len()];
    let mut cycles = Vec::new();
    for s in 0..arcs.len() {
        if used[s] {
            continue;
        }
        let mut cycle_arcs = Vec::new();
        let mut area = 0.0;
        let mut cur = s;
        loop {
            used[cur] = true;
            let arc = arcs[cur].arc;
            area += arc_area_term(&local[arc.circle], arc.start, arc.sweep);
            cycle_arcs.push(arc);
            let nxt = next[cur];
            if nxt == usize::MAX || nxt == s || used[nxt] {
                break;
            }
            cur = nxt;
        }
        cycles.push(Cycle { arcs: cycle_arcs, signed_area: area });
    }

    let (cycle_face, bounded_faces) = classify_faces(&local, &cycles);
    Arrangement { circles: circles.to_vec(), cycles, cycle_face, bounded_faces }
}

/// Free angular intervals `(start, end)`, `start < end`, of a circle whose covered intervals
/// are `(start, length)`. Empty when the circle is covered all round.
fn free_intervals(covered: &mut [(f64, f64)]) -> Vec<(f64, f64)> {
    for iv in covered.iter_mut() {
        iv.0 = iv.0.rem_euclid(TAU);
    }
    covered.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::with_capacity(covered.len());
    for &(s, len) in covered.iter() {
        let e = s + len;
        match merged.last_mut() {
            Some(last) if s <= last.1 => last.1 = last.1.max(e),
            _ => merged.push((s, e)),
        }
    }
    // Intervals running past 2 pi wrap onto the first ones.
    while merged.len() > 1 {
        let last = *merged.last().unwrap();
        if last.1 < merged[0].0 + TAU {
            break;
        }
        merged.pop();
        merged[0] = (last.0 - TAU, merged[0].1.max(last.1 - TAU));
        while merged.len() > 1 && merged[0].1 >= merged[1].0 {
            let second = merged.remove(1);
            merged[0].1 = merged[0].1.max(second.1);
        }
    }
    if merged.iter().any(|&(s, e)| e - s >= TAU) {
        return Vec::new();
    }
    let m = merged.len();
    (0..m)
        .map(|k| {
            let end = if k + 1 == m { merged[0].0 + TAU } else { merged[k + 1].0 };
            (merged[k].1, end)
        })
        .collect()
}

/// Among free arcs starting at the end of arc `k`, the first met turning counter-clockwise
/// from the way back along `k`: the face of F on the walker's right stays the same face.
fn sharpest_right_turn(circles: &[Circle], arcs: &[FreeArc], k: usize, candidates: &[usize]) -> usize {
    let a = &arcs[k];
    let p = a.to;
    let step = |sweep: f64| (1e-4f64).min(0.5 * sweep);
    let back = circles[a.arc.circle].point(a.arc.start + a.arc.sweep - step(a.arc.sweep));
    let back_angle = (back[1] - p[1]).atan2(back[0] - p[0]);
    let mut best = (f64::INFINITY, candidates[0]);
    for &b in candidates {
        let arc = arcs[b].arc;
        let q = circles[arc.circle].point(arc.start + step(arc.sweep));
        let mut turn = ((q[1] - p[1]).atan2(q[0] - p[0]) - back_angle).rem_euclid(TAU);
        if turn == 0.0 {
            turn = TAU;
        }
        if turn < best.0 {
            best = (turn, b);
        }
    }
    best.1
}

/// Green's theorem: `1/2 closed-integral (x dy - y dx)` along an arc of `circle` from `start`
/// through `sweep` (negative: clockwise).
pub(crate) fn arc_area_term(circle: &Circle, start: f64, sweep: f64) -> f64 {
    let (r, [cx, cy]) = (circle.radius, circle.centre);
    let end = start + sweep;
    0.5 * (r * r * sweep + cx * r * (end.sin() - start.sin()) - cy * r * (end.cos() - start.cos()))
}

/// Assigns each cycle to the unbounded face (`None`) or to the closed pore it borders. Holes
/// (negative cycles) each bound a pore; the outer cycle of a piece of U lying inside a hole of
/// another piece borders that pore too.
fn classify_faces(circles: &[Circle], cycles: &[Cycle]) -> (Vec<Option<usize>>, Vec<BoundedFace>) {
    let mut cycle_face = vec![None; cycles.len()];
    let mut faces = Vec::new();
    let holes: Vec<usize> = (0..cycles.len()).filter(|&c| cycles[c].signed_area < 0.0).collect();
    for &h in &holes {
        cycle_face[h] = Some(faces.len());
        faces.push(BoundedFace { cycles: vec![h], area: -cycles[h].signed_area });
    }
    let outers: Vec<usize> = (0..cycles.len()).filter(|&c| cycles[c].signed_area >= 0.0).collect();
    if outers.len() > 1 && !holes.is_empty() {
        for &o in &outers {
            let arc = cycles[o].arcs[0];
            let probe = circles[arc.circle].point(arc.start + 0.5 * arc.sweep);
            let mut inner: Option<(f64, usize)> = None;
            for (f, &h) in holes.iter().enumerate() {
                let area = -cycles[h].signed_area;
                if inner.is_none_or(|(a, _)| area < a) && encloses(circles, &cycles[h], probe) {
                    inner = Some((area, f));
                }
            }
            if let Some((_, f)) = inner {
                cycle_face[o] = Some(f);
                faces[f].cycles.push(o);
                faces[f].area -= cycles[o].signed_area;
            }
        }
    }
    (cycle_face, faces)
}

/// Whether `p` lies inside the closed curve `cycle` (crossings of the ray towards +x).
fn encloses(circles: &[Circle], cycle: &Cycle, p: [f64; 2]) -> bool {
    let mut crossings = 0usize;
    for arc in &cycle.arcs {
        let c = &circles[arc.circle];
        let dy = p[1] - c.centre[1];
        if dy.abs() >= c.radius {
            continue;
        }
        let dx = (c.radius * c.radius - dy * dy).sqrt();
        for x in [c.centre[0] - dx, c.centre[0] + dx] {
            if x > p[0] {
                let angle = dy.atan2(x - c.centre[0]);
                if (angle - arc.start).rem_euclid(TAU) < arc.sweep {
                    crossings += 1;
                }
            }
        }
    }
    crossings % 2 == 1
}

/// The Go-chess surface of a 2D aggregate, perimeters in the input's length unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface2d {
    pub probe_radius: f64,
    /// Particle perimeter not inside another particle (`r_p = 0`).
    pub total_perimeter: f64,
    pub external_perimeter: f64,
    pub closed_pore_perimeter: f64,
    /// `total - external - closed`, clamped at 0 against round-off.
    pub inaccessible_perimeter: f64,
    /// Area of each closed pore of the expanded union, largest first.
    pub pore_areas: Vec<f64>,
    /// Area enclosed by the external boundary moved back to the particles: particle arcs
    /// joined by the probe's arcs where it touches two particles (the probe's inner path).
    /// Exact while those probe arcs do not cross each other; where they do (a crevice whose
    /// mouth is narrower than the probe's reach), the crossing loop is subtracted, so the value
    /// is then a slight underestimate.
    pub envelope_area: f64,
    /// External perimeter per input circle.
    pub per_particle_external: Vec<f64>,
    /// Perimeter facing closed pores per input circle.
    pub per_particle_closed_pore: Vec<f64>,
    /// Perimeter not inside another circle (`r_p = 0`) per input circle.
    pub per_particle_total: Vec<f64>,
    /// The trace of the expanded circles (radius `r_i + r_p`), for drawing.
    pub arrangement: Arrangement,
}

impl Surface2d {
    pub fn n_closed_pores(&self) -> usize {
        self.pore_areas.len()
    }

    /// Bound on round-off: a few ulps per arc, relative to the total perimeter.
    pub fn error_estimate(&self) -> f64 {
        let arcs: usize = self.arrangement.cycles.iter().map(|c| c.arcs.len()).sum();
        64.0 * f64::EPSILON * (arcs.max(1) as f64) * self.total_perimeter.max(f64::MIN_POSITIVE)
    }

    pub fn into_result(self, probe_radius: f64) -> SurfaceResult {
        SurfaceResult {
            dim: Dim::Two,
            probe_radius,
            total_surface: self.total_perimeter,
            external_surface: self.external_perimeter,
            closed_pore_surface: self.closed_pore_perimeter,
            inaccessible_surface: self.inaccessible_perimeter,
            n_closed_pores: self.pore_areas.len(),
            pore_sizes: self.pore_areas.clone(),
            envelope_area: Some(self.envelope_area),
            error_estimate: self.error_estimate(),
            per_particle_external: self.per_particle_external,
            per_particle_closed_pore: self.per_particle_closed_pore,
            per_particle_total: self.per_particle_total,
        }
    }
}

/// Go-chess surface of circles `(centres, radii)` for a probe of radius `probe_radius >= 0`.
pub fn surface_2d(centres: &[[f64; 2]], radii: &[f64], probe_radius: f64) -> Surface2d {
    let rp = if probe_radius.is_finite() { probe_radius.max(0.0) } else { 0.0 };
    let particles: Vec<Circle> = centres.iter().zip(radii).map(|(&c, &r)| Circle { centre: c, radius: r }).collect();
    let expanded: Vec<Circle> = particles.iter().map(|c| Circle { centre: c.centre, radius: c.radius + rp }).collect();
    let arrangement = trace(&expanded);
    let bare = if rp > 0.0 { trace(&particles) } else { arrangement.clone() };

    // Arc lengths map back to the particle by r_i / (r_i + r_p): the particle arc spans the same angle.
    let back = |arc: &Arc| radii[arc.circle] * arc.sweep;
    let total_perimeter: f64 = bare.cycles.iter().flat_map(|c| &c.arcs).map(back).sum();
    let mut per_particle_total = vec![0.0; radii.len()];
    for arc in bare.cycles.iter().flat_map(|c| &c.arcs) {
        per_particle_total[arc.circle] += back(arc);
    }
    let mut external = 0.0;
    let mut closed = 0.0;
    let mut per_particle_external = vec![0.0; radii.len()];
    let mut per_particle_closed_pore = vec![0.0; radii.len()];
    let mut envelope_area = 0.0;
    for (c, cycle) in arrangement.cycles.iter().enumerate() {
        let length: f64 = cycle.arcs.iter().map(back).sum();
        if arrangement.cycle_face[c].is_some() {
            closed += length;
            for arc in &cycle.arcs {
                per_particle_closed_pore[arc.circle] += back(arc);
            }
            continue;
        }
        external += length;
        for arc in &cycle.arcs {
            per_particle_external[arc.circle] += back(arc);
        }
        envelope_area += reentrant_area(&particles, &expanded, cycle, rp);
    }
    let inaccessible = total_perimeter - external - closed;
    // Coverage only grows with r_p, so a negative value is round-off.
    let inaccessible_perimeter = if inaccessible < 0.0 { 0.0 } else { inaccessible };
    let mut pore_areas: Vec<f64> = arrangement.bounded_faces.iter().map(|f| f.area).collect();
    pore_areas.sort_by(|a, b| b.total_cmp(a));
    Surface2d {
        probe_radius: rp,
        total_perimeter,
        external_perimeter: external,
        closed_pore_perimeter: closed,
        inaccessible_perimeter,
        pore_areas,
        envelope_area,
        per_particle_external,
        per_particle_closed_pore,
        per_particle_total,
        arrangement,
    }
}

/// Area enclosed by an external cycle moved back to the particles: each arc on its particle,
/// and at each vertex the probe's own arc (centre at the vertex, radius r_p, clockwise) from
/// its contact with one particle to its contact with the next.
fn reentrant_area(particles: &[Circle], expanded: &[Circle], cycle: &Cycle, rp: f64) -> f64 {
    let m = cycle.arcs.len();
    let mut area = 0.0;
    for k in 0..m {
        let arc = cycle.arcs[k];
        area += arc_area_term(&particles[arc.circle], arc.start, arc.sweep);
        if rp > 0.0 && !(m == 1 && arc.sweep >= TAU) {
            let next = cycle.arcs[(k + 1) % m];
            let end = arc.start + arc.sweep;
            let vertex = expanded[arc.circle].point(end);
            let probe = Circle { centre: vertex, radius: rp };
            let turn = (end - next.start).rem_euclid(TAU);
            area += arc_area_term(&probe, end + std::f64::consts::PI, -turn);
        }
    }
    area
}
