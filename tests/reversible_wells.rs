//! Reversible wells (issue 14 item 2): a pair in a well the step does not resolve holds the
//! well's Boltzmann weight at any step. Runs `flocdem validate`'s pair cases
//! (`validation::wells`): one pair of 0.1 um spheres in a periodic box with a 5 kT JKR well,
//! at a quarter of, at, and 4x the default step, each run as long in physical time as 1e6
//! default steps. The reference, Z_b / (Z_b + V_free), is the Boltzmann integral of the
//! well's profile written in the validation module (Simpson), not the model's quadrature.
//!
//! Tolerance: one run of this length measures the bound fraction to about 6 % (four seeds of
//! twice the length scatter by 4 %, `flocdem validate`), so 20 % per run is over 3 standard
//! errors, and 10 % for the mean of the three over 2.5.

use flocdem::validation::wells::{DEFAULT_DT, measure, pair_case};

#[test]
fn a_five_kt_well_holds_its_boltzmann_weight_at_three_steps() {
    let mut ratios = Vec::new();
    for dt in [0.25 * DEFAULT_DT, DEFAULT_DT, 4.0 * DEFAULT_DT] {
        let m = measure(&pair_case(5.0, dt, 1_000_000, 11), 1000).unwrap();
        let ratio = m.zone_pairs / m.expected_zone_pairs;
        eprintln!("dt {dt:.1e} s: bound {:.5} against {:.5}: {ratio:.4}; releases {}", m.zone_pairs, m.expected_zone_pairs, m.releases);
        assert!(m.releases > 100, "too few releases to measure: {}", m.releases);
        assert!((ratio - 1.0).abs() < 0.20, "dt {dt:e}: bound fraction {ratio:.4} of Boltzmann");
        ratios.push(ratio);
    }
    let mean = ratios.iter().sum::<f64>() / 3.0;
    assert!((mean - 1.0).abs() < 0.10, "mean {mean:.4} of {ratios:?}");
}

/// The scene of issue 14's report (bonds never broke thermally: a ~3 kT well aggregated like a
/// 1000 kT one, 1000 -> 644 in 2 s): 1000 cells of 0.5 um at 1 %, A = 1e-21 J, W_adh = 1e-6
/// J/m^2, no double layer: a 3.2 kT van der Waals and JKR well, which the step does not
/// resolve out to a 44 nm edge.
const WEAK_WELL: &str = r#"
name = "weak_well"
[[species]]
name = "cells"
count = 1000
volume_fraction = 0.01
radius = 0.5e-6
density = 1080.0
[chemistry]
ionic_strength_mol_per_l = 0.0103
[interactions.vdw]
hamaker_constant = 1e-21
[interactions.edl]
enabled = false
[interactions.jkr]
work_of_adhesion = 1e-6
[domain]
boundary = "periodic"
[gravity]
enabled = false
[run]
duration = 3.0
seed = 5
"#;

/// Mass action: the time-averaged number of pairs inside the zone's edge against (1/2) N (N - 1)
/// Z_b / (V - V_o + Z_b), Z_b = integral_0^{h_o} 4 pi r^2 exp(-U/kT) dh by Simpson here over the
/// law's energy (the law is checked against its closed forms in tests/interactions.rs). Each
/// cell has 0.03 partners on average, so crowding lowers the count by about 1 % (a partner
/// blocks a quarter of a cell's shell). Statistics: the count's standard error from ten blocks
/// of the run is printed; measured 4 % (17 Dec 2026); the tolerance, 12 %, is three of them.
#[test]
fn a_weak_well_holds_its_mass_action_pair_count_and_releases_as_often_as_it_captures() {
    use flocdem::constants::BOLTZMANN;
    use flocdem::engine::World;
    use flocdem::scene::Scene;
    use flocdem::theory::pair::PairLaw;
    use flocdem::validation::wells::{count_pairs, simpson};
    use std::f64::consts::PI;
    let file = std::path::Path::new("weak_well.toml");
    let scene = Scene::parse(WEAK_WELL, file).unwrap().resolve(file).unwrap();
    let mut world = World::new(&scene, file).unwrap();
    let judged = world.encounter_judgements()[0];
    let zone = *judged.encounter.zone().expect("the weak well gets a zone");
    assert!(zone.release_probability > 0.0, "{zone:?}");
    let (a, edge, t) = (0.5e-6, zone.edge_gap_m, judged.motion.temperature);
    let law = world.surface_forces().unwrap().law(0, 0).unwrap().law;
    let weight = |h: f64| 4.0 * PI * (2.0 * a + h).powi(2) * (-law.energy(h, a, a) / (BOLTZMANN * t)).exp();
    let z_b = simpson(&weight, 0.0, edge, 4000);
    let l = world.sim_box().lengths();
    let volume = l.x * l.y * l.z - 4.0 / 3.0 * PI * (2.0 * a + edge).powi(3) + z_b;
    let expected = 0.5 * 1000.0 * 999.0 * z_b / volume;
    let steps = scene.run.steps;
    let settle = steps / 10;
    let mut blocks = [(0u64, 0u64); 10];
    for step in 0..steps {
        world.step().unwrap();
        if step >= settle && step % 5 == 0 {
            let b = (((step - settle) * 10) / (steps - settle)) as usize;
            let (zone_pairs, _) = count_pairs(&world, a, edge, edge);
            blocks[b.min(9)].0 += zone_pairs;
            blocks[b.min(9)].1 += 1;
        }
    }
    let means: Vec<f64> = blocks.iter().map(|&(s, c)| s as f64 / c as f64).collect();
    let mean = means.iter().sum::<f64>() / 10.0;
    let se = (means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / 90.0).sqrt();
    let counts = world.encounter_counts();
    eprintln!(
        "pairs in the zone {mean:.3} +- {se:.3} against mass action {expected:.3} ({:.4}); captures {}, releases {}",
        mean / expected,
        counts.captures,
        counts.releases
    );
    assert!((mean / expected - 1.0).abs() < 0.12, "pairs {mean:.3} +- {se:.3} against {expected:.3}");
    // In equilibrium the releases balance the captures (to the bonds held at the end).
    let held = mean.round() as i64;
    assert!(((counts.captures as i64 - counts.releases as i64) - held).abs() < 5 * (held + 5), "{counts:?}");
}

/// A secondary minimum held as a state of its own (10 mM, -18 mV: 4.3 kT at 14.7 nm behind a
/// 39 kT barrier) holds its Boltzmann share Z_s / (Z_s + Z_free), integrated by Simpson in
/// `validation::secondary` from the law's energy, not by the model's quadrature: one pair of 0.5
/// um cells in a 5.44 um box (and square, planar) at dt 4.5e-3 s, four runs of 2e6 steps each
/// (the quick validation rows). Tolerance 5 % (the issue's): in 3D a run of 4e6 steps scatters by
/// 2.3 % (eight seeds), one of 2e6 by about 3.2 %, so the mean of four by 1.6 %, and 5 % is 3.1
/// standard errors; planar, four runs of 2e6 steps gave 1.3 % (3.8 standard errors).
#[test]
fn a_held_secondary_minimum_holds_its_boltzmann_share_in_3d_and_in_a_plane() {
    let rows = flocdem::validation::secondary::held_fractions(true).unwrap();
    assert_eq!(rows.len(), 2);
    for row in &rows {
        eprintln!("{}: {:.4} ({})", row.case, row.measured, row.reason);
        assert!(row.passed(), "{}: {:.4} ({})", row.case, row.measured, row.reason);
        assert!(row.reason.contains(" 0 transfers"), "{}", row.reason);
    }
}

/// Many particles far from the monomer limit: 400 spheres of 0.1 um at 3 % in a 3 kT well 20 nm
/// wide (about 0.5 partners per particle), at the engine's own step. On 17 Dec 2026 the bond
/// solve blew up here at step 80-110 of seed 1. Seed 2 blew up at step 206 771 (0.17 s) until
/// a release the solve met only by moving a particle too far was put off a step; the run must
/// now pass that step, having put one off, and the monomer fraction must reach the Metropolis
/// Monte Carlo's 0.6235 +- 0.0035 (`validation::wells::CROWDED_MONOMER_FRACTION`,
/// tools/well_cluster_mc.c) within the issue's 10 %. One run of 0.18 s (0.02 s left out to
/// settle, samples every 0.004 s): its mean scatters by about 2 % of the fraction (blocks of a
/// 0.3 s run, 25 Dec 2026), so 10 % is five such errors.
#[test]
fn a_crowded_weak_well_reaches_the_monte_carlo_monomer_fraction_and_puts_off_a_release_it_cannot_meet() {
    use flocdem::validation::wells::{CROWDED_MONOMER_FRACTION, CrowdedRun, crowded_monomer_fractions};
    let CrowdedRun { samples, stopped, counts } = crowded_monomer_fractions(0.0, 0.18, 0.02, 0.004, 2).unwrap();
    assert!(stopped.is_none(), "the run stopped after {} samples: {stopped:?}", samples.len());
    assert!(counts.releases_put_off >= 1, "no release put off: the test would not see the case ({counts:?})");
    let mean = samples.iter().sum::<f64>() / samples.len() as f64;
    let (reference, _) = CROWDED_MONOMER_FRACTION;
    eprintln!("monomer fraction {mean:.4} over {} samples against {reference} ({:+.4}); {counts:?}", samples.len(), mean / reference - 1.0);
    assert!((mean / reference - 1.0).abs() < 0.10, "monomer fraction {mean:.4} against {reference}");
}
