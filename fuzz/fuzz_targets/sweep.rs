//! Sweep files: any bytes through the sweep parser and expander (`parse_sweep`: keys, `out`
//! confinement, the point-count cap before any point is built, every point's scene checked). The
//! file sits in `data/sweeps/`, so a base scene such as `../scenes/flocculation.toml` names a
//! shipped scene; nothing is written. An error is fine, a panic, abort or hang is a bug; a sweep
//! that loads has between 1 and `MAX_SWEEP_POINTS` points, numbered in order.
#![no_main]

use flocdem::cli::sweep::{MAX_SWEEP_POINTS, parse_sweep};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/sweeps/fuzz.toml");
    if let Ok(sweep) = parse_sweep(text, &path, Some(Path::new("fuzz_out"))) {
        assert!((1..=MAX_SWEEP_POINTS).contains(&sweep.points.len()));
        assert!(sweep.points.iter().enumerate().all(|(k, p)| p.index == k && p.values.len() == sweep.keys.len()));
    }
});
