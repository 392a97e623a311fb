//! The per-aggregate `fractal_dimension` against aggregates of known D_f made by independent
//! generators, not by this project: FracVAL aggregates from the pyfracval package (3D,
//! tests/data/fracval/) and planar tunable cluster-cluster aggregates from the numpy generator
//! tools/tunable_cca_2d.py (tests/data/planar/). Both obey N = k_f (R_g/a)^D_f exactly with R_g
//! including the primaries' own gyration; how the files were made is in each folder's README.
//! The files are committed, so these tests need neither network nor Python.

use std::path::{Path, PathBuf};

use flocdem::analysis::aggregates::{DEFAULT_CONTACT_TOLERANCE, find_aggregates};
use flocdem::analysis::fractal::{JOIN_MIN_PARTS, SubclusterCuts, join_hierarchy_dimension, subcluster_dimension};
use flocdem::analysis::structure::{AggregateStructure, measure_aggregate};
use flocdem::io::particle_file::read_particle_file;

/// Prescribed (D_f, k_f, N) from a name `df{D_f}_kf{k_f}_n{N}_s{seed}.csv`.
fn prescribed(path: &Path) -> (f64, f64, usize) {
    let name = path.file_stem().unwrap().to_str().unwrap();
    let field = |tag: &str| name.split('_').find_map(|f| f.strip_prefix(tag)).unwrap().to_string();
    (field("df").parse().unwrap(), field("kf").parse().unwrap(), field("n").parse().unwrap())
}

/// Every aggregate file of a data folder (at least `min_files`) with its measured structure.
fn measured_any(folder: &str, min_files: usize) -> Vec<(PathBuf, AggregateStructure)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(folder);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    assert!(files.len() >= min_files, "{}: {} files", dir.display(), files.len());
    files
        .into_iter()
        .map(|path| {
            let set = read_particle_file(&path, None).unwrap();
            let aggregates = find_aggregates(&set, DEFAULT_CONTACT_TOLERANCE).unwrap();
            assert_eq!(aggregates.len(), 1, "{}: one aggregate, touching", path.display());
            let s = measure_aggregate(set.dim, &aggregates[0]);
            (path, s)
        })
        .collect()
}

/// Every aggregate file of a data folder with its prescribed values and measured structure.
fn measured(folder: &str) -> Vec<(PathBuf, (f64, f64, usize), AggregateStructure)> {
    measured_any(folder, 8)
        .into_iter()
        .map(|(path, s)| {
            let p = prescribed(&path);
            assert_eq!(s.n_particles, p.2, "{}", path.display());
            (path, p, s)
        })
        .collect()
}

/// Every file's estimate (`pick`) within `tolerance` of the prescribed D_f, and the mean error
/// within `bias`.
fn assert_within(folder: &str, pick: fn(&AggregateStructure) -> Option<f64>, tolerance: f64, bias: f64) {
    let all = measured(folder);
    let errors: Vec<(String, f64)> = all
        .iter()
        .map(|(path, (df, _, _), s)| {
            let d = pick(s).unwrap_or_else(|| panic!("{}: no D_f", path.display()));
            (path.file_name().unwrap().to_string_lossy().into_owned(), d - df)
        })
        .collect();
    let mean = errors.iter().map(|e| e.1).sum::<f64>() / errors.len() as f64;
    assert!(errors.iter().all(|e| e.1.abs() < tolerance), "beyond {tolerance}: {errors:?}");
    assert!(mean.abs() < bias, "mean error {mean}: {errors:?}");
}

/// 3D, the requirement: each FracVAL aggregate's `fractal_dimension` within 0.05 of its
/// D_f. The join-hierarchy fit was chosen on the bench set (seeds 11, 12; docs/fractal_dimension.md)
/// where it reads bias 0.000, sd 0.005, max |error| 0.008 (N = 100, 18 aggregates) and 0.001
/// (N = 300); these files (N = 100 and 300 of seed 1, two of N = 1000, one of N = 300 and two of
/// D_f 2.6 made after the choice) were not used to choose it (on them: max 0.008, N = 1000 within 0.001). 0.05 is the
/// requirement and lies beyond max + 5 sd; the mean within 0.01 (about 2 sd).
#[test]
fn fractal_dimension_is_within_five_hundredths_of_fracval_aggregates() {
    assert_within("fracval", |s| s.fractal_dimension, 0.05, 0.01);
}

/// The FracVAL files are read through their join hierarchy, not the even-cut fallback (which
/// would be tested below, not here), and the hierarchy's intercept is FracVAL's k_f: within 5 %
/// (these files: at most 1.8 %, at N = 100).
#[test]
fn fracval_aggregates_are_read_through_their_join_hierarchy_with_their_prefactor() {
    for folder in ["fracval", "planar"] {
        for (path, (df, kf, _), _) in measured(folder) {
            let set = read_particle_file(&path, None).unwrap();
            let agg = &find_aggregates(&set, DEFAULT_CONTACT_TOLERANCE).unwrap()[0];
            let contacts: Vec<(usize, usize)> = agg.contacts.iter().map(|c| (c.a, c.b)).collect();
            let fit = subcluster_dimension(set.dim, &agg.positions, &agg.radii, &contacts).unwrap();
            assert_eq!(fit.cuts, SubclusterCuts::Joins, "{}", path.display());
            assert!(fit.n_subclusters >= JOIN_MIN_PARTS, "{}", path.display());
            assert!((fit.fractal_dimension - df).abs() < 0.05, "{}: {fit:?}", path.display());
            assert!((fit.prefactor / kf - 1.0).abs() < 0.05, "{}: k_f {} vs {kf}", path.display(), fit.prefactor);
        }
    }
}

/// The even-cut fit (`fractal_dimension_even_cuts`, the former column and the fallback) does not
/// reach 0.05 in 3D: bench bias -0.015 / -0.053 at N = 100 / 300, sd 0.084 / 0.083, max 0.20.
/// So each file within 0.25 (bias + 3 sd) and the mean of the 12 files within 0.07 (bias + 2 sd
/// of a mean of 12); on these files max 0.18 (N = 1000: 0.04, 0.07). This pins what is measured,
/// not a requirement.
#[test]
fn even_cut_dimension_follows_fracval_aggregates_within_its_measured_scatter() {
    assert_within("fracval", |s| s.fractal_dimension_even_cuts, 0.25, 0.07);
}

/// Planar: 0.05, the requirement, for the reported column (bench: max 0.003) and for the
/// even cuts (bench: bias -0.018 / -0.003 at N = 100 / 300, sd 0.016 / 0.003, max 0.045; 0.047 on
/// one file here); means within 0.01 and 0.02.
#[test]
fn fractal_dimension_is_within_five_hundredths_of_planar_tunable_aggregates() {
    assert_within("planar", |s| s.fractal_dimension, 0.05, 0.01);
    assert_within("planar", |s| s.fractal_dimension_even_cuts, 0.05, 0.02);
}

/// On hierarchical DLCA aggregates (tools/fractal_dlca.py, tests/data/dlca: joins obey the
/// relation only statistically) the join search finds at most a few chance agreements (on these
/// files 1-9 parts; on the benches at most 7 at N = 128-512 and 9 at N = 1024-16384, slopes off
/// the even cuts' by up to 0.6), fewer than JOIN_MIN_PARTS, so `fractal_dimension` is the
/// even-cut fit. With JOIN_MIN_PARTS = 9 (its value until 22 Dec 2026) dlca2d_n1024_s3 (bench
/// seed 3, 9 parts, D_f 1.25 with k_f 2.9 against 1.36 by the even cuts) would be read through
/// a spurious hierarchy, and with 5 the 3D files of N = 256.
#[test]
fn dlca_aggregates_fall_back_to_the_even_cuts() {
    let all = measured_any("dlca", 13);
    for (path, s) in &all {
        let set = read_particle_file(path, None).unwrap();
        let agg = &find_aggregates(&set, DEFAULT_CONTACT_TOLERANCE).unwrap()[0];
        let contacts: Vec<(usize, usize)> = agg.contacts.iter().map(|c| (c.a, c.b)).collect();
        let parts = join_hierarchy_dimension(set.dim, &agg.positions, &agg.radii, &contacts).map_or(1, |f| f.n_subclusters);
        assert!(parts < JOIN_MIN_PARTS, "{}: {parts} parts", path.display());
        let fit = subcluster_dimension(set.dim, &agg.positions, &agg.radii, &contacts).unwrap();
        assert_eq!(fit.cuts, SubclusterCuts::EvenCuts, "{}", path.display());
        assert_eq!(s.fractal_dimension, s.fractal_dimension_even_cuts, "{}", path.display());
    }
}

/// FracVAL 2.3/1.3, N = 300, seed 21 has two contacts beyond a tree (chance touches within the
/// contact tolerance, gaps 4.6e-4 and 6.0e-4 a; FracVAL's joins touch to 6e-9 a). Cut along a
/// breadth-first tree it lost a join and read +0.021 from 9 parts; along the tree of the
/// tightest contacts it reads +0.0006 from 19 parts (measured). So within 0.005, with at least
/// 15 parts.
#[test]
fn a_fracval_aggregate_with_loops_is_cut_along_its_tightest_contacts() {
    let (path, (df, _, n), _) = measured("fracval")
        .into_iter()
        .find(|(p, _, _)| p.file_name().unwrap() == "df2.3_kf1.3_n300_s21.csv")
        .unwrap();
    let set = read_particle_file(&path, None).unwrap();
    let agg = &find_aggregates(&set, DEFAULT_CONTACT_TOLERANCE).unwrap()[0];
    assert!(agg.contacts.len() > n - 1, "{} contacts: no loop to test", agg.contacts.len());
    let contacts: Vec<(usize, usize)> = agg.contacts.iter().map(|c| (c.a, c.b)).collect();
    let fit = subcluster_dimension(set.dim, &agg.positions, &agg.radii, &contacts).unwrap();
    assert_eq!(fit.cuts, SubclusterCuts::Joins);
    assert!(fit.n_subclusters >= 15, "{fit:?}");
    assert!((fit.fractal_dimension - df).abs() < 0.005, "{fit:?}");
}

/// A straight chain of touching spheres or discs has N = sqrt(3) R_g/a + O(1/N): every cut is a
/// join of two chains, so the hierarchy reads D_f 1 and k_f close to sqrt(3) (1.002 and 1.72 at
/// N = 60 in the prototype). Independent of any generator: the geometry is exact.
#[test]
fn a_straight_chain_reads_dimension_one() {
    use flocdem::geom::{Dim, Vec3};
    for dim in [Dim::Two, Dim::Three] {
        let n = 60;
        let positions: Vec<Vec3> = (0..n).map(|i| Vec3::new(2.0 * i as f64, 0.0, 0.0)).collect();
        let radii = vec![1.0; n];
        let contacts: Vec<(usize, usize)> = (1..n).map(|i| (i - 1, i)).collect();
        let fit = subcluster_dimension(dim, &positions, &radii, &contacts).unwrap();
        assert_eq!(fit.cuts, SubclusterCuts::Joins);
        assert!((fit.fractal_dimension - 1.0).abs() < 0.01, "{dim:?}: {fit:?}");
        assert!((fit.prefactor / 3f64.sqrt() - 1.0).abs() < 0.02, "{dim:?}: {fit:?}");
    }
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

/// Planar DLCA "about 1.44" (issue 16; Meakin 1983, Kolb, Botet and Jullien 1983 for 2D
/// cluster-cluster aggregation; tools/fractal_dlca.py's own fit over its level means gives 1.46
/// for N = 64-16384 and 1.48 for 64-1024 on these seeds): the mean of `fractal_dimension` over
/// the eight N = 1024 aggregates of tests/data/dlca (seeds 201-208, made after the estimator and
/// JOIN_MIN_PARTS were fixed) within 0.08 of 1.44. The tolerance is 2.5 standard errors of that
/// mean: one aggregate's estimate scatters by sd 0.09 (bench seeds 1-8, N = 1024). At N = 128-512
/// the same estimate reads 1.36-1.39 (the local slope of the generator's aggregates is below
/// 1.44 there: docs/fractal_dimension.md).
#[test]
fn planar_dlca_aggregates_of_a_thousand_discs_read_about_1_44() {
    let all: Vec<f64> = measured_any("dlca", 13)
        .into_iter()
        .filter(|(p, _)| {
            let name = p.file_stem().unwrap().to_str().unwrap();
            name.strip_prefix("dlca2d_n1024_s").is_some_and(|seed| (201..=208).contains(&seed.parse::<u32>().unwrap()))
        })
        .map(|(p, s)| s.fractal_dimension.unwrap_or_else(|| panic!("{}: no D_f", p.display())))
        .collect();
    assert_eq!(all.len(), 8);
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    assert!((mean - 1.44).abs() < 0.08, "mean {mean:.3} of {all:?}");
}
