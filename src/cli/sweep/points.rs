//! A sweep's points on disk: whether a point's folder holds its scene finished, and running
//! points, one ([`run_point`]) or all not yet finished, `jobs` at a time ([`run_sweep`]).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use super::combined::{Combined, write_combined};
use super::grid::{Sweep, SweepPoint, describe, point_dir};
use crate::error::{Error, Result};
use crate::files::write_atomically;
use crate::files::{MAX_TEXT_INPUT_BYTES, read_bounded_text};
use crate::scene::Scene;
use crate::simulation::{RunSummary, run_scene};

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
pub(super) fn read_point_summary(dir: &Path) -> Result<Option<serde_json::Value>> {
    let text = read_point_file(dir, "summary.json", "expected the summary.json of the point's run: remove the point's folder to run the point again")?;
    Ok(text.and_then(|t| serde_json::from_str(&t).ok()))
}

/// What a point's folder holds.
#[derive(Debug, Clone, PartialEq)]
pub enum PointState {
    /// This very scene, finished.
    Finished,
    /// This scene, ended otherwise: the `status` of its summary.json (`failed`, `interrupted`).
    Ended(String),
    /// A `point.toml` of another scene (the sweep file changed since).
    OtherScene,
    /// No run of this scene that got to its summary.json.
    NotRun,
}

/// The state of point `scene_text` in folder `dir`.
pub fn point_state(dir: &Path, scene_text: &str) -> Result<PointState> {
    let Some(text) = read_point_file(dir, "point.toml", "expected the point.toml the sweep wrote: remove the point's folder to run the point again")? else {
        return Ok(PointState::NotRun);
    };
    if text != scene_text {
        return Ok(PointState::OtherScene);
    }
    Ok(match read_point_summary(dir)?.as_ref().and_then(|v| v["status"].as_str()) {
        Some("finished") => PointState::Finished,
        Some(status) => PointState::Ended(status.to_string()),
        None => PointState::NotRun,
    })
}

/// Whether the point's folder holds this very scene, finished.
pub fn already_finished(dir: &Path, scene_text: &str) -> Result<bool> {
    Ok(point_state(dir, scene_text)? == PointState::Finished)
}

/// Runs one point into its folder (`point.toml` first, then every output of `flocdem run`),
/// whether or not it ran before.
pub fn run_point(out: &Path, base_file: &Path, point: &SweepPoint) -> Result<RunSummary> {
    let dir = point_dir(out, point.index);
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    write_atomically(&dir.join("point.toml"), point.scene_text.as_bytes())?;
    let scene = Scene::parse(&point.scene_text, base_file)?;
    run_scene(&scene, base_file, &dir, true)
}

/// `12 s: aggregates 40 -> 7`: what a point's run took and gave, for progress lines.
pub fn finished_line(summary: &RunSummary) -> String {
    format!(
        "{:.0} s: aggregates {} -> {}",
        summary.wall_time_s,
        summary.n_aggregates_initial.unwrap_or(0),
        summary.final_metrics.as_ref().map_or(0, |m| m.n_aggregates)
    )
}

/// How a sweep went.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    pub out: PathBuf,
    pub points: usize,
    pub ran: usize,
    pub resumed: usize,
    pub failed: Vec<usize>,
    /// What became of the fit and the trend of the combined outputs.
    pub combined: Combined,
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
                    let result = run_point(&sweep.out, &sweep.base_file, point);
                    let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                    let described = describe(&sweep.keys, &point.values);
                    match result {
                        Ok(summary) => {
                            if !quiet {
                                eprintln!(
                                    "sweep: point {} ({described}) finished [{n}/{}], {}; elapsed {:.0} s",
                                    point.index,
                                    todo.len(),
                                    finished_line(&summary),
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
    let combined = write_combined(sweep)?;
    Ok(SweepOutcome { out: sweep.out.clone(), points: sweep.points.len(), ran: todo.len(), resumed, failed, combined })
}

