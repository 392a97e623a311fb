//! `flocdem surface FILE [--dim 2|3] [--probe-radius R] [--slice AXIS=OFFSET] [--project AXIS]
//! [--per-particle P.csv] [--svg FILE] [--png FILE] [-o OUT.csv]`: the Go-chess surface of every
//! aggregate in a particle file, one row per aggregate (and per slice).
//!
//! Columns: `aggregate, n_particles, total_surface, external_surface, closed_pore_surface,
//! inaccessible_surface, n_closed_pores` (README, "Analysis of particle files"), then `section` (`2d`, `3d`,
//! `slice z=OFFSET`, `projection z`), `surface_measure` (`perimeter` or `area`),
//! `probe_radius`, `envelope_area` (2D traces), `pore_sizes` (2D: pore areas of the expanded
//! union; 3D: particle area facing each cavity; `;`-separated, largest first) and
//! `error_estimate` (bound on the numerical error of each surface value). Lengths in the file's
//! unit. Outputs are written whole or not at all.

use rayon::prelude::*;
use std::path::{Path, PathBuf};

use crate::analysis::aggregates::{Aggregate, DEFAULT_CONTACT_TOLERANCE, find_aggregates};
use crate::plots::surface_picture::{self, Traced};
use crate::analysis::surface::section::{self, Axis, Section};
use crate::analysis::surface::sphere3d::surface_3d;
use crate::analysis::surface::trace2d::{Surface2d, surface_2d};
use crate::error::Error;
use crate::files::write_atomically_with;
use crate::io::particle_file::read_particle_file;
use crate::geom::Dim;
use crate::snapshot::ParticleSet;

/// Go-chess surface only: external, closed-pore, inaccessible and total surface per aggregate.
#[derive(Debug, Clone, clap::Args)]
pub struct SurfaceArgs {
    /// Particle file: CSV with header x,y[,z],r and optional id, aggregate columns; or a LAMMPS
    /// text dump (atom_style sphere).
    pub file: PathBuf,
    /// Dimension: 2 or 3 [default: 3 when the file has a z column, else 2].
    #[arg(long, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dim: Option<u8>,
    /// Go-chess probe radius in the file's length unit [default: mean particle radius].
    #[arg(long)]
    pub probe_radius: Option<f64>,
    /// 3D only: trace the slice by the plane AXIS = (aggregate centroid) + OFFSET instead, or a
    /// stack AXIS=FROM:TO:COUNT; results are labelled as slice results (a pore closed in a
    /// slice may be open in 3D).
    #[arg(long, value_name = "AXIS=OFFSET")]
    pub slice: Option<String>,
    /// 3D only: trace the projection (shadow) along AXIS (x, y or z), as a microscope sees it.
    #[arg(long, value_name = "AXIS", conflicts_with = "slice")]
    pub project: Option<String>,
    /// Also write each particle's external surface to this CSV (id, aggregate, section,
    /// external_surface).
    #[arg(long, value_name = "P.csv")]
    pub per_particle: Option<PathBuf>,
    /// Draw the 2D trace (2D files, slices or projections): particles, external boundary, closed
    /// pores. A slice stack writes FILE_0.svg, FILE_1.svg, ...
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// As --svg, as a PNG image.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Contact when the surface gap <= this times the smaller radius (finding aggregates in
    /// files without an aggregate column).
    #[arg(long, default_value_t = DEFAULT_CONTACT_TOLERANCE)]
    pub contact_tolerance: f64,
    /// Output table (CSV) [default: standard output].
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
}

/// The surface of one aggregate in one section.
struct Row {
    aggregate: u64,
    n_particles: usize,
    section: String,
    measure: &'static str,
    total: f64,
    external: f64,
    closed: f64,
    inaccessible: f64,
    n_pores: usize,
    envelope: Option<f64>,
    pore_sizes: Vec<f64>,
    error: f64,
}

const COLUMNS: [&str; 13] = [
    "aggregate",
    "n_particles",
    "total_surface",
    "external_surface",
    "closed_pore_surface",
    "inaccessible_surface",
    "n_closed_pores",
    "section",
    "surface_measure",
    "probe_radius",
    "envelope_area",
    "pore_sizes",
    "error_estimate",
];

/// Runs `flocdem surface`.
pub fn run(args: SurfaceArgs) -> Result<(), Error> {
    let dim = args.dim.map(|d| if d == 2 { Dim::Two } else { Dim::Three });
    if let Some(r) = args.probe_radius
        && !(r.is_finite() && r >= 0.0) {
        return Err(Error::Input(format!("--probe-radius {r}: must be a finite length >= 0")));
    }
    if !(args.contact_tolerance.is_finite() && args.contact_tolerance >= 0.0) {
        return Err(Error::Input(format!(
            "--contact-tolerance {}: must be a finite relative gap >= 0",
            args.contact_tolerance
        )));
    }
    let slices = args.slice.as_deref().map(section::parse_slices).transpose().map_err(Error::Input)?;
    let projection = match args.project.as_deref() {
        Some(text) => Some(Axis::parse(text).ok_or_else(|| {
            Error::Input(format!("--project {text:?}: the axis must be x, y or z"))
        })?),
        None => None,
    };
    // One 2D view per slice offset (or one for 2D files and projections); 3D: no view.
    let views: Vec<Option<ViewKind>> = match (&slices, projection) {
        (Some((axis, offsets)), _) => offsets.iter().map(|&o| Some(ViewKind::Slice(*axis, o))).collect(),
        (None, Some(axis)) => vec![Some(ViewKind::Projection(axis))],
        (None, None) => vec![None],
    };
    // Pictures of several views are numbered, one file per view.
    let numbered = |p: &Path, v: usize| if views.len() > 1 { numbered_path(p, v) } else { p.to_path_buf() };
    let picture_files: Vec<(&str, PathBuf)> = [("--svg", &args.svg), ("--png", &args.png)]
        .iter()
        .filter_map(|(o, p)| p.as_deref().map(|p| (*o, p)))
        .flat_map(|(o, p)| (0..views.len()).map(move |v| (o, numbered(p, v))))
        .collect();
    let outputs = [("-o", &args.output), ("--per-particle", &args.per_particle)];
    let mut outputs: Vec<(&str, &Path)> = outputs.iter().filter_map(|(o, p)| p.as_deref().map(|p| (*o, p))).collect();
    outputs.extend(picture_files.iter().map(|(o, p)| (*o, p.as_path())));
    crate::files::check_outputs(&[&args.file], &outputs)?;
    let set = read_particle_file(&args.file, dim)?;
    if set.dim == Dim::Two && (slices.is_some() || projection.is_some()) {
        return Err(Error::input(&args.file, "is a 2D particle file: --slice and --project need 3D particles (x,y,z,r)"));
    }
    let pictures = args.svg.is_some() || args.png.is_some();
    if pictures && set.dim == Dim::Three && slices.is_none() && projection.is_none() {
        return Err(Error::Input("--svg/--png draw 2D traces: use a 2D file, --slice or --project".into()));
    }
    let aggregates = find_aggregates(&set, args.contact_tolerance).map_err(|e| match e {
        Error::Input(m) => Error::input(&args.file, m),
        other => other,
    })?;
    let probe = args.probe_radius.unwrap_or_else(|| set.radii.iter().sum::<f64>() / set.len() as f64);

    let mut rows = Vec::new();
    let mut per_particle: Vec<(u64, u64, String, f64)> = Vec::new();
    for (v, view) in views.iter().enumerate() {
        let mut traced: Vec<TracedSection> = Vec::new();
        // Each aggregate on its own (in parallel), then gathered in label order.
        let measured: Vec<_> = aggregates
            .par_iter()
            .map(|aggregate| {
                let mut own = Vec::new();
                let (row, particle_values) = measure(&set, aggregate, *view, probe, &mut own);
                (row, particle_values, own)
            })
            .collect();
        for (aggregate, (row, particle_values, own)) in aggregates.iter().zip(measured) {
            traced.extend(own);
            for (member, value) in particle_values {
                per_particle.push((set.ids[member], aggregate.label, row.section.clone(), value));
            }
            rows.push(row);
        }
        if pictures {
            let items: Vec<Traced> = traced.iter().map(|(c, r, s)| Traced { centres: c, radii: r, surface: s }).collect();
            if let Some(p) = &args.svg {
                surface_picture::write_svg(&numbered(p, v), &items)?;
            }
            if let Some(p) = &args.png {
                surface_picture::write_png(&numbered(p, v), &items)?;
            }
        }
    }

    let write_rows = |w: &mut dyn std::io::Write| -> std::io::Result<()> {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(COLUMNS)?;
        for r in &rows {
            out.write_record([
                r.aggregate.to_string(),
                r.n_particles.to_string(),
                number(r.total),
                number(r.external),
                number(r.closed),
                number(r.inaccessible),
                r.n_pores.to_string(),
                r.section.clone(),
                r.measure.to_string(),
                number(probe),
                r.envelope.map(number).unwrap_or_default(),
                r.pore_sizes.iter().map(|&a| number(a)).collect::<Vec<_>>().join(";"),
                number(r.error),
            ])?;
        }
        out.flush()
    };
    if let Some(path) = &args.per_particle {
        write_atomically_with(path, |w| {
            let mut out = csv::Writer::from_writer(w);
            out.write_record(["id", "aggregate", "section", "external_surface"])?;
            for (id, agg, section, value) in &per_particle {
                out.write_record([id.to_string(), agg.to_string(), section.clone(), number(*value)])?;
            }
            out.flush()
        })?;
    }
    match &args.output {
        Some(path) => write_atomically_with(path, |w| write_rows(w)),
        None => write_rows(&mut std::io::stdout().lock()).map_err(|e| Error::io("<stdout>", e)),
    }
}

/// A traced 2D view kept for drawing: circle centres, radii, trace.
type TracedSection = (Vec<[f64; 2]>, Vec<f64>, Surface2d);

#[derive(Debug, Clone, Copy)]
enum ViewKind {
    Slice(Axis, f64),
    Projection(Axis),
}

/// Shortest round-trip decimal (exponent form for tiny or huge magnitudes); empty if not
/// finite, which the traces do not produce.
fn number(v: f64) -> String {
    if !v.is_finite() {
        String::new()
    } else if v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `dir/name.ext` -> `dir/name_k.ext`.
fn numbered_path(path: &Path, k: usize) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}_{k}.{}", ext.to_string_lossy()),
        None => format!("{stem}_{k}"),
    };
    path.with_file_name(name)
}

/// Surface of one aggregate in one view; 2D traces are kept in `traced` for drawing. Also the
/// external surface per member (particle index, value).
fn measure(
    set: &ParticleSet,
    aggregate: &Aggregate,
    view: Option<ViewKind>,
    probe: f64,
    traced: &mut Vec<TracedSection>,
) -> (Row, Vec<(usize, f64)>) {
    let members = &aggregate.members;
    let centres3: Vec<[f64; 3]> = aggregate.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let row = |section: String, measure, total, external, closed, inaccessible, n_pores, envelope, pore_sizes, error| Row {
        aggregate: aggregate.label,
        n_particles: members.len(),
        section,
        measure,
        total,
        external,
        closed,
        inaccessible,
        n_pores,
        envelope,
        pore_sizes,
        error,
    };
    // The row of a 2D trace (an aggregate, a slice or a projection), labelled `section`.
    let perimeter_row = |section: String, surface: &Surface2d| {
        row(
            section,
            "perimeter",
            surface.total_perimeter,
            surface.external_perimeter,
            surface.closed_pore_perimeter,
            surface.inaccessible_perimeter,
            surface.n_closed_pores(),
            Some(surface.envelope_area),
            surface.pore_areas.clone(),
            surface.error_estimate(),
        )
    };
    let trace_section = |s: Section, traced: &mut Vec<TracedSection>| {
        let surface = surface_2d(&s.centres, &s.radii, probe);
        let values: Vec<(usize, f64)> = s.sources.iter().zip(&surface.per_particle_external).map(|(&i, &v)| (members[i], v)).collect();
        let r = perimeter_row(s.kind.to_string(), &surface);
        traced.push((s.centres, s.radii, surface));
        (r, values)
    };
    match (set.dim, view) {
        (Dim::Two, _) => {
            let centres: Vec<[f64; 2]> = centres3.iter().map(|p| [p[0], p[1]]).collect();
            let surface = surface_2d(&centres, &aggregate.radii, probe);
            let values = members.iter().copied().zip(surface.per_particle_external.iter().copied()).collect();
            let r = perimeter_row("2d".into(), &surface);
            traced.push((centres, aggregate.radii.clone(), surface));
            (r, values)
        }
        (Dim::Three, Some(ViewKind::Slice(axis, offset))) => {
            trace_section(section::slice(&centres3, &aggregate.radii, axis, offset), traced)
        }
        (Dim::Three, Some(ViewKind::Projection(axis))) => {
            trace_section(section::project(&centres3, &aggregate.radii, axis), traced)
        }
        (Dim::Three, None) => {
            let s = surface_3d(&centres3, &aggregate.radii, probe);
            let values = members.iter().copied().zip(s.per_particle_external.iter().copied()).collect();
            let r = row(
                "3d".into(),
                "area",
                s.total_area,
                s.external_area,
                s.cavity_area,
                s.inaccessible_area,
                s.n_cavities(),
                None,
                s.cavity_areas.clone(),
                s.error_estimate,
            );
            (r, values)
        }
    }
}
