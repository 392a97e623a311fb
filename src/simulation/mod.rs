//! The run loop of the library: a [`Simulation`] owns a resolved scene's world, the schedule of
//! its outputs, analyses and checkpoints, and the rule that Rapier is rebuilt after every
//! scheduled checkpoint (on which byte-identical resume rests). `flocdem run`, the example and
//! the benches call it; the CLI only parses arguments and prints.
//!
//! The run folder says how far it got: summary.json has `status` "running" from the start, and
//! "finished", "failed" or "interrupted" at the end (a run killed outright stays "running").
//! Every file is written whole (temporary name, then rename) except the streamed CSVs, which are
//! flushed record by record. A checkpoint is written every `[output] checkpoint_interval` and on
//! SIGINT/SIGTERM; after a finished run it is removed.
//!
//! Outputs in DIR (README, "Outputs of `flocdem run`"): `timeseries.csv` (one row per output or analysis time),
//! `aggregates.csv` (one row per aggregate per analysis time), `particles/NNNNNN.{csv,vtp,vtk}`
//! (per output time, with aggregate labels and coordination numbers), `sections.csv` (3D runs
//! with `analysis.slice` or `analysis.projection`), `scene.resolved.toml`, `summary.json`,
//! `fit.json` (when the aggregates allow a fit), `container.vtp` (a closed vessel's or mesh's
//! surface) and `plots/`. Analysis runs only at analysis
//! times (`[analysis] interval`), never inside the step loop otherwise.
//!
//! Length: over 500 lines because the recorder (the streamed files and what a checkpoint keeps of
//! them) still lives beside the loop; it is the next part to move into a file of its own.

use crate::analysis::aggregates::linked_labels;
use crate::analysis::population::{
    Labelled, ParticleSurfaces, Population, PopulationSettings, PopulationTotals, SectionSpec, analyse, label_particles,
};
use crate::analysis::surface::section::{Axis, parse_slices};
use crate::simulation::progress::Progress;
use crate::simulation::report::{self as run_report, CoagulationReference, FinalMetrics};
use crate::engine::{Checkpoint, World};
use crate::forces::surface_forces::{BondSolveCounts, EncounterCounts};
use crate::timestep::encounter;
use crate::error::{Error, Result};
use crate::io::aggregate_table::StreamedAggregateTable;
use crate::files::write_atomically;
use crate::io::snapshot_csv::{self, SurfaceCells};
use crate::io::timeseries::{StreamedCsv, format_value};
use crate::io::vtk::{ParticleAnalysis, write_legacy_vtk, write_vtp};
use crate::provenance::Provenance;
use crate::scene::{ResolvedScene, Scene};
use crate::geom::Dim;
use crate::snapshot::Snapshot;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

pub mod fit;
pub mod lock;
pub mod progress;
pub mod report;
pub mod trend;

/// Name of the checkpoint file in a run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// The files a run may write at the top of its out folder (or remove there: a summary or
/// checkpoint of an earlier run), and the folders all of whose files it writes.
const RUN_OUTPUT_FILES: [&str; 10] = [
    "scene.resolved.toml",
    CONTAINER_FILE,
    "summary.json",
    "report.html",
    CHECKPOINT_FILE,
    "timeseries.csv",
    "aggregates.csv",
    "sections.csv",
    "fit.json",
    lock::LOCK_FILE,
];
const RUN_OUTPUT_FOLDERS: [&str; 2] = ["particles", "plots"];
/// A closed container's surface (a `mesh` or `cylinder` boundary), for ParaView beside the
/// particle snapshots.
const CONTAINER_FILE: &str = "container.vtp";

/// Removes what an earlier run wrote into `out`: its summary or checkpoint would make this run
/// look complete or resumable, and a fit, sections table, plot or snapshot this run does not
/// write again (fewer outputs, too few aggregates for a fit) would be taken for its own. Only
/// the run's own file names, and the files of its own folders (none of which a run reads).
fn remove_earlier_outputs(out: &Path) -> Result<()> {
    let remove = |path: &Path| std::fs::remove_file(path).map_err(|e| Error::io(path, e));
    for name in RUN_OUTPUT_FILES.iter().filter(|&&name| name != lock::LOCK_FILE) {
        let path = out.join(name);
        if path.is_file() {
            remove(&path)?;
        }
    }
    for folder in RUN_OUTPUT_FOLDERS {
        let dir = out.join(folder);
        if !dir.is_dir() {
            continue;
        }
        for entry in std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))? {
            let path = entry.map_err(|e| Error::io(&dir, e))?.path();
            if path.is_file() {
                remove(&path)?;
            }
        }
    }
    Ok(())
}

/// Refuses (bad input, before anything is written) a run into `out` that would write over or
/// remove its own scene file: `--out DIR` with the scene at `DIR/summary.json`, `DIR/plots/...`.
/// A scene elsewhere in the folder (a sweep's `point.toml`) is no output.
fn check_scene_is_no_output(scene_file: &Path, out: &Path) -> Result<()> {
    let files: Vec<PathBuf> = RUN_OUTPUT_FILES.iter().map(|name| out.join(name)).collect();
    let outputs: Vec<(&str, &Path)> = files.iter().map(|p| ("--out", p.as_path())).collect();
    crate::files::check_outputs(&[scene_file], &outputs)?;
    let scene = crate::files::landing_path(scene_file);
    for folder in RUN_OUTPUT_FOLDERS {
        let dir = out.join(folder);
        if scene.starts_with(crate::files::landing_path(&dir)) {
            return Err(Error::Input(format!(
                "--out {}: the run writes the files of {}, where the input file {} is: give another out folder (an output never replaces an input)",
                out.display(),
                dir.display(),
                scene_file.display()
            )));
        }
    }
    Ok(())
}

/// Columns of `timeseries.csv` written at every output time.
pub const TIMESERIES_HEADER: [&str; 6] = ["t_s", "step", "n_contacts", "mean_coordination", "msd_m2", "max_overlap_m"];

/// Columns of `timeseries.csv` filled at analysis times (empty cells otherwise, and where a
/// value is undefined, e.g. the fractal dimension with too few aggregates). Surfaces carry
/// `_m` (perimeters, planar runs) or `_m2` (areas, 3D), see [`timeseries_header`].
pub const ANALYSIS_COLUMNS: [&str; 13] = [
    "n_aggregates",
    "mean_aggregate_size",
    "largest_aggregate_size",
    "mean_coordination_number",
    "fractal_dimension",
    "total_surface",
    "external_surface",
    "closed_pore_surface",
    "primary_surface",
    "total_surface_fraction",
    "external_surface_fraction",
    "closed_pore_surface_fraction",
    "n_closed_pores",
];

/// The full `timeseries.csv` header of a run in `dim`.
pub fn timeseries_header(dim: Dim) -> Vec<String> {
    let unit = match dim {
        Dim::Two => "_m",
        Dim::Three => "_m2",
    };
    let mut header: Vec<String> = TIMESERIES_HEADER.iter().map(|s| s.to_string()).collect();
    header.extend(ANALYSIS_COLUMNS.iter().map(|c| {
        if c.ends_with("_surface") { format!("{c}{unit}") } else { c.to_string() }
    }));
    header.extend(EncounterCounts::COLUMNS.iter().map(|c| c.to_string()));
    header
}

/// How the step treats one species pair's barrier (summary.json `encounters`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct EncounterJudgement {
    pub species_i: String,
    pub species_j: String,
    /// [`encounter::Encounter::treatment`].
    pub treatment: String,
    /// The same in words, as the run's start line gives it.
    pub description: String,
    pub barrier_kt: Option<f64>,
    pub barrier_gap_m: Option<f64>,
    pub barrier_width_m: Option<f64>,
    pub stability_ratio: Option<f64>,
    pub dt_s: f64,
    pub rms_relative_step_m: f64,
    pub edge_gap_m: Option<f64>,
    pub capture_probability: Option<f64>,
    /// Depth of a barrier-free reversible well (k_B T).
    pub well_depth_kt: Option<f64>,
    /// Probability per step that a bonded pair leaves its zone (0: bonds are permanent).
    pub release_probability: Option<f64>,
    /// Mean time a bonded pair stays (s), for a reversible zone.
    pub mean_residence_s: Option<f64>,
    /// Substeps per step of its pairs on a barrier the explicit step crosses, and the gap (m)
    /// within which a pair is substepped (`timestep::substeps`).
    pub substeps_per_step: Option<u32>,
    pub substep_window_gap_m: Option<f64>,
    /// A secondary minimum inside the encounter model's edge, which the model holds no pair in
    /// (the start line says so, "NOT MODELLED"): depth (k_B T), gap (m), the stability ratio of
    /// reaching it (3D) and a pair's mean stay in it (s).
    pub unmodelled_secondary_minimum: Option<encounter::SecondaryMinimum>,
    /// A secondary minimum inside the edge that the encounter model holds pairs in, as a state of
    /// its own (`timestep::encounter`, "Secondary minima"): depth, gap, and its per-crossing
    /// entry and per-step release and transfer probabilities.
    pub secondary_minimum: Option<encounter::SecondaryZone>,
}

/// What the encounter model judged and counted (summary.json `encounters`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct EncounterReport {
    pub pairs: Vec<EncounterJudgement>,
    /// Totals over the run (timeseries.csv has them per interval).
    pub counts: EncounterCounts,
}

/// The judgements of `world` for `scene`'s species (empty without surface forces).
pub fn encounter_judgements(scene: &ResolvedScene, world: &World) -> Vec<EncounterJudgement> {
    let name = |k: u32| scene.species[k as usize].name.clone().unwrap_or_else(|| format!("species{k}"));
    world
        .encounter_judgements()
        .iter()
        .map(|j| {
            let (barrier, zone) = (j.encounter.barrier(), j.encounter.zone());
            EncounterJudgement {
                species_i: name(j.species.0),
                species_j: name(j.species.1),
                treatment: j.encounter.treatment().to_string(),
                description: encounter::describe(&j.encounter, &j.motion, j.stability_ratio, j.substeps.as_ref(), j.secondary.as_ref()),
                barrier_kt: barrier.map(|b| b.height_kt),
                barrier_gap_m: barrier.map(|b| b.gap_m),
                barrier_width_m: barrier.map(|b| b.width_m),
                stability_ratio: j.stability_ratio,
                dt_s: j.motion.dt,
                rms_relative_step_m: j.motion.rms_step(),
                edge_gap_m: zone.map(|z| z.edge_gap_m),
                capture_probability: zone.map(|z| z.capture_probability),
                well_depth_kt: match j.encounter {
                    encounter::Encounter::Well(w, _) => Some(w.depth_kt),
                    _ => None,
                },
                release_probability: zone.map(|z| z.release_probability),
                mean_residence_s: zone.map(|z| z.mean_residence_s(j.motion.dt)).filter(|t| t.is_finite()),
                substeps_per_step: j.substeps.map(|s| s.count),
                substep_window_gap_m: j.substeps.map(|s| s.window_gap),
                unmodelled_secondary_minimum: j.secondary,
                secondary_minimum: zone.and_then(|z| z.secondary),
            }
        })
        .collect()
}

/// Columns of `sections.csv` (3D runs with slices or projections).
pub const SECTIONS_HEADER: [&str; 9] = [
    "t_s",
    "aggregate",
    "section",
    "n_circles",
    "total_surface_m",
    "external_surface_m",
    "closed_pore_surface_m",
    "inaccessible_surface_m",
    "n_closed_pores",
];

/// What a finished run reports (`summary.json`).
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
    pub analyses: usize,
    pub wall_time_s: f64,
    pub us_per_particle_step: f64,
    pub force_models: Vec<String>,
    /// Aggregates at the first analysis (t = 0).
    pub n_aggregates_initial: Option<usize>,
    /// The last analysis.
    pub final_metrics: Option<FinalMetrics>,
    /// n_aggregates_initial / final n_aggregates.
    pub aggregation_factor: Option<f64>,
    /// Fuchs W and the Smoluchowski time of the scene (absent without surface forces).
    pub coagulation: Option<CoagulationReference>,
    /// "fit.json", or why no fit was written.
    pub fit: String,
    /// S against C and D_f over the run's aggregates (absent until the run has finished).
    pub trend: Option<crate::simulation::trend::RunTrend>,
    /// Files written into plots/.
    pub plots: Vec<String>,
    /// "report.html" (summary, plots and a 3D view in one page) once written.
    pub report: Option<String>,
    pub error: Option<String>,
    /// flocdem version, commit, resolved-scene hash and seed.
    pub provenance: Provenance,
    /// How the step treats each species pair's barrier and what the encounter model counted.
    pub encounters: EncounterReport,
    /// How the implicit bond solve went (absent without surface forces).
    pub bond_solve: Option<BondSolveReport>,
}

/// summary.json `bond_solve`: the run's steps and its bond solve's counts (kept by checkpoints).
#[derive(Debug, Clone, serde::Serialize)]
pub struct BondSolveReport {
    pub steps: u64,
    #[serde(flatten)]
    pub counts: BondSolveCounts,
}

impl RunSummary {
    /// The rows of the end-of-run summary table.
    pub fn table_rows(&self, out: &Path) -> Vec<(&'static str, String)> {
        let mut rows = vec![
            ("scene", self.scene.clone()),
            ("status", self.status.clone()),
            ("particles", format!("{} ({})", self.n_particles, if self.planar { "planar" } else { "3D" })),
            ("steps", format!("{} of {:.3e} s to t = {:.4} s", self.steps, self.dt_s, self.t_end_s)),
            ("wall time", format!("{:.1} s ({:.2} us per particle-step)", self.wall_time_s, self.us_per_particle_step)),
            ("force models", self.force_models.join(", ")),
        ];
        if let Some(c) = &self.coagulation {
            if c.pairs.is_empty() {
                rows.push(("Fuchs W", format!("{:.4e}", c.stability_ratio)));
            } else {
                let each: Vec<String> = c.pairs.iter().map(|p| format!("{}-{} {:.4e}", p.species_i, p.species_j, p.stability_ratio)).collect();
                rows.push(("Fuchs W", format!("{:.4e} for the mixture's initial mean kernel ({})", c.stability_ratio, each.join(", "))));
            }
            let basis = if self.planar { "3D formula at n = n_A/2a: a rough guide in 2D" } else if c.pairs.is_empty() { "3D, n0 = N/V" } else { "3D, n0 = N/V, the mixture's initial mean kernel" };
            rows.push(("Smoluchowski tau", format!("{:.4e} s ({basis})", c.coagulation_time_s)));
        }
        for pair in &self.encounters.pairs {
            let Some(s) = &pair.unmodelled_secondary_minimum else { continue };
            let reached = s.stability_ratio.map_or(String::new(), |w| format!(", reached at W {w:.3}"));
            rows.push((
                "NOT MODELLED",
                format!(
                    "{}-{}: secondary minimum {:.2} kT deep at {:.3} nm{reached}, mean stay {:.3e} s; no pair held in it (start line)",
                    pair.species_i,
                    pair.species_j,
                    s.depth_kt,
                    1e9 * s.gap_m,
                    s.mean_stay_s
                ),
            ));
        }
        // The counts are the run's over every species pair that holds one.
        let held: Vec<String> = self
            .encounters
            .pairs
            .iter()
            .filter_map(|p| p.secondary_minimum.map(|s| format!("{}-{} {:.2} kT at {:.3} nm", p.species_i, p.species_j, s.depth_kt, 1e9 * s.gap_m)))
            .collect();
        if !held.is_empty() {
            let c = &self.encounters.counts;
            rows.push((
                "secondary minima",
                format!(
                    "{}; {} pairs entered, {} left ({} pulled off by their load), {} crossed into the primary minimum, {} held at the end",
                    held.join(", "),
                    c.secondary_captures,
                    c.secondary_releases,
                    c.secondary_pull_offs,
                    c.secondary_transfers,
                    c.secondary_held
                ),
            ));
        }
        if let (Some(n0), Some(m)) = (self.n_aggregates_initial, &self.final_metrics) {
            rows.push(("aggregates", format!("{n0} -> {} ({:.1}x fewer)", m.n_aggregates, self.aggregation_factor.unwrap_or(1.0))));
            rows.push(("mean / largest size", format!("{:.2} / {}", m.mean_aggregate_size, m.largest_aggregate_size)));
            rows.push(("mean coordination", format!("{:.3}", m.mean_coordination_number)));
            rows.push((
                "fractal dimension",
                m.fractal_dimension.map_or("undefined (too few aggregates)".to_string(), |d| format!("{d:.3}")),
            ));
            if let Some(f) = m.external_surface_fraction {
                rows.push(("external surface", format!("{:.3} of the primary particles'", f)));
            }
            if let (Some(f), Some(p)) = (m.closed_pore_surface_fraction, m.n_closed_pores) {
                rows.push(("closed pores", format!("{p} ({f:.3} of the primary surface)")));
            }
        }
        if let Some(b) = self.bond_solve.as_ref().filter(|b| b.counts.steps_unconverged > 0 || b.counts.releases_put_off > 0) {
            let mut line = format!(
                "sweeps unconverged on {} of {} steps, normals projected; {} left a bond or contact violated",
                b.counts.steps_unconverged, b.steps, b.counts.projections_left_violated
            );
            if b.counts.releases_put_off > 0 {
                line += &format!(
                    "; {} releases from reversible wells put off a step (the solve met them only by moving a particle farther than a step may)",
                    b.counts.releases_put_off
                );
            }
            rows.push(("bond solve", line));
        }
        rows.push(("fit", self.fit.clone()));
        if let Some(trend) = &self.trend {
            rows.push(("trend", trend.statement.clone()));
        }
        rows.push(("outputs", out.display().to_string()));
        if let Some(report) = &self.report {
            rows.push(("report", out.join(report).display().to_string()));
        }
        rows
    }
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

/// The analysis cells of a timeseries row (all `None` away from analysis times).
fn analysis_cells(totals: Option<&PopulationTotals>) -> Vec<Option<f64>> {
    let Some(t) = totals else {
        return vec![None; ANALYSIS_COLUMNS.len()];
    };
    vec![
        Some(t.n_aggregates as f64),
        Some(t.mean_size),
        Some(t.largest_size as f64),
        Some(t.mean_coordination_number),
        t.mass_radius.map(|f| f.fractal_dimension),
        t.total_surface,
        t.external_surface,
        t.closed_pore_surface,
        Some(t.primary_surface),
        t.fraction(t.total_surface),
        t.fraction(t.external_surface),
        t.fraction(t.closed_pore_surface),
        t.n_closed_pores.map(|n| n as f64),
    ]
}

/// The analysis settings of a resolved scene for particles of mean radius `mean_radius`.
pub fn population_settings(scene: &ResolvedScene, mean_radius: f64) -> PopulationSettings {
    let a = &scene.analysis;
    let mut sections = Vec::new();
    if let Some(spec) = &a.slice {
        // Checked when the scene was resolved.
        if let Ok((axis, offsets)) = parse_slices(spec) {
            sections.extend(offsets.into_iter().map(|offset| SectionSpec::Slice { axis, offset }));
        }
    }
    if let Some(axis) = a.projection.as_deref().and_then(Axis::parse) {
        sections.push(SectionSpec::Projection { axis });
    }
    PopulationSettings {
        probe_radius: a.probe_radius_for(mean_radius),
        contact_tolerance: a.contact_tolerance,
        surface: a.surface,
        fit_min_particles: a.fit_min_particles,
        sections,
    }
}

/// The streamed outputs of a run and what the end of the run needs from them.
struct Recorder {
    out: PathBuf,
    particles_dir: PathBuf,
    settings: PopulationSettings,
    timeseries: StreamedCsv,
    aggregates: StreamedAggregateTable,
    sections: Option<StreamedCsv>,
    snapshots: usize,
    /// (t_s, totals) at each analysis time.
    history: Vec<(f64, PopulationTotals)>,
    last: Option<Population>,
    /// The world's encounter counts at the last timeseries row.
    counts_at_last_row: EncounterCounts,
}

/// What a checkpoint keeps of the recorder: how much of each file was written, and the analysis
/// history the final plots and summary are drawn from.
#[derive(serde::Serialize, serde::Deserialize)]
struct RecorderState {
    snapshots: usize,
    timeseries_rows: usize,
    aggregates_rows: usize,
    sections_rows: Option<usize>,
    history: Vec<(f64, PopulationTotals)>,
    /// The world's encounter counts at the checkpoint and at the last timeseries row
    /// ([`EncounterCounts::to_words`]: exact).
    #[serde(default)]
    counts: Vec<u64>,
    #[serde(default)]
    counts_at_last_row: Vec<u64>,
    /// The bond solve's counts ([`World::bond_solve_counts`]).
    #[serde(default)]
    bond_solve: BondSolveCounts,
}

impl Recorder {
    fn state(&self, world: &World) -> RecorderState {
        RecorderState {
            counts: world.encounter_counts().to_words(),
            bond_solve: world.bond_solve_counts(),
            counts_at_last_row: self.counts_at_last_row.to_words(),
            snapshots: self.snapshots,
            timeseries_rows: self.timeseries.rows(),
            aggregates_rows: self.aggregates.rows(),
            sections_rows: self.sections.as_ref().map(|s| s.rows()),
            history: self.history.clone(),
        }
    }

    /// Reopens the files of the run in `out` as they were at a checkpoint: later records and
    /// snapshots (written after it) are dropped, to be written again.
    fn resume(out: &Path, scene: &ResolvedScene, settings: PopulationSettings, state: RecorderState) -> Result<Recorder> {
        let particles_dir = out.join("particles");
        for entry in std::fs::read_dir(&particles_dir).map_err(|e| Error::io(&particles_dir, e))? {
            let path = entry.map_err(|e| Error::io(&particles_dir, e))?.path();
            let index = path.file_stem().and_then(|s| s.to_str()).and_then(|s| s.parse::<usize>().ok());
            if index.is_some_and(|k| k >= state.snapshots) {
                std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
            }
        }
        let dim = if scene.is_planar() { Dim::Two } else { Dim::Three };
        let header = timeseries_header(dim);
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        let sections = match state.sections_rows {
            Some(rows) => Some(StreamedCsv::resume(&out.join("sections.csv"), &SECTIONS_HEADER, rows)?),
            None => None,
        };
        Ok(Recorder {
            out: out.to_path_buf(),
            timeseries: StreamedCsv::resume(&out.join("timeseries.csv"), &header, state.timeseries_rows)?,
            aggregates: StreamedAggregateTable::resume(&out.join("aggregates.csv"), state.aggregates_rows)?,
            particles_dir,
            settings,
            sections,
            snapshots: state.snapshots,
            history: state.history,
            last: None,
            counts_at_last_row: EncounterCounts::from_words(&state.counts_at_last_row),
        })
    }

    fn create(out: &Path, scene: &ResolvedScene, settings: PopulationSettings) -> Result<Recorder> {
        let particles_dir = out.join("particles");
        std::fs::create_dir_all(&particles_dir).map_err(|e| Error::io(&particles_dir, e))?;
        let dim = if scene.is_planar() { Dim::Two } else { Dim::Three };
        let header = timeseries_header(dim);
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        let sections = if settings.sections.is_empty() {
            None
        } else {
            Some(StreamedCsv::create(&out.join("sections.csv"), &SECTIONS_HEADER)?)
        };
        Ok(Recorder {
            out: out.to_path_buf(),
            timeseries: StreamedCsv::create(&out.join("timeseries.csv"), &header)?,
            aggregates: StreamedAggregateTable::create(&out.join("aggregates.csv"))?,
            particles_dir,
            settings,
            sections,
            snapshots: 0,
            history: Vec::new(),
            last: None,
            counts_at_last_row: EncounterCounts::default(),
        })
    }

    /// Writes `particles/NNNNNN.{csv,vtp,vtk}`; `surfaces` at analysis times (when the run
    /// measures the surface), so that ParaView and OVITO can colour particles by it.
    fn write_snapshot(&mut self, snapshot: &Snapshot, labelled: &Labelled, surfaces: Option<&ParticleSurfaces>) -> Result<()> {
        let surface_cells = match surfaces {
            Some(s) => SurfaceCells::Measured(s),
            None if self.settings.surface => SurfaceCells::NotMeasured,
            None => SurfaceCells::Absent,
        };
        let stem = self.particles_dir.join(format!("{:06}", self.snapshots));
        snapshot_csv::write(&stem.with_extension("csv"), snapshot, surface_cells)?;
        let per_particle = ParticleAnalysis {
            aggregate: Some(&labelled.labels),
            coordination_number: Some(&labelled.coordination),
            surface: surfaces,
        };
        write_vtp(&stem.with_extension("vtp"), snapshot, per_particle)?;
        write_legacy_vtk(&stem.with_extension("vtk"), snapshot, per_particle)?;
        self.snapshots += 1;
        Ok(())
    }

    /// Records the world's state: a snapshot when `output`, an analysis when `analysis`.
    fn record(&mut self, world: &World, output: bool, analysis: bool) -> Result<()> {
        let mut snapshot = world.snapshot();
        // Pairs held in secondary minima are a few nanometres apart, beyond the contact
        // tolerance: they belong to one aggregate all the same.
        let held = world.held_pairs();
        if !held.is_empty() && snapshot.particles.labels.is_none() {
            let labels = linked_labels(&snapshot.particles, self.settings.contact_tolerance, &held)?;
            snapshot.particles.labels = Some(labels.into_iter().map(|l| l as u64).collect());
        }
        let set = &snapshot.particles;
        let labelled = label_particles(set, self.settings.contact_tolerance)?;
        let mut cells: Vec<Option<f64>> = timeseries_record(&snapshot, world).iter().map(|&v| Some(v)).collect();
        if analysis {
            let population = analyse(set, labelled, &self.settings);
            for (row, &primary) in population.rows.iter().zip(&population.primary_surface) {
                self.aggregates.append(snapshot.time, row, primary)?;
            }
            if let Some(csv) = &mut self.sections {
                for s in &population.sections {
                    csv.append_cells(&[
                        format_value(snapshot.time),
                        s.aggregate.to_string(),
                        s.section.clone(),
                        s.n_circles.to_string(),
                        format!("{}", s.total_surface),
                        format!("{}", s.external_surface),
                        format!("{}", s.closed_pore_surface),
                        format!("{}", s.inaccessible_surface),
                        s.n_closed_pores.to_string(),
                    ])?;
                }
            }
            cells.extend(analysis_cells(Some(&population.totals)));
            self.history.push((snapshot.time, population.totals.clone()));
            if output {
                self.write_snapshot(&snapshot, &population.labelled, population.particle_surfaces.as_ref())?;
            }
            self.last = Some(population);
        } else {
            cells.extend(analysis_cells(None));
            if output {
                self.write_snapshot(&snapshot, &labelled, None)?;
            }
        }
        let counts = world.encounter_counts();
        cells.extend(counts.since(&self.counts_at_last_row).values().iter().map(|&v| Some(v)));
        self.counts_at_last_row = counts;
        self.timeseries.append_optional(&cells)
    }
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

fn mean_radius(world: &World) -> f64 {
    let s = world.snapshot();
    s.particles.radii.iter().sum::<f64>() / s.particles.len().max(1) as f64
}

/// A run ready to step: its resolved scene, its world and the recorder of its out folder.
pub struct Simulation {
    scene: ResolvedScene,
    world: World,
    recorder: Recorder,
    /// One run per out folder, held to the end of [`Simulation::run`].
    _lock: lock::OutFolderLock,
}

impl Simulation {
    /// A new run of a parsed (unresolved) scene into `out`. `scene_file` names the scene in
    /// messages; zeta tables are read relative to its folder when the scene is resolved.
    pub fn create(written: &Scene, scene_file: &Path, out: &Path) -> Result<Simulation> {
        check_scene_is_no_output(scene_file, out)?;
        let scene = written.resolve(scene_file)?;
        let resolved_text = written.resolved_text(&scene, scene_file)?;
        let world = World::new(&scene, scene_file)?;
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let lock = lock::OutFolderLock::acquire(out)?;
        remove_earlier_outputs(out)?;
        write_atomically(&out.join("scene.resolved.toml"), resolved_text.as_bytes())?;
        if let Some((vertices, triangles)) = scene.domain.container_surface() {
            crate::io::vtk::write_container_vtp(&out.join(CONTAINER_FILE), &vertices, &triangles)?;
        }
        let recorder = Recorder::create(out, &scene, population_settings(&scene, mean_radius(&world)))?;
        Ok(Simulation { scene, world, recorder, _lock: lock })
    }

    /// The interrupted run in `dir`, from its checkpoint.
    pub fn resume(dir: &Path) -> Result<Simulation> {
        let checkpoint_path = dir.join(CHECKPOINT_FILE);
        if !checkpoint_path.is_file() {
            return Err(Error::input(dir, format!("--resume: no {CHECKPOINT_FILE} in this folder: nothing to resume")));
        }
        let lock = lock::OutFolderLock::acquire(dir)?;
        let checkpoint = Checkpoint::read(&checkpoint_path)?;
        let scene = Scene::parse(&checkpoint.scene_toml, &checkpoint_path)?.resolve(&checkpoint_path)?;
        if scene.to_toml() != checkpoint.scene_toml {
            return Err(Error::Runtime(format!(
                "{}: the resolved scene does not resolve to itself; cannot resume exactly",
                checkpoint_path.display()
            )));
        }
        let state: RecorderState = serde_json::from_str(&checkpoint.run_state)
            .map_err(|e| Error::input(&checkpoint_path, format!("recorder state unreadable: {e}")))?;
        let mut world = World::restore(&scene, &checkpoint.world, &checkpoint_path)?;
        world.set_encounter_counts(EncounterCounts::from_words(&state.counts));
        world.set_bond_solve_counts(state.bond_solve);
        // A kill during a write leaves its temporary file; the resumed run writes that file again.
        crate::files::remove_leftover_temporaries(dir)?;
        let recorder = Recorder::resume(dir, &scene, population_settings(&scene, mean_radius(&world)), state)?;
        Ok(Simulation { scene, world, recorder, _lock: lock })
    }

    /// The resolved scene being run.
    pub fn scene(&self) -> &ResolvedScene {
        &self.scene
    }

    /// How the step treats each species pair's barrier (summary.json `encounters`).
    pub fn encounter_judgements(&self) -> Vec<EncounterJudgement> {
        encounter_judgements(&self.scene, &self.world)
    }

    /// The force models in the step loop (summary.json `force_models`).
    pub fn force_models(&self) -> Vec<&'static str> {
        self.world.model_names()
    }

    /// Steps to the end of the scene, recording outputs, checkpoints and the summary into the
    /// out folder (a resumed run starts past step 0); a progress bar unless `quiet`. On a worker
    /// of the thread pool ([`crate::threads::on_pool`]), whoever calls it (the example, a sweep,
    /// the `run` command, which is there already).
    pub fn run(self, quiet: bool) -> Result<RunSummary> {
        let Simulation { scene, world, recorder, _lock } = self;
        crate::threads::on_pool(move || drive(&scene, world, recorder, quiet))
    }
}

/// Runs a parsed (unresolved) scene into `out` ([`Simulation::create`], then [`Simulation::run`]).
pub fn run_scene(scene: &Scene, scene_file: &Path, out: &Path, quiet: bool) -> Result<RunSummary> {
    Simulation::create(scene, scene_file, out)?.run(quiet)
}

/// Steps `world` to the end of the resolved `scene`, recording outputs, checkpoints and the
/// summary into the recorder's folder (a resumed run starts past step 0).
fn drive(scene: &ResolvedScene, mut world: World, mut recorder: Recorder, quiet: bool) -> Result<RunSummary> {
    let out = recorder.out.clone();
    let summary_path = out.join("summary.json");
    let checkpoint_path = out.join(CHECKPOINT_FILE);
    let coagulation = run_report::coagulation_reference(scene);
    let start = Instant::now();
    let first_step = world.step_count();
    let steps = scene.run.steps;
    let output_every = scene.run.output_every();
    let analysis_every = scene.analysis.every(world.dt());
    let checkpoint_every = scene.output.checkpoint_every();
    let scene_toml = scene.to_toml();
    let interrupted = interrupt_flag();
    let mut summary = RunSummary {
        status: "running".into(),
        scene: scene.name.clone(),
        n_particles: world.len(),
        planar: scene.is_planar(),
        dt_s: world.dt(),
        steps,
        t_end_s: 0.0,
        snapshots: 0,
        analyses: 0,
        wall_time_s: 0.0,
        us_per_particle_step: 0.0,
        force_models: world.model_names().iter().map(|s| s.to_string()).collect(),
        n_aggregates_initial: None,
        final_metrics: None,
        aggregation_factor: None,
        coagulation,
        fit: "not attempted".into(),
        trend: None,
        plots: Vec::new(),
        report: None,
        error: None,
        provenance: Provenance::of(&scene.to_toml(), scene.run.seed),
        encounters: EncounterReport { pairs: encounter_judgements(scene, &world), counts: world.encounter_counts() },
        bond_solve: None,
    };
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    write_atomically(&summary_path, json.as_bytes())?;
    let checkpoint = |world: &World, recorder: &Recorder| -> Result<()> {
        let run_state = serde_json::to_string(&recorder.state(world)).expect("recorder state serializes");
        Checkpoint { scene_toml: scene_toml.clone(), snapshots: recorder.snapshots as u64, run_state, world: world.capture() }
            .write(&checkpoint_path)
    };
    let mut progress = Progress::new(steps, quiet);
    let mut result = if first_step == 0 { recorder.record(&world, true, true) } else { Ok(()) };
    let mut stopped_by_signal = false;
    while result.is_ok() && world.step_count() < steps {
        if interrupted.load(Ordering::Relaxed) {
            // Not on the rebuild schedule: the resumed run continues from this exact state but
            // with Rapier's warm-start caches rebuilt (see engine::checkpoint).
            result = checkpoint(&world, &recorder);
            stopped_by_signal = true;
            break;
        }
        result = world.step();
        let k = world.step_count();
        progress.set(k, world.time());
        let (output, analysis) = (k.is_multiple_of(output_every) || k == steps, k.is_multiple_of(analysis_every) || k == steps);
        if result.is_ok() && (output || analysis) {
            result = recorder.record(&world, output, analysis);
        }
        if result.is_ok() && k.is_multiple_of(checkpoint_every) && k < steps {
            result = checkpoint(&world, &recorder);
            world.rebuild_physics();
        }
    }
    progress.finish();
    let wall = start.elapsed().as_secs_f64();
    summary.t_end_s = world.time();
    summary.encounters.counts = world.encounter_counts();
    summary.snapshots = recorder.snapshots;
    summary.analyses = recorder.history.len();
    summary.wall_time_s = wall;
    let stepped = world.step_count() - first_step;
    summary.bond_solve = world.surface_forces().map(|sf| BondSolveReport { steps: world.step_count(), counts: sf.bond_solve_counts() });
    summary.us_per_particle_step = 1e6 * wall / (stepped.max(1) as f64 * world.len().max(1) as f64);
    summary.n_aggregates_initial = recorder.history.first().map(|h| h.1.n_aggregates);
    summary.final_metrics = recorder.history.last().map(|(t, totals)| FinalMetrics::new(*t, totals));
    summary.aggregation_factor = match (summary.n_aggregates_initial, &summary.final_metrics) {
        (Some(n0), Some(m)) if m.n_aggregates > 0 => Some(n0 as f64 / m.n_aggregates as f64),
        _ => None,
    };
    if result.is_ok() && !stopped_by_signal {
        let dim = if scene.is_planar() { Dim::Two } else { Dim::Three };
        let ending = run_report::finish(
            &recorder.out,
            dim,
            &recorder.history,
            recorder.last.as_ref(),
            recorder.settings.probe_radius,
            summary.coagulation.as_ref(),
        );
        match ending {
            Ok(e) => {
                summary.fit = e.fit;
                summary.plots = e.plots;
                summary.trend = Some(e.trend);
            }
            Err(e) => result = Err(e),
        }
    }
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
    if result.is_ok() {
        summary.report = Some("report.html".into());
        let value = serde_json::to_value(&summary).expect("summary serializes");
        let headline = summary.table_rows(&recorder.out);
        if let Err(e) = run_report::write_report(&recorder.out, &headline, &value, &summary.plots, recorder.last.as_ref()) {
            summary.report = None;
            summary.status = "failed".into();
            summary.error = Some(e.to_string());
            result = Err(e);
        }
    }
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    write_atomically(&summary_path, json.as_bytes())?;
    if result.is_ok() && checkpoint_path.exists() {
        std::fs::remove_file(&checkpoint_path).map_err(|e| Error::io(&checkpoint_path, e))?;
    }
    result.map(|_| summary)
}
