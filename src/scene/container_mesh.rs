//! A container of any shape from a triangle mesh: `[domain] boundary = "mesh"`.
//!
//! ```toml
//! [domain]
//! boundary = "mesh"
//! mesh = "beaker.stl"      # STL (binary or ASCII) or Wavefront OBJ, relative to the scene's folder
//! mesh_unit_m = 1e-6       # the length of one file unit in m (default 1: the file is in m)
//! ```
//!
//! The mesh must be closed (every edge shared by exactly two triangles) and consistently wound;
//! particles fill its inside. It is moved so that its bounding box starts at the origin, and the
//! box (`domain.size`) is that bounding box: positions in every output are in those coordinates.
//! Its volume (divergence theorem over the triangles) is the volume the fractions count.
//! Rapier solves the particle-container contacts against the triangles (a Rapier `TriMesh`
//! collider), so every particle has a collider, as in a cylindrical vessel.
//!
//! `scene.resolved.toml` writes the moved mesh inline (`mesh_vertices_m`, `mesh_triangles`),
//! so a resolved scene, a checkpoint and `--resume` read no mesh file.

use crate::files::read_bounded_binary;
use crate::geom::Vec3;
use rapier3d_f64::parry::math::Vector;
use rapier3d_f64::parry::query::PointQuery;
use rapier3d_f64::parry::shape::{TriMesh, TriMeshFlags};
use rustc_hash::FxHashMap;
use std::io::Cursor;
use std::path::Path;

/// The largest mesh file read (bytes): a binary STL of about 1.6 million triangles.
pub const MAX_MESH_FILE_BYTES: u64 = 80 << 20;

/// A closed, outward-wound triangle mesh in m, its bounding box starting at the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct ContainerMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Point queries against a container's inside (parry's oriented `TriMesh`: inside by the
/// angle-weighted pseudo-normals, exact for a closed, consistently wound mesh).
pub struct ContainerInside {
    mesh: TriMesh,
}

impl ContainerInside {
    /// Whether a sphere of radius `r` centred at `p` lies inside the container, clear of its wall.
    pub fn holds(&self, p: &Vec3, r: f64) -> bool {
        let q = Vector::new(p.x, p.y, p.z);
        let projection = self.mesh.project_local_point(q, false);
        projection.is_inside && (q - projection.point).length() >= r
    }
}

impl ContainerMesh {
    /// Reads `file` (STL, binary or ASCII, or OBJ by its extension), scales it by `unit` (m per
    /// file unit), checks it and moves it to the origin. Errors name what is wrong.
    pub fn from_file(file: &Path, unit: f64) -> Result<ContainerMesh, String> {
        let shown = file.display();
        let extension = file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        // Binary STL starts with a free 80-byte header: no magic to check.
        let bytes = read_bounded_binary(file, MAX_MESH_FILE_BYTES, b"", "give a closed STL or OBJ triangle mesh").map_err(|e| e.to_string())?;
        let (vertices, triangles) = match extension.as_deref() {
            Some("stl") => {
                let mesh = stl_io::read_stl(&mut Cursor::new(&bytes)).map_err(|e| format!("{shown}: not a readable STL file ({e})"))?;
                let vertices = mesh.vertices.iter().map(|v| v.0.map(f64::from)).collect::<Vec<_>>();
                let triangles = mesh.faces.iter().map(|f| f.vertices.map(|k| k as u32)).collect();
                (vertices, triangles)
            }
            Some("obj") => {
                let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
                let (models, _) = tobj::load_obj_buf(&mut Cursor::new(&bytes), &options, |_| Err(tobj::LoadError::OpenFileFailed))
                    .map_err(|e| format!("{shown}: not a readable OBJ file ({e})"))?;
                let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
                for model in &models {
                    let first = vertices.len() as u32;
                    vertices.extend(model.mesh.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
                    triangles.extend(model.mesh.indices.chunks_exact(3).map(|c| [first + c[0], first + c[1], first + c[2]]));
                }
                (vertices, triangles)
            }
            _ => return Err(format!("{shown}: a mesh file is allowed as .stl or .obj")),
        };
        let scaled = vertices.iter().map(|v| v.map(|x| x * unit)).collect();
        let mesh = Self::checked(merge_duplicates(scaled, triangles)).map_err(|e| format!("{shown}: {e}"))?;
        Ok(mesh.moved_to_origin())
    }

    /// The inline form (`mesh_vertices_m`, `mesh_triangles`, as scene.resolved.toml writes it),
    /// checked the same way and moved to the origin (a no-op for a resolved scene's own mesh).
    pub fn from_inline(vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<ContainerMesh, String> {
        Ok(Self::checked((vertices, triangles))?.moved_to_origin())
    }

    /// Edge lengths of the bounding box (m).
    pub fn extent(&self) -> [f64; 3] {
        let (lo, hi) = bounds(&self.vertices);
        [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]
    }

    /// The enclosed volume (m^3), by the divergence theorem: the sum of the signed volumes of the
    /// tetrahedra the triangles make with the origin.
    pub fn volume(&self) -> f64 {
        self.triangles.iter().map(|t| signed_volume(&self.vertices, t)).sum()
    }

    /// Point queries against the inside.
    pub fn inside(&self) -> ContainerInside {
        let vertices = self.vertices.iter().map(|v| Vector::new(v[0], v[1], v[2])).collect();
        // `checked` has made it closed and consistently wound, which ORIENTED needs.
        let mesh = TriMesh::with_flags(vertices, self.triangles.clone(), TriMeshFlags::ORIENTED).expect("a checked mesh");
        ContainerInside { mesh }
    }

    /// Checks a mesh and winds it outward: finite coordinates, indices in range, no degenerate
    /// triangle, closed (each edge in exactly two triangles) and consistently wound (each
    /// directed edge once); then its triangles are flipped if its volume is negative.
    fn checked((vertices, mut triangles): (Vec<[f64; 3]>, Vec<[u32; 3]>)) -> Result<ContainerMesh, String> {
        if triangles.len() < 4 {
            return Err(format!("has {} triangles: a closed container needs at least 4", triangles.len()));
        }
        if let Some(k) = vertices.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
            return Err(format!("vertex {k} is not finite: allowed finite coordinates"));
        }
        let (lo, hi) = bounds(&vertices);
        let size = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        let mut directed: FxHashMap<(u32, u32), usize> = FxHashMap::default();
        for (k, t) in triangles.iter().enumerate() {
            if let Some(&i) = t.iter().find(|&&i| i as usize >= vertices.len()) {
                return Err(format!("triangle {k} names vertex {i}, allowed 0 to {}", vertices.len() - 1));
            }
            let [a, b, c] = t.map(|i| Vec3::from(vertices[i as usize]));
            if (b - a).cross(&(c - a)).norm() <= 1e-24 * size * size {
                return Err(format!("triangle {k} is degenerate (zero area): allowed only triangles with three distinct, non-collinear corners"));
            }
            for e in 0..3 {
                let edge = (t[e], t[(e + 1) % 3]);
                if let Some(other) = directed.insert(edge, k) {
                    return Err(format!(
                        "triangles {other} and {k} run along the edge between vertices {} and {} the same way: allowed only a consistently wound mesh (each edge shared by two triangles, traversed once each way)",
                        edge.0, edge.1
                    ));
                }
            }
        }
        if let Some((&(a, b), &k)) = directed.iter().filter(|((a, b), _)| !directed.contains_key(&(*b, *a))).min_by_key(|(_, k)| **k) {
            return Err(format!(
                "is not closed: the edge between vertices {a} and {b} of triangle {k} has no second triangle; allowed only a closed mesh (the container's inside must be sealed)"
            ));
        }
        let mut mesh = ContainerMesh { vertices, triangles: Vec::new() };
        let volume: f64 = triangles.iter().map(|t| signed_volume(&mesh.vertices, t)).sum();
        if volume < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }
        mesh.triangles = triangles;
        if !(mesh.volume() > 0.0) {
            return Err("encloses no volume".to_string());
        }
        Ok(mesh)
    }

    fn moved_to_origin(mut self) -> ContainerMesh {
        let (lo, _) = bounds(&self.vertices);
        for v in &mut self.vertices {
            for a in 0..3 {
                v[a] -= lo[a];
            }
        }
        self
    }
}

/// Joins vertices with equal coordinates (STL repeats them per triangle; OBJ may too), keeping
/// the first, so that edges of neighbouring triangles are the same pair of indices.
fn merge_duplicates(vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut first: FxHashMap<[u64; 3], u32> = FxHashMap::default();
    let mut kept = Vec::new();
    let mut index = Vec::with_capacity(vertices.len());
    for v in &vertices {
        // +0.0 and -0.0 are the same point.
        let key = v.map(|x| (x + 0.0).to_bits());
        let k = *first.entry(key).or_insert_with(|| {
            kept.push(*v);
            kept.len() as u32 - 1
        });
        index.push(k);
    }
    let triangles = triangles.iter().map(|t| t.map(|i| index.get(i as usize).copied().unwrap_or(u32::MAX))).collect();
    (kept, triangles)
}

fn bounds(vertices: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in vertices {
        for a in 0..3 {
            lo[a] = lo[a].min(v[a]);
            hi[a] = hi[a].max(v[a]);
        }
    }
    (lo, hi)
}

fn signed_volume(vertices: &[[f64; 3]], t: &[u32; 3]) -> f64 {
    let [a, b, c] = t.map(|i| Vec3::from(vertices[i as usize]));
    a.dot(&b.cross(&c)) / 6.0
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A cube of edge `l` from the origin, wound outward, as 12 triangles.
    pub(crate) fn cube(l: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let vertices = (0..8).map(|k| [(k & 1) as f64 * l, ((k >> 1) & 1) as f64 * l, ((k >> 2) & 1) as f64 * l]).collect();
        let triangles = vec![
            [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], // z = 0, z = l
            [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], // y = 0, y = l
            [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5], // x = 0, x = l
        ];
        (vertices, triangles)
    }

    #[test]
    fn a_cube_has_its_volume_and_inside_whichever_way_it_is_wound() {
        let (v, t) = cube(2.0);
        let flipped = t.iter().map(|t| [t[0], t[2], t[1]]).collect();
        for mesh in [ContainerMesh::from_inline(v.clone(), t).unwrap(), ContainerMesh::from_inline(v, flipped).unwrap()] {
            assert!((mesh.volume() - 8.0).abs() < 1e-12, "{}", mesh.volume());
            assert_eq!(mesh.extent(), [2.0; 3]);
            let inside = mesh.inside();
            assert!(inside.holds(&Vec3::new(1.0, 1.0, 1.0), 0.99));
            assert!(!inside.holds(&Vec3::new(1.0, 1.0, 1.0), 1.01), "a sphere touching through the faces");
            assert!(inside.holds(&Vec3::new(0.3, 1.7, 0.3), 0.29));
            assert!(!inside.holds(&Vec3::new(0.3, 1.7, 0.3), 0.31));
            assert!(!inside.holds(&Vec3::new(2.5, 1.0, 1.0), 0.1), "outside");
            assert!(!inside.holds(&Vec3::new(-0.1, -0.1, -0.1), 0.0), "outside at a corner");
        }
    }

    #[test]
    fn an_open_or_inconsistent_mesh_is_refused_with_its_edge() {
        let (v, mut t) = cube(1.0);
        let mut open = t.clone();
        open.pop();
        let e = ContainerMesh::from_inline(v.clone(), open).unwrap_err();
        assert!(e.contains("is not closed") && e.contains("edge between vertices"), "{e}");
        t[0] = [0, 1, 2];
        let e = ContainerMesh::from_inline(v.clone(), t).unwrap_err();
        assert!(e.contains("the same way") && e.contains("consistently wound"), "{e}");
        let e = ContainerMesh::from_inline(v, vec![[0, 1, 9]; 4]).unwrap_err();
        assert!(e.contains("names vertex 9"), "{e}");
    }

    #[test]
    fn duplicate_vertices_are_merged_so_an_stl_style_mesh_is_closed() {
        let (v, t) = cube(1.0);
        // Every triangle with its own three vertices, as an STL file stores them.
        let soup: Vec<[f64; 3]> = t.iter().flat_map(|t| t.map(|i| v[i as usize])).collect();
        let indices = (0..t.len() as u32).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        let (merged, triangles) = merge_duplicates(soup, indices);
        assert_eq!(merged.len(), 8);
        assert!((ContainerMesh::from_inline(merged, triangles).unwrap().volume() - 1.0).abs() < 1e-12);
    }
}
