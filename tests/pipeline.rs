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
    // Fewer than 10 rows of aggregates of 10 or more (over every analysis time): the trend says
    // so instead of claiming one, and the table shows it.
    let trend = &summary["trend"];
    assert_eq!(trend["coordination_number"]["verdict"], "too_few_rows", "{trend}");
    assert!(trend["coordination_number"]["n"].as_u64().unwrap() < 10, "{trend}");
    assert_eq!(trend["fractal_dimension"]["n"], 0, "{trend}");
    let statement = trend["statement"].as_str().unwrap();
    assert!(statement.starts_with("S = external / primary surface: no trend with C claimed: too few aggregates, "), "{statement}");
    let o = flocdem().arg("run").arg(&scene).arg("--out").arg(tmp.path().join("again")).output().unwrap();
    let console = String::from_utf8_lossy(&o.stdout);
    assert!(console.lines().any(|l| l.starts_with("trend ") && l.contains(statement)), "{console}");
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

/// 30 sticky cells in 3D at 20 %: analyses every 0.15 s, snapshots every 0.1 s, so the snapshots
/// at 0.1 and 0.2 s fall between analyses.
fn sticky_3d() -> String {
    sticky()
        .replace("name = \"sticky\"", "name = \"sticky3d\"")
        .replace("count = 40", "count = 30")
        .replace("volume_fraction = 0.3", "volume_fraction = 0.2")
        .replace("planar = true", "planar = false")
        .replace("interval = 0.05", "interval = 0.15")
}

/// Runs scene `text` quietly into `dir/out` (written as `dir/s.toml`); the run must succeed.
fn run_into(dir: &Path, text: &str) -> PathBuf {
    let scene = write(dir, "s.toml", text);
    let out = dir.join("out");
    let o = flocdem().arg("run").arg(&scene).arg("--out").arg(&out).arg("-q").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// The point-data arrays of a VTP file, by name.
fn vtp_arrays(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let xml = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let point_data = doc.descendants().find(|n| n.has_tag_name("PointData")).unwrap();
    point_data
        .children()
        .filter(|n| n.has_tag_name("DataArray"))
        .map(|n| {
            let values = n.text().unwrap_or("").split_whitespace().map(|v| v.parse::<f64>().unwrap()).collect();
            (n.attribute("Name").unwrap().to_string(), values)
        })
        .collect()
}

/// The per-particle surface written into the snapshots at analysis times, summed over each
/// aggregate's particles, gives that aggregate's row of aggregates.csv (computed by the
/// per-aggregate path and written by another writer); between analyses the VTK files have no
/// surface arrays and the CSV's surface cells are empty.
#[test]
fn per_particle_surface_in_vtp_sums_to_aggregates_csv() {
    // Snapshots every 0.1 s, analyses every 0.05 s (2D) or 0.15 s (3D), each rounded to whole
    // steps: the first and last snapshots are analysed, and some 3D ones are not.
    for (text, unit, n, min_between) in [(sticky(), "m", 40, 0), (sticky_3d(), "m2", 30, 1)] {
        let tmp = tempfile::tempdir().unwrap();
        let out = run_into(tmp.path(), &text);
        let (ah, arows) = read_csv(&out.join("aggregates.csv"));
        let names = [format!("external_surface_{unit}"), format!("closed_pore_surface_{unit}"), format!("total_surface_{unit}")];
        let table_columns = [column(&ah, "external_surface"), column(&ah, "closed_pore_surface"), column(&ah, "total_surface")];
        let (mut analysed, mut between) = (0, 0);
        for k in 0..4 {
            let arrays = vtp_arrays(&out.join(format!("particles/{k:06}.vtp")));
            let legacy = std::fs::read_to_string(out.join(format!("particles/{k:06}.vtk"))).unwrap();
            let (ph, prows) = read_csv(&out.join(format!("particles/{k:06}.csv")));
            let csv_columns = names.each_ref().map(|name| column(&ph, name));
            let time = {
                let xml = std::fs::read_to_string(out.join(format!("particles/{k:06}.vtp"))).unwrap();
                let doc = roxmltree::Document::parse(&xml).unwrap();
                let t = doc.descendants().find(|n| n.attribute("Name") == Some("TimeValue")).unwrap();
                t.text().unwrap().trim().parse::<f64>().unwrap()
            };
            // The aggregates.csv rows at the snapshot's time, if it is an analysis time.
            let here: Vec<&Vec<String>> = arows.iter().filter(|r| r[0].parse::<f64>().unwrap() == time).collect();
            if here.is_empty() {
                between += 1;
                assert!(names.iter().all(|name| !arrays.contains_key(name) && !legacy.contains(name.as_str())), "snapshot {k}");
                assert!(prows.iter().all(|r| csv_columns.iter().all(|&c| r[c].is_empty())), "snapshot {k}");
                continue;
            }
            analysed += 1;
            for name in &names {
                assert!(legacy.contains(&format!("{name} 1 {n} double")), "{name} missing from {k:06}.vtk");
            }
            let labels = &arrays["aggregate"];
            for row in &here {
                let label: f64 = row[column(&ah, "aggregate")].parse().unwrap();
                for (name, &c) in names.iter().zip(&table_columns) {
                    let expected: f64 = row[c].parse().unwrap();
                    let sum: f64 = arrays[name].iter().zip(labels).filter(|(_, l)| **l == label).map(|(v, _)| v).sum();
                    assert!((sum - expected).abs() <= 1e-9 * expected.abs().max(1e-18), "{name} of aggregate {label} at t = {time}: {sum} vs {expected}");
                }
            }
            // The CSV carries the same values (shortest round-trip forms of the same f64).
            for (name, &c) in names.iter().zip(&csv_columns) {
                let from_csv: Vec<f64> = prows.iter().map(|r| r[c].parse().unwrap()).collect();
                assert_eq!(from_csv, arrays[name], "{name} in {k:06}.csv");
            }
            // Each particle's external surface lies between 0 and its own surface.
            let own = |r: f64| if unit == "m" { 2.0 * std::f64::consts::PI * r } else { 4.0 * std::f64::consts::PI * r * r };
            for (e, r) in arrays[&names[0]].iter().zip(&arrays["radius"]) {
                assert!(*e >= 0.0 && *e <= own(*r) * (1.0 + 1e-12), "external {e} of a particle of radius {r}");
            }
        }
        assert!(analysed >= 2 && between >= min_between, "{analysed} snapshots at analysis times, {between} between");
    }
}

/// `report.html` holds the run's summary, every PNG plot, the three.js view with the largest
/// aggregates of the last analysis as JSON, and asks for nothing from the network.
#[test]
fn a_run_writes_a_self_contained_report_with_the_largest_aggregates() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_into(tmp.path(), &sticky_3d());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["report"], "report.html");
    // No external resource: every src and href is a data: URL or a relative link.
    for attribute in ["src=\"", "href=\""] {
        for (k, _) in html.match_indices(attribute) {
            let value = &html[k + attribute.len()..];
            assert!(!value.starts_with("http") && !value.starts_with("//"), "external {attribute}{}", &value[..40.min(value.len())]);
        }
    }
    assert!(html.contains("<script type=\"importmap\">") && html.contains("\"three\":\"data:text/javascript;base64,"));
    // One embedded image per PNG plot; 3D runs add the shaded pictures of their largest aggregates.
    let pngs: Vec<&str> = summary["plots"].as_array().unwrap().iter().filter_map(|p| p.as_str()).filter(|p| p.ends_with(".png")).collect();
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), pngs.len());
    assert!(pngs.contains(&"plots/largest_aggregate_1_3d.png"), "{pngs:?}");
    assert!(html.contains(&format!("<td>{}</td>", summary["status"].as_str().unwrap())));
    // The view's aggregates: the largest of the final analysis, largest first.
    let start = html.find("<script type=\"application/json\" id=\"aggregate-data\">").unwrap();
    let json = &html[start..];
    let json = &json[json.find('>').unwrap() + 1..json.find("</script>").unwrap()];
    let data: serde_json::Value = serde_json::from_str(json).unwrap();
    let sizes: Vec<usize> = data["aggregates"].as_array().unwrap().iter().map(|a| a["radii_um"].as_array().unwrap().len()).collect();
    let (ah, arows) = read_csv(&out.join("aggregates.csv"));
    let t_last = arows.last().unwrap()[0].clone();
    let mut table: Vec<usize> =
        arows.iter().filter(|r| r[0] == t_last).map(|r| r[column(&ah, "n_particles")].parse().unwrap()).filter(|&n| n >= 2).collect();
    table.sort_unstable_by(|a, b| b.cmp(a));
    table.truncate(3);
    assert_eq!(sizes, table);
    assert!(!sizes.is_empty(), "no aggregate formed");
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
    // The sweep's report links each point's own report (relative links), and embeds its plots.
    let report = String::from_utf8(read("one/report.html")).unwrap();
    for k in 0..4 {
        assert!(report.contains(&format!("<a href=\"p{k:03}/report.html\">")), "point {k} not linked");
        assert!(tmp.path().join(format!("one/p{k:03}/report.html")).is_file());
    }
    // The trend over the final aggregates, one row each: every row of final_aggregates.csv read.
    let trend: serde_json::Value = serde_json::from_slice(&read("one/trend.json")).unwrap();
    let (_, finals) = read_csv(&tmp.path().join("one/final_aggregates.csv"));
    assert_eq!(trend["rows_read"].as_u64().unwrap() as usize, finals.len());
    assert_eq!(trend["rows_unchanged"], 0);
    assert!(trend["note"].as_str().unwrap().starts_with("one row per aggregate"), "{trend}");
    assert!(report.contains(&trend["statement"].as_str().unwrap().replace(">", "&gt;")), "the report states the trend");
    assert_eq!(read("one/trend.json"), read("two/trend.json"));
    let plots = std::fs::read_dir(tmp.path().join("one/plots")).unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "png")).count();
    assert_eq!(report.matches("src=\"data:image/png;base64,").count(), plots);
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

#[test]
fn a_run_into_a_used_folder_removes_what_the_earlier_run_wrote_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    // An earlier run's outputs that this one (3 snapshots, no sections) does not write again,
    // and a user's own file.
    let out = dir.path().join("out");
    for folder in ["particles", "plots"] {
        std::fs::create_dir_all(out.join(folder)).unwrap();
    }
    let earlier = ["fit.json", "sections.csv", "summary.json", "particles/000099.csv", "particles/000099.vtp", "plots/external_vs_coordination.png"];
    for name in earlier {
        std::fs::write(out.join(name), "an earlier run's\n").unwrap();
    }
    std::fs::write(out.join("notes.txt"), "mine\n").unwrap();
    run_into(dir.path(), &sticky());
    // Gone, or written again by this run.
    for name in earlier {
        let left = std::fs::read(out.join(name)).ok();
        assert!(left.is_none_or(|bytes| bytes != b"an earlier run's\n"), "{name} of the earlier run is still there");
    }
    assert!(!out.join("fit.json").exists() || out.join("plots/fit_vs_data.png").exists(), "a fit.json without this run's fit");
    assert!(!out.join("particles/000099.csv").exists() && !out.join("sections.csv").exists());
    assert!(std::fs::read_to_string(out.join("summary.json")).unwrap().contains("\"status\": \"finished\""));
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine\n");
    assert!(out.join("particles/000000.csv").exists() && out.join("timeseries.csv").exists());
}

#[test]
fn every_shipped_sweep_file_resolves_every_point() {
    // data/sweeps/*.toml: each point's scene parses and resolves (a renamed key or a value out
    // of range in a shipped study would otherwise surface only when a user runs it).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweeps");
    let mut read = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let sweep = flocdem::cli::sweep::grid::load_sweep(&path, None).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(!sweep.points.is_empty(), "{}", path.display());
            read += 1;
        }
    }
    assert!(read >= 5, "{read} sweep files");
}
