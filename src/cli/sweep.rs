//! `flocdem sweep SWEEP.toml [--jobs N] [--out DIR]`: a grid of scenes run in parallel.
//!
//! ```toml
//! scene = "../scenes/flocculation.toml"  # base scene, relative to this file
//! # out = "out/my_sweep"                 # default out/<sweep file stem>
//! [grid]                                 # any scene keys as dotted paths, each a list of values
//! "chemistry.pH" = [2.5, 3.0, 4.0]
//! "chemistry.ionic_strength_mol_per_l" = [0.01, 0.1]
//! "species[0].volume_fraction" = [0.15, 0.25]
//! ```
//! Points are the Cartesian product of the lists (keys in sorted order, the last varying
//! fastest), numbered from 0; point k runs into `OUT/pKKK/` (its scene as `point.toml`, then
//! every output of `flocdem run`). Every point is checked before any runs: a key that is not a
//! scene key or a value a scene refuses exits 2 naming the key, and so does a grid of more than
//! [`MAX_SWEEP_POINTS`] points.
//!
//! **Resumable:** a point whose folder holds the same `point.toml` and a `summary.json` saying
//! `finished` is not run again. **Deterministic:** each point is its own scene with its own
//! seed, and the combined files are written in point order after every point is done, so the
//! results do not depend on `--jobs` or on which points were resumed.
//!
//! Combined outputs in OUT: `sweep.csv` (one row per point: the swept values, then final metrics
//! from its `summary.json`), `final_aggregates.csv` (every point's aggregates at its last
//! analysis time, with the point and swept values first), `fit.json` over those aggregates when
//! there are enough, and `plots/` (external surface against coordination number and fractal
//! dimension, per aggregate and per point).
//!
//! Length: over 500 lines because one command's whole flow lives here (the grid and its limits,
//! points run in parallel and resumed, the combined CSV and plots); the grid and the point runner
//! are the parts to split out when sweeps gain Slurm arrays.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use crate::simulation::fit::{FitArgs, fit_report, plot_fit};
use crate::simulation::run_scene;
use crate::error::{Error, Result};
use crate::files::{write_atomically, write_atomically_with};
use crate::files::{MAX_TEXT_INPUT_BYTES, read_bounded_text};
use crate::plots::report_page::{PointsTable, ReportPage};
use crate::plots::study::{ScatterLabels, scatter_with_fit};
use crate::scene::Scene;

/// Most points a sweep may have: a point is a whole run with its own folder of outputs, and every
/// point's scene is resolved before any runs. A larger grid is refused before any file is written.
pub const MAX_SWEEP_POINTS: usize = 10_000;

/// Arguments of `flocdem sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// Sweep file (TOML): `scene = "BASE.toml"` and a `[grid]` of dotted scene keys.
    pub sweep: PathBuf,
    /// Points run at once [default: the number of cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output folder [default: the file's `out`, else out/<sweep file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// One key of the grid: its dotted path and the values it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct GridKey {
    pub path: String,
    pub values: Vec<toml::Value>,
}

/// One point of the grid: its index, the value of each grid key, and its scene text.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub index: usize,
    pub values: Vec<toml::Value>,
    pub scene_text: String,
}

/// A parsed sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub base_file: PathBuf,
    pub out: PathBuf,
    pub keys: Vec<GridKey>,
    pub points: Vec<SweepPoint>,
}

/// One step of a dotted key path: a table key, optionally indexing an array (`species[0]`).
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    name: String,
    index: Option<usize>,
}

fn parse_path(path: &str) -> std::result::Result<Vec<Segment>, String> {
    let allowed = "allowed: dotted scene keys such as chemistry.pH or species[0].volume_fraction";
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((name, rest)) => {
                let digits = rest.strip_suffix(']').ok_or_else(|| format!("`{part}` has no closing ]; {allowed}"))?;
                let index = digits.parse::<usize>().map_err(|_| format!("`[{digits}]` is not an index; {allowed}"))?;
                (name, Some(index))
            }
            None => (part, None),
        };
        if name.is_empty() {
            return Err(format!("empty key in the path; {allowed}"));
        }
        segments.push(Segment { name: name.to_string(), index });
    }
    Ok(segments)
}

/// Sets `path` in `table` to `value`, creating tables on the way; arrays must exist (an index
/// beyond the base scene's array is an error).
fn set_path(table: &mut toml::Table, segments: &[Segment], value: toml::Value) -> std::result::Result<(), String> {
    let (first, rest) = segments.split_first().expect("non-empty path");
    if rest.is_empty() && first.index.is_none() {
        table.insert(first.name.clone(), value);
        return Ok(());
    }
    let entry = table.entry(first.name.clone()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let target = match first.index {
        Some(i) => {
            let array = entry.as_array_mut().ok_or_else(|| format!("`{}` is not a list in the base scene", first.name))?;
            let len = array.len();
            let item = array
                .get_mut(i)
                .ok_or_else(|| format!("`{}[{i}]`: the base scene has {len} entries (indices 0 to {})", first.name, len.max(1) - 1))?;
            if rest.is_empty() {
                *item = value;
                return Ok(());
            }
            item
        }
        None => entry,
    };
    let next = target.as_table_mut().ok_or_else(|| format!("`{}` is not a table in the base scene", first.name))?;
    set_path(next, rest, value)
}

/// Reads and checks a sweep file: every point's scene parses and resolves.
pub fn load_sweep(path: &Path, out_override: Option<&Path>) -> Result<Sweep> {
    let text = read_bounded_text(path, MAX_TEXT_INPUT_BYTES, "give a sweep file (TOML)")?;
    parse_sweep(&text, path, out_override)
}

/// [`load_sweep`] on the text of a sweep file; `path` names it in messages, and the base scene
/// is read relative to its folder.
pub fn parse_sweep(text: &str, path: &Path, out_override: Option<&Path>) -> Result<Sweep> {
    let table: toml::Table = toml::from_str(&text).map_err(|e| Error::input(path, e.message().trim().replace('\n', " ")))?;
    for key in table.keys() {
        if !["scene", "out", "grid"].contains(&key.as_str()) {
            return Err(Error::input(path, format!("unknown key `{key}`; allowed: scene, out, grid")));
        }
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let base_name = table
        .get("scene")
        .and_then(|v| v.as_str())
        .ok_or_else(|| Error::input(path, "scene: required, the base scene file (a path relative to this file)"))?;
    if base_name.trim().is_empty() {
        return Err(Error::input(path, "scene: is empty; give the base scene file (a path relative to this file)"));
    }
    let base_file = dir.join(base_name);
    let base_text = read_bounded_text(&base_file, MAX_TEXT_INPUT_BYTES, "give the base scene file (TOML) as `scene`")?;
    // The base must be a valid scene on its own.
    Scene::parse(&base_text, &base_file)?;
    let base: toml::Table = toml::from_str(&base_text).map_err(|e| Error::input(&base_file, e.message().trim()))?;
    // The file's `out` is confined to the working folder (checked also under `--out DIR`, which
    // places a sweep anywhere and replaces it).
    if let Some(v) = table.get("out") {
        let text = v.as_str().ok_or_else(|| Error::input(path, "out: must be a folder path (a string)"))?;
        let confined = !text.is_empty()
            && !text.chars().any(char::is_control)
            && Path::new(text).components().all(|c| matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir));
        if !confined {
            return Err(Error::input(
                path,
                format!("out: is {text:?}, allowed: a relative folder path below the working folder, without `..` (use --out DIR to write elsewhere)"),
            ));
        }
    }
    let out = match (out_override, table.get("out")) {
        (Some(o), _) => o.to_path_buf(),
        (None, Some(v)) => PathBuf::from(v.as_str().expect("checked above")),
        (None, None) => PathBuf::from("out").join(path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into())),
    };
    let grid = table
        .get("grid")
        .and_then(|g| g.as_table())
        .ok_or_else(|| Error::input(path, "grid: required, a table of dotted scene keys, each a list of values"))?;
    // The point count, checked before any value is tried or any point built: every list counts
    // at least 1 here (an empty or non-list value is refused below).
    let lengths: Vec<usize> = grid.values().map(|v| v.as_array().map_or(1, |a| a.len().max(1))).collect();
    let count = lengths.iter().try_fold(1usize, |acc, &n| acc.checked_mul(n));
    if count.is_none_or(|n| n > MAX_SWEEP_POINTS) {
        let product = lengths.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" x ");
        let points = count.map_or(format!("more than {}", usize::MAX), |n| n.to_string());
        return Err(Error::input(
            path,
            format!("grid: {product} = {points} points, allowed at most {MAX_SWEEP_POINTS}; split the sweep into several files"),
        ));
    }
    let mut keys = Vec::new();
    for (key, values) in grid {
        let values = values
            .as_array()
            .filter(|a| !a.is_empty())
            .ok_or_else(|| Error::input(path, format!("grid.\"{key}\": must be a non-empty list of values")))?;
        let segments = parse_path(key).map_err(|e| Error::input(path, format!("grid.\"{key}\": {e}")))?;
        // Each value alone on the base: names the key and value that a scene refuses.
        for v in values {
            let mut scene = base.clone();
            set_path(&mut scene, &segments, v.clone()).map_err(|e| Error::input(path, format!("grid.\"{key}\": {e}")))?;
            check_scene(&scene, &base_file).map_err(|e| Error::input(path, format!("grid.\"{key}\" = {v}: {e}")))?;
        }
        keys.push(GridKey { path: key.clone(), values: values.clone() });
    }
    if keys.is_empty() {
        return Err(Error::input(path, "grid: give at least one key"));
    }
    let total: usize = keys.iter().map(|k| k.values.len()).product();
    let mut points = Vec::with_capacity(total);
    for index in 0..total {
        // Mixed radix, the last key fastest.
        let mut rest = index;
        let mut values = vec![toml::Value::Boolean(false); keys.len()];
        for (k, key) in keys.iter().enumerate().rev() {
            values[k] = key.values[rest % key.values.len()].clone();
            rest /= key.values.len();
        }
        let mut scene = base.clone();
        for (key, v) in keys.iter().zip(&values) {
            set_path(&mut scene, &parse_path(&key.path).expect("checked"), v.clone()).expect("checked");
        }
        let described = describe(&keys, &values);
        check_scene(&scene, &base_file).map_err(|e| Error::input(path, format!("point {index} ({described}): {e}")))?;
        let scene_text = toml::to_string_pretty(&scene).expect("a TOML table serializes");
        points.push(SweepPoint { index, values, scene_text });
    }
    Ok(Sweep { base_file, out, keys, points })
}

/// Parses and resolves a scene table; the message is the scene's own (key and allowed values).
fn check_scene(scene: &toml::Table, base_file: &Path) -> std::result::Result<(), String> {
    let text = toml::to_string(scene).map_err(|e| e.to_string())?;
    let parsed: Scene = toml::from_str(&text).map_err(|e| e.message().trim().replace('\n', " "))?;
    let mut parsed = parsed;
    if parsed.run.duration.is_none() && parsed.run.steps.is_none() {
        parsed.run.steps = Some(1);
    }
    parsed.resolve(base_file).map(|_| ()).map_err(|e| {
        let m = e.to_string();
        let prefix = format!("{}: ", base_file.display());
        m.strip_prefix(&prefix).map(str::to_string).unwrap_or(m)
    })
}

/// `chemistry.pH=3, species[0].volume_fraction=0.2`
fn describe(keys: &[GridKey], values: &[toml::Value]) -> String {
    keys.iter().zip(values).map(|(k, v)| format!("{}={}", k.path, v)).collect::<Vec<_>>().join(", ")
}

/// The folder of point `index`.
pub fn point_dir(out: &Path, index: usize) -> PathBuf {
    out.join(format!("p{index:03}"))
}

/// A file of a point's folder, read with the bound of the sweep's own inputs; `None` when the
/// point has not written it (yet). Both files read from there are a few kB as the sweep writes
/// them: `point.toml` is a scene (the base scene with the point's values; scenes are held to
/// [`MAX_TEXT_INPUT_BYTES`]) and `summary.json` one run's record (a few hundred bytes per species
/// pair). Anything else there (a device, a folder, a huge file) is refused naming the file.
fn read_point_file(dir: &Path, name: &str, expected: &str) -> Result<Option<String>> {
    let path = dir.join(name);
    if std::fs::symlink_metadata(&path).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound) {
        return Ok(None);
    }
    read_bounded_text(&path, MAX_TEXT_INPUT_BYTES, expected).map(Some)
}

/// A point's `summary.json`, parsed (`None`: not written, or not JSON: a run killed while
/// writing it never leaves half a file, so this is a folder the sweep did not finish).
fn read_point_summary(dir: &Path) -> Result<Option<serde_json::Value>> {
    let text = read_point_file(dir, "summary.json", "expected the summary.json of the point's run: remove the point's folder to run the point again")?;
    Ok(text.and_then(|t| serde_json::from_str(&t).ok()))
}

/// Whether the point's folder holds this very scene, finished.
fn already_finished(dir: &Path, scene_text: &str) -> Result<bool> {
    let same_scene = read_point_file(dir, "point.toml", "expected the point.toml the sweep wrote: remove the point's folder to run the point again")?
        .is_some_and(|t| t == scene_text);
    Ok(same_scene && read_point_summary(dir)?.is_some_and(|v| v["status"] == "finished"))
}

/// How a sweep went.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    pub out: PathBuf,
    pub points: usize,
    pub ran: usize,
    pub resumed: usize,
    pub failed: Vec<usize>,
    pub fit: String,
}

/// Runs every point not already finished, `jobs` at a time, then writes the combined outputs.
pub fn run_sweep(sweep: &Sweep, jobs: usize, quiet: bool) -> Result<SweepOutcome> {
    std::fs::create_dir_all(&sweep.out).map_err(|e| Error::io(&sweep.out, e))?;
    let mut todo: Vec<&SweepPoint> = Vec::new();
    for p in &sweep.points {
        if !already_finished(&point_dir(&sweep.out, p.index), &p.scene_text)? {
            todo.push(p);
        }
    }
    let resumed = sweep.points.len() - todo.len();
    if !quiet && resumed > 0 {
        eprintln!("sweep: {resumed} of {} points already finished, skipped", sweep.points.len());
    }
    let next = AtomicUsize::new(0);
    let failures: Mutex<Vec<(usize, String)>> = Mutex::new(Vec::new());
    let done = AtomicUsize::new(0);
    let started = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len()).max(1) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(point) = todo.get(k) else { break };
                    let dir = point_dir(&sweep.out, point.index);
                    let result = std::fs::create_dir_all(&dir)
                        .map_err(|e| Error::io(&dir, e))
                        .and_then(|_| write_atomically(&dir.join("point.toml"), point.scene_text.as_bytes()))
                        .and_then(|_| Scene::parse(&point.scene_text, &sweep.base_file))
                        .and_then(|scene| run_scene(&scene, &sweep.base_file, &dir, true));
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    let described = describe(&sweep.keys, &point.values);
                    match result {
                        Ok(summary) => {
                            if !quiet {
                                eprintln!(
                                    "sweep: point {} ({described}) finished [{n}/{}], {:.0} s: aggregates {} -> {}; elapsed {:.0} s",
                                    point.index,
                                    todo.len(),
                                    summary.wall_time_s,
                                    summary.n_aggregates_initial.unwrap_or(0),
                                    summary.final_metrics.as_ref().map_or(0, |m| m.n_aggregates),
                                    started.elapsed().as_secs_f64()
                                );
                            }
                        }
                        Err(e) => {
                            if !quiet {
                                eprintln!("sweep: point {} ({described}) failed: {e}", point.index);
                            }
                            failures.lock().expect("no panics hold the lock").push((point.index, e.to_string()));
                        }
                    }
                }
            });
        }
    });
    let mut failed: Vec<usize> = failures.into_inner().expect("threads joined").into_iter().map(|f| f.0).collect();
    failed.sort_unstable();
    let fit = write_combined(sweep)?;
    Ok(SweepOutcome { out: sweep.out.clone(), points: sweep.points.len(), ran: todo.len(), resumed, failed, fit })
}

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

/// Writes `sweep.csv`, `final_aggregates.csv`, `fit.json`, `plots/` and `report.html`; returns
/// what became of the fit.
fn write_combined(sweep: &Sweep) -> Result<String> {
    let (fit, points) = write_tables_and_plots(sweep)?;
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
            ("fit".into(), fit.clone()),
        ],
        details: Vec::new(),
        points: Some(points),
        plots,
        aggregates: Vec::new(),
    };
    page.write(&sweep.out.join("report.html"))?;
    Ok(fit)
}

/// Writes `sweep.csv`, `final_aggregates.csv`, `fit.json` and `plots/`; returns what became of
/// the fit and the table of points.
fn write_tables_and_plots(sweep: &Sweep) -> Result<(String, PointsTable)> {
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
        return Ok(("not written: no point has an aggregates.csv".into(), table));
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
    let args = FitArgs {
        aggregates: agg_path,
        output: None,
        plot: None,
        primary_radius: None,
        dim: 2,
        min_particles: 1,
        final_only: false,
    };
    match fit_report(&args) {
        Ok((report, observations, best)) => {
            let json = serde_json::to_string_pretty(&report).expect("the fit serializes");
            write_atomically(&sweep.out.join("fit.json"), format!("{json}\n").as_bytes())?;
            plot_fit(&plots, &observations, &best)?;
            Ok((format!("fit.json (best form {}, {} aggregates)", report.best_model, report.rows.used), table))
        }
        Err(e) => Ok((format!("not written: {e}"), table)),
    }
}

/// `flocdem sweep`.
pub fn run(args: &SweepArgs) -> Result<SweepOutcome> {
    let jobs = match args.jobs {
        Some(0) => return Err(Error::Input("--jobs 0: allowed 1 or more".into())),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let sweep = load_sweep(&args.sweep, args.out.as_deref())?;
    if !args.quiet {
        eprintln!("sweep: {} points into {}, {jobs} at a time", sweep.points.len(), sweep.out.display());
    }
    let outcome = run_sweep(&sweep, jobs, args.quiet)?;
    if !args.quiet {
        crate::simulation::progress::print_summary_table(&[
            ("points", outcome.points.to_string()),
            ("run now", outcome.ran.to_string()),
            ("resumed (already finished)", outcome.resumed.to_string()),
            ("failed", if outcome.failed.is_empty() { "none".into() } else { format!("{:?}", outcome.failed) }),
            ("combined table", outcome.out.join("sweep.csv").display().to_string()),
            ("fit", outcome.fit.clone()),
        ]);
    }
    if !outcome.failed.is_empty() {
        return Err(Error::Runtime(format!("sweep: points {:?} failed (see their summary.json)", outcome.failed)));
    }
    Ok(outcome)
}
