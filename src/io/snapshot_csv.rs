//! `particles/NNNNNN.csv`: one row per particle at one output time, SI columns with units.

use crate::analysis::population::ParticleSurfaces;
use crate::error::{Error, Result};
use crate::files::write_atomically_with;
use crate::geom::Dim;
use crate::snapshot::Snapshot;
use std::io::Write;
use std::path::Path;

/// Column header of particle snapshots, before the surface columns.
pub const HEADER: &str = "id,species,x_m,y_m,z_m,r_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,coordination";

/// The per-particle Go-chess surface columns, with their unit (m: perimeters in 2D, m2 in 3D),
/// in the order external, closed pore, total; the same names serve as VTK array names.
pub fn surface_columns(dim: Dim) -> [String; 3] {
    let unit = match dim {
        Dim::Two => "m",
        Dim::Three => "m2",
    };
    ["external_surface", "closed_pore_surface", "total_surface"].map(|c| format!("{c}_{unit}"))
}

/// What a snapshot carries of the per-particle surface.
#[derive(Debug, Clone, Copy)]
pub enum SurfaceCells<'a> {
    /// The run does not measure the surface: no surface columns.
    Absent,
    /// Not an analysis time: the columns are there, their cells empty.
    NotMeasured,
    /// An analysis time: one value per particle, in snapshot order.
    Measured(&'a ParticleSurfaces),
}

impl<'a> SurfaceCells<'a> {
    /// The values, checked to hold one finite entry per particle of `snapshot`.
    pub fn values(self, path: &Path, snapshot: &Snapshot) -> Result<Option<&'a ParticleSurfaces>> {
        let SurfaceCells::Measured(s) = self else { return Ok(None) };
        let n = snapshot.particles.len();
        let arrays = [&s.external, &s.closed_pore, &s.total];
        if arrays.iter().any(|a| a.len() != n) {
            return Err(Error::Runtime(format!("{}: per-particle surface has {} entries for {n} particles", path.display(), s.len())));
        }
        if !arrays.iter().all(|a| a.iter().all(|v| v.is_finite())) {
            return Err(Error::Runtime(format!("{}: non-finite per-particle surface at step {}, not written", path.display(), snapshot.step)));
        }
        Ok(Some(s))
    }
}

/// Writes `snapshot` to `path` (whole or not at all). Floats use Rust's shortest round-trip form,
/// so a file re-read gives the same numbers bit for bit.
pub fn write(path: &Path, snapshot: &Snapshot, surface: SurfaceCells<'_>) -> Result<()> {
    let p = &snapshot.particles;
    let values = surface.values(path, snapshot)?;
    let surface_header = match surface {
        SurfaceCells::Absent => String::new(),
        _ => format!(",{}", surface_columns(p.dim).join(",")),
    };
    let mut coordination = vec![0u32; p.len()];
    for c in &snapshot.contacts {
        coordination[c.i as usize] += 1;
        coordination[c.j as usize] += 1;
    }
    write_atomically_with(path, |w| {
        writeln!(w, "{HEADER}{surface_header}")?;
        for i in 0..p.len() {
            let (x, v, o) = (&p.positions[i], &snapshot.velocities[i], &snapshot.angular_velocities[i]);
            write!(
                w,
                "{},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{}",
                p.ids[i], p.species[i], x.x, x.y, x.z, p.radii[i], v.x, v.y, v.z, o.x, o.y, o.z, coordination[i]
            )?;
            match (surface, values) {
                (SurfaceCells::Absent, _) => {}
                (_, Some(s)) => write!(w, ",{:?},{:?},{:?}", s.external[i], s.closed_pore[i], s.total[i])?,
                (_, None) => write!(w, ",,,")?,
            }
            writeln!(w)?;
        }
        Ok(())
    })
}
