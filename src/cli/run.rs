//! `flocdem run SCENE [--out DIR] [--seed N] [--steps N | --duration S]`: simulate a scene.

use crate::engine::World;
use crate::error::{Error, Result};
use crate::io::atomic::write_atomically;
use crate::io::snapshot_csv;
use crate::io::timeseries::StreamedCsv;
use crate::scene::Scene;
use crate::snapshot::Snapshot;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `flocdem run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML, SI units).
    pub scene: PathBuf,
    /// Output folder (default: out/<scene name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the random streams (overrides run.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Number of steps (overrides run.steps and run.duration).
    #[arg(long, conflicts_with = "duration")]
    pub steps: Option<u64>,
    /// Physical time to simulate, s (overrides run.duration and run.steps).
    #[arg(long)]
    pub duration: Option<f64>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Columns of `timeseries.csv`.
pub const TIMESERIES_HEADER: [&str; 6] = ["t_s", "step", "n_contacts", "mean_coordination", "msd_m2", "max_overlap_m"];

/// What a finished run reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunSummary {
    pub status: String,
    pub scene: String,
    pub n_particles: usize,
    pub planar: bool,
    pub dt_s: f64,
    pub steps: u64,
    pub t_end_s: f64,
    pub snapshots: usize,
    pub wall_time_s: f64,
    pub us_per_particle_step: f64,
    pub force_models: Vec<String>,
    pub error: Option<String>,
}

/// Applies the command-line overrides to a parsed scene.
pub fn apply_overrides(scene: &mut Scene, args: &RunArgs) {
    if let Some(seed) = args.seed {
        scene.run.seed = Some(seed);
    }
    if let Some(steps) = args.steps {
        scene.run.steps = Some(steps);
        scene.run.duration = None;
        scene.run.output_interval = None;
    }
    if let Some(duration) = args.duration {
        scene.run.duration = Some(duration);
        scene.run.steps = None;
        scene.run.output_interval = None;
    }
}

pub fn run(args: RunArgs) -> Result<RunSummary> {
    let mut scene = Scene::load(&args.scene)?;
    apply_overrides(&mut scene, &args);
    let out = args.out.clone().unwrap_or_else(|| scene.default_output_dir(&args.scene));
    run_scene(&scene, &args.scene, &out, args.quiet)
}

/// One mean-square-displacement and overlap record of a snapshot.
fn timeseries_record(snapshot: &Snapshot, world: &World) -> [f64; 6] {
    let n = snapshot.particles.len().max(1) as f64;
    let msd = world.displacements().iter().map(|d| d.norm_squared()).sum::<f64>() / n;
    let max_overlap = snapshot.contacts.iter().map(|c| (-c.gap).max(0.0)).fold(0.0, f64::max);
    [
        snapshot.time,
        snapshot.step as f64,
        snapshot.contacts.len() as f64,
        2.0 * snapshot.contacts.len() as f64 / n,
        msd,
        max_overlap,
    ]
}

/// Runs a parsed (unresolved) scene into `out`. `scene_file` names the scene in messages.
pub fn run_scene(scene: &Scene, scene_file: &Path, out: &Path, quiet: bool) -> Result<RunSummary> {
    let written = scene;
    let scene = written.resolve(scene_file)?;
    let particles_dir = out.join("particles");
    std::fs::create_dir_all(&particles_dir).map_err(|e| Error::io(&particles_dir, e))?;
    // A summary from an earlier run in this folder would make a half-finished run look complete.
    let summary_path = out.join("summary.json");
    if summary_path.exists() {
        std::fs::remove_file(&summary_path).map_err(|e| Error::io(&summary_path, e))?;
    }
    write_atomically(&out.join("scene.resolved.toml"), written.resolved_text(&scene, scene_file)?.as_bytes())?;

    let start = Instant::now();
    let mut world = World::new(&scene, scene_file)?;
    let steps = scene.run.steps.expect("resolved");
    let every = scene.run.output_every();
    let mut timeseries = StreamedCsv::create(&out.join("timeseries.csv"), &TIMESERIES_HEADER)?;
    let mut snapshots = 0usize;
    let mut write_outputs = |world: &World| -> Result<()> {
        let snapshot = world.snapshot();
        snapshot_csv::write(&particles_dir.join(format!("{:06}.csv", snapshots)), &snapshot)?;
        timeseries.append(&timeseries_record(&snapshot, world))?;
        snapshots += 1;
        Ok(())
    };
    let mut summary = RunSummary {
        status: "running".into(),
        scene: scene.name.clone().unwrap_or_default(),
        n_particles: world.len(),
        planar: scene.is_planar(),
        dt_s: world.dt(),
        steps,
        t_end_s: 0.0,
        snapshots: 0,
        wall_time_s: 0.0,
        us_per_particle_step: 0.0,
        force_models: world.model_names().iter().map(|s| s.to_string()).collect(),
        error: None,
    };
    let mut result = write_outputs(&world);
    let mut last_report = Instant::now();
    while result.is_ok() && world.step_count() < steps {
        result = world.step();
        if result.is_ok() && (world.step_count() % every == 0 || world.step_count() == steps) {
            result = write_outputs(&world);
        }
        if !quiet && last_report.elapsed().as_secs_f64() > 5.0 {
            last_report = Instant::now();
            eprintln!(
                "step {}/{} t = {:.4e} s ({:.0} %)",
                world.step_count(),
                steps,
                world.time(),
                100.0 * world.step_count() as f64 / steps as f64
            );
        }
    }
    drop(write_outputs);
    let wall = start.elapsed().as_secs_f64();
    summary.t_end_s = world.time();
    summary.snapshots = snapshots;
    summary.wall_time_s = wall;
    summary.us_per_particle_step = 1e6 * wall / (world.step_count().max(1) as f64 * world.len().max(1) as f64);
    summary.status = if result.is_ok() { "finished".into() } else { "failed".into() };
    summary.error = result.as_ref().err().map(|e| e.to_string());
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    write_atomically(&summary_path, json.as_bytes())?;
    result.map(|_| summary)
}
