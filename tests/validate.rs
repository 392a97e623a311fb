//! The validation table's verdicts: a case passes only with a finite error within its tolerance.

use flocdem::cli::validate::table;
use flocdem::validation::CaseResult;

fn case(reference: f64, measured: f64, tolerance: f64) -> CaseResult {
    CaseResult { case: "c".into(), reference, measured, tolerance, reason: "r".into() }
}

#[test]
fn a_case_passes_only_with_a_finite_relative_error_within_its_tolerance() {
    assert!(case(2.0, 2.02, 0.011).passed());
    assert!(!case(2.0, 2.03, 0.011).passed());
    assert!(!case(2.0, f64::NAN, 0.5).passed(), "NaN never passes");
    assert!(!case(2.0, f64::INFINITY, 0.5).passed());
    // A zero reference compares the absolute value.
    assert!(case(0.0, 1e-7, 1e-6).passed() && !case(0.0, 2e-6, 1e-6).passed());
}

#[test]
fn the_table_marks_failures_and_never_prints_nan() {
    let t = table(&[case(1.0, 1.0, 0.01), case(1.0, f64::NAN, 0.01)]);
    assert!(t.contains("NO") && t.contains("yes") && t.contains("not finite"), "{t}");
    assert!(!t.to_lowercase().contains("nan"), "{t}");
}
