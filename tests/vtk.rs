//! VTK snapshots read back by parsers written here, independently of the writer.

use std::collections::HashMap;
use std::path::Path;

use flocdem::io::vtk::{ParticleAnalysis, write_legacy_vtk, write_vtp};
use flocdem::geom::{Dim, Vec3};
use flocdem::snapshot::{ParticleSet, Snapshot};

/// Five particles with values whose decimal forms are not short (round trip must be exact).
fn five_particle_snapshot() -> Snapshot {
    let positions: Vec<Vec3> = (0..5)
        .map(|i| {
            let i = i as f64;
            Vec3::new(1.0e-6 * (i + 1.0 / 3.0), -2.5e-6 * i.sqrt(), 1.0e-7 * i * std::f64::consts::PI)
        })
        .collect();
    Snapshot {
        step: 1234,
        time: 0.125,
        particles: ParticleSet {
            dim: Dim::Three,
            ids: vec![10, 11, 12, 13, 14],
            positions,
            radii: vec![5.0e-7, 5.1e-7, 7.3e-7, 1.0e-6 / 3.0, 6.0e-7],
            species: vec![0, 1, 0, 2, 1],
            labels: None,
            sim_box: None,
        },
        velocities: (0..5).map(|i| Vec3::new(1e-6 * i as f64, -3.3e-7, 2.0f64.sqrt() * 1e-8)).collect(),
        angular_velocities: vec![Vec3::zeros(); 5],
        contacts: vec![],
    }
}

const AGGREGATES: [u64; 5] = [0, 0, 1, 1, 2];
const COORDINATION: [f64; 5] = [1.0, 2.0, 1.0, 0.5, 0.0];

/// A legacy VTK file as read by a minimal reader: points, vertex cells, point-data arrays
/// (SCALARS, VECTORS and the arrays of a FIELD block, all by name).
struct LegacyVtk {
    dataset: String,
    points: Vec<[f64; 3]>,
    vertices: Vec<Vec<usize>>,
    scalars: HashMap<String, (String, Vec<f64>)>,
    vectors: HashMap<String, Vec<[f64; 3]>>,
}

fn parse_legacy(path: &Path) -> LegacyVtk {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("# vtk DataFile Version"));
    let _title = lines.next().unwrap();
    assert_eq!(lines.next().unwrap().trim(), "ASCII");
    let rest: Vec<&str> = lines.flat_map(str::split_whitespace).collect();
    let mut t = rest.into_iter();
    let mut next = || t.next();
    assert_eq!(next(), Some("DATASET"));
    let dataset = next().unwrap().to_string();
    let mut out =
        LegacyVtk { dataset, points: vec![], vertices: vec![], scalars: HashMap::new(), vectors: HashMap::new() };
    let mut n_point_data = None;
    while let Some(keyword) = next() {
        match keyword {
            "POINTS" => {
                let n: usize = next().unwrap().parse().unwrap();
                assert_eq!(next(), Some("double"));
                for _ in 0..n {
                    let p = [0, 1, 2].map(|_| next().unwrap().parse::<f64>().unwrap());
                    out.points.push(p);
                }
            }
            "VERTICES" => {
                let n: usize = next().unwrap().parse().unwrap();
                let size: usize = next().unwrap().parse().unwrap();
                let mut read = 0;
                for _ in 0..n {
                    let k: usize = next().unwrap().parse().unwrap();
                    out.vertices.push((0..k).map(|_| next().unwrap().parse().unwrap()).collect());
                    read += k + 1;
                }
                assert_eq!(read, size, "VERTICES size field");
            }
            "POINT_DATA" => n_point_data = Some(next().unwrap().parse::<usize>().unwrap()),
            "SCALARS" => {
                let name = next().unwrap().to_string();
                let kind = next().unwrap().to_string();
                assert_eq!(next(), Some("1"));
                assert_eq!((next(), next()), (Some("LOOKUP_TABLE"), Some("default")));
                let n = n_point_data.expect("SCALARS before POINT_DATA");
                let values = (0..n).map(|_| next().unwrap().parse::<f64>().unwrap()).collect();
                out.scalars.insert(name, (kind, values));
            }
            "VECTORS" => {
                let name = next().unwrap().to_string();
                assert_eq!(next(), Some("double"));
                let n = n_point_data.expect("VECTORS before POINT_DATA");
                let values = (0..n).map(|_| [0, 1, 2].map(|_| next().unwrap().parse::<f64>().unwrap())).collect();
                out.vectors.insert(name, values);
            }
            "FIELD" => {
                let _field_name = next().unwrap();
                let arrays: usize = next().unwrap().parse().unwrap();
                for _ in 0..arrays {
                    let name = next().unwrap().to_string();
                    let components: usize = next().unwrap().parse().unwrap();
                    let tuples: usize = next().unwrap().parse().unwrap();
                    let kind = next().unwrap().to_string();
                    assert_eq!(components, 1, "{name}");
                    assert_eq!(Some(tuples), n_point_data, "{name}: one tuple per point");
                    let values = (0..tuples).map(|_| next().unwrap().parse::<f64>().unwrap()).collect();
                    out.scalars.insert(name, (kind, values));
                }
            }
            other => panic!("unexpected legacy VTK keyword {other}"),
        }
    }
    assert_eq!(n_point_data, Some(out.points.len()));
    out
}

#[test]
fn legacy_vtk_round_trips_points_and_every_point_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("000001.vtk");
    let snapshot = five_particle_snapshot();
    let analysis = ParticleAnalysis { aggregate: Some(&AGGREGATES), coordination_number: Some(&COORDINATION), surface: None };
    write_legacy_vtk(&path, &snapshot, analysis).unwrap();

    let vtk = parse_legacy(&path);
    assert_eq!(vtk.dataset, "POLYDATA");
    let expected_points: Vec<[f64; 3]> = snapshot.particles.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    assert_eq!(vtk.points, expected_points, "positions must round-trip exactly");
    let expected_vertices: Vec<Vec<usize>> = (0..5).map(|i| vec![i]).collect();
    assert_eq!(vtk.vertices, expected_vertices, "one vertex cell per particle");

    let scalar = |name: &str| vtk.scalars.get(name).unwrap_or_else(|| panic!("missing {name}"));
    assert_eq!(scalar("radius"), &("double".to_string(), snapshot.particles.radii.clone()));
    let as_f64 = |v: &[u64]| v.iter().map(|&x| x as f64).collect::<Vec<_>>();
    assert_eq!(scalar("id"), &("int".to_string(), as_f64(&snapshot.particles.ids)));
    assert_eq!(scalar("aggregate"), &("int".to_string(), as_f64(&AGGREGATES)));
    let species: Vec<f64> = snapshot.particles.species.iter().map(|&s| f64::from(s)).collect();
    assert_eq!(scalar("species"), &("int".to_string(), species));
    assert_eq!(scalar("coordination_number").1, COORDINATION.to_vec());
    let expected_velocity: Vec<[f64; 3]> = snapshot.velocities.iter().map(|v| [v.x, v.y, v.z]).collect();
    assert_eq!(vtk.vectors["velocity"], expected_velocity);
    for name in vtk.scalars.keys().chain(vtk.vectors.keys()) {
        assert!(!name.contains(char::is_whitespace), "field name {name:?}");
    }
}

#[test]
fn legacy_vtk_without_analysis_uses_the_snapshot_labels_and_omits_coordination() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("labels.vtk");
    let mut snapshot = five_particle_snapshot();
    snapshot.particles.labels = Some(vec![7, 7, 7, 8, 8]);
    write_legacy_vtk(&path, &snapshot, ParticleAnalysis::default()).unwrap();
    let vtk = parse_legacy(&path);
    assert_eq!(vtk.scalars["aggregate"].1, vec![7.0, 7.0, 7.0, 8.0, 8.0]);
    assert!(!vtk.scalars.contains_key("coordination_number"));
}

#[test]
fn an_empty_snapshot_gives_a_valid_empty_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.vtk");
    let mut snapshot = five_particle_snapshot();
    let p = &mut snapshot.particles;
    for v in [&mut p.positions, &mut snapshot.velocities, &mut snapshot.angular_velocities] {
        v.clear();
    }
    p.ids.clear();
    p.radii.clear();
    p.species.clear();
    write_legacy_vtk(&path, &snapshot, ParticleAnalysis::default()).unwrap();
    let vtk = parse_legacy(&path);
    assert!(vtk.points.is_empty() && vtk.vertices.is_empty());
}

#[test]
fn vtp_is_polydata_of_vertices_only_with_every_field_round_tripped() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("000001.vtp");
    let snapshot = five_particle_snapshot();
    let analysis = ParticleAnalysis { aggregate: Some(&AGGREGATES), coordination_number: Some(&COORDINATION), surface: None };
    write_vtp(&path, &snapshot, analysis).unwrap();

    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("PolyData"));
    assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
    assert_eq!(root.attribute("compressor"), None);
    // OVITO's format check: <VTKFile> is the first thing after the declaration (no comment), and
    // <Piece> the first element inside <PolyData>.
    assert_eq!(doc.root().children().find(|n| !n.is_text()), Some(root), "nothing before <VTKFile>");
    let poly_data = root.children().find(|n| n.is_element()).unwrap();
    assert!(poly_data.has_tag_name("PolyData"));
    let piece = poly_data.children().find(|n| n.is_element()).unwrap();
    assert!(piece.has_tag_name("Piece"), "first element in PolyData: {:?}", piece.tag_name());
    // What OVITO's VTP particle reader requires (vertices only, one per point).
    assert_eq!(piece.attribute("NumberOfPoints"), Some("5"));
    assert_eq!(piece.attribute("NumberOfVerts"), Some("5"));
    for count in ["NumberOfLines", "NumberOfStrips", "NumberOfPolys"] {
        assert_eq!(piece.attribute(count), Some("0"));
    }
    let array = |section: &str, name: &str| -> (usize, Vec<f64>) {
        let parent = piece.children().find(|n| n.has_tag_name(section)).unwrap();
        let node = parent
            .children()
            .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
            .unwrap_or_else(|| panic!("no {section}/{name}"));
        assert_eq!(node.attribute("format"), Some("ascii"));
        let components: usize = node.attribute("NumberOfComponents").unwrap().parse().unwrap();
        let values = node.text().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
        (components, values)
    };
    let flat = |v: &[Vec3]| v.iter().flat_map(|x| [x.x, x.y, x.z]).collect::<Vec<_>>();
    assert_eq!(array("Points", "Points"), (3, flat(&snapshot.particles.positions)));
    assert_eq!(array("PointData", "radius"), (1, snapshot.particles.radii.clone()));
    assert_eq!(array("PointData", "aggregate").1, vec![0.0, 0.0, 1.0, 1.0, 2.0]);
    assert_eq!(array("PointData", "species").1, vec![0.0, 1.0, 0.0, 2.0, 1.0]);
    assert_eq!(array("PointData", "id").1, vec![10.0, 11.0, 12.0, 13.0, 14.0]);
    assert_eq!(array("PointData", "coordination_number").1, COORDINATION.to_vec());
    assert_eq!(array("PointData", "velocity"), (3, flat(&snapshot.velocities)));
    assert_eq!(array("Verts", "connectivity").1, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    assert_eq!(array("Verts", "offsets").1, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
    let field = |name: &str| -> f64 {
        let data = poly_data.children().find(|n| n.has_tag_name("FieldData")).expect("FieldData");
        let node = data.children().find(|n| n.attribute("Name") == Some(name)).unwrap();
        node.text().unwrap().trim().parse().unwrap()
    };
    assert_eq!(field("TimeValue"), snapshot.time);
    assert_eq!(field("Step"), snapshot.step as f64);
}

#[test]
fn mismatched_analysis_or_non_finite_state_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.vtk");
    let snapshot = five_particle_snapshot();
    let short = [0u64; 4];
    let analysis = ParticleAnalysis { aggregate: Some(&short), coordination_number: None, surface: None };
    assert!(write_legacy_vtk(&path, &snapshot, analysis).is_err());
    let mut broken = snapshot.clone();
    broken.particles.positions[2].x = f64::NAN;
    assert!(write_vtp(&path, &broken, ParticleAnalysis::default()).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no file, no temporary left");
}
