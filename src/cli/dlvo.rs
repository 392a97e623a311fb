//! `flocdem dlvo SCENE [-o PROFILE.csv] [--pair A,B]`: the interaction profile of a particle pair
//! in a scene: Debye length, zetas, barrier, secondary minimum, Fuchs stability ratio, with JKR
//! on one line `JKR zone ZONE: h_c, W_adh; barrier, W (plain DLVO: barrier, W)` setting the
//! adhesion zone's barrier and W against plain DLVO's (vdW down to 0.165 nm plus the double
//! layer, no JKR), and optionally the profile as `gap_m,force_N,energy_kT`.

use crate::error::{Error, Result};
use crate::theory::dlvo::{DlvoReport, dlvo_report, write_profile_csv};
use crate::scene::Scene;
use crate::timestep::interaction::{DEFAULT_COMMITTED_CAPTURE, DEFAULT_STEP_FRACTION};
use crate::scene::interactions::{InteractionsSection, interaction_time_step, pair_index, surface_forces_description};
use crate::theory::particle::ParticleProps;
use crate::timestep::encounter::{self, PairMotion};
use std::path::PathBuf;

/// Arguments of `flocdem dlvo`.
#[derive(Debug, Clone, clap::Args)]
pub struct DlvoArgs {
    /// Scene file (TOML, SI units). Without an [interactions] section a run of the scene has no
    /// surface forces (said first); the profile is then that of the defaults [interactions] would take.
    pub scene: PathBuf,
    /// Write the profile here as CSV (gap_m,force_N,energy_kT).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// The species pair, `NAME_I,NAME_J` (default: the first species with itself).
    #[arg(long)]
    pub pair: Option<String>,
}

/// What `flocdem dlvo` prints.
#[derive(Debug, Clone, PartialEq)]
pub struct DlvoOutcome {
    /// The surface forces a run of the scene has, as `flocdem run` states them at its start.
    pub surface_forces: String,
    pub report: DlvoReport,
    /// The `auto` step the scene's surface forces allow, over all species pairs (s).
    pub interaction_time_step_s: Option<f64>,
    /// The step resolving only open encounters (`resolve_encounters`), s.
    pub encounter_time_step_s: Option<f64>,
    /// What a run's step does with the pair's barrier, as `flocdem run` says at its start
    /// (`None` without Brownian motion).
    pub encounter: Option<String>,
}

impl std::fmt::Display for DlvoOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{}", self.surface_forces)?;
        write!(f, "{}", self.report)?;
        if let Some(dt) = self.interaction_time_step_s {
            write!(f, "\ninteraction time step (all pairs, fraction {DEFAULT_STEP_FRACTION}): {dt:.4e} s")?;
        }
        if let Some(dt) = self.encounter_time_step_s {
            write!(f, "\nencounter time step (gaps with capture probability below {DEFAULT_COMMITTED_CAPTURE}): {dt:.4e} s")?;
        }
        if let Some(e) = &self.encounter {
            write!(f, "\nat the run's step: {e}")?;
        }
        Ok(())
    }
}

/// Loads the scene, analyses the pair at the species' mean radii, writes the CSV if asked.
pub fn run(args: &DlvoArgs) -> Result<DlvoOutcome> {
    if let Some(out) = &args.output {
        crate::files::check_outputs(&[&args.scene], &[("-o", out)])?;
    }
    let mut scene = Scene::load(&args.scene)?;
    // The profile is wanted even where the scene runs without surface forces; the first line
    // says that a run has none (as `flocdem run` does).
    let without_interactions = scene.interactions.is_none();
    let chemistry_written = scene.chemistry.is_some();
    if without_interactions {
        scene.interactions = Some(InteractionsSection::default());
    }
    // How long a run would last does not change the profile; a scene need not say.
    if scene.run.duration.is_none() && scene.run.steps.is_none() {
        scene.run.steps = Some(1);
    }
    let scene = scene.resolve(&args.scene)?;
    let (chemistry, interactions) =
        scene.surface_interactions().map_err(|e| Error::input(&args.scene, format!("{}: {}", e.key, e.message)))?;
    let interactions = interactions.expect("interactions set above");
    let surface_forces = if without_interactions {
        format!(
            "{}; the profile below is what [interactions] would give with every model at its default",
            surface_forces_description(&chemistry, None, chemistry_written)
        )
    } else {
        surface_forces_description(&chemistry, Some(&interactions), chemistry_written)
    };
    let species = scene.species_radii();
    let index_of = |name: &str| {
        species.iter().position(|s| s.name == name).ok_or_else(|| {
            let names: Vec<&str> = species.iter().map(|s| s.name.as_str()).collect();
            Error::Input(format!("--pair: no species `{name}` in {} (species: {})", args.scene.display(), names.join(", ")))
        })
    };
    let (i, j) = match &args.pair {
        None => (0, 0),
        Some(text) => match text.split_once(',') {
            Some((a, b)) => (index_of(a.trim())?, index_of(b.trim())?),
            None => return Err(Error::Input(format!("--pair `{text}`: expected two species names, `NAME_I,NAME_J`"))),
        },
    };
    let pair = &interactions.pairs[pair_index(i, j, species.len())];
    let (si, sj) = (&species[i], &species[j]);
    let context = chemistry.pair_context(&si.name, &sj.name);
    let report = dlvo_report(
        &pair.law,
        si.radius_m,
        sj.radius_m,
        chemistry.temperature_k,
        interactions.force_tolerance_n,
        context,
    )?;
    if let Some(path) = &args.output {
        write_profile_csv(path, &report.profile)?;
    }
    let interaction_time_step_s = interaction_time_step(&scene, &interactions, DEFAULT_STEP_FRACTION, None);
    let encounter_time_step_s =
        interaction_time_step(&scene, &interactions, DEFAULT_STEP_FRACTION, Some(DEFAULT_COMMITTED_CAPTURE));
    let encounter = scene.brownian.enabled.then(|| {
        // The pair at the mean radii, Stokes drag, the scene's step: as the engine judges it.
        let medium = scene.medium();
        // Stokes-Einstein (the density does not enter it).
        let diffusivity = |r: f64| ParticleProps::new(r, 1000.0, &medium, 0).diffusion_coefficient(chemistry.temperature_k);
        let motion = PairMotion {
            ri: si.radius_m,
            rj: sj.radius_m,
            diffusivity: diffusivity(si.radius_m) + diffusivity(sj.radius_m),
            temperature: chemistry.temperature_k,
            dt: scene.run.dt(),
            planar: scene.is_planar(),
            capture_gap: pair.law.bond_gap(),
            cutoff_gap: pair.cutoff_gap_m.unwrap_or(report.cutoff_gap_m),
        };
        let judged = encounter::judge(&pair.law, &motion, scene.run.encounter_model);
        let w = judged.barrier().map(|_| report.stability_ratio.w).filter(|w| w.is_finite());
        let substeps = crate::timestep::substeps::for_encounter(&pair.law, &motion, &judged);
        let secondary = encounter::unmodelled_secondary(&pair.law, &motion, &judged);
        encounter::describe(&judged, &motion, w, substeps.as_ref(), secondary.as_ref())
    });
    Ok(DlvoOutcome { surface_forces, report, interaction_time_step_s, encounter_time_step_s, encounter })
}
