//! Globally adaptive Gauss-Kronrod (7, 15) quadrature, after QUADPACK's QAG (Piessens et al.
//! 1983): bisect the interval with the largest error estimate until the total estimate meets
//! the tolerance. Used for the Fuchs stability ratio and the overdamped approach time.

/// Kronrod nodes on [-1, 1] (non-negative half; QUADPACK qk15), largest first.
#[allow(clippy::excessive_precision)] // QUADPACK's digits, rounded by the compiler
const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.0,
];
/// Kronrod weights for [`XGK`].
#[allow(clippy::excessive_precision)] // QUADPACK's digits, rounded by the compiler
const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
/// 7-point Gauss weights for the nodes XGK[1], XGK[3], XGK[5], XGK[7].
#[allow(clippy::excessive_precision)] // QUADPACK's digits, rounded by the compiler
const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

/// An integral and its error estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integral {
    pub value: f64,
    pub error_estimate: f64,
}

/// The 15-point Kronrod value and |Kronrod - Gauss| on [a, b].
pub fn gauss_kronrod_15(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64) -> Integral {
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let fc = f(centre);
    let mut kronrod = WGK[7] * fc;
    let mut gauss = WG[3] * fc;
    for k in 0..7 {
        let dx = half * XGK[k];
        let pair = f(centre - dx) + f(centre + dx);
        kronrod += WGK[k] * pair;
        if k % 2 == 1 {
            gauss += WG[k / 2] * pair;
        }
    }
    Integral { value: kronrod * half, error_estimate: ((kronrod - gauss) * half).abs() }
}

/// Integral of `f` over [points[0], points[last]], the interior points being breakpoints (kinks,
/// peaks) that every subdivision respects. Stops when the summed error estimate is below
/// max(abs_tol, rel_tol |I|); an error if `max_intervals` are used up first or a value is not finite.
pub fn integrate(
    f: &mut dyn FnMut(f64) -> f64,
    points: &[f64],
    abs_tol: f64,
    rel_tol: f64,
    max_intervals: usize,
) -> Result<Integral, String> {
    if points.len() < 2 {
        return Err("quadrature needs at least two points".to_string());
    }
    let mut intervals: Vec<(f64, f64, Integral)> = Vec::new();
    for w in points.windows(2) {
        if w[1] > w[0] {
            intervals.push((w[0], w[1], gauss_kronrod_15(f, w[0], w[1])));
        }
    }
    loop {
        let value: f64 = intervals.iter().map(|i| i.2.value).sum();
        let error: f64 = intervals.iter().map(|i| i.2.error_estimate).sum();
        if !value.is_finite() || !error.is_finite() {
            return Err(format!("quadrature met a non-finite value on [{}, {}]", points[0], points[points.len() - 1]));
        }
        if error <= abs_tol.max(rel_tol * value.abs()) {
            return Ok(Integral { value, error_estimate: error });
        }
        if intervals.len() >= max_intervals {
            return Err(format!(
                "quadrature did not reach tolerance in {max_intervals} intervals (estimate {value:e} +- {error:e})"
            ));
        }
        let worst = (0..intervals.len())
            .max_by(|&a, &b| intervals[a].2.error_estimate.total_cmp(&intervals[b].2.error_estimate))
            .expect("non-empty");
        let (a, b, _) = intervals[worst];
        let m = 0.5 * (a + b);
        if !(m > a && m < b) {
            // The interval cannot be split in floating point; accept what it has.
            return Ok(Integral { value, error_estimate: error });
        }
        intervals[worst] = (a, m, gauss_kronrod_15(f, a, m));
        intervals.push((m, b, gauss_kronrod_15(f, m, b)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_rule_is_exact_for_degree_23_and_gauss_for_degree_13() {
        // Moments of x^n on [0, 1]: 1/(n+1). K15 is exact to degree 3*7+2 = 23, G7 to 2*7-1 = 13;
        // degree 24 must not be exact, or the nodes are not those of K15.
        for n in 0..=23 {
            let r = gauss_kronrod_15(&mut |x: f64| x.powi(n), 0.0, 1.0);
            assert!((r.value - 1.0 / (n as f64 + 1.0)).abs() < 1e-15, "degree {n}: {}", r.value);
            if n <= 13 {
                assert!(r.error_estimate < 1e-15, "Gauss part inexact at degree {n}");
            }
        }
        // On [-1, 1], where the degree-24 error is largest (5.7e-9).
        let r24 = gauss_kronrod_15(&mut |x: f64| x.powi(24), -1.0, 1.0);
        assert!((r24.value - 2.0 / 25.0).abs() > 1e-12);
    }

    #[test]
    fn adaptive_rule_integrates_a_narrow_peak_to_tolerance() {
        // Lorentzian of width 1e-4: integral over [-1, 1] is 2 atan(1/w).
        let w: f64 = 1e-4;
        let exact = 2.0 * (1.0 / w).atan() * w;
        let r = integrate(&mut |x: f64| w * w / (x * x + w * w), &[-1.0, 0.3, 1.0], 0.0, 1e-12, 10_000).unwrap();
        assert!(((r.value - exact) / exact).abs() < 1e-11, "{} vs {exact}", r.value);
    }
}
