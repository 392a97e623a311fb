//! Particle files from flocdem or any other simulator, read into a [`ParticleSet`].
//!
//! Two formats, told apart by content (a file whose first non-blank line starts with `ITEM:` is a
//! LAMMPS dump, anything else is CSV):
//!
//! - **CSV with a header.** Columns `x,y,r` (2D) or `x,y,z,r` (3D) in any order, or flocdem's own
//!   snapshot names `x_m,y_m,z_m,r_m` (`radius` is accepted for `r`); optional `id` (unsigned
//!   integer, unique), `aggregate` (unsigned integer label; when present aggregates are taken from
//!   it instead of from contacts) and `species` (an unsigned integer, or names numbered in order
//!   of first appearance). Other columns (velocities, forces) are ignored. Lines starting with `#`
//!   are comments.
//! - **LAMMPS text dump** (`dump custom` of atom_style sphere): `ITEM: TIMESTEP`,
//!   `ITEM: NUMBER OF ATOMS`, `ITEM: BOX BOUNDS xx yy zz` (`pp` marks a periodic axis and becomes
//!   [`SimBox::periodic`]), `ITEM: ATOMS id type x y z radius ...`. Positions may be `x`, `xu`
//!   (unwrapped) or `xs` (scaled by the box); `diameter` is accepted instead of `radius`; `type`
//!   becomes the species; an `aggregate`, `c_cluster` or `c_agg` column (e.g. from LAMMPS
//!   `compute cluster/atom`) becomes the aggregate label. With several timesteps the last is
//!   read unless a frame is asked for.
//!
//! The dimension defaults to 3 when there is a z column, else 2. Asking for 2D with a z column
//! is allowed when every z is 0 (a planar run written as 3D).
//!
//! Every problem is an [`Error::Input`] (exit code 2) naming the file, the line (and column) and
//! what is allowed: missing columns, a non-numeric or non-finite cell, a radius <= 0, duplicate
//! ids, no particles, a 2D/3D mismatch, and particles overlapping far beyond contact (centre
//! distance below half the sum of their radii: such a file is almost certainly in the wrong
//! unit or has a radius column that is a diameter).
//!
//! Length: over 500 lines for two formats (CSV and LAMMPS dumps) with their checks; a file per
//! format is the split to make when a third format comes.

use std::collections::HashMap;
use std::path::Path;

use crate::geom::{CellGrid, Dim, SimBox, Vec3};
use crate::error::Error;
use crate::snapshot::ParticleSet;

/// Centre distance below `DEEP_OVERLAP_FRACTION * (r_i + r_j)` is rejected as unphysical.
pub const DEEP_OVERLAP_FRACTION: f64 = 0.5;

/// Largest coordinate or radius magnitude accepted: squares of differences stay finite.
pub const MAX_MAGNITUDE: f64 = 1e100;

/// What to read from a particle file.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReadOptions {
    /// Dimension to read as; `None`: 3 when a z column exists, else 2.
    pub dim: Option<Dim>,
    /// LAMMPS dumps: which timestep block to read (0-based); `None`: the last. Ignored for CSV.
    pub frame: Option<usize>,
}

/// Reads a particle file (CSV or LAMMPS dump, detected by content) as `dim` (default: from the
/// columns). See the module documentation for the formats and the checks.
pub fn read_particle_file(path: &Path, dim: Option<Dim>) -> Result<ParticleSet, Error> {
    read_particle_file_with(path, &ReadOptions { dim, frame: None })
}

/// [`read_particle_file`] with all options.
pub fn read_particle_file_with(path: &Path, options: &ReadOptions) -> Result<ParticleSet, Error> {
    let bytes = crate::files::read_bounded(
        path,
        crate::files::MAX_PARTICLE_FILE_BYTES,
        "give a CSV particle file or a LAMMPS text dump",
    )?;
    let text = String::from_utf8(bytes).map_err(|_| {
        Error::input(
            path,
            "is not UTF-8 text; expected a CSV particle file or a LAMMPS text dump",
        )
    })?;
    // Spreadsheet programs often start CSV files with a byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let first = text.lines().find(|l| !l.trim().is_empty());
    let Some(first) = first else {
        return Err(Error::input(
            path,
            "is empty; expected a CSV header such as `x,y,z,r` and one line per particle, or a LAMMPS dump",
        ));
    };
    let raw = if first.trim_start().starts_with("ITEM:") {
        parse_lammps(path, text, options.frame)?
    } else {
        parse_csv(path, text)?
    };
    finish(path, raw, options.dim)
}

/// A particle as read, before the dimension checks.
struct RawParticle {
    line: u64,
    id: Option<u64>,
    pos: [f64; 3],
    r: f64,
    species: u32,
    label: Option<u64>,
}

struct RawSet {
    particles: Vec<RawParticle>,
    has_z: bool,
    /// Name of the z column, for messages.
    z_name: String,
    sim_box: Option<SimBox>,
}

/// Finds exactly one of `names` in `header`; error when two synonyms are both present.
fn find_column(path: &Path, header: &[String], names: &[&str]) -> Result<Option<usize>, Error> {
    let hits: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| names.contains(&h.as_str()))
        .map(|(i, _)| i)
        .collect();
    match hits.len() {
        0 => Ok(None),
        1 => Ok(Some(hits[0])),
        _ => Err(Error::input(
            path,
            format!(
                "line 1: columns `{}` and `{}` both present; give only one of {}",
                header[hits[0]],
                header[hits[1]],
                names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
    }
}

fn parse_real(path: &Path, line: u64, col: usize, name: &str, cell: &str) -> Result<f64, Error> {
    let v: f64 = cell.trim().parse().map_err(|_| {
        Error::input(
            path,
            format!(
                "line {line}, column {} (`{name}`): `{cell}` is not a number",
                col + 1
            ),
        )
    })?;
    if !v.is_finite() {
        return Err(Error::input(
            path,
            format!(
                "line {line}, column {} (`{name}`): `{cell}` is not finite; only finite numbers are allowed",
                col + 1
            ),
        ));
    }
    if v.abs() > MAX_MAGNITUDE {
        return Err(Error::input(
            path,
            format!(
                "line {line}, column {} (`{name}`): `{cell}` is beyond +-{MAX_MAGNITUDE:e}; lengths must stay below it so that squared distances are finite",
                col + 1
            ),
        ));
    }
    Ok(v)
}

fn parse_unsigned(
    path: &Path,
    line: u64,
    col: usize,
    name: &str,
    cell: &str,
) -> Result<u64, Error> {
    let t = cell.trim();
    if let Ok(v) = t.parse::<u64>() {
        return Ok(v);
    }
    // Some writers print integers as floats (`3.0`).
    if let Ok(f) = t.parse::<f64>()
        && f.is_finite() && f >= 0.0 && f.fract() == 0.0 && f < 9.0e15 {
        return Ok(f as u64);
    }
    Err(Error::input(
        path,
        format!(
            "line {line}, column {} (`{name}`): `{cell}` is not an unsigned integer",
            col + 1
        ),
    ))
}

fn parse_csv(path: &Path, text: &str) -> Result<RawSet, Error> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let csv_error = |e: csv::Error| {
        let line = e.position().map(|p| p.line()).unwrap_or(0);
        match e.kind() {
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => Error::input(
                path,
                format!(
                    "line {line}: {len} cells but the header has {expected_len}; every line needs one cell per column"
                ),
            ),
            _ => Error::input(path, format!("line {line}: not valid CSV ({e})")),
        }
    };
    let header: Vec<String> = reader
        .headers()
        .map_err(csv_error)?
        .iter()
        .map(|h| h.trim().to_ascii_lowercase())
        .collect();
    let x = find_column(path, &header, &["x", "x_m"])?;
    let y = find_column(path, &header, &["y", "y_m"])?;
    let z = find_column(path, &header, &["z", "z_m"])?;
    let r = find_column(path, &header, &["r", "r_m", "radius"])?;
    let (Some(x), Some(y), Some(r)) = (x, y, r) else {
        let missing: Vec<&str> = [("x", x), ("y", y), ("r", r)]
            .iter()
            .filter(|(_, c)| c.is_none())
            .map(|(n, _)| *n)
            .collect();
        return Err(Error::input(
            path,
            format!(
                "line 1: missing column(s) {}; the header must name x,y,r (2D) or x,y,z,r (3D) (or x_m,y_m,z_m,r_m), found {}",
                missing.join(", "),
                // Names only: the file may not be a particle file at all, and its first line is
                // not quoted unless it looks like a header.
                if header.len() <= 32 && header.iter().all(|h| h.len() <= 32 && h.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')) {
                    format!("`{}`", header.join(","))
                } else {
                    format!("{} column(s), not all of them column names", header.len())
                }
            ),
        ));
    };
    let id = find_column(path, &header, &["id"])?;
    let label = find_column(path, &header, &["aggregate"])?;
    let species = find_column(path, &header, &["species"])?;
    let mut species_names: HashMap<String, u32> = HashMap::new();
    let mut particles = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_error)?;
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        let cell = |c: usize| record.get(c).unwrap_or("");
        let real = |c: usize| parse_real(path, line, c, &header[c], cell(c));
        let pos = [
            real(x)?,
            real(y)?,
            match z {
                Some(c) => real(c)?,
                None => 0.0,
            },
        ];
        let radius = real(r)?;
        let id = id
            .map(|c| parse_unsigned(path, line, c, "id", cell(c)))
            .transpose()?;
        let label = label
            .map(|c| parse_unsigned(path, line, c, "aggregate", cell(c)))
            .transpose()?;
        let species = match species {
            None => 0,
            Some(c) => match cell(c).parse::<u32>() {
                Ok(s) => s,
                Err(_) => {
                    let next = species_names.len() as u32;
                    *species_names.entry(cell(c).to_string()).or_insert(next)
                }
            },
        };
        particles.push(RawParticle {
            line,
            id,
            pos,
            r: radius,
            species,
            label,
        });
    }
    Ok(RawSet {
        particles,
        has_z: z.is_some(),
        z_name: z.map(|c| header[c].clone()).unwrap_or_default(),
        sim_box: None,
    })
}

fn parse_lammps(path: &Path, text: &str, frame: Option<usize>) -> Result<RawSet, Error> {
    // Index the timestep blocks by the line of each `ITEM: TIMESTEP`.
    let lines: Vec<&str> = text.lines().collect();
    let starts: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim().starts_with("ITEM: TIMESTEP"))
        .map(|(i, _)| i)
        .collect();
    if starts.is_empty() {
        return Err(Error::input(
            path,
            "line 1: a LAMMPS dump must start with `ITEM: TIMESTEP`",
        ));
    }
    let chosen = match frame {
        None => starts.len() - 1,
        Some(f) if f < starts.len() => f,
        Some(f) => {
            return Err(Error::input(
                path,
                format!(
                    "frame {f} asked for but the dump holds {} timesteps (frames 0..{})",
                    starts.len(),
                    starts.len() - 1
                ),
            ));
        }
    };
    let begin = starts[chosen];
    let end = starts.get(chosen + 1).copied().unwrap_or(lines.len());
    let block = &lines[begin..end];
    let lineno = |k: usize| (begin + k + 1) as u64;
    let find_item = |name: &str| block.iter().position(|l| l.trim().starts_with(name));

    let n_item = find_item("ITEM: NUMBER OF ATOMS").ok_or_else(|| {
        Error::input(
            path,
            format!(
                "line {}: timestep without `ITEM: NUMBER OF ATOMS`",
                lineno(0)
            ),
        )
    })?;
    let n_line = block.get(n_item + 1).copied().unwrap_or("");
    let n: usize = n_line.trim().parse().map_err(|_| {
        Error::input(
            path,
            format!(
                "line {}: `{n_line}` is not a number of atoms",
                lineno(n_item + 1)
            ),
        )
    })?;

    let box_item = find_item("ITEM: BOX BOUNDS").ok_or_else(|| {
        Error::input(
            path,
            format!("line {}: timestep without `ITEM: BOX BOUNDS`", lineno(0)),
        )
    })?;
    let flags: Vec<&str> = block[box_item].trim()["ITEM: BOX BOUNDS".len()..]
        .split_whitespace()
        .collect();
    if flags.iter().any(|f| ["xy", "xz", "yz"].contains(f)) {
        return Err(Error::input(
            path,
            format!(
                "line {}: triclinic boxes are not supported; only orthogonal `ITEM: BOX BOUNDS` (e.g. `pp pp pp`)",
                lineno(box_item)
            ),
        ));
    }
    let mut lo = Vec3::zeros();
    let mut hi = Vec3::zeros();
    let mut periodic = [false; 3];
    for k in 0..3 {
        let l = block.get(box_item + 1 + k).copied().unwrap_or("");
        let v: Vec<&str> = l.split_whitespace().collect();
        let parse = |s: &str| parse_real(path, lineno(box_item + 1 + k), 0, "box bound", s);
        if v.len() < 2 {
            return Err(Error::input(
                path,
                format!(
                    "line {}: expected `lo hi` box bounds, found `{l}`",
                    lineno(box_item + 1 + k)
                ),
            ));
        }
        // A third number is a tilt factor (`xlo_bound xhi_bound xy`): a triclinic box, even where
        // the header does not say `xy xz yz`. Read as orthogonal it would misplace every atom.
        if v.len() > 2 {
            return Err(Error::input(
                path,
                format!(
                    "line {}: {} numbers, but orthogonal box bounds are `lo hi`; a third number is a tilt factor of a triclinic box, which is not supported",
                    lineno(box_item + 1 + k),
                    v.len()
                ),
            ));
        }
        lo[k] = parse(v[0])?;
        hi[k] = parse(v[1])?;
        periodic[k] = flags.get(k).is_some_and(|f| *f == "pp");
        if periodic[k] && hi[k] <= lo[k] {
            return Err(Error::input(
                path,
                format!(
                    "line {}: periodic box bound hi {} must exceed lo {}",
                    lineno(box_item + 1 + k),
                    hi[k],
                    lo[k]
                ),
            ));
        }
    }
    let sim_box = SimBox { lo, hi, periodic };

    let atoms_item = find_item("ITEM: ATOMS").ok_or_else(|| {
        Error::input(
            path,
            format!("line {}: timestep without `ITEM: ATOMS`", lineno(0)),
        )
    })?;
    let cols: Vec<String> = block[atoms_item].trim()["ITEM: ATOMS".len()..]
        .split_whitespace()
        .map(|s| s.to_ascii_lowercase())
        .collect();
    let col = |names: &[&str]| cols.iter().position(|c| names.contains(&c.as_str()));
    let mut axes = [None; 3];
    let mut scaled = [false; 3];
    for (k, a) in ["x", "y", "z"].iter().enumerate() {
        if let Some(c) = col(&[a, &format!("{a}u")]) {
            axes[k] = Some(c);
        } else if let Some(c) = col(&[&format!("{a}s"), &format!("{a}su")]) {
            axes[k] = Some(c);
            scaled[k] = true;
        }
    }
    let radius = col(&["radius"]);
    let diameter = col(&["diameter"]);
    if axes[0].is_none() || axes[1].is_none() {
        return Err(Error::input(
            path,
            format!(
                "line {}: `ITEM: ATOMS` must list x y (z) columns (or xu/xs), found `{}`",
                lineno(atoms_item),
                cols.join(" ")
            ),
        ));
    }
    if radius.is_none() && diameter.is_none() {
        return Err(Error::input(
            path,
            format!(
                "line {}: `ITEM: ATOMS` must list a `radius` (or `diameter`) column (atom_style sphere), found `{}`",
                lineno(atoms_item),
                cols.join(" ")
            ),
        ));
    }
    let id_col = col(&["id"]);
    let type_col = col(&["type"]);
    let label_col = col(&["aggregate", "c_cluster", "c_agg"]);
    // `n` comes from the file: the capacity is what the timestep's lines can hold, never more
    // (a count beyond them is refused in the loop, where the atoms run out).
    let mut particles = Vec::with_capacity(n.min(block.len() - (atoms_item + 1)));
    for a in 0..n {
        let k = atoms_item + 1 + a;
        let line = lineno(k);
        let Some(l) = block.get(k) else {
            return Err(Error::input(
                path,
                format!(
                    "line {line}: the dump ends after {a} atoms but `ITEM: NUMBER OF ATOMS` says {n}"
                ),
            ));
        };
        if l.trim_start().starts_with("ITEM:") {
            return Err(Error::input(
                path,
                format!(
                    "line {line}: found `{}` after {a} atoms but `ITEM: NUMBER OF ATOMS` says {n}",
                    l.trim()
                ),
            ));
        }
        let cells: Vec<&str> = l.split_whitespace().collect();
        if cells.len() != cols.len() {
            return Err(Error::input(
                path,
                format!(
                    "line {line}: {} values but `ITEM: ATOMS` names {} columns",
                    cells.len(),
                    cols.len()
                ),
            ));
        }
        let real = |c: usize| parse_real(path, line, c, &cols[c], cells[c]);
        let mut pos = [0.0; 3];
        for k in 0..3 {
            if let Some(c) = axes[k] {
                pos[k] = real(c)?;
                if scaled[k] {
                    pos[k] = lo[k] + pos[k] * (hi[k] - lo[k]);
                    // Scaled by the box, a coordinate within the limit can leave it.
                    if !(pos[k].abs() <= MAX_MAGNITUDE) {
                        return Err(Error::input(
                            path,
                            format!(
                                "line {line}, column {} (`{}`): `{}` scales by the box to {:e}, beyond +-{MAX_MAGNITUDE:e}; lengths must stay below it so that squared distances are finite",
                                c + 1,
                                cols[c],
                                cells[c],
                                pos[k]
                            ),
                        ));
                    }
                }
            }
        }
        let r = match (radius, diameter) {
            (Some(c), _) => real(c)?,
            (None, Some(c)) => 0.5 * real(c)?,
            (None, None) => unreachable!("checked above"),
        };
        let id = id_col
            .map(|c| parse_unsigned(path, line, c, "id", cells[c]))
            .transpose()?;
        let species = match type_col {
            Some(c) => parse_unsigned(path, line, c, "type", cells[c])? as u32,
            None => 0,
        };
        let label = label_col
            .map(|c| parse_unsigned(path, line, c, &cols[c], cells[c]))
            .transpose()?;
        particles.push(RawParticle {
            line,
            id,
            pos: [pos[0], pos[1], pos[2]],
            r,
            species,
            label,
        });
    }
    Ok(RawSet {
        particles,
        has_z: axes[2].is_some(),
        z_name: axes[2].map(|c| cols[c].clone()).unwrap_or_default(),
        sim_box: Some(sim_box),
    })
}

/// Dimension, radius, id and overlap checks shared by both formats.
fn finish(path: &Path, raw: RawSet, dim: Option<Dim>) -> Result<ParticleSet, Error> {
    let RawSet {
        particles,
        has_z,
        z_name,
        mut sim_box,
    } = raw;
    if particles.is_empty() {
        return Err(Error::input(
            path,
            "holds no particles; expected one line per particle after the header",
        ));
    }
    let dim = dim.unwrap_or(if has_z { Dim::Three } else { Dim::Two });
    if dim == Dim::Three && !has_z {
        return Err(Error::input(
            path,
            "line 1: 3D asked for (--dim 3) but there is no z column; give x,y,z,r or use --dim 2",
        ));
    }
    if dim == Dim::Two {
        if let Some(p) = particles.iter().find(|p| p.pos[2] != 0.0) {
            return Err(Error::input(
                path,
                format!(
                    "line {}: 2D asked for (--dim 2) but `{z_name}` = {} is not 0; a 2D file needs z = 0 everywhere (or read it with --dim 3)",
                    p.line, p.pos[2]
                ),
            ));
        }
        if let Some(b) = &mut sim_box {
            b.periodic[2] = false;
        }
    }
    for p in &particles {
        if p.r <= 0.0 {
            return Err(Error::input(
                path,
                format!(
                    "line {}: radius {} is not positive; radii must be > 0",
                    p.line, p.r
                ),
            ));
        }
    }
    let mut seen: HashMap<u64, u64> = HashMap::with_capacity(particles.len());
    for p in &particles {
        if let Some(id) = p.id
            && let Some(first) = seen.insert(id, p.line) {
            return Err(Error::input(
                path,
                format!(
                    "line {}: id {id} already used on line {first}; ids must be unique",
                    p.line
                ),
            ));
        }
    }
    let positions: Vec<Vec3> = particles
        .iter()
        .map(|p| Vec3::new(p.pos[0], p.pos[1], p.pos[2]))
        .collect();
    let radii: Vec<f64> = particles.iter().map(|p| p.r).collect();
    if let Some(b) = &sim_box {
        let l = b.lengths();
        let r_max = radii.iter().cloned().fold(0.0, f64::max);
        for k in 0..3 {
            if b.periodic[k] && l[k] < 4.0 * r_max {
                return Err(Error::input(
                    path,
                    format!(
                        "periodic box length {} along axis {k} is shorter than two particle diameters ({}); not supported",
                        l[k],
                        4.0 * r_max
                    ),
                ));
            }
        }
    }
    check_deep_overlaps(path, &particles, &positions, &radii, sim_box.as_ref())?;
    let has_ids = particles.iter().all(|p| p.id.is_some());
    let has_labels = particles.iter().all(|p| p.label.is_some());
    Ok(ParticleSet {
        dim,
        ids: if has_ids {
            particles.iter().map(|p| p.id.unwrap_or(0)).collect()
        } else {
            (0..particles.len() as u64).collect()
        },
        species: particles.iter().map(|p| p.species).collect(),
        labels: has_labels.then(|| particles.iter().map(|p| p.label.unwrap_or(0)).collect()),
        positions,
        radii,
        sim_box,
    })
}

/// Rejects any pair with centre distance < [`DEEP_OVERLAP_FRACTION`] (r_i + r_j), by a cell grid.
fn check_deep_overlaps(
    path: &Path,
    particles: &[RawParticle],
    positions: &[Vec3],
    radii: &[f64],
    sim_box: Option<&SimBox>,
) -> Result<(), Error> {
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let cutoff = 2.0 * DEEP_OVERLAP_FRACTION * r_max;
    let grid = CellGrid::new(positions, cutoff, sim_box);
    let mut worst: Option<(usize, usize, f64)> = None;
    grid.for_each_pair(positions, cutoff, |i, j, d| {
        let dist = d.norm();
        if dist < DEEP_OVERLAP_FRACTION * (radii[i] + radii[j]) {
            let first = worst.is_none_or(|(a, b, _)| (i.min(j), i.max(j)) < (a.min(b), a.max(b)));
            if first {
                worst = Some((i, j, dist));
            }
        }
    });
    if let Some((i, j, dist)) = worst {
        let (i, j) = if particles[i].line < particles[j].line {
            (i, j)
        } else {
            (j, i)
        };
        return Err(Error::input(
            path,
            format!(
                "lines {} and {}: particles overlap far beyond contact (centre distance {dist} < {DEEP_OVERLAP_FRACTION} (r_i + r_j) = {}); particles may touch or overlap slightly, check the length unit and that `r` is a radius, not a diameter",
                particles[i].line,
                particles[j].line,
                DEEP_OVERLAP_FRACTION * (radii[i] + radii[j])
            ),
        ));
    }
    Ok(())
}
