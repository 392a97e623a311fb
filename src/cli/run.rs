//! `flocdem run SCENE [--out DIR] [--seed N] [--steps N | --duration S]`: simulate a scene;
//! `flocdem run --resume DIR`: continue an interrupted run from DIR/checkpoint.bin. The run itself
//! is [`crate::simulation`]'s; this file parses the arguments and prints the summary table.

use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::scene::interactions::surface_forces_description;
use crate::simulation::progress::print_summary_table;
use crate::simulation::{RunSummary, Simulation};
use std::path::{Path, PathBuf};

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
    /// No progress output and no summary table.
    #[arg(long, short)]
    pub quiet: bool,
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

/// The line a run prints at its start: the force models in the step and the surface forces
/// (or why none act). `chemistry_written`: the scene as written has `[chemistry]`.
pub fn start_line(simulation: &Simulation, file: &Path, chemistry_written: bool) -> Result<String> {
    let scene = simulation.scene();
    let brownian = match (scene.brownian.enabled, scene.brownian.rotational) {
        (true, true) => "drag, Brownian (translational and rotational)",
        (true, false) => "drag, Brownian (translational)",
        (false, true) => "drag, Brownian (rotational)",
        (false, false) => "drag, no Brownian motion",
    };
    let mut models = vec![brownian.to_string()];
    models.extend(simulation.force_models().iter().map(|m| m.to_string()));
    // Zeta tables are inline in a resolved scene: no file is read here.
    let (chemistry, interactions) = scene
        .surface_interactions()
        .map_err(|e| Error::input(file, format!("{}: {}", e.key, e.message)))?;
    let surface = surface_forces_description(&chemistry, interactions.as_ref(), chemistry_written);
    let mut line = format!("force models: {}; {surface}", models.join(", "));
    // One line per species pair with a barrier: what the step does with it.
    for j in simulation.encounter_judgements().iter().filter(|j| j.treatment != "no_barrier") {
        line.push_str(&format!("\nencounters {}-{}: {}", j.species_i, j.species_j, j.description));
    }
    Ok(line)
}

pub fn run(args: RunArgs) -> Result<RunSummary> {
    if args.resume {
        let simulation = Simulation::resume(&args.scene)?;
        if !args.quiet {
            eprintln!("{}", start_line(&simulation, &args.scene, true)?);
        }
        return simulation.run(args.quiet);
    }
    let mut scene = Scene::load(&args.scene)?;
    apply_overrides(&mut scene, &args);
    let out = args.out.clone().unwrap_or_else(|| scene.default_output_dir(&args.scene));
    let simulation = Simulation::create(&scene, &args.scene, &out)?;
    if !args.quiet {
        eprintln!("{}", start_line(&simulation, &args.scene, scene.chemistry.is_some())?);
    }
    let summary = simulation.run(args.quiet)?;
    if !args.quiet {
        print_summary_table(&summary.table_rows(&out));
    }
    Ok(summary)
}
