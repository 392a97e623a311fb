//! The time-dependent encounter rate of a pair: Smoluchowski's radial diffusion problem with an
//! interaction potential, solved numerically. It is the independent computation that a
//! many-body coagulation run is checked against.
//!
//! Two spheres with radii summing to R diffuse relative to each other with D = D_i + D_j (no
//! hydrodynamic interaction) in the potential V(h), h = r - R the surface gap. The pair density
//! relative to the bulk, g(r, t), obeys (Russel, Saville and Schowalter, Colloidal Dispersions,
//! sec. 8.2)
//!     dg/dt = (1/r^2) d/dr [ r^2 D ( dg/dr + g d(V/kT)/dr ) ],
//! with g = 1 far away, g = 0 at the capture gap h_a (a pair that gets there stays: the deep
//! primary minimum or a bond) and g(r, 0) = 1 (random placement). The rate coefficient is the
//! flux into the capture sphere, k(t) = 4 pi r_a^2 D (dg/dr + g dV/dr / kT) at r_a; its integral
//! K(t) is what a run's count of encounters is compared with: in a dilute suspension of N
//! monomers in a volume Vol, monomer-monomer captures come at (1/2) k(t) N^2 / Vol.
//!
//! Checks (tests below): with V = 0 the closed form K = 4 pi r_a D (t + 2 r_a sqrt(t/(pi D)))
//! (Smoluchowski 1917); with a potential, k(t) tends to 4 pi R D / W with W Fuchs's stability
//! ratio from [`crate::theory::dlvo::fuchs_stability_ratio`], an independent quadrature.
//!
//! Discretisation: node-centred finite volumes on a grid in r that is geometric in the gap near
//! capture (the potential changes on the scale of the gap there) and geometric in r far out; the
//! Scharfetter-Gummel flux, exact for a potential linear across a cell, so a steep attraction or
//! a barrier is stable and conservative; implicit Euler in time with geometrically growing steps
//! from a tiny first one (k ~ 1/sqrt(t) at the start), and Richardson extrapolation of the
//! first-order time error from a run with every step halved.

use std::f64::consts::PI;

/// A pair's radial encounter problem.
pub struct EncounterProblem<'a> {
    /// Interaction energy V(h) (J) at surface gap h (m); zero far away.
    pub energy: &'a dyn Fn(f64) -> f64,
    /// Sum of the two radii R (m).
    pub sum_radii: f64,
    /// Relative diffusivity D = k_B T (1/gamma_i + 1/gamma_j) (m^2/s).
    pub diffusivity: f64,
    /// Thermal energy k_B T (J).
    pub kt: f64,
    /// Gap (m) at which a pair counts as captured (absorbing boundary), >= 0.
    pub capture_gap: f64,
    /// The pairs at t = 0.
    pub start: EncounterStart,
}

/// The pair density at t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EncounterStart {
    /// g = 1 everywhere beyond capture (random placement).
    Uniform,
    /// Random placement as the encounter model counts it from outside an edge at this gap (m):
    /// a pair placed inside is decided once, captured with its splitting probability (not
    /// counted in K) or else put at the edge. So g = 0 inside, the mass of the uncaptured ones
    /// at the first node beyond the edge, g = 1 farther out.
    OutsideEdge(f64),
}

/// K(t_j) = integral_0^t_j k(t) dt (m^3) at each of the increasing `times` (s), and k at each (m^3/s).
#[derive(Debug, Clone, PartialEq)]
pub struct EncounterHistory {
    pub times_s: Vec<f64>,
    /// Cumulative rate coefficient K(t), m^3.
    pub cumulative_m3: Vec<f64>,
    /// Rate coefficient k(t), m^3/s.
    pub rate_m3_per_s: Vec<f64>,
}

/// Scharfetter-Gummel weight B(x) = x / (e^x - 1), B(0) = 1, without cancellation.
fn bernoulli(x: f64) -> f64 {
    if x.abs() < 1e-8 { 1.0 - 0.5 * x } else { x / x.exp_m1() }
}

/// The radial grid (m) from the capture radius out to `r_out`.
fn radial_grid(r_a: f64, r_out: f64, first_spacing: f64, ratio: f64) -> Vec<f64> {
    let mut r = vec![r_a];
    let mut x = r_a;
    while x < r_out {
        // Geometric in the gap near capture, geometric in r far out.
        let dx = ((x - r_a + first_spacing) * ratio).min(x * ratio).max(first_spacing);
        x += dx;
        r.push(x);
    }
    r
}

/// One solve of g on `r` with implicit Euler; `split` halves every time step that many times.
fn march(problem: &EncounterProblem, r: &[f64], times: &[f64], split: u32) -> Result<(Vec<f64>, Vec<f64>), String> {
    let m = r.len();
    let d = problem.diffusivity;
    let u: Vec<f64> = r.iter().map(|&x| (problem.energy)(x - problem.sum_radii) / problem.kt).collect();
    if let Some(k) = u.iter().position(|v| !v.is_finite()) {
        return Err(format!("the energy at gap {:.3e} m is not finite", r[k] - problem.sum_radii));
    }
    // Face j sits between nodes j and j+1: area r_f^2 (4 pi dropped), and the SG coefficients of
    // the outward flux J_j = -(D/dr) [B(-du) g_{j+1} - B(du) g_j], du = u_{j+1} - u_j.
    let faces: Vec<f64> = (0..m - 1).map(|j| 0.5 * (r[j] + r[j + 1])).collect();
    let (mut a_plus, mut a_minus) = (vec![0.0; m - 1], vec![0.0; m - 1]);
    for j in 0..m - 1 {
        let du = u[j + 1] - u[j];
        let c = d * faces[j] * faces[j] / (r[j + 1] - r[j]);
        a_plus[j] = c * bernoulli(-du); // multiplies g_{j+1}
        a_minus[j] = c * bernoulli(du); // multiplies g_j
    }
    // Control volume of each node (4 pi dropped, as in the face coefficients): (r_hi^3 - r_lo^3)/3.
    let vol: Vec<f64> = (0..m)
        .map(|i| {
            let lo = if i == 0 { r[0] } else { faces[i - 1] };
            let hi = if i == m - 1 { r[m - 1] } else { faces[i] };
            (hi.powi(3) - lo.powi(3)) / 3.0
        })
        .collect();
    let mut g = vec![1.0; m];
    if let EncounterStart::OutsideEdge(edge) = problem.start {
        let k = r.iter().position(|&x| x >= problem.sum_radii + edge).filter(|&k| k > 0 && k < m - 1).ok_or("the edge must lie inside the grid")?;
        let split = splitting(&r[..=k], &u[..=k]);
        let left_over: f64 = (0..k).map(|i| vol[i] * (1.0 - split[i])).sum();
        g[..k].fill(0.0);
        g[k] += left_over / vol[k];
    }
    g[0] = 0.0;
    let t_end = *times.last().unwrap_or(&0.0);
    let tau = problem.sum_radii * problem.sum_radii / d;
    let mut dt = 1e-9 * tau;
    let growth = 1.0 + 0.02 / 2f64.powi(split as i32);
    let dt_max = t_end / (400.0 * 2f64.powi(split as i32));
    let (mut t, mut big_k) = (0.0, 0.0);
    let (mut cumulative, mut rates) = (Vec::with_capacity(times.len()), Vec::with_capacity(times.len()));
    // Tridiagonal work arrays for interior nodes 1..m-2.
    let n = m - 2;
    let (mut lower, mut diag, mut upper, mut rhs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut rate = 0.0;
    for &target in times {
        while t < target * (1.0 - 1e-14) {
            let h = dt.min(target - t);
            // vol_i (g_i' - g_i)/h = [r^2 J]_{i-1/2} - [r^2 J]_{i+1/2}, with r^2 J_j = -(a+_j g_{j+1} - a-_j g_j).
            for k in 0..n {
                let i = k + 1;
                let (left, right) = (i - 1, i);
                lower[k] = -a_minus[left];
                upper[k] = -a_plus[right];
                diag[k] = vol[i] / h + a_plus[left] + a_minus[right];
                rhs[k] = vol[i] / h * g[i];
            }
            rhs[n - 1] += a_plus[m - 2] * g[m - 1]; // g = 1 at the outer node
            solve_tridiagonal(&lower, &mut diag, &upper, &mut rhs);
            g[1..m - 1].copy_from_slice(&rhs);
            // Flux into the capture node: -r^2 J_0 = a+_0 g_1 - a-_0 g_0 (g_0 = 0).
            rate = 4.0 * PI * (a_plus[0] * g[1] - a_minus[0] * g[0]);
            big_k += rate * h;
            t += h;
            if h == dt {
                dt = (dt * growth).min(dt_max);
            }
        }
        cumulative.push(big_k);
        rates.push(rate);
    }
    Ok((cumulative, rates))
}

/// The probability of reaching the first node before the last from each node of `r` (energies
/// `u` in k_B T): integral_{r_i}^{r_end} exp(U)/r^2 dr over the whole, by trapezoids on the nodes
/// (energies shifted by their largest, so no exponential overflows).
fn splitting(r: &[f64], u: &[f64]) -> Vec<f64> {
    let top = u.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let f: Vec<f64> = r.iter().zip(u).map(|(&x, &v)| (v - top).exp() / (x * x)).collect();
    let mut beyond = vec![0.0; r.len()];
    for i in (0..r.len() - 1).rev() {
        beyond[i] = beyond[i + 1] + 0.5 * (f[i] + f[i + 1]) * (r[i + 1] - r[i]);
    }
    beyond.iter().map(|b| b / beyond[0]).collect()
}

/// Thomas algorithm in place; the solution is left in `rhs`. The matrix is diagonally dominant.
fn solve_tridiagonal(lower: &[f64], diag: &mut [f64], upper: &[f64], rhs: &mut [f64]) {
    let n = diag.len();
    for i in 1..n {
        let w = lower[i] / diag[i - 1];
        diag[i] -= w * upper[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    rhs[n - 1] /= diag[n - 1];
    for i in (0..n - 1).rev() {
        rhs[i] = (rhs[i] - upper[i] * rhs[i + 1]) / diag[i];
    }
}

/// Solves the encounter problem up to the last of `times` (s, increasing, positive) and returns
/// K and k at each. Relative accuracy about 1e-3 (tests).
pub fn encounter_history(problem: &EncounterProblem, times: &[f64]) -> Result<EncounterHistory, String> {
    if times.is_empty() || times.windows(2).any(|w| w[1] <= w[0]) || times[0] <= 0.0 {
        return Err("times must be positive and increasing".into());
    }
    if !(problem.diffusivity > 0.0 && problem.sum_radii > 0.0 && problem.kt > 0.0 && problem.capture_gap >= 0.0) {
        return Err("diffusivity, radii and temperature must be positive and the capture gap >= 0".into());
    }
    let t_end = times[times.len() - 1];
    let r_a = problem.sum_radii + problem.capture_gap;
    // Far enough that the depletion layer (a few sqrt(D t)) never reaches the outer node.
    let r_out = r_a + 12.0 * (problem.diffusivity * t_end).sqrt() + 2.0 * problem.sum_radii;
    let r = radial_grid(r_a, r_out, 1e-5 * problem.sum_radii, 0.01);
    let (coarse, _) = march(problem, &r, times, 0)?;
    let (fine, rates) = march(problem, &r, times, 1)?;
    // Implicit Euler is first order in the step: K = 2 K(h/2) - K(h) removes that term.
    let cumulative = coarse.iter().zip(&fine).map(|(c, f)| 2.0 * f - c).collect();
    Ok(EncounterHistory { times_s: times.to_vec(), cumulative_m3: cumulative, rate_m3_per_s: rates })
}

/// Smoluchowski's closed form without interactions, capture at radius `r_a`:
/// K(t) = 4 pi r_a D (t + 2 r_a sqrt(t / (pi D))).
pub fn free_cumulative_rate(r_a: f64, diffusivity: f64, t: f64) -> f64 {
    4.0 * PI * r_a * diffusivity * (t + 2.0 * r_a * (t / (PI * diffusivity)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constants::BOLTZMANN;
    use crate::theory::dlvo::fuchs_stability_ratio;

    const KT: f64 = BOLTZMANN * 298.15;
    // Two 0.5 um spheres in water: D_rel = 2 kT / (6 pi mu a).
    const R: f64 = 1e-6;

    fn d_rel() -> f64 {
        2.0 * KT / (6.0 * PI * 0.89e-3 * 0.5e-6)
    }

    #[test]
    fn without_interactions_the_cumulative_rate_is_smoluchowskis_closed_form() {
        let zero = |_h: f64| 0.0;
        let p = EncounterProblem { energy: &zero, sum_radii: R, diffusivity: d_rel(), kt: KT, capture_gap: 0.0, start: EncounterStart::Uniform };
        let tau = R * R / d_rel();
        let times: Vec<f64> = [1e-4, 1e-2, 0.1, 1.0, 10.0].iter().map(|x| x * tau).collect();
        let h = encounter_history(&p, &times).unwrap();
        for (t, k) in times.iter().zip(&h.cumulative_m3) {
            let exact = free_cumulative_rate(R, d_rel(), *t);
            assert!((k / exact - 1.0).abs() < 2e-3, "t = {t:.3e}: K = {k:.5e}, closed form {exact:.5e}");
        }
    }

    #[test]
    fn from_outside_an_edge_the_pairs_placed_inside_are_taken_out_by_their_splitting() {
        // V = 0, an edge 100 nm out: the pairs placed inside (uniform) are captured with the
        // splitting probability (1/r - 1/r_o) / (1/R - 1/r_o), or put at the edge, in a time
        // (100 nm)^2 / D, a hundredth of R^2 / D. Long after, K from outside the edge is the
        // uniform start's closed form less those captures, 4 pi int_R^{r_o} r^2 P dr.
        let zero = |_h: f64| 0.0;
        let edge = 100e-9;
        let p = EncounterProblem { energy: &zero, sum_radii: R, diffusivity: d_rel(), kt: KT, capture_gap: 0.0, start: EncounterStart::OutsideEdge(edge) };
        let tau = R * R / d_rel();
        let r_o = R + edge;
        let primitive = |r: f64| r * r / 2.0 - r.powi(3) / (3.0 * r_o);
        let inside = 4.0 * PI * (primitive(r_o) - primitive(R)) / (1.0 / R - 1.0 / r_o);
        for t in [3.0 * tau, 10.0 * tau] {
            let k = encounter_history(&p, &[t]).unwrap().cumulative_m3[0];
            let expected = free_cumulative_rate(R, d_rel(), t) - inside;
            assert!((k / expected - 1.0).abs() < 2e-3, "t = {t:.3e}: K = {k:.5e} against {expected:.5e} (inside {inside:.3e})");
        }
    }

    #[test]
    fn with_a_barrier_the_long_time_rate_is_the_fuchs_rate() {
        // A Gaussian barrier of 6 kT, 20 nm wide, centred 30 nm out, and a short-range well:
        // W from the independent quadrature, and k(t) -> 4 pi R D / W with the transient
        // k_s (1 + R_eff / sqrt(pi D t)), R_eff = R / W, left at late times.
        let v = |h: f64| KT * (6.0 * (-((h - 30e-9) / 20e-9).powi(2)).exp() - 3.0 * (-h / 2e-9).exp());
        let w = fuchs_stability_ratio(&v, R, 298.15, &[30e-9], 1e-10).unwrap().w;
        assert!(w > 5.0, "W = {w}");
        let p = EncounterProblem { energy: &v, sum_radii: R, diffusivity: d_rel(), kt: KT, capture_gap: 0.0, start: EncounterStart::Uniform };
        let tau = R * R / d_rel();
        let t = 1e3 * tau;
        let h = encounter_history(&p, &[t]).unwrap();
        let steady = 4.0 * PI * R * d_rel() / w;
        let expected = steady * (1.0 + (R / w) / (PI * d_rel() * t).sqrt());
        let k = h.rate_m3_per_s[0];
        assert!((k / expected - 1.0).abs() < 3e-3, "k = {k:.5e}, Fuchs {expected:.5e} (W = {w:.4})");
    }
}
