//! Fractal dimension: per aggregate from the mass-radius relation of its sub-clusters (the
//! reported column: its recovered join hierarchy, else recursive even cuts), a core-referenced
//! correlation integral, the mass about the centre and N-R_g with a stated k_f (for comparison),
//! and over an ensemble from the mass-radius relation
//! N = k_f (R_g/a)^D_f. Their bias on independent aggregates: docs/fractal_dimension.md.

use crate::analysis::structure::{Gyration, centre_of_mass, radius_of_gyration, solid_weight};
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

/// The radii a fit about the centre of mass spans: from [`FIT_INNER_RADII`] mean primary radii
/// (contact) to `outer_gyrations` radii of gyration (centres).
struct FitRange {
    inner: f64,
    outer: f64,
    /// Radius of gyration of the centres.
    rg: f64,
    cm: Vec3,
}

impl FitRange {
    /// `None` below [`MIN_PARTICLES_FOR_DIMENSION`] particles or when the range spans less than
    /// [`MIN_FIT_SPAN`].
    fn of(dim: Dim, positions: &[Vec3], radii: &[f64], outer_gyrations: f64) -> Option<FitRange> {
        let n = positions.len();
        if n < MIN_PARTICLES_FOR_DIMENSION {
            return None;
        }
        let a = radii.iter().sum::<f64>() / n as f64;
        let rg = radius_of_gyration(dim, positions, radii, Gyration::Centres);
        let (inner, outer) = (FIT_INNER_RADII * a, outer_gyrations * rg);
        if outer.is_nan() || outer < MIN_FIT_SPAN * inner {
            return None;
        }
        Some(FitRange { inner, outer, rg, cm: centre_of_mass(dim, positions, radii) })
    }
}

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
    let FitRange { inner, outer, rg, cm } = FitRange::of(dim, positions, radii, FIT_OUTER_GYRATION)?;
    let n = positions.len();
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

/// Smallest sub-cluster the sub-cluster estimators fit ([`subcluster_dimension`]).
pub const SUBCLUSTER_MIN_PARTICLES: usize = 6;
/// A cut that [`join_hierarchy_dimension`] considers leaves at least this fraction of the part
/// on each side (so that a lone primary or a short branch is not taken for a join).
pub const JOIN_MIN_FRACTION: f64 = 0.1;
/// A cut is taken for a join when the slopes from the part to both sides agree within this
/// (see [`join_hierarchy_dimension`]).
pub const JOIN_TOLERANCE: f64 = 0.05;
/// The join hierarchy is used when it holds at least this many parts (the whole included; a
/// hierarchy of k cuts has 2k + 1); otherwise [`subcluster_dimension`] falls back to the even
/// cuts. FracVAL aggregates of N = 100-1000 and the planar tunable ones give 15-63 parts;
/// hierarchical DLCA aggregates (tools/fractal_dlca.py, whose joins obey the relation only
/// statistically) give spurious hierarchies of up to 7 parts at N = 128-512 and up to 9 at
/// N = 1024-16384 (2 of 60), whose slope strays from the even cuts' by 0.1-0.6 and whose k_f
/// reads 0.05-14 (docs/fractal_dimension.md). It was 9, which let those two through.
pub const JOIN_MIN_PARTS: usize = 13;

/// How the parts of a [`SubclusterFit`] were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SubclusterCuts {
    /// Cuts that are joins consistent with one mass-radius relation ([`join_hierarchy_dimension`]).
    Joins,
    /// Recursive most-even cuts ([`even_cut_dimension`]).
    EvenCuts,
}

/// A per-aggregate mass-radius fit over the aggregate's own sub-clusters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubclusterFit {
    pub fractal_dimension: f64,
    /// k_f of N = k_f (R_g/a)^D_f, R_g with the primaries' own gyration.
    pub prefactor: f64,
    /// Sub-clusters fitted, the whole aggregate included.
    pub n_subclusters: usize,
    pub cuts: SubclusterCuts,
}

/// The reported per-aggregate fractal dimension (`fractal_dimension`): the fit over the join
/// hierarchy ([`join_hierarchy_dimension`]) when it finds at least [`JOIN_MIN_PARTS`] parts,
/// else the fit over recursive most-even cuts ([`even_cut_dimension`]); `cuts` says which.
/// Measured bias and scatter on FracVAL and planar aggregates: docs/fractal_dimension.md.
pub fn subcluster_dimension(
    dim: Dim,
    positions: &[Vec3],
    radii: &[f64],
    contacts: &[(usize, usize)],
) -> Option<SubclusterFit> {
    join_hierarchy_dimension(dim, positions, radii, contacts)
        .filter(|f| f.n_subclusters >= JOIN_MIN_PARTS)
        .or_else(|| even_cut_dimension(dim, positions, radii, contacts))
}

/// Per-aggregate fractal dimension from the parts of a recovered join hierarchy.
///
/// A cluster-cluster aggregate grown without loops is a tree of contacts, and cutting the contact
/// that joined two sub-clusters gives back those sub-clusters (with loops, the spanning tree of
/// the tightest contacts is cut, `tightest_spanning_tree`). Where each join obeys one relation
/// N = k_f (R_g/a)^D_f (FracVAL by construction), the parent P and its two parts A and B lie on
/// one line in (ln R_g/a, ln N): the slopes D_A = ln(N_P/N_A) / ln(R_P/R_A) and D_B (likewise)
/// are equal and equal to D_f. Most cuts of a tree are not joins and give unequal slopes. So: the
/// largest part not yet cut (the whole aggregate first) is cut at the tree edge, among those
/// leaving at least [`JOIN_MIN_FRACTION`] of it on each side, that minimises
/// |D_A - D_B| while fewer than 3 parts are known, then max(|D_A - D|, |D_B - D|) with D the
/// current fit; the cut is kept, and its two parts (of at least [`SUBCLUSTER_MIN_PARTICLES`])
/// fitted and queued, when that score is at most [`JOIN_TOLERANCE`]. A part with no such cut
/// (FracVAL's particle-cluster sub-clusters, or noise) is a leaf. D_f and k_f are the slope and
/// intercept of ln N_s on ln(R_g,s/a) over the parts, weighted by N_s; R_g includes the
/// primaries' own gyration (3/5 r^2, disc r^2/2, as FracVAL's relation), a is the mean radius.
///
/// Each part costs O(its size) (subtree sums of the weighted moments), so the whole O(N depth).
/// `None` as [`even_cut_dimension`], or when fewer than 3 parts are found.
pub fn join_hierarchy_dimension(
    dim: Dim,
    positions: &[Vec3],
    radii: &[f64],
    contacts: &[(usize, usize)],
) -> Option<SubclusterFit> {
    let n = positions.len();
    if n < MIN_PARTICLES_FOR_DIMENSION {
        return None;
    }
    let tree = tightest_spanning_tree(positions, radii, contacts)?;
    let a = radii.iter().sum::<f64>() / n as f64;
    let cm = centre_of_mass(dim, positions, radii);
    let own = match dim {
        Dim::Two => 0.5,
        Dim::Three => 0.6,
    };
    // Per particle: weight, weighted position (about the centre of mass), weighted second
    // moment with the primary's own gyration.
    let w: Vec<f64> = radii.iter().map(|&r| solid_weight(dim, r)).collect();
    let wx: Vec<Vec3> = positions.iter().zip(&w).map(|(p, &w)| (p - cm) * w).collect();
    let wx2: Vec<f64> = (0..n)
        .map(|i| w[i] * ((positions[i] - cm).norm_squared() + own * radii[i] * radii[i]))
        .collect();
    let gyration = |sw: f64, sx: Vec3, sx2: f64| (sx2 / sw - (sx / sw).norm_squared()).max(0.0).sqrt();

    let mut part = vec![0usize; n];
    let mut parent = vec![usize::MAX; n];
    let mut next_part = 1;
    // Max-heap on part size (ties: lower id first), the nodes of each queued part.
    let mut queue = std::collections::BinaryHeap::from([(n, std::cmp::Reverse(0usize))]);
    let mut members: std::collections::HashMap<usize, Vec<usize>> = [(0, (0..n).collect())].into();
    let (mut xs, mut ys, mut ws) = (Vec::new(), Vec::new(), Vec::new());
    let mut slope: Option<f64> = None;
    while let Some((m, std::cmp::Reverse(id))) = queue.pop() {
        let nodes = members.remove(&id).unwrap();
        // Breadth-first order within the part from its first node, and parents.
        let mut order = vec![nodes[0]];
        parent[nodes[0]] = usize::MAX;
        let mut k = 0;
        while k < order.len() {
            let v = order[k];
            for &u in &tree[v] {
                if part[u] == id && u != nodes[0] && parent[u] == usize::MAX && parent[v] != u {
                    parent[u] = v;
                    order.push(u);
                }
            }
            k += 1;
        }
        debug_assert_eq!(order.len(), m);
        // Position in `order` of each node's parent (a parent precedes its children), then
        // subtree sums of weight, first and second moments, and counts.
        let ppos: Vec<usize> = {
            let index: std::collections::HashMap<usize, usize> = order.iter().enumerate().map(|(k, &v)| (v, k)).collect();
            order.iter().map(|&v| if parent[v] == usize::MAX { usize::MAX } else { index[&parent[v]] }).collect()
        };
        for &v in &order {
            parent[v] = usize::MAX;
        }
        let mut sw: Vec<f64> = order.iter().map(|&v| w[v]).collect();
        let mut sx: Vec<Vec3> = order.iter().map(|&v| wx[v]).collect();
        let mut sx2: Vec<f64> = order.iter().map(|&v| wx2[v]).collect();
        let mut count = vec![1usize; m];
        for k in (1..m).rev() {
            let p = ppos[k];
            sw[p] += sw[k];
            let add = sx[k];
            sx[p] += add;
            sx2[p] += sx2[k];
            count[p] += count[k];
        }
        let rg = gyration(sw[0], sx[0], sx2[0]);
        xs.push((rg / a).ln());
        ys.push((m as f64).ln());
        ws.push(m as f64);
        if xs.len() >= 3 {
            slope = weighted_least_squares(&xs, &ys, &ws).map(|f| f.0);
        }
        // The best cut: (score, position in order).
        let (x_p, y_p) = ((rg / a).ln(), (m as f64).ln());
        let mut best: Option<(f64, usize)> = None;
        for k in 1..m {
            let (n_a, n_b) = (count[k], m - count[k]);
            if (n_a.min(n_b) as f64) < JOIN_MIN_FRACTION * m as f64 {
                continue;
            }
            let x_a = (gyration(sw[k], sx[k], sx2[k]) / a).ln();
            let x_b = (gyration(sw[0] - sw[k], sx[0] - sx[k], sx2[0] - sx2[k]) / a).ln();
            if !(x_p - x_a > 1e-9 && x_p - x_b > 1e-9) {
                continue;
            }
            let d_a = (y_p - (n_a as f64).ln()) / (x_p - x_a);
            let d_b = (y_p - (n_b as f64).ln()) / (x_p - x_b);
            let score = match slope {
                None => (d_a - d_b).abs(),
                Some(d) => (d_a - d).abs().max((d_b - d).abs()),
            };
            if score.is_finite() && best.is_none_or(|b| score < b.0) {
                best = Some((score, k));
            }
        }
        let Some((score, k)) = best else { continue };
        if score > JOIN_TOLERANCE {
            continue;
        }
        // The subtree below order[k]: walking `order` forward, a node is in it when its parent is.
        let new_id = next_part;
        next_part += 1;
        let mut inside = vec![false; m];
        inside[k] = true;
        for j in k + 1..m {
            inside[j] = inside[ppos[j]];
        }
        let below: Vec<usize> = (k..m).filter(|&j| inside[j]).map(|j| order[j]).collect();
        for &v in &below {
            part[v] = new_id;
        }
        let rest: Vec<usize> = order.iter().copied().filter(|&v| part[v] == id).collect();
        for (nodes, id) in [(below, new_id), (rest, id)] {
            if nodes.len() >= SUBCLUSTER_MIN_PARTICLES {
                queue.push((nodes.len(), std::cmp::Reverse(id)));
                members.insert(id, nodes);
            }
        }
    }
    let fit = weighted_least_squares(&xs, &ys, &ws)?;
    let prefactor = fit.1.exp();
    (fit.0.is_finite() && prefactor.is_finite() && xs.len() >= 3).then_some(SubclusterFit {
        fractal_dimension: fit.0,
        prefactor,
        n_subclusters: xs.len(),
        cuts: SubclusterCuts::Joins,
    })
}

/// Per-aggregate fractal dimension from the mass-radius relation of its sub-clusters: the
/// aggregate is cut in two at the contact that splits it most evenly (along a breadth-first
/// spanning tree of its contact graph), each part likewise, down to parts of
/// [`SUBCLUSTER_MIN_PARTICLES`]; D_f and k_f are the slope and intercept of ln N_s on
/// ln(R_g,s / a) over all parts s (the whole aggregate included), each weighted by N_s.
///
/// The former `fractal_dimension` and now the fallback of [`subcluster_dimension`]: the most
/// even cut is a join when sub-clusters of equal size were joined, but FracVAL joins unequal
/// ones and builds its smallest sub-clusters particle by particle, so on FracVAL aggregates the
/// parts scatter about the relation (docs/fractal_dimension.md). R_g includes the primaries' own
/// gyration (3/5 r^2, disc r^2/2), a is the mean primary radius.
///
/// `None` below [`MIN_PARTICLES_FOR_DIMENSION`] particles, when the contacts do not connect
/// the aggregate (aggregates labelled in a file need not touch), or when fewer than 3 parts
/// span R_g.
pub fn even_cut_dimension(
    dim: Dim,
    positions: &[Vec3],
    radii: &[f64],
    contacts: &[(usize, usize)],
) -> Option<SubclusterFit> {
    let n = positions.len();
    if n < MIN_PARTICLES_FOR_DIMENSION {
        return None;
    }
    let tree = spanning_tree(n, contacts)?;
    let a = radii.iter().sum::<f64>() / n as f64;
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    let mut ws = Vec::new();
    for part in even_bisections(&tree, SUBCLUSTER_MIN_PARTICLES) {
        let p: Vec<Vec3> = part.iter().map(|&i| positions[i]).collect();
        let r: Vec<f64> = part.iter().map(|&i| radii[i]).collect();
        let rg = radius_of_gyration(dim, &p, &r, Gyration::WithPrimaries);
        xs.push((rg / a).ln());
        ys.push((part.len() as f64).ln());
        ws.push(part.len() as f64);
    }
    let fit = weighted_least_squares(&xs, &ys, &ws)?;
    let prefactor = fit.1.exp();
    (fit.0.is_finite() && prefactor.is_finite() && xs.len() >= 3).then_some(SubclusterFit {
        fractal_dimension: fit.0,
        prefactor,
        n_subclusters: xs.len(),
        cuts: SubclusterCuts::EvenCuts,
    })
}

/// Adjacency of the spanning tree of the contact graph with the smallest surface gaps
/// |c_i - c_j| - r_i - r_j (Kruskal; ties by contact order): a generator's joins touch exactly,
/// contacts that close loops by chance are usually a little apart (on one FracVAL aggregate
/// gaps of 4.6e-4 and 6.0e-4 a against 6e-9 a), so the tree keeps the joins. `None` when the
/// contacts do not connect the particles.
fn tightest_spanning_tree(positions: &[Vec3], radii: &[f64], contacts: &[(usize, usize)]) -> Option<Vec<Vec<usize>>> {
    let n = positions.len();
    let gap = |&(i, j): &(usize, usize)| (positions[i] - positions[j]).norm() - radii[i] - radii[j];
    let mut order: Vec<usize> = (0..contacts.len()).collect();
    order.sort_by(|&x, &y| gap(&contacts[x]).total_cmp(&gap(&contacts[y])));
    let mut root: Vec<usize> = (0..n).collect();
    fn find(root: &mut [usize], mut x: usize) -> usize {
        while root[x] != x {
            root[x] = root[root[x]];
            x = root[x];
        }
        x
    }
    let mut tree = vec![Vec::new(); n];
    let mut edges = 0;
    for k in order {
        let (i, j) = contacts[k];
        let (ri, rj) = (find(&mut root, i), find(&mut root, j));
        if ri != rj {
            root[ri] = rj;
            tree[i].push(j);
            tree[j].push(i);
            edges += 1;
        }
    }
    (edges + 1 == n).then_some(tree)
}

/// Adjacency of a breadth-first spanning tree of the graph on `n` nodes with edges `contacts`,
/// from node 0; `None` when the graph is not connected.
fn spanning_tree(n: usize, contacts: &[(usize, usize)]) -> Option<Vec<Vec<usize>>> {
    let mut graph = vec![Vec::new(); n];
    for &(i, j) in contacts {
        graph[i].push(j);
        graph[j].push(i);
    }
    let mut tree = vec![Vec::new(); n];
    let mut seen = vec![false; n];
    let mut queue = std::collections::VecDeque::from([0]);
    seen[0] = true;
    let mut reached = 1;
    while let Some(v) = queue.pop_front() {
        for &w in &graph[v] {
            if !seen[w] {
                seen[w] = true;
                reached += 1;
                tree[v].push(w);
                tree[w].push(v);
                queue.push_back(w);
            }
        }
    }
    (reached == n).then_some(tree)
}

/// The whole tree and every part of its recursive most-even bisection with at least
/// `min_size` nodes: a part is cut at the tree edge that maximizes the smaller side.
fn even_bisections(tree: &[Vec<usize>], min_size: usize) -> Vec<Vec<usize>> {
    // part[v]: which part node v now belongs to; parts are cut in place.
    let mut part = vec![0usize; tree.len()];
    let mut next_part = 1;
    let mut pending = vec![(0usize, (0..tree.len()).collect::<Vec<usize>>())];
    let mut out = Vec::new();
    while let Some((id, nodes)) = pending.pop() {
        if nodes.len() < min_size {
            continue;
        }
        // Breadth-first order within the part from its first node, parents, subtree sizes.
        let m = nodes.len();
        let mut order = vec![nodes[0]];
        let mut parent = std::collections::HashMap::from([(nodes[0], usize::MAX)]);
        let mut k = 0;
        while k < order.len() {
            let v = order[k];
            for &w in &tree[v] {
                if part[w] == id && !parent.contains_key(&w) {
                    parent.insert(w, v);
                    order.push(w);
                }
            }
            k += 1;
        }
        let mut size: std::collections::HashMap<usize, usize> = order.iter().map(|&v| (v, 1)).collect();
        for &v in order.iter().skip(1).rev() {
            let s = size[&v];
            *size.get_mut(&parent[&v]).unwrap() += s;
        }
        // The child whose subtree is the most even cut (first in breadth-first order on ties).
        let cut = order.iter().skip(1).copied().max_by_key(|v| (size[v].min(m - size[v]), std::cmp::Reverse(*v)));
        out.push(nodes);
        let Some(cut) = cut else { continue };
        // The subtree below the cut: children are the tree neighbours whose parent is v.
        let mut below = vec![cut];
        let mut k = 0;
        while k < below.len() {
            let v = below[k];
            below.extend(tree[v].iter().copied().filter(|w| part[*w] == id && parent.get(w) == Some(&v)));
            k += 1;
        }
        let new_id = next_part;
        next_part += 1;
        for &v in &below {
            part[v] = new_id;
        }
        let rest: Vec<usize> = order.iter().copied().filter(|&v| part[v] == id).collect();
        pending.push((new_id, below));
        pending.push((id, rest));
    }
    out
}

/// Weighted least squares y = b + m x: (m, b); `None` without spread in x.
fn weighted_least_squares(xs: &[f64], ys: &[f64], ws: &[f64]) -> Option<(f64, f64)> {
    let w: f64 = ws.iter().sum();
    let mx = xs.iter().zip(ws).map(|(x, w)| x * w).sum::<f64>() / w;
    let my = ys.iter().zip(ws).map(|(y, w)| y * w).sum::<f64>() / w;
    let sxx: f64 = xs.iter().zip(ws).map(|(x, w)| w * (x - mx).powi(2)).sum();
    let sxy: f64 = xs.iter().zip(ys).zip(ws).map(|((x, y), w)| w * (x - mx) * (y - my)).sum();
    if !(sxx > 1e-300) {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

/// Samples of the mass-radius estimator ([`mass_radius_dimension`]).
const MASS_RADIUS_SAMPLES: usize = 16;

/// Per-aggregate fractal dimension from the mass-radius relation about the centre of mass:
/// slope of ln M(r) on ln r, M(r) the number of centres within r of the centre of mass, at 16
/// log-spaced r from 2 a to R_g (centres). Kept for comparison: few particles sit near the
/// centre of an open aggregate, so M(r) is noisy at small r and bent by the edge at large r
/// (docs/fractal_dimension.md). `None` as [`correlation_dimension`] is.
pub fn mass_radius_dimension(dim: Dim, positions: &[Vec3], radii: &[f64]) -> Option<f64> {
    let FitRange { inner, outer, cm, .. } = FitRange::of(dim, positions, radii, 1.0)?;
    let mut d: Vec<f64> = positions.iter().map(|p| (p - cm).norm()).collect();
    d.sort_by(f64::total_cmp);
    let step = (outer / inner).ln() / (MASS_RADIUS_SAMPLES - 1) as f64;
    let (xs, ys): (Vec<f64>, Vec<f64>) = (0..MASS_RADIUS_SAMPLES)
        .map(|s| inner.ln() + step * s as f64)
        .map(|ln_r| (ln_r, d.partition_point(|&x| x <= ln_r.exp())))
        .filter(|&(_, m)| m > 0)
        .map(|(ln_r, m)| (ln_r, (m as f64).ln()))
        .unzip();
    least_squares(&xs, &ys).map(|f| f.slope).filter(|s| s.is_finite())
}

/// The prefactor [`gyration_dimension`] assumes: 1.3, the value reported for DLCA-like
/// aggregates with R_g including the primaries (Sorensen and Roberts, J. Colloid Interface Sci.
/// 186 (1997) 447: k_f = 1.3 +- 0.2 at D_f = 1.8) and used by DEM studies that define a single
/// aggregate's D_f as ln(N/k_f) / ln(R_g/a).
pub const STATED_PREFACTOR: f64 = 1.3;

/// D_f = ln(N / k_f) / ln(R_g / a) with k_f = [`STATED_PREFACTOR`], R_g with the primaries' own
/// gyration (as FracVAL's relation), a the mean radius: exact when the aggregate obeys the
/// relation with that k_f, off by D_f ln(k_f / 1.3) / ln(N / k_f) otherwise. `None` below
/// [`MIN_PARTICLES_FOR_DIMENSION`] particles or when R_g <= 1.5 a.
pub fn gyration_dimension(n: usize, radius_of_gyration_with_primaries: f64, mean_radius: f64) -> Option<f64> {
    let ratio = radius_of_gyration_with_primaries / mean_radius;
    (n >= MIN_PARTICLES_FOR_DIMENSION && ratio > 1.5)
        .then(|| (n as f64 / STATED_PREFACTOR).ln() / ratio.ln())
        .filter(|d| d.is_finite())
}
