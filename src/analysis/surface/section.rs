//! 2D sections of a 3D aggregate, traced with [`super::trace2d`] (README, "The Go-chess surface":
//! slices and projections):
//! - a slice by the plane `axis = centroid + offset` cuts each sphere at distance `d < r` from
//!   its centre in a circle of radius `sqrt(r^2 - d^2)`. A pore closed in a slice may be open in
//!   3D, so slice results are labelled as such.
//! - a projection along `axis` is the spheres' shadow (full-radius circles), as a microscope
//!   image shows the aggregate.

use std::fmt;

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn parse(text: &str) -> Option<Axis> {
        match text.trim().to_ascii_lowercase().as_str() {
            "x" => Some(Axis::X),
            "y" => Some(Axis::Y),
            "z" => Some(Axis::Z),
            _ => None,
        }
    }

    fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The in-plane axes, cyclic so the section keeps a right-handed orientation.
    fn plane(self) -> (usize, usize) {
        match self {
            Axis::X => (1, 2),
            Axis::Y => (2, 0),
            Axis::Z => (0, 1),
        }
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        })
    }
}

/// Which 2D view of the aggregate a section is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SectionKind {
    /// The plane `axis = centroid + offset`.
    Slice { axis: Axis, offset: f64 },
    Projection { axis: Axis },
}

impl fmt::Display for SectionKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SectionKind::Slice { axis, offset } => write!(f, "slice {axis}={offset}"),
            SectionKind::Projection { axis } => write!(f, "projection {axis}"),
        }
    }
}

/// Circles of a section, with the sphere each came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub kind: SectionKind,
    pub centres: Vec<[f64; 2]>,
    pub radii: Vec<f64>,
    /// Index into the input spheres of each circle.
    pub sources: Vec<usize>,
}

fn centroid(centres: &[[f64; 3]]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for p in centres {
        for k in 0..3 {
            c[k] += p[k];
        }
    }
    let n = centres.len().max(1) as f64;
    c.map(|v| v / n)
}

/// The slice of spheres `(centres, radii)` by the plane `axis = centroid + offset`.
pub fn slice(centres: &[[f64; 3]], radii: &[f64], axis: Axis, offset: f64) -> Section {
    let (a, b) = axis.plane();
    let k = axis.index();
    let level = centroid(centres)[k] + offset;
    let mut section = Section { kind: SectionKind::Slice { axis, offset }, centres: Vec::new(), radii: Vec::new(), sources: Vec::new() };
    for (i, (p, &r)) in centres.iter().zip(radii).enumerate() {
        let d = p[k] - level;
        if d.abs() < r {
            section.centres.push([p[a], p[b]]);
            section.radii.push((r * r - d * d).sqrt());
            section.sources.push(i);
        }
    }
    section
}

/// The shadow of spheres `(centres, radii)` on the plane normal to `axis`.
pub fn project(centres: &[[f64; 3]], radii: &[f64], axis: Axis) -> Section {
    let (a, b) = axis.plane();
    Section {
        kind: SectionKind::Projection { axis },
        centres: centres.iter().map(|p| [p[a], p[b]]).collect(),
        radii: radii.to_vec(),
        sources: (0..centres.len()).collect(),
    }
}

/// Parses `AXIS=OFFSET` or a stack `AXIS=FROM:TO:COUNT` (COUNT evenly spaced offsets from FROM
/// to TO inclusive). The error says what is allowed.
pub fn parse_slices(spec: &str) -> Result<(Axis, Vec<f64>), String> {
    let allowed = "expected AXIS=OFFSET or AXIS=FROM:TO:COUNT with AXIS x, y or z (e.g. z=0 or z=-1e-6:1e-6:5)";
    let (axis, rest) = spec.split_once('=').ok_or_else(|| format!("--slice {spec:?}: {allowed}"))?;
    let axis = Axis::parse(axis).ok_or_else(|| format!("--slice {spec:?}: axis {axis:?} is not x, y or z; {allowed}"))?;
    let number = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let parts: Vec<&str> = rest.split(':').collect();
    let offsets = match parts.as_slice() {
        [one] => vec![number(one).ok_or_else(|| format!("--slice {spec:?}: offset {one:?} is not a finite number; {allowed}"))?],
        [from, to, count] => {
            let (Some(from), Some(to)) = (number(from), number(to)) else {
                return Err(format!("--slice {spec:?}: FROM and TO must be finite numbers; {allowed}"));
            };
            let count: usize = count.trim().parse().ok().filter(|&c| (1..=10_000).contains(&c))
                .ok_or_else(|| format!("--slice {spec:?}: COUNT {count:?} must be an integer from 1 to 10000; {allowed}"))?;
            if count == 1 {
                vec![from]
            } else {
                (0..count).map(|i| from + (to - from) * i as f64 / (count - 1) as f64).collect()
            }
        }
        _ => return Err(format!("--slice {spec:?}: {allowed}")),
    };
    // FROM and TO finite can still give inf or NaN between them (TO - FROM overflows).
    if let Some(bad) = offsets.iter().find(|o| !o.is_finite()) {
        return Err(format!("--slice {spec:?}: gives the offset {bad}; FROM, TO and every offset between them must be finite; {allowed}"));
    }
    Ok((axis, offsets))
}
