//! Van der Waals attraction between two spheres, exact Hamaker form (Hamaker 1937).

use super::pair::PairLaw;

/// Israelachvili's universal contact separation D0 = 0.165 nm (Intermolecular and Surface
/// Forces, 3rd ed., sec. 13.7): the closest gap at which the continuum vdW law still holds.
pub const CONTACT_SEPARATION: f64 = 0.165e-9;

/// Exact Hamaker sphere-sphere van der Waals interaction. With s = h + ri + rj,
///   V(s) = -(A/6) [2 ri rj/(s^2-(ri+rj)^2) + 2 ri rj/(s^2-(ri-rj)^2) + ln((s^2-(ri+rj)^2)/(s^2-(ri-rj)^2))]
///   F(s) = -dV/ds = -(A/6) 64 ri^3 rj^3 s / [(s^2-(ri+rj)^2)^2 (s^2-(ri-rj)^2)^2]   (attractive).
/// Below `minimum_gap` the force is held at its value there and the energy continued linearly
/// (F = -dV/dh still holds), so contact and overlap give finite values instead of the singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VanDerWaals {
    /// Hamaker constant A (J) of the particle-medium-particle system.
    pub hamaker_constant: f64,
    /// Gap (m) below which the law is held constant; default [`CONTACT_SEPARATION`].
    pub minimum_gap: f64,
}

impl VanDerWaals {
    /// The law with Hamaker constant `hamaker_constant` (J) and the default minimum gap.
    pub fn new(hamaker_constant: f64) -> Self {
        VanDerWaals { hamaker_constant, minimum_gap: CONTACT_SEPARATION }
    }

    /// The exact force (N, negative = attractive) for h > 0, no regularisation.
    ///
    /// The two differences of squares are factored, s^2-(ri+rj)^2 = h (h + 2ri + 2rj) and
    /// s^2-(ri-rj)^2 = (h + 2ri)(h + 2rj), so nothing cancels at small gaps.
    pub fn exact_force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        let s = h + ri + rj;
        let d_plus = h * (h + 2.0 * (ri + rj));
        let d_minus = (h + 2.0 * ri) * (h + 2.0 * rj);
        let r3 = (ri * rj).powi(3);
        -(self.hamaker_constant / 6.0) * 64.0 * r3 * s / (d_plus * d_plus * d_minus * d_minus)
    }

    /// The exact energy (J) for h > 0, no regularisation.
    ///
    /// With t = 4 ri rj/(s^2-(ri-rj)^2) in (0, 1) and 1 - t = (s^2-(ri+rj)^2)/(s^2-(ri-rj)^2)
    /// computed as that ratio, the bracket is B = t/(2(1-t)) + t/2 + ln(1-t). Far apart the three
    /// terms cancel to O(t^3), so for t < 0.1 the series B = sum_{n>=3} (1/2 - 1/n) t^n is used.
    pub fn exact_energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        let d_plus = h * (h + 2.0 * (ri + rj));
        let d_minus = (h + 2.0 * ri) * (h + 2.0 * rj);
        let t = 4.0 * ri * rj / d_minus;
        let bracket = if t < 0.1 {
            let mut sum = 0.0;
            let mut tn = t * t * t;
            for n in 3..40 {
                let term = (0.5 - 1.0 / n as f64) * tn;
                sum += term;
                if term < 1e-17 * sum {
                    break;
                }
                tn *= t;
            }
            sum
        } else {
            let one_minus_t = d_plus / d_minus;
            2.0 * ri * rj / d_plus + 0.5 * t + one_minus_t.ln()
        };
        -(self.hamaker_constant / 6.0) * bracket
    }

    /// Gap scale (m) over which the exact force changes by a factor e, |F / (dF/dh)| at gap h.
    /// ln|F| = ln s - 2 ln d_plus - 2 ln d_minus + const, differentiated in h.
    pub fn force_decay_length(&self, h: f64, ri: f64, rj: f64) -> f64 {
        let h = h.max(self.minimum_gap);
        let s = h + ri + rj;
        let d_plus = h * (h + 2.0 * (ri + rj));
        let d_minus = (h + 2.0 * ri) * (h + 2.0 * rj);
        let dd_plus = 2.0 * h + 2.0 * (ri + rj);
        let dd_minus = 2.0 * h + 2.0 * (ri + rj);
        let dlog = 1.0 / s - 2.0 * dd_plus / d_plus - 2.0 * dd_minus / d_minus;
        1.0 / dlog.abs()
    }
}

impl PairLaw for VanDerWaals {
    fn force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.exact_force(h.max(self.minimum_gap), ri, rj)
    }

    fn energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        if h >= self.minimum_gap {
            self.exact_energy(h, ri, rj)
        } else {
            // V(h) = V(h0) - F(h0)(h - h0): constant force continued below h0.
            let h0 = self.minimum_gap;
            self.exact_energy(h0, ri, rj) - self.exact_force(h0, ri, rj) * (h - h0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_and_closed_form_agree_where_they_switch() {
        // At t = 0.1 both branches are accurate to ~1e-14 relative; check continuity there.
        let v = VanDerWaals::new(1e-20);
        let (ri, rj) = (0.5e-6, 0.3e-6);
        // Solve t(h) = 4 ri rj/((h+2ri)(h+2rj)) = 0.1 for h by bisection.
        let (mut lo, mut hi) = (0.0, 1e-3);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if 4.0 * ri * rj / ((mid + 2.0 * ri) * (mid + 2.0 * rj)) > 0.1 { lo = mid } else { hi = mid }
        }
        let below = v.exact_energy(lo * (1.0 - 1e-9), ri, rj);
        let above = v.exact_energy(hi * (1.0 + 1e-9), ri, rj);
        assert!(((below - above) / above).abs() < 1e-7, "{below} vs {above}");
    }
}
