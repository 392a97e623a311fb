//! A sweep's combined outputs, written from its points' folders in point order: `sweep.csv`,
//! `final_aggregates.csv`, `fit.json`, `plots/` and `report.html`.

use std::path::{Path, PathBuf};

use super::grid::{Sweep, point_dir};
use super::points::read_point_summary;
use crate::error::{Error, Result};
use crate::files::{write_atomically, write_atomically_with};
use crate::plots::report_page::{PointsTable, ReportPage};
use crate::plots::study::{ScatterLabels, scatter_with_fit};
use crate::simulation::fit::{FitArgs, fit_input_report, plot_against_structure, plot_fit_vs_data, structure_plots};
use crate::simulation::report::read_trend_and_fit;
use crate::simulation::trend::{RunTrend, TrendColumns, TrendRows};

/// Columns of `sweep.csv` after `point`, `folder` and the swept keys, each with the JSON pointer
/// of its value in the point's summary.json.
const METRICS: [(&str, &str); 17] = [
    ("status", "/status"),
    ("n_particles", "/n_particles"),
    ("t_end_s", "/t_end_s"),
    ("stability_ratio", "/coagulation/stability_ratio"),
    ("n_aggregates_initial", "/n_aggregates_initial"),
    ("n_aggregates", "/final_metrics/n_aggregates"),
    ("aggregation_factor", "/aggregation_factor"),
    ("mean_aggregate_size", "/final_metrics/mean_aggregate_size"),
    ("largest_aggregate_size", "/final_metrics/largest_aggregate_size"),
    ("mean_coordination_number", "/final_metrics/mean_coordination_number"),
    ("fractal_dimension", "/final_metrics/fractal_dimension"),
    ("fractal_dimension_se", "/final_metrics/fractal_dimension_se"),
    ("total_surface_fraction", "/final_metrics/total_surface_fraction"),
    ("external_surface_fraction", "/final_metrics/external_surface_fraction"),
    ("closed_pore_surface_fraction", "/final_metrics/closed_pore_surface_fraction"),
    ("n_closed_pores", "/final_metrics/n_closed_pores"),
    ("fit", "/fit"),
];

/// A JSON value as a CSV cell: numbers in shortest form, strings as they are, null empty.
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A swept TOML value as a CSV cell.
fn value_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Writes `sweep.csv`, `final_aggregates.csv`, `trend.json`, `fit.json`, `plots/` and
/// `report.html`; returns what became of the fit and the trend.
pub fn write_combined(sweep: &Sweep) -> Result<Combined> {
    let (combined, points) = write_tables_and_plots(sweep)?;
    let plots_dir = sweep.out.join("plots");
    let mut plots: Vec<PathBuf> = match std::fs::read_dir(&plots_dir) {
        Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "png")).collect(),
        Err(_) => Vec::new(),
    };
    plots.sort();
    let page = ReportPage {
        title: format!("flocdem sweep: {}", sweep.out.display()),
        summary: vec![
            ("base scene".into(), sweep.base_file.display().to_string()),
            ("points".into(), sweep.points.len().to_string()),
            ("swept keys".into(), sweep.keys.iter().map(|k| k.path.clone()).collect::<Vec<_>>().join(", ")),
            ("combined table".into(), "sweep.csv".into()),
            ("trend".into(), combined.trend.clone()),
            ("fit".into(), combined.fit.clone()),
        ],
        details: Vec::new(),
        points: Some(points),
        plots,
        aggregates: Vec::new(),
    };
    page.write(&sweep.out.join("report.html"))?;
    Ok(combined)
}

/// What the combined outputs say beyond their tables: what became of the fit, and the trend's
/// one line (trend.json `statement`).
#[derive(Debug, Clone, PartialEq)]
pub struct Combined {
    pub fit: String,
    pub trend: String,
}

/// Writes `sweep.csv`, `final_aggregates.csv`, `trend.json`, `fit.json` and `plots/`; returns
/// what they say and the table of points.
fn write_tables_and_plots(sweep: &Sweep) -> Result<(Combined, PointsTable)> {
    let mut header: Vec<String> = vec!["point".into(), "folder".into()];
    header.extend(sweep.keys.iter().map(|k| k.path.clone()));
    header.extend(METRICS.iter().map(|(column, _)| column.to_string()));
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut agg_header: Option<Vec<String>> = None;
    let mut agg_rows: Vec<Vec<String>> = Vec::new();
    // Per point: (mean coordination, fractal dimension, external fraction).
    let mut per_point: Vec<(f64, Option<f64>, f64)> = Vec::new();
    for p in &sweep.points {
        let dir = point_dir(&sweep.out, p.index);
        let summary = read_point_summary(&dir)?.unwrap_or(serde_json::Value::Null);
        let m = &summary["final_metrics"];
        let mut row = vec![p.index.to_string(), format!("p{:03}", p.index)];
        row.extend(p.values.iter().map(value_cell));
        for (column, pointer) in METRICS {
            row.push(if column == "status" && summary.is_null() {
                "missing".to_string()
            } else {
                cell(summary.pointer(pointer).unwrap_or(&serde_json::Value::Null))
            });
        }
        rows.push(row);
        if let (Some(c), Some(e)) = (m["mean_coordination_number"].as_f64(), m["external_surface_fraction"].as_f64()) {
            per_point.push((c, m["fractal_dimension"].as_f64(), e));
        }
        // The point's aggregates at its last analysis time.
        let table = dir.join("aggregates.csv");
        if std::fs::symlink_metadata(&table).is_err() {
            continue; // the point did not get to its first analysis
        }
        let mut reader = csv::Reader::from_reader(crate::files::open_bounded(&table, crate::files::MAX_TABLE_BYTES, "expected the point's aggregates table")?);
        let h = reader.headers().cloned().map_err(|e| Error::input(&table, format!("cannot read the header: {e}")))?;
        if agg_header.is_none() {
            let mut full: Vec<String> = vec!["point".into()];
            full.extend(sweep.keys.iter().map(|k| k.path.clone()));
            full.extend(h.iter().map(str::to_string));
            agg_header = Some(full);
        }
        // Up to the first row that does not read (a point killed while writing its last row).
        let records: Vec<csv::StringRecord> = reader.records().map_while(|r| r.ok()).collect();
        let last_t = records.last().and_then(|r| r.get(0).map(str::to_string));
        for r in records.iter().filter(|r| r.get(0).map(str::to_string) == last_t) {
            let mut full = vec![p.index.to_string()];
            full.extend(p.values.iter().map(value_cell));
            full.extend(r.iter().map(str::to_string));
            agg_rows.push(full);
        }
    }
    let write_csv = |path: &Path, header: &[String], rows: &[Vec<String>]| {
        write_atomically_with(path, |w| {
            let mut csv = csv::Writer::from_writer(w);
            csv.write_record(header)?;
            for r in rows {
                csv.write_record(r)?;
            }
            csv.flush()
        })
    };
    write_csv(&sweep.out.join("sweep.csv"), &header, &rows)?;
    let table = PointsTable { header, rows, folder_column: 1 };
    let plots = sweep.out.join("plots");
    if per_point.len() >= 2 {
        let c: Vec<f64> = per_point.iter().map(|p| p.0).collect();
        let e: Vec<f64> = per_point.iter().map(|p| p.2).collect();
        scatter_with_fit(
            &plots,
            "points_external_vs_coordination",
            ScatterLabels {
                title: "Sweep points: external surface against mean coordination number",
                x: "mean coordination number",
                y: "external / primary surface (all aggregates)",
                data: "sweep points (final time)",
            },
            &c,
            &e,
            None,
        )?;
        let with_d: Vec<(f64, f64)> = per_point.iter().filter_map(|p| p.1.map(|d| (d, p.2))).collect();
        if with_d.len() >= 2 {
            let d: Vec<f64> = with_d.iter().map(|p| p.0).collect();
            let e: Vec<f64> = with_d.iter().map(|p| p.1).collect();
            scatter_with_fit(
                &plots,
                "points_external_vs_fractal_dimension",
                ScatterLabels {
                    title: "Sweep points: external surface against ensemble fractal dimension",
                    x: "ensemble fractal dimension D_f (N = k_f (R_g/a)^D_f)",
                    y: "external / primary surface (all aggregates)",
                    data: "sweep points (final time)",
                },
                &d,
                &e,
                None,
            )?;
        }
    }
    let Some(agg_header) = agg_header else {
        let none = "not written: no point has an aggregates.csv".to_string();
        return Ok((Combined { fit: none.clone(), trend: none }, table));
    };
    let agg_path = sweep.out.join("final_aggregates.csv");
    write_csv(&agg_path, &agg_header, &agg_rows)?;
    // Every final aggregate of at least MIN_DRAWN particles against its coordination number
    // (the fit below needs D_f, defined only from 30 particles; C is defined for all).
    const MIN_DRAWN: usize = 3;
    let index = |name: &str| agg_header.iter().position(|h| h == name);
    if let (Some(n), Some(c), Some(e), Some(p)) =
        (index("n_particles"), index("coordination_number"), index("external_surface"), index("primary_surface"))
    {
        let number = |r: &Vec<String>, k: usize| r.get(k).and_then(|v| v.parse::<f64>().ok());
        let points: Vec<(f64, f64)> = agg_rows
            .iter()
            .filter(|r| number(r, n).is_some_and(|n| n >= MIN_DRAWN as f64))
            .filter_map(|r| Some((number(r, c)?, number(r, e)? / number(r, p)?)))
            .filter(|(_, s)| s.is_finite())
            .collect();
        if !points.is_empty() {
            let x: Vec<f64> = points.iter().map(|q| q.0).collect();
            let y: Vec<f64> = points.iter().map(|q| q.1).collect();
            scatter_with_fit(
                &plots,
                "aggregates_external_vs_coordination",
                ScatterLabels {
                    title: "Final aggregates (n >= 3): external surface against C",
                    x: "coordination number C",
                    y: "S = external / primary surface",
                    data: "aggregates, all sweep points",
                },
                &x,
                &y,
                None,
            )?;
        }
    }
    // The trend of S with C and D_f over the final aggregates (one row each), with binned means
    // and their intervals: trend.json, and the points of the two structure plots.
    let args = FitArgs {
        aggregates: agg_path,
        output: None,
        plot: None,
        primary_radius: None,
        dim: 2,
        min_particles: 1,
        final_only: false,
    };
    // One read of the table for both the trend and the fit.
    let ((trend_rows, counts), fit_input) = read_trend_and_fit(&args.aggregates, TrendRows::OnePerAggregate, &args)?;
    let columns = TrendColumns::of(&trend_rows);
    let trend = RunTrend::from_columns(&columns, counts);
    let json = serde_json::to_string_pretty(&trend).expect("the trend serializes");
    write_atomically(&sweep.out.join("trend.json"), format!("{json}\n").as_bytes())?;
    let c_data = format!("final aggregates >= {} particles", trend.min_particles);
    let d_data = format!("final aggregates with a D_f (>= {} particles)", trend.min_particles_fractal_dimension);
    let structure = structure_plots(&columns, &trend, [&c_data, &d_data]);
    let fit = match fit_input.and_then(|input| fit_input_report(&args, input)) {
        Ok((report, observations, best)) => {
            let json = serde_json::to_string_pretty(&report).expect("the fit serializes");
            write_atomically(&sweep.out.join("fit.json"), format!("{json}\n").as_bytes())?;
            plot_fit_vs_data(&plots, &observations, &best)?;
            plot_against_structure(&plots, &structure, Some((&observations, &best)))?;
            format!("fit.json (best form {}, {} aggregates)", report.best_model, report.rows.used)
        }
        Err(e) => {
            plot_against_structure(&plots, &structure, None)?;
            format!("not written: {e}")
        }
    };
    Ok((Combined { fit, trend: trend.statement }, table))
}

