//! The surface-force pair engine in the world: registered only when on, forces equal and
//! opposite, the Verlet list finds every pair a brute-force sum finds, the capture limiter lands
//! an unresolved approach in contact, and the `auto` step takes the interaction range only when
//! the scene asks.

mod common;

use common::{scene, world_with};
use flocdem::theory::langevin::LangevinStep;
use flocdem::theory::particle::ParticleProps;
use flocdem::theory::pair::PairLaw;
use flocdem::forces::surface_forces::EncounterSettings;
use flocdem::forces::{ForceContext, ForceModel, SurfaceForces};
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::geom::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const R: f64 = 0.5e-6;

fn box_scene(interactions: &str, run: &str) -> ResolvedScene {
    scene(&format!(
        r#"
        [[species]]
        radius = {R:e}
        density = 1050.0
        volume_fraction = 0.05
        count = 300
        [gravity]
        enabled = false
        [domain]
        boundary = "periodic"
        [chemistry]
        ionic_strength_mol_per_l = 0.01
        [chemistry.species.species0]
        zeta = -0.02
        {interactions}
        [run]
        {run}
        "#
    ))
}

const DLVO: &str = "[interactions]\n[interactions.jkr]\nwork_of_adhesion = 1e-3";

#[test]
fn surface_forces_are_in_the_loop_only_when_a_model_is_on() {
    let names = |s: &ResolvedScene| {
        let w = world_with(s, vec![Vec3::new(2e-6, 2e-6, 2e-6), Vec3::new(5e-6, 2e-6, 2e-6)], R);
        w.model_names().iter().map(|n| n.to_string()).collect::<Vec<_>>()
    };
    assert!(!names(&box_scene("", "steps = 1")).contains(&"surface_forces".to_string()));
    let off = "[interactions]\n[interactions.vdw]\nenabled = false\n[interactions.edl]\nenabled = false\n[interactions.jkr]\nenabled = false";
    assert!(!names(&box_scene(off, "steps = 1")).contains(&"surface_forces".to_string()));
    assert!(names(&box_scene(DLVO, "steps = 1")).contains(&"surface_forces".to_string()));
}

/// The encounter model off: these engines step without Brownian motion (zero-temperature steps).
fn no_encounters(dt: f64) -> EncounterSettings {
    EncounterSettings { dt, temperature: 298.15, planar: false, brownian: false, model: true }
}

/// The engine for `s` over `positions`, with its particles' properties and Langevin steps at `dt`.
fn engine(s: &ResolvedScene, n: usize, dt: f64) -> (SurfaceForces, Vec<ParticleProps>) {
    let props: Vec<ParticleProps> = (0..n).map(|_| ParticleProps::new(R, 1050.0, &s.medium(), 0)).collect();
    let steps: Vec<LangevinStep> = props.iter().map(|p| LangevinStep::new(p.mass, p.gamma, 0.0, dt)).collect();
    let interactions = s.surface_interactions().unwrap().1.unwrap();
    (SurfaceForces::new(&interactions, 1, &props, &steps, 0.1 * R, no_encounters(dt)).unwrap(), props)
}

/// Random non-overlapping positions in the scene's box, some pairs placed a few nm apart.
fn random_positions(s: &ResolvedScene, n: usize, rng: &mut ChaCha8Rng) -> Vec<Vec3> {
    let b = s.domain.sim_box();
    let l = b.lengths();
    let mut p: Vec<Vec3> = Vec::new();
    while p.len() < n {
        let candidate = if p.len() % 3 == 1 {
            // Next to the previous one: gaps 0.5 .. 30 nm, inside every regime of the law.
            let dir =
                Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5).normalize();
            b.wrap(&(p[p.len() - 1] + dir * (2.0 * R + 0.5e-9 + 30e-9 * rng.random::<f64>())))
        } else {
            b.lo + Vec3::new(rng.random::<f64>() * l.x, rng.random::<f64>() * l.y, rng.random::<f64>() * l.z)
        };
        if p.iter().all(|q| b.minimum_image(q, &candidate).norm() > 2.0 * R) {
            p.push(candidate);
        }
    }
    p
}

fn forces_of(model: &mut SurfaceForces, s: &ResolvedScene, props: &[ParticleProps], positions: &[Vec3], dt: f64) -> Vec<Vec3> {
    let n = positions.len();
    let zeros = vec![Vec3::zeros(); n];
    let b = s.domain.sim_box();
    let ctx = ForceContext {
        positions,
        velocities: &zeros,
        angular_velocities: &zeros,
        props,
        contacts: &[],
        sim_box: &b,
        planar: false,
        dt,
    };
    let mut f = vec![Vec3::zeros(); n];
    let mut t = vec![Vec3::zeros(); n];
    model.accumulate(&ctx, &mut f, &mut t);
    f
}

#[test]
fn surface_forces_conserve_momentum_to_round_off_at_any_step() {
    // dt 1e-4 s puts most close pairs under the limiters; 1e-9 s leaves the law as it is.
    let s = box_scene(DLVO, "steps = 1");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let positions = random_positions(&s, 300, &mut rng);
    for dt in [1e-9, 1e-4] {
        let (mut model, props) = engine(&s, 300, dt);
        let f = forces_of(&mut model, &s, &props, &positions, dt);
        let total: Vec3 = f.iter().sum();
        let scale: f64 = f.iter().map(|x| x.norm()).sum();
        assert!(scale > 0.0);
        assert!(total.norm() < 1e-14 * scale, "dt {dt:e}: net force {:e} N of {scale:e} N", total.norm());
    }
}

#[test]
fn verlet_list_forces_equal_a_brute_force_sum_over_all_pairs_as_particles_move() {
    // At dt = 1e-12 s no limiter acts; bonded pairs (attractive below h_c) carry no explicit force.
    let s = box_scene(DLVO, "steps = 1");
    let dt = 1e-12;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut positions = random_positions(&s, 300, &mut rng);
    let (mut model, props) = engine(&s, 300, dt);
    let interactions = s.surface_interactions().unwrap().1.unwrap();
    let law = interactions.pairs[0].law;
    let cutoff = interactions.pairs[0].cutoff_gap_m.unwrap();
    // The JKR gap of the pair (default zone "continuous": 0.59 nm for W = 1e-3 J/m^2).
    let hc = law.attraction.and_then(|a| a.jkr_cutoff_gap()).unwrap();
    let b = s.domain.sim_box();
    let mut compared = 0;
    for round in 0..30 {
        let f = forces_of(&mut model, &s, &props, &positions, dt);
        let mut reference = vec![Vec3::zeros(); positions.len()];
        for i in 0..positions.len() {
            for j in i + 1..positions.len() {
                let d = b.minimum_image(&positions[i], &positions[j]);
                let h = d.norm() - 2.0 * R;
                let fh = law.force(h, R, R);
                if h > cutoff || (h < hc && fh < 0.0) {
                    continue;
                }
                reference[j] += d / d.norm() * fh;
                reference[i] -= d / d.norm() * fh;
                compared += 1;
            }
        }
        for i in 0..positions.len() {
            let scale = reference[i].norm().max(1e-25);
            assert!(
                (f[i] - reference[i]).norm() < 1e-9 * scale,
                "round {round}, particle {i}: {:?} vs {:?}",
                f[i],
                reference[i]
            );
        }
        // Moves of up to 0.02 R per round: the list (skin 0.1 R) is rebuilt every few rounds.
        // A move that would overlap another particle is not made (the engine never has overlaps
        // beyond a fraction of a percent of R*).
        for i in 0..positions.len() {
            let step =
                Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * (0.04 * R);
            let moved = b.wrap(&(positions[i] + step));
            if (0..positions.len()).all(|j| j == i || b.minimum_image(&positions[j], &moved).norm() > 2.0 * R) {
                positions[i] = moved;
            }
        }
    }
    assert!(compared > 100, "only {compared} interacting pairs");
    assert!(model.rebuilds() > 1 && model.rebuilds() < 30, "{} rebuilds in 30 rounds", model.rebuilds());
}

#[test]
fn unresolved_capture_lands_the_pair_in_contact_and_is_counted() {
    // vdW + JKR, no noise, dt = 1e-4 s: vdW at 20 nm would close the gap by ~1.5 um in one step.
    let s = scene(&format!(
        r#"
        [[species]]
        radius = {R:e}
        density = 1050.0
        volume_fraction = 1e-3
        [brownian]
        enabled = false
        rotational = false
        [gravity]
        enabled = false
        [domain]
        boundary = "walls"
        size = [2e-5, 2e-5, 2e-5]
        [interactions]
        [interactions.edl]
        enabled = false
        [interactions.jkr]
        work_of_adhesion = 1e-3
        [run]
        dt = 1e-4
        steps = 10
        "#
    ));
    // The JKR gap h_c where the pull-off force of W = 1e-3 J/m^2 meets vdW (zone "continuous").
    let hc = s.surface_interactions().unwrap().1.unwrap().pairs[0].jkr_cutoff_gap_m.unwrap();
    assert!((hc - 0.59e-9).abs() < 0.01e-9, "{hc:e}");
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let h0 = 20e-9;
    let mut w = world_with(&s, vec![c - Vec3::new(R + h0 / 2.0, 0.0, 0.0), c + Vec3::new(R + h0 / 2.0, 0.0, 0.0)], R);
    w.step().unwrap();
    let gap = (w.positions()[1] - w.positions()[0]).norm() - 2.0 * R;
    assert!((gap - hc / 2.0).abs() < 1e-12, "landed at {gap:e} m, the limiter aims at h_c/2 = {:e} m", hc / 2.0);
    assert_eq!(w.capture_limited_pairs(), 1);
    for _ in 0..100 {
        w.step().unwrap();
    }
    let gap = (w.positions()[1] - w.positions()[0]).norm() - 2.0 * R;
    assert!(gap < hc && gap > -1e-3 * R, "bonded pair at {gap:e} m");
    assert_eq!(w.capture_limited_pairs(), 1, "a bonded pair is not limited again");
}

#[test]
fn auto_step_resolves_the_interaction_range_only_when_asked_and_says_so() {
    let written = |extra: &str| {
        Scene::parse(
            &format!(
                r#"
                [[species]]
                radius = {R:e}
                density = 1050.0
                volume_fraction = 0.05
                count = 10
                [interactions]
                [interactions.jkr]
                work_of_adhesion = 1e-3
                [run]
                dt = "auto"
                steps = 10
                {extra}
                "#
            ),
            Path::new("t.toml"),
        )
        .unwrap()
    };
    let default = written("");
    let resolving = written("resolve_interactions = true");
    let file = Path::new("t.toml");
    let (a, b) = (default.resolve(file).unwrap(), resolving.resolve(file).unwrap());
    let choice = resolving.run.time_step_choice(&b).unwrap();
    let interaction_dt = choice.interaction_dt.unwrap();
    assert!(interaction_dt < 1e-3 * choice.brownian_dt);
    assert_eq!(a.run.dt(), choice.brownian_dt);
    assert_eq!(b.run.dt(), interaction_dt);
    let text = default.resolved_text(&a, file).unwrap();
    assert!(text.contains("# run.dt = ") && text.contains("rule brownian"), "{text}");
    assert!(resolving.resolved_text(&b, file).unwrap().contains("rule interaction_range"));
    // The resolved scene still loads as a scene and gives the same step.
    let again = Scene::parse(&text, file).unwrap().resolve(file).unwrap();
    assert_eq!(again.run.dt(), a.run.dt());
}

#[test]
fn bonded_chains_and_triangles_stay_at_contact_at_large_brownian_steps() {
    // Rapier's contact solver knows no bonds: left to it, its push-out opened a bonded 3-chain to
    // 100 nm within 5000 steps at dt = auto and broke a dimer at 4e-4 s. Bonds and contact of
    // bonded pairs are now solved together, so the gaps stay at contact at 8x the auto step.
    use flocdem::validation::coagulation::{FAST_CHEMISTRY, suspension_text};
    use flocdem::validation::scenes as validation;
    let c = Vec3::new(5e-6, 5e-6, 5e-6);
    let chain = vec![c, c + Vec3::new(1e-6 + 1e-9, 0.0, 0.0), c + Vec3::new(2e-6 + 2e-9, 0.0, 0.0)];
    let triangle = vec![c, c + Vec3::new(1e-6 + 1e-9, 0.0, 0.0), c + Vec3::new(0.5e-6, 0.866e-6 + 1e-9, 0.0)];
    for (name, positions) in [("chain", chain), ("triangle", triangle)] {
        for dt in ["\"auto\"", "8e-4"] {
            let s = validation::scene(&suspension_text(3, 1e-4, FAST_CHEMISTRY, 0.5, dt, 1)).unwrap();
            let mut w = validation::world_with(&s, positions.clone(), 0.5e-6).unwrap();
            let bonded: Vec<(usize, usize)> = if name == "chain" { vec![(0, 1), (1, 2)] } else { vec![(0, 1), (1, 2), (0, 2)] };
            let mut widest: f64 = 0.0;
            for _ in 0..2000 {
                w.step().unwrap();
                for &(i, j) in &bonded {
                    let d = w.sim_box().minimum_image(&w.positions()[i], &w.positions()[j]).norm();
                    widest = widest.max(d - 1e-6);
                }
            }
            // Start gaps are 0.8-1.3 nm; from the first step on a bond holds its pair within half
            // its gap of contact, and Brownian motion alone would open it by 14-40 nm a step.
            assert!(widest <= 1.0e-9 + 1e-12, "{name} at dt {dt}: a bond opened to {widest:e} m");
        }
    }
}

#[test]
fn bonded_chain_keeps_its_shape_under_friction_and_rolling_resistance_and_bends_without() {
    // A bond's friction and rolling resistance act on its load, the pull-off force (1.2 nN here),
    // some 1e5 times the Brownian force kT/a: a bonded chain must not bend. Without them, the end
    // particle slides and rolls round its neighbour: over 2000 steps of rms 14 nm relative
    // (dt = auto) the bond angle wanders by about sqrt(2000) x 14 nm / 1 um = 0.6 rad.
    use flocdem::validation::coagulation::{FAST_CHEMISTRY, suspension_text};
    use flocdem::validation::scenes as validation;
    let c = Vec3::new(5e-6, 5e-6, 5e-6);
    let chain = vec![c, c + Vec3::new(1e-6 + 1e-9, 0.0, 0.0), c + Vec3::new(2e-6 + 2e-9, 0.0, 0.0)];
    let bend = |w: &flocdem::engine::world::World| {
        let p = w.positions();
        let a = w.sim_box().minimum_image(&p[1], &p[0]);
        let b = w.sim_box().minimum_image(&p[1], &p[2]);
        std::f64::consts::PI - (a.dot(&b) / (a.norm() * b.norm())).clamp(-1.0, 1.0).acos()
    };
    for (friction, largest_allowed, smallest_expected) in [("", 1e-3, 0.0), ("[contact]\nfriction = 0.0\nrolling_friction = 0.0\n", f64::INFINITY, 0.1)] {
        let text = format!("{}\n{friction}", suspension_text(3, 1e-4, FAST_CHEMISTRY, 0.5, "\"auto\"", 1));
        let s = validation::scene(&text).unwrap();
        let mut w = validation::world_with(&s, chain.clone(), 0.5e-6).unwrap();
        // A bond sticks from the step after it forms (in that step it closes to contact).
        w.step().unwrap();
        let formed = bend(&w);
        let mut widest: f64 = 0.0;
        for _ in 0..2000 {
            w.step().unwrap();
            widest = widest.max((bend(&w) - formed).abs());
        }
        assert!(widest <= largest_allowed, "friction {friction:?}: the chain bent by {widest} rad");
        assert!(widest >= smallest_expected, "friction {friction:?}: the chain bent by only {widest} rad");
    }
}
