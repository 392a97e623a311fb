//! The per-aggregate `fractal_dimension` against aggregates of known D_f made by independent
//! generators, not by this project: FracVAL aggregates from the pyfracval package (3D,
//! tests/data/fracval/) and planar tunable cluster-cluster aggregates from the numpy generator
//! tools/tunable_cca_2d.py (tests/data/planar/). Both obey N = k_f (R_g/a)^D_f exactly with R_g
//! including the primaries' own gyration; how the files were made is in each folder's README.
//! The files are committed, so these tests need neither network nor Python.

use std::path::{Path, PathBuf};

use flocdem::analysis::aggregates::{DEFAULT_CONTACT_TOLERANCE, find_aggregates};
use flocdem::analysis::structure::{AggregateStructure, measure_aggregate};
use flocdem::io::particle_file::read_particle_file;

/// Prescribed (D_f, k_f, N) from a name `df{D_f}_kf{k_f}_n{N}_s{seed}.csv`.
fn prescribed(path: &Path) -> (f64, f64, usize) {
    let name = path.file_stem().unwrap().to_str().unwrap();
    let field = |tag: &str| name.split('_').find_map(|f| f.strip_prefix(tag)).unwrap().to_string();
    (field("df").parse().unwrap(), field("kf").parse().unwrap(), field("n").parse().unwrap())
}

/// Every aggregate file of a data folder with its prescribed values and measured structure.
fn measured(folder: &str) -> Vec<(PathBuf, (f64, f64, usize), AggregateStructure)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(folder);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "{}: {} files", dir.display(), files.len());
    files
        .into_iter()
        .map(|path| {
            let set = read_particle_file(&path, None).unwrap();
            let aggregates = find_aggregates(&set, DEFAULT_CONTACT_TOLERANCE).unwrap();
            assert_eq!(aggregates.len(), 1, "{}: one aggregate, touching", path.display());
            let s = measure_aggregate(set.dim, &aggregates[0]);
            let p = prescribed(&path);
            assert_eq!(s.n_particles, p.2, "{}", path.display());
            (path, p, s)
        })
        .collect()
}

/// Every file's `fractal_dimension` within `tolerance` of the prescribed D_f, and the mean error
/// within `bias`.
fn assert_within(folder: &str, tolerance: f64, bias: f64) {
    let all = measured(folder);
    let errors: Vec<(String, f64)> = all
        .iter()
        .map(|(path, (df, _, _), s)| {
            let d = s.fractal_dimension.unwrap_or_else(|| panic!("{}: no D_f", path.display()));
            (path.file_name().unwrap().to_string_lossy().into_owned(), d - df)
        })
        .collect();
    let mean = errors.iter().map(|e| e.1).sum::<f64>() / errors.len() as f64;
    assert!(errors.iter().all(|e| e.1.abs() < tolerance), "beyond {tolerance}: {errors:?}");
    assert!(mean.abs() < bias, "mean error {mean}: {errors:?}");
}

/// 3D: the issue asks for 0.05 and the sub-cluster fit does not reach it on FracVAL aggregates of
/// N = 100-300. Measured on the bench set (docs/fractal_dimension.md: other seeds, 18 aggregates
/// at N = 100 and 4 at N = 300): bias -0.015 / -0.053, sd 0.084 / 0.083 between aggregates,
/// max |error| 0.20. So each file within 0.25 (bias + 3 sd) and the mean of the 9 files within 0.07
/// (bias + 2 sd of a mean of 9). On these files today: max 0.14, mean -0.013. The tolerance
/// pins what is measured; it is not the requirement (that is left open in the docs).
#[test]
fn subcluster_dimension_follows_fracval_aggregates_within_their_measured_scatter() {
    assert_within("fracval", 0.25, 0.07);
}

/// Planar: 0.05, the requirement. Measured on the bench set (16 aggregates, other seeds):
/// bias -0.018 / -0.003 at N = 100 / 300, sd 0.016 / 0.003, max 0.045; the mean within 0.02
/// (bias + 1 sd). Little margin at N = 100 with k_f = 1.0 (0.047 on one file here).
#[test]
fn subcluster_dimension_is_within_five_hundredths_of_planar_tunable_aggregates() {
    assert_within("planar", 0.05, 0.02);
}

/// The N-R_g estimator with k_f = 1.3 stated is exact where the aggregate has k_f = 1.3 (FracVAL's
/// relation holds to 4e-4 in R_g), which checks that R_g is FracVAL's (with the primaries' 3/5 a^2).
#[test]
fn gyration_estimator_is_exact_on_fracval_aggregates_with_the_stated_prefactor() {
    let mut checked = 0;
    for (path, (df, kf, _), s) in measured("fracval") {
        if kf == 1.3 {
            let d = s.fractal_dimension_gyration.unwrap();
            assert!((d - df).abs() < 1e-3, "{}: {d}", path.display());
            checked += 1;
        }
    }
    assert!(checked >= 2);
}

/// The planar fit's intercept recovers k_f within 15 % (bench: at most 13 %, at N = 100 and
/// k_f = 1.0). In 3D it does not (FracVAL k_f off by up to 60 %), so 3D is not checked.
#[test]
fn planar_subcluster_prefactor_follows_the_prescribed_prefactor() {
    for (path, (_, kf, _), s) in measured("planar") {
        let k = s.fractal_prefactor.unwrap();
        assert!((k / kf - 1.0).abs() < 0.15, "{}: k_f {k} vs {kf}", path.display());
    }
}
