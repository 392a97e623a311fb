//! References for the two-sphere approach under a central force, for the engine's dynamical
//! tests: the overdamped approach time by quadrature, and the approach with inertia by an
//! adaptive Dormand-Prince 5(4) integration at tight tolerance.

use super::quadrature;

/// Overdamped approach time (s) from gap `h0` to gap `h1 < h0` under a central force `force(h)`
/// (N, negative = attractive) with friction coefficients `gamma_i`, `gamma_j` (kg/s):
///   dh/dt = -|F(h)| (1/gamma_i + 1/gamma_j),  t = integral_{h1}^{h0} dh / (|F(h)| (1/gamma_i + 1/gamma_j)).
/// The force must be attractive on the whole of [h1, h0] (else the pair never gets there: an
/// error). `breakpoints` are gaps where F has a kink (h_c); `rel_tol` the relative accuracy.
pub fn overdamped_approach_time(
    force: &dyn Fn(f64) -> f64,
    h0: f64,
    h1: f64,
    gamma_i: f64,
    gamma_j: f64,
    breakpoints: &[f64],
    rel_tol: f64,
) -> Result<f64, String> {
    if h1.is_nan() || h0.is_nan() || h1 >= h0 {
        return Err(format!("approach needs h1 < h0, got h1 = {h1}, h0 = {h0}"));
    }
    let mobility = 1.0 / gamma_i + 1.0 / gamma_j;
    let mut points = vec![h1, h0];
    points.extend(breakpoints.iter().copied().filter(|&b| b > h1 && b < h0));
    points.sort_by(f64::total_cmp);
    let mut repulsive_at = None;
    let mut integrand = |h: f64| {
        let f = force(h);
        if f >= 0.0 {
            repulsive_at.get_or_insert(h);
            0.0
        } else {
            -1.0 / (f * mobility)
        }
    };
    let r = quadrature::integrate(&mut integrand, &points, 0.0, rel_tol, 20_000);
    // Checked first: near a zero of F the integrand diverges and the quadrature fails too.
    if let Some(h) = repulsive_at {
        return Err(format!("the force is not attractive at gap {h} m: the pair does not reach h1 = {h1} m"));
    }
    Ok(r?.value)
}

/// Two spheres on the x axis (i left of j) under a central force, Stokes drag and constant
/// external forces, with inertia:
///   m_i dv_i/dt = -F(h) - gamma_i v_i + external_i,   m_j dv_j/dt = F(h) - gamma_j v_j + external_j,
/// h = x_j - x_i - r_i - r_j, F > 0 repulsive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinePair {
    /// Radii (m).
    pub radius_i: f64,
    pub radius_j: f64,
    /// Masses (kg).
    pub mass_i: f64,
    pub mass_j: f64,
    /// Friction coefficients (kg/s).
    pub gamma_i: f64,
    pub gamma_j: f64,
    /// Constant external forces along +x (N), e.g. a pull apart or a push together.
    pub external_i: f64,
    pub external_j: f64,
}

/// Positions (m) and velocities (m/s) along x at time `t` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineState {
    pub t: f64,
    pub x_i: f64,
    pub v_i: f64,
    pub x_j: f64,
    pub v_j: f64,
}

impl LineState {
    /// Surface gap (m) of this state for `pair`.
    pub fn gap(&self, pair: &LinePair) -> f64 {
        self.x_j - self.x_i - pair.radius_i - pair.radius_j
    }

    fn as_array(&self) -> [f64; 4] {
        [self.x_i, self.v_i, self.x_j, self.v_j]
    }

    fn from_array(t: f64, y: [f64; 4]) -> Self {
        LineState { t, x_i: y[0], v_i: y[1], x_j: y[2], v_j: y[3] }
    }
}

/// How an integration ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOutcome {
    /// The final state: at `t_end`, or where the gap first reached `stop_gap`.
    pub state: LineState,
    /// True if it stopped on reaching `stop_gap`.
    pub reached_stop_gap: bool,
    /// Accepted steps.
    pub steps: usize,
}

// Dormand and Prince (1980), J. Comput. Appl. Math. 6, 19: RK5(4)7M.
// Nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1) are not needed: the system is autonomous.
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// Fifth-order weights (equal to the last row of A: first same as last).
const B5: [f64; 7] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
/// Fifth- minus fourth-order weights: the embedded error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

fn rhs(pair: &LinePair, force: &dyn Fn(f64) -> f64, y: &[f64; 4]) -> [f64; 4] {
    let h = y[2] - y[0] - pair.radius_i - pair.radius_j;
    let f = force(h);
    [
        y[1],
        (-f - pair.gamma_i * y[1] + pair.external_i) / pair.mass_i,
        y[3],
        (f - pair.gamma_j * y[3] + pair.external_j) / pair.mass_j,
    ]
}

/// One Dormand-Prince step of size `dt` from `y`: (fifth-order solution, error estimate).
fn dopri_step(pair: &LinePair, force: &dyn Fn(f64) -> f64, y: &[f64; 4], dt: f64) -> ([f64; 4], [f64; 4]) {
    let mut k = [[0.0; 4]; 7];
    k[0] = rhs(pair, force, y);
    for s in 1..7 {
        let mut ys = *y;
        for (c, a) in ys.iter_mut().enumerate() {
            *a += dt * (0..s).map(|m| A[s][m] * k[m][c]).sum::<f64>();
        }
        k[s] = rhs(pair, force, &ys);
    }
    let mut y5 = *y;
    let mut err = [0.0; 4];
    for c in 0..4 {
        y5[c] += dt * (0..7).map(|m| B5[m] * k[m][c]).sum::<f64>();
        err[c] = dt * (0..7).map(|m| E[m] * k[m][c]).sum::<f64>();
    }
    (y5, err)
}

/// Integrates the [`LinePair`] from `start` to time `t_end` (s), or until the gap first falls to
/// `stop_gap` (located to round-off by bisection on the step size), with relative tolerance
/// `rel_tol` per step (error norm: positions against rel_tol times the initial gap, velocities
/// against rel_tol times the largest speed so far or the initial drift speed).
pub fn integrate_line_pair(
    pair: &LinePair,
    force: &dyn Fn(f64) -> f64,
    start: LineState,
    t_end: f64,
    stop_gap: Option<f64>,
    rel_tol: f64,
) -> Result<LineOutcome, String> {
    let max_steps = 50_000_000;
    let h_start = start.gap(pair);
    let length_scale = h_start.abs().max(1e-3 * (pair.radius_i + pair.radius_j));
    let drift = (force(h_start).abs() + pair.external_i.abs().max(pair.external_j.abs()))
        * (1.0 / pair.gamma_i + 1.0 / pair.gamma_j);
    let mut speed_scale = drift.max(start.v_i.abs()).max(start.v_j.abs()).max(f64::MIN_POSITIVE);
    let tau = (pair.mass_i / pair.gamma_i).min(pair.mass_j / pair.gamma_j);
    let mut t = start.t;
    let mut y = start.as_array();
    let mut dt = (0.1 * tau).min(t_end - t);
    let mut steps = 0;
    if let Some(g) = stop_gap
        && h_start <= g {
        return Ok(LineOutcome { state: start, reached_stop_gap: true, steps });
    }
    while t < t_end {
        if steps >= max_steps {
            return Err(format!("no result after {max_steps} steps (t = {t} s of {t_end} s)"));
        }
        dt = dt.min(t_end - t);
        let (y_new, err) = dopri_step(pair, force, &y, dt);
        let scale = |c: usize| {
            if c.is_multiple_of(2) { rel_tol * length_scale } else { rel_tol * speed_scale.max(y[c].abs()).max(y_new[c].abs()) }
        };
        let norm = (0..4).map(|c| (err[c] / scale(c)).powi(2)).sum::<f64>().sqrt() / 2.0;
        if !norm.is_finite() || y_new.iter().any(|v| !v.is_finite()) {
            dt *= 0.2;
            if dt < 1e-30 {
                return Err(format!("the state became non-finite at t = {t} s"));
            }
            continue;
        }
        if norm <= 1.0 {
            let gap_new = y_new[2] - y_new[0] - pair.radius_i - pair.radius_j;
            if let Some(g) = stop_gap.filter(|&g| gap_new <= g) {
                // Bisect on the fraction of the step at which the gap reaches g.
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    let (ym, _) = dopri_step(pair, force, &y, mid * dt);
                    if ym[2] - ym[0] - pair.radius_i - pair.radius_j > g { lo = mid } else { hi = mid }
                }
                let (ym, _) = dopri_step(pair, force, &y, hi * dt);
                return Ok(LineOutcome {
                    state: LineState::from_array(t + hi * dt, ym),
                    reached_stop_gap: true,
                    steps: steps + 1,
                });
            }
            t += dt;
            y = y_new;
            steps += 1;
            speed_scale = speed_scale.max(y[1].abs()).max(y[3].abs());
        }
        // Standard step control for a 5th-order method with safety factor 0.9.
        let factor = if norm == 0.0 { 5.0 } else { (0.9 * norm.powf(-0.2)).clamp(0.2, 5.0) };
        dt *= factor;
    }
    Ok(LineOutcome { state: LineState::from_array(t, y), reached_stop_gap: false, steps })
}

/// Time (s) at which the [`LinePair`] started in `start` first reaches gap `h1`, with inertia;
/// an error if it has not by `t_max`.
pub fn inertial_approach_time(
    pair: &LinePair,
    force: &dyn Fn(f64) -> f64,
    start: LineState,
    h1: f64,
    t_max: f64,
    rel_tol: f64,
) -> Result<f64, String> {
    let out = integrate_line_pair(pair, force, start, t_max, Some(h1), rel_tol)?;
    if out.reached_stop_gap {
        Ok(out.state.t - start.t)
    } else {
        Err(format!("the pair did not reach gap {h1} m within {t_max} s (gap {} m)", out.state.gap(pair)))
    }
}
