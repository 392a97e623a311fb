//! Cost of one pair-law evaluation (force, and force + energy) for each surface-force model.
//! Writes target/bench/pair_laws.csv (model,quantity,ns_per_eval_median,ns_min,ns_max) and
//! prints the medians. Run: cargo bench --bench pair_laws

use std::hint::black_box;
use std::time::Instant;

use flocdem::theory::dlvo::{Attraction, DlvoPair};
use flocdem::theory::edl::DoubleLayer;
use flocdem::theory::jkr::{AdhesiveVdw, WorkOfAdhesion};
use flocdem::theory::pair::PairLaw;
use flocdem::theory::vdw::VanDerWaals;

const N: usize = 2_000_000;
const REPEATS: usize = 9;

/// Median, min and max ns per call of `f` over gaps spread from 0.2 nm to 200 nm (both branches
/// of every piecewise law are exercised).
fn time(f: &dyn Fn(f64) -> f64) -> (f64, f64, f64) {
    let gaps: Vec<f64> = (0..1024).map(|k| 0.2e-9 * 1000f64.powf(k as f64 / 1023.0)).collect();
    let mut samples = Vec::with_capacity(REPEATS);
    for _ in 0..REPEATS {
        let start = Instant::now();
        let mut acc = 0.0;
        for k in 0..N {
            acc += f(black_box(gaps[k & 1023]));
        }
        black_box(acc);
        samples.push(start.elapsed().as_nanos() as f64 / N as f64);
    }
    samples.sort_by(f64::total_cmp);
    (samples[REPEATS / 2], samples[0], samples[REPEATS - 1])
}

fn main() {
    let (ri, rj) = (0.5e-6, 0.3e-6);
    let vdw = VanDerWaals::new(1e-20);
    let edl = DoubleLayer::new(-0.03, -0.025, 1, 1.0 / 3.04e-9, 78.5, 298.15);
    let jkr = AdhesiveVdw::fixed(Some(vdw), 4e-9, WorkOfAdhesion::ContinuousWithVdw);
    let dlvo = DlvoPair { attraction: Some(Attraction::Adhesive(jkr)), double_layer: Some(edl) };
    let models: Vec<(&str, &dyn PairLaw)> = vec![("vdw", &vdw), ("edl", &edl), ("jkr_vdw", &jkr), ("dlvo_total", &dlvo)];
    let mut rows = vec!["model,quantity,ns_per_eval_median,ns_min,ns_max".to_string()];
    for (name, law) in models {
        for (quantity, f) in [
            ("force", Box::new(|h| law.force(h, ri, rj)) as Box<dyn Fn(f64) -> f64>),
            ("force_and_energy", Box::new(|h| law.force(h, ri, rj) + law.energy(h, ri, rj))),
        ] {
            let (median, lo, hi) = time(&*f);
            println!("{name:>11} {quantity:>16}: {median:6.1} ns (min {lo:.1}, max {hi:.1})");
            rows.push(format!("{name},{quantity},{median},{lo},{hi}"));
        }
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&dir).expect("create target/bench");
    let path = dir.join("pair_laws.csv");
    let tmp = dir.join(".pair_laws.csv.partial");
    std::fs::write(&tmp, rows.join("\n") + "\n").expect("write bench CSV");
    std::fs::rename(&tmp, &path).expect("rename bench CSV");
    println!("wrote {}", path.display());
}
