//! Threads never change a result: `flocdem run`, `analyze` and `surface` with `--threads 1` and
//! `--threads 2` write the same bytes in every file (summary.json without its wall times).
//!
//! The scenes are big enough for every parallel loop to split: more particles than one block of
//! Brownian draws (64), more listed pairs than one pair-evaluation task (1024), and several
//! aggregates with surfaces at each analysis.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn flocdem(threads: usize) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_flocdem"));
    c.arg("--threads").arg(threads.to_string());
    c
}

fn run(scene: &Path, out: &Path, threads: usize) {
    let o = flocdem(threads).arg("run").arg(scene).arg("--out").arg(out).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "run with {threads} threads: {}", String::from_utf8_lossy(&o.stderr));
}

/// 1200 adhesive spheres at 10 % (about 20 listed pairs each), JKR bonds with friction and
/// rolling resistance (the welded bond solve), the surface analysed twice.
fn scene_3d() -> String {
    common::scenes::cells("threads_3d", 1200, 0.10, r#"boundary = "periodic""#)
        + ADHESIVE
        + r#"
[gravity]
enabled = false
[analysis]
interval = 0.01
surface = true
[run]
dt = 1e-4
duration = 0.02
seed = 3
output_interval = 0.01
"#
}

/// 600 discs at area fraction 0.3 behind a 5 kT-scale barrier (the encounter model's draws).
fn scene_planar() -> String {
    common::scenes::cells("threads_planar", 600, 0.3, "planar = true\nboundary = \"periodic\"")
        + r#"
[gravity]
enabled = false
[chemistry]
ionic_strength_mol_per_l = 0.01
[chemistry.species.cells]
zeta = -0.015
[interactions.vdw]
enabled = true
hamaker_constant = 1e-20
[interactions.edl]
enabled = true
[analysis]
interval = 0.01
surface = true
[run]
dt = "auto"
duration = 0.03
seed = 5
output_interval = 0.01
"#
}

/// 1200 adhesive spheres at 10 % between walls (0.1 M, -5 mV: no barrier), bonds rolling
/// elastically and plastically: the bond solve's wall guards, elastic bonds and branch
/// mobilities, swept and welded by island in parallel (1200 -> about 650 aggregates).
fn scene_walled_elastic() -> String {
    common::scenes::cells("threads_walled", 1200, 0.10, r#"boundary = "walls""#) + ADHESIVE
        + r#"
[contact]
rolling = "elastic_plastic"
critical_rolling_displacement = 0.3e-9
[run]
dt = 1e-4
duration = 0.05
seed = 4
output_interval = 0.025
"#
}

/// 600 cells and 40 clay particles settling in a cylindrical vessel (its triangles constraints of
/// the bond solve, found in parallel over particles), cells
/// repelling each other behind a barrier and holding pairs in their secondary minimum, clay
/// collecting them (10 mM; -18 and +20 mV).
fn scene_vessel() -> String {
    common::scenes::cells_and_clay_in_a_vessel("threads_vessel", 600, 40, 1.4e-5)
        + "[run]\ndt = 1e-4\nduration = 0.06\nseed = 6\noutput_interval = 0.03\n"
}

/// Every pair of the cells attracts (0.1 M, -5 mV: no barrier), with JKR bonds.
const ADHESIVE: &str = r#"
[chemistry]
ionic_strength_mol_per_l = 0.1
[chemistry.species.cells]
zeta = -0.005
[interactions.vdw]
enabled = true
hamaker_constant = 1e-20
[interactions.edl]
enabled = true
[interactions.jkr]
enabled = true
work_of_adhesion = 1e-3
"#;

/// Writes `text` to `root`/`name`.toml and runs it on one thread and on two: their output folders.
fn run_on_one_and_two_threads(root: &Path, name: &str, text: &str) -> (PathBuf, PathBuf) {
    let scene = root.join(format!("{name}.toml"));
    std::fs::write(&scene, text).unwrap();
    let (one, two) = (root.join(format!("{name}_1")), root.join(format!("{name}_2")));
    run(&scene, &one, 1);
    run(&scene, &two, 2);
    (one, two)
}

/// 1200 charged cells at 10 % in a periodic box at `ionic_strength` (mol/L) and `zeta` (V),
/// without gravity, for `steps` steps with outputs every `interval` (s).
fn charged_cells(name: &str, ionic_strength: f64, zeta: f64, steps: u64, interval: f64) -> String {
    common::scenes::cells(name, 1200, 0.10, r#"boundary = "periodic""#)
        + &format!(
            "[chemistry]\nionic_strength_mol_per_l = {ionic_strength:e}\n[chemistry.species.cells]\nzeta = {zeta}\n[interactions]\n[gravity]\nenabled = false\n[run]\nsteps = {steps}\nseed = 5\noutput_interval = {interval:e}\n"
        )
}

/// Particles, aggregates and the largest aggregate's size at the end of the run in `dir`.
fn aggregates_in(dir: &Path) -> (u64, u64, u64) {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let metric = |key: &str| v["final_metrics"][key].as_u64().unwrap();
    (v["n_particles"].as_u64().unwrap(), metric("n_aggregates"), metric("largest_aggregate_size"))
}

#[test]
fn runs_write_the_same_bytes_with_one_and_two_threads() {
    let root = tempfile::tempdir().unwrap();
    for (name, text) in [("3d", scene_3d()), ("planar", scene_planar()), ("walled_elastic", scene_walled_elastic()), ("vessel", scene_vessel())] {
        let (one, two) = run_on_one_and_two_threads(root.path(), name, &text);
        let (n, aggregates, largest) = aggregates_in(&one);
        eprintln!("{name}: {n} particles -> {aggregates} aggregates, the largest {largest}");
        // Clusters of several particles, so that welding and the islands' sweeps have trees.
        let least = if name == "planar" || name == "vessel" { 2 } else { 5 };
        assert!(aggregates < n && largest >= least, "{name}: {n} particles, {aggregates} aggregates, the largest {largest}: the test would not see the bond solve");
        common::assert_same_files(&one, &two, &format!("in the {name} run between 1 and 2 threads"));
    }
}

#[test]
fn analyze_and_surface_write_the_same_bytes_with_one_and_two_threads() {
    let root = tempfile::tempdir().unwrap();
    let scene = root.path().join("3d.toml");
    std::fs::write(&scene, scene_3d()).unwrap();
    let run_dir = root.path().join("run");
    run(&scene, &run_dir, 2);
    let particles = run_dir.join("particles/000002.csv");
    for threads in [1, 2] {
        let out = root.path().join(format!("post_{threads}"));
        std::fs::create_dir_all(&out).unwrap();
        let o = flocdem(threads).arg("analyze").arg(&particles).arg("-o").arg(out.join("aggregates.csv")).output().unwrap();
        assert!(o.status.success(), "analyze: {}", String::from_utf8_lossy(&o.stderr));
        let o = flocdem(threads)
            .arg("surface")
            .arg(&particles)
            .arg("-o")
            .arg(out.join("surface.csv"))
            .arg("--per-particle")
            .arg(out.join("per_particle.csv"))
            .output()
            .unwrap();
        assert!(o.status.success(), "surface: {}", String::from_utf8_lossy(&o.stderr));
    }
    let rows = std::fs::read_to_string(root.path().join("post_1/aggregates.csv")).unwrap().lines().count();
    assert!(rows > 10, "only {rows} lines in aggregates.csv: too few aggregates to split");
    common::assert_same_files(&root.path().join("post_1"), &root.path().join("post_2"), "after analyze and surface");
}

#[test]
fn zero_threads_is_bad_input() {
    let o = flocdem(0).arg("dlvo").arg("data/scenes/time_to_solution.toml").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--threads 0") && err.lines().count() == 1, "{err}");
}

/// 1200 cells at 10 % behind a wide barrier (10 uM, -6 mV: 11.7 kT, 2 rms steps wide): their
/// pairs within its range walk their steps in substeps, from the run's own stream.
#[test]
fn substepped_pairs_write_the_same_bytes_with_one_and_two_threads() {
    let root = tempfile::tempdir().unwrap();
    let (one, two) = run_on_one_and_two_threads(root.path(), "substeps", &charged_cells("threads_substeps", 1e-5, -0.006, 60, 3e-3));
    let timeseries = std::fs::read_to_string(one.join("timeseries.csv")).unwrap();
    let mut lines = timeseries.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "substepped_pairs").expect("the substeps' column");
    let substepped: f64 = lines.filter_map(|l| l.split(',').nth(column)?.parse::<f64>().ok()).sum();
    assert!(substepped > 100.0, "{substepped} pair-steps substepped: the test would not see the substeps");
    common::assert_same_files(&one, &two, "in the substepped run between 1 and 2 threads");
}

/// 1200 cells at 10 % at 100 mM, -25 mV: pairs enter, are held in and leave the 18.7 kT
/// secondary minimum at 3.6 nm (`timestep::encounter`, "Secondary minima"), decided in the order
/// of the sorted neighbour list whatever the threads.
#[test]
fn pairs_held_in_secondary_minima_write_the_same_bytes_with_one_and_two_threads() {
    let root = tempfile::tempdir().unwrap();
    let (one, two) = run_on_one_and_two_threads(root.path(), "secondary", &charged_cells("threads_secondary", 0.1, -0.025, 200, 5e-3));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(one.join("summary.json")).unwrap()).unwrap();
    let held = summary["encounters"]["counts"]["secondary_held"].as_u64().unwrap();
    assert!(held > 20, "{held} pairs held: the test would not see the holds");
    common::assert_same_files(&one, &two, "in the run with secondary minima between 1 and 2 threads");
}
