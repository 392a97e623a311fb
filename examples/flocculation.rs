//! The main job: runs the embedded default scene (`data/scenes/flocculation.toml`) into
//! `out/flocculation/` and prints where everything is.
//!
//! `cargo run --release --example flocculation [-- --out DIR] [-- --quiet]`

use flocdem::simulation::run_scene;
use flocdem::scene::Scene;
use std::path::{Path, PathBuf};

const SCENE: &str = include_str!("../data/scenes/flocculation.toml");

fn main() {
    let mut out = PathBuf::from("out/flocculation");
    let mut quiet = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().map(PathBuf::from).unwrap_or(out),
            "--quiet" | "-q" => quiet = true,
            other => {
                eprintln!("flocculation: unknown argument {other}; allowed: --out DIR, --quiet");
                std::process::exit(2);
            }
        }
    }
    let file = Path::new("data/scenes/flocculation.toml (embedded)");
    let result = Scene::parse(SCENE, file).and_then(|scene| run_scene(&scene, file, &out, quiet));
    match result {
        Ok(summary) => {
            if !quiet {
                flocdem::simulation::progress::print_summary_table(&summary.table_rows(&out));
            }
            println!("outputs in {}:", out.display());
            let mut listing: Vec<(String, &str)> = vec![
                ("timeseries.csv".into(), "aggregate count, sizes, coordination, D_f, surfaces against time"),
                ("aggregates.csv".into(), "one row per aggregate per analysis time (structure and Go-chess surface)"),
                ("particles/".into(), "per output time: NNNNNN.csv, .vtp (ParaView, OVITO) and .vtk (ParaView); per-particle surface at analysis times"),
                ("scene.resolved.toml".into(), "the scene with every default filled in"),
                ("summary.json".into(), "status, timing, final metrics, Fuchs W and Smoluchowski tau"),
            ];
            if summary.fit.starts_with("fit.json") {
                listing.push(("fit.json".into(), "external surface against D_f and coordination number"));
            }
            for p in &summary.plots {
                if p.ends_with(".png") {
                    listing.push((p.clone(), "plot (and .svg beside it)"));
                }
            }
            for (name, what) in &listing {
                println!("  {:<48} {what}", out.join(name).display().to_string());
            }
            if !summary.fit.starts_with("fit.json") {
                println!("fit: {}", summary.fit);
            }
            if let Some(report) = &summary.report {
                println!("report (open in a browser): {}", out.join(report).display());
            }
        }
        Err(e) => {
            eprintln!("flocculation: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
