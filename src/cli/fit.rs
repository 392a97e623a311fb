//! `flocdem fit AGGREGATES.csv [-o FIT.json] [--plot DIR]`: the fit itself is
//! [`crate::simulation::fit`]'s; this file writes or prints it.

use crate::error::{Error, Result};
use crate::files::write_atomically;
use crate::simulation::fit::{FitArgs, FitReport, fit_plot_files, fit_report, plot_fit};

/// Fits, writes FIT.json (or prints it) and the plots; prints a summary table when writing a file.
pub fn run(args: &FitArgs) -> Result<()> {
    let plots = args.plot.as_deref().map(fit_plot_files).unwrap_or_default();
    let mut outputs: Vec<(&str, &std::path::Path)> = args.output.iter().map(|o| ("-o", o.as_path())).collect();
    outputs.extend(plots.iter().map(|p| ("--plot", p.as_path())));
    crate::files::check_outputs(&[&args.aggregates], &outputs)?;
    let (report, observations, best) = fit_report(args)?;
    let best = &best;
    let input_observations = observations;
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::Runtime(format!("cannot encode the fit as JSON: {e}")))?;
    if let Some(dir) = &args.plot {
        plot_fit(dir, &input_observations, best)?;
    }
    match &args.output {
        Some(out) => {
            write_atomically(out, format!("{json}\n").as_bytes())?;
            print_model_table(&report);
            println!("wrote {}", out.display());
        }
        None => println!("{json}"),
    }
    if let Some(dir) = &args.plot {
        eprintln!("plots in {}", dir.display());
    }
    Ok(())
}

pub fn print_model_table(report: &FitReport) {
    println!(
        "{} rows read, {} used ({} with empty cells, {} small, {} earlier times, {} outside the log forms' domain)",
        report.rows.read,
        report.rows.used,
        report.rows.skipped_empty,
        report.rows.skipped_small,
        report.rows.skipped_earlier_time,
        report.rows.skipped_out_of_domain
    );
    println!("S = {}", report.normalization_description);
    println!(
        "{:<12} {:>10} {:>9} {:>8} {:>8}  coefficients (value +- standard error)",
        "model", "AIC", "dAIC", "R2(S)", "weight"
    );
    for m in &report.models {
        let coefficients: Vec<String> =
            m.coefficients.iter().map(|c| format!("{}={:.4}+-{:.4}", c.name, c.value, c.standard_error)).collect();
        let r2 = m.r_squared_of_s.map_or("-".to_string(), |r| format!("{r:.4}"));
        println!(
            "{:<12} {:>10.2} {:>9.2} {:>8} {:>8.3}  {}",
            m.form.name(),
            m.aic,
            m.delta_aic,
            r2,
            m.akaike_weight,
            coefficients.join(" ")
        );
    }
    println!("best by AIC: {}", report.best_model);
    for h in &report.threshold_scans {
        println!(
            "threshold in {:?}: x* = {:.3} (95 % {:.3}..{:.3}), slope change b3 = {:.4} +- {:.4}, \
             AIC - linear = {:.2}, AIC - best smooth form = {}",
            h.predictor,
            h.threshold,
            h.threshold_interval_95[0],
            h.threshold_interval_95[1],
            h.coefficients[3].value,
            h.coefficients[3].standard_error,
            h.delta_aic_vs_linear,
            h.delta_aic_vs_best_form.map_or("-".to_string(), |d| format!("{d:.2}"))
        );
    }
}
