//! Scene files: what the user asked for, parsed, validated and resolved.
//!
//! A scene is TOML in SI units. Every section is its own type in its own file, with
//! `deny_unknown_fields`, `Option` fields for what has a default, and a `resolve` step that fills
//! every default in. [`Scene`] is the scene as written; [`Scene::resolve`] returns a
//! [`ResolvedScene`], whose sections are plain (`Fluid`, `Run`, ...: an `Option` only where a key
//! is absent by design, such as the stiffness under the constraint model) and which reads no file
//! (zeta tables inline). It serializes to `scene.resolved.toml` with the section keys, so that the
//! file loads again as a [`Scene`] and repeats the run exactly.

pub mod analysis;
pub mod chemistry;
pub mod contact;
mod container_mesh;
/// A cube mesh for tests elsewhere in the crate (`container_mesh`'s tests).
#[cfg(test)]
pub(crate) use container_mesh::tests::cube as test_cube;
mod domain;
mod fluid;
pub mod interactions;
pub mod limits;
mod output;
mod run;
mod species;

pub use analysis::Analysis;
pub use contact::{Contact, ContactModel, ContactSection, RollingModel};
pub use container_mesh::{ContainerInside, ContainerMesh};
pub use domain::{Boundary, CYLINDER_SEGMENTS, Domain, DomainSection, Vessel};
pub use fluid::{Brownian, BrownianSection, Fluid, FluidSection, Gravity, GravitySection};
pub use output::{Output, OutputSection};
pub use run::{MAX_DT, Run, RunSection, TimeStep};
pub use species::{RadiusDistribution, RadiusSpec, SpeciesSection};

use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::theory::particle::Medium;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A whole scene, as written by the user ([`Scene::resolve`] gives the [`ResolvedScene`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Free text naming the scene; the default output folder is `out/<name>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One `[[species]]` table per kind of particle.
    pub species: Vec<SpeciesSection>,
    #[serde(default)]
    pub fluid: FluidSection,
    #[serde(default)]
    pub brownian: BrownianSection,
    #[serde(default)]
    pub gravity: GravitySection,
    #[serde(default)]
    pub domain: DomainSection,
    #[serde(default)]
    pub contact: ContactSection,
    #[serde(default)]
    pub run: RunSection,
    /// Checkpoint interval.
    #[serde(default)]
    pub output: OutputSection,
    /// Solution chemistry (defaults: 10 mM, pH 7, water); used by `[interactions]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chemistry: Option<chemistry::ChemistrySection>,
    /// Surface forces (vdW, double layer, JKR). Absent: none act. Present: each model is on
    /// unless `enabled = false`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interactions: Option<interactions::InteractionsSection>,
    /// What a run measures at its analysis times (aggregates, structure, surface); defaults filled by resolve.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<analysis::AnalysisSection>,
}

/// A scene with every default and derived value filled in ([`Scene::resolve`]): what the engine
/// is built from. Serializes as the sections of a [`Scene`] (the keys of `scene.resolved.toml`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedScene {
    /// Names the default output folder `out/<name>` (`scene` when the file gives none).
    pub name: String,
    /// Each with its name, count and volume fraction.
    pub species: Vec<SpeciesSection>,
    pub fluid: Fluid,
    pub brownian: Brownian,
    pub gravity: Gravity,
    pub domain: Domain,
    pub contact: Contact,
    pub run: Run,
    pub output: Output,
    /// Every default filled in, every zeta table inline (built-in or points).
    pub chemistry: chemistry::ChemistrySection,
    /// `None`: no surface force acts (the scene has no `[interactions]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interactions: Option<interactions::InteractionsSection>,
    pub analysis: Analysis,
}

/// A problem with one key, found after parsing: `key` is its dotted path, `message` what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyError {
    pub key: String,
    pub message: String,
}

impl KeyError {
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        KeyError { key: key.into(), message: message.into() }
    }
}

/// Checks that `value` is finite and inside `(lo, hi)` or `[lo, hi]`; the message states the range.
pub(crate) fn check_range(
    key: &str,
    value: f64,
    lo: f64,
    lo_inclusive: bool,
    hi: f64,
    unit: &str,
) -> std::result::Result<(), KeyError> {
    let above_lo = if lo_inclusive { value >= lo } else { value > lo };
    if value.is_finite() && above_lo && value <= hi {
        return Ok(());
    }
    let lo_bracket = if lo_inclusive { "[" } else { "(" };
    let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
    Err(KeyError::new(
        key,
        if value != 0.0 && !(1e-5..1e16).contains(&value.abs()) {
            format!("is {value:e}, allowed {lo_bracket}{lo:e}, {hi:e}]{unit}")
        } else {
            format!("is {value}, allowed {lo_bracket}{lo:e}, {hi:e}]{unit}")
        },
    ))
}

impl Scene {
    /// Parses scene text. `file` names the source in error messages.
    pub fn parse(text: &str, file: &Path) -> Result<Scene> {
        toml::from_str::<Scene>(text).map_err(|e| Error::input(file, describe_toml_error(&e, text)))
    }

    /// Reads and parses a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let bytes = crate::files::read_bounded(path, crate::files::MAX_TEXT_INPUT_BYTES, "give a scene file (TOML)")?;
        let text = String::from_utf8(bytes)
            .map_err(|e| Error::input(path, format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))?;
        if text.trim().is_empty() {
            return Err(Error::input(path, "empty scene: at least one [[species]] table is required"));
        }
        Scene::parse(&text, path)
    }

    /// Fills every default and derived value in (box size, dt, radii draws are not stored),
    /// checking each key. The result serializes to `scene.resolved.toml`.
    pub fn resolve(&self, file: &Path) -> Result<ResolvedScene> {
        let dir = file.parent().unwrap_or(Path::new("."));
        self.resolve_keys(dir).map_err(|e| Error::input(file, format!("{}: {}", e.key, e.message)))
    }

    fn resolve_keys(&self, scene_dir: &Path) -> std::result::Result<ResolvedScene, KeyError> {
        if self.species.is_empty() {
            return Err(KeyError::new("species", "at least one [[species]] table is required"));
        }
        if let Some(name) = &self.name {
            check_name(name)?;
        }
        let fluid = self.fluid.resolve()?;
        let brownian = self.brownian.resolve()?;
        let gravity = self.gravity.resolve()?;
        let contact = self.contact.resolve()?;
        let planar = self.domain.planar.unwrap_or(false);
        let species = self
            .species
            .iter()
            .enumerate()
            .map(|(i, s)| s.resolve(i))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        species::check_unique_names(&species)?;
        let domain = self.domain.resolve(&species, scene_dir)?;
        let species = species
            .iter()
            .enumerate()
            .map(|(i, s)| s.with_count(i, &domain))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        // Run, output and analysis depend on the step, which depends on every other section:
        // they are filled in below, in that order (the step rules do not read them).
        let mut resolved = ResolvedScene {
            name: self.name.clone().unwrap_or_else(|| "scene".to_string()),
            species,
            fluid,
            brownian,
            gravity,
            domain,
            contact,
            run: Run::default(),
            output: Output { checkpoint_interval_steps: 1 },
            chemistry: chemistry::ChemistrySection::default(),
            interactions: None,
            analysis: Analysis::default(),
        };
        interactions::fill_surface_sections(self, &mut resolved, scene_dir)?;
        let jkr = resolved.interactions.as_ref().and_then(|i| i.jkr.as_ref()).is_some_and(|j| j.enabled == Some(true));
        if resolved.contact.rolling == contact::RollingModel::ElasticPlastic && !jkr {
            return Err(KeyError::new(
                "contact.rolling",
                "= \"elastic_plastic\" needs JKR adhesion (interactions.jkr.enabled = true): its critical rolling moment 6 pi W R* xi_c needs the work of adhesion W",
            ));
        }
        resolved.run = self.run.resolve(&resolved)?;
        limits::check(&resolved)?;
        resolved.output = self.output.resolve(&resolved.run)?;
        let (interval, dt) = (resolved.run.output_interval, resolved.run.dt);
        resolved.analysis = self.analysis.clone().unwrap_or_default().resolve(planar, interval, dt)?;
        debug_assert!(planar == resolved.domain.planar);
        Ok(resolved)
    }

    /// The text of scene.resolved.toml: `resolved` (this scene as written, resolved) as TOML,
    /// then as comments the derived chemistry and interaction values and the time step's rule
    /// ([`TimeStepChoice::as_comment`]). `file` is the scene file, named in errors.
    pub fn resolved_text(&self, resolved: &ResolvedScene, file: &Path) -> Result<String> {
        let key_error = |e: KeyError| Error::input(file, format!("{}: {}", e.key, e.message));
        let (chemistry, interactions) = resolved.surface_interactions().map_err(key_error)?;
        let choice = self.run.time_step_choice(resolved).map_err(key_error)?;
        let toml = resolved.to_toml();
        let header = crate::provenance::Provenance::of(&toml, resolved.run.seed).header();
        Ok(header
            + &toml
            + &interactions::derived_values_as_comments(&chemistry, interactions.as_ref())
            + &choice.as_comment())
    }

    /// The scene as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scene always serializes")
    }

    /// The default output folder for this scene: `out/<name>`.
    pub fn default_output_dir(&self, scene_file: &Path) -> PathBuf {
        let stem = self
            .name
            .clone()
            .or_else(|| scene_file.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "scene".to_string());
        PathBuf::from("out").join(stem)
    }
}

impl ResolvedScene {
    /// The fluid and gravity particles move in.
    pub fn medium(&self) -> Medium {
        let gravity = self.gravity.enabled.then(|| {
            let g = self.gravity.acceleration;
            let mut g = Vec3::new(g[0], g[1], g[2]);
            if self.is_planar() {
                g.z = 0.0;
            }
            g
        });
        Medium { viscosity: self.fluid.viscosity, fluid_density: self.fluid.density, gravity }
    }

    /// Whether the scene is planar (motion in the z = 0 plane).
    pub fn is_planar(&self) -> bool {
        self.domain.planar
    }

    /// The scene as TOML text, every default written out: the keys of `scene.resolved.toml`,
    /// which [`Scene::parse`] reads back.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scene always serializes")
    }
}

/// A scene's `name` names its default out folder `out/<name>`: it must be one plain path
/// component (no separator, not `.` or `..`, no control character), so that the folder stays
/// inside `out/`. `--out DIR` places a run anywhere.
fn check_name(name: &str) -> std::result::Result<(), KeyError> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\'])
        && !name.chars().any(crate::error::is_control_or_bidi)
        && name.len() <= 200;
    if plain {
        return Ok(());
    }
    Err(KeyError::new(
        "name",
        format!(
            "is {name:?}, allowed: a plain name of 1 to 200 bytes (the default out folder out/<name>), without `/`, `\\`, control characters, or `.`/`..` alone; use --out DIR to write elsewhere"
        ),
    ))
}

/// One line from a TOML error: `line L, column C: message`.
fn describe_toml_error(e: &toml::de::Error, text: &str) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            // The line's key or table header names what is wrong (TOML's messages often do not);
            // nothing else of the line is quoted: the file may not be a scene at all.
            let source = key_of_line(text.lines().nth(line - 1).unwrap_or(""));
            if source.is_empty() {
                format!("line {line}, column {column}: {message}")
            } else {
                format!("line {line}, column {column} (`{source}`): {message}")
            }
        }
        None => message,
    }
}

/// The key (`a.b` of `a.b = ...`) or table header (`[a.b]`, `[[a]]`) of a TOML line, when it is
/// one of TOML's key characters only and at most 60 of them; otherwise empty. Values are never
/// quoted.
fn key_of_line(line: &str) -> String {
    let line = line.trim();
    let key = if line.starts_with('[') {
        match line.find(']') {
            Some(end) => &line[..end + if line[end + 1..].starts_with(']') { 2 } else { 1 }],
            None => "",
        }
    } else {
        line.split_once('=').map_or("", |(k, _)| k.trim_end())
    };
    let key_chars = |c: char| c.is_ascii_alphanumeric() || "_-.[]\" ".contains(c);
    if key.len() <= 60 && key.chars().all(key_chars) { key.to_string() } else { String::new() }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
