//! The example scene (data/scenes/flocculation.toml) grows aggregates that spread in
//! coordination number, and its summary states the trend of the external surface with it
//! (issue 16, item 4). Cut to 2.5 of its 4 s to keep the test near 15 s of CPU; the full run's
//! numbers are in README ("The main example").

mod common;

use std::path::Path;

#[test]
fn the_example_spreads_in_coordination_and_states_that_the_external_surface_falls_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/flocculation.toml");
    let summary = common::run_scene(&scene, &tmp.path().join("free"), &["--duration", "2.5"]);
    let c = &summary["trend"]["coordination_number"];
    let (p10, p90) = (c["x_p10"].as_f64().unwrap(), c["x_p90"].as_f64().unwrap());
    eprintln!("example to 2.5 s: {}", summary["trend"]["statement"]);
    // Seed 1, --duration 2.5: C 2.29-3.29 (10th-90th percentile) over 36 aggregates of 10 or
    // more (the full 4 s run: 2.32-3.61 over 44; 22 Dec 2026, bonds that stay closed). Branched
    // ones (C under 2.5) and compact ones (C over 2.9) both among the 10 % at each end.
    assert!(p10 < 2.5 && p90 > 2.9, "C {p10}-{p90}: {c}");
    assert!(c["n"].as_u64().unwrap() >= 30, "{c}");
    assert_eq!(c["verdict"], "falls", "{c}");
    assert!(c["spearman"]["ci_high"].as_f64().unwrap() < 0.0, "{c}");
    let bins = c["bins"].as_array().unwrap();
    assert!(bins.len() >= 2, "{c}");
    let first = bins.first().unwrap()["s_mean"].as_f64().unwrap();
    let last = bins.last().unwrap()["s_mean"].as_f64().unwrap();
    assert!(first > last, "S of the least coordinated bin {first} not above the most coordinated {last}");
    let statement = summary["trend"]["statement"].as_str().unwrap();
    assert!(statement.starts_with("S = external / primary surface falls with C: Spearman rho -"), "{statement}");

    // The same cells with rolling resistance (the example before issue 16) stay branched: the
    // spread in C is too small for a trend, and the summary says so.
    let text = std::fs::read_to_string(&scene).unwrap();
    let rigid_text = text.replace("rolling_friction = 0.0 ", "rolling_friction = 0.1 ");
    assert_ne!(rigid_text, text, "the example sets rolling_friction = 0.0");
    let rigid = tmp.path().join("rigid.toml");
    std::fs::write(&rigid, rigid_text).unwrap();
    let summary = common::run_scene(&rigid, &tmp.path().join("rigid"), &["--duration", "2.5"]);
    let c = &summary["trend"]["coordination_number"];
    eprintln!("rigid to 2.5 s: {}", summary["trend"]["statement"]);
    assert_eq!(c["verdict"], "too_little_spread", "{c}");
    assert!(summary["trend"]["statement"].as_str().unwrap().contains("no trend with C claimed: too little spread in C"));
}
