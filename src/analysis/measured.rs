//! What the analysis measures of one aggregate: its structure and its Go-chess surface. The io
//! layer writes these as the per-aggregate table (`crate::io::aggregate_table`).

use crate::analysis::structure::AggregateStructure;

/// Go-chess surface of one aggregate (README, "The Go-chess surface"); `None` until computed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SurfaceColumns {
    pub total_surface: Option<f64>,
    pub external_surface: Option<f64>,
    pub closed_pore_surface: Option<f64>,
    pub inaccessible_surface: Option<f64>,
    pub n_closed_pores: Option<usize>,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct AggregateRow {
    pub aggregate: u64,
    pub structure: AggregateStructure,
    pub surface: SurfaceColumns,
}

impl AggregateRow {
    /// A row with the structure filled and the surface empty.
    pub fn from_structure(aggregate: u64, structure: AggregateStructure) -> Self {
        AggregateRow {
            aggregate,
            structure,
            surface: SurfaceColumns::default(),
        }
    }
}
