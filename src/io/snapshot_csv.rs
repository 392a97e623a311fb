//! `particles/NNNNNN.csv`: one row per particle at one output time, SI columns with units.

use crate::files::write_atomically_with;
use crate::error::Result;
use crate::snapshot::Snapshot;
use std::io::Write;
use std::path::Path;

/// Column header of particle snapshots.
pub const HEADER: &str = "id,species,x_m,y_m,z_m,r_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,coordination";

/// Writes `snapshot` to `path` (whole or not at all). Floats use Rust's shortest round-trip form,
/// so a file re-read gives the same numbers bit for bit.
pub fn write(path: &Path, snapshot: &Snapshot) -> Result<()> {
    let p = &snapshot.particles;
    let mut coordination = vec![0u32; p.len()];
    for c in &snapshot.contacts {
        coordination[c.i as usize] += 1;
        coordination[c.j as usize] += 1;
    }
    write_atomically_with(path, |w| {
        writeln!(w, "{HEADER}")?;
        for i in 0..p.len() {
            let (x, v, o) = (&p.positions[i], &snapshot.velocities[i], &snapshot.angular_velocities[i]);
            writeln!(
                w,
                "{},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{}",
                p.ids[i], p.species[i], x.x, x.y, x.z, p.radii[i], v.x, v.y, v.z, o.x, o.y, o.z, coordination[i]
            )?;
        }
        Ok(())
    })
}
