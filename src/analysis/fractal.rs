//! Fractal dimension: per aggregate from its core-referenced correlation integral, and over an
//! ensemble from the mass-radius relation N = k_f (R_g/a)^D_f.

use crate::analysis::structure::{Gyration, centre_of_mass, radius_of_gyration};
use crate::geom::{Dim, Vec3};

/// Smallest aggregate given a per-aggregate fractal dimension.
pub const MIN_PARTICLES_FOR_DIMENSION: usize = 30;
/// Inner end of the correlation fit, in mean primary radii a (contact distance).
pub const FIT_INNER_RADII: f64 = 2.0;
/// Outer end of the correlation fit, in radii of gyration.
pub const FIT_OUTER_GYRATION: f64 = 1.2;
/// Reference particles (one end of each counted pair) lie within this many radii of gyration
/// of the centre of mass, so that balls around them reach the edge as little as possible.
pub const CORE_GYRATION: f64 = 0.6;
/// The fit needs at least this ratio of outer to inner radius (so R_g >= 3.3 a).
pub const MIN_FIT_SPAN: f64 = 2.0;
/// Log-spaced radii at which the correlation integral is sampled.
const FIT_SAMPLES: usize = 16;
/// At most this many reference particles (every k-th core particle beyond it).
const MAX_REFERENCES: usize = 256;

/// Per-aggregate fractal dimension by a core-referenced correlation integral (the mass-radius
/// relation around particles, Grassberger and Procaccia, Phys. Rev. Lett. 50, 1983, 346):
/// C(r) = mean number of particle centres within r of a reference particle, which grows as
/// r^D_f inside a fractal. References are the particles within 0.6 R_g of the centre of mass
/// (at most 256 of them, evenly strided), which keeps the balls around them away from the
/// aggregate's edge that bends C(r) over. D_f is the least-squares slope of ln C against ln r at
/// 16 log-spaced r from 2 a (contact, a the mean primary radius) to 1.2 R_g. Cost O(256 N).
///
/// Valid range: `None` below [`MIN_PARTICLES_FOR_DIMENSION`] particles or when the fit would
/// span less than a factor 2 in r (R_g < 3.3 a).
///
/// Known bias, measured on tunable aggregates of N = 200-400 (30 per case): 3D D_f 1.8 /
/// 2.2 / 2.5 give +0.044 / +0.031 / -0.046 (sd 0.032 / 0.028 / 0.035 between aggregates), 2D
/// D_f 1.45 / 1.7 give -0.069 / -0.059 (sd 0.018 / 0.024). On tunable cluster-cluster
/// aggregates (N = 300, 20 per case) the same estimator gives +0.13 / +0.13 (3D 1.8 / 2.2, sd
/// 0.03) and -0.02 / 0.00 (2D 1.45 / 1.7, sd 0.03): aggregates with one mass-radius exponent
/// differ inside according to how they grew, and this estimator sees the inside. The contact shell at r = 2a raises
/// the slope, the finite extent lowers it. Compact aggregates approach the space dimension from
/// below (hexagonal patches of 331 / 1261 / 4921 discs: 1.90 / 1.93 / 1.99; FCC balls of 3e3 /
/// 3e4 spheres: 2.73 / 2.84); Vicsek fractals from above, their dense central cross raising the
/// slope (2D generation 6: +0.05; 3D generation 5: +0.14). Use the ensemble fit ([`fit_mass_radius`]) for
/// D_f itself; this estimator ranks and compares single aggregates.
pub fn correlation_dimension(dim: Dim, positions: &[Vec3], radii: &[f64]) -> Option<f64> {
    let n = positions.len();
    if n < MIN_PARTICLES_FOR_DIMENSION {
        return None;
    }
    let a = radii.iter().sum::<f64>() / n as f64;
    let rg = radius_of_gyration(dim, positions, radii, Gyration::Centres);
    let (inner, outer) = (FIT_INNER_RADII * a, FIT_OUTER_GYRATION * rg);
    if outer.is_nan() || outer < MIN_FIT_SPAN * inner {
        return None;
    }
    let cm = centre_of_mass(dim, positions, radii);
    let core: Vec<usize> = (0..n)
        .filter(|&i| (positions[i] - cm).norm() <= CORE_GYRATION * rg)
        .collect();
    if core.is_empty() {
        return None;
    }
    // counts[s]: pairs whose distance falls in (r_{s-1}, r_s], r_s = inner (outer/inner)^(s/15).
    let step = (outer / inner).ln() / (FIT_SAMPLES - 1) as f64;
    let ln_inner = inner.ln();
    let outer2 = outer * outer;
    let mut counts = [0u64; FIT_SAMPLES];
    let stride = core.len().div_ceil(MAX_REFERENCES);
    for &i in core.iter().step_by(stride) {
        for (j, q) in positions.iter().enumerate() {
            let d2 = (positions[i] - q).norm_squared();
            if j != i && d2 <= outer2 {
                // The 1e-6 keeps pairs touching to round-off inside the first sample, r = 2a.
                let s = ((0.5 * d2.ln() - ln_inner) / step - 1e-6).ceil().max(0.0) as usize;
                counts[s.min(FIT_SAMPLES - 1)] += 1;
            }
        }
    }
    let mut xs = Vec::with_capacity(FIT_SAMPLES);
    let mut ys = Vec::with_capacity(FIT_SAMPLES);
    let mut cumulative = 0u64;
    for (s, c) in counts.iter().enumerate() {
        cumulative += c;
        if cumulative > 0 {
            xs.push(ln_inner + step * s as f64);
            ys.push((cumulative as f64).ln());
        }
    }
    let fit = least_squares(&xs, &ys)?;
    fit.slope.is_finite().then_some(fit.slope)
}

/// A straight-line least-squares fit y = intercept + slope x with standard errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    /// Standard errors from the residual variance, s^2 = sum e^2/(n - 2); 0 when n = 2.
    pub slope_se: f64,
    pub intercept_se: f64,
    pub r_squared: f64,
    pub n: usize,
}

/// Ordinary least squares; `None` with fewer than 2 points or no spread in x.
pub fn least_squares(xs: &[f64], ys: &[f64]) -> Option<LineFit> {
    let n = xs.len();
    if n < 2 || ys.len() != n {
        return None;
    }
    let mx = xs.iter().sum::<f64>() / n as f64;
    let my = ys.iter().sum::<f64>() / n as f64;
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let syy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    if sxx.is_nan() || sxx <= 1e-300 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = xs
        .iter()
        .zip(ys)
        .map(|(x, y)| (y - intercept - slope * x).powi(2))
        .sum();
    let s2 = if n > 2 { sse / (n - 2) as f64 } else { 0.0 };
    Some(LineFit {
        slope,
        intercept,
        slope_se: (s2 / sxx).sqrt(),
        intercept_se: (s2 * (1.0 / n as f64 + mx * mx / sxx)).sqrt(),
        r_squared: if syy > 0.0 { 1.0 - sse / syy } else { 1.0 },
        n,
    })
}

/// Smallest aggregate used in the ensemble fit (monomers have R_g = 0 and dimers carry no
/// information about D_f).
pub const ENSEMBLE_MIN_PARTICLES: usize = 3;

/// The ensemble mass-radius fit ln N = ln k_f + D_f ln(R_g/a).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MassRadiusFit {
    pub fractal_dimension: f64,
    pub fractal_dimension_se: f64,
    pub prefactor: f64,
    /// Standard error of k_f by the delta method, k_f se(ln k_f).
    pub prefactor_se: f64,
    pub ln_prefactor_se: f64,
    pub r_squared: f64,
    /// Mean primary radius a used to scale R_g.
    pub primary_radius: f64,
    pub n_aggregates: usize,
    pub n_particles_min: usize,
    pub n_particles_max: usize,
    pub gyration_ratio_min: f64,
    pub gyration_ratio_max: f64,
}

/// Fits N = k_f (R_g/a)^D_f over the aggregates with at least `min_particles` (at least
/// [`ENSEMBLE_MIN_PARTICLES`]) particles and R_g > 0. `sizes[k]` and `gyration_radii[k]`
/// describe aggregate k (R_g by [`Gyration::Centres`]). `None` when fewer than 3 aggregates
/// qualify or they all have one size.
pub fn fit_mass_radius(
    sizes: &[usize],
    gyration_radii: &[f64],
    primary_radius: f64,
    min_particles: usize,
) -> Option<MassRadiusFit> {
    let min_particles = min_particles.max(ENSEMBLE_MIN_PARTICLES);
    let used: Vec<(usize, f64)> = sizes
        .iter()
        .zip(gyration_radii)
        .filter(|(n, rg)| **n >= min_particles && **rg > 0.0 && rg.is_finite())
        .map(|(&n, &rg)| (n, rg / primary_radius))
        .collect();
    if used.len() < 3 || primary_radius.is_nan() || primary_radius <= 0.0 {
        return None;
    }
    let xs: Vec<f64> = used.iter().map(|u| u.1.ln()).collect();
    let ys: Vec<f64> = used.iter().map(|u| (u.0 as f64).ln()).collect();
    let fit = least_squares(&xs, &ys)?;
    let prefactor = fit.intercept.exp();
    let all_finite = [
        fit.slope,
        fit.slope_se,
        prefactor,
        fit.intercept_se,
        fit.r_squared,
    ]
    .iter()
    .all(|v| v.is_finite());
    all_finite.then(|| MassRadiusFit {
        fractal_dimension: fit.slope,
        fractal_dimension_se: fit.slope_se,
        prefactor,
        prefactor_se: prefactor * fit.intercept_se,
        ln_prefactor_se: fit.intercept_se,
        r_squared: fit.r_squared,
        primary_radius,
        n_aggregates: used.len(),
        n_particles_min: used.iter().map(|u| u.0).min().unwrap_or(0),
        n_particles_max: used.iter().map(|u| u.0).max().unwrap_or(0),
        gyration_ratio_min: used.iter().map(|u| u.1).fold(f64::INFINITY, f64::min),
        gyration_ratio_max: used.iter().map(|u| u.1).fold(0.0, f64::max),
    })
}
