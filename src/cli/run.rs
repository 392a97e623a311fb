//! `flocdem run SCENE [--out DIR] [--seed N] [--steps N | --duration S]`: simulate a scene;
//! `flocdem run --resume DIR`: continue an interrupted run from DIR/checkpoint.bin.
//!
//! The run folder says how far it got: summary.json has `status` "running" from the start, and
//! "finished", "failed" or "interrupted" at the end (a run killed outright stays "running").
//! Every file is written whole (temporary name, then rename) except timeseries.csv, which is
//! flushed record by record. A checkpoint is written every `[output] checkpoint_interval` and on
//! SIGINT/SIGTERM; after a finished run it is removed.

use crate::engine::{Checkpoint, World};
use crate::error::{Error, Result};
use crate::io::atomic::write_atomically;
use crate::io::snapshot_csv;
use crate::io::timeseries::StreamedCsv;
use crate::scene::Scene;
use crate::snapshot::Snapshot;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Name of the checkpoint file in a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// Arguments of `flocdem run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML, SI units); with --resume, the folder of the run to continue.
    pub scene: PathBuf,
    /// Continue the interrupted run in the folder given as SCENE from its checkpoint (other
    /// overrides are not allowed: the run goes on as it was resolved).
    #[arg(long, conflicts_with_all = ["out", "seed", "steps", "duration"])]
    pub resume: bool,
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
    if args.resume {
        return resume(&args.scene, args.quiet);
    }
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

/// The flag SIGINT and SIGTERM set, registered once per process. A second signal while the
/// flag is set ends the process at once (exit code 130 for SIGINT, 143 for SIGTERM).
fn interrupt_flag() -> &'static Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        for (signal, code) in [(signal_hook::consts::SIGINT, 130), (signal_hook::consts::SIGTERM, 143)] {
            // Registration fails only for forbidden signals; a run without handlers still runs.
            let _ = signal_hook::flag::register_conditional_shutdown(signal, code, Arc::clone(&flag));
            let _ = signal_hook::flag::register(signal, Arc::clone(&flag));
        }
        flag
    })
}

/// Runs a parsed (unresolved) scene into `out`. `scene_file` names the scene in messages.
pub fn run_scene(scene: &Scene, scene_file: &Path, out: &Path, quiet: bool) -> Result<RunSummary> {
    let scene = scene.resolve(scene_file)?;
    let world = World::new(&scene, scene_file)?;
    let particles_dir = out.join("particles");
    std::fs::create_dir_all(&particles_dir).map_err(|e| Error::io(&particles_dir, e))?;
    // A summary or checkpoint from an earlier run in this folder would make this run look
    // complete or resumable.
    for name in ["summary.json", CHECKPOINT_FILE] {
        let path = out.join(name);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
        }
    }
    write_atomically(&out.join("scene.resolved.toml"), scene.to_toml().as_bytes())?;
    let timeseries = StreamedCsv::create(&out.join("timeseries.csv"), &TIMESERIES_HEADER)?;
    drive(&scene, world, out, timeseries, 0, quiet)
}

/// Continues the run in `dir` from its checkpoint.
pub fn resume(dir: &Path, quiet: bool) -> Result<RunSummary> {
    let checkpoint_path = dir.join(CHECKPOINT_FILE);
    if !checkpoint_path.is_file() {
        return Err(Error::input(dir, format!("--resume: no {CHECKPOINT_FILE} in this folder: nothing to resume")));
    }
    let checkpoint = Checkpoint::read(&checkpoint_path)?;
    let scene = Scene::parse(&checkpoint.scene_toml, &checkpoint_path)?.resolve(&checkpoint_path)?;
    if scene.to_toml() != checkpoint.scene_toml {
        return Err(Error::Runtime(format!(
            "{}: the resolved scene does not resolve to itself; cannot resume exactly",
            checkpoint_path.display()
        )));
    }
    let world = World::restore(&scene, &checkpoint.world, &checkpoint_path)?;
    let snapshots = checkpoint.snapshots as usize;
    // Snapshots written after the checkpoint are written again.
    let particles_dir = dir.join("particles");
    for entry in std::fs::read_dir(&particles_dir).map_err(|e| Error::io(&particles_dir, e))? {
        let path = entry.map_err(|e| Error::io(&particles_dir, e))?.path();
        let index = path.file_stem().and_then(|s| s.to_str()).and_then(|s| s.parse::<usize>().ok());
        if index.is_some_and(|k| k >= snapshots) {
            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
        }
    }
    let timeseries = StreamedCsv::resume(&dir.join("timeseries.csv"), &TIMESERIES_HEADER, snapshots)?;
    drive(&scene, world, dir, timeseries, snapshots, quiet)
}

/// Steps `world` to the end of the resolved `scene`, writing outputs, checkpoints and the
/// summary into `out`; `snapshots` were already written (resumed runs).
fn drive(
    scene: &Scene,
    mut world: World,
    out: &Path,
    mut timeseries: StreamedCsv,
    mut snapshots: usize,
    quiet: bool,
) -> Result<RunSummary> {
    let start = Instant::now();
    let first_step = world.step_count();
    let particles_dir = out.join("particles");
    let summary_path = out.join("summary.json");
    let checkpoint_path = out.join(CHECKPOINT_FILE);
    let steps = scene.run.steps.expect("resolved");
    let every = scene.run.output_every();
    let checkpoint_every = scene.output.checkpoint_every();
    let scene_toml = scene.to_toml();
    let interrupted = interrupt_flag();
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
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    write_atomically(&summary_path, json.as_bytes())?;
    let mut write_outputs = |world: &World, snapshots: &mut usize| -> Result<()> {
        let snapshot = world.snapshot();
        snapshot_csv::write(&particles_dir.join(format!("{:06}.csv", *snapshots)), &snapshot)?;
        timeseries.append(&timeseries_record(&snapshot, world))?;
        *snapshots += 1;
        Ok(())
    };
    let checkpoint = |world: &World, snapshots: usize| -> Result<()> {
        Checkpoint { scene_toml: scene_toml.clone(), snapshots: snapshots as u64, world: world.capture() }
            .write(&checkpoint_path)
    };
    let mut result = if first_step == 0 { write_outputs(&world, &mut snapshots) } else { Ok(()) };
    let mut stopped_by_signal = false;
    let mut last_report = Instant::now();
    while result.is_ok() && world.step_count() < steps {
        if interrupted.load(Ordering::Relaxed) {
            // Not on the rebuild schedule: the resumed run continues from this exact state but
            // with Rapier's warm-start caches rebuilt (see engine::checkpoint).
            result = checkpoint(&world, snapshots);
            stopped_by_signal = true;
            break;
        }
        result = world.step();
        if result.is_ok() && (world.step_count() % every == 0 || world.step_count() == steps) {
            result = write_outputs(&world, &mut snapshots);
        }
        if result.is_ok() && world.step_count() % checkpoint_every == 0 && world.step_count() < steps {
            result = checkpoint(&world, snapshots);
            world.rebuild_physics();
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
    drop(timeseries);
    let wall = start.elapsed().as_secs_f64();
    summary.t_end_s = world.time();
    summary.snapshots = snapshots;
    summary.wall_time_s = wall;
    let stepped = world.step_count() - first_step;
    summary.us_per_particle_step = 1e6 * wall / (stepped.max(1) as f64 * world.len().max(1) as f64);
    if result.is_ok() && stopped_by_signal {
        result = Err(Error::Runtime(format!(
            "interrupted at step {} of {steps}; checkpoint written: continue with `flocdem run --resume {}`",
            world.step_count(),
            out.display()
        )));
        summary.status = "interrupted".into();
    } else {
        summary.status = if result.is_ok() { "finished".into() } else { "failed".into() };
    }
    summary.error = result.as_ref().err().map(|e| e.to_string());
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    write_atomically(&summary_path, json.as_bytes())?;
    if result.is_ok() && checkpoint_path.exists() {
        std::fs::remove_file(&checkpoint_path).map_err(|e| Error::io(&checkpoint_path, e))?;
    }
    result.map(|_| summary)
}
