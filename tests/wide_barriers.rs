//! The explicit step's crossing of a barrier several rms steps wide (issue 14 item 1), with its
//! pairs substepped on the barrier (`timestep::substeps`): forward-flux sampling of the engine
//! against the radial problem's splitting probability (Simpson's rule over the pair's profile,
//! written apart from the engine: `validation::wide_barriers`).

use flocdem::validation::wide_barriers::explicit_crossing;

#[test]
fn a_wide_barrier_is_crossed_at_the_radial_problems_rate_at_the_default_step() {
    // 10 uM, -5 mV: 7.3 kT at 30 nm, 40 nm wide, 2.8 rms steps at the auto step. Two seeds of
    // 4000 pairs per stage: each seed's relative standard error is 4.3 %, the mean's 3.0 %, so
    // a 10 % tolerance is 3.3 standard errors. The step without substeps gave 0.845 +- 0.032
    // (seeds 1-4), which fails it; with them 1.011 +- 0.020 (seeds 1-8, docs/benchmarks.md).
    let runs: Vec<_> = (1..=2).map(|seed| explicit_crossing(-0.005, 1e-5, 1.0, 4000, seed).expect("the sampling runs")).collect();
    let reference = runs[0].reference;
    assert!(runs.iter().all(|c| c.reference == reference));
    let mean = runs.iter().map(|c| c.measured).sum::<f64>() / runs.len() as f64;
    let error = (runs.iter().map(|c| c.relative_error.powi(2)).sum::<f64>()).sqrt() / runs.len() as f64;
    assert!(error < 0.035, "standard error {error}");
    let ratio = mean / reference;
    assert!((ratio - 1.0).abs() < 0.10, "measured {mean:e} of {reference:e}: {ratio:.3} (+- {error:.3})");
}
