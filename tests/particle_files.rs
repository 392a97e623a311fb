//! Particle-file reader: every accepted format, and every bad input rejected with exit code 2
//! and one line naming the file, the line and what is allowed.

use std::path::{Path, PathBuf};
use std::process::Command;

use flocdem::io::particle_file::{ReadOptions, read_particle_file, read_particle_file_with};
use flocdem::geom::Dim;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn csv_with_z_column_reads_as_3d_with_ids_labels_and_species() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "a.csv",
        "id,x,y,z,r,aggregate,species\n7,0,0,0,1,3,0\n9,2,0,0,1,3,1\n",
    );
    let s = read_particle_file(&p, None).unwrap();
    assert_eq!(s.dim, Dim::Three);
    assert_eq!(s.ids, vec![7, 9]);
    assert_eq!(s.labels, Some(vec![3, 3]));
    assert_eq!(s.species, vec![0, 1]);
    assert_eq!(s.positions[1].x, 2.0);
    assert_eq!(s.radii, vec![1.0, 1.0]);
    assert!(s.sim_box.is_none());
}

#[test]
fn csv_without_z_reads_as_2d_and_row_order_gives_ids() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "a.csv", "x, y, r\n0,0,1\n2,0,1\n");
    let s = read_particle_file(&p, None).unwrap();
    assert_eq!(s.dim, Dim::Two);
    assert_eq!(s.ids, vec![0, 1]);
    assert!(s.labels.is_none());
}

#[test]
fn flocdem_snapshot_columns_are_read_and_extra_columns_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "000010.csv",
        "id,species,x_m,y_m,z_m,r_m,vx_m_s,vy_m_s,vz_m_s\n0,bacteria,0,0,0,1e-6,0,0,0\n1,clay,2e-6,0,0,1e-6,1,2,3\n2,bacteria,4e-6,0,0,1e-6,0,0,0\n",
    );
    let s = read_particle_file(&p, None).unwrap();
    assert_eq!(s.dim, Dim::Three);
    assert_eq!(s.species, vec![0, 1, 0]);
    assert_eq!(s.radii[2], 1e-6);
}

#[test]
fn planar_file_with_zero_z_reads_as_2d_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "a.csv", "x,y,z,r\n0,0,0,1\n2,0,0,1\n");
    let s = read_particle_file(&p, Some(Dim::Two)).unwrap();
    assert_eq!(s.dim, Dim::Two);
}

const LAMMPS_TWO_FRAMES: &str = "ITEM: TIMESTEP
0
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS pp pp ff
0 10
0 10
-5 5
ITEM: ATOMS id type x y z radius vx
1 1 1 1 0 0.5 0
2 2 2 1 0 0.5 0
ITEM: TIMESTEP
100
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS pp pp ff
0 10
0 10
-5 5
ITEM: ATOMS id type x y z radius vx
1 1 0.2 1 0 0.5 0
2 2 9.4 1 0 0.5 0
";

#[test]
fn lammps_dump_gives_last_frame_box_and_periodic_flags() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "dump.txt", LAMMPS_TWO_FRAMES);
    let s = read_particle_file(&p, None).unwrap();
    assert_eq!(s.dim, Dim::Three);
    assert_eq!(s.positions[0].x, 0.2);
    assert_eq!(s.positions[1].x, 9.4);
    assert_eq!(s.species, vec![1, 2]);
    let b = s.sim_box.unwrap();
    assert_eq!(b.periodic, [true, true, false]);
    assert_eq!(b.hi.x, 10.0);
    assert_eq!(b.lo.z, -5.0);
    let first = read_particle_file_with(
        &p,
        &ReadOptions {
            dim: None,
            frame: Some(0),
        },
    )
    .unwrap();
    assert_eq!(first.positions[1].x, 2.0);
}

#[test]
fn lammps_scaled_coordinates_and_diameters_are_converted() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "dump.txt",
        "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n-2 2\n0 4\n0 8\nITEM: ATOMS id xs ys zs diameter\n4 0.5 0.25 0.5 3\n",
    );
    let s = read_particle_file(&p, None).unwrap();
    assert_eq!(s.positions[0], flocdem::geom::Vec3::new(0.0, 1.0, 4.0));
    assert_eq!(s.radii[0], 1.5);
}

/// Runs `flocdem analyze FILE` and returns (exit code, stderr).
fn analyze(file: &Path, extra: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .arg("analyze")
        .arg(file)
        .args(extra)
        .arg("-o")
        .arg(file.with_extension("out.csv"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Each bad file must exit 2 with one line that names the file and contains `expect`.
fn assert_rejected(name: &str, text: &str, extra: &[&str], expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), name, text);
    let (code, err) = analyze(&p, extra);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr {err}");
    assert_eq!(err.trim().lines().count(), 1, "{name}: not one line: {err}");
    assert!(
        err.contains(name),
        "{name}: message does not name the file: {err}"
    );
    for e in expect {
        assert!(err.contains(e), "{name}: message lacks `{e}`: {err}");
    }
    assert!(
        !p.with_extension("out.csv").exists(),
        "{name}: output written despite the error"
    );
}

#[test]
fn missing_radius_column_exits_2_naming_the_columns_allowed() {
    assert_rejected(
        "norad.csv",
        "x,y,z\n0,0,0\n",
        &[],
        &["line 1", "missing column(s) r", "x,y,z,r"],
    );
}

#[test]
fn non_numeric_cell_exits_2_naming_line_and_column() {
    assert_rejected(
        "text.csv",
        "x,y,z,r\n0,0,0,1\n2,abc,0,1\n",
        &[],
        &["line 3", "column 2 (`y`)", "not a number"],
    );
}

#[test]
fn nan_and_infinite_cells_exit_2() {
    assert_rejected(
        "nan.csv",
        "x,y,z,r\n0,0,NaN,1\n",
        &[],
        &["line 2", "column 3 (`z`)", "not finite"],
    );
    assert_rejected(
        "inf.csv",
        "x,y,z,r\n0,0,0,inf\n",
        &[],
        &["line 2", "column 4 (`r`)", "not finite"],
    );
}

#[test]
fn zero_or_negative_radius_exits_2() {
    assert_rejected(
        "zero.csv",
        "x,y,r\n0,0,1\n5,0,0\n",
        &[],
        &["line 3", "must be > 0"],
    );
    assert_rejected(
        "neg.csv",
        "x,y,r\n0,0,-1\n",
        &[],
        &["line 2", "must be > 0"],
    );
}

#[test]
fn duplicate_ids_exit_2_naming_both_lines() {
    assert_rejected(
        "dup.csv",
        "id,x,y,r\n1,0,0,1\n2,2,0,1\n1,4,0,1\n",
        &[],
        &["line 4", "id 1", "line 2", "unique"],
    );
}

#[test]
fn empty_file_and_header_only_file_exit_2() {
    assert_rejected("empty.csv", "", &[], &["is empty"]);
    assert_rejected("blank.csv", "\n  \n", &[], &["is empty"]);
    assert_rejected("header.csv", "x,y,z,r\n", &[], &["no particles"]);
}

#[test]
fn nonzero_z_when_2d_is_asked_exits_2() {
    assert_rejected(
        "planar.csv",
        "x,y,z,r\n0,0,0,1\n2,0,0.1,1\n",
        &["--dim", "2"],
        &["line 3", "2D", "z = 0"],
    );
}

#[test]
fn three_d_asked_without_z_column_exits_2() {
    assert_rejected(
        "flat.csv",
        "x,y,r\n0,0,1\n",
        &["--dim", "3"],
        &["no z column"],
    );
}

#[test]
fn deeply_overlapping_particles_exit_2_naming_both_lines() {
    // Centre distance 0.9 < 0.5 (1 + 1): far beyond any contact.
    assert_rejected(
        "deep.csv",
        "x,y,r\n0,0,1\n5,5,1\n0.9,0,1\n",
        &[],
        &["lines 2 and 4", "overlap far beyond contact"],
    );
}

#[test]
fn deep_overlap_across_a_periodic_boundary_is_found() {
    let text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z radius\n1 1 0.1 5 5 1\n2 1 9.8 5 5 1\n";
    assert_rejected(
        "wrap.dump",
        text,
        &[],
        &["lines 10 and 11", "overlap far beyond contact"],
    );
}

#[test]
fn ragged_csv_line_exits_2() {
    assert_rejected(
        "ragged.csv",
        "x,y,r\n0,0,1\n2,0\n",
        &[],
        &["line 3", "header has 3"],
    );
}

#[test]
fn truncated_lammps_dump_exits_2() {
    let text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z radius\n1 1 1 1 1 0.5\n";
    assert_rejected("short.dump", text, &[], &["line 11", "says 3"]);
}

#[test]
fn lammps_dump_without_radius_exits_2() {
    let text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z\n1 1 1 1 1\n";
    assert_rejected("norad.dump", text, &[], &["line 9", "radius"]);
}

#[test]
fn negative_aggregate_label_exits_2() {
    assert_rejected(
        "label.csv",
        "x,y,r,aggregate\n0,0,1,-3\n",
        &[],
        &["line 2", "`aggregate`", "unsigned integer"],
    );
}

#[test]
fn missing_input_file_exits_2_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("absent.csv");
    let (code, err) = analyze(&p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("absent.csv") && err.contains("no such file"),
        "{err}"
    );
}

#[test]
fn bad_flags_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ok.csv", "x,y,r\n0,0,1\n2,0,1\n");
    let (code, err) = analyze(&p, &["--probe-radius", "-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--probe-radius"), "{err}");
    let (code, err) = analyze(&p, &["--contact-tolerance", "nan"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--contact-tolerance"), "{err}");
    let (code, _) = analyze(&p, &["--dim", "4"]);
    assert_eq!(code, 2);
}

#[test]
fn lammps_chain_across_periodic_boundary_is_one_aggregate_of_full_length() {
    // Five touching spheres of radius 0.5 at x = 8, 9, 0, 1, 2 in a periodic box of length 10:
    // one chain through the boundary, longest dimension 5 diameters = 5.
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n5\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z radius\n",
    );
    for (i, x) in [8.0, 9.0, 0.0, 1.0, 2.0].iter().enumerate() {
        text.push_str(&format!("{} 1 {x} 5 5 0.5\n", i + 1));
    }
    let p = write(dir.path(), "chain.dump", &text);
    let out = p.with_extension("out.csv");
    let (code, err) = analyze(&p, &[]);
    assert_eq!(code, 0, "{err}");
    let table = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 1, "{table}");
    let cells: Vec<&str> = rows[0].split(',').collect();
    assert_eq!(cells[1], "5");
    let longest: f64 = cells[4].parse().unwrap();
    assert!((longest - 5.0).abs() < 1e-12, "{longest}");
    // R_g of 5 centres 1 apart: sqrt((25 - 1)/12).
    let rg: f64 = cells[2].parse().unwrap();
    assert!((rg - 2f64.sqrt()).abs() < 1e-12, "{rg}");
}

#[test]
fn byte_order_mark_and_crlf_line_ends_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "excel.csv", "\u{feff}x,y,r\r\n0,0,1\r\n2,0,1\r\n");
    let s = read_particle_file(&p, None).unwrap();
    assert_eq!(s.len(), 2);
    assert_eq!(s.radii, vec![1.0, 1.0]);
}
