//! Two particles under the scene's surface forces in the engine, no Brownian force, against
//! references computed independently (src/theory/approach.rs: quadrature and Dormand-Prince):
//! approach times overdamped and with inertia, bonds under pull, barrier under push; and a
//! Brownian suspension at the large default step, which must capture without tunnelling.

mod common;

use common::{ConstantForce, scene, world_with};
use flocdem::engine::World;
use flocdem::theory::approach::{LinePair, LineState, integrate_line_pair, overdamped_approach_time};
use flocdem::theory::dlvo::DlvoPair;
use flocdem::theory::pair::PairLaw;
use flocdem::timestep::interaction::{DEFAULT_STEP_FRACTION, pair_time_step};
use flocdem::forces::{ForceContext, ForceModel};
use flocdem::scene::ResolvedScene;
use flocdem::scene::interactions::interaction_time_step;
use flocdem::geom::Vec3;
use std::f64::consts::PI;
use std::path::Path;

const R: f64 = 0.5e-6;
const MU: f64 = 0.89e-3;
const HC: f64 = 4e-9;

/// A walled box with two particles' species, no Brownian force, no gravity, and `extra` TOML
/// (interactions, chemistry, run).
fn pair_scene(extra: &str, viscosity: f64) -> ResolvedScene {
    noisy_pair_scene(extra, viscosity, false)
}

fn noisy_pair_scene(extra: &str, viscosity: f64, brownian: bool) -> ResolvedScene {
    scene(&format!(
        r#"
        [[species]]
        radius = {R:e}
        density = 1050.0
        volume_fraction = 1e-3
        [fluid]
        viscosity = {viscosity:e}
        [brownian]
        enabled = {brownian}
        rotational = false
        [gravity]
        enabled = false
        [domain]
        boundary = "walls"
        size = [2e-5, 2e-5, 2e-5]
        {extra}
        "#
    ))
}

fn with_dt(text: &str, dt: f64) -> String {
    format!("{text}\n[run]\ndt = {dt:e}\nsteps = 10")
}

/// Two particles on the x axis at surface gap `h0`.
fn pair_world(s: &ResolvedScene, h0: f64) -> World {
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let half = R + h0 / 2.0;
    world_with(s, vec![c - Vec3::new(half, 0.0, 0.0), c + Vec3::new(half, 0.0, 0.0)], R)
}

fn gap(w: &World) -> f64 {
    (w.positions()[1] - w.positions()[0]).norm() - 2.0 * R
}

/// Time at which the gap first falls to `h1`, interpolated linearly within the step.
fn arrival_time(w: &mut World, h1: f64, max_steps: usize) -> f64 {
    let mut before = gap(w);
    for _ in 0..max_steps {
        w.step().unwrap();
        let after = gap(w);
        if after <= h1 {
            return w.time() - w.dt() * (h1 - after) / (before - after);
        }
        before = after;
    }
    panic!("gap {} m has not reached {h1} m after {max_steps} steps", gap(w));
}

fn law_of(s: &ResolvedScene) -> DlvoPair {
    s.surface_interactions().unwrap().1.unwrap().pairs[0].law
}

const VDW_JKR: &str = r#"
    [interactions]
    [interactions.vdw]
    hamaker_constant = 1e-20
    [interactions.edl]
    enabled = false
    [interactions.jkr]
    cutoff_gap = 4e-9
"#;

/// The interaction-range step: what `dt = "auto"` with `resolve_interactions = true` picks when
/// it is below the Brownian rule's (checked in tests/surface_forces.rs).
fn resolving_step(s: &ResolvedScene) -> f64 {
    let interactions = s.surface_interactions().unwrap().1.unwrap();
    interaction_time_step(s, &interactions, DEFAULT_STEP_FRACTION, None).unwrap()
}

/// Slope of log(error) against log(dt) over successive halvings.
fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect()
}

/// Overdamped approach from `h0` to `h1` under `text`'s law: (relative error at the resolving
/// step, relative errors at T/25 .. T/200 with T the reference time).
fn overdamped_errors(text: &str, h0: f64, h1: f64) -> (f64, Vec<f64>) {
    let probe = pair_scene(&with_dt(text, 1e-6), MU);
    let law = law_of(&probe);
    let gamma = 6.0 * PI * MU * R;
    let reference = overdamped_approach_time(&|h| law.force(h, R, R), h0, h1, gamma, gamma, &[HC], 1e-12).unwrap();
    let resolving = resolving_step(&probe);
    let measure = |dt: f64| {
        let s = pair_scene(&with_dt(text, dt), MU);
        let mut w = pair_world(&s, h0);
        let t = arrival_time(&mut w, h1, 20_000_000);
        (t - reference) / reference
    };
    let at_resolving = measure(resolving);
    let coarse: Vec<f64> = [25.0, 50.0, 100.0, 200.0].iter().map(|k| measure(reference / k)).collect();
    (at_resolving, coarse)
}

#[test]
fn overdamped_vdw_approach_time_matches_quadrature_with_first_order_convergence() {
    // Inertia (tau_m = 6.5e-8 s) delays the arrival by about tau_m: 3e-4 of the 2e-4 s approach,
    // below every error measured here.
    let (at_resolving, coarse) = overdamped_errors(VDW_JKR, 40e-9, HC);
    eprintln!("vdW approach: error at the resolving step {at_resolving:e}; at T/25..T/200 {coarse:?}");
    assert!(at_resolving.abs() < 0.01, "error at the resolving step {at_resolving:e}");
    let p = orders(&coarse.iter().map(|e| e.abs()).collect::<Vec<_>>());
    for order in &p {
        assert!((order - 1.0).abs() < 0.25, "orders {p:?} from errors {coarse:?}");
    }
}

/// 1 mM, zeta -10 mV, A = 1e-20 J, JKR W = 1e-3 J/m^2 below 4 nm: a 13 kT barrier at 5.7 nm,
/// peak repulsive force 4e-12 N near 10 nm (flocdem dlvo).
const BARRIER: &str = r#"
    [chemistry]
    ionic_strength_mol_per_l = 0.001
    [chemistry.species.species0]
    zeta = -0.010
    [interactions]
    [interactions.vdw]
    hamaker_constant = 1e-20
    [interactions.jkr]
    cutoff_gap = 4e-9
    work_of_adhesion = 1e-3
"#;

#[test]
fn overdamped_approach_inside_a_double_layer_barrier_matches_quadrature() {
    // A 13 kT barrier at 5.7 nm from the double layer (1 mM, -10 mV); the pair starts inside
    // the barrier's gap, where the total force is attractive, and falls to contact (h_c).
    // Viscosity 100 x water: in water the 1 nm fall takes 1e-6 s, only 15 tau_m, and inertia
    // would delay it by 7 %; here tau_m/T = 1e-5, so the overdamped reference applies.
    let text = BARRIER;
    let probe = pair_scene(&with_dt(text, 1e-6), 100.0 * MU);
    let law = law_of(&probe);
    let points = flocdem::theory::dlvo::stationary_points(&law, R, R, 0.2e-9, 100e-9);
    let barrier = points.iter().find(|p| p.1).expect("a barrier").0;
    assert!(barrier > 1.2 * HC, "barrier at {barrier:e} m");
    let h0 = 0.9 * barrier;
    let h1 = HC;
    assert!(law.force(h0, R, R) < 0.0 && law.force(h1, R, R) < 0.0);
    let gamma = 6.0 * PI * 100.0 * MU * R;
    let reference = overdamped_approach_time(&|h| law.force(h, R, R), h0, h1, gamma, gamma, &[HC], 1e-12).unwrap();
    let resolving = resolving_step(&probe);
    let measure = |dt: f64| {
        let s = pair_scene(&with_dt(text, dt), 100.0 * MU);
        let mut w = pair_world(&s, h0);
        let t = arrival_time(&mut w, h1, 20_000_000);
        (t - reference) / reference
    };
    let at_resolving = measure(resolving);
    assert!(
        at_resolving.abs() < 0.01,
        "error at the resolving step {at_resolving:e} (dt {resolving:e}, T {reference:e})"
    );
    let coarse: Vec<f64> = [25.0, 50.0, 100.0, 200.0].iter().map(|k| measure(reference / k).abs()).collect();
    let p = orders(&coarse);
    eprintln!(
        "DL approach: error at the resolving step {at_resolving:e} (dt {resolving:e} s); at T/25..T/200 {coarse:?}, orders {p:?}"
    );
    for order in &p {
        assert!((order - 1.0).abs() < 0.25, "orders {p:?} from errors {coarse:?}");
    }
}

#[test]
fn approach_with_inertia_matches_a_dormand_prince_reference() {
    // Viscosity 1e-5 Pa s: tau_m = 5.8e-6 s, longer than the overdamped approach time (2.4e-6 s)
    // from 40 nm, so inertia shapes the approach. dt = tau_m/1000 resolves it.
    let mu = 1e-5;
    let probe = pair_scene(&with_dt(VDW_JKR, 1e-9), mu);
    let law = law_of(&probe);
    let p = probe.species[0].density * 4.0 / 3.0 * PI * R.powi(3);
    let gamma = 6.0 * PI * mu * R;
    let tau = p / gamma;
    let h0 = 40e-9;
    let pair = LinePair {
        radius_i: R,
        radius_j: R,
        mass_i: p,
        mass_j: p,
        gamma_i: gamma,
        gamma_j: gamma,
        external_i: 0.0,
        external_j: 0.0,
    };
    let start = LineState { t: 0.0, x_i: 0.0, v_i: 0.0, x_j: 2.0 * R + h0, v_j: 0.0 };
    let out = integrate_line_pair(&pair, &|h| law.force(h, R, R), start, 1.0, Some(HC), 1e-10).unwrap();
    assert!(out.reached_stop_gap);
    let reference = out.state.t;
    let mut errors = Vec::new();
    for k in [250.0, 500.0, 1000.0] {
        let s = pair_scene(&with_dt(VDW_JKR, tau / k), mu);
        let mut w = pair_world(&s, h0);
        let t = arrival_time(&mut w, HC, 1_000_000);
        errors.push((t - reference) / reference);
    }
    eprintln!("inertial approach: errors at tau/250, /500, /1000 {errors:?}");
    assert!(errors[2].abs() < 0.01, "errors {errors:?} (reference {reference:e} s, tau {tau:e} s)");
    let p = orders(&errors.iter().map(|e| e.abs()).collect::<Vec<_>>());
    for order in &p {
        assert!((order - 1.0).abs() < 0.3, "orders {p:?} from errors {errors:?}");
    }
}

const BONDED: &str = r#"
    [interactions]
    [interactions.vdw]
    hamaker_constant = 1e-20
    [interactions.edl]
    enabled = false
    [interactions.jkr]
    cutoff_gap = 4e-9
    work_of_adhesion = 1e-3
"#;

/// A separating load `force` (N) on particles 0 and 1 along their line of centres.
struct CentralPull {
    force: f64,
}

impl ForceModel for CentralPull {
    fn name(&self) -> &'static str {
        "central_pull"
    }

    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        let n = (ctx.positions[1] - ctx.positions[0]).normalize();
        forces[0] -= n * self.force;
        forces[1] += n * self.force;
    }
}

/// Gap after `steps` steps of a pair bonded at 1 nm pulled apart by `fraction` x pull-off, and
/// the largest gap seen.
fn pulled_bond(fraction: f64, dt: f64, brownian: bool, steps: usize) -> (f64, f64) {
    let s = noisy_pair_scene(&with_dt(BONDED, dt), MU, brownian);
    let mut w = pair_world(&s, 1e-9);
    let pull_off = 1.5 * PI * (R / 2.0) * 1e-3;
    let f = fraction * pull_off;
    w.add_model(Box::new(CentralPull { force: f }));
    let mut largest: f64 = 0.0;
    for _ in 0..steps {
        if let Err(e) = w.step() {
            // A bond that lets go leaves the full pull to move the pair by far more than a radius
            // in a large step: the engine refuses such an unresolved step. It may only do so
            // for a pull above pull-off (a held bond moves the pair by nothing).
            assert!(e.to_string().contains("lower dt"), "{e}");
            assert!(fraction > 1.0, "refused a bond pulled below pull-off: {e}");
            return (f64::INFINITY, f64::INFINITY);
        }
        largest = largest.max(gap(&w));
    }
    (gap(&w), largest)
}

#[test]
fn bond_holds_a_pull_just_below_jkr_pull_off_and_breaks_just_above() {
    // At the resolving step and at a Brownian-size step (1e-4 s: the free pull would open the
    // gap by 28 um per step).
    for dt in [1e-8, 1e-4] {
        // Held: the gap never opens beyond its start (1 nm); the adhesion closes it to contact,
        // within the 1 % of h_c at which a bond starts to stick (its friction then holds it).
        let (end, largest) = pulled_bond(0.99, dt, false, 2000);
        assert!(largest <= 1e-9 + 1e-12 && end.abs() <= 0.01 * HC, "dt {dt:e}: held at {end:e} m, largest {largest:e} m");
        let (end, _) = pulled_bond(1.01, dt, false, 2000);
        assert!(end > 10.0 * HC, "dt {dt:e}: above pull-off the gap is only {end:e} m");
    }
}

#[test]
fn bond_holds_under_brownian_noise_at_the_large_step() {
    // dt = 1e-4 s with Brownian noise: the noise's rms relative normal load per step, sqrt(2 kT
    // gamma/dt) x sqrt(2)/2 ~ 6e-13 N, is 20 times below the 1 % margin (1.2e-11 N) to pull-off.
    let (end, largest) = pulled_bond(0.99, 1e-4, true, 3000);
    assert!(largest < HC, "bond opened to {largest:e} m (end {end:e} m)");
}

/// The largest repulsive force of `law` beyond the bond zone and its gap.
fn peak_force(law: &DlvoPair, lo: f64, hi: f64) -> (f64, f64) {
    let n = 20000;
    let (mut best, mut at) = (f64::NEG_INFINITY, lo);
    for k in 0..=n {
        let h = lo * (hi / lo).powf(k as f64 / n as f64);
        let f = law.force(h, R, R);
        if f > best {
            (best, at) = (f, h);
        }
    }
    (best, at)
}

#[test]
fn push_below_the_barriers_peak_force_stops_outside_it_and_above_crosses_to_contact() {
    let text = BARRIER;
    let probe = pair_scene(&with_dt(text, 1e-6), MU);
    let law = law_of(&probe);
    let (f_peak, h_peak) = peak_force(&law, HC, 100e-9);
    assert!(f_peak > 0.0 && h_peak > HC, "peak {f_peak:e} N at {h_peak:e} m");
    let gamma = 6.0 * PI * MU * R;
    // The step resolving the approach over the barrier region (f = 0.05 of the local length).
    let dt = (0..=100)
        .map(|k| HC + (30e-9 - HC) * k as f64 / 100.0)
        .filter_map(|h| pair_time_step(&law, h, R, R, gamma, gamma, 298.15, 0.05))
        .fold(f64::INFINITY, f64::min);
    let run = |fraction: f64| {
        let s = pair_scene(&with_dt(text, dt), MU);
        let mut w = pair_world(&s, 30e-9);
        let f = fraction * f_peak;
        w.add_model(Box::new(ConstantForce {
            on: vec![(0, Vec3::new(f, 0.0, 0.0), Vec3::zeros()), (1, Vec3::new(-f, 0.0, 0.0), Vec3::zeros())],
        }));
        for _ in 0..100_000 {
            w.step().unwrap();
            if gap(&w) < HC {
                break;
            }
        }
        (gap(&w), f)
    };
    let (stopped, f_below) = run(0.99);
    // Where it must stop: F(h) = push on the outer side of the peak, by bisection.
    let (mut lo, mut hi) = (h_peak, 100e-9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if law.force(mid, R, R) > f_below { lo = mid } else { hi = mid }
    }
    eprintln!(
        "push: peak {f_peak:e} N at {h_peak:e} m; 0.99 x peak stopped at {stopped:e} m (balance {lo:e} m); dt {dt:e} s"
    );
    assert!(stopped > h_peak, "stopped at {stopped:e} m, inside the peak at {h_peak:e} m");
    assert!((stopped - lo).abs() < 1e-3 * lo, "stopped at {stopped:e} m, force balance at {lo:e} m");
    let (crossed, _) = run(1.01);
    assert!(crossed < HC, "above the peak force the pair is still at {crossed:e} m");
}

#[test]
fn brownian_suspension_at_the_default_step_captures_without_overlap() {
    // The flocculation regime: planar periodic box, 15 % area fraction, the fast-aggregation
    // chemistry of data/scenes (0.1 M, pH 3, W = 1e-3 J/m^2), dt = "auto" (Brownian, ~1e-4 s).
    let s = scene(
        r#"
        [[species]]
        name = "cell"
        radius = 0.5e-6
        density = 1080.0
        count = 150
        volume_fraction = 0.15
        [gravity]
        enabled = false
        [domain]
        planar = true
        boundary = "periodic"
        [chemistry]
        ionic_strength_mol_per_l = 0.1
        pH = 3.0
        [interactions]
        [interactions.vdw]
        hamaker_constant = 1e-20
        [interactions.jkr]
        work_of_adhesion = 1e-3
        [run]
        dt = "auto"
        steps = 3000
        "#,
    );
    let mut w = World::new(&s, Path::new("test.toml")).unwrap();
    assert!(w.dt() > 5e-5, "the default step {:e} s is the Brownian one", w.dt());
    let r_star = R / 2.0;
    let mut worst: f64 = 0.0;
    for step in 0..3000 {
        w.step().unwrap();
        if step % 50 == 49 {
            let p = w.positions();
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let h = w.sim_box().minimum_image(&p[i], &p[j]).norm() - 2.0 * R;
                    worst = worst.max(-h);
                }
            }
        }
        worst = worst.max(w.contacts().iter().map(|c| -c.gap).fold(0.0, f64::max));
    }
    assert!(worst < 0.01 * r_star, "overlap {worst:e} m = {:.2} % of R*", 100.0 * worst / r_star);
    let p = w.positions();
    let mut touching = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if w.sim_box().minimum_image(&p[i], &p[j]).norm() - 2.0 * R < HC {
                touching += 1;
            }
        }
    }
    let coordination = 2.0 * touching as f64 / p.len() as f64;
    assert!(coordination > 0.2, "coordination {coordination}");
    eprintln!(
        "suspension: dt {:e} s, coordination {coordination:.3}, max overlap {:.3} % of R*, capture-limited pair-steps {}",
        w.dt(),
        100.0 * worst / r_star,
        w.capture_limited_pairs()
    );
}

/// Outward loads `force` (N) on particles 0 and 2 of a chain along x.
struct EndPull {
    force: f64,
}

impl ForceModel for EndPull {
    fn name(&self) -> &'static str {
        "end_pull"
    }

    fn accumulate(&mut self, _ctx: &ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        forces[0].x -= self.force;
        forces[2].x += self.force;
    }
}

#[test]
fn bonded_chain_of_three_holds_an_end_pull_below_pull_off_at_the_brownian_step() {
    // Each bond of the chain carries the whole end load: the middle particle's two bonds must be
    // solved together (the sweeps of hold_bonds), at dt = 1e-4 s where a free step opens 28 um.
    let s = pair_scene(&with_dt(BONDED, 1e-4), MU);
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let d = 2.0 * R + 1e-9;
    let mut w = world_with(&s, vec![c - Vec3::new(d, 0.0, 0.0), c, c + Vec3::new(d, 0.0, 0.0)], R);
    let pull_off = 1.5 * PI * (R / 2.0) * 1e-3;
    w.add_model(Box::new(EndPull { force: 0.99 * pull_off }));
    let gaps = |w: &World| {
        let p = w.positions();
        [(p[1] - p[0]).norm() - 2.0 * R, (p[2] - p[1]).norm() - 2.0 * R]
    };
    let mut largest: f64 = 0.0;
    for _ in 0..1000 {
        w.step().unwrap();
        largest = largest.max(gaps(&w)[0]).max(gaps(&w)[1]);
    }
    assert!(largest < HC, "a chain bond opened to {largest:e} m");
}
