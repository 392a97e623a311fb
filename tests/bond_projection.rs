//! Bonds of free-rolling aggregates stay closed (`forces::normal_projection`).
//!
//! The main example's scene (300 cells, 35 % area, rolling_friction 0): its JKR bonds hold
//! 1.5 pi W R* = 1.1e-8 N (W = 9.7e-3 J/m^2, R* = 0.25 um) against Brownian forces of ~1e-12 N
//! per step and no flow, so no bond can break: a bonded pair that is not bonded a step later
//! is the bond solve's error. Before the projection, Gauss-Seidel sweeps left the bonds of
//! aggregates of tens of cells open by nanometres (the bond gap is 0.19 nm): 277 bonds lost in
//! the first 600 steps, 82 600 in the example's 6250.

mod common;

use flocdem::engine::world::World;
use flocdem::scene::Scene;
use std::collections::HashSet;
use std::path::Path;

#[test]
fn no_bond_of_a_free_rolling_aggregate_opens() {
    let file = Path::new("data/scenes/flocculation.toml");
    let text = include_str!("../data/scenes/flocculation.toml");
    assert!(text.contains("rolling_friction = 0.0"), "the example scene rolls freely");
    let scene = Scene::parse(text, file).unwrap().resolve(file).unwrap();
    let mut world = World::new(&scene, file).unwrap();
    let mut last: HashSet<(u32, u32)> = HashSet::new();
    let (mut lost, mut formed) = (Vec::new(), 0);
    for step in 0..800 {
        world.step().unwrap();
        let now: HashSet<(u32, u32)> = world.surface_forces().unwrap().bonded_pairs().into_iter().collect();
        lost.extend(last.difference(&now).map(|&p| (step, p)));
        formed += now.difference(&last).count();
        last = now;
    }
    let counts = world.surface_forces().unwrap().bond_solve_counts();
    println!("800 steps: {} bonds, {formed} formed, {} lost; bond solve: {counts:?}", last.len(), lost.len());
    assert!(last.len() > 200, "the scene aggregates: {} bonds", last.len());
    assert!(lost.is_empty(), "bonds lost (step, pair): {:?}", &lost[..lost.len().min(10)]);
    assert_eq!(counts.projections_left_violated, 0);
}

/// summary.json says how the bond solve went: on a short free-rolling run, its sweeps stop
/// unconverged on some steps and no projection leaves a bond open.
#[test]
fn summary_json_reports_the_bond_solve() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/flocculation.toml");
    let summary = common::run_scene(&scene, &tmp.path().join("run"), &["--steps", "400"]);
    let b = &summary["bond_solve"];
    assert_eq!(b["steps"], 400, "{b}");
    let unconverged = b["steps_unconverged"].as_u64().unwrap();
    assert!(unconverged > 0 && unconverged <= 400, "{b}");
    assert_eq!(b["projections_left_violated"], 0, "{b}");
    assert!(b["projection_iterations"].as_u64().unwrap() > 0, "{b}");
}
