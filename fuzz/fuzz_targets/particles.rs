//! Particle readers (CSV and LAMMPS dump, told apart by content): any bytes, as 2D, 3D or from
//! the columns; an error is fine, a panic is a bug, and what is read is finite.
#![no_main]

use flocdem::io::particle_file::{ReadOptions, read_particle_file_with};
use flocdem::geom::Dim;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // The readers take a path: one scratch file per fuzzing process.
    let path = std::env::temp_dir().join(format!("flocdem-fuzz-{}.particles", std::process::id()));
    std::fs::write(&path, data).unwrap();
    let selector = data.first().copied().unwrap_or(0);
    let dim = match selector % 3 {
        0 => None,
        1 => Some(Dim::Two),
        _ => Some(Dim::Three),
    };
    let frame = (selector & 0x80 != 0).then_some(0);
    if let Ok(set) = read_particle_file_with(&path, &ReadOptions { dim, frame }) {
        assert!(set.positions.iter().all(|p| p.iter().all(|x| x.is_finite())));
        assert!(set.radii.iter().all(|r| r.is_finite() && *r > 0.0));
        assert_eq!(set.positions.len(), set.radii.len());
    }
});
