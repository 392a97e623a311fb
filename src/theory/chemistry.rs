//! Solution chemistry: the Debye length from ionic strength, and a particle's zeta potential
//! from the pH (a measured table) or given directly.

use crate::constants::{AVOGADRO, BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY};

/// Debye parameter kappa (1/m) of a solution of ionic strength `ionic_strength_mol_per_l`
/// (I = (1/2) sum_i c_i z_i^2, mol/L), at `temperature` (K) in a medium of relative permittivity
/// `relative_permittivity`.
///
/// kappa^2 = 2 N_A e^2 (1000 I) / (eps_r eps_0 k_B T) (Israelachvili, Intermolecular and Surface
/// Forces, 3rd ed., eq. 14.36; 1000 converts mol/L to mol/m^3). The valence is already inside I:
/// for a symmetric z:z salt at concentration c, I = z^2 c (see [`symmetric_salt_ionic_strength`]).
/// Writing z^2 I here would count it twice.
pub fn debye_parameter(ionic_strength_mol_per_l: f64, temperature: f64, relative_permittivity: f64) -> f64 {
    let number_density_term = 2.0 * AVOGADRO * ELEMENTARY_CHARGE * ELEMENTARY_CHARGE * 1000.0 * ionic_strength_mol_per_l;
    (number_density_term / (relative_permittivity * VACUUM_PERMITTIVITY * BOLTZMANN * temperature)).sqrt()
}

/// Debye length 1/kappa (m); see [`debye_parameter`]. 0.304 nm / sqrt(I) in water at 25 C.
pub fn debye_length(ionic_strength_mol_per_l: f64, temperature: f64, relative_permittivity: f64) -> f64 {
    1.0 / debye_parameter(ionic_strength_mol_per_l, temperature, relative_permittivity)
}

/// Ionic strength (mol/L) of a symmetric z:z salt at concentration `concentration_mol_per_l`:
/// I = (1/2)(c z^2 + c z^2) = z^2 c.
pub fn symmetric_salt_ionic_strength(concentration_mol_per_l: f64, valence: u32) -> f64 {
    let z = valence as f64;
    z * z * concentration_mol_per_l
}

/// A measured zeta potential against pH, interpolated linearly between the points.
///
/// Outside the table's pH range the zeta is an error, not an extrapolation or a clamp: a
/// table's ends are where the measurement stopped, and the double layer is exponentially
/// sensitive to zeta, so the user must extend the table instead.
#[derive(Debug, Clone, PartialEq)]
pub struct ZetaTable {
    ph: Vec<f64>,
    zeta: Vec<f64>,
}

/// The default zeta(pH) table for microbial cells (representative, not one organism): the file
/// `data/zeta/microbial_cells.csv`, compiled into the binary so a run needs no data folder.
pub const MICROBIAL_CELLS_CSV: &str = include_str!("../../data/zeta/microbial_cells.csv");

impl ZetaTable {
    /// A table from (pH, zeta in V) points. The pH column must be strictly increasing, every
    /// value finite, and at least two points given.
    pub fn new(points: &[(f64, f64)]) -> Result<Self, String> {
        if points.len() < 2 {
            return Err(format!("a zeta table needs at least 2 (pH, zeta) points, got {}", points.len()));
        }
        for (k, &(ph, zeta)) in points.iter().enumerate() {
            if !ph.is_finite() || !zeta.is_finite() {
                return Err(format!("zeta table point {}: pH and zeta must be finite numbers", k + 1));
            }
            if k > 0 && ph <= points[k - 1].0 {
                return Err(format!(
                    "zeta table point {}: pH {} does not exceed the previous pH {}; the pH column must be strictly increasing",
                    k + 1,
                    ph,
                    points[k - 1].0
                ));
            }
        }
        Ok(ZetaTable { ph: points.iter().map(|p| p.0).collect(), zeta: points.iter().map(|p| p.1).collect() })
    }

    /// Parses a CSV table: lines starting with `#` are comments, then a header `pH,zeta_V`
    /// (case-insensitive), then one `pH,zeta` pair per line, zeta in volts.
    pub fn from_csv(text: &str) -> Result<Self, String> {
        let mut header_seen = false;
        let mut points = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if !header_seen {
                if fields.len() != 2 || !fields[0].eq_ignore_ascii_case("ph") || !fields[1].eq_ignore_ascii_case("zeta_v") {
                    return Err(format!("line {}: expected the header `pH,zeta_V`, found `{line}`", index + 1));
                }
                header_seen = true;
                continue;
            }
            if fields.len() != 2 {
                return Err(format!("line {}: expected two numbers `pH,zeta_V`, found `{line}`", index + 1));
            }
            let parse = |s: &str| s.parse::<f64>().map_err(|_| format!("line {}: `{s}` is not a number", index + 1));
            points.push((parse(fields[0])?, parse(fields[1])?));
        }
        if !header_seen {
            return Err("no header `pH,zeta_V` found".to_string());
        }
        ZetaTable::new(&points).map_err(|e| format!("{e} (data lines counted after the header)"))
    }

    /// The built-in representative table for microbial cells ([`MICROBIAL_CELLS_CSV`]).
    pub fn microbial_cells() -> Self {
        ZetaTable::from_csv(MICROBIAL_CELLS_CSV).expect("the compiled-in microbial zeta table is valid (tested)")
    }

    /// The pH range covered, (lowest, highest).
    pub fn ph_range(&self) -> (f64, f64) {
        (self.ph[0], self.ph[self.ph.len() - 1])
    }

    /// The (pH, zeta) points.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.ph.iter().copied().zip(self.zeta.iter().copied()).collect()
    }

    /// Zeta potential (V) at `ph`, linear between the bracketing points; an error outside the
    /// table's pH range.
    pub fn zeta_at(&self, ph: f64) -> Result<f64, String> {
        let (lo, hi) = self.ph_range();
        if !(ph >= lo && ph <= hi) {
            return Err(format!("pH {ph} is outside the zeta table's range [{lo}, {hi}]; extend the table"));
        }
        // Table points are returned exactly, not through the interpolation's round-off.
        let k = self.ph.partition_point(|&p| p < ph);
        if self.ph[k] == ph {
            return Ok(self.zeta[k]);
        }
        let (p0, p1) = (self.ph[k - 1], self.ph[k]);
        let (z0, z1) = (self.zeta[k - 1], self.zeta[k]);
        Ok(z0 + (z1 - z0) * (ph - p0) / (p1 - p0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn microbial_table_is_negative_at_neutral_ph_with_isoelectric_point_between_2_and_4() {
        let t = ZetaTable::microbial_cells();
        let z7 = t.zeta_at(7.0).unwrap();
        assert!((-0.040..=-0.010).contains(&z7), "zeta(7) = {z7}");
        let (lo, hi) = t.ph_range();
        let mut iep = None;
        let pts = t.points();
        for w in pts.windows(2) {
            if w[0].1 >= 0.0 && w[1].1 <= 0.0 && w[0].1 != w[1].1 {
                iep = Some(w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1));
            }
        }
        let iep = iep.expect("table crosses zero");
        assert!((2.0..=4.0).contains(&iep) && lo <= 2.0 && hi >= 9.0, "iep {iep}");
    }

    #[test]
    fn header_is_required() {
        assert!(ZetaTable::from_csv("7,-0.03\n8,-0.035\n").is_err());
    }
}
