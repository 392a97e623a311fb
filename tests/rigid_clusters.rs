//! Bonded clusters with friction and rolling resistance move as rigid bodies: a dimer's
//! translational and rotational diffusion against the free-draining closed forms (no
//! hydrodynamic interaction), and its rotation measurably slower than a dimer whose bond only
//! holds the distance (friction and rolling resistance off).

use flocdem::engine::world::World;
use flocdem::geom::Vec3;
use flocdem::validation::coagulation::{FAST_CHEMISTRY, suspension_text};
use flocdem::validation::scenes as validation;
use std::f64::consts::PI;

const A: f64 = 0.5e-6;
const DIMERS: usize = 40;
/// Water at 25 C, the scene's defaults.
const VISCOSITY: f64 = 0.89e-3;
const KT: f64 = 1.380649e-23 * 298.15;

/// Per dimer: time-averaged mean square displacement of its centre and mean axis correlation
/// u(t).u(t + lag), over windows starting every `stride` samples.
struct DimerStatistics {
    msd: Vec<f64>,
    axis_correlation: Vec<f64>,
}

fn run(contact: &str, duration: f64, lag_s: f64) -> (DimerStatistics, f64) {
    let text = format!("{}\n{contact}", suspension_text(2 * DIMERS, 1e-3, FAST_CHEMISTRY, duration, "\"auto\"", 7));
    let s = validation::scene(&text).unwrap();
    // Dimers on a cubic lattice 8.7 um apart, each bonded at contact along a different axis.
    let spacing = s.domain.sim_box().lengths()[0] / 4.0;
    let sites = validation::lattice(DIMERS, spacing, false);
    let axes = [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
    let mut positions = Vec::new();
    for (k, c) in sites.iter().enumerate() {
        let u = axes[k % 3];
        positions.push(c - u * (A + 0.5e-9));
        positions.push(c + u * (A + 0.5e-9));
    }
    let start = positions.clone();
    let mut w = validation::world_with(&s, positions, A).unwrap();
    let dt = w.dt();
    let every = ((0.05 / dt).round() as usize).max(1);
    let lag = ((lag_s / (every as f64 * dt)).round() as usize).max(1);
    let steps = (duration / dt).round() as usize;
    let mut centres: Vec<Vec<Vec3>> = vec![Vec::new(); DIMERS];
    let mut axes_seen: Vec<Vec<Vec3>> = vec![Vec::new(); DIMERS];
    let record = |w: &World, centres: &mut Vec<Vec<Vec3>>, axes_seen: &mut Vec<Vec<Vec3>>| {
        let d = w.displacements();
        for k in 0..DIMERS {
            let (p, q) = (start[2 * k] + d[2 * k], start[2 * k + 1] + d[2 * k + 1]);
            centres[k].push((p + q) * 0.5);
            axes_seen[k].push((q - p).normalize());
        }
    };
    w.step().unwrap(); // the bonds form (close to contact) in the first step
    record(&w, &mut centres, &mut axes_seen);
    for step in 1..steps {
        w.step().unwrap();
        if step % every == 0 {
            record(&w, &mut centres, &mut axes_seen);
        }
    }
    let mut stats = DimerStatistics { msd: Vec::new(), axis_correlation: Vec::new() };
    for k in 0..DIMERS {
        let windows = centres[k].len() - lag;
        stats.msd.push((0..windows).map(|t| (centres[k][t + lag] - centres[k][t]).norm_squared()).sum::<f64>() / windows as f64);
        stats.axis_correlation.push((0..windows).map(|t| axes_seen[k][t + lag].dot(&axes_seen[k][t])).sum::<f64>() / windows as f64);
    }
    (stats, lag as f64 * every as f64 * dt)
}

/// Mean and standard error over the dimers (each one's time average is independent of the others').
fn mean_and_error(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[test]
fn a_bonded_dimer_diffuses_as_one_rigid_body() {
    let (stats, lag) = run("", 4.0, 0.4);
    // Free-draining rigid dimer: translational friction 2 x 6 pi mu a; rotational friction about
    // an axis across it, 2 x 8 pi mu a^3 (the spheres' own) + 2 x 6 pi mu a x a^2 = 28 pi mu a^3.
    let d_t = KT / (2.0 * 6.0 * PI * VISCOSITY * A);
    let d_r = KT / (28.0 * PI * VISCOSITY * A.powi(3));
    let (msd, msd_error) = mean_and_error(&stats.msd);
    let expected_msd = 6.0 * d_t * lag;
    // 4 standard errors of the 40 dimers' time averages (measured from their spread): a
    // chance failure once in 1.6e4 runs; the error must itself be small for the test to mean much.
    assert!(msd_error < 0.08 * expected_msd, "msd standard error {msd_error:e} too large");
    assert!((msd - expected_msd).abs() < 4.0 * msd_error, "centre msd {msd:e} m^2, free-draining rigid dimer {expected_msd:e} (error {msd_error:e})");
    let (c, c_error) = mean_and_error(&stats.axis_correlation);
    let expected_c = (-2.0 * d_r * lag).exp();
    eprintln!("rigid dimer at {lag:.3} s: msd {msd:.4e} +- {msd_error:.1e} (closed form {expected_msd:.4e}); axis correlation {c:.4} +- {c_error:.4} ({expected_c:.4})");
    assert!(c_error < 0.2 * (1.0 - expected_c), "axis correlation standard error {c_error} too large");
    assert!((c - expected_c).abs() < 4.0 * c_error, "axis correlation {c} at {lag} s, rigid dimer {expected_c} (error {c_error})");
}

#[test]
fn without_friction_and_rolling_resistance_a_dimer_turns_faster_than_a_rigid_one() {
    // The bond then holds only the distance: the axis turns by the spheres' translation alone,
    // rotational friction 2 x 6 pi mu a x a^2 = 12 pi mu a^3, 2.3 times faster than rigid.
    let (stats, lag) = run("[contact]\nfriction = 0.0\nrolling_friction = 0.0\n", 2.0, 0.2);
    let d_r = KT / (12.0 * PI * VISCOSITY * A.powi(3));
    let (c, c_error) = mean_and_error(&stats.axis_correlation);
    let expected_c = (-2.0 * d_r * lag).exp();
    let rigid_c = (-2.0 * KT / (28.0 * PI * VISCOSITY * A.powi(3)) * lag).exp();
    eprintln!("hinged dimer at {lag:.3} s: axis correlation {c:.4} +- {c_error:.4} (closed form {expected_c:.4}, rigid {rigid_c:.4})");
    assert!((c - expected_c).abs() < 4.0 * c_error, "axis correlation {c} at {lag} s, hinged dimer {expected_c} (error {c_error})");
    assert!((c - rigid_c).abs() > 8.0 * c_error, "axis correlation {c} not told from a rigid dimer's {rigid_c}");
}

#[test]
fn weak_bonds_that_yield_next_to_held_ones_do_not_throw_particles_at_twice_the_auto_step() {
    // The example scene with its JKR zone as it was then (zone "fixed": 4 nm, W from
    // continuity: 26 pN bonds, rolling caps 6e-19 N m, which the van der Waals pull of a
    // neighbour exceeds) at seed 2 and 2x auto: when clusters were welded whatever their bonds'
    // loads, a yielding bond beside held (unbounded) ones left a stalled solve with 0.3 um
    // corrections, and at step 9364 two particles overlapped by 74 % of R*. Now such a cluster
    // is left to the capped sweeps. (The example's default zone, "continuous", gives 450x
    // stronger bonds, which do not yield like this.)
    use flocdem::scene::{Scene, TimeStep};
    use flocdem::scene::interactions::JkrSection;
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/flocculation.toml");
    let mut s = Scene::load(&file).unwrap();
    // The example as it was then: 500 cells at 25 %, rolling resistance 0.1 (issue 16 made its
    // bonds roll freely, 300 cells at 35 %).
    s.species[0].count = Some(500);
    s.species[0].volume_fraction = Some(0.25);
    s.contact.rolling_friction = Some(0.1);
    let interactions = s.interactions.as_mut().expect("the example has [interactions]");
    assert!(interactions.jkr.is_none(), "the example's JKR is at its defaults");
    interactions.jkr = Some(JkrSection { zone: Some("fixed".into()), ..Default::default() });
    s.run.seed = Some(2);
    let auto = s.clone().resolve(&file).unwrap().run.dt();
    s.run.dt = Some(TimeStep::Value(2.0 * auto));
    s.run.output_interval = None;
    let s = s.resolve(&file).unwrap();
    let mut w = World::new(&s, &file).unwrap();
    let mut deepest: f64 = 0.0;
    for _ in 0..9400 {
        w.step().unwrap();
        deepest = deepest.max(w.contacts().iter().map(|c| -c.gap).fold(0.0, f64::max));
    }
    // R* = 0.25 um: 1 % of it.
    assert!(deepest < 2.5e-9, "deepest overlap {deepest:e} m");
}
