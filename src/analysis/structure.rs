//! Size and shape of one aggregate: radius of gyration, equivalent diameter, longest dimension,
//! coordination number (and, from [`crate::analysis::fractal`], its fractal dimension).
//!
//! Masses are solid amounts: volume r^3 in 3D, area r^2 in 2D (the common factors 4 pi/3 and
//! pi cancel). Overlaps between particles are not subtracted (they are at most round-off for
//! touching particles).

use crate::analysis::aggregates::Aggregate;
use crate::analysis::fractal::{correlation_dimension, even_cut_dimension, gyration_dimension, mass_radius_dimension, subcluster_dimension};
use crate::geom::{Dim, Vec3};

/// Which radius of gyration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gyration {
    /// Of the mass-weighted centres only: R_g^2 = sum m_i |c_i - c_cm|^2 / sum m_i. The usual
    /// convention of the mass-radius relation N = k_f (R_g/a)^D_f (Filippov et al. 2000), used
    /// for the `radius_of_gyration` column and the ensemble fit.
    Centres,
    /// Of the solid particles: adds each particle's own gyration, 3/5 r^2 for a sphere and 1/2
    /// r^2 for a disc, to the sum above (so a single particle has R_g = sqrt(3/5) r or r/sqrt 2).
    WithPrimaries,
}

/// Solid amount of a particle of radius r, up to a constant: r^3 (3D volume), r^2 (2D area).
pub fn solid_weight(dim: Dim, r: f64) -> f64 {
    match dim {
        Dim::Two => r * r,
        Dim::Three => r * r * r,
    }
}

/// Mass-weighted centre of `positions`.
pub fn centre_of_mass(dim: Dim, positions: &[Vec3], radii: &[f64]) -> Vec3 {
    let mut sum = Vec3::zeros();
    let mut total = 0.0;
    for (p, &r) in positions.iter().zip(radii) {
        let w = solid_weight(dim, r);
        sum += p * w;
        total += w;
    }
    sum / total
}

/// Radius of gyration of a set of particles with solid weights (see [`Gyration`]).
pub fn radius_of_gyration(dim: Dim, positions: &[Vec3], radii: &[f64], kind: Gyration) -> f64 {
    let cm = centre_of_mass(dim, positions, radii);
    let own = match dim {
        Dim::Two => 0.5,
        Dim::Three => 0.6,
    };
    let mut sum = 0.0;
    let mut total = 0.0;
    for (p, &r) in positions.iter().zip(radii) {
        let w = solid_weight(dim, r);
        sum += w * (p - cm).norm_squared();
        if kind == Gyration::WithPrimaries {
            sum += w * own * r * r;
        }
        total += w;
    }
    (sum / total).sqrt()
}

/// Diameter of the circle (2D) or sphere (3D) of the aggregate's total solid area or volume:
/// 2 (sum r^2)^(1/2) or 2 (sum r^3)^(1/3).
pub fn equivalent_diameter(dim: Dim, radii: &[f64]) -> f64 {
    let total: f64 = radii.iter().map(|&r| solid_weight(dim, r)).sum();
    match dim {
        Dim::Two => 2.0 * total.sqrt(),
        Dim::Three => 2.0 * total.cbrt(),
    }
}

/// Largest surface-to-surface extent, max over pairs of |c_i - c_j| + r_i + r_j (2 r for one
/// particle); exact.
///
/// Not all pairs: with s_i = |c_i - m| + r_i about a centre m, |c_i - c_j| + r_i + r_j <= s_i +
/// s_j (triangle inequality), so after sorting by s the pair loop stops as soon as s_i + s_j
/// cannot beat the best pair found, which starts from a double sweep (farthest from the
/// outermost, then farthest from that). Fractal and elongated aggregates leave a handful of
/// candidates; a compact ball leaves its outer shell, O(N^(2/3)) particles, so the cost is at
/// worst O(N^(4/3)) for compact shapes.
pub fn longest_dimension(positions: &[Vec3], radii: &[f64]) -> f64 {
    let n = positions.len();
    if n == 0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (positions[0], positions[0]);
    for p in positions {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let m = (lo + hi) * 0.5;
    let mut order: Vec<(f64, usize)> = (0..n)
        .map(|i| ((positions[i] - m).norm() + radii[i], i))
        .collect();
    order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
    let extent = |i: usize, j: usize| (positions[i] - positions[j]).norm() + radii[i] + radii[j];
    let farthest = |i: usize| {
        (0..n)
            .map(|j| (extent(i, j), j))
            .fold((2.0 * radii[i], i), |a, b| if b.0 > a.0 { b } else { a })
    };
    let (d1, j1) = farthest(order[0].1);
    let (d2, _) = farthest(j1);
    let mut best = d1.max(d2);
    for a in 0..n {
        let (sa, i) = order[a];
        if sa + order[0].0 <= best {
            break;
        }
        for &(sb, j) in &order[a + 1..] {
            if sa + sb <= best {
                break;
            }
            best = best.max(extent(i, j));
        }
    }
    best
}

/// Mean number of contacts per particle: 2 n_contacts / n_particles (0 for a lone particle).
pub fn coordination_number(n_particles: usize, n_contacts: usize) -> f64 {
    if n_particles == 0 {
        0.0
    } else {
        2.0 * n_contacts as f64 / n_particles as f64
    }
}

/// The structure of one aggregate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AggregateStructure {
    pub n_particles: usize,
    /// [`Gyration::Centres`].
    pub radius_of_gyration: f64,
    /// [`Gyration::WithPrimaries`].
    pub radius_of_gyration_with_primaries: f64,
    pub equivalent_diameter: f64,
    pub longest_dimension: f64,
    pub coordination_number: f64,
    /// The sub-cluster estimate ([`subcluster_dimension`]: the join hierarchy, else even cuts); `None` when the aggregate is too
    /// small for it or its contacts do not connect it.
    pub fractal_dimension: Option<f64>,
    /// k_f of the same fit.
    pub fractal_prefactor: Option<f64>,
    /// The other estimators, for comparison ([`correlation_dimension`],
    /// [`mass_radius_dimension`], [`gyration_dimension`]).
    pub fractal_dimension_correlation_integral: Option<f64>,
    pub fractal_dimension_mass_radius: Option<f64>,
    pub fractal_dimension_gyration: Option<f64>,
    /// The sub-cluster fit over recursive most-even cuts ([`even_cut_dimension`]; the former
    /// `fractal_dimension`, and its fallback).
    pub fractal_dimension_even_cuts: Option<f64>,
}

/// Measures one (unwrapped) aggregate.
pub fn measure_aggregate(dim: Dim, aggregate: &Aggregate) -> AggregateStructure {
    let (p, r) = (&aggregate.positions, &aggregate.radii);
    let contacts: Vec<(usize, usize)> = aggregate.contacts.iter().map(|c| (c.a, c.b)).collect();
    let subclusters = subcluster_dimension(dim, p, r, &contacts);
    let with_primaries = radius_of_gyration(dim, p, r, Gyration::WithPrimaries);
    let mean_radius = r.iter().sum::<f64>() / r.len().max(1) as f64;
    AggregateStructure {
        n_particles: aggregate.len(),
        radius_of_gyration: radius_of_gyration(dim, p, r, Gyration::Centres),
        radius_of_gyration_with_primaries: with_primaries,
        equivalent_diameter: equivalent_diameter(dim, r),
        longest_dimension: longest_dimension(p, r),
        coordination_number: coordination_number(aggregate.len(), aggregate.contacts.len()),
        fractal_dimension: subclusters.map(|f| f.fractal_dimension),
        fractal_prefactor: subclusters.map(|f| f.prefactor),
        fractal_dimension_correlation_integral: correlation_dimension(dim, p, r),
        fractal_dimension_mass_radius: mass_radius_dimension(dim, p, r),
        fractal_dimension_gyration: gyration_dimension(aggregate.len(), with_primaries, mean_radius),
        fractal_dimension_even_cuts: even_cut_dimension(dim, p, r, &contacts).map(|f| f.fractal_dimension),
    }
}
