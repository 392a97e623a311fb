//! Rolling resistance: a torque |T_r| <= mu_r R* |F_n| opposing the relative rolling of two
//! touching particles (Ai, Chen, Rotter and Ooi, Powder Technol. 206, 269, 2011, model A).
//!
//! The torque is applied implicitly, like the contact it sits on: from the relative rolling the
//! step would produce without it, the torque that stops it, capped at mu_r R* F_n. So it can stop
//! rolling within a step but never reverse it, and it stays stable at any step length. In the
//! overdamped limit a static torque below the cap is held exactly; one above it rolls the pair at
//! the rate set by the excess.

use super::tangential::{rolling_cap, tangential_part};
use crate::theory::langevin::LangevinStep;
use crate::snapshot::Contact;
use crate::geom::{SimBox, Vec3};

/// Rolling resistance with coefficient `mu_r` (dimensionless: lever arm in units of R*).
pub struct RollingResistance {
    pub mu_r: f64,
}

impl RollingResistance {
    /// Corrects the step's rotation `dtheta` (rad) and end angular velocity `omega` (rad/s) of each
    /// particle for the rolling torques of `contacts` (in increasing (i, j), as the world lists
    /// them) but those in `skip` (sorted pairs, i < j, whose rolling is solved elsewhere);
    /// `steps` are the particles' rotational Langevin steps, `radii` their radii.
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &self,
        contacts: &[Contact],
        skip: &[(u32, u32)],
        positions: &[Vec3],
        radii: &[f64],
        sim_box: &SimBox,
        steps: &[LangevinStep],
        dtheta: &mut [Vec3],
        omega: &mut [Vec3],
    ) {
        debug_assert!(contacts.windows(2).all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j)), "contacts not in (i, j) order");
        // Both lists sorted: skip is walked alongside (it was a binary search per contact).
        let mut skipped = skip.iter().peekable();
        for c in contacts {
            let (i, j) = (c.i as usize, c.j as usize);
            while skipped.next_if(|&&p| p < (c.i, c.j)).is_some() {}
            if c.normal_force <= 0.0 || skipped.peek() == Some(&&(c.i, c.j)) {
                continue;
            }
            let Some(n) = sim_box.minimum_image(&positions[i], &positions[j]).try_normalize(0.0) else {
                continue;
            };
            // Relative rotation over the step without its twisting part (along the normal).
            let turn = dtheta[i] - dtheta[j];
            let rolling = tangential_part(turn, &n);
            let angle = rolling.norm();
            if angle == 0.0 {
                continue;
            }
            let r_star = radii[i] * radii[j] / (radii[i] + radii[j]);
            let limit = rolling_cap(self.mu_r, r_star, c.normal_force);
            let (si, sj) = (&steps[i], &steps[j]);
            let stop = angle / (si.displacement_per_force() + sj.displacement_per_force());
            let torque = rolling * (-limit.min(stop) / angle);
            dtheta[i] += torque * si.displacement_per_force();
            dtheta[j] -= torque * sj.displacement_per_force();
            omega[i] += torque * si.velocity_per_force();
            omega[j] -= torque * sj.velocity_per_force();
        }
    }
}
