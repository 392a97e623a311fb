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
