//! The main job: runs the embedded default scene (`data/scenes/flocculation.toml`) into
//! `out/flocculation/` and prints where everything is.
//!
//! `cargo run --release --example flocculation [-- --out DIR] [-- --quiet]`

use flocdem::cli::run::run_scene;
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
            println!(
                "flocculation: {} particles, {} steps of {:.3e} s to t = {:.3} s in {:.1} s ({:.2} us per particle-step)",
                summary.n_particles, summary.steps, summary.dt_s, summary.t_end_s, summary.wall_time_s, summary.us_per_particle_step
            );
            println!("outputs in {}:", out.display());
            for (name, what) in [
                ("timeseries.csv", "contacts, coordination, MSD and overlap against time"),
                ("particles/", "one CSV per output time (positions, radii, velocities)"),
                ("scene.resolved.toml", "the scene with every default filled in"),
                ("summary.json", "run status, timing, force models"),
            ] {
                println!("  {:<22} {what}", out.join(name).display());
            }
        }
        Err(e) => {
            eprintln!("flocculation: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
