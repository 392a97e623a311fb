//! The `[interactions]` scene section: which surface forces act and their parameters.
//!
//! ```toml
//! [interactions]
//! force_tolerance = 1.35e-15    # N; pairs whose |F| stays below it are not evaluated.
//!                               # Default 1e-3 k_B T per Debye length.
//! [interactions.vdw]
//! enabled = true                # default true
//! hamaker_constant = 1e-20      # J, in (0, 1e-18]; default 1e-20 (bacteria in water: 1e-21 to 1e-20)
//! [interactions.edl]
//! enabled = true                # default true; zetas and Debye length from [chemistry]
//! [interactions.jkr]
//! enabled = true                # default true
//! zone = "continuous"           # "continuous" (default) or "fixed"; default "fixed" when
//!                               # cutoff_gap is given
//! cutoff_gap = 4e-9             # m, "fixed" zone only: h_c below which JKR replaces vdW, in
//!                               # (0, 1e-7]; default 4e-9 (the reference study's zone)
//! work_of_adhesion = 1e-3       # J/m^2, in (0, 1]; default: "continuous" zone: A/(12 pi D0^2)
//!                               # (Israelachvili 3rd ed. sec. 13.6, W = 2 gamma, D0 = 0.165 nm);
//!                               # "fixed" zone: the W continuous with vdW at h_c for each pair
//! ```
//!
//! The "continuous" zone puts h_c, per species pair (nominal radii), where the JKR pull-off
//! force (3/2) pi R* W equals |F_vdW(h)| (about 0.19 nm for the default W): JKR then replaces
//! only the singular part of van der Waals and leaves the DLVO barrier as it is. It needs vdW on.

use serde::{Deserialize, Serialize};

use std::path::Path;

use super::chemistry::ResolvedChemistry;
use super::{KeyError, ResolvedScene, Scene, check_range};
use crate::theory::dlvo::{Attraction, DlvoPair, cutoff_gap, default_force_tolerance};
use crate::theory::edl::DoubleLayer;
use crate::theory::jkr::{AdhesionZone, AdhesiveVdw, DEFAULT_CUTOFF_GAP, WorkOfAdhesion};
use crate::timestep::interaction::{DEFAULT_ACCESSIBLE_ENERGY_KT, auto_time_step};
use crate::theory::vdw::VanDerWaals;

/// Default Hamaker constant (J): the upper end of the range for bacteria in water.
pub const DEFAULT_HAMAKER_CONSTANT: f64 = 1e-20;

/// `[interactions.vdw]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VdwSection {
    /// Default true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    /// Hamaker constant A (J), in (0, 1e-18]; default 1e-20.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hamaker_constant: Option<f64>,
}

/// `[interactions.edl]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EdlSection {
    /// Default true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
}

/// `[interactions.jkr]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JkrSection {
    /// Default true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    /// Adhesion zone, "continuous" or "fixed"; default "continuous", or "fixed" when
    /// `cutoff_gap` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zone: Option<String>,
    /// Gap h_c (m) below which JKR replaces van der Waals, in (0, 1e-7]: the "fixed" zone only;
    /// default 4e-9.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cutoff_gap: Option<f64>,
    /// Work of adhesion W (J/m^2), in (0, 1]; default: A/(12 pi D0^2) in the "continuous" zone,
    /// the W continuous with vdW at h_c in the "fixed" zone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work_of_adhesion: Option<f64>,
}

/// `[interactions]` as written in the scene.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionsSection {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vdw: Option<VdwSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edl: Option<EdlSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jkr: Option<JkrSection>,
    /// Force (N) below which a pair is beyond the cutoff, in (0, 1e-6]; default 1e-3 k_B T per
    /// Debye length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_tolerance: Option<f64>,
}

/// A species as the interaction resolve step needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeciesRadii {
    pub name: String,
    /// Nominal (mean) radius (m): the W and profile recorded use it.
    pub radius_m: f64,
    /// Largest radius (m) in the species: the cutoff uses it, since forces grow with radius.
    pub max_radius_m: f64,
}

/// The interaction law of one species pair and its recorded values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedPair {
    pub species_i: String,
    pub species_j: String,
    /// JKR work of adhesion in effect at the nominal radii (J/m^2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work_of_adhesion_j_per_m2: Option<f64>,
    /// JKR gap h_c of this pair (m): given ("fixed" zone) or at the nominal radii ("continuous").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jkr_cutoff_gap_m: Option<f64>,
    /// Gap (m) beyond which the pair is not evaluated (largest radii); absent if no model is on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cutoff_gap_m: Option<f64>,
    /// The law the engine evaluates.
    #[serde(skip)]
    pub law: DlvoPair,
}

/// The interactions a run uses, for the engine and scene.resolved.toml.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedInteractions {
    pub vdw_enabled: bool,
    pub hamaker_constant_j: f64,
    pub edl_enabled: bool,
    pub jkr_enabled: bool,
    /// "continuous" or "fixed" (each pair's h_c is in its `jkr_cutoff_gap_m`).
    pub jkr_zone: String,
    /// "given", "hamaker_surface_energy" or "continuous_with_vdw".
    pub work_of_adhesion_source: String,
    pub force_tolerance_n: f64,
    /// One entry per unordered species pair (i <= j), in [`pair_index`] order.
    pub pairs: Vec<ResolvedPair>,
}

/// Index into [`ResolvedInteractions::pairs`] of species `i` and `j` among `n` species.
pub fn pair_index(i: usize, j: usize, n: usize) -> usize {
    let (a, b) = if i <= j { (i, j) } else { (j, i) };
    a * n - a * (a + 1) / 2 + b
}

impl InteractionsSection {
    fn vdw_enabled(&self) -> bool {
        self.vdw.as_ref().and_then(|v| v.enabled).unwrap_or(true)
    }
    fn edl_enabled(&self) -> bool {
        self.edl.as_ref().and_then(|v| v.enabled).unwrap_or(true)
    }
    fn jkr_enabled(&self) -> bool {
        self.jkr.as_ref().and_then(|v| v.enabled).unwrap_or(true)
    }
    /// The adhesion zone: as written, else "fixed" when `cutoff_gap` is given, else "continuous".
    fn jkr_zone(&self) -> Result<AdhesionZone, KeyError> {
        let jkr = self.jkr.as_ref();
        match jkr.and_then(|j| j.zone.as_deref()) {
            Some("continuous") => Ok(AdhesionZone::Continuous),
            Some("fixed") => Ok(AdhesionZone::Fixed),
            Some(other) => Err(KeyError::new(
                "interactions.jkr.zone",
                format!("`{other}`: allowed are \"continuous\" (h_c where the JKR pull-off force meets van der Waals; the default) and \"fixed\" (h_c = cutoff_gap, default 4e-9 m)"),
            )),
            None if jkr.is_some_and(|j| j.cutoff_gap.is_some()) => Ok(AdhesionZone::Fixed),
            None => Ok(AdhesionZone::Continuous),
        }
    }

    /// Checks ranges and consistency; the message names the key and what is allowed.
    pub fn validate(&self) -> Result<(), KeyError> {
        if let Some(a) = self.vdw.as_ref().and_then(|v| v.hamaker_constant) {
            check_range("interactions.vdw.hamaker_constant", a, 0.0, false, 1e-18, "J")?;
        }
        if let Some(j) = &self.jkr {
            if let Some(h) = j.cutoff_gap {
                check_range("interactions.jkr.cutoff_gap", h, 0.0, false, 1e-7, "m")?;
            }
            if let Some(w) = j.work_of_adhesion {
                check_range("interactions.jkr.work_of_adhesion", w, 0.0, false, 1.0, "J/m^2")?;
            }
        }
        let zone = self.jkr_zone()?;
        if zone == AdhesionZone::Continuous && self.jkr.as_ref().is_some_and(|j| j.cutoff_gap.is_some()) {
            return Err(KeyError::new(
                "interactions.jkr.cutoff_gap",
                "not allowed with zone = \"continuous\" (h_c follows from the work of adhesion there); to give h_c write zone = \"fixed\"",
            ));
        }
        if self.jkr_enabled() && !self.vdw_enabled() && zone == AdhesionZone::Continuous {
            return Err(KeyError::new(
                "interactions.jkr.zone",
                "\"continuous\" (the default) needs interactions.vdw.enabled = true (h_c is where the JKR force meets van der Waals); with vdW off write zone = \"fixed\" and a work_of_adhesion",
            ));
        }
        if self.jkr_enabled()
            && !self.vdw_enabled()
            && self.jkr.as_ref().and_then(|j| j.work_of_adhesion).is_none()
        {
            return Err(KeyError::new(
                "interactions.jkr.work_of_adhesion",
                "required when interactions.vdw.enabled = false (the default W is the one continuous with van der Waals)",
            ));
        }
        if let Some(f) = self.force_tolerance {
            check_range("interactions.force_tolerance", f, 0.0, false, 1e-6, "N")?;
        }
        Ok(())
    }

    /// The section with every default filled in (for scene.resolved.toml): the zone always,
    /// `cutoff_gap` in the "fixed" zone only. A work of adhesion left to its default stays absent
    /// (its source follows from the zone; the resolved pairs record its value).
    /// `temperature` (K) and `debye_length` (m) give the default force tolerance. Validated
    /// sections only.
    pub fn with_defaults(&self, temperature: f64, debye_length: f64) -> InteractionsSection {
        let jkr = self.jkr.clone().unwrap_or_default();
        let zone = self.jkr_zone().unwrap_or(AdhesionZone::Continuous);
        InteractionsSection {
            vdw: Some(VdwSection {
                enabled: Some(self.vdw_enabled()),
                hamaker_constant: Some(
                    self.vdw.as_ref().and_then(|v| v.hamaker_constant).unwrap_or(DEFAULT_HAMAKER_CONSTANT),
                ),
            }),
            edl: Some(EdlSection { enabled: Some(self.edl_enabled()) }),
            jkr: Some(JkrSection {
                enabled: Some(self.jkr_enabled()),
                zone: Some(zone.name().to_string()),
                cutoff_gap: (zone == AdhesionZone::Fixed).then(|| jkr.cutoff_gap.unwrap_or(DEFAULT_CUTOFF_GAP)),
                work_of_adhesion: jkr.work_of_adhesion,
            }),
            force_tolerance: Some(
                self.force_tolerance
                    .unwrap_or_else(|| default_force_tolerance(temperature, debye_length)),
            ),
        }
    }

    /// Validates, fills defaults and builds the law of every species pair, with its cutoff gap
    /// and work of adhesion. `chemistry` must be resolved for the same `species`.
    pub fn resolve(&self, chemistry: &ResolvedChemistry, species: &[SpeciesRadii]) -> Result<ResolvedInteractions, KeyError> {
        self.validate()?;
        let full = self.with_defaults(chemistry.temperature_k, chemistry.debye_length_m);
        let vdw_section = full.vdw.as_ref().expect("filled");
        let jkr_section = full.jkr.as_ref().expect("filled");
        let hamaker = vdw_section.hamaker_constant.expect("filled");
        let (vdw_on, edl_on, jkr_on) = (self.vdw_enabled(), self.edl_enabled(), self.jkr_enabled());
        let zone = self.jkr_zone()?;
        let work = match (jkr_section.work_of_adhesion, zone) {
            (Some(w), _) => WorkOfAdhesion::Given(w),
            (None, AdhesionZone::Continuous) => WorkOfAdhesion::HamakerSurfaceEnergy,
            (None, AdhesionZone::Fixed) => WorkOfAdhesion::ContinuousWithVdw,
        };
        let tolerance = full.force_tolerance.expect("filled");
        let kappa = 1.0 / chemistry.debye_length_m;
        let vdw = vdw_on.then(|| VanDerWaals::new(hamaker));
        // The attraction of a species pair at its nominal radii (the continuous zone's h_c
        // depends on them, by O(h_c/R)).
        let attraction_of = |ri: f64, rj: f64| -> Option<Attraction> {
            if !jkr_on {
                return vdw.map(Attraction::Vdw);
            }
            Some(Attraction::Adhesive(match (zone, vdw) {
                (AdhesionZone::Continuous, Some(v)) => AdhesiveVdw::continuous(v, work, ri, rj),
                _ => AdhesiveVdw::fixed(vdw, jkr_section.cutoff_gap.unwrap_or(DEFAULT_CUTOFF_GAP), work),
            }))
        };
        let mut pairs = Vec::new();
        for (i, si) in species.iter().enumerate() {
            for sj in &species[i..] {
                let zeta = |s: &SpeciesRadii| {
                    chemistry.zeta_v.get(&s.name).copied().ok_or_else(|| {
                        KeyError::new(format!("chemistry.species.{}", s.name), "no resolved zeta for this species")
                    })
                };
                let double_layer = if edl_on {
                    Some(DoubleLayer::new(
                        zeta(si)?,
                        zeta(sj)?,
                        chemistry.valence,
                        kappa,
                        chemistry.relative_permittivity,
                        chemistry.temperature_k,
                    ))
                } else {
                    None
                };
                let attraction = attraction_of(si.radius_m, sj.radius_m);
                let law = DlvoPair { attraction, double_layer };
                let work_of_adhesion_j_per_m2 = match attraction {
                    Some(Attraction::Adhesive(a)) => Some(a.work_of_adhesion(si.radius_m, sj.radius_m)),
                    _ => None,
                };
                pairs.push(ResolvedPair {
                    species_i: si.name.clone(),
                    species_j: sj.name.clone(),
                    work_of_adhesion_j_per_m2,
                    jkr_cutoff_gap_m: attraction.and_then(|a| a.jkr_cutoff_gap()),
                    cutoff_gap_m: cutoff_gap(&law, si.max_radius_m, sj.max_radius_m, tolerance),
                    law,
                });
            }
        }
        Ok(ResolvedInteractions {
            vdw_enabled: vdw_on,
            hamaker_constant_j: hamaker,
            edl_enabled: edl_on,
            jkr_enabled: jkr_on,
            jkr_zone: zone.name().to_string(),
            work_of_adhesion_source: work.name().to_string(),
            force_tolerance_n: tolerance,
            pairs,
        })
    }
}

/// Validates `[chemistry]` and `[interactions]` of `scene` and writes them, defaults filled in,
/// into `resolved` (whose species and fluid are already resolved). Zeta table files are read
/// here, relative to `scene_dir`, and written inline, so that the resolved scene reads no file.
pub(super) fn fill_surface_sections(scene: &Scene, resolved: &mut ResolvedScene, scene_dir: &Path) -> Result<(), KeyError> {
    let chemistry = scene.chemistry.clone().unwrap_or_default();
    chemistry.validate()?;
    let names: Vec<&str> = resolved.species.iter().filter_map(|s| s.name.as_deref()).collect();
    for name in chemistry.species.iter().flat_map(|m| m.keys()) {
        if !names.contains(&name.as_str()) {
            return Err(KeyError::new(
                format!("chemistry.species.{name}"),
                format!("no species of that name (species: {})", names.join(", ")),
            ));
        }
    }
    let temperature = resolved.fluid.temperature;
    if let Some(section) = &scene.interactions {
        section.validate()?;
        resolved.interactions = Some(section.with_defaults(temperature, chemistry.debye_length(temperature)));
    }
    resolved.chemistry = chemistry.with_defaults(&names).with_tables_inline(scene_dir)?;
    Ok(())
}

impl ResolvedScene {
    /// The species as the interactions need them: name, mean radius, largest radius.
    pub fn species_radii(&self) -> Vec<SpeciesRadii> {
        self.species
            .iter()
            .enumerate()
            .map(|(i, s)| SpeciesRadii {
                name: s.name.clone().unwrap_or_else(|| format!("species{i}")),
                radius_m: s.radius.moment(1),
                max_radius_m: s.radius.upper_bound(),
            })
            .collect()
    }

    /// Resolved chemistry (Debye length, each species' zeta, from the inline tables) and, if
    /// the scene has `[interactions]`, every species pair's law and cutoff.
    pub fn surface_interactions(&self) -> Result<(ResolvedChemistry, Option<ResolvedInteractions>), KeyError> {
        let species = self.species_radii();
        let names: Vec<&str> = species.iter().map(|s| s.name.as_str()).collect();
        let chemistry = self.chemistry.resolve(&names, self.fluid.temperature)?;
        let interactions = match &self.interactions {
            Some(section) => Some(section.resolve(&chemistry, &species)?),
            None => None,
        };
        Ok((chemistry, interactions))
    }
}

/// What surface forces a run of a resolved scene has, in one line for the start of a run and
/// for `flocdem dlvo`. Without `[interactions]` none act, whatever `[chemistry]` says; the line
/// says so, naming `[chemistry]` when `chemistry_written` (the scene as written has one).
pub fn surface_forces_description(
    chemistry: &ResolvedChemistry,
    interactions: Option<&ResolvedInteractions>,
    chemistry_written: bool,
) -> String {
    let Some(i) = interactions else {
        let cause = if chemistry_written {
            "[chemistry] is set, but the scene has no [interactions] table"
        } else {
            "the scene has no [interactions] table"
        };
        return format!(
            "surface forces: none: {cause}, so no van der Waals, double-layer or JKR force acts (add [interactions] to switch them on; each model is then on unless `enabled = false`)"
        );
    };
    let mut on = Vec::new();
    if i.vdw_enabled {
        on.push(format!("vdW A = {:e} J", i.hamaker_constant_j));
    }
    if i.edl_enabled {
        let zetas: Vec<String> = chemistry.zeta_v.iter().map(|(name, z)| format!("{name} {z:.4} V")).collect();
        on.push(format!("EDL zeta {}, Debye length {:.3e} m", zetas.join(", "), chemistry.debye_length_m));
    }
    if i.jkr_enabled {
        let w: Vec<String> = i.pairs.iter().filter_map(|p| p.work_of_adhesion_j_per_m2).map(|w| format!("{w:.3e}")).collect();
        let w = if w.is_empty() { String::new() } else { format!(", W = {} J/m^2 ({})", w.join("/"), i.work_of_adhesion_source) };
        let mut gaps: Vec<String> = Vec::new();
        for g in i.pairs.iter().filter_map(|p| p.jkr_cutoff_gap_m) {
            let g = format!("{g:.3e}");
            if !gaps.contains(&g) {
                gaps.push(g);
            }
        }
        on.push(format!("JKR zone {}, cutoff gap {} m{w}", i.jkr_zone, gaps.join("/")));
    }
    if on.is_empty() {
        "surface forces: none ([interactions] is present, every model has `enabled = false`)".to_string()
    } else {
        format!("surface forces: {}", on.join("; "))
    }
}

/// The derived values (Debye length, zetas, W, cutoffs) as TOML comment lines, to append to
/// scene.resolved.toml: recorded for the reader, while the file still loads as a scene (the
/// values follow from its keys).
pub fn derived_values_as_comments(chemistry: &ResolvedChemistry, interactions: Option<&ResolvedInteractions>) -> String {
    #[derive(Serialize)]
    struct Derived<'a> {
        chemistry: &'a ResolvedChemistry,
        #[serde(skip_serializing_if = "Option::is_none")]
        interactions: Option<&'a ResolvedInteractions>,
    }
    #[derive(Serialize)]
    struct Root<'a> {
        derived: Derived<'a>,
    }
    let text = toml::to_string(&Root { derived: Derived { chemistry, interactions } }).expect("plain data serializes");
    let mut out = String::from("\n# Derived from the keys above (not read back):\n");
    for line in text.lines() {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// The `auto` time step the surface forces allow (s): the smallest
/// [`crate::timestep::interaction::auto_time_step`] over every species pair, each evaluated at the
/// smallest, mean and largest radius of both species with Stokes friction 6 pi mu r, and
/// `fraction` of the interaction length per step, at every gap (`committed_capture` None) or at
/// the gaps whose outcome is open (Some(p): see `auto_time_step`). `None` when no surface force
/// acts. Resolved scenes only; the engine takes the minimum of this and its own rule.
pub fn interaction_time_step(
    scene: &ResolvedScene,
    interactions: &ResolvedInteractions,
    fraction: f64,
    committed_capture: Option<f64>,
) -> Option<f64> {
    let (viscosity, temperature) = (scene.fluid.viscosity, scene.fluid.temperature);
    let n = scene.species.len();
    let radii: Vec<[f64; 3]> =
        scene.species.iter().map(|s| [s.radius.lower_bound(), s.radius.moment(1), s.radius.upper_bound()]).collect();
    let gamma = |r: f64| 6.0 * std::f64::consts::PI * viscosity * r;
    let mut best: Option<f64> = None;
    for i in 0..n {
        for j in i..n {
            let pair = &interactions.pairs[pair_index(i, j, n)];
            let Some(cut) = pair.cutoff_gap_m else { continue };
            for &ri in &radii[i] {
                for &rj in &radii[j] {
                    let dt = auto_time_step(
                        &pair.law,
                        ri,
                        rj,
                        gamma(ri),
                        gamma(rj),
                        temperature,
                        fraction,
                        cut,
                        DEFAULT_ACCESSIBLE_ENERGY_KT,
                        committed_capture,
                    );
                    if let Some(dt) = dt {
                        best = Some(best.map_or(dt, |b: f64| b.min(dt)));
                    }
                }
            }
        }
    }
    best
}
