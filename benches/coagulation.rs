//! Coagulation rate against run time (issue 7: many-body rates, run time against error, time
//! to solution). Each case runs a 3D periodic suspension of 0.5 um spheres (Hamaker 1e-20 J,
//! JKR bonds) and compares its monomer-monomer captures with the two-body rate from the
//! scene's own DLVO profile (`flocdem::validation::coagulation`): the ratio measured/predicted,
//! its Poisson standard error, the wall time.
//!
//! Default set (about 40 min on one quiet core):
//! - fast (no barrier, W = 0.91), 4000 spheres at 1 %, 2 s, dt from auto/2 to 8x auto;
//! - slow (5.5 kT barrier, W = 11.9), 4000 spheres at 2 %, 4 s, dt = auto and auto/2;
//! - time to solution: the fast case to 8.5 s (`data/scenes/time_to_solution.toml`) at auto
//!   and at the scene's own step, 6.25x auto.
//!
//! `FLOCDEM_COAG=kind,n,phi,duration_s,dt[,seed]` runs one case instead (kind: fast or slow;
//! dt: "auto" or seconds). Writes `target/bench/coagulation.csv` and
//! `target/bench/coagulation.{png,svg}` (|ratio - 1| against wall time, with the standard error).

use std::io::Write;
use std::path::Path;

use flocdem::plots::figure::{Axis, Figure, Series};
use flocdem::validation::coagulation::{CoagulationMeasurement, FAST_CHEMISTRY, SLOW_CHEMISTRY, measure, suspension_text};
use flocdem::validation::scenes::scene;

struct Case {
    label: &'static str,
    slow: bool,
    n: usize,
    phi: f64,
    duration: f64,
    dt: String,
    seed: u64,
}

const AUTO: &str = "\"auto\"";
/// The fast case's automatic step (rms Brownian step 2 % of the radius), s.
const FAST_AUTO_DT: f64 = 1.0188565505981412e-4;

fn default_cases() -> Vec<Case> {
    let fast = |dt: String| Case { label: "fast_2s", slow: false, n: 4000, phi: 0.01, duration: 2.0, dt, seed: 3 };
    let mut cases: Vec<Case> = [8.0, 4.0, 2.0].iter().map(|f| fast(format!("{:e}", f * FAST_AUTO_DT))).collect();
    cases.push(fast(AUTO.into()));
    cases.push(fast(format!("{:e}", 0.5 * FAST_AUTO_DT)));
    let slow = |dt: String| Case { label: "slow_4s", slow: true, n: 4000, phi: 0.02, duration: 4.0, dt, seed: 3 };
    cases.push(slow(AUTO.into()));
    cases.push(slow(format!("{:e}", 0.5 * FAST_AUTO_DT)));
    let tts = |dt: String| Case { label: "time_to_solution", slow: false, n: 4000, phi: 0.01, duration: 8.5, dt, seed: 1 };
    cases.push(tts(AUTO.into()));
    // The shipped scene's own step (its displacement_fraction 0.05: 6.25x the 2 % of auto).
    cases.push(tts(format!("{:e}", 6.25 * FAST_AUTO_DT)));
    cases
}

fn main() {
    let cases: Vec<Case> = match std::env::var("FLOCDEM_COAG") {
        Ok(spec) => {
            let f: Vec<&str> = spec.split(',').collect();
            vec![Case {
                label: "custom",
                slow: f[0] == "slow",
                n: f[1].parse().unwrap(),
                phi: f[2].parse().unwrap(),
                duration: f[3].parse().unwrap(),
                dt: f[4].to_string(),
                seed: f.get(5).map_or(1, |s| s.parse().unwrap()),
            }]
        }
        Err(_) => default_cases(),
    };
    let dir = Path::new("target/bench");
    std::fs::create_dir_all(dir).unwrap();
    let mut out = std::fs::File::create(dir.join("coagulation.csv")).unwrap();
    let header = "case,n,phi,t_end_s,dt_s,steps,wall_s,us_per_particle_step,captures,expected,ratio,rel_std_error,ambiguous,breakups,monomers_start,monomers_end,stability_ratio,capture_limited_pairs";
    writeln!(out, "{header}").unwrap();
    println!("{header}");
    let mut done: Vec<(&'static str, CoagulationMeasurement)> = Vec::new();
    for c in cases {
        let chemistry = if c.slow { SLOW_CHEMISTRY } else { FAST_CHEMISTRY };
        let s = scene(&suspension_text(c.n, c.phi, chemistry, c.duration, &c.dt, c.seed)).unwrap();
        let m = measure(&s, 0.02, |_| {}).unwrap();
        let row = format!(
            "{},{},{},{},{:e},{},{:.2},{:.3},{},{:.2},{:.4},{:.4},{},{},{},{},{:.4},{}",
            c.label,
            m.n_particles,
            c.phi,
            m.t_end_s,
            m.dt_s,
            m.steps,
            m.wall_s,
            1e6 * m.wall_s / (m.steps as f64 * m.n_particles as f64),
            m.captures,
            m.expected,
            m.ratio(),
            m.relative_std_error(),
            m.ambiguous,
            m.breakups,
            m.monomers_start,
            m.monomers_end,
            m.stability_ratio,
            m.capture_limited_pairs
        );
        println!("{row}");
        writeln!(out, "{row}").unwrap();
        out.flush().unwrap();
        done.push((c.label, m));
    }
    let mut fig = Figure::new(
        "Coagulation rate: |captures / two-body prediction - 1| against run time",
        Axis::log("wall time of the run, s"),
        Axis::log("|relative error| of the monomer capture rate"),
    );
    let mut labels: Vec<&str> = done.iter().map(|d| d.0).collect();
    labels.dedup();
    for label in labels {
        let sel: Vec<&CoagulationMeasurement> = done.iter().filter(|d| d.0 == label).map(|d| &d.1).collect();
        let x: Vec<f64> = sel.iter().map(|m| m.wall_s).collect();
        let y: Vec<f64> = sel.iter().map(|m| (m.ratio() - 1.0).abs().max(1e-4)).collect();
        let se: Vec<f64> = sel.iter().map(|m| m.relative_std_error()).collect();
        fig = fig.with(Series::points(label, &x, &y)).with(Series::line(format!("{label}: standard error"), &x, &se));
    }
    let files = fig.write(dir, "coagulation").unwrap();
    println!("wrote {}", files.png.display());
}
