//! The engine's substeps of pairs on a barrier the explicit step crosses: why and how many in
//! [`crate::timestep::substeps`]. Pairs are taken in list order and draw from the run's own
//! stream: the same for any thread count.

use super::SurfaceForces;
use crate::forces::bond_solve::StepMotion;
use crate::geom::Vec3;
use crate::scene::interactions::pair_index;
use crate::theory::langevin::LangevinStep;
use crate::theory::pair::PairLaw;
use rand_distr::{Distribution, StandardNormal};

impl SurfaceForces {
    /// Substeps the step's pairs on an explicitly crossed barrier (`timestep::substeps`), after the free
    /// step and before the bond solve: the pairs substepped, and of those captured.
    pub(super) fn substep_flank_pairs(&self, steps: &[LangevinStep], dt: f64, motion: &mut StepMotion, rng: &mut dyn rand::Rng) -> (u64, u64) {
        let (mut substepped, mut captures) = (0, 0);
        let axes = if self.encounter.planar { 2 } else { 3 };
        let mut increments: Vec<Vec3> = Vec::new();
        for &(k, on_j) in &self.flank {
            let (i, j) = self.neighbours[k as usize];
            let (iu, ju) = (i as usize, j as usize);
            let Some(law) = self.laws[pair_index(self.species[iu] as usize, self.species[ju] as usize, self.n_species)].as_ref() else {
                continue;
            };
            let Some(sub) = law.substeps else { continue };
            let contact = self.radii[iu] + self.radii[ju];
            let start = self.evaluations[k as usize].0;
            let free = (motion.handed(ju) - motion.handed(iu)) * dt;
            let end = start + free;
            if (start.norm() - contact).min(end.norm() - contact) >= sub.window_gap {
                continue;
            }
            let mobility = self.displacement_per_force[iu] + self.displacement_per_force[ju];
            let n = sub.count as usize;
            substepped += 1;
            // The free step without the pair's own force, as a bridge of n increments.
            let rest = free - on_j * mobility;
            let noise_i = self.displacement_noise[iu];
            let noise_j = self.displacement_noise[ju];
            let sigma = ((noise_i * noise_i + noise_j * noise_j) / n as f64).sqrt();
            increments.clear();
            let mut sum = Vec3::zeros();
            for _ in 0..n {
                let mut z = Vec3::zeros();
                for a in 0..axes {
                    let draw: f64 = StandardNormal.sample(&mut *rng);
                    z[a] = sigma * draw;
                }
                sum += z;
                increments.push(z);
            }
            let shift = (rest - sum) / n as f64;
            let mut x = start;
            let mut captured = false;
            for inc in &increments {
                let s = x.norm();
                let h = s - contact;
                if h <= law.bond_gap || s == 0.0 {
                    captured = true;
                    break;
                }
                let f = if h > law.cutoff_gap { 0.0 } else { law.law.force(h, self.radii[iu], self.radii[ju]) };
                let mut along = f * mobility / n as f64;
                if along < 0.0 && -along > h - 0.5 * law.bond_gap {
                    captured = true;
                    break;
                }
                along = along.min(law.repulsion_range);
                x += x * (along / s) + inc + shift;
            }
            if captured && x.norm() > 0.0 {
                x *= (contact + 0.5 * law.bond_gap) / x.norm();
            }
            captures += u64::from(captured);
            let force = (x - end) / mobility;
            motion.push(ju, force, &steps[ju], dt);
            motion.push(iu, -force, &steps[iu], dt);
        }
        (substepped, captures)
    }
}
