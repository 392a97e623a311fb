//! Does an aggregate's external surface follow its structure? Binned means of the normalized
//! external surface S (external surface / primary particles' surface) against the coordination
//! number C and against the fractal dimension D_f, each with a 95 % Student-t confidence
//! interval, and Spearman's rank correlation with a 95 % confidence interval and a p-value.
//!
//! - Rank correlation: Spearman's rho (Pearson's correlation of the ranks, ties at their mean
//!   rank). Its 95 % interval is tanh(atanh(rho) +- 1.96 sqrt(1.06/(n - 3))) (Fieller, Hartley and
//!   Pearson, Biometrika 44 (1957) 470); its two-sided p-value is Student's t with n - 2 degrees of
//!   freedom at t = rho sqrt((n - 2)/(1 - rho^2)) (the usual large-sample test of rho = 0).
//! - Bins: equal-count bins over the sorted predictor that never split tied values, each's mean S
//!   with mean +- t(0.975, n - 1) s / sqrt(n).
//! - Verdict: a trend is stated only with at least [`MIN_ROWS`] rows, a predictor spread (10th to
//!   90th percentile) of at least the predictor's minimum ([`Predictor::min_spread`]) and a rho
//!   interval that excludes 0; otherwise the verdict says which of the three failed.
//!
//! The rows are plain numbers: which aggregates go in (sizes, analysis times) is the caller's.

use serde::Serialize;

/// Fewest rows for which a correlation is computed.
pub const MIN_ROWS: usize = 10;

/// Bins are at most this many, and hold at least [`MIN_PER_BIN`] rows each.
pub const MAX_BINS: usize = 6;
pub const MIN_PER_BIN: usize = 8;

/// Two-sided 95 % quantile of the standard normal distribution.
const Z_975: f64 = 1.959_963_984_540_054;

/// What S is set against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Predictor {
    CoordinationNumber,
    FractalDimension,
}

impl Predictor {
    /// Smallest 10th-90th percentile spread of the predictor over which a trend is claimed:
    /// 0.5 contacts per particle in C (branched aggregates sit at C ~ 2, compact planar ones
    /// reach 3-4), 0.2 in D_f (about the standard deviation of a per-aggregate D_f at N = 100,
    /// docs/fractal_dimension.md).
    pub fn min_spread(self) -> f64 {
        match self {
            Predictor::CoordinationNumber => 0.5,
            Predictor::FractalDimension => 0.2,
        }
    }

    /// Symbol used in the one-line statement.
    pub fn symbol(self) -> &'static str {
        match self {
            Predictor::CoordinationNumber => "C",
            Predictor::FractalDimension => "D_f",
        }
    }
}

/// One bin of rows with neighbouring predictor values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanBin {
    /// Smallest and largest predictor value in the bin.
    pub x_min: f64,
    pub x_max: f64,
    pub n: usize,
    /// Mean predictor value.
    pub x_mean: f64,
    /// Mean S and its 95 % Student-t confidence interval.
    pub s_mean: f64,
    pub s_ci_low: f64,
    pub s_ci_high: f64,
}

/// Spearman's rank correlation of S with the predictor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RankCorrelation {
    pub rho: f64,
    /// 95 % confidence interval (Fisher z with the Fieller-Hartley-Pearson variance 1.06/(n - 3)).
    pub ci_low: f64,
    pub ci_high: f64,
    /// Two-sided p-value of rho = 0 (t with n - 2 degrees of freedom).
    pub p_value: f64,
}

/// What the rows say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// S falls as the predictor grows: rho < 0, its interval excludes 0.
    Falls,
    /// S rises as the predictor grows.
    Rises,
    /// Enough rows and spread, but the interval of rho includes 0.
    NoTrend,
    /// The predictor's 10th-90th percentile spread is below its minimum.
    TooLittleSpread,
    /// Fewer than [`MIN_ROWS`] rows.
    TooFewRows,
}

/// S against one predictor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendAgainst {
    pub predictor: Predictor,
    pub n: usize,
    /// 10th and 90th percentiles of the predictor (absent without rows).
    pub x_p10: Option<f64>,
    pub x_p90: Option<f64>,
    pub min_spread: f64,
    pub bins: Vec<MeanBin>,
    /// Absent with fewer than [`MIN_ROWS`] rows, or when either variable is constant.
    pub spearman: Option<RankCorrelation>,
    pub verdict: Verdict,
}

impl TrendAgainst {
    /// S against `predictor` from paired rows (x_i, S_i); non-finite pairs must be left out by
    /// the caller.
    pub fn new(predictor: Predictor, x: &[f64], s: &[f64]) -> Self {
        assert_eq!(x.len(), s.len(), "paired rows");
        let n = x.len();
        let mut sorted = x.to_vec();
        sorted.sort_by(f64::total_cmp);
        let (x_p10, x_p90) = if n == 0 { (None, None) } else { (Some(percentile(&sorted, 0.1)), Some(percentile(&sorted, 0.9))) };
        let spearman = if n >= MIN_ROWS { spearman(x, s) } else { None };
        let spread = x_p90.zip(x_p10).map_or(0.0, |(hi, lo)| hi - lo);
        let verdict = if n < MIN_ROWS {
            Verdict::TooFewRows
        } else if spread < predictor.min_spread() {
            Verdict::TooLittleSpread
        } else {
            match spearman {
                Some(r) if r.ci_high < 0.0 => Verdict::Falls,
                Some(r) if r.ci_low > 0.0 => Verdict::Rises,
                _ => Verdict::NoTrend,
            }
        };
        TrendAgainst { predictor, n, x_p10, x_p90, min_spread: predictor.min_spread(), bins: binned_means(x, s), spearman, verdict }
    }

    /// `falls with C: Spearman rho -0.71 (95 % CI -0.78 to -0.62, p 3e-21), 132 aggregates >= 10
    /// particles, C 1.90-3.50 (10th-90th percentile)`, or what kept a trend from being stated.
    /// `rows` names the rows (e.g. "aggregates >= 10 particles").
    pub fn statement(&self, rows: &str) -> String {
        let x = self.predictor.symbol();
        let spread = match (self.x_p10, self.x_p90) {
            (Some(lo), Some(hi)) => format!(", {x} {lo:.2}-{hi:.2} (10th-90th percentile)"),
            _ => String::new(),
        };
        let rho = self.spearman.map_or(String::new(), |r| {
            format!(": Spearman rho {:.2} (95 % CI {:.2} to {:.2}, p {:.1e})", r.rho, r.ci_low, r.ci_high, r.p_value)
        });
        let counted = format!("{} {rows}{spread}", self.n);
        match self.verdict {
            Verdict::Falls => format!("falls with {x}{rho}, {counted}"),
            Verdict::Rises => format!("rises with {x}{rho}, {counted}"),
            Verdict::NoTrend => format!("no trend with {x} found{rho}, {counted}"),
            Verdict::TooLittleSpread => format!(
                "no trend with {x} claimed: too little spread in {x} (under {}){rho}, {counted}",
                self.min_spread
            ),
            Verdict::TooFewRows => format!("no trend with {x} claimed: too few aggregates, {counted} (need {MIN_ROWS})"),
        }
    }
}

/// The value at fraction `q` of sorted `v` (linear between order statistics; `v` not empty).
fn percentile(v: &[f64], q: f64) -> f64 {
    let h = q * (v.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// Ranks 1..n, ties at their mean rank.
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut rank = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let mean_rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            rank[k] = mean_rank;
        }
        i = j + 1;
    }
    rank
}

/// Spearman's rho with its interval and p-value; `None` below 4 rows or when either variable
/// is constant (rho undefined).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<RankCorrelation> {
    let n = x.len();
    if n < 4 || y.len() != n {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let mean = (n as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mean) * (b - mean);
        sxx += (a - mean) * (a - mean);
        syy += (b - mean) * (b - mean);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    let rho = (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0);
    let nf = n as f64;
    // atanh(+-1) is infinite: the interval of a perfect rank correlation is the point itself.
    let z = rho.clamp(-1.0 + 1e-15, 1.0 - 1e-15).atanh();
    let half = Z_975 * (1.06 / (nf - 3.0)).sqrt();
    let p_value = if rho.abs() >= 1.0 {
        0.0
    } else {
        let t = rho * ((nf - 2.0) / (1.0 - rho * rho)).sqrt();
        student_t_two_sided_p(t, nf - 2.0)
    };
    Some(RankCorrelation { rho, ci_low: (z - half).tanh(), ci_high: (z + half).tanh(), p_value })
}

/// Equal-count bins of (x, s) sorted by x, at most [`MAX_BINS`] with at least [`MIN_PER_BIN`]
/// rows each, never splitting tied x values; empty below 2 [`MIN_PER_BIN`] rows.
pub fn binned_means(x: &[f64], s: &[f64]) -> Vec<MeanBin> {
    let n = x.len();
    let count = (n / MIN_PER_BIN).min(MAX_BINS);
    if count < 2 {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]).then(s[a].total_cmp(&s[b])));
    let target = n.div_ceil(count);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut current: Vec<usize> = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        current.push(i);
        let next_differs = order.get(k + 1).is_none_or(|&j| x[j] != x[i]);
        if current.len() >= target && next_differs {
            groups.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        groups.push(current);
    }
    // A short last bin joins the one before it.
    if groups.len() >= 2 && groups.last().is_some_and(|g| g.len() < MIN_PER_BIN) {
        let last = groups.pop().unwrap_or_default();
        if let Some(previous) = groups.last_mut() {
            previous.extend(last);
        }
    }
    if groups.len() < 2 {
        return Vec::new();
    }
    groups
        .iter()
        .map(|g| {
            let xs: Vec<f64> = g.iter().map(|&i| x[i]).collect();
            let ss: Vec<f64> = g.iter().map(|&i| s[i]).collect();
            let m = ss.len() as f64;
            let s_mean = ss.iter().sum::<f64>() / m;
            let variance = ss.iter().map(|v| (v - s_mean) * (v - s_mean)).sum::<f64>() / (m - 1.0);
            let half = student_t_quantile(0.975, m - 1.0) * (variance / m).sqrt();
            MeanBin {
                x_min: xs.iter().copied().fold(f64::INFINITY, f64::min),
                x_max: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                n: g.len(),
                x_mean: xs.iter().sum::<f64>() / m,
                s_mean,
                s_ci_low: s_mean - half,
                s_ci_high: s_mean + half,
            }
        })
        .collect()
}

/// P(|T| >= |t|) for Student's t with `df` degrees of freedom: I_{df/(df+t^2)}(df/2, 1/2).
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    if !t.is_finite() {
        return 0.0;
    }
    regularized_incomplete_beta(df / (df + t * t), df / 2.0, 0.5)
}

/// The q-quantile (q in (0.5, 1)) of Student's t with `df` degrees of freedom, by bisection
/// on [`student_t_two_sided_p`] to 1e-12 relative.
pub fn student_t_quantile(q: f64, df: f64) -> f64 {
    let target = 2.0 * (1.0 - q);
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while student_t_two_sided_p(hi, df) > target {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_two_sided_p(mid, df) > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// I_x(a, b) by Lentz's continued fraction (Numerical Recipes, 3rd ed., sec. 6.4), using the
/// symmetry I_x(a, b) = 1 - I_{1-x}(b, a) where the fraction converges slowly.
pub fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = libm::lgamma(a + b) - libm::lgamma(a) - libm::lgamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(1.0 - x, b, a) / b
    }
}

fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let floor = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 / floor(1.0 - qab * x / qap);
    let mut h = d;
    // One term of the modified Lentz recurrence with coefficient `aa`: the factor it multiplies
    // h by.
    let term = |aa: f64, c: &mut f64, d: &mut f64| {
        *d = 1.0 / floor(1.0 + aa * *d);
        *c = floor(1.0 + aa / *c);
        *d * *c
    };
    for m in 1..=300 {
        let m = m as f64;
        let m2 = 2.0 * m;
        h *= term(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let delta = term(-(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)), &mut c, &mut d);
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn student_t_quantiles_match_the_tables() {
        // Two-sided 95 % critical values (Abramowitz and Stegun, table 26.10).
        for (df, t) in [(1.0, 12.706_204_736), (4.0, 2.776_445_105), (10.0, 2.228_138_852), (30.0, 2.042_272_456)] {
            let q = student_t_quantile(0.975, df);
            assert!((q - t).abs() < 1e-6 * t, "df {df}: {q} against {t}");
        }
        // Cauchy (df = 1): P(|T| >= 1) = 1/2 exactly.
        assert!((student_t_two_sided_p(1.0, 1.0) - 0.5).abs() < 1e-12);
        assert!((student_t_two_sided_p(0.0, 7.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ranks_put_ties_at_their_mean_rank() {
        assert_eq!(ranks(&[3.0, 1.0, 2.0, 2.0]), vec![4.0, 1.0, 2.5, 2.5]);
    }

    #[test]
    fn spearman_of_a_monotone_relation_is_one_and_of_its_reverse_minus_one() {
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| (0.3 * v).exp()).collect();
        let r = spearman(&x, &y).unwrap();
        assert_eq!((r.rho, r.p_value), (1.0, 0.0));
        let down: Vec<f64> = y.iter().map(|v| -v).collect();
        assert_eq!(spearman(&x, &down).unwrap().rho, -1.0);
        assert!(spearman(&x, &[1.0; 20]).is_none(), "a constant has no rank correlation");
    }

    #[test]
    fn spearman_matches_a_hand_computed_case_with_its_interval_and_p_value() {
        // Ranks x 1..5, y (2, 1, 4, 3, 5): sum d^2 = 4, rho = 1 - 6 * 4 / (5 * 24) = 0.8.
        let r = spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 5.0]).unwrap();
        assert!((r.rho - 0.8).abs() < 1e-12);
        // t = 0.8 sqrt(3 / 0.36) = 2.3094 on 3 df: two-sided p = 0.1041 (scipy.stats.t.sf * 2).
        assert!((r.p_value - 0.104_088).abs() < 1e-5, "{}", r.p_value);
        let half = 1.959_963_984_540_054 * (1.06_f64 / 2.0).sqrt();
        assert!((r.ci_low - (0.8_f64.atanh() - half).tanh()).abs() < 1e-12);
        assert!(r.ci_low < 0.0 && r.ci_high > 0.8, "five rows do not exclude 0: {r:?}");
    }

    /// A deterministic stand-in for noise: a fixed sequence spread over (-1, 1).
    fn jitter(k: usize) -> f64 {
        ((k as f64 * 0.618_033_988_75).fract() - 0.5) * 2.0
    }

    #[test]
    fn a_falling_surface_over_a_wide_coordination_range_is_found_to_fall() {
        // S = 0.5 - 0.1 C + noise of +-0.02 over C in [1.8, 3.6]: a clear fall.
        let c: Vec<f64> = (0..60).map(|k| 1.8 + 1.8 * k as f64 / 59.0).collect();
        let s: Vec<f64> = c.iter().enumerate().map(|(k, c)| 0.5 - 0.1 * c + 0.02 * jitter(k)).collect();
        let t = TrendAgainst::new(Predictor::CoordinationNumber, &c, &s);
        assert_eq!(t.verdict, Verdict::Falls);
        let r = t.spearman.unwrap();
        assert!(r.rho < -0.9 && r.ci_high < 0.0 && r.p_value < 1e-10, "{r:?}");
        // Six bins of ten; each bin's mean lies on the line within its interval.
        assert_eq!(t.bins.len(), 6);
        assert!(t.bins.iter().all(|b| b.n == 10));
        for b in &t.bins {
            let truth = 0.5 - 0.1 * b.x_mean;
            assert!(b.s_ci_low < truth && truth < b.s_ci_high, "{b:?} against {truth}");
            assert!(b.s_ci_high - b.s_ci_low < 0.05);
        }
        assert!(t.bins.windows(2).all(|w| w[0].x_max <= w[1].x_min && w[0].s_mean > w[1].s_mean));
        let line = t.statement("aggregates >= 10 particles");
        assert!(line.starts_with("falls with C: Spearman rho -0.9"), "{line}");
        assert!(line.contains("60 aggregates >= 10 particles, C 1.98-3.42"), "{line}");
    }

    #[test]
    fn a_bin_interval_is_the_student_t_interval_of_its_rows() {
        // Two bins of eight: S = 1..8 and 11..18; mean 4.5, s = sqrt(6), t(0.975, 7) = 2.364624.
        let x: Vec<f64> = (0..16).map(f64::from).collect();
        let s: Vec<f64> = (0..16).map(|k| if k < 8 { 1.0 + k as f64 } else { 3.0 + k as f64 }).collect();
        let bins = binned_means(&x, &s);
        assert_eq!(bins.len(), 2);
        let half = 2.364_624_252 * (6.0_f64 / 8.0).sqrt();
        assert!((bins[0].s_mean - 4.5).abs() < 1e-12);
        assert!((bins[0].s_ci_high - (4.5 + half)).abs() < 1e-8, "{:?}", bins[0]);
        assert!((bins[1].s_mean - 14.5).abs() < 1e-12);
        assert_eq!((bins[0].x_min, bins[0].x_max, bins[1].x_min), (0.0, 7.0, 8.0));
    }

    #[test]
    fn bins_never_split_tied_predictor_values() {
        // 30 rows at C = 2 exactly and 10 above: the tie stays in one bin.
        let x: Vec<f64> = (0..40).map(|k| if k < 30 { 2.0 } else { 2.0 + 0.1 * (k - 29) as f64 }).collect();
        let s: Vec<f64> = (0..40).map(|k| 0.3 + 0.01 * jitter(k)).collect();
        let bins = binned_means(&x, &s);
        assert!(bins.iter().filter(|b| b.x_min <= 2.0 && b.x_max >= 2.0).count() == 1, "{bins:?}");
        assert_eq!(bins.iter().map(|b| b.n).sum::<usize>(), 40);
    }

    #[test]
    fn a_narrow_predictor_range_is_reported_as_too_little_spread_not_as_a_trend() {
        // The rigid example of issue 16: C 1.94-2.04 with S falling steeply over it.
        let c: Vec<f64> = (0..40).map(|k| 1.94 + 0.1 * k as f64 / 39.0).collect();
        let s: Vec<f64> = c.iter().map(|c| 1.0 - 0.3 * c).collect();
        let t = TrendAgainst::new(Predictor::CoordinationNumber, &c, &s);
        assert_eq!(t.verdict, Verdict::TooLittleSpread);
        assert!(t.statement("aggregates").starts_with("no trend with C claimed: too little spread in C (under 0.5)"));
    }

    #[test]
    fn unrelated_rows_give_no_trend_and_few_rows_too_few() {
        // S independent of D_f: the interval of rho holds 0.
        let d: Vec<f64> = (0..50).map(|k| 1.2 + 0.8 * k as f64 / 49.0).collect();
        let s: Vec<f64> = (0..50).map(|k| 0.3 + 0.05 * jitter(7 * k + 3)).collect();
        let t = TrendAgainst::new(Predictor::FractalDimension, &d, &s);
        let r = t.spearman.unwrap();
        assert!(r.ci_low < 0.0 && r.ci_high > 0.0, "{r:?}");
        assert_eq!(t.verdict, Verdict::NoTrend);
        assert!(t.statement("aggregates").starts_with("no trend with D_f found: Spearman rho"));
        let few = TrendAgainst::new(Predictor::FractalDimension, &d[..6], &s[..6]);
        assert_eq!((few.verdict, few.spearman, few.bins.len()), (Verdict::TooFewRows, None, 0));
        assert!(few.statement("aggregates >= 30 particles").contains("too few aggregates, 6 aggregates >= 30 particles"));
        let none = TrendAgainst::new(Predictor::FractalDimension, &[], &[]);
        assert_eq!((none.x_p10, none.verdict), (None, Verdict::TooFewRows));
    }
}
