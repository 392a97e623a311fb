//! The one colour scale of a particle's external fraction (its external surface over its own
//! primary surface, 0 to 1), shared by the shaded pictures and the report's 3D view so that a
//! colour means the same thing in both: viridis (van der Walt and Smith, matplotlib 2015),
//! perceptually uniform and readable in grey and by colour-blind readers.

/// Viridis at fractions 0, 0.25, 0.5, 0.75 and 1 (sRGB), linearly interpolated between.
pub const STOPS: [(f64, [u8; 3]); 5] = [
    (0.0, [68, 1, 84]),
    (0.25, [59, 82, 139]),
    (0.5, [33, 145, 140]),
    (0.75, [94, 201, 98]),
    (1.0, [253, 231, 37]),
];

/// The colour of external fraction `f` (clamped to [0, 1]; a non-finite value reads as 0).
pub fn external_fraction_colour(f: f64) -> [u8; 3] {
    let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 };
    for pair in STOPS.windows(2) {
        let ((f0, c0), (f1, c1)) = (pair[0], pair[1]);
        if f <= f1 {
            let t = (f - f0) / (f1 - f0);
            return [0, 1, 2].map(|k| (f64::from(c0[k]) + t * (f64::from(c1[k]) - f64::from(c0[k]))).round() as u8);
        }
    }
    STOPS[STOPS.len() - 1].1
}

/// `#rrggbb`.
pub fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}
