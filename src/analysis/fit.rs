//! Correlation of an aggregate's external surface with its structure: least-squares fits of the
//! normalized external surface S (external surface / primary particles' surface) against the
//! fractal dimension D_f and the coordination number C, in several model forms ranked by AIC.
//!
//! Every form is linear in its parameters after a transform, so each is ordinary least squares
//! on a design matrix X: beta = (X^T X)^-1 X^T z, s^2 = RSS/(n - p), cov(beta) = s^2 (X^T X)^-1
//! (Gauss-Markov; exact t-distributed errors under Gaussian noise in the fitted space).
//!
//! AIC compares forms on the same rows and on the scale of S: AIC = n ln(2 pi RSS/n) + n + 2k,
//! k = p + 1 (the noise variance counts). A form fitted to z = ln S is Gaussian in ln S, i.e.
//! log-normal in S, whose density carries the Jacobian 1/S: its AIC on the S scale is its
//! log-space AIC + 2 sum ln S_i (Burnham & Anderson, Model Selection, 2002, sec. 2.11.3).
//!
//! [`fit_hinge`] adds a threshold to the linear form, in C or in D_f, by profile least squares.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};

/// One aggregate's structure and its normalized external surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub fractal_dimension: f64,
    pub coordination_number: f64,
    /// External surface / the primary particles' surface (dimensionless).
    pub normalized_external_surface: f64,
}

impl Observation {
    /// Whether every model form is defined here: all logarithms need positive values.
    pub fn in_every_domain(&self) -> bool {
        [self.fractal_dimension, self.coordination_number, self.normalized_external_surface]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
    }
}

/// The model forms compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelForm {
    /// S = b0 + b1 D_f + b2 C, fitted to S.
    Linear,
    /// S = a D_f^b C^c, fitted as ln S = ln a + b ln D_f + c ln C.
    PowerLaw,
    /// S = a exp(b D_f + c C), fitted as ln S = ln a + b D_f + c C.
    Exponential,
}

impl ModelForm {
    pub const ALL: [ModelForm; 3] = [ModelForm::Linear, ModelForm::PowerLaw, ModelForm::Exponential];

    pub fn name(self) -> &'static str {
        match self {
            ModelForm::Linear => "linear",
            ModelForm::PowerLaw => "power_law",
            ModelForm::Exponential => "exponential",
        }
    }

    pub fn formula(self) -> &'static str {
        match self {
            ModelForm::Linear => "S = b0 + b1*D_f + b2*C",
            ModelForm::PowerLaw => "S = exp(b0) * D_f^b1 * C^b2  (fitted as ln S = b0 + b1 ln D_f + b2 ln C)",
            ModelForm::Exponential => "S = exp(b0 + b1*D_f + b2*C)  (fitted as ln S = b0 + b1 D_f + b2 C)",
        }
    }

    /// Names of the coefficients, in design-matrix column order.
    pub fn coefficient_names(self) -> [&'static str; 3] {
        ["b0", "b1", "b2"]
    }

    /// Whether the form is fitted to ln S rather than S.
    pub fn fits_log_response(self) -> bool {
        !matches!(self, ModelForm::Linear)
    }

    fn design_row(self, o: &Observation) -> [f64; 3] {
        let (d, c) = (o.fractal_dimension, o.coordination_number);
        match self {
            ModelForm::Linear | ModelForm::Exponential => [1.0, d, c],
            ModelForm::PowerLaw => [1.0, d.ln(), c.ln()],
        }
    }

    fn fitted_response(self, o: &Observation) -> f64 {
        if self.fits_log_response() { o.normalized_external_surface.ln() } else { o.normalized_external_surface }
    }

    /// S predicted by coefficients `b` at (D_f, C).
    pub fn predict(self, b: &[f64], fractal_dimension: f64, coordination_number: f64) -> f64 {
        let row =
            self.design_row(&Observation { fractal_dimension, coordination_number, normalized_external_surface: 1.0 });
        let z: f64 = row.iter().zip(b).map(|(x, b)| x * b).sum();
        if self.fits_log_response() { z.exp() } else { z }
    }
}

/// An ordinary least-squares solution with its parameter covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquares {
    pub coefficients: DVector<f64>,
    /// s^2 (X^T X)^-1 with s^2 = RSS/(n - p).
    pub covariance: DMatrix<f64>,
    pub residual_sum_of_squares: f64,
}

/// Solves min |X b - z|^2 through the Cholesky factor of X^T X. Needs n > p rows and a design of
/// full column rank.
pub fn least_squares(x: &DMatrix<f64>, z: &DVector<f64>) -> Result<LeastSquares> {
    let (n, p) = x.shape();
    if n <= p {
        return Err(Error::Input(format!("{n} usable rows for {p} coefficients: need at least {}", p + 1)));
    }
    let normal = x.transpose() * x;
    let cholesky = normal.cholesky().ok_or_else(|| {
        Error::Input("the predictors are collinear over the usable rows (X^T X is singular)".to_string())
    })?;
    let coefficients = cholesky.solve(&(x.transpose() * z));
    let residuals = z - x * &coefficients;
    let rss = residuals.norm_squared();
    let s2 = rss / (n - p) as f64;
    let covariance = cholesky.inverse() * s2;
    Ok(LeastSquares { coefficients, covariance, residual_sum_of_squares: rss })
}

/// A coefficient with its standard error sqrt(cov_jj).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coefficient {
    pub name: &'static str,
    pub value: f64,
    pub standard_error: f64,
}

/// One model form fitted to a set of observations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelFit {
    pub form: ModelForm,
    pub formula: &'static str,
    /// "S" or "ln S": the space the least squares were done in.
    pub fitted_as: &'static str,
    pub coefficients: Vec<Coefficient>,
    pub n: usize,
    /// In the fitted space.
    pub residual_sum_of_squares: f64,
    /// s = sqrt(RSS/(n - p)), in the fitted space.
    pub residual_standard_error: f64,
    /// 1 - RSS/TSS in the fitted space; `None` when every response is equal (TSS = 0).
    pub r_squared: Option<f64>,
    /// 1 - sum (S - S_hat)^2 / sum (S - mean S)^2 with S_hat back-transformed: comparable across forms.
    pub r_squared_of_s: Option<f64>,
    /// On the S scale (see the module docs), comparable across forms fitted to the same rows.
    pub aic: f64,
    /// AIC minus the smallest AIC among the forms compared (0 for the best).
    pub delta_aic: f64,
    /// exp(-delta/2) normalized over the forms compared.
    pub akaike_weight: f64,
}

impl ModelFit {
    pub fn coefficient_values(&self) -> Vec<f64> {
        self.coefficients.iter().map(|c| c.value).collect()
    }

    /// S predicted at (D_f, C).
    pub fn predict(&self, fractal_dimension: f64, coordination_number: f64) -> f64 {
        self.form.predict(&self.coefficient_values(), fractal_dimension, coordination_number)
    }
}

/// 1 - rss/tss, or `None` for a constant response.
fn coefficient_of_determination(rss: f64, values: impl Iterator<Item = f64> + Clone) -> Option<f64> {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    let tss: f64 = values.map(|v| (v - mean).powi(2)).sum();
    (tss > 0.0).then(|| 1.0 - rss / tss)
}

/// Fits one form to `observations` (all must satisfy [`Observation::in_every_domain`] for the
/// log forms). `delta_aic` and `akaike_weight` are left at 0 and 1: see [`fit_all`].
pub fn fit_model(form: ModelForm, observations: &[Observation]) -> Result<ModelFit> {
    let n = observations.len();
    if form.fits_log_response() && !observations.iter().all(Observation::in_every_domain) {
        return Err(Error::Input(format!("{} needs positive D_f, C and S in every row", form.name())));
    }
    let x = DMatrix::from_fn(n, 3, |i, j| form.design_row(&observations[i])[j]);
    let z = DVector::from_iterator(n, observations.iter().map(|o| form.fitted_response(o)));
    let solution = least_squares(&x, &z)?;
    let p = solution.coefficients.len();
    let names = form.coefficient_names();
    let coefficients = (0..p)
        .map(|j| Coefficient {
            name: names[j],
            value: solution.coefficients[j],
            standard_error: solution.covariance[(j, j)].max(0.0).sqrt(),
        })
        .collect();
    let rss = solution.residual_sum_of_squares;
    let r_squared = coefficient_of_determination(rss, z.iter().copied());
    let b: Vec<f64> = solution.coefficients.iter().copied().collect();
    let rss_of_s: f64 = observations
        .iter()
        .map(|o| (o.normalized_external_surface - form.predict(&b, o.fractal_dimension, o.coordination_number)).powi(2))
        .sum();
    let r_squared_of_s =
        coefficient_of_determination(rss_of_s, observations.iter().map(|o| o.normalized_external_surface));
    let nf = n as f64;
    // A noise-free fit has RSS = 0 and AIC = -inf; the floor keeps the ranking finite.
    let rss_floor = rss.max(f64::MIN_POSITIVE * nf);
    let mut aic = nf * (2.0 * std::f64::consts::PI * rss_floor / nf).ln() + nf + 2.0 * (p as f64 + 1.0);
    if form.fits_log_response() {
        aic += 2.0 * observations.iter().map(|o| o.normalized_external_surface.ln()).sum::<f64>();
    }
    Ok(ModelFit {
        form,
        formula: form.formula(),
        fitted_as: if form.fits_log_response() { "ln S" } else { "S" },
        coefficients,
        n,
        residual_sum_of_squares: rss,
        residual_standard_error: (rss / (n - p) as f64).sqrt(),
        r_squared,
        r_squared_of_s,
        aic,
        delta_aic: 0.0,
        akaike_weight: 1.0,
    })
}

/// Fits every form in [`ModelForm::ALL`] to the same observations and ranks them by AIC.
/// Returns the fits in that order; the best has `delta_aic == 0`.
pub fn fit_all(observations: &[Observation]) -> Result<Vec<ModelFit>> {
    let mut fits = ModelForm::ALL.iter().map(|&form| fit_model(form, observations)).collect::<Result<Vec<_>>>()?;
    let best = fits.iter().map(|f| f.aic).fold(f64::INFINITY, f64::min);
    for f in &mut fits {
        f.delta_aic = f.aic - best;
    }
    let total: f64 = fits.iter().map(|f| (-0.5 * f.delta_aic).exp()).sum();
    for f in &mut fits {
        f.akaike_weight = (-0.5 * f.delta_aic).exp() / total;
    }
    Ok(fits)
}

/// The fit with the smallest AIC.
pub fn best_fit(fits: &[ModelFit]) -> Option<&ModelFit> {
    fits.iter().min_by(|a, b| a.aic.total_cmp(&b.aic))
}

/// The predictor a hinge acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Predictor {
    FractalDimension,
    CoordinationNumber,
}

impl Predictor {
    pub fn of(self, o: &Observation) -> f64 {
        match self {
            Predictor::FractalDimension => o.fractal_dimension,
            Predictor::CoordinationNumber => o.coordination_number,
        }
    }
}

/// The linear form plus a hinge: S = b0 + b1 D_f + b2 C + b3 max(0, x* - x), x = D_f or C, i.e. a
/// slope that changes at a threshold x* (b3 > 0: S rises faster below it). This is the shape of the
/// reference study's finding that in 2D S rises steeply once C falls below about 3.5 and D_f below
/// about 1.5 (Peng et al., Powder Technology 2014).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HingeFit {
    pub predictor: Predictor,
    pub formula: &'static str,
    /// x* minimizing the residual sum of squares (profile least squares over a grid).
    pub threshold: f64,
    /// Profile-likelihood 95 % interval of x*: the grid points with n ln(RSS(x*)/RSS_min) <= 3.84
    /// (chi-squared, one degree of freedom), clipped to the scanned range.
    pub threshold_interval_95: [f64; 2],
    /// Scanned range: the 5th to 95th percentile of x, so that each side holds data.
    pub scanned: [f64; 2],
    /// b0..b3 with standard errors conditional on x*.
    pub coefficients: Vec<Coefficient>,
    pub n: usize,
    pub residual_sum_of_squares: f64,
    pub r_squared: Option<f64>,
    /// k = 4 coefficients + x* + the noise variance.
    pub aic: f64,
    /// This AIC minus the linear form's on the same rows: below -10, strong support for a threshold.
    pub delta_aic_vs_linear: f64,
    /// This AIC minus the smallest of the smooth forms' ([`ModelForm::ALL`]): a curved smooth form
    /// can explain what a hinge does; `None` when the log forms cannot be fitted to these rows.
    pub delta_aic_vs_best_form: Option<f64>,
}

impl HingeFit {
    /// S predicted at (D_f, C).
    pub fn predict(&self, fractal_dimension: f64, coordination_number: f64) -> f64 {
        let o = Observation { fractal_dimension, coordination_number, normalized_external_surface: 0.0 };
        let b: Vec<f64> = self.coefficients.iter().map(|c| c.value).collect();
        let x = self.predictor.of(&o);
        b[0] + b[1] * fractal_dimension + b[2] * coordination_number + b[3] * (self.threshold - x).max(0.0)
    }
}

/// Grid points of the threshold scan.
const HINGE_GRID: usize = 200;

/// Fits the hinge on `predictor` by profile least squares: OLS at each of 200 evenly spaced
/// thresholds between the 5th and 95th percentile of the predictor, keeping the best.
pub fn fit_hinge(predictor: Predictor, observations: &[Observation]) -> Result<HingeFit> {
    let n = observations.len();
    let mut x: Vec<f64> = observations.iter().map(|o| predictor.of(o)).collect();
    x.sort_by(f64::total_cmp);
    if n < 10 {
        return Err(Error::Input(format!("{n} usable rows: a threshold scan needs at least 10")));
    }
    let (lo, hi) = (x[n / 20], x[(19 * n) / 20]);
    if hi <= lo {
        return Err(Error::Input("the predictor hardly varies: no threshold to scan".to_string()));
    }
    let z = DVector::from_iterator(n, observations.iter().map(|o| o.normalized_external_surface));
    let solve = |threshold: f64| {
        let design = DMatrix::from_fn(n, 4, |i, j| {
            let o = &observations[i];
            match j {
                0 => 1.0,
                1 => o.fractal_dimension,
                2 => o.coordination_number,
                _ => (threshold - predictor.of(o)).max(0.0),
            }
        });
        least_squares(&design, &z)
    };
    let grid: Vec<f64> = (0..HINGE_GRID).map(|k| lo + (hi - lo) * k as f64 / (HINGE_GRID - 1) as f64).collect();
    // A threshold whose hinge column is collinear with the others (e.g. below every x) cannot be fitted.
    let profile: Vec<(f64, f64)> =
        grid.iter().filter_map(|&t| solve(t).ok().map(|s| (t, s.residual_sum_of_squares))).collect();
    let &(threshold, rss_min) = profile
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| Error::Input("no threshold could be fitted".to_string()))?;
    let nf = n as f64;
    let floor = |rss: f64| rss.max(f64::MIN_POSITIVE * nf);
    let inside: Vec<f64> =
        profile.iter().filter(|(_, rss)| nf * (floor(*rss) / floor(rss_min)).ln() <= 3.84).map(|p| p.0).collect();
    let interval = [
        inside.iter().copied().fold(f64::INFINITY, f64::min),
        inside.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ];
    let solution = solve(threshold)?;
    let names = ["b0", "b1", "b2", "b3"];
    let coefficients = (0..4)
        .map(|j| Coefficient {
            name: names[j],
            value: solution.coefficients[j],
            standard_error: solution.covariance[(j, j)].max(0.0).sqrt(),
        })
        .collect();
    let aic = nf * (2.0 * std::f64::consts::PI * floor(rss_min) / nf).ln() + nf + 2.0 * 6.0;
    let linear = fit_model(ModelForm::Linear, observations)?;
    let best_smooth = fit_all(observations).ok().and_then(|fits| best_fit(&fits).map(|f| f.aic));
    Ok(HingeFit {
        predictor,
        formula: match predictor {
            Predictor::FractalDimension => "S = b0 + b1*D_f + b2*C + b3*max(0, D_f* - D_f)",
            Predictor::CoordinationNumber => "S = b0 + b1*D_f + b2*C + b3*max(0, C* - C)",
        },
        threshold,
        threshold_interval_95: interval,
        scanned: [lo, hi],
        coefficients,
        n,
        residual_sum_of_squares: rss_min,
        r_squared: coefficient_of_determination(rss_min, z.iter().copied()),
        aic,
        delta_aic_vs_linear: aic - linear.aic,
        delta_aic_vs_best_form: best_smooth.map(|best| aic - best),
    })
}
