//! VTK particle snapshots for ParaView and OVITO.
//!
//! Two encodings of the same point cloud (one vertex cell per particle):
//! - legacy ASCII `.vtk`, `DATASET POLYDATA` with `VERTICES` (VTK file formats, "Simple Legacy
//!   Formats"): ParaView's legacy reader opens it;
//! - XML `.vtp` PolyData, ASCII data arrays, `LittleEndian`, no compressor: ParaView opens it, and
//!   OVITO reads it as particles (its VTP particle importer needs NumberOfVerts == NumberOfPoints and
//!   no lines, strips or polys; it maps `radius` to the display radius and `id` to the particle
//!   identifier). OVITO reads legacy `.vtk` only as triangle meshes, hence the second file.
//!
//! Checked by hand against VTK 9.7.1's `vtkPolyDataReader` and `vtkXMLPolyDataReader` (every
//! array read back) and OVITO 3.17.2's `import_file` (the `.vtp` loads as particles with Radius,
//! Particle Identifier and the other arrays; the legacy file is refused, as expected).
//!
//! Point data: `id`, `radius` (m), `species`, `aggregate` and `coordination_number` when given,
//! `velocity` (m/s) when the snapshot carries velocities, and at analysis times each particle's
//! Go-chess surface (`external_surface_m2`, `closed_pore_surface_m2`, `total_surface_m2`; `_m`,
//! perimeters, in planar runs): snapshots between analyses leave these arrays out (never NaN). Names have no spaces (OVITO turns each
//! into a property name). Numbers are written with Rust's shortest round-trip `{:e}` form, so a
//! reader gets back the exact f64.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use crate::analysis::population::ParticleSurfaces;
use crate::error::{Error, Result};
use crate::files::write_atomically_with;
use crate::io::snapshot_csv::{SurfaceCells, surface_columns};
use crate::snapshot::Snapshot;
use crate::geom::Vec3;

/// Per-particle results of analysis to attach to a snapshot; each slice, when given, has one
/// entry per particle in snapshot order.
#[derive(Debug, Clone, Copy, Default)]
pub struct ParticleAnalysis<'a> {
    /// Aggregate label per particle (falls back to the snapshot's own labels when `None`).
    pub aggregate: Option<&'a [u64]>,
    /// Number of touching neighbours per particle.
    pub coordination_number: Option<&'a [f64]>,
    /// Go-chess surface per particle (analysis times only).
    pub surface: Option<&'a ParticleSurfaces>,
}

/// The columns to write, checked once for both encodings.
struct PointFields<'a> {
    positions: &'a [Vec3],
    ids: &'a [u64],
    radii: &'a [f64],
    species: &'a [u32],
    aggregate: Option<&'a [u64]>,
    coordination_number: Option<&'a [f64]>,
    velocity: Option<&'a [Vec3]>,
    /// (array name, values) of the per-particle surface.
    surface: Vec<(String, &'a [f64])>,
}

impl<'a> PointFields<'a> {
    fn gather(path: &Path, snapshot: &'a Snapshot, analysis: ParticleAnalysis<'a>) -> Result<Self> {
        let p = &snapshot.particles;
        let n = p.len();
        let aggregate = analysis.aggregate.or(p.labels.as_deref());
        let velocity = (!snapshot.velocities.is_empty()).then_some(snapshot.velocities.as_slice());
        let lengths = [
            ("ids", Some(p.ids.len())),
            ("radii", Some(p.radii.len())),
            ("species", Some(p.species.len())),
            ("aggregate", aggregate.map(<[u64]>::len)),
            ("coordination_number", analysis.coordination_number.map(<[f64]>::len)),
            ("velocity", velocity.map(<[Vec3]>::len)),
        ];
        for (name, len) in lengths {
            if let Some(len) = len
                && len != n
            {
                return Err(Error::Runtime(format!("{}: {name} has {len} entries for {n} particles", path.display())));
            }
        }
        let finite_vectors = |v: &[Vec3]| v.iter().all(|x| x.iter().all(|c| c.is_finite()));
        let finite = finite_vectors(&p.positions)
            && p.radii.iter().all(|r| r.is_finite())
            && analysis.coordination_number.is_none_or(|c| c.iter().all(|x| x.is_finite()))
            && velocity.is_none_or(finite_vectors);
        if !finite {
            return Err(Error::Runtime(format!(
                "{}: non-finite particle state at step {}, not written",
                path.display(),
                snapshot.step
            )));
        }
        let surface = match analysis.surface {
            Some(s) => {
                SurfaceCells::Measured(s).values(path, snapshot)?;
                surface_columns(p.dim).into_iter().zip([s.external.as_slice(), &s.closed_pore, &s.total]).collect()
            }
            None => Vec::new(),
        };
        Ok(Self {
            surface,
            positions: &p.positions,
            ids: &p.ids,
            radii: &p.radii,
            species: &p.species,
            aggregate,
            coordination_number: analysis.coordination_number,
            velocity,
        })
    }

    fn len(&self) -> usize {
        self.positions.len()
    }
}

/// Legacy VTK's `int` is 32-bit signed; larger labels would be silently wrapped by readers.
fn as_vtk_int(path: &Path, name: &str, value: u64) -> Result<i32> {
    i32::try_from(value).map_err(|_| {
        Error::Runtime(format!("{}: {name} {value} exceeds the 32-bit range of legacy VTK int", path.display()))
    })
}

/// Writes `snapshot` as a legacy ASCII `.vtk` POLYDATA file at `path`, atomically.
pub fn write_legacy_vtk(path: &Path, snapshot: &Snapshot, analysis: ParticleAnalysis<'_>) -> Result<()> {
    let fields = PointFields::gather(path, snapshot, analysis)?;
    let n = fields.len();
    let mut text = String::with_capacity(64 * n + 256);
    // Header line 2 is a free title (at most 256 characters).
    let _ = write!(
        text,
        "# vtk DataFile Version 3.0\nflocdem snapshot step {} t_s {:e}\nASCII\nDATASET POLYDATA\nPOINTS {n} double\n",
        snapshot.step, snapshot.time
    );
    for x in fields.positions {
        let _ = writeln!(text, "{:e} {:e} {:e}", x[0], x[1], x[2]);
    }
    let _ = writeln!(text, "VERTICES {n} {}", 2 * n);
    for i in 0..n {
        let _ = writeln!(text, "1 {i}");
    }
    let _ = writeln!(text, "POINT_DATA {n}");
    // radius is the active scalar (ParaView's default glyph scale), velocity the active vector;
    // the other arrays go in a FIELD block, which every legacy reader loads (a second SCALARS
    // block is dropped by VTK's reader unless ReadAllScalars is switched on).
    let _ = writeln!(text, "SCALARS radius double 1\nLOOKUP_TABLE default");
    for r in fields.radii {
        let _ = writeln!(text, "{r:e}");
    }
    if let Some(velocity) = fields.velocity {
        let _ = writeln!(text, "VECTORS velocity double");
        for v in velocity {
            let _ = writeln!(text, "{:e} {:e} {:e}", v[0], v[1], v[2]);
        }
    }
    let n_arrays = 2
        + usize::from(fields.aggregate.is_some())
        + usize::from(fields.coordination_number.is_some())
        + fields.surface.len();
    let _ = writeln!(text, "FIELD FieldData {n_arrays}");
    let int_array = |text: &mut String, name: &str, values: &mut dyn Iterator<Item = u64>| -> Result<()> {
        let _ = writeln!(text, "{name} 1 {n} int");
        for v in values {
            let _ = writeln!(text, "{}", as_vtk_int(path, name, v)?);
        }
        Ok(())
    };
    int_array(&mut text, "id", &mut fields.ids.iter().copied())?;
    int_array(&mut text, "species", &mut fields.species.iter().map(|&s| u64::from(s)))?;
    if let Some(aggregate) = fields.aggregate {
        int_array(&mut text, "aggregate", &mut aggregate.iter().copied())?;
    }
    let coordination = fields.coordination_number.map(|c| ("coordination_number", c));
    for (name, values) in coordination.into_iter().chain(fields.surface.iter().map(|(k, v)| (k.as_str(), *v))) {
        let _ = writeln!(text, "{name} 1 {n} double");
        for v in values {
            let _ = writeln!(text, "{v:e}");
        }
    }
    write_atomically_with(path, |w| w.write_all(text.as_bytes()))
}

/// Appends one `<DataArray>` of ASCII values.
fn data_array(text: &mut String, vtk_type: &str, name: &str, components: usize, values: impl Iterator<Item = String>) {
    let _ = write!(
        text,
        "        <DataArray type=\"{vtk_type}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">\n          "
    );
    for (k, v) in values.enumerate() {
        if k > 0 {
            text.push(' ');
        }
        text.push_str(&v);
    }
    text.push_str("\n        </DataArray>\n");
}

/// Writes `snapshot` as an XML `.vtp` PolyData file (ASCII arrays) at `path`, atomically.
pub fn write_vtp(path: &Path, snapshot: &Snapshot, analysis: ParticleAnalysis<'_>) -> Result<()> {
    let fields = PointFields::gather(path, snapshot, analysis)?;
    let n = fields.len();
    let mut text = String::with_capacity(64 * n + 1024);
    let _ = write!(
        text,
        "<?xml version=\"1.0\"?>\n\
         <VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  \
         <PolyData>\n    \
         <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      \
         <PointData Scalars=\"radius\">\n"
    );
    data_array(&mut text, "Int64", "id", 1, fields.ids.iter().map(u64::to_string));
    data_array(&mut text, "Float64", "radius", 1, fields.radii.iter().map(|r| format!("{r:e}")));
    data_array(&mut text, "Int32", "species", 1, fields.species.iter().map(u32::to_string));
    if let Some(aggregate) = fields.aggregate {
        data_array(&mut text, "Int64", "aggregate", 1, aggregate.iter().map(u64::to_string));
    }
    if let Some(c) = fields.coordination_number {
        data_array(&mut text, "Float64", "coordination_number", 1, c.iter().map(|x| format!("{x:e}")));
    }
    for (name, values) in &fields.surface {
        data_array(&mut text, "Float64", name, 1, values.iter().map(|x| format!("{x:e}")));
    }
    let vector = |v: &Vec3| format!("{:e} {:e} {:e}", v[0], v[1], v[2]);
    if let Some(velocity) = fields.velocity {
        data_array(&mut text, "Float64", "velocity", 3, velocity.iter().map(vector));
    }
    text.push_str("      </PointData>\n      <Points>\n");
    data_array(&mut text, "Float64", "Points", 3, fields.positions.iter().map(vector));
    text.push_str("      </Points>\n      <Verts>\n");
    data_array(&mut text, "Int64", "connectivity", 1, (0..n).map(|i| i.to_string()));
    data_array(&mut text, "Int64", "offsets", 1, (1..=n).map(|i| i.to_string()));
    text.push_str("      </Verts>\n    </Piece>\n");
    // Time and step as field data (ParaView reads TimeValue as the time of the file). After the
    // Piece, and no XML comment before the root: OVITO's format check wants <VTKFile> right after
    // the declaration and <Piece> as the first element it meets in <PolyData>.
    let _ = write!(
        text,
        "    <FieldData>\n        \
         <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{:e}</DataArray>\n        \
         <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>\n    \
         </FieldData>\n",
        snapshot.time, snapshot.step
    );
    text.push_str("  </PolyData>\n</VTKFile>\n");
    write_atomically_with(path, |w| w.write_all(text.as_bytes()))
}

/// Writes a container's surface (a closed vessel's or mesh's triangles, m) as an XML `.vtp`
/// PolyData of triangles at `path`, atomically: ParaView shows it with the particle snapshots,
/// in the same coordinates.
pub fn write_container_vtp(path: &Path, vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<()> {
    let (n, m) = (vertices.len(), triangles.len());
    let mut text = String::with_capacity(80 * n + 40 * m + 512);
    let _ = write!(
        text,
        "<?xml version=\"1.0\"?>\n\
         <VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  \
         <PolyData>\n    \
         <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{m}\">\n      \
         <Points>\n"
    );
    data_array(&mut text, "Float64", "Points", 3, vertices.iter().map(|v| format!("{:e} {:e} {:e}", v[0], v[1], v[2])));
    text.push_str("      </Points>\n      <Polys>\n");
    data_array(&mut text, "Int64", "connectivity", 1, triangles.iter().flat_map(|t| t.map(|k| k.to_string())));
    data_array(&mut text, "Int64", "offsets", 1, (1..=m).map(|k| (3 * k).to_string()));
    text.push_str("      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    write_atomically_with(path, |w| w.write_all(text.as_bytes()))
}

