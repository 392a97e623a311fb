//! Elastic-plastic rolling of adhesive bonds (`[contact] rolling = "elastic_plastic"`), solved in
//! the bond solve (`bond_solve::hold_tangential`).
//!
//! **Model** (Dominik and Tielens, Astrophys. J. 480 (1997) 647; the spring form of Wada, Tanaka,
//! Suyama, Kimura and Yamamoto, Astrophys. J. 661 (2007) 320). A bond's elastic rolling angle u
//! (rad; the tangential relative rotation of its two particles since its rest orientation, as
//! the rigid-plastic law measures rolling) carries a restoring torque -k u, up to the critical
//! rolling moment M_c = 6 pi W R* xi_c at the critical angle theta_c = xi_c / R*, so
//! k = M_c / theta_c = 6 pi W R*^2 (W the pair's JKR work of adhesion, R* its effective radius,
//! xi_c the critical rolling displacement). Beyond theta_c the rest orientation moves (plastic
//! rolling), keeping |u| <= theta_c.
//!
//! **Over a step.** The bending mode relaxes in gamma_r / k (1e-7 to 1e-6 s for 1 um cells),
//! far below the Brownian step, so it is integrated exactly rather than by the free step: each
//! bond of a cluster's spanning tree gets a target relative rolling over the step, and the bond
//! solve holds the pair to it (at any torque while its deterministic load is within its caps, as
//! for rigid bonds; else capped at M_c, rolling plastically by the excess). The target is
//! * the elastic part: u's exact Ornstein-Uhlenbeck step, u' = E u + (1 - E) u_load +
//!   sqrt(kT/k (1 - E^2)) z, E = exp(-k m), m the relative rotation per torque over the step of
//!   the two branches the bond joins, the rest of the cluster held
//!   ([`super::branch_mobility`]: 2 dt/gamma_r for an equal dimer, far less for a bond that
//!   swings a large branch), and u_load = -T/k for the
//!   deterministic rolling load T of the cluster's rigid step; drawn again while |u'| > theta_c.
//!   Its stationary variance is kT/k per component at every dt;
//! * the plastic part: a step of the rest orientation of variance 2 kT m F(b) per component,
//!   F the exact long-time factor of the continuous model
//!   ([`crate::theory::plastic_rolling`]), b = k theta_c^2 / (2 kT). A step cannot see the many
//!   excursions to theta_c inside it (clipping u once per step would give a plastic rate
//!   proportional to 1/dt), so the rest orientation takes the continuous model's rate directly,
//!   at any dt.
//!
//! Bonds that close loops (not in the spanning tree) keep their angle: rolling round a closed loop
//! of bonds is not free (a planar triangle cannot roll at all). Twisting keeps the rigid-plastic
//! law of `rolling_friction`.

use super::bond_solve::{Bond, ElasticBond};
use super::branch_mobility::rolling_mobility;
use super::tangential::tangential_part;
use crate::geom::Vec3;
use crate::theory::langevin::LangevinStep;
use rand_distr::{Distribution, StandardNormal};

/// The scene's elastic-plastic rolling: critical rolling displacement xi_c (m), thermal energy
/// kT (J; 0 without rotational Brownian motion), and whether rolling is about z only (planar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticRolling {
    pub critical_displacement: f64,
    pub kt: f64,
    pub planar: bool,
}

/// Redraws of an elastic step that lands beyond the critical angle before it is put on it.
const REDRAWS: usize = 64;

/// One bond's elastic-plastic rolling law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondRolling {
    /// Rolling stiffness k = 6 pi W R*^2, N m/rad.
    pub stiffness: f64,
    /// Critical angle theta_c = xi_c / R*, rad.
    pub critical_angle: f64,
    /// Critical rolling moment M_c = k theta_c = 6 pi W R* xi_c, N m.
    pub critical_moment: f64,
    /// F(b) of [`crate::theory::plastic_rolling::plastic_diffusion_factor`].
    pub plastic_factor: f64,
}

impl ElasticRolling {
    /// The law of a bond of effective radius `r_star` (m) and work of adhesion `work` (J/m^2).
    pub fn bond(&self, work: f64, r_star: f64) -> BondRolling {
        let stiffness = 6.0 * std::f64::consts::PI * work * r_star * r_star;
        let critical_angle = self.critical_displacement / r_star;
        let depth = if self.kt > 0.0 { stiffness * critical_angle * critical_angle / (2.0 * self.kt) } else { f64::INFINITY };
        BondRolling {
            stiffness,
            critical_angle,
            critical_moment: stiffness * critical_angle,
            plastic_factor: crate::theory::plastic_rolling::plastic_diffusion_factor(depth, self.planar),
        }
    }

    /// A standard normal vector in the tangent plane of unit normal `n` (about z when planar).
    fn tangential_normal(&self, n: &Vec3, rng: &mut dyn rand::Rng) -> Vec3 {
        let mut z = || -> f64 { StandardNormal.sample(&mut *rng) };
        if self.planar {
            Vec3::new(0.0, 0.0, z())
        } else {
            tangential_part(Vec3::new(z(), z(), z()), n)
        }
    }

    /// One step of a bond of law `law` whose elastic angle was `u` (rad, already in the tangent
    /// plane of the unit normal `n`), deterministic rolling load `load` (torque on i, N m), and
    /// relative rotation per torque over the step `mobility` (rad/(N m)): (the elastic angle at the
    /// end, the relative rolling over the step: its change plus the plastic step).
    pub fn step(&self, law: &BondRolling, u: Vec3, load: Vec3, n: &Vec3, mobility: f64, rng: &mut dyn rand::Rng) -> (Vec3, Vec3) {
        let decay = (-law.stiffness * mobility).exp();
        let spread = (self.kt / law.stiffness * -(-2.0 * law.stiffness * mobility).exp_m1()).sqrt();
        let settled = crate::forces::tangential::within(tangential_part(-load / law.stiffness, n), law.critical_angle);
        let mean = u * decay + settled * (1.0 - decay);
        let mut end = mean + self.tangential_normal(n, rng) * spread;
        for _ in 0..REDRAWS {
            if end.norm() <= law.critical_angle {
                break;
            }
            end = mean + self.tangential_normal(n, rng) * spread;
        }
        let end = crate::forces::tangential::within(end, law.critical_angle);
        let plastic = self.tangential_normal(n, rng) * (2.0 * self.kt * mobility * law.plastic_factor).sqrt();
        (end, end - u + plastic)
    }
}

/// The stored elastic angle `u` (rad) carried into the tangent plane of the bond's current unit
/// normal `n` at the same size (the rest orientation turns with the pair).
pub fn carried(u: Vec3, n: &Vec3) -> Vec3 {
    let t = tangential_part(u, n);
    let size = t.norm();
    if size > 0.0 { t * (u.norm() / size) } else { Vec3::zeros() }
}

/// The elastic-plastic bonds of a [`super::SurfaceForces`]: the model, each bond's elastic angle
/// between steps (rad, world frame, keyed by its pair), and the laws by radii and W.
#[derive(Debug)]
pub(super) struct RollingBonds {
    pub(super) model: ElasticRolling,
    pub(super) angles: std::collections::HashMap<(u32, u32), Vec3>,
    laws: std::collections::HashMap<(u64, u64, u64), BondRolling>,
}

impl RollingBonds {
    pub(super) fn new(model: ElasticRolling) -> Self {
        RollingBonds { model, angles: Default::default(), laws: Default::default() }
    }

    /// Gives each sticking bond its law, from its pair's work of adhesion `work` (J/m^2; a bond
    /// without one stays rigid-plastic).
    pub(super) fn assign(&mut self, bonds: &mut [Bond], work: impl Fn(&Bond) -> Option<f64>) {
        for b in bonds.iter_mut().filter(|b| b.sticks) {
            let Some(w) = work(b) else { continue };
            let (model, r_star) = (self.model, b.r_star());
            let key = (b.ri.to_bits(), b.rj.to_bits(), w.to_bits());
            b.elastic = Some(Box::new(ElasticBond::new(*self.laws.entry(key).or_insert_with(|| model.bond(w, r_star)))));
        }
    }

    /// Each elastic-plastic bond's target relative rolling over the step and elastic angle at
    /// its end (module doc): spanning-tree bonds take their exact elastic step and their plastic
    /// step with their branches' mobility (the pair's, `rotation_steps` being the particles'
    /// rotational steps, if it is not set); loop bonds keep their angle. `twist_held`: twisting
    /// is resisted (rigid-plastic, `rolling_friction` > 0), so the branches' mobility is taken
    /// with the twist held.
    pub(super) fn set_targets(&self, bonds: &mut [Bond], rotation_steps: &[LangevinStep], twist_held: bool, rng: &mut dyn rand::Rng) {
        for b in bonds.iter_mut() {
            let Some(e) = &mut b.elastic else { continue };
            let Some(n) = b.offset.try_normalize(0.0) else { continue };
            let u = self.angles.get(&(b.i, b.j)).map_or_else(Vec3::zeros, |&u| carried(u, &n));
            if !b.tree {
                (e.elastic_angle, e.rolling_target) = (u, Vec3::zeros());
                continue;
            }
            let pair = || rotation_steps[b.i as usize].displacement_per_force() + rotation_steps[b.j as usize].displacement_per_force();
            let branches = e.branch_mobility.map(|m| rolling_mobility(&m, &n, self.model.planar, twist_held));
            let mobility = branches.filter(|m| m.is_finite() && *m > 0.0).unwrap_or_else(pair);
            (e.elastic_angle, e.rolling_target) = self.model.step(&e.law, u, e.rolling_load, &n, mobility, rng);
        }
    }

    /// Keeps the solved bonds' elastic angles for the next step: a bond that rolled at its cap
    /// (not held, torque at M_c) ends at the critical angle in the torque's direction (its
    /// restoring torque -k u is the torque on i), the others at their target's.
    pub(super) fn keep(&mut self, bonds: &[Bond]) {
        self.angles.clear();
        for b in bonds {
            let Some(e) = &b.elastic else { continue };
            let at_cap = !b.held && b.rolling.norm() >= (1.0 - 1e-9) * e.law.critical_moment;
            let u = if at_cap { -b.rolling / e.law.stiffness } else { e.elastic_angle };
            self.angles.insert((b.i, b.j), u);
        }
    }
}
