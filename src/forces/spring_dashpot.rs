//! Explicit spring-dashpot contact between particles (`[contact] model = "spring_dashpot"`):
//! a linear normal spring with a dashpot set by the restitution coefficient, and a Cundall-Strack
//! tangential spring with history per contact pair, capped by Coulomb friction (Cundall and
//! Strack, Geotechnique 29, 47, 1979; the linear "hooke/history" model of LAMMPS granular).
//!
//! **Normal.** Overlap d = r_i + r_j - |x_j - x_i| (minimum image), F_n = k_n d + eta_n dd/dt on
//! each particle, along the line of centres, while d > 0. The dashpot eta_n = 2 zeta sqrt(m* k_n),
//! m* = m_i m_j/(m_i + m_j) (physical masses), with zeta = -ln e / sqrt(pi^2 + ln^2 e) so that an
//! isolated impact in vacuum leaves with e = exp(-pi zeta/sqrt(1 - zeta^2)) after
//! t_c = pi/(omega_0 sqrt(1 - zeta^2)), omega_0 = sqrt(k_n/m*) ([`crate::theory::contact`]). As in those closed
//! forms the force is not clipped at zero: the dashpot pulls slightly at the end of an impact.
//!
//! **Tangential.** The history xi integrates the relative tangential velocity of the contact
//! points while the pair touches, turned into the current tangent plane each step (its length
//! kept); F_t = -k_t xi - eta_t v_t, and where |F_t| > mu max(F_n, 0) the force is cut to the
//! Coulomb limit and xi set to the spring length that gives it (sliding). k_t = (2/7) k_n and
//! eta_t = (2/7) eta_n: for solid spheres the tangential effective mass is (2/7) m*, so the
//! tangential oscillation has the normal one's frequency and damping ratio (Silbert et al., Phys.
//! Rev. E 64, 051302, 2001), and one step rule serves both.
//!
//! **Time integration.** The world's step holds the force constant over the step (exact for drag
//! and noise, [`crate::theory::langevin`]); for a spring that is an explicit update, first order
//! when the force is taken at the start of the step (restitution off by 8 % at 50 steps per
//! contact). So the force of each pair is taken at the middle of the part of the step in which the
//! pair touches, on the free motion predicted from the start: x(t) = x + m c(t) v + b(t) F0,
//! v(t) = (1 - gamma c(t)) v + c(t) F0 (c, b: the Langevin step's velocity and displacement per
//! force over t; F0 the force at the start, this model's included), and weighted by the fraction
//! of the step in contact (entering and leaving steps). Second order; measured on the isolated
//! impact over 41 entry phases and e in 0.05..1 (a script mirroring this update): restitution
//! within 3.2 % at 20 steps per undamped contact time pi/omega_0, 1.4 % at 30, 0.4 % at 50; contact
//! time within 0.5 % at 20, 0.07 % at 50. The engine gives the same (planar pair in vacuum-like
//! fluid, 8 entry phases): worst restitution error at e = 0.1 / 0.3 / 0.6 / 0.9 is
//! 2.5 / 1.3 / 0.4 / 0.09 % at N = 20, 1.1 / 0.5 / 0.16 / 0.03 % at N = 30, 0.35 / 0.19 / 0.06 /
//! 0.01 % at N = 50; contact time within 0.45 % at N = 20. So 2 % needs N >= 20 for e >= 0.3 and
//! N >= 25 down to e = 0.1. Hence the step rule ([`MAX_DT_FRACTION`], [`AUTO_DT_FRACTION`]).
//! Stability is not the bound: undamped, the update conserves the oscillator's phase-space area.
//! In water the drag joins the dashpot (m* d'' = -k d - (eta + gamma/2) d' for equal spheres):
//! at k = 1 N/m, e = 0.9 (zeta' = 0.16) the engine meets that oscillator's velocity ratio to
//! 0.12 % and its contact time to 5e-5 (tests/spring_dashpot.rs).
//!
//! **With the rest of the engine.** Rapier never sees particle pairs (collision groups,
//! [`crate::engine::World`]); walls stay Rapier constraints. Rolling resistance reads this model's
//! contact list ([`SpringDashpot::contacts`]: overlap > 0, F_n at the end of the step) as it reads
//! Rapier's. The surface forces' implicit bonds hold pairs against separation and leave approach
//! to the contact, i.e. to this spring; the Coulomb cap uses the spring's F_n only, not the
//! adhesive load. With Brownian motion on and dt above m/gamma (soft contacts only: the step rule
//! keeps dt below m/gamma whenever omega_0 m/gamma > pi/50), the start-of-step velocity the dashpot
//! reads is thermal noise; its force is then below (pi/50) zeta of the Brownian force's rms.
//!
//! **Neighbours.** A Verlet list of pairs closer than r_i + r_j + skin on the wrapped positions
//! (minimum image, so a pair across a periodic face gets its spring with no ghost), rebuilt when
//! a particle has moved more than skin/2, sorted by (i, j): forces are summed in the same order
//! however often the list was rebuilt, so a resumed run continues bit for bit.

use super::tangential::{tangential_part, within};
use super::{ForceContext, ForceModel, HasPairHistory, PairHistory};
use crate::geom::{CellGrid, SimBox, Vec3};
use crate::theory::langevin::LangevinStep;
use crate::theory::particle::ParticleProps;
use crate::snapshot::Contact;
use crate::theory::contact::{NormalStiffness, damping_ratio};
use rustc_hash::FxHashMap as HashMap;

/// Tangential to normal stiffness (and damping) ratio, 2/7 (see the module doc).
pub const TANGENTIAL_RATIO: f64 = 2.0 / 7.0;

/// A particle's predicted free motion over part of a step: velocity change per force c (s/kg),
/// displacement per force b (m/N), and their rotational counterparts.
#[derive(Debug, Clone, Copy)]
struct Response {
    c: f64,
    b: f64,
    c_rot: f64,
}

impl Response {
    fn over(p: &ParticleProps, t: f64) -> Response {
        let s = LangevinStep::new(p.mass, p.gamma, 0.0, t);
        let r = LangevinStep::new(p.inertia, p.gamma_rot, 0.0, t);
        Response { c: s.velocity_per_force(), b: s.displacement_per_force(), c_rot: r.velocity_per_force() }
    }
}

/// What one pair's force is evaluated from.
struct PairState {
    /// Centre offset x_j - x_i, m.
    offset: Vec3,
    vi: Vec3,
    vj: Vec3,
    wi: Vec3,
    wj: Vec3,
}

/// Normal and tangential force on j (on i: the opposite), the tangential history after the cap,
/// and the normal unit vector.
struct PairForce {
    on_j: Vec3,
    tangential: Vec3,
    normal: Vec3,
    normal_force: f64,
    history: Vec3,
}

impl PairForce {
    /// Adds `weight` times this force to particles `i` (radius `ri`) and `j` (radius `rj`).
    fn add_to(&self, (i, ri): (usize, f64), (j, rj): (usize, f64), weight: f64, forces: &mut [Vec3], torques: &mut [Vec3]) {
        forces[j] += self.on_j * weight;
        forces[i] -= self.on_j * weight;
        // Torque of the tangential force at the contact point, lever arms r_i n and -r_j n.
        let arm = self.normal.cross(&self.tangential);
        torques[i] -= arm * (ri * weight);
        torques[j] -= arm * (rj * weight);
    }
}

/// The spring-dashpot pair engine (see the module doc).
#[derive(Debug, Clone)]
pub struct SpringDashpot {
    stiffness: NormalStiffness,
    zeta: f64,
    friction: f64,
    skin: f64,
    /// Largest r_i + r_j (m).
    max_contact: f64,
    neighbours: Vec<(u32, u32)>,
    built_at: Vec<Vec3>,
    /// Tangential spring per touching pair (i < j), m.
    history: HashMap<(u32, u32), Vec3>,
    half_step: Vec<Response>,
    full_step: Vec<Response>,
    dt: f64,
    start_forces: Vec<Vec3>,
    start_torques: Vec<Vec3>,
    rebuilds: u64,
}

impl SpringDashpot {
    /// The engine for particles `props` at step `dt`, restitution `e`, Coulomb coefficient
    /// `friction`, neighbour skin `skin` (m).
    pub fn new(stiffness: NormalStiffness, e: f64, friction: f64, props: &[ParticleProps], dt: f64, skin: f64) -> Self {
        let r_max = props.iter().map(|p| p.radius).fold(0.0, f64::max);
        SpringDashpot {
            stiffness,
            zeta: damping_ratio(e),
            friction,
            skin,
            max_contact: 2.0 * r_max,
            neighbours: Vec::new(),
            built_at: Vec::new(),
            history: HashMap::default(),
            half_step: props.iter().map(|p| Response::over(p, 0.5 * dt)).collect(),
            full_step: props.iter().map(|p| Response::over(p, dt)).collect(),
            dt,
            start_forces: vec![Vec3::zeros(); props.len()],
            start_torques: vec![Vec3::zeros(); props.len()],
            rebuilds: 0,
        }
    }

    /// Largest centre distance the list holds (m): must stay below half every periodic box length.
    pub fn list_reach(&self) -> f64 {
        self.max_contact + self.skin
    }

    /// Neighbour-list builds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Normal stiffness k_n (N/m), dashpot eta_n (kg/s) of a pair.
    fn coefficients(&self, pi: &ParticleProps, pj: &ParticleProps) -> (f64, f64) {
        let k = self.stiffness.of_pair(pi.radius * pj.radius / (pi.radius + pj.radius));
        let m_star = pi.mass * pj.mass / (pi.mass + pj.mass);
        (k, 2.0 * self.zeta * (m_star * k).sqrt())
    }

    fn ensure_list(&mut self, positions: &[Vec3], sim_box: &SimBox, props: &[ParticleProps]) {
        let stale = self.built_at.len() != positions.len() || {
            let limit2 = (0.5 * self.skin).powi(2);
            positions.iter().zip(&self.built_at).any(|(p, q)| sim_box.minimum_image(q, p).norm_squared() > limit2)
        };
        if !stale {
            return;
        }
        self.neighbours.clear();
        let search = self.list_reach();
        let grid = CellGrid::new(positions, search, Some(sim_box));
        let (neighbours, skin) = (&mut self.neighbours, self.skin);
        grid.for_each_pair(positions, search, |i, j, d| {
            let reach = props[i].radius + props[j].radius + skin;
            if d.norm_squared() < reach * reach {
                neighbours.push((i as u32, j as u32));
            }
        });
        self.neighbours.sort_unstable();
        self.built_at = positions.to_vec();
        self.rebuilds += 1;
    }

    /// One pair's force from state `s`, with tangential history `xi` (already in the tangent
    /// plane or to be turned into it) grown by `v_t * grow` (s) before the force is taken.
    fn pair_force(&self, pi: &ParticleProps, pj: &ParticleProps, s: &PairState, xi: Vec3, grow: f64) -> Option<PairForce> {
        let dist = s.offset.norm();
        let overlap = pi.radius + pj.radius - dist;
        if dist == 0.0 {
            return None;
        }
        let n = s.offset / dist;
        let (k, eta) = self.coefficients(pi, pj);
        // Contact-point velocities: centre velocity plus w x (lever arm to the contact point).
        let v_rel = (s.vj + s.wj.cross(&(n * -pj.radius))) - (s.vi + s.wi.cross(&(n * pi.radius)));
        let v_n = n.dot(&v_rel);
        let normal_force = k * overlap - eta * v_n;
        let v_t = v_rel - n * v_n;
        // Turn the history into the current tangent plane, keeping its length.
        let mut xi_t = tangential_part(xi, &n);
        let (before, after) = (xi.norm(), xi_t.norm());
        if after > 0.0 {
            xi_t *= before / after;
        }
        xi_t += v_t * grow;
        let (kt, etat) = (TANGENTIAL_RATIO * k, TANGENTIAL_RATIO * eta);
        let mut tangential = -(xi_t * kt) - v_t * etat;
        let limit = self.friction * normal_force.max(0.0);
        if tangential.norm() > limit {
            tangential = within(tangential, limit);
            xi_t = -(tangential + v_t * etat) / kt;
        }
        Some(PairForce { on_j: n * normal_force + tangential, tangential, normal: n, normal_force, history: xi_t })
    }


    /// The touching pairs now (after a step): overlap > 0, normal force k_n d + eta_n dd/dt.
    pub fn contacts(
        &mut self,
        positions: &[Vec3],
        velocities: &[Vec3],
        angular_velocities: &[Vec3],
        props: &[ParticleProps],
        sim_box: &SimBox,
    ) -> Vec<Contact> {
        self.ensure_list(positions, sim_box, props);
        let mut out = Vec::new();
        for &(i, j) in &self.neighbours {
            let (iu, ju) = (i as usize, j as usize);
            let offset = sim_box.minimum_image(&positions[iu], &positions[ju]);
            let gap = offset.norm() - props[iu].radius - props[ju].radius;
            if gap >= 0.0 {
                continue;
            }
            let s = PairState {
                offset,
                vi: velocities[iu],
                vj: velocities[ju],
                wi: angular_velocities[iu],
                wj: angular_velocities[ju],
            };
            let xi = self.history.get(&(i, j)).copied().unwrap_or_else(Vec3::zeros);
            let normal_force = self.pair_force(&props[iu], &props[ju], &s, xi, 0.0).map_or(0.0, |f| f.normal_force);
            out.push(Contact { i, j, gap, normal_force });
        }
        out
    }
}

impl ForceModel for SpringDashpot {
    fn name(&self) -> &'static str {
        "spring_dashpot"
    }

    /// Must run after every other model: the predictor reads the forces they added.
    fn accumulate(&mut self, ctx: &ForceContext, forces: &mut [Vec3], torques: &mut [Vec3]) {
        let (props, x, v, w) = (ctx.props, ctx.positions, ctx.velocities, ctx.angular_velocities);
        self.ensure_list(x, ctx.sim_box, props);
        // First pass: the contact force at the start of the step, for the predictor.
        let mut f0 = std::mem::take(&mut self.start_forces);
        let mut t0 = std::mem::take(&mut self.start_torques);
        f0.copy_from_slice(forces);
        t0.copy_from_slice(torques);
        for &(i, j) in &self.neighbours {
            let (iu, ju) = (i as usize, j as usize);
            let offset = ctx.sim_box.minimum_image(&x[iu], &x[ju]);
            if offset.norm() >= props[iu].radius + props[ju].radius {
                continue;
            }
            let s = PairState { offset, vi: v[iu], vj: v[ju], wi: w[iu], wj: w[ju] };
            let xi = self.history.get(&(i, j)).copied().unwrap_or_else(Vec3::zeros);
            if let Some(f) = self.pair_force(&props[iu], &props[ju], &s, xi, 0.0) {
                f.add_to((iu, props[iu].radius), (ju, props[ju].radius), 1.0, &mut f0, &mut t0);
            }
        }
        // Second pass: each pair at the middle of its time in contact on the predicted motion.
        let h = self.dt;
        let moved = |r: &Response, k: usize, p: &ParticleProps| -> Vec3 { v[k] * (p.mass * r.c) + f0[k] * r.b };
        for n in 0..self.neighbours.len() {
            let (i, j) = self.neighbours[n];
            let (iu, ju) = (i as usize, j as usize);
            let (pi, pj) = (&props[iu], &props[ju]);
            let start = ctx.sim_box.minimum_image(&x[iu], &x[ju]);
            let reach = pi.radius + pj.radius;
            let (full_i, full_j) = (&self.full_step[iu], &self.full_step[ju]);
            let end = start + moved(full_j, ju, pj) - moved(full_i, iu, pi);
            let (da, db) = (reach - start.norm(), reach - end.norm());
            if da <= 0.0 && db <= 0.0 {
                self.history.remove(&(i, j));
                continue;
            }
            // The part [ta, tb] of the step in contact, from the overlap linear in between.
            let (ta, tb) = if da > 0.0 && db > 0.0 {
                (0.0, h)
            } else if da <= 0.0 {
                (h * -da / (db - da), h)
            } else {
                (0.0, h * da / (da - db))
            };
            let tm = 0.5 * (ta + tb);
            let (ri, rj) = if ta == 0.0 && tb == h {
                (self.half_step[iu], self.half_step[ju])
            } else {
                (Response::over(pi, tm), Response::over(pj, tm))
            };
            let s = PairState {
                offset: start + moved(&rj, ju, pj) - moved(&ri, iu, pi),
                vi: v[iu] * (1.0 - pi.gamma * ri.c) + f0[iu] * ri.c,
                vj: v[ju] * (1.0 - pj.gamma * rj.c) + f0[ju] * rj.c,
                wi: w[iu] * (1.0 - pi.gamma_rot * ri.c_rot) + t0[iu] * ri.c_rot,
                wj: w[ju] * (1.0 - pj.gamma_rot * rj.c_rot) + t0[ju] * rj.c_rot,
            };
            let xi = if da > 0.0 { self.history.get(&(i, j)).copied().unwrap_or_else(Vec3::zeros) } else { Vec3::zeros() };
            let Some(f) = self.pair_force(pi, pj, &s, xi, tm - ta) else { continue };
            f.add_to((iu, pi.radius), (ju, pj.radius), (tb - ta) / h, forces, torques);
            if db > 0.0 {
                // Midpoint rule: the history grows by v_t(tm) over the whole contact part.
                let v_rel = (s.vj + s.wj.cross(&(f.normal * -pj.radius))) - (s.vi + s.wi.cross(&(f.normal * pi.radius)));
                let v_t = v_rel - f.normal * f.normal.dot(&v_rel);
                self.history.insert((i, j), f.history + v_t * (tb - tm));
            } else {
                self.history.remove(&(i, j));
            }
        }
        (self.start_forces, self.start_torques) = (f0, t0);
    }
}

/// The tangential springs: (i, j, xi in m), three values per pair.
impl HasPairHistory for SpringDashpot {
    fn history_name(&self) -> &'static str {
        TANGENTIAL_HISTORY
    }

    fn history_width(&self) -> usize {
        3
    }

    fn pair_history(&self) -> PairHistory {
        let mut records: Vec<(u32, u32, Vec<f64>)> = self.history.iter().map(|(&(i, j), x)| (i, j, vec![x.x, x.y, x.z])).collect();
        records.sort_by_key(|r| (r.0, r.1));
        PairHistory { name: self.history_name().to_string(), width: self.history_width(), records }
    }

    fn set_pair_history(&mut self, history: &PairHistory) {
        self.history = history.records.iter().map(|(i, j, x)| ((*i, *j), Vec3::new(x[0], x[1], x[2]))).collect();
    }
}

/// Name of the spring-dashpot contact's [`PairHistory`].
pub const TANGENTIAL_HISTORY: &str = "spring_dashpot.tangential_springs";
