//! The structure-surface fit on synthetic aggregates drawn from known models with seeded noise.
//!
//! Statistics used: with Gaussian noise in the fitted space and the true form, the estimate b_j is
//! normal around the true b_j with standard deviation sigma_j = sigma sqrt((X^T X)^-1_jj), and
//! (b_j - b_j,true) / se_j follows Student's t with n - 3 degrees of freedom (n = 200: practically
//! a standard normal). The predictors are drawn once and held fixed, as the standard errors are
//! conditional on the design.

use std::path::Path;
use std::process::Command;

use flocdem::analysis::fit::{ModelForm, Observation, Predictor, best_fit, fit_all, fit_hinge, fit_model};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const N_AGGREGATES: usize = 200;

/// The true models: coefficients (b0, b1, b2) of [`ModelForm`] and the noise in its fitted space.
fn truth(form: ModelForm) -> ([f64; 3], f64) {
    match form {
        // S = 1.8 - 0.25 D_f - 0.12 C + N(0, 0.02)
        ModelForm::Linear => ([1.8, -0.25, -0.12], 0.02),
        // S = 2 D_f^-0.9 C^-0.6 exp(N(0, 0.03))
        ModelForm::PowerLaw => ([2.0f64.ln(), -0.9, -0.6], 0.03),
        // S = exp(0.9 - 0.5 D_f - 0.2 C + N(0, 0.03))
        ModelForm::Exponential => ([0.9, -0.5, -0.2], 0.03),
    }
}

/// Fixed predictors over the range of simulated flocs: D_f in [1.2, 2.0], C in [2, 5].
fn design(rng: &mut ChaCha8Rng) -> Vec<(f64, f64)> {
    (0..N_AGGREGATES).map(|_| (rng.random_range(1.2..2.0), rng.random_range(2.0..5.0))).collect()
}

/// One noisy sample of S from the true `form` at each design point.
fn sample(form: ModelForm, design: &[(f64, f64)], rng: &mut ChaCha8Rng) -> Vec<Observation> {
    let (b, sigma) = truth(form);
    let noise = Normal::new(0.0, sigma).unwrap();
    design
        .iter()
        .map(|&(d, c)| {
            let e = noise.sample(rng);
            let s = match form {
                ModelForm::Linear => b[0] + b[1] * d + b[2] * c + e,
                ModelForm::PowerLaw => (b[0] + b[1] * d.ln() + b[2] * c.ln() + e).exp(),
                ModelForm::Exponential => (b[0] + b[1] * d + b[2] * c + e).exp(),
            };
            Observation { fractal_dimension: d, coordination_number: c, normalized_external_surface: s }
        })
        .collect()
}

#[test]
fn coefficients_are_recovered_within_their_standard_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(20140601);
    let x = design(&mut rng);
    for form in ModelForm::ALL {
        let fit = fit_model(form, &sample(form, &x, &mut rng)).unwrap();
        let (b_true, _) = truth(form);
        for (c, b) in fit.coefficients.iter().zip(b_true) {
            // |t| > 4 has probability 1e-4 per coefficient under the theory above (9 in all):
            // a correct fit essentially never fails, a biased one (by more than 4 se) does.
            let t = (c.value - b) / c.standard_error;
            assert!(
                t.abs() < 4.0,
                "{} {}: {} +- {} vs true {b} (t = {t:.2})",
                form.name(),
                c.name,
                c.value,
                c.standard_error
            );
            // A standard error that hid a wrong estimate would be large; these are a few percent of b1, b2.
            assert!(c.standard_error < 0.1 * b.abs().max(0.5), "{} {} se {}", form.name(), c.name, c.standard_error);
        }
        assert!(fit.r_squared_of_s.unwrap() > 0.9, "{}: R2 {:?}", form.name(), fit.r_squared_of_s);
    }
}

#[test]
fn aic_picks_the_form_that_generated_the_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let x = design(&mut rng);
    for truth_form in ModelForm::ALL {
        let fits = fit_all(&sample(truth_form, &x, &mut rng)).unwrap();
        let best = best_fit(&fits).unwrap();
        assert_eq!(best.form, truth_form, "{fits:#?}");
        // Over this range the wrong forms leave systematic residuals comparable to the noise, so
        // the runner-up trails by n ln(1 + bias^2/sigma^2), tens to hundreds of AIC units for
        // n = 200 (measured: see the report); 10 is "essentially no support" (Burnham & Anderson).
        let runner_up = fits.iter().filter(|f| f.form != truth_form).map(|f| f.delta_aic).fold(f64::INFINITY, f64::min);
        assert!(runner_up > 10.0, "{}: runner-up delta AIC {runner_up}", truth_form.name());
        let weights: f64 = fits.iter().map(|f| f.akaike_weight).sum();
        assert!((weights - 1.0).abs() < 1e-12);
    }
}

#[test]
fn standard_errors_agree_with_the_monte_carlo_spread_over_noise_draws() {
    const DRAWS: usize = 400;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let x = design(&mut rng);
    for form in [ModelForm::Linear, ModelForm::PowerLaw] {
        let (b_true, _) = truth(form);
        let mut estimates: Vec<Vec<f64>> = vec![Vec::new(); 3];
        let mut errors: Vec<Vec<f64>> = vec![Vec::new(); 3];
        let mut covered = [0usize; 3];
        for _ in 0..DRAWS {
            let fit = fit_model(form, &sample(form, &x, &mut rng)).unwrap();
            for (j, c) in fit.coefficients.iter().enumerate() {
                estimates[j].push(c.value);
                errors[j].push(c.standard_error);
                covered[j] += usize::from((c.value - b_true[j]).abs() < c.standard_error);
            }
        }
        for j in 0..3 {
            let mean = estimates[j].iter().sum::<f64>() / DRAWS as f64;
            let spread = (estimates[j].iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (DRAWS - 1) as f64).sqrt();
            let mean_se = errors[j].iter().sum::<f64>() / DRAWS as f64;
            // The sample SD of 400 normal draws has a relative error 1/sqrt(2*399) = 3.5 %; the
            // mean se is far more precise (s has 197 degrees of freedom, averaged 400 times).
            // 15 % is 4 of those standard deviations.
            let ratio = spread / mean_se;
            assert!((ratio - 1.0).abs() < 0.15, "{} b{j}: spread {spread} vs mean se {mean_se}", form.name());
            // Unbiased: the mean of 400 estimates is within 4 of its standard errors, se/20.
            assert!(
                (mean - b_true[j]).abs() < 4.0 * mean_se / (DRAWS as f64).sqrt(),
                "{} b{j} mean {mean}",
                form.name()
            );
            // P(|t_197| < 1) = 0.682; the binomial SD of a fraction over 400 draws is 0.023, 0.08 is 3.4 of them.
            let coverage = covered[j] as f64 / DRAWS as f64;
            assert!((coverage - 0.682).abs() < 0.08, "{} b{j}: coverage {coverage}", form.name());
        }
    }
}

#[test]
fn too_few_rows_or_collinear_predictors_are_reported_not_solved() {
    let o =
        |d: f64, c: f64| Observation { fractal_dimension: d, coordination_number: c, normalized_external_surface: 0.5 };
    assert!(fit_model(ModelForm::Linear, &[o(1.5, 2.0), o(1.6, 3.0), o(1.7, 2.5)]).is_err());
    let collinear: Vec<Observation> = (0..10).map(|k| o(1.0 + 0.1 * k as f64, 2.0 + 0.2 * k as f64)).collect();
    assert!(fit_model(ModelForm::Linear, &collinear).is_err());
}

/// S = 1.2 - 0.2 D_f - 0.1 C + 0.35 max(0, 3.5 - C) + N(0, 0.02): a steeper rise below C = 3.5.
fn hinge_sample(design: &[(f64, f64)], rng: &mut ChaCha8Rng) -> Vec<Observation> {
    let noise = Normal::new(0.0, 0.02).unwrap();
    design
        .iter()
        .map(|&(d, c)| Observation {
            fractal_dimension: d,
            coordination_number: c,
            normalized_external_surface: 1.2 - 0.2 * d - 0.1 * c + 0.35 * (3.5 - c).max(0.0) + noise.sample(rng),
        })
        .collect()
}

#[test]
fn a_threshold_in_coordination_number_is_located_and_preferred_by_aic() {
    let mut rng = ChaCha8Rng::seed_from_u64(35);
    let x = design(&mut rng);
    let hinge = fit_hinge(Predictor::CoordinationNumber, &hinge_sample(&x, &mut rng)).unwrap();
    let [lo, hi] = hinge.threshold_interval_95;
    assert!(lo <= 3.5 && 3.5 <= hi, "95 % interval {lo}..{hi} misses the true 3.5");
    // The slope change of 0.35 against noise 0.02 over 200 points pins the kink to a few hundredths.
    assert!(hi - lo < 0.3 && (hinge.threshold - 3.5).abs() < 0.15, "{hinge:#?}");
    let b3 = &hinge.coefficients[3];
    assert!((b3.value - 0.35).abs() < 4.0 * b3.standard_error, "{b3:?}");
    assert!(hinge.delta_aic_vs_linear < -10.0, "{}", hinge.delta_aic_vs_linear);
    // A kink is not a smooth curve: the power law and exponential do not absorb it either.
    assert!(hinge.delta_aic_vs_best_form.unwrap() < -10.0, "{:?}", hinge.delta_aic_vs_best_form);
}

#[test]
fn no_threshold_is_claimed_in_data_without_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(36);
    let x = design(&mut rng);
    for predictor in [Predictor::CoordinationNumber, Predictor::FractalDimension] {
        let hinge = fit_hinge(predictor, &sample(ModelForm::Linear, &x, &mut rng)).unwrap();
        // AIC difference = 4 - LR, LR the likelihood ratio of the best of 200 thresholds; without a
        // kink, LR above 14 (delta below -10) has a probability under 1 % (Davies' bound for the
        // supremum of a chi-squared process).
        assert!(hinge.delta_aic_vs_linear > -10.0, "{predictor:?}: {}", hinge.delta_aic_vs_linear);
    }
}

// ---- the `flocdem fit` command ----

const HEADER: &str = "t_s,aggregate,n_particles,radius_of_gyration,equivalent_diameter,longest_dimension,\
coordination_number,fractal_dimension,total_surface,external_surface,closed_pore_surface,inaccessible_surface,n_closed_pores";

/// An aggregates.csv of power-law aggregates of particles of radius 0.5 (2D), plus single
/// particles whose fractal dimension is empty, at two analysis times.
fn write_aggregates_csv(path: &Path) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let x = design(&mut rng);
    let observations = sample(ModelForm::PowerLaw, &x, &mut rng);
    let radius = 0.5;
    let mut text = format!("{HEADER}\n");
    for (k, o) in observations.iter().enumerate() {
        let n = 10 + k % 40;
        let total = n as f64 * 2.0 * std::f64::consts::PI * radius;
        let t = if k < 50 { 1.0 } else { 2.0 };
        text.push_str(&format!(
            "{t},{k},{n},1.0,2.0,3.0,{},{},{total},{},0,0,0\n",
            o.coordination_number,
            o.fractal_dimension,
            o.normalized_external_surface * total
        ));
    }
    let singles = 7;
    for k in 0..singles {
        let perimeter = 2.0 * std::f64::consts::PI * radius;
        text.push_str(&format!("2.0,{},1,0.5,1.0,1.0,0,,{perimeter},{perimeter},0,0,0\n", 1000 + k));
    }
    std::fs::write(path, text).unwrap();
    singles
}

fn flocdem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_flocdem")).args(args).output().unwrap()
}

#[test]
fn fit_command_writes_json_with_the_best_form_row_counts_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("aggregates.csv");
    let singles = write_aggregates_csv(&csv);
    let json_path = dir.path().join("fit.json");
    let plots = dir.path().join("plots");
    let out =
        flocdem(&["fit", csv.to_str().unwrap(), "-o", json_path.to_str().unwrap(), "--plot", plots.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(report["best_model"], "power_law");
    assert_eq!(report["normalization"]["by"], "total_surface");
    assert_eq!(report["rows"]["read"], N_AGGREGATES + singles);
    assert_eq!(report["rows"]["skipped_empty"], singles);
    assert_eq!(report["rows"]["used"], N_AGGREGATES);
    let models = report["models"].as_array().unwrap();
    assert_eq!(models.len(), 3);
    // Power-law data: a threshold explains less than the smooth power law.
    let scans = report["threshold_scans"].as_array().unwrap();
    assert_eq!(scans.len(), 2);
    assert!(scans.iter().all(|h| h["delta_aic_vs_best_form"].as_f64().unwrap() > 0.0), "{scans:?}");
    let power = models.iter().find(|m| m["form"] == "power_law").unwrap();
    let b1 = &power["coefficients"][1];
    let t = (b1["value"].as_f64().unwrap() + 0.9) / b1["standard_error"].as_f64().unwrap();
    assert!(t.abs() < 4.0, "D_f exponent off by {t} se");
    for name in ["fit_vs_data", "external_vs_coordination", "external_vs_fractal_dimension"] {
        for ext in ["png", "svg"] {
            assert!(plots.join(format!("{name}.{ext}")).is_file(), "{name}.{ext}");
        }
    }

    // --final-only keeps the 150 aggregates (and 7 singles) at t = 2.
    let final_only = flocdem(&["fit", csv.to_str().unwrap(), "--final-only"]);
    assert!(final_only.status.success());
    let report: serde_json::Value = serde_json::from_slice(&final_only.stdout).unwrap();
    assert_eq!(report["rows"]["used"], 150);
    assert_eq!(report["rows"]["skipped_earlier_time"], 50);
}

#[test]
fn primary_radius_normalization_matches_total_surface_for_touching_particles() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("aggregates.csv");
    write_aggregates_csv(&csv);
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["fit", csv.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = flocdem(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let by_total = run(&[]);
    let by_radius = run(&["--primary-radius", "0.5", "--dim", "2"]);
    assert_eq!(by_radius["normalization"]["by"], "primary_radius");
    let coefficient = |r: &serde_json::Value| r["models"][1]["coefficients"][2]["value"].as_f64().unwrap();
    assert!((coefficient(&by_total) - coefficient(&by_radius)).abs() < 1e-9);
}

/// Runs `flocdem fit` on `contents` and returns (exit code, stderr).
fn fit_on(contents: &str) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    std::fs::write(&csv, contents).unwrap();
    let out = flocdem(&["fit", csv.to_str().unwrap()]);
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_missing_column_exits_2_with_one_line_naming_it() {
    let (code, stderr) =
        fit_on("aggregate,n_particles,coordination_number,total_surface,external_surface\n0,5,2,10,8\n");
    assert_eq!(code, Some(2));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("bad.csv") && stderr.contains("'fractal_dimension'"), "{stderr}");
}

#[test]
fn a_non_numeric_cell_exits_2_naming_line_and_column() {
    let rows = format!("{}\n0,0,5,1,1,1,2.5,1.6,10,8,0,0,0\n0,1,5,1,1,1,abc,1.6,10,8,0,0,0\n", HEADER);
    let (code, stderr) = fit_on(&rows);
    assert_eq!(code, Some(2));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("line 3") && stderr.contains("'coordination_number'") && stderr.contains("'abc'"),
        "{stderr}"
    );
}

#[test]
fn a_file_with_too_few_usable_rows_exits_2() {
    let rows = format!("{}\n0,0,5,1,1,1,2.5,1.6,10,8,0,0,0\n0,1,1,1,1,1,0,,10,8,0,0,0\n", HEADER);
    let (code, stderr) = fit_on(&rows);
    assert_eq!(code, Some(2));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

#[test]
fn fit_plots_never_land_on_the_input() {
    // The table the fit reads, named as one of the figures `--plot DIR` writes: without the
    // check the plot would replace it.
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("plots");
    std::fs::create_dir(&plots).unwrap();
    let csv = plots.join("fit_vs_data.svg");
    write_aggregates_csv(&csv);
    let before = std::fs::read(&csv).unwrap();
    let out = flocdem(&["fit", csv.to_str().unwrap(), "--plot", plots.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--plot") && stderr.contains("is the input file"), "{stderr}");
    assert_eq!(std::fs::read(&csv).unwrap(), before, "the input changed");
    assert_eq!(std::fs::read_dir(&plots).unwrap().count(), 1, "a plot was written");
}
