//! The encounter model (`flocdem::timestep::encounter`) against the two-body slow-coagulation
//! rate: k_fast / W at long times, W from the Fuchs quadrature of the scene's own pair law
//! (`theory::dlvo::fuchs_stability_ratio`, a quadrature in u = 2a/r written apart from the
//! model's resistance integral and its per-step calibration), with the start's transient from
//! the time-dependent radial problem (`theory::encounter`; here -1.8 % over 4 s).
//!
//! Measured quantity: the expected number of captures (the sum of the capture probabilities
//! drawn at every unresolved approach). Its expectation is that of the captures themselves, with
//! far less noise when captures are rare (W ~ 1e3: a few per run), so a run of a dilute
//! suspension measures the two-body rate (1/2) N (N - 1) / V x K(t) directly.
//!
//! The scenes and the measurement are `flocdem validate`'s (`validation::encounters::scene_text`,
//! default interactions, and `rate_ratio`).
//!
//! Statistics: six runs of 1000 cells at 0.5 % (4 s at dt and 4 dt, 2 s at dt/4, different
//! seeds) gave ratios 0.936, 1.005, 1.023, 0.877, 1.075, 0.988: mean 0.984, standard deviation
//! about 7 % per run, set by the number of separate encounters behind the ~1e4-3e4 crossings of
//! a run (a pair that reaches the edge crosses it many times). The per-run tolerance of 20 % is
//! about 3 of those; the mean of the three runs (dt/4, dt, 4 dt; SE about 4 %) is held to 10 %.
//! The 5 % at a standard error of 1.5 % needs about 25 such runs per case: that is a
//! benchmark's job, not a test's. At 0.5 % the crowding of the reflected shells raises the pair
//! density at the edge by under 1 % (Carnahan-Starling contact value at the shells' 0.7 %).

use flocdem::engine::World;
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::validation::encounters::{rate_ratio, scene_text};
use flocdem::validation::surface::CentralLoad;
use std::path::{Path, PathBuf};

fn resolved(text: &str) -> ResolvedScene {
    Scene::parse(text, Path::new("test.toml")).unwrap().resolve(Path::new("test.toml")).unwrap()
}

/// `flocdem run` of the scene `text`, written to `dir`/`name`.toml, into `dir`/`name`: the output
/// folder, the run's stdout (its summary table) and its start line on the cells' barrier.
fn run_scene(dir: &Path, name: &str, text: &str) -> (PathBuf, String, String) {
    let scene = dir.join(format!("{name}.toml"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(name);
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let stderr = String::from_utf8_lossy(&run.stderr);
    let line = stderr.lines().find(|l| l.starts_with("encounters cells-cells: ")).expect("a start line on the barrier").to_string();
    (out, String::from_utf8_lossy(&run.stdout).to_string(), line)
}

#[test]
fn the_capture_rate_behind_an_unresolved_barrier_is_k_fast_over_w_at_three_steps() {
    // 1 mM, -10 mV: a 13 kT barrier at 5.7 nm (3.4 nm wide within 1 kT of its top), W = 1.4e3.
    let (count, fraction) = (1000, 0.005);
    let default_dt = resolved(&scene_text(count, fraction, -0.010, 0.001, 1.0, None, 1)).run.dt();
    let mut ratios = Vec::new();
    // The run at dt/4 is shorter: its 4x steps would cost 4x; its approaches are as many per
    // encounter, and 2 s keep its count above the floor checked below.
    for (k, (factor, duration)) in [(0.25, 2.0), (1.0, 4.0), (4.0, 4.0)].into_iter().enumerate() {
        let dt = default_dt * factor;
        let text = scene_text(count, fraction, -0.010, 0.001, duration, Some(dt), 11 + k as u64);
        let (ratio, _, _, world) = rate_ratio(&text, count, fraction).unwrap();
        let judged = world.encounter_judgements();
        assert!(judged[0].encounter.zone().is_some(), "dt {dt:e}: the model must decide this barrier: {:?}", judged[0].encounter);
        let counts = world.encounter_counts();
        assert!(counts.approaches > 5000, "dt {dt:e}: too few approaches for the statistics: {counts:?}");
        assert!((ratio - 1.0).abs() < 0.20, "dt {dt:e}: expected captures / two-body rate = {ratio:.4} ({counts:?})");
        eprintln!("dt {dt:e}: ratio {ratio:.4}, {counts:?}");
        ratios.push(ratio);
    }
    let mean = ratios.iter().sum::<f64>() / 3.0;
    assert!((mean - 1.0).abs() < 0.10, "mean ratio {mean:.4} over dt/4, dt, 4 dt: {ratios:?}");
}

#[test]
fn a_scene_without_a_barrier_keeps_the_explicit_step_and_counts_no_approach() {
    // 10 mM at -10 mV: no barrier (W 0.91); the model must stay out of the step.
    let scene = resolved(&scene_text(200, 0.01, -0.010, 0.01, 0.05, None, 3));
    let mut world = World::new(&scene, Path::new("test.toml")).unwrap();
    for _ in 0..scene.run.steps {
        world.step().unwrap();
    }
    assert!(world.encounter_judgements()[0].encounter.zone().is_none());
    let c = world.encounter_counts();
    assert_eq!((c.approaches, c.captures, c.escapes, c.expected_captures), (0, 0, 0, 0.0));
}

#[test]
fn a_run_behind_a_barrier_says_so_at_start_and_in_summary_json_and_timeseries() {
    let dir = tempfile::tempdir().unwrap();
    let (out, _, line) = run_scene(dir.path(), "barrier", &scene_text(300, 0.005, -0.010, 0.001, 0.2, None, 5));
    for needle in ["kT at", "nm wide", "W 1.4", "not resolved", "moves a pair", "edge with probability"] {
        assert!(line.contains(needle), "`{needle}` missing from: {line}");
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let pair = &summary["encounters"]["pairs"][0];
    assert_eq!(pair["treatment"], "encounter_model");
    assert!((pair["stability_ratio"].as_f64().unwrap() / 1.406e3 - 1.0).abs() < 0.01, "{pair}");
    let counts = &summary["encounters"]["counts"];
    let timeseries = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = timeseries.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|c| *c == "unresolved_approaches").expect("column");
    let per_interval: f64 = timeseries.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().parse::<f64>().unwrap()).sum();
    assert!(per_interval > 0.0);
    assert_eq!(per_interval, counts["approaches"].as_f64().unwrap(), "rows add up to the run's total");
}

#[test]
fn a_run_whose_zone_holds_a_deep_secondary_minimum_holds_pairs_there() {
    // 100 mM, -25 mV: an 18.7 kT secondary minimum at 3.6 nm beyond the 15 kT barrier, inside
    // the zone's edge, held as a state of its own: 200 cells at 2 % over 0.2 s pair there (about
    // 40 entries expected from the radial problem), and the pairs held count as aggregates. 1 mM,
    // -10 mV (0.9 kT at 48 nm) holds none.
    let dir = tempfile::tempdir().unwrap();
    for (zeta, ionic, held) in [(-0.025, 0.1, true), (-0.010, 0.001, false)] {
        let (out, stdout, line) = run_scene(dir.path(), &format!("secondary{ionic}"), &scene_text(200, 0.02, zeta, ionic, 0.2, None, 5));
        assert_eq!(line.contains("is a state of its own"), held, "{line}");
        assert!(!line.contains("NOT MODELLED"), "{line}");
        let table = stdout.lines().find(|l| l.starts_with("secondary minima "));
        assert_eq!(table.is_some_and(|l| l.contains("cells-cells 18.71 kT at 3.642 nm; ")), held, "{stdout}");
        let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        let secondary = &summary["encounters"]["pairs"][0]["secondary_minimum"];
        let counts = &summary["encounters"]["counts"];
        let entered = counts["secondary_captures"].as_u64().unwrap();
        let at_end = counts["secondary_held"].as_u64().unwrap();
        if held {
            assert!((secondary["depth_kt"].as_f64().unwrap() - 18.71).abs() < 0.01, "{secondary}");
            assert!(secondary["transfer_probability"].as_f64().unwrap() > 0.0, "{secondary}");
            // Poisson about 40 entries: 15 is over 4 standard deviations below.
            assert!(entered >= 15, "{counts}");
            let left = counts["secondary_releases"].as_u64().unwrap() + counts["secondary_transfers"].as_u64().unwrap();
            assert_eq!(at_end + left, entered, "{counts}");
            // Each held pair joins two cells in one aggregate (a third may join a pair).
            let aggregates = summary["final_metrics"]["n_aggregates"].as_u64().unwrap();
            assert!(aggregates < 200 && aggregates as u64 + at_end >= 200, "{aggregates} aggregates, {at_end} pairs held");
        } else {
            assert!(secondary.is_null(), "{secondary}");
            assert_eq!(entered, 0);
        }
        assert!(summary["encounters"]["pairs"][0]["unmodelled_secondary_minimum"].is_null());
    }
}

#[test]
fn a_bond_in_a_shallow_primary_minimum_is_released_into_the_secondary_one() {
    // Cells of A = 1e-21 J at 0.3 M, -16.5 mV (the scene's law: a metastable primary minimum 46 kT
    // at contact under a 50 kT barrier at 0.25 nm, a 2.5 kT secondary minimum at 3.0 nm): the
    // zone holds the secondary minimum, and a bond leaves the primary one into it (2.6e-2 per
    // step), not to the zone's edge, which is where the bonds of such zones went until 25 Dec 2026
    // ("NOT MODELLED" then). Two cells placed 0.1 nm apart, one pair in a periodic box.
    let text = scene_text(2, 0.0065, -0.0165, 0.3, 0.05, Some(1e-4), 3)
        .replace("[interactions]\n", "[interactions]\n[interactions.vdw]\nhamaker_constant = 1e-21\n");
    let scene = resolved(&text);
    let at = flocdem::geom::Vec3::repeat(2.7e-6);
    let init = flocdem::engine::InitialParticles {
        species: vec![0, 0],
        radii: vec![0.5e-6; 2],
        positions: vec![at, at + flocdem::geom::Vec3::new(1e-6 + 0.1e-9, 0.0, 0.0)],
        velocities: Vec::new(),
    };
    let mut world = World::with_particles(&scene, init, Path::new("test.toml")).unwrap();
    let zone = *world.encounter_judgements()[0].encounter.zone().expect("a zone");
    let s = zone.secondary.expect("the zone holds its secondary minimum");
    assert!(zone.release_probability > 1e-3 && zone.release_probability < 0.1, "{zone:?}");
    let gap = |w: &World| (w.positions()[1] - w.positions()[0]).norm() - 1e-6;
    let (mut bonded_steps, mut releases) = (0, 0);
    let mut was_bonded = false;
    for _ in 0..500 {
        world.step().unwrap();
        let bonded = !world.contacts().is_empty();
        let held = world.held_pairs() == vec![(0, 1)];
        if was_bonded && !bonded {
            releases += 1;
            // Released from the primary minimum: held in the secondary one, within its width.
            assert!(held, "released at gap {:e} m, not held: {:?}", gap(&world), world.encounter_counts());
            let (lo, hi) = s.hold_gaps_m;
            assert!(gap(&world) >= lo * (1.0 - 1e-6) && gap(&world) <= hi * (1.0 + 1e-6), "held at {:e} m, outside [{lo:e}, {hi:e}]", gap(&world));
        }
        bonded_steps += usize::from(bonded);
        was_bonded = bonded;
    }
    // The pair starts bonded (placed inside the bond gap, or captured from inside) and leaves at
    // 2.6e-2 per bonded step: no release in 500 steps would be e^-13; and it passes back over the
    // barrier into the primary minimum at under 1e-15 per step, so it leaves once.
    assert!(bonded_steps > 0, "never bonded");
    assert_eq!(releases, 1, "{:?}", world.encounter_counts());
    let counts = world.encounter_counts();
    assert_eq!(counts.releases, 1);
    // Every entry into the secondary minimum is still there, or left it.
    assert_eq!(counts.secondary_captures, counts.secondary_held + counts.secondary_releases + counts.secondary_transfers, "{counts:?}");
    assert!(counts.secondary_captures >= 1, "{counts:?}");
}

#[test]
fn a_pair_held_in_a_secondary_minimum_is_released_sooner_under_a_load_and_pulled_off_beyond_its_steepest_attraction() {
    // 100 mM, -25 mV: the 18.7 kT secondary minimum at 3.6 nm, which at rest holds a pair for
    // hours (2e-8 a step: a release within 3000 steps one run in 20 000). Two cells placed at
    // its bottom, pulled apart by a steady load F (`validation::surface::CentralLoad`, on both cells). The
    // release probability is raised by the tilted well's passage time (`LoadedRelease`, tested
    // against its own quadrature in the encounter module): at 0.1 of the well's steepest
    // attraction (9 pN) the pair stays held through the 3000 steps; at 0.3 it is released
    // through the edge within them (after 3 steps, seed 3; 0.5 and 0.7 took 2 and 1); at 1.2 the
    // tilted well has no minimum left and the pair is pulled off at the first decision.
    let text = scene_text(2, 0.0065, -0.025, 0.1, 0.3, Some(1e-4), 3);
    let scene = resolved(&text);
    let at = flocdem::geom::Vec3::repeat(2.7e-6);
    let place = |gap: f64| flocdem::engine::InitialParticles {
        species: vec![0, 0],
        radii: vec![0.5e-6; 2],
        positions: vec![at, at + flocdem::geom::Vec3::new(1e-6 + gap, 0.0, 0.0)],
        velocities: Vec::new(),
    };
    let probe = World::with_particles(&scene, place(10e-9), Path::new("test.toml")).unwrap();
    let zone = *probe.encounter_judgements()[0].encounter.zone().expect("a zone");
    let s = zone.secondary.expect("the zone holds its secondary minimum");
    assert!(s.release_probability < 3e-8, "{s:?}");
    assert!(s.pull_off_n > 5e-12 && s.pull_off_n < 2e-11, "{s:?}");
    let gap = |w: &World| (w.positions()[1] - w.positions()[0]).norm() - 1e-6;
    // (load / pull-off, held through the 3000 steps, pulled off)
    for (fraction, stays, pulled_off) in [(0.0, true, false), (0.1, true, false), (0.3, false, false), (1.2, false, true)] {
        let mut world = World::with_particles(&scene, place(s.gap_m * 1.01), Path::new("test.toml")).unwrap();
        world.add_model(Box::new(CentralLoad(fraction * s.pull_off_n)));
        world.step().unwrap();
        assert_eq!(world.held_pairs(), vec![(0, 1)], "placed at the bottom: held ({:?})", world.encounter_counts());
        let left = (1..3000).find(|_| {
            world.step().unwrap();
            world.held_pairs().is_empty()
        });
        let counts = world.encounter_counts();
        assert_eq!(counts.secondary_captures, counts.secondary_held + counts.secondary_releases + counts.secondary_transfers, "{counts:?}");
        if stays {
            assert_eq!(left, None, "load {fraction}: {counts:?}");
            continue;
        }
        let step = left.unwrap_or_else(|| panic!("load {fraction} x the pull-off: still held after 3000 steps ({counts:?})"));
        assert_eq!(counts.secondary_releases, 1, "{counts:?}");
        assert_eq!(counts.secondary_pull_offs, u64::from(pulled_off), "load {fraction}: {counts:?}");
        if pulled_off {
            assert_eq!(step, 1, "pulled off at the first decision");
        }
        // Released through the edge: beyond it at once.
        assert!(gap(&world) > zone.edge_gap_m, "load {fraction}: left after {step} steps at gap {:e} m", gap(&world));
        eprintln!("load {fraction}: left after {step} steps");
    }
}
