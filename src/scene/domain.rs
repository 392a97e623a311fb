//! `[domain]`: the box, its boundaries, and whether motion is planar.

use super::container_mesh::ContainerMesh;
use super::{KeyError, SpeciesSection, check_range};
use crate::geom::{SimBox, Vec3};
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};
use std::path::Path;

/// What happens at the box faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// Fixed walls at the box faces.
    Walls,
    /// A closed cylindrical vessel (3D only): axis along z through the box's centre, diameter
    /// the box's x and y edges (equal), height its z edge; its wall, floor and lid are Rapier
    /// colliders ([`CYLINDER_SEGMENTS`] flat staves round the side).
    Cylinder,
    /// A closed container from a triangle mesh file (3D only; `mesh`, `mesh_unit_m`): the box is
    /// its bounding box; Rapier solves particle-container contacts ([`ContainerMesh`]).
    Mesh,
    /// Periodic along every axis of motion (x, y; and z in 3D).
    Periodic,
}

/// `[domain]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSection {
    /// Motion in the z = 0 plane only (default false). Particles stay spheres; fractions are area fractions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planar: Option<bool>,
    /// `walls`, `periodic`, `cylinder` or `mesh` (default `periodic`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary: Option<Boundary>,
    /// Box edge lengths, m: `[x, y]` in planar scenes, `[x, y, z]` in 3D. Default: a square or cube
    /// holding the species' counts at their volume fractions (with `boundary = "mesh"`: the
    /// mesh's bounding box, not to be given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<Vec<f64>>,
    /// The container's triangle mesh with `boundary = "mesh"`: an STL (binary or ASCII) or OBJ
    /// file, relative to the scene's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// The length of one unit of the mesh file, m (default 1; 1e-6 for a file in micrometres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_unit_m: Option<f64>,
    /// The mesh inline instead of `mesh` (what scene.resolved.toml writes): corners in m...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_vertices_m: Option<Vec<[f64; 3]>>,
    /// ... and triangles as three indices into `mesh_vertices_m` each.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_triangles: Option<Vec<[u32; 3]>>,
}

/// Relative disagreement allowed between the box volumes implied by several species' count and fraction.
const FRACTION_CONSISTENCY: f64 = 0.01;

/// `[domain]` resolved (serializes as the section, a mesh inline).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Domain {
    /// Motion in the z = 0 plane only.
    pub planar: bool,
    pub boundary: Boundary,
    /// Box edge lengths, m: two in planar scenes, three in 3D.
    pub size: Vec<f64>,
    /// The container of a `mesh` boundary, moved into the box.
    #[serde(flatten)]
    pub mesh: Option<ContainerMesh>,
}

/// A container mesh writes itself as the section's inline keys.
impl Serialize for ContainerMesh {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(2))?;
        map.serialize_entry("mesh_vertices_m", &self.vertices)?;
        map.serialize_entry("mesh_triangles", &self.triangles)?;
        map.end()
    }
}

/// Flat staves round a cylindrical vessel's side: the polygon's inscribed circle is the vessel's
/// wall, so a particle touching a stave's middle touches the cylinder, and one at a joint is
/// R (1/cos(pi/M) - 1) = 3e-4 R further out.
pub const CYLINDER_SEGMENTS: usize = 128;

/// A cylindrical vessel: axis through `centre` (x, y; m) along z, `radius` and `height` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vessel {
    pub centre: [f64; 2],
    pub radius: f64,
    pub height: f64,
}

impl Vessel {
    /// Whether a sphere of radius `r` at `p` is inside the vessel's side (the polygon's
    /// inscribed circle; its floor and lid are the box's z faces).
    pub fn holds(&self, p: &Vec3, r: f64) -> bool {
        let (dx, dy) = (p.x - self.centre[0], p.y - self.centre[1]);
        (dx * dx + dy * dy).sqrt() <= self.radius - r
    }
}

/// The vessel of a `cylinder` boundary with box edges `size`.
fn vessel_of(boundary: Boundary, size: &[f64]) -> Option<Vessel> {
    (boundary == Boundary::Cylinder).then(|| Vessel { centre: [size[0] / 2.0, size[1] / 2.0], radius: size[0] / 2.0, height: size[2] })
}

/// The volume (area) particles fill for `boundary`, box edges `size` and a container `mesh`:
/// the mesh's, a vessel's, or the box's.
fn measure_of(boundary: Boundary, size: &[f64], mesh: Option<&ContainerMesh>) -> f64 {
    if let Some(mesh) = mesh {
        return mesh.volume();
    }
    match vessel_of(boundary, size) {
        Some(v) => std::f64::consts::PI * v.radius * v.radius * v.height,
        None => size.iter().product(),
    }
}

impl Domain {
    /// Volume (3D, m^3: the box's, a vessel's or a container mesh's) or area (planar, m^2).
    pub fn measure(&self) -> f64 {
        measure_of(self.boundary, &self.size, self.mesh.as_ref())
    }

    /// The cylindrical vessel of a `cylinder` boundary.
    pub fn vessel(&self) -> Option<Vessel> {
        vessel_of(self.boundary, &self.size)
    }

    /// The surface of a closed container (a `mesh`, or a `cylinder`'s stave polygon with its
    /// floor and lid) as corners (m) and outward-wound triangles; `None` for a box.
    pub fn container_surface(&self) -> Option<(Vec<[f64; 3]>, Vec<[u32; 3]>)> {
        if let Some(mesh) = &self.mesh {
            return Some((mesh.vertices.clone(), mesh.triangles.clone()));
        }
        let v = self.vessel()?;
        // Stave k is tangent to the circle at angle 2 pi k / M: the polygon's corners lie between
        // staves, at the circumradius.
        let m = CYLINDER_SEGMENTS;
        let corner = v.radius / (std::f64::consts::PI / m as f64).cos();
        let mut vertices = Vec::with_capacity(2 * m + 2);
        for z in [0.0, v.height] {
            for k in 0..m {
                let angle = (2.0 * k as f64 + 1.0) * std::f64::consts::PI / m as f64;
                vertices.push([v.centre[0] + corner * angle.cos(), v.centre[1] + corner * angle.sin(), z]);
            }
        }
        vertices.push([v.centre[0], v.centre[1], 0.0]);
        vertices.push([v.centre[0], v.centre[1], v.height]);
        let (floor, lid) = ((2 * m) as u32, (2 * m + 1) as u32);
        let mut triangles = Vec::with_capacity(4 * m);
        for k in 0..m as u32 {
            let next = (k + 1) % m as u32;
            let (a, b, c, d) = (k, next, k + m as u32, next + m as u32);
            triangles.extend([[a, b, d], [a, d, c], [floor, b, a], [lid, c, d]]);
        }
        Some((vertices, triangles))
    }

    /// The box as `[0, L)` along each axis, with periodic flags; planar boxes have zero z extent.
    pub fn sim_box(&self) -> SimBox {
        let (size, planar) = (&self.size, self.planar);
        let periodic = self.boundary == Boundary::Periodic;
        let hi = Vec3::new(size[0], size[1], if planar { 0.0 } else { size[2] });
        SimBox { lo: Vec3::zeros(), hi, periodic: [periodic, periodic, periodic && !planar] }
    }
}

impl DomainSection {
    /// The container mesh of a `mesh` boundary, read from `scene_dir` or inline; `None` for
    /// other boundaries (which must not have the mesh keys).
    fn container_mesh(&self, boundary: Boundary, scene_dir: &Path) -> Result<Option<ContainerMesh>, KeyError> {
        let inline = (self.mesh_vertices_m.as_ref(), self.mesh_triangles.as_ref());
        if boundary != Boundary::Mesh {
            let given = [("mesh", self.mesh.is_some()), ("mesh_unit_m", self.mesh_unit_m.is_some()), ("mesh_vertices_m", inline.0.is_some()), ("mesh_triangles", inline.1.is_some())];
            return match given.iter().find(|(_, g)| *g) {
                Some((key, _)) => Err(KeyError::new(format!("domain.{key}"), "is for boundary = \"mesh\" only: set boundary = \"mesh\" or leave it out")),
                None => Ok(None),
            };
        }
        if let Some(unit) = self.mesh_unit_m {
            check_range("domain.mesh_unit_m", unit, 0.0, false, 1.0, "m per file unit")?;
        }
        let mesh = match (&self.mesh, inline) {
            (Some(file), (None, None)) => {
                let path = scene_dir.join(file);
                ContainerMesh::from_file(&path, self.mesh_unit_m.unwrap_or(1.0)).map_err(|e| KeyError::new("domain.mesh", e))?
            }
            (None, (Some(vertices), Some(triangles))) => {
                if self.mesh_unit_m.is_some() {
                    return Err(KeyError::new("domain.mesh_unit_m", "is for a mesh file (mesh = \"FILE\"): inline corners are in m"));
                }
                ContainerMesh::from_inline(vertices.clone(), triangles.clone()).map_err(|e| KeyError::new("domain.mesh_triangles", format!("the inline mesh {e}")))?
            }
            (None, (None, None)) => {
                return Err(KeyError::new("domain.mesh", "is missing: boundary = \"mesh\" needs mesh = \"FILE\" (a closed STL or OBJ triangle mesh, relative to the scene's folder)"));
            }
            _ => {
                return Err(KeyError::new(
                    "domain.mesh",
                    "give either mesh (a file) or both mesh_vertices_m and mesh_triangles (inline, as scene.resolved.toml writes them)",
                ));
            }
        };
        Ok(Some(mesh))
    }

    pub(super) fn resolve(&self, species: &[SpeciesSection], scene_dir: &Path) -> Result<Domain, KeyError> {
        let planar = self.planar.unwrap_or(false);
        let dims = if planar { 2 } else { 3 };
        let boundary = self.boundary.unwrap_or(Boundary::Periodic);
        let cylinder = boundary == Boundary::Cylinder;
        if planar && matches!(boundary, Boundary::Cylinder | Boundary::Mesh) {
            let name = if cylinder { "cylinder" } else { "mesh" };
            return Err(KeyError::new("domain.boundary", format!("is \"{name}\", which is 3D only: allowed in planar scenes \"walls\" or \"periodic\"")));
        }
        let mesh = self.container_mesh(boundary, scene_dir)?;
        let largest_diameter = species.iter().map(|s| 2.0 * s.radius.upper_bound()).fold(0.0, f64::max);
        let size = match (&self.size, &mesh) {
            (given, Some(mesh)) => {
                let extent = mesh.extent().to_vec();
                if let Some(given) = given
                    && (given.len() != 3 || (0..3).any(|a| (given[a] - extent[a]).abs() > 1e-9 * extent[a]))
                {
                    return Err(KeyError::new(
                        "domain.size",
                        format!("is set by the mesh's bounding box ([{:e}, {:e}, {:e}] m) with boundary = \"mesh\": leave it out", extent[0], extent[1], extent[2]),
                    ));
                }
                for (k, &l) in extent.iter().enumerate() {
                    check_range(&format!("domain.size[{k}] (the mesh's bounding box)"), l, 0.0, false, 1.0, "m")?;
                }
                let measure = mesh.volume();
                for (i, s) in species.iter().enumerate() {
                    let Some(n) = s.count else {
                        continue;
                    };
                    if let Some(f) = s.volume_fraction {
                        let implied = n as f64 * s.mean_solid_measure(planar) / measure;
                        if (implied - f).abs() > 1e-9 * f {
                            return Err(KeyError::new(
                                format!("species[{i}]"),
                                format!("count gives volume_fraction {implied:.6e} in this mesh, not {f:e}: give one of them"),
                            ));
                        }
                    }
                }
                extent
            }
            (Some(size), None) => {
                if size.len() != dims {
                    return Err(KeyError::new(
                        "domain.size",
                        format!("has {} entries, allowed {dims} ([x, y{}] in m)", size.len(), if planar { "" } else { ", z" }),
                    ));
                }
                for (k, &l) in size.iter().enumerate() {
                    check_range(&format!("domain.size[{k}]"), l, 0.0, false, 1.0, "m")?;
                }
                if cylinder && (size[0] - size[1]).abs() > 1e-12 * size[0] {
                    return Err(KeyError::new(
                        "domain.size",
                        format!("is [{:e}, {:e}, {:e}]: a cylinder's x and y edges are its diameter, allowed only equal", size[0], size[1], size[2]),
                    ));
                }
                let measure = measure_of(boundary, size, None);
                for (i, s) in species.iter().enumerate() {
                    // Both may be given (a resolved scene holds both) only if they agree.
                    if let (Some(n), Some(f)) = (s.count, s.volume_fraction) {
                        let implied = n as f64 * s.mean_solid_measure(planar) / measure;
                        if (implied - f).abs() > 1e-9 * f {
                            return Err(KeyError::new(
                                format!("species[{i}]"),
                                format!("count gives volume_fraction {implied:.6e} in this box, not {f:e}: give one of them"),
                            ));
                        }
                    }
                }
                size.clone()
            }
            (None, None) => {
                let mut measure: Option<f64> = None;
                for (i, s) in species.iter().enumerate() {
                    let (Some(n), Some(f)) = (s.count, s.volume_fraction) else {
                        return Err(KeyError::new(
                            format!("species[{i}]"),
                            "needs both count and volume_fraction when domain.size is not set",
                        ));
                    };
                    let m = n as f64 * s.mean_solid_measure(planar) / f;
                    if let Some(m0) = measure {
                        if (m - m0).abs() > FRACTION_CONSISTENCY * m0 {
                            return Err(KeyError::new(
                                format!("species[{i}].volume_fraction"),
                                "implies another box than species[0]: give domain.size, or fractions in proportion to the counts",
                            ));
                        }
                    } else {
                        measure = Some(m);
                    }
                }
                // A cylinder as tall as it is wide: pi D^3 / 4 = V.
                let measure = measure.expect("at least one species");
                let edge = if cylinder { (4.0 * measure / std::f64::consts::PI).cbrt() } else { measure.powf(1.0 / dims as f64) };
                // The same bound as a given size, or scene.resolved.toml (which records the size)
                // would not resolve again (found by fuzzing).
                if !(edge.is_finite() && edge > 0.0 && edge <= 1.0) {
                    return Err(KeyError::new(
                        "domain.size",
                        format!("from count and volume_fraction is {edge:e} m, allowed (0, 1] m: raise volume_fraction or lower count"),
                    ));
                }
                vec![edge; dims]
            }
        };
        // A box must hold a particle comfortably; a periodic box must also keep a particle from meeting
        // its own image (minimum image needs L > 2 (2 r_max + interaction range)).
        let min_edge = if boundary == Boundary::Periodic { 4.0 * largest_diameter } else { 2.0 * largest_diameter };
        for (k, &l) in size.iter().enumerate() {
            if l < min_edge {
                return Err(KeyError::new(
                    format!("domain.size[{k}]"),
                    format!(
                        "is {l:e} m, allowed at least {min_edge:e} m ({} the largest particle diameter{})",
                        if boundary == Boundary::Periodic { "4 x" } else { "2 x" },
                        if boundary == Boundary::Periodic { " in a periodic box" } else { "" }
                    ),
                ));
            }
        }
        Ok(Domain { planar, boundary, size, mesh })
    }
}
