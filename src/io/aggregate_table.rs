//! The per-aggregate table (`flocdem analyze`, `DIR/aggregates.csv`): one row per aggregate with
//! the columns README lists ("Analysis of particle files"), in the particle file's own length unit.
//!
//! Columns, in order: `aggregate, n_particles, radius_of_gyration, equivalent_diameter,
//! longest_dimension, coordination_number, fractal_dimension, total_surface, external_surface,
//! closed_pore_surface, inaccessible_surface, n_closed_pores, radius_of_gyration_with_primaries,
//! fractal_prefactor, fractal_dimension_correlation_integral, fractal_dimension_mass_radius,
//! fractal_dimension_gyration, fractal_dimension_even_cuts`. `fractal_dimension` and
//! `fractal_prefactor` are the sub-cluster fit ([`crate::analysis::fractal::subcluster_dimension`]);
//! the last four are the other per-aggregate estimators, kept for comparison.
//! `radius_of_gyration` is that of the solid-weighted centres (weights r^3 in 3D, r^2 in 2D,
//! without the particles' own gyration); `radius_of_gyration_with_primaries` adds it (3/5 r^2
//! per sphere, 1/2 r^2 per disc). Undefined values (a fractal dimension of a small aggregate,
//! surface columns not computed) are empty cells, never NaN. Surfaces are perimeters in 2D and
//! areas in 3D.
//!
//! To add a column (e.g. `t_s` for time series): add a field, its name in [`COLUMNS`] and its
//! cell in [`row_cells`] (and the field in [`AggregateRow`]).

use std::io::Write;
use std::path::Path;

use crate::analysis::measured::AggregateRow;
use crate::error::Error;

/// Column names, in file order.
pub const COLUMNS: [&str; 18] = [
    "aggregate",
    "n_particles",
    "radius_of_gyration",
    "equivalent_diameter",
    "longest_dimension",
    "coordination_number",
    "fractal_dimension",
    "total_surface",
    "external_surface",
    "closed_pore_surface",
    "inaccessible_surface",
    "n_closed_pores",
    "radius_of_gyration_with_primaries",
    "fractal_prefactor",
    "fractal_dimension_correlation_integral",
    "fractal_dimension_mass_radius",
    "fractal_dimension_gyration",
    "fractal_dimension_even_cuts",
];

/// A number as a cell: shortest round-trip decimal; empty when absent or not finite.
fn real(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => String::new(),
    }
}

/// The cells of `row` in [`COLUMNS`] order.
pub fn row_cells(row: &AggregateRow) -> Vec<String> {
    let s = &row.structure;
    let f = &row.surface;
    vec![
        row.aggregate.to_string(),
        s.n_particles.to_string(),
        real(Some(s.radius_of_gyration)),
        real(Some(s.equivalent_diameter)),
        real(Some(s.longest_dimension)),
        real(Some(s.coordination_number)),
        real(s.fractal_dimension),
        real(f.total_surface),
        real(f.external_surface),
        real(f.closed_pore_surface),
        real(f.inaccessible_surface),
        f.n_closed_pores.map(|n| n.to_string()).unwrap_or_default(),
        real(Some(s.radius_of_gyration_with_primaries)),
        real(s.fractal_prefactor),
        real(s.fractal_dimension_correlation_integral),
        real(s.fractal_dimension_mass_radius),
        real(s.fractal_dimension_gyration),
        real(s.fractal_dimension_even_cuts),
    ]
}

/// Writes the table (header and rows) to `out`.
pub fn write_aggregate_rows(out: impl Write, rows: &[AggregateRow]) -> std::io::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(COLUMNS)?;
    for row in rows {
        w.write_record(row_cells(row))?;
    }
    w.flush()
}

/// Writes the table to `path` whole or not at all: into a temporary file in the same folder,
/// renamed over `path` once complete.
pub fn write_aggregate_table(path: &Path, rows: &[AggregateRow]) -> Result<(), Error> {
    crate::files::write_atomically_with(path, |f| write_aggregate_rows(f, rows))
}


/// `aggregates.csv` of a run: `t_s`, the [`COLUMNS`], then `primary_surface` (the aggregate's
/// particles as isolated circles or spheres: sum of 2 pi r or 4 pi r^2), one row per aggregate
/// per analysis time, each row flushed as it is written.
pub struct StreamedAggregateTable {
    csv: crate::io::timeseries::StreamedCsv,
}

impl StreamedAggregateTable {
    fn header() -> Vec<&'static str> {
        let mut header = vec!["t_s"];
        header.extend(COLUMNS);
        header.push("primary_surface");
        header
    }

    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self, Error> {
        Ok(Self { csv: crate::io::timeseries::StreamedCsv::create(path, &Self::header())? })
    }

    /// Reopens `path` for a resumed run, keeping its first `rows` records.
    pub fn resume(path: &Path, rows: usize) -> Result<Self, Error> {
        Ok(Self { csv: crate::io::timeseries::StreamedCsv::resume(path, &Self::header(), rows)? })
    }

    /// Records written after the header.
    pub fn rows(&self) -> usize {
        self.csv.rows()
    }

    /// Appends the row of one aggregate at time `t_s`.
    pub fn append(&mut self, t_s: f64, row: &AggregateRow, primary_surface: f64) -> Result<(), Error> {
        let mut cells = vec![crate::io::timeseries::format_value(t_s)];
        cells.extend(row_cells(row));
        cells.push(real(Some(primary_surface)));
        self.csv.append_cells(&cells)
    }
}
