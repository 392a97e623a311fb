//! The explicit spring-dashpot contact (`[contact] model = "spring_dashpot"`): restitution and
//! contact time against the linear closed forms (physics.md), across a periodic face too, the
//! steady overlap F/k_n of a pressed pair, Coulomb sliding, the step rule, the keys' rules.

mod common;

use common::{ConstantForce, world_with};
use flocdem::scene::{ResolvedScene, Scene};
use flocdem::geom::Vec3;
use std::f64::consts::PI;
use std::path::Path;

const R: f64 = 0.5e-6;
const DENSITY: f64 = 1050.0;
/// Normal stiffness of the tests, N/m: undamped contact time pi sqrt(m*/k) = 5.2e-7 s for R.
const K: f64 = 1e-2;

fn mass() -> f64 {
    DENSITY * 4.0 / 3.0 * PI * R.powi(3)
}

fn parse(text: &str) -> Result<ResolvedScene, String> {
    let file = Path::new("test.toml");
    Scene::parse(text, file).and_then(|s| s.resolve(file)).map_err(|e| e.to_string())
}

/// A two-particle scene, Brownian motion and gravity off, `extra` appended.
fn pair_scene(planar: bool, boundary: &str, extra: &str) -> ResolvedScene {
    let size = if planar { "[2e-5, 2e-5]" } else { "[2e-5, 2e-5, 2e-5]" };
    parse(&format!(
        r#"
        [[species]]
        radius = {R:e}
        density = {DENSITY}
        volume_fraction = 1e-3
        [brownian]
        enabled = false
        rotational = false
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        boundary = "{boundary}"
        size = {size}
        {extra}
        "#
    ))
    .unwrap()
}

/// Restitution and contact time (s) of a head-on impact at relative speed 2e-3 m/s, starting at
/// gap `gap` with particle 0 at `a` moving along +x and particle 1 at `b`; the overlap is read
/// from the minimum image, so the pair may meet across a periodic face.
fn impact(scene: &ResolvedScene, a: Vec3, b: Vec3) -> (f64, f64) {
    let mut world = world_with(scene, vec![a, b], R);
    let v0 = 1e-3;
    world.set_velocity(0, Vec3::new(v0, 0.0, 0.0));
    world.set_velocity(1, Vec3::new(-v0, 0.0, 0.0));
    let dt = world.dt();
    let overlap = |w: &flocdem::engine::World| {
        let p = w.positions();
        2.0 * R - w.sim_box().minimum_image(&p[0], &p[1]).norm()
    };
    let relative = |w: &flocdem::engine::World| w.velocities()[1].x - w.velocities()[0].x;
    let (mut t_in, mut t_out, mut before) = (None, None, f64::NAN);
    let mut last = overlap(&world);
    for step in 0..20_000 {
        let v = relative(&world);
        world.step().unwrap();
        let now = overlap(&world);
        // Entry and exit times from the overlap linear between the ends of a step.
        if last <= 0.0 && now > 0.0 && t_in.is_none() {
            t_in = Some(dt * (step as f64 + -last / (now - last)));
            before = v;
        }
        if last > 0.0 && now <= 0.0 && t_in.is_some() {
            t_out = Some(dt * (step as f64 + last / (last - now)));
        }
        last = now;
        // Two steps after the exit nothing acts but the drag of the vacuum-like fluid.
        if let (Some(t_in), Some(t_out)) = (t_in, t_out)
            && now < -2.0 * v0 * dt {
            return (-relative(&world) / before, t_out - t_in);
        }
    }
    panic!("no complete impact within 20000 steps (entry {t_in:?}, exit {t_out:?})");
}

/// Closed forms for two equal spheres: (e, t_c) = (exp(-pi z/sqrt(1-z^2)), pi/(omega_0 sqrt(1-z^2))),
/// z from the restitution set, omega_0 = sqrt(k/m*), m* = m/2.
fn closed_form(e: f64) -> f64 {
    let l = e.ln();
    let zeta = -l / (PI * PI + l * l).sqrt();
    let omega_0 = (K / (mass() / 2.0)).sqrt();
    PI / (omega_0 * (1.0 - zeta * zeta).sqrt())
}

/// Viscosity 1e-9 Pa s: m/gamma = 0.058 s, so drag changes the speed by 1e-4 over the few
/// microseconds of approach and impact: the impact is that of the closed forms (vacuum).
fn vacuum_pair(e: f64, planar: bool, boundary: &str) -> ResolvedScene {
    pair_scene(
        planar,
        boundary,
        &format!("[fluid]\nviscosity = 1e-9\n[contact]\nmodel = \"spring_dashpot\"\nstiffness = {K:e}\nrestitution = {e}\nrolling_friction = 0.0\n[run]\nsteps = 1000"),
    )
}

#[test]
fn head_on_impact_restitution_and_contact_time_match_the_linear_closed_forms() {
    // The auto step is 1/50 of the undamped contact time: the second-order update is measured
    // within 0.4 % of e and 0.1 % of t_c there (forces/spring_dashpot.rs); 2 % is the issue's bound.
    for planar in [true, false] {
        for e in [0.3, 0.6, 0.9] {
            let s = vacuum_pair(e, planar, "walls");
            let c = Vec3::new(1e-5, 1e-5, if planar { 0.0 } else { 1e-5 });
            let gap = 2e-9;
            let (measured_e, t_c) = impact(&s, c - Vec3::new(R + gap / 2.0, 0.0, 0.0), c + Vec3::new(R + gap / 2.0, 0.0, 0.0));
            let reference = closed_form(e);
            assert!((measured_e / e - 1.0).abs() < 0.02, "planar {planar}, e {e}: measured {measured_e}");
            assert!((t_c / reference - 1.0).abs() < 0.02, "planar {planar}, e {e}: t_c {t_c:e} s vs {reference:e} s");
        }
    }
}

#[test]
fn an_impact_across_a_periodic_face_matches_the_one_inside_the_box() {
    // Particle 0 just inside x = 0, particle 1 just inside x = L: they meet through the face.
    let e = 0.6;
    let s = vacuum_pair(e, false, "periodic");
    let l = s.domain.sim_box().lengths().x;
    let gap = 2e-9;
    let (y, z) = (1e-5, 1e-5);
    let a = Vec3::new(l - R - gap / 4.0, y, z);
    let b = Vec3::new(R + gap / 4.0, y, z);
    // Particle 0 moves along +x towards the face at L, particle 1 along -x towards the face at 0.
    // The spring takes the pair by the minimum image: no ghost body stands in for either.
    assert_eq!(world_with(&s, vec![a, b], R).ghost_count(), 0);
    let (measured_e, t_c) = impact(&s, a, b);
    assert!((measured_e / e - 1.0).abs() < 0.02, "measured {measured_e}");
    assert!((t_c / closed_form(e) - 1.0).abs() < 0.02, "t_c {t_c:e} s vs {:e} s", closed_form(e));
}

#[test]
fn a_pair_pressed_by_a_constant_force_holds_the_overlap_f_over_k() {
    // Water, overdamped: the pair relaxes at k (2/gamma) = 2.4e6 /s; 3000 steps of 1e-8 s are 70
    // relaxation times. The predictor reads the load, so the steady overlap is F/k to round-off.
    let s = pair_scene(false, "walls", &format!("[contact]\nmodel = \"spring_dashpot\"\nstiffness = {K:e}\n[run]\nsteps = 3000"));
    let c = Vec3::new(1e-5, 1e-5, 1e-5);
    let mut world = world_with(&s, vec![c - Vec3::new(R, 0.0, 0.0), c + Vec3::new(R, 0.0, 0.0)], R);
    let f = 0.01 * R / 2.0 * K; // overlap 1 % of R*
    world.add_model(Box::new(ConstantForce {
        on: vec![(0, Vec3::new(f, 0.0, 0.0), Vec3::zeros()), (1, Vec3::new(-f, 0.0, 0.0), Vec3::zeros())],
    }));
    for _ in 0..3000 {
        world.step().unwrap();
    }
    let overlap = 2.0 * R - (world.positions()[1] - world.positions()[0]).norm();
    assert!((overlap / (f / K) - 1.0).abs() < 0.02, "overlap {overlap:e} m vs F/k {:e} m", f / K);
    let contact = world.contacts().first().expect("the pressed pair touches");
    assert!((contact.normal_force / f - 1.0).abs() < 0.02, "normal force {:e} N vs load {f:e} N", contact.normal_force);
}

/// Presses particles 0 and 1 together with `f_n` along their line of centres and pulls them
/// apart with `f_t` along its perpendicular in the plane, in the frame of the current positions.
struct PressAndPull {
    f_n: f64,
    f_t: f64,
}

impl flocdem::forces::ForceModel for PressAndPull {
    fn name(&self) -> &'static str {
        "press_and_pull"
    }

    fn accumulate(&mut self, ctx: &flocdem::forces::ForceContext, forces: &mut [Vec3], _torques: &mut [Vec3]) {
        let n = (ctx.positions[1] - ctx.positions[0]).normalize();
        let t = Vec3::z().cross(&n);
        let on_1 = -n * self.f_n + t * self.f_t;
        forces[1] += on_1;
        forces[0] -= on_1;
    }
}

/// Friction (N) on a planar pair pressed together by `f_n` and pulled along the tangent by `f_t`,
/// from the overdamped balance on particle 1 after the transients: f_t - friction = gamma u/2,
/// u the centres' relative tangential speed, measured from the turn of their line (rolling
/// resistance off).
fn friction_on_a_pulled_pair(mu: f64, f_n: f64, f_t: f64) -> f64 {
    let s = pair_scene(
        true,
        "walls",
        &format!("[contact]\nmodel = \"spring_dashpot\"\nstiffness = {K:e}\nfriction = {mu}\nrolling_friction = 0.0\n[run]\nsteps = 3000"),
    );
    let c = Vec3::new(1e-5, 1e-5, 0.0);
    let mut world = world_with(&s, vec![c - Vec3::new(0.0, R, 0.0), c + Vec3::new(0.0, R, 0.0)], R);
    world.add_model(Box::new(PressAndPull { f_n, f_t }));
    let angle = |w: &flocdem::engine::World| {
        let d = w.positions()[1] - w.positions()[0];
        (d.y.atan2(d.x), d.norm())
    };
    // Slowest transient: the tangential spring, k_t (2/gamma) = 6.8e5 /s, 150 steps.
    for _ in 0..1500 {
        world.step().unwrap();
    }
    let (start, _) = angle(&world);
    let steps = 500;
    for _ in 0..steps {
        world.step().unwrap();
    }
    let (end, distance) = angle(&world);
    // Pulled along z x n, the line turns anticlockwise: u = d dphi/dt (no wrap over 500 steps).
    let u = (end - start) * distance / (steps as f64 * world.dt());
    let gamma = 6.0 * PI * 0.89e-3 * R;
    f_t - gamma * u / 2.0
}

#[test]
fn a_sliding_contact_resists_with_mu_times_the_normal_force() {
    // The friction torques spin both spheres the same way, which moves their contact points
    // against each other (rolling): with free rotation the contact slips only when
    // f_t > mu f_n (1 + gamma r^2/gamma_rot) = 1.75 mu f_n (see the next test). At 3 mu f_n it slides.
    let (mu, f_n) = (0.3, 0.01 * R / 2.0 * K);
    let friction = friction_on_a_pulled_pair(mu, f_n, 3.0 * mu * f_n);
    assert!((friction / (mu * f_n) - 1.0).abs() < 0.02, "friction {friction:e} N vs mu F_n {:e} N", mu * f_n);
}

#[test]
fn below_the_coulomb_limit_the_contact_points_stick_and_the_pair_rolls() {
    // No slip at the contact: the centres' relative speed 2 (f_t - F)/gamma equals the contact
    // points' speed from the spin w = r F/gamma_rot of each sphere, 2 r^2 F/gamma_rot, so
    // F = f_t/(1 + gamma r^2/gamma_rot) = (4/7) f_t (gamma = 6 pi mu r, gamma_rot = 8 pi mu r^3),
    // below mu f_n for f_t = 1.5 mu f_n: the tangential spring holds it.
    let (mu, f_n) = (0.3, 0.01 * R / 2.0 * K);
    let f_t = 1.5 * mu * f_n;
    let friction = friction_on_a_pulled_pair(mu, f_n, f_t);
    let expected = f_t / (1.0 + 6.0 / 8.0);
    assert!((friction / expected - 1.0).abs() < 0.02, "friction {friction:e} N vs (4/7) f_t {expected:e} N");
}

#[test]
fn the_auto_step_is_a_fiftieth_of_the_contact_time_and_a_longer_given_step_is_refused() {
    let s = vacuum_pair(0.6, true, "walls");
    let t_c0 = PI * (mass() / 2.0 / K).sqrt();
    assert!((s.run.dt() / (t_c0 / 50.0) - 1.0).abs() < 1e-12, "auto dt {:e} vs t_c0/50 {:e}", s.run.dt(), t_c0 / 50.0);
    let text = format!(
        "[[species]]\nradius = {R:e}\ndensity = {DENSITY}\ncount = 2\nvolume_fraction = 1e-3\n[contact]\nmodel = \"spring_dashpot\"\nstiffness = {K:e}\n[run]\ndt = {:e}\nsteps = 10\n",
        t_c0 / 10.0
    );
    let err = parse(&text).unwrap_err();
    assert!(err.contains("run.dt") && err.contains("allowed at most") && !err.contains('\n'), "{err}");
    let ok = text.replace(&format!("dt = {:e}", t_c0 / 10.0), &format!("dt = {:e}", t_c0 / 25.0));
    parse(&ok).unwrap();
}

#[test]
fn youngs_modulus_gives_the_hertz_secant_stiffness_at_one_percent_of_r_star() {
    // E = 1 MPa, nu = 0.5: E* = E/(2 (1 - nu^2)); k = (4/3) E* sqrt(R*) (0.01 R*)^(3/2) / (0.01 R*).
    let (e, nu) = (1e6, 0.5);
    let s = parse(&format!(
        "[[species]]\nradius = {R:e}\ndensity = {DENSITY}\ncount = 2\nvolume_fraction = 1e-3\n[contact]\nmodel = \"spring_dashpot\"\nyoungs_modulus = {e:e}\n[run]\nsteps = 10\n"
    ))
    .unwrap();
    let r_star = R / 2.0;
    let e_star = e / (2.0 * (1.0 - nu * nu));
    let d = 0.01 * r_star;
    let k = 4.0 / 3.0 * e_star * r_star.sqrt() * d.powf(1.5) / d;
    assert_eq!(s.contact.poisson_ratio, Some(nu));
    let got = s.contact.normal_stiffness().unwrap().of_pair(r_star);
    assert!((got / k - 1.0).abs() < 1e-12, "{got:e} vs {k:e}");
    let t_c0 = PI * (mass() / 2.0 / k).sqrt();
    assert!((s.run.dt() / (t_c0 / 50.0) - 1.0).abs() < 1e-12);
}

#[test]
fn keys_of_one_contact_model_are_refused_under_the_other() {
    let base = format!("[[species]]\nradius = {R:e}\ndensity = {DENSITY}\ncount = 2\nvolume_fraction = 1e-3\n[run]\nsteps = 10\n[contact]\n");
    let cases = [
        ("stiffness = 1e-2\n", "contact.stiffness"),
        ("youngs_modulus = 1e6\n", "contact.youngs_modulus"),
        ("model = \"spring_dashpot\"\nstiffness = 1e-2\nnatural_period_steps = 2\n", "contact.natural_period_steps"),
        ("model = \"spring_dashpot\"\nstiffness = 1e-2\ndamping_ratio = 0.5\n", "contact.damping_ratio"),
        ("model = \"spring_dashpot\"\n", "contact.stiffness"),
        ("model = \"spring_dashpot\"\nstiffness = 1e-2\nyoungs_modulus = 1e6\n", "contact.youngs_modulus"),
        ("model = \"spring_dashpot\"\nstiffness = 1e-2\npoisson_ratio = 0.3\n", "contact.poisson_ratio"),
        ("model = \"spring_dashpot\"\nstiffness = -1.0\n", "contact.stiffness"),
        ("model = \"spring_dashpot\"\nyoungs_modulus = 1e6\npoisson_ratio = 0.7\n", "contact.poisson_ratio"),
        ("model = \"springs\"\n", "spring_dashpot"),
    ];
    for (keys, named) in cases {
        let err = parse(&(base.clone() + keys)).unwrap_err();
        assert!(err.contains(named) && !err.contains('\n'), "`{keys}`: {err}");
    }
}

#[test]
fn a_resolved_spring_dashpot_scene_resolves_to_itself() {
    for keys in ["stiffness = 1e-2\nrestitution = 0.5", "youngs_modulus = 2e6\npoisson_ratio = 0.4"] {
        let text = format!(
            "[[species]]\nradius = {R:e}\ndensity = {DENSITY}\ncount = 2\nvolume_fraction = 1e-3\n[run]\nduration = 1e-6\n[contact]\nmodel = \"spring_dashpot\"\n{keys}\n"
        );
        let once = parse(&text).unwrap();
        let twice = parse(&once.to_toml()).unwrap();
        assert_eq!(once, twice, "{keys}");
        assert!(once.contact.natural_period_steps.is_none() && once.contact.damping_ratio.is_none());
    }
}

#[test]
fn a_restored_spring_dashpot_world_steps_exactly_as_the_original() {
    // A touching row of 6 discs, Brownian on: the springs and their tangential history act. A
    // checkpoint carries the history; the neighbour list is sorted, so a rebuild does not reorder sums.
    let s = parse(&format!(
        "[[species]]\nradius = {R:e}\ndensity = {DENSITY}\nvolume_fraction = 1e-3\n[domain]\nplanar = true\nsize = [2e-5, 2e-5]\n[contact]\nmodel = \"spring_dashpot\"\nstiffness = {K:e}\nrestitution = 0.5\n[run]\nsteps = 100\nseed = 3\n"
    ))
    .unwrap();
    let positions: Vec<Vec3> = (0..6).map(|k| Vec3::new(5e-6 + k as f64 * (2.0 * R - 2e-9), 1e-5, 0.0)).collect();
    let file = Path::new("test.toml");
    let mut original = world_with(&s, positions, R);
    for _ in 0..10 {
        original.step().unwrap();
    }
    let state = original.capture();
    let springs = state
        .pair_histories
        .iter()
        .find(|h| h.name == flocdem::forces::spring_dashpot::TANGENTIAL_HISTORY)
        .expect("the spring-dashpot declares its tangential springs");
    assert!(
        !springs.records.is_empty() && springs.records.iter().all(|(_, _, xi)| Vec3::new(xi[0], xi[1], xi[2]).norm() > 0.0),
        "no stretched tangential spring in the touching row"
    );
    original.rebuild_physics();
    let mut restored = flocdem::engine::World::restore(&s, &state, file).unwrap();
    for _ in 0..20 {
        original.step().unwrap();
        restored.step().unwrap();
    }
    assert_eq!(original.capture(), restored.capture());
    let c = flocdem::engine::Checkpoint { scene_toml: s.to_toml(), snapshots: 0, run_state: "{}".into(), world: original.capture() };
    assert_eq!(flocdem::engine::Checkpoint::decode(&c.encode(), file).unwrap(), c);
}

#[test]
fn rolling_resistance_holds_a_rolling_torque_below_its_limit_on_spring_contacts() {
    // Opposite torques on a pressed pair roll the spheres over each other (their contact points
    // move alike, so the tangential spring does not resist): only rolling resistance can, up to
    // mu_r R* F_n. At half that limit the relative spin stops; without it, it runs at 2 T/gamma_rot.
    let spin = |mu_r: f64| {
        let s = pair_scene(
            true,
            "walls",
            &format!("[contact]\nmodel = \"spring_dashpot\"\nstiffness = {K:e}\nrolling_friction = {mu_r}\n[run]\nsteps = 3000"),
        );
        let c = Vec3::new(1e-5, 1e-5, 0.0);
        let mut world = world_with(&s, vec![c - Vec3::new(R, 0.0, 0.0), c + Vec3::new(R, 0.0, 0.0)], R);
        let f_n = 0.01 * R / 2.0 * K;
        let torque = 0.5 * 0.1 * (R / 2.0) * f_n;
        world.add_model(Box::new(ConstantForce {
            on: vec![(0, Vec3::new(f_n, 0.0, 0.0), Vec3::new(0.0, 0.0, torque)), (1, Vec3::new(-f_n, 0.0, 0.0), Vec3::new(0.0, 0.0, -torque))],
        }));
        for _ in 0..1000 {
            world.step().unwrap();
        }
        let w = world.angular_velocities();
        (w[0].z - w[1].z, 2.0 * torque / (8.0 * PI * 0.89e-3 * R.powi(3)))
    };
    let (free, expected) = spin(0.0);
    assert!((free / expected - 1.0).abs() < 0.02, "free relative spin {free:e} vs 2 T/gamma_rot {expected:e}");
    let (held, _) = spin(0.1);
    assert!(held.abs() < 1e-3 * expected, "held relative spin {held:e} vs free {expected:e}");
}

#[test]
fn in_water_an_impact_follows_the_closed_forms_with_the_fluid_drag_added_to_the_dashpot() {
    // Water drags each sphere by gamma v, so the overlap obeys m* d'' = -k d - (eta + gamma/2) d'
    // (m* = m/2): the same linear oscillator with zeta' = (eta + gamma/2)/(2 sqrt(m* k)). With k = 1
    // N/m and e = 0.9, zeta' = 0.16 (the fluid's share 0.13): the exact Langevin step carries the
    // drag and the spring's predictor must use it. Velocities are read at the crossings
    // (interpolated within the step), since drag keeps acting outside the contact.
    let (k, e) = (1.0, 0.9);
    let s = pair_scene(
        true,
        "walls",
        &format!("[contact]\nmodel = \"spring_dashpot\"\nstiffness = {k:e}\nrestitution = {e}\nrolling_friction = 0.0\n[run]\nsteps = 1000"),
    );
    let c = Vec3::new(1e-5, 1e-5, 0.0);
    let v0 = 1e-3;
    let dt = s.run.dt();
    let gap = 2.0 * v0 * dt * 1.3;
    let mut world = world_with(&s, vec![c - Vec3::new(R + gap / 2.0, 0.0, 0.0), c + Vec3::new(R + gap / 2.0, 0.0, 0.0)], R);
    world.set_velocity(0, Vec3::new(v0, 0.0, 0.0));
    world.set_velocity(1, Vec3::new(-v0, 0.0, 0.0));
    let overlap = |p: &[Vec3]| 2.0 * R - (p[1] - p[0]).norm();
    let relative = |w: &flocdem::engine::World| w.velocities()[1].x - w.velocities()[0].x;
    let (mut entry, mut exit) = (None, None);
    let mut last = (overlap(world.positions()), relative(&world));
    for step in 0..2000 {
        world.step().unwrap();
        let now = (overlap(world.positions()), relative(&world));
        let at = |fraction: f64| (dt * (step as f64 + fraction), last.1 + fraction * (now.1 - last.1));
        if last.0 <= 0.0 && now.0 > 0.0 && entry.is_none() {
            entry = Some(at(-last.0 / (now.0 - last.0)));
        }
        if last.0 > 0.0 && now.0 <= 0.0 && entry.is_some() {
            exit = Some(at(last.0 / (last.0 - now.0)));
            break;
        }
        last = now;
    }
    let ((t_in, v_in), (t_out, v_out)) = (entry.unwrap(), exit.expect("the pair bounces off"));
    let m_star = mass() / 2.0;
    let gamma = 6.0 * PI * 0.89e-3 * R;
    let l = f64::ln(e);
    let zeta = -l / (PI * PI + l * l).sqrt();
    let eta = 2.0 * zeta * (m_star * k).sqrt();
    let zeta_total = (eta + gamma / 2.0) / (2.0 * (m_star * k).sqrt());
    let root = (1.0 - zeta_total * zeta_total).sqrt();
    let (e_ref, t_ref) = ((-PI * zeta_total / root).exp(), PI / ((k / m_star).sqrt() * root));
    assert!((-v_out / v_in / e_ref - 1.0).abs() < 0.02, "velocity ratio {} vs {e_ref}", -v_out / v_in);
    assert!(((t_out - t_in) / t_ref - 1.0).abs() < 0.02, "contact time {:e} s vs {t_ref:e} s", t_out - t_in);
}
