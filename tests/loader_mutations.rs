//! A bounded, deterministic stand-in for the fuzzers (fuzz/) that runs with the test suite: the
//! bad-input corpus and a valid scene and particle files, mutated (bytes flipped, cut, repeated,
//! spliced with TOML/CSV fragments), never make the scene loader or the particle readers panic.

use flocdem::io::particle_file::{ReadOptions, read_particle_file_with};
use flocdem::scene::Scene;
use flocdem::geom::Dim;
use std::path::Path;

const VALID_SCENE: &str = "[[species]]\ncount = 40\nvolume_fraction = 0.1\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nplanar = true\n[run]\nsteps = 20\n[output]\ncheckpoint_interval_steps = 5\n";
const VALID_CSV: &str = "id,x,y,z,r,species\n1,0,0,0,1,a\n2,2,0,0,1,b\n3,0,2,0,1,a\n";
const VALID_DUMP: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ATOMS id type x y z radius\n1 1 1 1 1 0.5\n2 1 2 1 1 0.5\n";
const FRAGMENTS: &[&str] = &[
    "nan", "-inf", "1e308", "-0", "0", "\"auto\"", "[", "]", "{", "=", ",", "\n", "[[species]]\n", "[domain]\nsize = [",
    "ITEM: ATOMS", "ITEM: TIMESTEP\n", "18446744073709551615", "-1", "\u{feff}", "#", "\"", "x,y,r\n", "4294967296",
];

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(5) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] ^= 1 << rng.below(8);
            }
            1 => b.truncate(at),
            2 => {
                let f = FRAGMENTS[rng.below(FRAGMENTS.len())].as_bytes();
                b.splice(at..at, f.iter().copied());
            }
            3 if !b.is_empty() => {
                let from = rng.below(b.len());
                let len = rng.below(b.len() - from + 1);
                let piece: Vec<u8> = b[from..from + len].to_vec();
                b.splice(at..at, piece);
            }
            _ => {
                if at < b.len() {
                    let end = (at + rng.below(8)).min(b.len());
                    b.drain(at..end);
                }
            }
        }
    }
    b
}

fn seeds(ext: &[&str]) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let mut v: Vec<Vec<u8>> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| ext.iter().any(|e| x == *e)))
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    v.sort();
    v
}

#[test]
fn mutated_scenes_never_panic_the_loader_and_resolved_scenes_re_resolve() {
    let mut all = seeds(&["toml"]);
    all.push(VALID_SCENE.as_bytes().to_vec());
    let mut rng = Rng(0x5eed);
    let file = Path::new("m.toml");
    let mut resolved = 0;
    for k in 0..4000 {
        // Half the mutations start from the valid scene, so that many reach resolve.
        let base = if rng.below(2) == 0 { all.len() - 1 } else { rng.below(all.len()) };
        let input = if k % 10 == 0 { all[k / 10 % all.len()].clone() } else { mutate(&all[base], &mut rng) };
        let outcome = std::panic::catch_unwind(|| {
            let Ok(text) = std::str::from_utf8(&input) else { return false };
            let Ok(scene) = Scene::parse(text, file) else { return false };
            let Ok(r) = scene.resolve(file) else { return false };
            let again = Scene::parse(&r.to_toml(), file).unwrap().resolve(file).unwrap();
            assert_eq!(again.to_toml(), r.to_toml());
            true
        });
        match outcome {
            Ok(ok) => resolved += ok as usize,
            Err(_) => panic!("loader panicked on {:?}", String::from_utf8_lossy(&input)),
        }
    }
    // The mutations must reach resolve, not only the parser: with this seed 33 of the 4000 do
    // (most mutations break the TOML or a range); fewer than 20 means resolve went untested.
    eprintln!("{resolved} of 4000 inputs resolved");
    assert!(resolved >= 20, "only {resolved} inputs resolved");
}

#[test]
fn mutated_particle_files_never_panic_the_readers() {
    let mut all = seeds(&["csv", "dump"]);
    all.push(VALID_CSV.as_bytes().to_vec());
    all.push(VALID_DUMP.as_bytes().to_vec());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.txt");
    let mut rng = Rng(0xf11e);
    let mut read = 0;
    for k in 0..3000 {
        let input = if k % 10 == 0 { all[k / 10 % all.len()].clone() } else { mutate(&all[rng.below(all.len())], &mut rng) };
        std::fs::write(&path, &input).unwrap();
        let dim = [None, Some(Dim::Two), Some(Dim::Three)][k % 3];
        let frame = (k % 7 == 0).then_some(k % 2);
        let outcome = std::panic::catch_unwind(|| read_particle_file_with(&path, &ReadOptions { dim, frame }));
        match outcome {
            Ok(Ok(set)) => {
                read += 1;
                assert!(set.radii.iter().all(|r| r.is_finite() && *r > 0.0));
                assert!(set.positions.iter().all(|p| p.iter().all(|x| x.is_finite())));
            }
            Ok(Err(_)) => {}
            Err(_) => panic!("reader panicked on {:?}", String::from_utf8_lossy(&input)),
        }
    }
    assert!(read >= 20, "only {read} inputs were read");
}

#[test]
fn a_scene_whose_auto_dt_exceeds_the_largest_dt_resolves_again_from_its_resolved_form() {
    // Found by the scene fuzzer: 0.5 mm discs got an auto dt of 1.0e5 s, beyond the 1e3 s a
    // scene may give, so scene.resolved.toml (and --resume) was refused.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/auto_dt_capped_scene.toml");
    let resolved = Scene::load(&file).unwrap().resolve(&file).unwrap();
    assert_eq!(resolved.run.dt(), flocdem::scene::MAX_DT);
    let again = Scene::parse(&resolved.to_toml(), &file).unwrap().resolve(&file).unwrap();
    assert_eq!(again.to_toml(), resolved.to_toml());
}

#[test]
fn a_box_from_counts_and_fractions_beyond_the_size_limit_is_refused_not_resolved() {
    // Found by the scene fuzzer: a box of 1.74 m from count and volume_fraction resolved, but its
    // recorded size is beyond the 1 m a scene may give, so the resolved scene was refused.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/box_from_fractions_beyond_1m.toml");
    let e = Scene::load(&file).unwrap().resolve(&file).unwrap_err().to_string();
    assert!(e.contains("domain.size: from count and volume_fraction is") && e.contains("allowed (0, 1] m"), "{e}");
}

#[test]
fn a_sized_box_filled_by_fraction_resolves_again_from_its_resolved_form() {
    // Found on 24 Dec 2026 with a container mesh: a fraction alone in a box of given size
    // rounds to a count, and the resolved scene kept the fraction asked for beside that count,
    // which the two-keys check then refused (183 spheres fill 1.1977e-2 of this box, not 1.2e-2).
    let text = "[[species]]\nradius = 0.5e-6\ndensity = 1080.0\nvolume_fraction = 0.012\n[domain]\nboundary = \"walls\"\nsize = [2e-5, 2e-5, 2e-5]\n[run]\nsteps = 20\n";
    let file = Path::new("sized.toml");
    let resolved = Scene::parse(text, file).unwrap().resolve(file).unwrap();
    assert_eq!(resolved.species[0].count, Some(183));
    let filled = 183.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.125e-18 / 8e-15;
    assert!((resolved.species[0].volume_fraction.unwrap() - filled).abs() < 1e-12 * filled);
    let again = Scene::parse(&resolved.to_toml(), file).unwrap().resolve(file).unwrap();
    assert_eq!(again.to_toml(), resolved.to_toml());
}
