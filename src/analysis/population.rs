//! The aggregate population of one snapshot: every aggregate's structure and Go-chess surface,
//! and the totals a run records over time (count, sizes, coordination, ensemble fractal
//! dimension, surfaces as sums and as fractions of the primary particles' surface).
//!
//! Two levels of cost: [`label_particles`] (contacts and union-find through a cell grid, about
//! linear in N) serves every snapshot's VTK labels; [`analyse`] adds structure and surface per
//! aggregate and runs only at analysis times.

use rayon::prelude::*;
use crate::analysis::aggregates::{Aggregate, find_aggregates};
use crate::analysis::fractal::{MassRadiusFit, fit_mass_radius};
use crate::analysis::structure::measure_aggregate;
use crate::analysis::surface::section::{self, Axis};
use crate::analysis::surface::surface_of_aggregate;
use crate::analysis::surface::trace2d::surface_2d;
use crate::error::Result;
use crate::analysis::measured::{AggregateRow, SurfaceColumns};
use crate::geom::Dim;
use crate::snapshot::ParticleSet;
use std::f64::consts::PI;

/// How a population is measured.
#[derive(Debug, Clone, PartialEq)]
pub struct PopulationSettings {
    /// Go-chess probe radius, in the set's length unit.
    pub probe_radius: f64,
    /// Relative contact gap ([`crate::analysis::aggregates::find_contacts`]).
    pub contact_tolerance: f64,
    /// Whether to compute the Go-chess surface.
    pub surface: bool,
    /// Smallest aggregate in the ensemble mass-radius fit.
    pub fit_min_particles: usize,
    /// 3D sets: 2D sections traced per aggregate.
    pub sections: Vec<SectionSpec>,
}

/// A 2D section of 3D aggregates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SectionSpec {
    /// The plane `axis = centroid + offset`.
    Slice { axis: Axis, offset: f64 },
    /// The shadow along `axis`.
    Projection { axis: Axis },
}

/// Aggregates of a set with per-particle labels and coordination numbers (for snapshots).
#[derive(Debug, Clone, PartialEq)]
pub struct Labelled {
    pub aggregates: Vec<Aggregate>,
    /// Aggregate label of each particle, in set order.
    pub labels: Vec<u64>,
    /// Number of touching neighbours of each particle.
    pub coordination: Vec<f64>,
}

/// Finds the aggregates of `set` and labels every particle with its aggregate and contact count.
pub fn label_particles(set: &ParticleSet, contact_tolerance: f64) -> Result<Labelled> {
    let aggregates = find_aggregates(set, contact_tolerance)?;
    let mut labels = vec![0u64; set.len()];
    let mut coordination = vec![0.0; set.len()];
    for a in &aggregates {
        for &i in &a.members {
            labels[i] = a.label;
        }
        for c in &a.contacts {
            coordination[a.members[c.a]] += 1.0;
            coordination[a.members[c.b]] += 1.0;
        }
    }
    Ok(Labelled { aggregates, labels, coordination })
}

/// The surface of one aggregate in one 2D section of it.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionRow {
    pub aggregate: u64,
    /// `slice z=OFFSET` or `projection z`.
    pub section: String,
    /// Circles in the section.
    pub n_circles: usize,
    pub total_surface: f64,
    pub external_surface: f64,
    pub closed_pore_surface: f64,
    pub inaccessible_surface: f64,
    pub n_closed_pores: usize,
}

/// Sums over the population at one time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PopulationTotals {
    pub n_particles: usize,
    pub n_aggregates: usize,
    /// Number-mean aggregate size, particles.
    pub mean_size: f64,
    pub largest_size: usize,
    /// 2 (contacts) / (particles), over every particle (monomers count as 0).
    pub mean_coordination_number: f64,
    /// Ensemble fit N = k_f (R_g/a)^D_f; `None` with fewer than 3 aggregates of distinct sizes
    /// above the minimum.
    pub mass_radius: Option<MassRadiusFit>,
    /// Primary particles' surface: sum of 2 pi r (2D) or 4 pi r^2 (3D).
    pub primary_surface: f64,
    /// Go-chess sums (`None` when the surface is off).
    pub total_surface: Option<f64>,
    pub external_surface: Option<f64>,
    pub closed_pore_surface: Option<f64>,
    pub n_closed_pores: Option<usize>,
}

impl PopulationTotals {
    /// `value / primary_surface`.
    pub fn fraction(&self, value: Option<f64>) -> Option<f64> {
        // `+ 0.0` turns a sum of negative zeros into 0 (no "-0" in outputs).
        value.filter(|_| self.primary_surface > 0.0).map(|v| v / self.primary_surface + 0.0)
    }
}

/// Each particle's share of its aggregate's Go-chess surface, in set order: perimeters in 2D,
/// areas in 3D. Summed over an aggregate's members, each gives that aggregate's value
/// (`tests/pipeline.rs`, `per_particle_surface_in_vtp_sums_to_aggregates_csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSurfaces {
    pub external: Vec<f64>,
    pub closed_pore: Vec<f64>,
    /// Surface not inside another particle (`r_p = 0`).
    pub total: Vec<f64>,
}

impl ParticleSurfaces {
    fn zeros(n: usize) -> Self {
        Self { external: vec![0.0; n], closed_pore: vec![0.0; n], total: vec![0.0; n] }
    }

    pub fn len(&self) -> usize {
        self.external.len()
    }

    pub fn is_empty(&self) -> bool {
        self.external.is_empty()
    }
}

/// The analysed population of one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct Population {
    pub dim: Dim,
    pub labelled: Labelled,
    /// Per-particle surface (`None` when the surface is off).
    pub particle_surfaces: Option<ParticleSurfaces>,
    /// One row per aggregate, in label order.
    pub rows: Vec<AggregateRow>,
    /// Primary particles' surface per aggregate, in the order of `rows`.
    pub primary_surface: Vec<f64>,
    pub sections: Vec<SectionRow>,
    pub totals: PopulationTotals,
}

/// Surface of one isolated primary particle: 2 pi r (perimeter) in 2D, 4 pi r^2 in 3D.
pub fn primary_surface(dim: Dim, r: f64) -> f64 {
    match dim {
        Dim::Two => 2.0 * PI * r,
        Dim::Three => 4.0 * PI * r * r,
    }
}

/// Structure and surface of every aggregate of `labelled` (found on `set`).
pub fn analyse(set: &ParticleSet, labelled: Labelled, settings: &PopulationSettings) -> Population {
    let dim = set.dim;
    // Each aggregate on its own (in parallel), then gathered in label order.
    let measured: Vec<_> = labelled
        .aggregates
        .par_iter()
        .map(|a| {
            let mut row = AggregateRow::from_structure(a.label, measure_aggregate(dim, a));
            let surface = settings.surface.then(|| surface_of_aggregate(dim, a, settings.probe_radius));
            if let Some(s) = &surface {
                row.surface = SurfaceColumns {
                    total_surface: Some(s.total_surface),
                    external_surface: Some(s.external_surface),
                    closed_pore_surface: Some(s.closed_pore_surface),
                    inaccessible_surface: Some(s.inaccessible_surface),
                    n_closed_pores: Some(s.n_closed_pores),
                };
            }
            let sections: Vec<SectionRow> = if dim == Dim::Three {
                settings.sections.iter().map(|spec| section_row(a, *spec, settings.probe_radius)).collect()
            } else {
                Vec::new()
            };
            let primary: f64 = a.radii.iter().map(|&r| primary_surface(dim, r)).sum();
            (row, surface, sections, primary)
        })
        .collect();
    let mut rows = Vec::with_capacity(measured.len());
    let mut primary = Vec::with_capacity(measured.len());
    let mut sections = Vec::new();
    let mut particle_surfaces = settings.surface.then(|| ParticleSurfaces::zeros(set.len()));
    for (a, (row, surface, aggregate_sections, aggregate_primary)) in labelled.aggregates.iter().zip(measured) {
        if let (Some(per_particle), Some(s)) = (&mut particle_surfaces, &surface) {
            for (k, &i) in a.members.iter().enumerate() {
                per_particle.external[i] = s.per_particle_external[k];
                per_particle.closed_pore[i] = s.per_particle_closed_pore[k];
                per_particle.total[i] = s.per_particle_total[k];
            }
        }
        sections.extend(aggregate_sections);
        primary.push(aggregate_primary);
        rows.push(row);
    }
    let n = set.len();
    let n_contacts: usize = labelled.aggregates.iter().map(|a| a.contacts.len()).sum();
    let sizes: Vec<usize> = rows.iter().map(|r| r.structure.n_particles).collect();
    let gyration: Vec<f64> = rows.iter().map(|r| r.structure.radius_of_gyration).collect();
    let mean_radius = set.radii.iter().sum::<f64>() / n.max(1) as f64;
    let sum = |f: fn(&SurfaceColumns) -> Option<f64>| -> Option<f64> {
        settings.surface.then(|| rows.iter().filter_map(|r| f(&r.surface)).sum::<f64>() + 0.0)
    };
    let totals = PopulationTotals {
        n_particles: n,
        n_aggregates: rows.len(),
        mean_size: if rows.is_empty() { 0.0 } else { n as f64 / rows.len() as f64 },
        largest_size: sizes.iter().copied().max().unwrap_or(0),
        mean_coordination_number: if n == 0 { 0.0 } else { 2.0 * n_contacts as f64 / n as f64 },
        mass_radius: fit_mass_radius(&sizes, &gyration, mean_radius, settings.fit_min_particles),
        primary_surface: primary.iter().sum(),
        total_surface: sum(|s| s.total_surface),
        external_surface: sum(|s| s.external_surface),
        closed_pore_surface: sum(|s| s.closed_pore_surface),
        n_closed_pores: settings.surface.then(|| rows.iter().filter_map(|r| r.surface.n_closed_pores).sum()),
    };
    Population { dim, labelled, particle_surfaces, rows, primary_surface: primary, sections, totals }
}

/// Traces one 2D section of a 3D aggregate.
fn section_row(a: &Aggregate, spec: SectionSpec, probe_radius: f64) -> SectionRow {
    let centres: Vec<[f64; 3]> = a.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let s = match spec {
        SectionSpec::Slice { axis, offset } => section::slice(&centres, &a.radii, axis, offset),
        SectionSpec::Projection { axis } => section::project(&centres, &a.radii, axis),
    };
    let traced = surface_2d(&s.centres, &s.radii, probe_radius);
    SectionRow {
        aggregate: a.label,
        section: s.kind.to_string(),
        n_circles: s.centres.len(),
        total_surface: traced.total_perimeter,
        external_surface: traced.external_perimeter,
        closed_pore_surface: traced.closed_pore_perimeter,
        inaccessible_surface: traced.inaccessible_perimeter,
        n_closed_pores: traced.n_closed_pores(),
    }
}
