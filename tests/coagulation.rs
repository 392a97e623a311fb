//! Many-body coagulation against the two-body rate (issue 7): monomer-monomer captures in a 3D
//! dilute suspension, counted between samples, against (1/2) k(t) N1^2 / V with k(t) from the
//! radial Smoluchowski equation for the scene's own DLVO profile (Fuchs W and the transient).
//! The 5 % and 15 % claims need thousands of captures and run in `cargo bench --bench
//! coagulation` and `flocdem validate`; here a small run checks the same measurement to its
//! statistics.

use flocdem::validation::coagulation::{FAST_CHEMISTRY, measure, suspension_text};
use flocdem::validation::scenes::scene;

#[test]
fn fast_coagulation_captures_monomers_at_the_two_body_rate() {
    // 1000 spheres at 1 %, 0.5 s (about 130 captures; the transient k(t) = k (1 + R/sqrt(pi D t))
    // more than doubles the count of the first half second against the steady rate).
    let s = scene(&suspension_text(1000, 0.01, FAST_CHEMISTRY, 0.5, "\"auto\"", 7)).unwrap();
    let m = measure(&s, 0.02, |_| {}).unwrap();
    let e = m.relative_std_error();
    // Tolerance: 3.5 standard errors of a Poisson count (a false alarm 1 run in 2000); the
    // steady-rate prediction (no transient) would be 0.38x the count, far outside.
    assert!(m.captures > 80, "{m:?}");
    assert!((m.ratio() - 1.0).abs() < 3.5 * e, "captures {} against {:.1} expected (ratio {:.3} +- {:.3})", m.captures, m.expected, m.ratio(), e);
    // Bonds hold: no aggregate splits (JKR pull-off 1.1e-9 N against thermal forces of 1e-12 N).
    assert_eq!(m.breakups, 0, "{m:?}");
}
