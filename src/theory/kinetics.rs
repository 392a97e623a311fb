//! Aggregation kinetics to compare a run with: Smoluchowski's constant-kernel coagulation slowed
//! by Fuchs's stability ratio W.
//!
//! 3D, equal spheres, Brownian (perikinetic) coagulation: the fast kernel K = 8 k_B T / (3 mu)
//! (Smoluchowski 1917; Russel, Saville and Schowalter, Colloidal Dispersions, eq. 8.1.9), the
//! slow one K/W; the total cluster count then follows N(t) = N0 / (1 + t/tau) with
//! tau = 2 W / (K n0) = 3 mu W / (4 k_B T n0), n0 the initial number density.
//!
//! Planar scenes (particles moving in a plane through 3D water): the 2D diffusion-limited rate
//! is not a constant. The rate coefficient of capture in 2D decays as 1/ln(t) (the 2D
//! Smoluchowski problem has no steady state), so no single tau exists. Two curves are offered
//! instead, both labelled as what they are: (a) the 3D formula with n0 = n_A / (2 a), the area
//! density spread over a slab one diameter thick (a rough guide, not a prediction), and (b)
//! the constant-kernel law N0/(1 + t/tau) with tau fitted to the run itself
//! ([`fit_constant_kernel_tau`]).

use crate::constants::BOLTZMANN;

/// Fast (diffusion-limited) Brownian coagulation kernel of equal spheres, m^3/s: 8 k_B T / (3 mu).
pub fn fast_coagulation_kernel(temperature: f64, viscosity: f64) -> f64 {
    8.0 * BOLTZMANN * temperature / (3.0 * viscosity)
}

/// Time (s) in which the cluster count halves: tau = 2 W / (K n0).
pub fn coagulation_time(kernel: f64, stability_ratio: f64, number_density: f64) -> f64 {
    2.0 * stability_ratio / (kernel * number_density)
}

/// N(t) = N0 / (1 + t/tau) at each time.
pub fn constant_kernel_count(n0: f64, tau_s: f64, t_s: &[f64]) -> Vec<f64> {
    t_s.iter().map(|t| n0 / (1.0 + t / tau_s)).collect()
}

/// Least-squares tau of N0/N(t) - 1 = t / tau (a line through the origin in t): 1/tau =
/// sum t y / sum t^2 with y = N0/N - 1. `None` without two distinct positive times or when
/// the count never falls (no aggregation: tau would be infinite or negative).
pub fn fit_constant_kernel_tau(t_s: &[f64], counts: &[f64]) -> Option<f64> {
    let n0 = *counts.first()?;
    let (mut sty, mut stt) = (0.0, 0.0);
    for (&t, &n) in t_s.iter().zip(counts) {
        if t > 0.0 && n > 0.0 {
            sty += t * (n0 / n - 1.0);
            stt += t * t;
        }
    }
    let rate = sty / stt;
    (stt > 0.0 && rate.is_finite() && rate > 0.0).then(|| 1.0 / rate)
}

/// Counts monomer-monomer captures between successive samples of a run's aggregate membership.
///
/// Between two samples, a current aggregate made only of particles that were monomers at the
/// previous sample holds exactly one monomer-monomer capture (the first of its joins; any further
/// ex-monomer in it joined a cluster). An aggregate that also holds an older cluster is counted
/// as no monomer-monomer capture and recorded as ambiguous: two monomers may have met first and
/// the pair then joined the cluster within one interval. Sampling often keeps that rare; the
/// count of such aggregates bounds the error (`ambiguous`). Aggregates that split are counted
/// in `breakups` (none where bonds hold).
#[derive(Debug, Clone, Default)]
pub struct MonomerCaptures {
    labels: Vec<usize>,
    sizes: Vec<usize>,
    /// Monomer-monomer captures counted so far.
    pub captures: u64,
    /// Intervals' aggregates with ex-monomers and an older cluster (see above).
    pub ambiguous: u64,
    /// Previous aggregates found split at the next sample.
    pub breakups: u64,
    /// Monomers at each sample.
    pub monomers: Vec<usize>,
    /// Aggregates (monomers included) at each sample.
    pub aggregates: Vec<usize>,
}

/// Size of every component, indexed by label.
fn component_sizes(labels: &[usize]) -> Vec<usize> {
    let mut sizes = vec![0; labels.len()];
    for &l in labels {
        sizes[l] += 1;
    }
    sizes
}

impl MonomerCaptures {
    /// Starts from the membership `labels` at the first sample (labels as from
    /// [`crate::analysis::aggregates::component_labels`]: each < labels.len()).
    pub fn new(labels: Vec<usize>) -> Self {
        let sizes = component_sizes(&labels);
        let monomers = sizes.iter().filter(|&&s| s == 1).count();
        let aggregates = sizes.iter().filter(|&&s| s > 0).count();
        MonomerCaptures { labels, sizes, monomers: vec![monomers], aggregates: vec![aggregates], ..Default::default() }
    }

    /// Adds the next sample's membership.
    pub fn observe(&mut self, labels: Vec<usize>) {
        assert_eq!(labels.len(), self.labels.len(), "membership of another set of particles");
        let n = labels.len();
        let sizes = component_sizes(&labels);
        // Per current aggregate: its ex-monomers, and whether it holds part of an older cluster.
        let mut ex_monomers = vec![0usize; n];
        let mut older = vec![false; n];
        // Per previous aggregate: the current label its first member went to, and whether it split.
        let mut went_to = vec![usize::MAX; n];
        let mut split = vec![false; n];
        for i in 0..n {
            let (now, before) = (labels[i], self.labels[i]);
            if self.sizes[before] == 1 {
                ex_monomers[now] += 1;
            } else {
                older[now] = true;
            }
            if went_to[before] == usize::MAX {
                went_to[before] = now;
            } else if went_to[before] != now {
                split[before] = true;
            }
        }
        for l in 0..n {
            if sizes[l] == 0 {
                continue;
            }
            if !older[l] && ex_monomers[l] >= 2 {
                self.captures += 1;
            } else if older[l] && ex_monomers[l] >= 2 {
                self.ambiguous += 1;
            }
        }
        self.breakups += split.iter().filter(|&&s| s).count() as u64;
        self.monomers.push(sizes.iter().filter(|&&s| s == 1).count());
        self.aggregates.push(sizes.iter().filter(|&&s| s > 0).count());
        self.labels = labels;
        self.sizes = sizes;
    }

    /// The expected number of monomer-monomer captures over the samples so far, given the
    /// cumulative rate coefficient K (m^3) at each sample time (same length as the samples) and
    /// the volume (m^3): sum over intervals of (K_{s+1} - K_s) / (2 V) x N1 (N1 - 1), the
    /// product averaged over the interval's two ends. Dilute limit: a monomer pair meets at
    /// the two-body rate whatever else the two do.
    pub fn expected_captures(&self, cumulative_rate_m3: &[f64], volume_m3: f64) -> f64 {
        assert_eq!(cumulative_rate_m3.len(), self.monomers.len(), "one K per sample");
        let pairs = |n: usize| (n as f64) * (n as f64 - 1.0).max(0.0);
        self.monomers
            .windows(2)
            .zip(cumulative_rate_m3.windows(2))
            .map(|(n, k)| (k[1] - k[0]) / (2.0 * volume_m3) * 0.5 * (pairs(n[0]) + pairs(n[1])))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_half_life_at_one_percent_matches_the_design_note() {
        // a = 0.5 um, 1 % volume fraction, water at 298 K: tau = 8.5 s.
        let a: f64 = 0.5e-6;
        let n0 = 0.01 / (4.0 / 3.0 * std::f64::consts::PI * a.powi(3));
        let tau = coagulation_time(fast_coagulation_kernel(298.0, 0.89e-3), 1.0, n0);
        assert!((tau - 8.5).abs() < 0.05, "tau = {tau}");
        // The closed form 3 mu W / (4 k T n0) is the same number.
        let direct = 3.0 * 0.89e-3 / (4.0 * BOLTZMANN * 298.0 * n0);
        assert!((tau / direct - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_fitted_tau_recovers_an_exact_constant_kernel_decay() {
        let t: Vec<f64> = (0..20).map(|k| 0.1 * k as f64).collect();
        let n = constant_kernel_count(500.0, 0.37, &t);
        let tau = fit_constant_kernel_tau(&t, &n).unwrap();
        assert!((tau / 0.37 - 1.0).abs() < 1e-12, "tau = {tau}");
        assert_eq!(fit_constant_kernel_tau(&t, &[500.0; 20]), None);
    }

    #[test]
    fn monomer_captures_count_first_joins_and_flag_cluster_ones() {
        // Six particles, all monomers.
        let mut c = MonomerCaptures::new(vec![0, 1, 2, 3, 4, 5]);
        // 0+1 meet, 2+3+4 form a trimer from monomers (one monomer-monomer capture each).
        c.observe(vec![0, 0, 2, 2, 2, 5]);
        assert_eq!((c.captures, c.ambiguous, c.breakups), (2, 0, 0));
        assert_eq!((c.monomers[1], c.aggregates[1]), (1, 3));
        // The dimer takes the last monomer: a cluster capture, not a monomer-monomer one.
        c.observe(vec![0, 0, 2, 2, 2, 0]);
        assert_eq!((c.captures, c.ambiguous, c.breakups), (2, 0, 0));
        // The trimer splits into a dimer and a monomer.
        c.observe(vec![0, 0, 2, 2, 4, 0]);
        assert_eq!(c.breakups, 1);
        // K rises by 2 V per interval: expected captures = sum of the mean N1 (N1 - 1).
        let k: Vec<f64> = (0..4).map(|s| 2.0 * s as f64).collect();
        let n1: Vec<f64> = c.monomers.iter().map(|&n| n as f64 * (n as f64 - 1.0)).collect();
        let expected = 0.5 * (n1[0] + n1[1]) + 0.5 * (n1[1] + n1[2]) + 0.5 * (n1[2] + n1[3]);
        assert!((c.expected_captures(&k, 1.0) - expected).abs() < 1e-12);
    }
}
