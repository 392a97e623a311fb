//! The Go-chess surface of an aggregate (Peng et al., Powder Technology 2014; definitions in
//! README, "The Go-chess surface"): which part of the particles' surface a probe of radius `r_p`
//! coming from the bulk liquid can touch (external), which part faces closed pores, and which
//! part lies in crevices no probe reaches (inaccessible).
//!
//! - [`trace2d`]: exact trace of the boundary of a union of circles (2D aggregates, slices).
//! - [`sphere3d`]: exact (Gauss-Bonnet) areas of the exposed patches of a union of spheres,
//!   with cavities found from the connectivity of the boundary, not from a grid.
//! - [`section`]: slices and projections of 3D aggregates, traced in 2D.
//! - [`picture`]: SVG and PNG drawings of a 2D trace.

pub mod section;
pub mod sphere3d;
pub mod trace2d;

use crate::geom::Dim;

use rapier3d_f64::parry::bounding_volume::Aabb;
use rapier3d_f64::parry::math::Vector;
use rapier3d_f64::parry::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};

pub use sphere3d::Surface3d;
pub use trace2d::Surface2d;

/// Relative tolerance under which two circles (spheres) count as touching:
/// `|d - (R_i + R_j)| <= TANGENCY_TOLERANCE (R_i + R_j)`. Touching pairs are joined at one
/// point (the `r_p -> 0+` limit). The arc this can hide on an overlap of that
/// size is at most `2 sqrt(2e-10) R ~ 3e-5 R`; genuine DEM overlaps are far larger and are
/// computed exactly.
pub const TANGENCY_TOLERANCE: f64 = 1e-10;

/// The Go-chess surface of one aggregate, in 2D (perimeters) or 3D (areas), in the particle
/// file's length unit.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceResult {
    pub dim: Dim,
    pub probe_radius: f64,
    /// Particle surface not inside another particle (the `r_p = 0` boundary).
    pub total_surface: f64,
    /// Particle surface a probe from the bulk can touch.
    pub external_surface: f64,
    /// Particle surface facing closed pores (probe fits but cannot get there from outside).
    pub closed_pore_surface: f64,
    /// `total - external - closed_pore`: crevices narrower than the probe.
    pub inaccessible_surface: f64,
    pub n_closed_pores: usize,
    /// 2D: area of each closed pore of the expanded union; 3D: particle area facing each
    /// cavity (cavity volumes are not computed). Largest first.
    pub pore_sizes: Vec<f64>,
    /// 2D: area enclosed by the external boundary moved back to the particles (see
    /// [`trace2d::Surface2d::envelope_area`]); 3D: `None`.
    pub envelope_area: Option<f64>,
    /// Bound on the numerical error of each surface value (round-off for the exact methods).
    pub error_estimate: f64,
    /// External surface per member particle, in the order of `members`.
    pub per_particle_external: Vec<f64>,
    /// Closed-pore surface per member particle, in the order of `members`.
    pub per_particle_closed_pore: Vec<f64>,
    /// Total (`r_p = 0`) surface per member particle, in the order of `members`.
    pub per_particle_total: Vec<f64>,
}

/// Go-chess surface of an aggregate found by [`crate::analysis::aggregates::find_aggregates`]
/// (its own unwrapped positions and radii), for `flocdem analyze`'s surface columns.
pub fn surface_of_aggregate(dim: Dim, aggregate: &crate::analysis::aggregates::Aggregate, probe_radius: f64) -> SurfaceResult {
    match dim {
        Dim::Two => {
            let centres: Vec<[f64; 2]> = aggregate.positions.iter().map(|p| [p.x, p.y]).collect();
            trace2d::surface_2d(&centres, &aggregate.radii, probe_radius).into_result(probe_radius)
        }
        Dim::Three => {
            let centres: Vec<[f64; 3]> = aggregate.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
            sphere3d::surface_3d(&centres, &aggregate.radii, probe_radius).into_result(probe_radius)
        }
    }
}

/// The surface columns of `flocdem analyze`'s table for one aggregate
/// (`row.surface = surface_columns(set.dim, aggregate, probe_radius)`).
pub fn surface_columns(dim: Dim, aggregate: &crate::analysis::aggregates::Aggregate, probe_radius: f64) -> crate::analysis::measured::SurfaceColumns {
    let s = surface_of_aggregate(dim, aggregate, probe_radius);
    crate::analysis::measured::SurfaceColumns {
        total_surface: Some(s.total_surface),
        external_surface: Some(s.external_surface),
        closed_pore_surface: Some(s.closed_pore_surface),
        inaccessible_surface: Some(s.inaccessible_surface),
        n_closed_pores: Some(s.n_closed_pores),
    }
}

/// Sets up to this size skip the BVH in [`candidate_pairs`].
const SMALL_SET: usize = 24;

/// Pairs `(i, j)`, `i < j`, whose balls `(centre, radius)` may overlap or touch, from a parry
/// BVH self-traversal (boxes inflated by the tangency tolerance so touching pairs are kept).
/// The caller tests the exact distance.
pub(crate) fn candidate_pairs(centres: &[[f64; 3]], radii: &[f64]) -> Vec<(usize, usize)> {
    if centres.len() < 2 {
        return Vec::new();
    }
    // A handful of circles (one sphere's caps, a tiny aggregate): a tree costs more than
    // testing the few pairs directly.
    if centres.len() <= SMALL_SET {
        let mut pairs = Vec::new();
        for i in 0..centres.len() {
            for j in i + 1..centres.len() {
                let reach = (radii[i] + radii[j]) * (1.0 + 4.0 * TANGENCY_TOLERANCE);
                if (0..3).all(|k| (centres[i][k] - centres[j][k]).abs() <= reach) {
                    pairs.push((i, j));
                }
            }
        }
        return pairs;
    }
    let leaves: Vec<Aabb> = centres
        .iter()
        .zip(radii)
        .map(|(c, &r)| {
            let h = r * (1.0 + 4.0 * TANGENCY_TOLERANCE) + f64::MIN_POSITIVE;
            Aabb::new(Vector::new(c[0] - h, c[1] - h, c[2] - h), Vector::new(c[0] + h, c[1] + h, c[2] + h))
        })
        .collect();
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
    let mut workspace = BvhWorkspace::default();
    let mut pairs = Vec::new();
    bvh.traverse_bvtt_single_tree::<false>(&mut workspace, &mut |a, b| {
        let (a, b) = (a as usize, b as usize);
        if a != b {
            pairs.push((a.min(b), a.max(b)));
        }
    });
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}
