//! The run pipeline end to end on tiny scenes: analysis columns over time, aggregates.csv, VTK
//! snapshots a reader can parse, population totals against closed forms, and sweeps (same
//! results whatever --jobs, resumable, bad keys refused).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use flocdem::analysis::population::{PopulationSettings, analyse, label_particles};
use flocdem::io::timeseries::StreamedCsv;
use flocdem::geom::{Dim, Vec3};
use flocdem::snapshot::ParticleSet;

fn flocdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flocdem"))
}

/// 40 sticky cells (isoelectric, 100 mM) at 30 % area fraction: they meet within the run.
fn sticky() -> String {
    common::scenes::cells("sticky", 40, 0.3, "planar = true")
        + r#"[chemistry]
pH = 2.5
ionic_strength_mol_per_l = 0.1
[interactions]
[analysis]
interval = 0.05
contact_tolerance = 0.01
[run]
displacement_fraction = 0.05
duration = 0.3
output_interval = 0.1
seed = 3
"#
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(str::to_string).collect()).collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn a_run_records_analysis_over_time_and_aggregates_csv_agrees_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write(tmp.path(), "sticky.toml", &sticky());
    let out = tmp.path().join("out");
    let o = flocdem().arg("run").arg(&scene).arg("--out").arg(&out).arg("-q").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (th, trows) = read_csv(&out.join("timeseries.csv"));
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    let (t, n_agg, frac, ext, prim) = (
        column(&th, "t_s"),
        column(&th, "n_aggregates"),
        column(&th, "external_surface_fraction"),
        column(&th, "external_surface_m"),
        column(&th, "primary_surface_m"),
    );
    // Rows at output times (every 0.1 s) and analysis times (every 0.05 s, rounded to whole
    // steps, so the two need not coincide); only analysis rows have the analysis cells.
    let (trows, others): (Vec<Vec<String>>, Vec<Vec<String>>) = trows.into_iter().partition(|r| !r[n_agg].is_empty());
    // The encounter counts after the analysis columns are written on every row.
    let counts = column(&th, "unresolved_approaches");
    assert!(others.iter().all(|r| r[6..counts].iter().all(String::is_empty)), "{text}");
    assert!(others.iter().all(|r| r[counts..].iter().all(|c| !c.is_empty())), "{text}");
    // t = 0, six more multiples of the interval, and the last step when it is not one of them.
    assert!((7..=8).contains(&trows.len()), "{text}");
    let (ah, arows) = read_csv(&out.join("aggregates.csv"));
    assert_eq!(&ah[..3], ["t_s", "aggregate", "n_particles"]);
    let (at, an, aext) = (column(&ah, "t_s"), column(&ah, "n_particles"), column(&ah, "external_surface"));
    for row in &trows {
        let here: Vec<&Vec<String>> = arows.iter().filter(|r| r[at] == row[t]).collect();
        // One aggregates.csv row per aggregate, every particle in exactly one aggregate.
        assert_eq!(here.len().to_string(), row[n_agg]);
        let particles: usize = here.iter().map(|r| r[an].parse::<usize>().unwrap()).sum();
        assert_eq!(particles, 40);
        // The timeseries' external surface is the sum over the aggregates, and its fraction
        // the sum over 40 primary perimeters 2 pi r.
        let sum: f64 = here.iter().map(|r| r[aext].parse::<f64>().unwrap()).sum();
        let e: f64 = row[ext].parse().unwrap();
        assert!((sum - e).abs() <= 1e-12 * e, "{sum} vs {e}");
        let primary = 40.0 * 2.0 * std::f64::consts::PI * 0.5e-6;
        assert!((row[prim].parse::<f64>().unwrap() / primary - 1.0).abs() < 1e-12);
        assert!((row[frac].parse::<f64>().unwrap() - e / primary).abs() < 1e-12);
    }
    // The cells did aggregate, so the pipeline measured something.
    let last: usize = trows.last().unwrap()[n_agg].parse().unwrap();
    assert!(last < 40, "no aggregation: {text}");
    // 40 cells make no aggregate of 10 or more: the ensemble fit is undefined, an empty cell.
    assert!(trows.iter().all(|r| r[column(&th, "fractal_dimension")].is_empty()));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "finished");
    assert!(summary["fit"].as_str().unwrap().starts_with("not written"), "{}", summary["fit"]);
    assert!(out.join("plots/aggregate_count.png").is_file() && out.join("plots/aggregate_count.svg").is_file());
    assert!(out.join("plots/surface_fractions.png").is_file());
}

#[test]
fn vtk_snapshots_of_a_run_parse_and_carry_the_aggregates_of_aggregates_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write(tmp.path(), "sticky.toml", &sticky());
    let out = tmp.path().join("out");
    assert!(flocdem().arg("run").arg(&scene).arg("--out").arg(&out).arg("-q").status().unwrap().success());
    // The last snapshot (t = 0.3 s) is also an analysis time.
    let last = out.join("particles/000003.vtp");
    let xml = std::fs::read_to_string(&last).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    assert_eq!(piece.attribute("NumberOfPoints"), Some("40"));
    let array = |name: &str| -> Vec<f64> {
        let node = doc
            .descendants()
            .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
            .unwrap_or_else(|| panic!("no {name} array"));
        node.text().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect()
    };
    let radius = array("radius");
    assert_eq!(radius.len(), 40);
    assert!(radius.iter().all(|&r| r == 0.5e-6));
    assert_eq!(array("species"), vec![0.0; 40]);
    let labels: BTreeSet<u64> = array("aggregate").iter().map(|&l| l as u64).collect();
    let coordination = array("coordination_number");
    assert_eq!(array("Points").len(), 120);
    // Same aggregates and contacts as the last analysis in aggregates.csv.
    let (ah, arows) = read_csv(&out.join("aggregates.csv"));
    let t_last = arows.last().unwrap()[0].clone();
    let final_rows: Vec<&Vec<String>> = arows.iter().filter(|r| r[0] == t_last).collect();
    assert_eq!(labels.len(), final_rows.len());
    let (c, n) = (column(&ah, "coordination_number"), column(&ah, "n_particles"));
    let contacts_x2: f64 = final_rows.iter().map(|r| r[c].parse::<f64>().unwrap() * r[n].parse::<f64>().unwrap()).sum();
    assert!((coordination.iter().sum::<f64>() - contacts_x2).abs() < 1e-9);
    // The legacy file holds the same points and arrays.
    let legacy = std::fs::read_to_string(out.join("particles/000003.vtk")).unwrap();
    assert!(legacy.starts_with("# vtk DataFile Version 3.0"));
    assert!(legacy.contains("POINTS 40 double") && legacy.contains("VERTICES 40 80"));
    for name in ["aggregate 1 40 int", "coordination_number 1 40 double", "species 1 40 int", "SCALARS radius double 1"] {
        assert!(legacy.contains(name), "{name} missing");
    }
}

#[test]
fn population_totals_match_the_closed_form_of_a_touching_pair_and_a_lone_disc() {
    // gochess.md: two touching circles of radius r with probe r_p lose arcs of half-angle t,
    // cos t = r/(r + r_p), on each: external = 2 (2 pi - 2 t) r; a lone circle keeps 2 pi r.
    let r = 1.0;
    let set = ParticleSet {
        dim: Dim::Two,
        ids: vec![0, 1, 2],
        positions: vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(10.0, 0.0, 0.0)],
        radii: vec![r; 3],
        species: vec![0; 3],
        labels: None,
        sim_box: None,
    };
    let settings = PopulationSettings {
        probe_radius: 0.5,
        contact_tolerance: 1e-3,
        surface: true,
        fit_min_particles: 10,
        sections: Vec::new(),
    };
    let labelled = label_particles(&set, settings.contact_tolerance).unwrap();
    assert_eq!(labelled.coordination, vec![1.0, 1.0, 0.0]);
    let p = analyse(&set, labelled, &settings);
    let t = &p.totals;
    assert_eq!((t.n_aggregates, t.largest_size), (2, 2));
    assert_eq!(t.mean_size, 1.5);
    assert!((t.mean_coordination_number - 2.0 / 3.0).abs() < 1e-15);
    let half_angle = (r / (r + 0.5_f64)).acos();
    let external = 2.0 * (2.0 * std::f64::consts::PI - 2.0 * half_angle) * r + 2.0 * std::f64::consts::PI * r;
    let primary = 3.0 * 2.0 * std::f64::consts::PI * r;
    assert!((t.primary_surface - primary).abs() < 1e-12);
    assert!((t.external_surface.unwrap() - external).abs() < 1e-12);
    assert!((t.fraction(t.external_surface).unwrap() - external / primary).abs() < 1e-12);
    assert_eq!(t.n_closed_pores, Some(0));
    assert!(t.mass_radius.is_none(), "two aggregates cannot give an ensemble fit");
}

#[test]
fn undefined_timeseries_values_are_empty_cells_and_a_nan_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("ts.csv");
    let mut csv = StreamedCsv::create(&path, &["t_s", "fractal_dimension"]).unwrap();
    csv.append_optional(&[Some(0.5), None]).unwrap();
    csv.append_optional(&[Some(1.0), Some(1.45)]).unwrap();
    assert!(csv.append_optional(&[Some(1.5), Some(f64::NAN)]).is_err());
    drop(csv);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "t_s,fractal_dimension\n0.5,\n1,1.45\n");
}

/// A tiny base scene and a 2 x 2 sweep over pH and area fraction.
fn sweep_files(dir: &Path, grid: &str) -> PathBuf {
    let base = sticky().replace("count = 40", "count = 16").replace("duration = 0.3", "duration = 0.05");
    write(dir, "base.toml", &base);
    write(dir, "sweep.toml", &format!("scene = \"base.toml\"\n[grid]\n{grid}"))
}

const GRID: &str = "\"chemistry.pH\" = [2.5, 4.5]\n\"species[0].volume_fraction\" = [0.2, 0.3]\n";

#[test]
fn a_sweep_gives_the_same_files_whatever_jobs_and_skips_finished_points() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_files(tmp.path(), GRID);
    let run = |out: &str, jobs: &str| {
        let o = flocdem().arg("sweep").arg(&sweep).args(["--jobs", jobs, "--out"]).arg(tmp.path().join(out)).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stderr).unwrap()
    };
    run("one", "1");
    run("two", "2");
    let read = |p: &str| std::fs::read(tmp.path().join(p)).unwrap();
    assert_eq!(read("one/sweep.csv"), read("two/sweep.csv"));
    for k in 0..4 {
        assert_eq!(read(&format!("one/p{k:03}/timeseries.csv")), read(&format!("two/p{k:03}/timeseries.csv")));
    }
    let (h, rows) = read_csv(&tmp.path().join("one/sweep.csv"));
    assert_eq!(rows.len(), 4);
    // Last key fastest: point 1 is pH 2.5 at fraction 0.3.
    assert_eq!((rows[1][column(&h, "chemistry.pH")].as_str(), rows[1][column(&h, "species[0].volume_fraction")].as_str()), ("2.5", "0.3"));
    assert!(rows.iter().all(|r| r[column(&h, "status")] == "finished"));
    // Rerun: every point is already finished and is left alone.
    let before = std::fs::metadata(tmp.path().join("two/p002/summary.json")).unwrap().modified().unwrap();
    let log = run("two", "2");
    assert!(log.contains("4 of 4 points already finished"), "{log}");
    assert_eq!(std::fs::metadata(tmp.path().join("two/p002/summary.json")).unwrap().modified().unwrap(), before);
    assert_eq!(read("one/sweep.csv"), read("two/sweep.csv"));
}

#[test]
fn unknown_sweep_keys_and_refused_values_exit_2_naming_the_key() {
    for (grid, expected) in [
        ("\"chemistry.pHH\" = [3.0]\n", vec!["chemistry.pHH", "unknown field"]),
        ("\"chemistry.pH\" = [3.0, 20.0]\n", vec!["chemistry.pH", "allowed"]),
        ("\"species[3].volume_fraction\" = [0.1]\n", vec!["species[3]", "1 entries"]),
        ("\"chemistry.pH\" = 3.0\n", vec!["chemistry.pH", "list"]),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let sweep = sweep_files(tmp.path(), grid);
        let o = flocdem().arg("sweep").arg(&sweep).arg("--out").arg(tmp.path().join("o")).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{grid}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        for e in expected {
            assert!(err.contains(e), "{grid}: {err}");
        }
        assert!(!tmp.path().join("o/p000").exists(), "nothing runs before every point is checked");
    }
}

#[test]
fn analysis_keys_are_checked_naming_the_key() {
    for (extra, expected) in [
        ("probe_radius = 1e-7\nprobe_radius_factor = 1.0", "analysis.probe_radius"),
        ("slice = \"z=0\"", "analysis.slice"),
        ("fit_min_particles = 2", "analysis.fit_min_particles"),
        ("intervall = 1.0", "intervall"),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let scene = write(tmp.path(), "s.toml", &sticky().replace("[analysis]\n", &format!("[analysis]\n{extra}\n")));
        let o = flocdem().arg("run").arg(&scene).arg("--out").arg(tmp.path().join("o")).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{extra}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert!(err.contains(expected), "{extra}: {err}");
    }
}
