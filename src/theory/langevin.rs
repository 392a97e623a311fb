//! Drag and Brownian motion integrated exactly over one step (Chandrasekhar 1943; Ermak and
//! Buckholz, J. Comput. Phys. 35, 169, 1980).
//!
//! Per component, with the other forces F held constant over the step h, tau = m/gamma and
//! E = exp(-h/tau):
//!   v(h) = v0 E + (F/gamma)(1 - E) + dv
//!   x(h) = x0 + v0 tau (1 - E) + (F/gamma)(h - tau (1 - E)) + dx
//!   var dv = (kT/m)(1 - E^2), var dx = (kT tau^2/m)(2h/tau - 3 + 4E - E^2),
//!   cov(dx, dv) = (kT tau/m)(1 - E)^2.
//! Stable for every h: Brownian dynamics for h >> tau, inertia and equipartition for h << tau.
//! The same update serves rotation with the rotational friction and the moment of inertia.

/// The coefficients of one step of length h for one (mass, friction) pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LangevinStep {
    v_from_v0: f64,
    v_from_force: f64,
    x_from_v0: f64,
    x_from_force: f64,
    /// dx = sx z1; dv = cx z1 + sv z2, z1 and z2 independent standard normals.
    sx: f64,
    cx: f64,
    sv: f64,
    /// Impulse per unit displacement change over the step, gamma h/(1 - E): the mass Rapier must use
    /// so that a contact impulse J moves the body as the real dynamics would (J (1 - E)/gamma).
    /// It tends to m for h << tau and to gamma h for h >> tau, sharing contact corrections by mobility.
    pub effective_mass: f64,
}

/// x - (1 - exp(-x)) without cancellation at small x.
fn x_minus_one_minus_exp(x: f64) -> f64 {
    if x < 0.1 {
        // sum_{k>=2} (-1)^k x^k / k!, terms below 1e-17 relative beyond k = 10.
        let mut term = x * x / 2.0;
        let mut sum = 0.0;
        for k in 3..=12 {
            sum += term;
            term *= -x / k as f64;
        }
        sum
    } else {
        x + (-x).exp_m1()
    }
}

/// 2x - 3 + 4 exp(-x) - exp(-2x) without cancellation at small x.
fn position_variance_factor(x: f64) -> f64 {
    if x < 0.05 {
        // Taylor series sum_{k>=3} (-1)^k (4 - 2^k) x^k / k!; at x < 0.05 the terms past k = 14
        // are below 1e-20 of the sum.
        let mut sum = 0.0;
        let mut power_over_factorial = x * x / 2.0;
        for k in 3..=14 {
            power_over_factorial *= x / k as f64;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * (4.0 - 2f64.powi(k)) * power_over_factorial;
        }
        sum
    } else {
        let e = (-x).exp();
        2.0 * x - 3.0 + 4.0 * e - e * e
    }
}

impl LangevinStep {
    /// A step of length `h` for mass `mass` (or moment of inertia), friction `gamma` (translational
    /// or rotational) and thermal energy `kt` (0 switches the noise off).
    pub fn new(mass: f64, gamma: f64, kt: f64, h: f64) -> Self {
        let tau = mass / gamma;
        let x = h / tau;
        let one_minus_e = -(-x).exp_m1();
        let e = 1.0 - one_minus_e;
        let var_x = kt * tau * tau / mass * position_variance_factor(x);
        let var_v = kt / mass * -(-2.0 * x).exp_m1();
        let cov = kt * tau / mass * one_minus_e * one_minus_e;
        let sx = var_x.sqrt();
        let cx = if sx > 0.0 { cov / sx } else { 0.0 };
        let sv = if sx > 0.0 { (var_v - cov * cov / var_x).max(0.0).sqrt() } else { var_v.sqrt() };
        LangevinStep {
            v_from_v0: e,
            v_from_force: one_minus_e / gamma,
            x_from_v0: tau * one_minus_e,
            x_from_force: tau * x_minus_one_minus_exp(x) / gamma,
            sx,
            cx,
            sv,
            effective_mass: gamma * h / one_minus_e,
        }
    }

    /// One component: from velocity `v0` under force `force` with normals `z1`, `z2`, returns
    /// (displacement over the step, velocity at its end).
    #[inline]
    pub fn advance(&self, v0: f64, force: f64, z1: f64, z2: f64) -> (f64, f64) {
        let dx = self.x_from_v0 * v0 + self.x_from_force * force + self.sx * z1;
        let v = self.v_from_v0 * v0 + self.v_from_force * force + self.cx * z1 + self.sv * z2;
        (dx, v)
    }

    /// Displacement per unit force over the step, m/N: (h - tau (1 - E))/gamma.
    pub fn displacement_per_force(&self) -> f64 {
        self.x_from_force
    }

    /// Velocity change per unit force over the step, (1 - E)/gamma.
    pub fn velocity_per_force(&self) -> f64 {
        self.v_from_force
    }

    /// Standard deviation of the step's thermal displacement per component, m (or rad).
    pub fn displacement_noise(&self) -> f64 {
        self.sx
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_match_direct_formulas_where_both_are_accurate() {
        for &x in &[0.03f64, 0.049, 0.05, 0.09, 0.1, 0.2] {
            let e = (-x).exp();
            let direct = 2.0 * x - 3.0 + 4.0 * e - e * e;
            assert!((position_variance_factor(x) - direct).abs() < 1e-9 * direct, "x = {x}");
            let direct = x - (1.0 - e);
            assert!((x_minus_one_minus_exp(x) - direct).abs() < 1e-12 * direct, "x = {x}");
        }
    }

    #[test]
    fn overdamped_limit_is_brownian_dynamics() {
        // h = 1e4 tau: displacement F h/gamma, variance 2 kT h/gamma, velocity memory gone.
        let (m, gamma, kt, h) = (1e-15, 1e-8, 4e-21, 1e-3);
        let s = LangevinStep::new(m, gamma, kt, h);
        let tau = m / gamma;
        assert!((s.displacement_per_force() - (h - tau) / gamma).abs() < 1e-12 * h / gamma);
        assert!((s.sx * s.sx - 2.0 * kt * (h - 1.5 * tau) / gamma).abs() < 1e-9 * 2.0 * kt * h / gamma);
        assert!(s.v_from_v0 < 1e-300);
        assert!((s.effective_mass - gamma * h).abs() < 1e-12 * gamma * h);
    }

    #[test]
    fn inertial_limit_is_ballistic() {
        // h = 1e-6 tau: x = v0 h + F h^2/(2m), v = v0 + F h/m, effective mass -> m.
        let (m, gamma, h) = (1e-15, 1e-8, 1e-13);
        let s = LangevinStep::new(m, gamma, 0.0, h);
        let (dx, v) = s.advance(2.0, 3e-9, 0.0, 0.0);
        let dx_ref = 2.0 * h + 3e-9 * h * h / (2.0 * m);
        assert!((dx - dx_ref).abs() < 1e-5 * dx_ref);
        assert!((v - (2.0 + 3e-9 * h / m)).abs() < 1e-5);
        assert!((s.effective_mass / m - 1.0).abs() < 1e-5);
    }
}
