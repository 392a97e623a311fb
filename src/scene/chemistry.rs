//! The `[chemistry]` scene section: solution conditions and each species' zeta potential.
//!
//! ```toml
//! [chemistry]
//! ionic_strength_mol_per_l = 0.01   # I = (1/2) sum c_i z_i^2, mol/L (the one non-SI key); default 0.01
//! pH = 7.0                          # default 7
//! valence = 1                       # counter-ion valence z of a symmetric electrolyte; default 1
//! relative_permittivity = 78.5      # of the medium; default 78.5 (water, 25 C)
//! [chemistry.species.cell]
//! zeta = -0.030                     # V, given directly; or:
//! # zeta_table = "builtin:microbial_cells"    # the default: representative microbial cells
//! # zeta_table = "zeta/my_strain.csv"         # a `pH,zeta_V` CSV, relative to the scene's folder
//! # zeta_table = [[3.0, -0.01], [7.0, -0.03]] # inline (pH, zeta in V) points
//! ```
//! A species with no entry takes its zeta from the built-in microbial table at the scene's pH.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{KeyError, check_range};
use crate::theory::chemistry::{ZetaTable, debye_length};
use crate::theory::dlvo::PairContext;
use crate::constants::WATER_RELATIVE_PERMITTIVITY;

/// Smallest ionic strength a scene may give, mol/L: that of pure water.
pub const MIN_IONIC_STRENGTH_MOL_PER_L: f64 = 1e-7;

/// Default ionic strength (mol/L): 10 mM, Debye length 3.0 nm in water at 25 C.
pub const DEFAULT_IONIC_STRENGTH_MOL_PER_L: f64 = 0.01;
/// Default pH.
pub const DEFAULT_PH: f64 = 7.0;
/// Default counter-ion valence.
pub const DEFAULT_VALENCE: u32 = 1;
/// Name of the built-in zeta table ([`crate::theory::chemistry::MICROBIAL_CELLS_CSV`]).
pub const BUILTIN_MICROBIAL_CELLS: &str = "builtin:microbial_cells";

/// Where a species' zeta(pH) table comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ZetaTableSource {
    /// `"builtin:microbial_cells"`, or a path (relative to the scene's folder) of a `pH,zeta_V` CSV.
    File(String),
    /// Inline (pH, zeta in V) points, pH strictly increasing.
    Points(Vec<[f64; 2]>),
}

/// One species' zeta potential: given, or from a table at the scene's pH.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesChemistry {
    /// Zeta potential (V), in [-0.3, 0.3]. Excludes `zeta_table`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeta: Option<f64>,
    /// zeta(pH) table; default the built-in microbial table when `zeta` is absent too.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeta_table: Option<ZetaTableSource>,
}

/// `[chemistry]` as written in the scene; every key optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChemistrySection {
    /// Ionic strength I = (1/2) sum_i c_i z_i^2 (mol/L), in (0, 5]; default 0.01.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ionic_strength_mol_per_l: Option<f64>,
    /// pH, in [0, 14]; default 7.
    #[serde(rename = "pH", alias = "ph", skip_serializing_if = "Option::is_none")]
    pub ph: Option<f64>,
    /// Counter-ion valence z (symmetric z:z electrolyte), 1 to 4; default 1. Enters the
    /// double-layer tanh(z e zeta/(4 k_B T)) factors; the Debye length needs only I.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub valence: Option<u32>,
    /// Relative permittivity of the medium, in [1, 200]; default 78.5 (water, 25 C).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_permittivity: Option<f64>,
    /// Per-species zeta, keyed by species name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub species: Option<BTreeMap<String, SpeciesChemistry>>,
}

/// The chemistry a run uses, with the derived values, for scene.resolved.toml.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedChemistry {
    pub ionic_strength_mol_per_l: f64,
    #[serde(rename = "pH")]
    pub ph: f64,
    pub valence: u32,
    pub relative_permittivity: f64,
    /// Temperature (K) the Debye length was computed at (from the scene's fluid).
    pub temperature_k: f64,
    /// Debye length 1/kappa (m).
    pub debye_length_m: f64,
    /// Zeta potential used per species (V).
    pub zeta_v: BTreeMap<String, f64>,
    /// Where each zeta came from: "given" or "table <source> at pH <pH>".
    pub zeta_source: BTreeMap<String, String>,
}

impl ResolvedChemistry {
    /// What a pair report of species `i` and `j` says of their chemistry: names, zetas, Debye
    /// length (both names must be this chemistry's species).
    pub fn pair_context(&self, i: &str, j: &str) -> PairContext {
        PairContext {
            species_i: i.to_string(),
            species_j: j.to_string(),
            zeta_i_v: self.zeta_v[i],
            zeta_j_v: self.zeta_v[j],
            debye_length_m: self.debye_length_m,
        }
    }
}

impl ChemistrySection {
    /// Checks every given key's range; the error names the key and the allowed range.
    pub fn validate(&self) -> Result<(), KeyError> {
        if let Some(i) = self.ionic_strength_mol_per_l {
            // From pure water (1e-7 mol/L of H+ and OH-: a Debye length of ~1 um) to brines.
            check_range("chemistry.ionic_strength_mol_per_l", i, MIN_IONIC_STRENGTH_MOL_PER_L, true, 5.0, "mol/L")?;
        }
        if let Some(ph) = self.ph {
            check_range("chemistry.pH", ph, 0.0, true, 14.0, "")?;
        }
        if let Some(z) = self.valence
            && !(1..=4).contains(&z) {
            return Err(KeyError::new("chemistry.valence", format!("is {z}, allowed an integer from 1 to 4")));
        }
        if let Some(e) = self.relative_permittivity {
            check_range("chemistry.relative_permittivity", e, 1.0, true, 200.0, "")?;
        }
        for (name, s) in self.species.iter().flatten() {
            let key = format!("chemistry.species.{name}");
            if s.zeta.is_some() && s.zeta_table.is_some() {
                return Err(KeyError::new(key, "give zeta or zeta_table, not both"));
            }
            if let Some(z) = s.zeta {
                check_range(&format!("{key}.zeta"), z, -0.3, true, 0.3, "V")?;
            }
            if let Some(ZetaTableSource::Points(points)) = &s.zeta_table {
                let pts: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
                ZetaTable::new(&pts).map_err(|e| KeyError::new(format!("{key}.zeta_table"), e))?;
                for (k, p) in pts.iter().enumerate() {
                    check_range(&format!("{key}.zeta_table[{k}][1]"), p.1, -0.3, true, 0.3, "V")?;
                }
            }
        }
        Ok(())
    }

    /// Debye length (m) at `temperature` (K) from this section's values or their defaults.
    pub fn debye_length(&self, temperature: f64) -> f64 {
        debye_length(
            self.ionic_strength_mol_per_l.unwrap_or(DEFAULT_IONIC_STRENGTH_MOL_PER_L),
            temperature,
            self.relative_permittivity.unwrap_or(WATER_RELATIVE_PERMITTIVITY),
        )
    }

    /// The section with every default filled in (for scene.resolved.toml): species without an
    /// entry among `species` get the built-in table.
    pub fn with_defaults(&self, species: &[&str]) -> ChemistrySection {
        let mut map = self.species.clone().unwrap_or_default();
        for name in species {
            let entry = map.entry(name.to_string()).or_default();
            if entry.zeta.is_none() && entry.zeta_table.is_none() {
                entry.zeta_table = Some(ZetaTableSource::File(BUILTIN_MICROBIAL_CELLS.to_string()));
            }
        }
        ChemistrySection {
            ionic_strength_mol_per_l: Some(self.ionic_strength_mol_per_l.unwrap_or(DEFAULT_IONIC_STRENGTH_MOL_PER_L)),
            ph: Some(self.ph.unwrap_or(DEFAULT_PH)),
            valence: Some(self.valence.unwrap_or(DEFAULT_VALENCE)),
            relative_permittivity: Some(self.relative_permittivity.unwrap_or(WATER_RELATIVE_PERMITTIVITY)),
            species: Some(map),
        }
    }

    /// The section with every zeta table file (other than the built-in one) read from `scene_dir`
    /// and written inline, checked like inline points: a resolved scene then reads no file, so it
    /// reruns and resumes from any folder.
    pub fn with_tables_inline(&self, scene_dir: &Path) -> Result<ChemistrySection, KeyError> {
        let mut inlined = self.clone();
        for (name, entry) in inlined.species.iter_mut().flat_map(|m| m.iter_mut()) {
            let Some(ZetaTableSource::File(path)) = &entry.zeta_table else { continue };
            if path.starts_with("builtin:") {
                continue;
            }
            let key = format!("chemistry.species.{name}.zeta_table");
            let table = load_table_file(path, scene_dir).map_err(|e| KeyError::new(&key, e))?;
            entry.zeta_table = Some(ZetaTableSource::Points(table.points().iter().map(|&(ph, z)| [ph, z]).collect()));
        }
        inlined.validate()?;
        Ok(inlined)
    }

    /// Validates, fills defaults and computes the Debye length at `temperature` (K) and each of
    /// `species`' zeta from built-in or inline tables (a table file is an error: read it first
    /// with [`ChemistrySection::with_tables_inline`], as resolution does). Errors name the key.
    pub fn resolve(&self, species: &[&str], temperature: f64) -> Result<ResolvedChemistry, KeyError> {
        self.validate()?;
        for name in self.species.iter().flat_map(|m| m.keys()) {
            if !species.contains(&name.as_str()) {
                return Err(KeyError::new(
                    format!("chemistry.species.{name}"),
                    format!("no species of that name (species: {})", species.join(", ")),
                ));
            }
        }
        let full = self.with_defaults(species);
        let ionic_strength = full.ionic_strength_mol_per_l.expect("filled");
        let ph = full.ph.expect("filled");
        let relative_permittivity = full.relative_permittivity.expect("filled");
        let mut zeta_v = BTreeMap::new();
        let mut zeta_source = BTreeMap::new();
        for name in species {
            let key = format!("chemistry.species.{name}");
            let entry = &full.species.as_ref().expect("filled")[*name];
            let (zeta, source) = match (&entry.zeta, &entry.zeta_table) {
                (Some(z), _) => (*z, "given".to_string()),
                (None, Some(src)) => {
                    let table_key = format!("{key}.zeta_table");
                    let (table, label) = load_table(src).map_err(|e| KeyError::new(&table_key, e))?;
                    let z = table
                        .zeta_at(ph)
                        .map_err(|e| KeyError::new(&table_key, format!("({label}) at chemistry.pH: {e}")))?;
                    (z, format!("table {label} at pH {ph}"))
                }
                (None, None) => unreachable!("with_defaults gives every species a source"),
            };
            zeta_v.insert(name.to_string(), zeta);
            zeta_source.insert(name.to_string(), source);
        }
        Ok(ResolvedChemistry {
            ionic_strength_mol_per_l: ionic_strength,
            ph,
            valence: full.valence.expect("filled"),
            relative_permittivity,
            temperature_k: temperature,
            debye_length_m: debye_length(ionic_strength, temperature, relative_permittivity),
            zeta_v,
            zeta_source,
        })
    }
}

/// The table of a built-in or inline source, with its label; a file source is an error: files
/// are read only by [`ChemistrySection::with_tables_inline`], so that a resolved scene reads none.
fn load_table(source: &ZetaTableSource) -> Result<(ZetaTable, String), String> {
    match source {
        ZetaTableSource::File(name) if name == BUILTIN_MICROBIAL_CELLS => Ok((ZetaTable::microbial_cells(), name.clone())),
        ZetaTableSource::File(name) if name.starts_with("builtin:") => {
            Err(format!("unknown built-in table `{name}` (available: {BUILTIN_MICROBIAL_CELLS})"))
        }
        ZetaTableSource::File(path) => {
            Err(format!("`{path}` is a file: its points are read when the scene is resolved (with_tables_inline)"))
        }
        ZetaTableSource::Points(points) => {
            let pts: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
            Ok((ZetaTable::new(&pts)?, "inline".to_string()))
        }
    }
}

/// A `pH,zeta_V` CSV table file, `path` relative to `scene_dir`.
fn load_table_file(path: &str, scene_dir: &Path) -> Result<ZetaTable, String> {
    let full = scene_dir.join(path);
    let text = crate::files::read_bounded_text(&full, crate::files::MAX_TEXT_INPUT_BYTES, "give a `pH,zeta_V` CSV table").map_err(|e| e.to_string())?;
    ZetaTable::from_csv(&text).map_err(|e| format!("{}: {e}", full.display()))
}
