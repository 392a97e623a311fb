//! Thermally activated plastic rolling of an elastic-plastic bond: the long-time diffusion
//! coefficient of its rest orientation.
//!
//! A bond's elastic rolling angle u (rad) fluctuates in the well k u^2 / 2 about its rest
//! orientation psi; where |u| reaches the critical angle theta_c the rest orientation moves with
//! it (plastic rolling: Dominik and Tielens, Astrophys. J. 480 (1997) 647). With the relative
//! rolling diffusing at D (rad^2/s per component) the total angle psi + u diffuses at long times
//! as D_eff = D F(b), b = k theta_c^2 / (2 kT) the well's depth at the critical angle in kT.
//!
//! Derivation (one component, planar): u is a reflected Ornstein-Uhlenbeck process in
//! [-theta_c, theta_c] and psi moves by its boundary local times. With g'(u) =
//! exp(k (u^2 - theta_c^2) / (2 kT)) (so D g'' - (k D/kT) u g' = 0 and g'(+-theta_c) = 1),
//! psi + g(u) is a martingale of quadratic variation 2 D g'(u)^2 dt, and since g(u) is bounded,
//! D_eff = D <g'(u)^2> over u's stationary density exp(-k u^2 / 2kT) on [-theta_c, theta_c]:
//!   F(b) = exp(-2b) int_{-1}^{1} exp(b s^2) ds / int_{-1}^{1} exp(-b s^2) ds.
//! Two components (3D: u in the tangent plane, |u| <= theta_c): with G(u) = u_hat f(|u|), f'(theta_c) = 1,
//! each component of psi + G is a martingale when f'' + f'/s - f/s^2 - 2 b s f' = 0 (s = |u| /
//! theta_c, f(0) = 0), and F(b) = <f'^2 + f^2/s^2> / 2 over the disc's stationary density.
//! Limits: F -> 1 for b -> 0 (free rolling); F ~ exp(-b) / sqrt(pi b) for b >> 1 (planar).

/// Intervals of the quadratures and of the ODE integration.
const INTERVALS: usize = 4000;

/// Beyond this depth (in kT) plastic rolling is taken as frozen: F < exp(-300).
const FROZEN_DEPTH: f64 = 300.0;

/// F(b) = D_eff / D of a bond whose well is `depth` = k theta_c^2 / (2 kT) deep at its critical
/// angle: one rolling component in a `planar` scene, two (the tangent plane) otherwise.
pub fn plastic_diffusion_factor(depth: f64, planar: bool) -> f64 {
    if depth.is_nan() || depth >= FROZEN_DEPTH {
        return 0.0;
    }
    if planar { one_component(depth) } else { two_components(depth) }
}

/// exp(-2b) int_0^1 exp(b s^2) ds / int_0^1 exp(-b s^2) ds, by Simpson's rule (the first
/// integrand written as exp(b (s^2 - 1)) exp(-b) so that nothing overflows).
fn one_component(b: f64) -> f64 {
    let simpson = |f: &dyn Fn(f64) -> f64| {
        let h = 1.0 / INTERVALS as f64;
        let inner: f64 = (1..INTERVALS).map(|k| f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
        (f(0.0) + inner + f(1.0)) * h / 3.0
    };
    simpson(&|s| (b * (s * s - 1.0)).exp()) * (-b).exp() / simpson(&|s| (-b * s * s).exp())
}

/// The two-component factor: f integrated from the regular series f = s + b s^3 / 4 near 0 by
/// classical Runge-Kutta, the averages by the trapezoidal rule on the same grid, f then scaled
/// so that f'(1) = 1.
fn two_components(b: f64) -> f64 {
    let s0 = 1e-3;
    let h = (1.0 - s0) / INTERVALS as f64;
    let rhs = |s: f64, y: [f64; 2]| [y[1], -y[1] / s + y[0] / (s * s) + 2.0 * b * s * y[1]];
    let weight = |s: f64, y: [f64; 2]| 0.5 * (y[1] * y[1] + (y[0] / s).powi(2)) * (-b * s * s).exp() * s;
    let mut y = [s0 + 0.25 * b * s0.powi(3), 1.0 + 0.75 * b * s0 * s0];
    let mut s = s0;
    // The part of the average below s0, where f' = f/s = 1 to O(s0^2).
    let mut numerator = 0.5 * s0 * s0;
    let mut previous = weight(s, y);
    for _ in 0..INTERVALS {
        let k1 = rhs(s, y);
        let k2 = rhs(s + 0.5 * h, [y[0] + 0.5 * h * k1[0], y[1] + 0.5 * h * k1[1]]);
        let k3 = rhs(s + 0.5 * h, [y[0] + 0.5 * h * k2[0], y[1] + 0.5 * h * k2[1]]);
        let k4 = rhs(s + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
        for c in 0..2 {
            y[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
        }
        s += h;
        let next = weight(s, y);
        numerator += 0.5 * h * (previous + next);
        previous = next;
    }
    // int_0^1 exp(-b s^2) s ds.
    let denominator = if b > 1e-12 { -(-b).exp_m1() / (2.0 * b) } else { 0.5 };
    numerator / (y[1] * y[1]) / denominator
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_rolling_at_zero_depth_and_arrhenius_when_deep() {
        for planar in [true, false] {
            assert!((plastic_diffusion_factor(0.0, planar) - 1.0).abs() < 1e-6, "planar {planar}");
            assert!((plastic_diffusion_factor(1e-6, planar) - 1.0).abs() < 1e-5, "planar {planar}");
        }
        // Planar, b >> 1: exp(-b) / sqrt(pi b) (1 + O(1/b)).
        let b = 40.0f64;
        let asymptote = (-b).exp() / (std::f64::consts::PI * b).sqrt();
        let f = plastic_diffusion_factor(b, true);
        assert!((f / asymptote - 1.0).abs() < 0.05, "F({b}) = {f:e}, asymptote {asymptote:e}");
        // Deeper wells roll less, and both factors fall monotonically.
        for planar in [true, false] {
            let values: Vec<f64> = [0.1, 0.5, 1.0, 2.0, 5.0, 10.0].iter().map(|&b| plastic_diffusion_factor(b, planar)).collect();
            assert!(values.windows(2).all(|w| w[1] < w[0]), "planar {planar}: {values:?}");
        }
        assert_eq!(plastic_diffusion_factor(f64::INFINITY, false), 0.0);
    }
}
