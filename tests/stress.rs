//! Stress matrix (issue 7, docs/stress.md): time steps from the automatic one to 1000 times it,
//! volume fractions up to 40 %, overlapping start positions, one and two particles. Each case
//! either runs stably (finite state, overlap within contact.max_overlap, thermal energy bounded)
//! or is refused with one clear message before it starts; no output contains NaN.

mod common;

use common::{scene, world_with};
use flocdem::constants::BOLTZMANN;
use flocdem::engine::World;
use flocdem::error::Error;
use flocdem::geom::Vec3;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

const R: f64 = 0.5e-6;
const DENSITY: f64 = 1050.0;

fn crowded(n: usize, fraction: f64, planar: bool, dt: &str, steps: u64) -> String {
    format!(
        r#"
        [[species]]
        count = {n}
        volume_fraction = {fraction}
        radius = {R:e}
        density = {DENSITY}
        [domain]
        planar = {planar}
        boundary = "periodic"
        [run]
        dt = {dt}
        steps = {steps}
        seed = 9
        "#
    )
}

/// Runs `steps` steps and checks the state after each: finite, overlaps within the bound (the
/// world stops the run otherwise), and at the end <v_x^2> within a factor 2 of kT/m.
fn run_stably(world: &mut World, steps: usize) -> f64 {
    let r_star = R / 2.0;
    let mut worst_overlap = 0.0f64;
    for s in 0..steps {
        world.step().unwrap_or_else(|e| panic!("step {s}: {e}"));
        for c in world.contacts() {
            worst_overlap = worst_overlap.max(-c.gap / r_star);
        }
        assert!(world.positions().iter().all(|p| p.iter().all(|x| x.is_finite())));
    }
    let mass = DENSITY * 4.0 / 3.0 * PI * R.powi(3);
    let kt_over_m = BOLTZMANN * 298.15 / mass;
    let dims = if world.scene().is_planar() { 2.0 } else { 3.0 };
    let v2 = world.velocities().iter().map(|v| v.norm_squared() / dims).sum::<f64>() / world.len() as f64;
    // Equipartition holds for every dt (exact Langevin step); 300 x 3 components give a 5 %
    // standard error, so a factor 2 either way fails only on real energy growth or loss.
    assert!(v2 > 0.5 * kt_over_m && v2 < 2.0 * kt_over_m, "<v_x^2> = {v2:e}, kT/m = {kt_over_m:e}");
    worst_overlap
}

/// The largest accepted multiple of the automatic step (rms step 2 % of the radius) at a fraction.
fn largest_factor(fraction: f64, planar: bool) -> f64 {
    let limit = flocdem::timestep::MAX_RMS_STEP_FRACTION
        .min(flocdem::timestep::MAX_RMS_STEP_PER_GAP * flocdem::timestep::mean_gap_in_radii(fraction, planar));
    (limit / 0.02).powi(2)
}

#[test]
fn time_steps_up_to_the_accepted_limit_run_stably_at_ten_twenty_and_thirty_percent() {
    // Measured without the gap rule: 10 % blew up from 75 x auto, 30 % from 10-14 x auto.
    for fraction in [0.1, 0.2, 0.3] {
        let auto = scene(&crowded(300, fraction, false, "\"auto\"", 10)).run.dt();
        let top = 0.99 * largest_factor(fraction, false);
        for factor in [1.0, top.sqrt(), top] {
            let s = scene(&crowded(300, fraction, false, &format!("{:e}", factor * auto), 60));
            let mut world = World::new(&s, Path::new("stress.toml")).unwrap();
            let overlap = run_stably(&mut world, 60);
            assert!(overlap < 0.2, "fraction {fraction}, dt = {factor} x auto: overlap {overlap} of R*");
        }
    }
}

#[test]
fn steps_beyond_the_limit_up_to_a_thousand_times_auto_are_refused_naming_run_dt() {
    for fraction in [0.01, 0.1, 0.3] {
        let auto = scene(&crowded(300, fraction, false, "\"auto\"", 10)).run.dt();
        for factor in [1.05 * largest_factor(fraction, false), 1000.0] {
            let s = scene(&crowded(300, fraction, false, &format!("{:e}", factor * auto), 10));
            let err = World::new(&s, Path::new("stress.toml")).err().expect("refused");
            let msg = err.to_string();
            assert!(matches!(err, Error::Input(_)), "{msg}");
            assert!(msg.contains("run.dt") && msg.contains("auto") && !msg.contains('\n'), "{msg}");
        }
    }
}

#[test]
fn thirty_percent_in_3d_and_forty_percent_planar_run_stably() {
    let s = scene(&crowded(300, 0.3, false, "\"auto\"", 40));
    let mut world = World::new(&s, Path::new("stress.toml")).unwrap();
    assert!(run_stably(&mut world, 40) < 0.2);
    let s = scene(&crowded(300, 0.4, true, "\"auto\"", 40));
    let mut world = World::new(&s, Path::new("stress.toml")).unwrap();
    assert!(run_stably(&mut world, 40) < 0.2);
}

#[test]
fn forty_percent_in_3d_is_refused_because_random_placement_jams_near_thirty_eight() {
    // Refused up front, when the scene is resolved, before any placement is tried.
    let text = crowded(200, 0.4, false, "\"auto\"", 10);
    let parsed = flocdem::scene::Scene::parse(&text, Path::new("stress.toml")).unwrap();
    let err = parsed.resolve(Path::new("stress.toml")).expect_err("refused");
    let msg = err.to_string();
    assert!(matches!(err, Error::Input(_)) && msg.contains("jams") && !msg.contains('\n'), "{msg}");
}

fn pair_scene() -> flocdem::scene::ResolvedScene {
    scene(
        r#"
        [[species]]
        radius = 0.5e-6
        density = 1050.0
        volume_fraction = 1e-3
        [domain]
        size = [2e-5, 2e-5, 2e-5]
        [run]
        steps = 50
        "#,
    )
}

#[test]
fn a_small_start_overlap_is_pushed_out_and_a_large_one_is_refused_before_the_start() {
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let s = pair_scene();
    // 2 % of R*: pushed out within a few steps at the corrective-speed cap.
    let overlap = 0.02 * R / 2.0;
    let mut world = world_with(&s, vec![c - Vec3::new(R - overlap / 2.0, 0.0, 0.0), c + Vec3::new(R - overlap / 2.0, 0.0, 0.0)], R);
    for _ in 0..5 {
        world.step().unwrap();
    }
    let d = (world.positions()[1] - world.positions()[0]).norm();
    assert!(2.0 * R - d < 1e-3 * R, "overlap left {:e}", 2.0 * R - d);
    // 50 % of R* (the bound is 20 %): refused with the pair named, exit code 2.
    let overlap = 0.5 * R / 2.0;
    let n = 2;
    let err = World::with_particles(
        &s,
        flocdem::engine::InitialParticles {
            species: vec![0; n],
            radii: vec![R; n],
            positions: vec![c - Vec3::new(R - overlap / 2.0, 0.0, 0.0), c + Vec3::new(R - overlap / 2.0, 0.0, 0.0)],
            velocities: Vec::new(),
        },
        Path::new("stress.toml"),
    )
    .err()
    .expect("refused");
    let msg = err.to_string();
    assert_eq!(err.exit_code(), 2);
    assert!(msg.contains("particles 0 and 1 overlap") && msg.contains("max_overlap"), "{msg}");
    // Coincident centres are refused too (they have no contact normal).
    let err = World::with_particles(
        &s,
        flocdem::engine::InitialParticles { species: vec![0; 2], radii: vec![R; 2], positions: vec![c, c], velocities: Vec::new() },
        Path::new("stress.toml"),
    )
    .err()
    .expect("refused");
    assert!(err.to_string().contains("overlap"), "{err}");
}

#[test]
fn one_particle_and_two_particles_run() {
    for n in [1usize, 2] {
        let s = scene(&format!(
            "[[species]]\ncount = {n}\nvolume_fraction = 1e-4\nradius = 0.5e-6\ndensity = 1050.0\n[run]\nsteps = 200\nseed = 2"
        ));
        let mut world = World::new(&s, Path::new("stress.toml")).unwrap();
        for _ in 0..200 {
            world.step().unwrap();
        }
        assert_eq!(world.len(), n);
        assert!(world.positions().iter().all(|p| p.iter().all(|x| x.is_finite())));
        assert!(world.displacements().iter().all(|d| d.norm() > 0.0), "Brownian motion moved every particle");
    }
}

#[test]
fn no_output_file_of_a_crowded_large_step_run_contains_nan() {
    let dir = tempfile::tempdir().unwrap();
    let auto = scene(&crowded(200, 0.3, true, "\"auto\"", 10)).run.dt();
    let scene_path = dir.path().join("crowded.toml");
    let factor = 0.95 * largest_factor(0.3, true);
    std::fs::write(&scene_path, crowded(200, 0.3, true, &format!("{:e}", factor * auto), 100)).unwrap();
    let out = dir.path().join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .args(["run", scene_path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let mut checked = 0;
    let mut stack = vec![out];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_some_and(|e| e == "png") {
                continue; // binary pictures; their SVG twins are checked
            }
            let text = std::fs::read_to_string(&p).unwrap();
            let bad = text
                .split(|c: char| c == ',' || c == '=' || c == '[' || c == ']' || c == '"' || c.is_whitespace())
                .map(|t| t.trim_start_matches(['-', '+']).to_lowercase())
                .any(|t| t == "nan" || t == "inf" || t == "infinity");
            assert!(!bad, "{} holds a non-finite value", p.display());
            checked += 1;
        }
    }
    assert!(checked >= 4, "outputs written: {checked}");
}

/// A 3D scene at 10 % with surface forces: 0.1 M salt at pH 3 (no barrier), Hamaker `a_h`, JKR on or off.
fn adhesive(a_h: f64, jkr: bool) -> String {
    format!(
        r#"
        [[species]]
        count = 300
        volume_fraction = 0.1
        radius = {R:e}
        density = {DENSITY}
        [gravity]
        enabled = false
        [chemistry]
        ionic_strength_mol_per_l = 0.1
        pH = 3.0
        [interactions.vdw]
        enabled = true
        hamaker_constant = {a_h:e}
        [interactions.edl]
        enabled = true
        [interactions.jkr]
        enabled = {jkr}
        [run]
        steps = 150
        seed = 4
        "#
    )
}

#[test]
fn hamaker_times_a_hundred_with_and_without_jkr_runs_stably_and_aggregates() {
    for (a_h, jkr) in [(1e-20, true), (1e-18, true), (1e-20, false), (1e-18, false)] {
        let s = scene(&adhesive(a_h, jkr));
        let mut world = World::new(&s, Path::new("stress.toml")).unwrap();
        let models = world.model_names().join(",");
        assert!(models.contains("surface_forces"), "surface forces are in the loop: {models}");
        let mut worst = 0.0f64;
        for step in 0..150 {
            world.step().unwrap_or_else(|e| panic!("A_H {a_h:e}, JKR {jkr}, step {step}: {e}"));
            for c in world.contacts() {
                worst = worst.max(-c.gap / (R / 2.0));
            }
            assert!(world.positions().iter().chain(world.velocities()).all(|p| p.iter().all(|x| x.is_finite())));
        }
        assert!(worst < 0.2, "A_H {a_h:e}, JKR {jkr}: overlap {worst} R*");
        // Attraction without a barrier: pairs have met and held within 150 steps at 10 %.
        assert!(!world.contacts().is_empty(), "A_H {a_h:e}, JKR {jkr} ({models}): no contact formed");
    }
}
