//! One step, top to bottom ([`World::step`]): forces from the models, the drift check, the exact
//! Langevin update handed to Rapier (or moved by our own arrays when Rapier has nothing to solve),
//! the read-back, periodic images, contacts, joins across faces and the overlap check.

use super::*;
use rayon::prelude::*;

impl World {
    /// Advances one step.
    pub fn step(&mut self) -> Result<()> {
        let t0 = std::time::Instant::now();
        self.accumulate_forces();
        let t1 = std::time::Instant::now();
        self.owned_pairs.clear();
        if let Some(surface) = &self.surface {
            surface.constrained_pairs(&mut self.owned_pairs);
            self.owned_pairs.par_sort_unstable();
        }
        self.advance_langevin();
        self.check_drift()?;
        let t2 = std::time::Instant::now();
        if let Some(images) = &mut self.images {
            images.sync(&mut self.physics, &self.bodies);
        }
        // Without colliders (our engines solve every contact, and there are no walls) a Rapier
        // step would only move each body by its velocity: the read-back does that from our own
        // arrays ([`World::read_back_particles`]). The bodies are left where they were; a
        // checkpoint's rebuild places them afresh.
        if self.colliders() {
            if self.images.is_some() || self.surface.is_some() {
                let filter = PairFilter { owned: &self.owned_pairs };
                self.physics.step_with_events(&filter, &());
            } else {
                self.physics.step();
            }
        }
        let t3 = std::time::Instant::now();
        self.read_back()?;
        self.step += 1;
        self.collect_contacts();
        let checked = self.check_overlaps();
        let t4 = std::time::Instant::now();
        self.join_across_faces();
        self.update_images();
        let t5 = std::time::Instant::now();
        let p = &mut self.profile;
        p.forces_s += (t1 - t0).as_secs_f64();
        p.langevin_s += (t2 - t1).as_secs_f64();
        p.rapier_s += (t3 - t2).as_secs_f64();
        p.after_s += (t4 - t3).as_secs_f64();
        p.images_s += (t5 - t4).as_secs_f64();
        checked
    }

    /// What force models read: the state at the start of the step.
    pub(super) fn force_context(&self) -> ForceContext<'_> {
        ForceContext {
            positions: &self.positions,
            velocities: &self.velocities,
            angular_velocities: &self.angular_velocities,
            props: &self.props,
            contacts: &self.contacts,
            sim_box: &self.sim_box,
            planar: self.planar,
            dt: self.dt,
        }
    }

    pub(super) fn accumulate_forces(&mut self) {
        let mut forces = std::mem::take(&mut self.forces);
        let mut torques = std::mem::take(&mut self.torques);
        let mut models = std::mem::take(&mut self.models);
        let mut surface = self.surface.take();
        let mut spring = self.spring.take();
        forces.par_iter_mut().zip(torques.par_iter_mut()).with_min_len(PARTICLES_PER_TASK).for_each(|(f, t)| (*f, *t) = (Vec3::zeros(), Vec3::zeros()));
        let ctx = self.force_context();
        for model in all_models(&mut models, &mut surface) {
            model.accumulate(&ctx, &mut forces, &mut torques);
        }
        // Last: its predictor reads the forces of the others.
        if let Some(spring) = &mut spring {
            spring.accumulate(&ctx, &mut forces, &mut torques);
        }
        (self.forces, self.torques, self.models, self.surface, self.spring) = (forces, torques, models, surface, spring);
    }

    /// Stops the run when a step would move a particle by more than half its radius beyond what
    /// its thermal noise can (8 standard deviations): the step cannot resolve its forces, and
    /// contacts would be passed through. Checked on the final step, after the implicit bonds.
    pub(super) fn check_drift(&mut self) -> Result<()> {
        let (handed, radii, steps, dt) = (&self.handed_linvel, &self.radii, &self.translation_steps, self.dt);
        let too_far = |i: usize| {
            let moved = handed[i].norm() * dt;
            let allowed = timestep::max_step_displacement(radii[i], steps[i].displacement_noise());
            moved > allowed || !moved.is_finite()
        };
        // The first such particle, as a serial scan would find it.
        let Some(i) = (0..self.bodies.len()).into_par_iter().with_min_len(PARTICLES_PER_TASK).find_first(|&i| too_far(i)) else {
            return Ok(());
        };
        let moved = self.handed_linvel[i].norm() * self.dt;
        let what = if moved.is_finite() {
            format!(
                "its forces would move it by {moved:.3e} m in one step, {:.0} % of its radius (allowed {:.0} % plus its thermal step): lower dt",
                100.0 * moved / self.radii[i],
                100.0 * MAX_DRIFT_FRACTION
            )
        } else {
            "its force became non-finite".to_string()
        };
        Err(self.blow_up(i, what))
    }

    /// The exact drag + Brownian update, then the implicit stages on the free step: adhesive
    /// bonds on the displacements, rolling resistance on the rotations; each body gets the step's
    /// displacement and rotation as its velocities.
    pub(super) fn advance_langevin(&mut self) {
        let (translation_axes, rotation_axes): (&[usize], &[usize]) =
            if self.planar { (&[0, 1], &[2]) } else { (&[0, 1, 2], &[0, 1, 2]) };
        let (brownian, rotational_brownian) = (self.brownian, self.rotational_brownian);
        let (key, step, dt) = (&self.noise_key, self.step, self.dt);
        let (tsteps, rsteps) = (&self.translation_steps, &self.rotation_steps);
        let (velocities, angular_velocities) = (&self.velocities, &self.angular_velocities);
        let (forces, torques) = (&self.forces, &self.torques);
        // Each block of NOISE_BLOCK particles draws from its own stream at this step: the same
        // numbers whatever the thread that computes it.
        self.handed_linvel
            .par_chunks_mut(NOISE_BLOCK)
            .zip(self.rotations.par_chunks_mut(NOISE_BLOCK))
            .zip(self.end_velocity.par_chunks_mut(NOISE_BLOCK).zip(self.end_angular_velocity.par_chunks_mut(NOISE_BLOCK)))
            .enumerate()
            .for_each(|(block, ((handed, rotations), (end_v, end_w)))| {
                let mut rng = block_noise(key, block, step);
                for k in 0..handed.len() {
                    let i = block * NOISE_BLOCK + k;
                    let mut dx = Vec3::zeros();
                    let mut v = Vec3::zeros();
                    let ts = &tsteps[i];
                    for &a in translation_axes {
                        let (z1, z2) = normals(&mut rng, brownian);
                        (dx[a], v[a]) = ts.advance(velocities[i][a], forces[i][a], z1, z2);
                    }
                    let mut dtheta = Vec3::zeros();
                    let mut w = Vec3::zeros();
                    let rs = &rsteps[i];
                    for &a in rotation_axes {
                        let (z1, z2) = normals(&mut rng, rotational_brownian);
                        (dtheta[a], w[a]) = rs.advance(angular_velocities[i][a], torques[i][a], z1, z2);
                    }
                    handed[k] = dx / dt;
                    rotations[k] = dtheta;
                    end_v[k] = v;
                    end_w[k] = w;
                }
            });
        if let Some(surface) = &mut self.surface {
            let mut motion =
                StepMotion::new(&mut self.handed_linvel, &mut self.end_velocity, &mut self.rotations, &mut self.end_angular_velocity);
            surface.hold_bonds(&self.translation_steps, &self.rotation_steps, self.dt, (&self.forces, &self.torques), &mut motion, &mut self.rng);
        }
        // Pairs the surface forces constrained this step had their rolling resistance there.
        let skip: &[(u32, u32)] = if self.spring.is_some() { &[] } else { &self.owned_pairs };
        if let Some(rolling) = &self.rolling {
            rolling.apply(
                &self.contacts,
                skip,
                &self.positions,
                &self.radii,
                &self.sim_box,
                &self.rotation_steps,
                &mut self.rotations,
                &mut self.end_angular_velocity,
            );
        }
        let dt = self.dt;
        self.handed_angvel.par_iter_mut().zip(&self.rotations).with_min_len(PARTICLES_PER_TASK).for_each(|(w, r)| *w = r / dt);
        if self.colliders() {
            for i in 0..self.bodies.len() {
                let body = &mut self.physics.bodies[self.bodies[i]];
                body.set_linvel(to_rapier(&self.handed_linvel[i]), true);
                body.set_angvel(to_rapier(&self.handed_angvel[i]), true);
            }
        }
    }

    /// The read-back when Rapier holds the bodies only: each particle moves by its step's
    /// displacement and turns by its rotation, as a Rapier step without contacts would move it.
    pub(super) fn advance_without_rapier(&mut self) -> Result<()> {
        let (handed, rotations, end_v, end_w, dt) =
            (&self.handed_linvel, &self.rotations, &self.end_velocity, &self.end_angular_velocity, self.dt);
        let finite = |i: usize| {
            let p = self.unwrapped[i] + handed[i] * dt;
            p.iter().chain(end_v[i].iter()).chain(end_w[i].iter()).all(|x| x.is_finite())
        };
        // The first non-finite particle, as a serial scan would find it; nothing moved then.
        if let Some(i) = (0..self.bodies.len()).into_par_iter().with_min_len(PARTICLES_PER_TASK).find_first(|&i| !finite(i)) {
            return Err(self.blow_up(i, "its position or velocity became non-finite".to_string()));
        }
        let sim_box = &self.sim_box;
        self.unwrapped
            .par_iter_mut()
            .zip(self.positions.par_iter_mut())
            .zip(self.displacements.par_iter_mut())
            .zip(self.orientations.par_iter_mut())
            .enumerate()
            .with_min_len(PARTICLES_PER_TASK)
            .for_each(|(i, (((unwrapped, position), displacement), orientation))| {
                let p = *unwrapped + handed[i] * dt;
                *orientation = (Rotation::from_scaled_axis(to_rapier(&rotations[i])) * *orientation).normalize();
                *displacement += p - *unwrapped;
                *unwrapped = p;
                *position = sim_box.wrap(&p);
            });
        self.velocities.copy_from_slice(&self.end_velocity);
        self.angular_velocities.copy_from_slice(&self.end_angular_velocity);
        Ok(())
    }

    pub(super) fn update_images(&mut self) {
        let Some(images) = &mut self.images else { return };
        let (props, rsteps, tsteps, planar, scene) =
            (&self.props, &self.rotation_steps, &self.translation_steps, self.planar, &self.scene);
        images.update(&self.unwrapped, &self.displacements, &self.radii, &mut self.physics, |i, at, physics| {
            let (body, collider) = particle_body(
                &props[i],
                &tsteps[i],
                &rsteps[i],
                at,
                planar,
                scene,
                GHOST_FLAG | i as u128,
                InteractionGroups::new(GHOST, REAL, InteractionTestMode::And),
            );
            physics.insert(body, collider.active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS)).0
        });
    }
}

/// Particles per rayon task in the per-particle loops without draws: below this a loop stays
/// on one thread (a task's overhead, about a microsecond, is then more than its work).
const PARTICLES_PER_TASK: usize = 512;

/// Particles whose Brownian draws share one stream, in particle order: the unit of parallel
/// work of the Langevin update (a few microseconds) and of the noise's layout, fixed so that
/// the draws do not depend on the threads.
const NOISE_BLOCK: usize = 64;

/// Stream ids of the particle blocks' Brownian draws start here (block b draws from stream
/// `BLOCK_STREAMS + b` of the scene seed's key), above the placement's and the bond solve's.
const BLOCK_STREAMS: u64 = 1 << 32;

/// Words (32-bit) of a block's stream reserved per step: a step draws 12 normals per particle
/// (6 in planar runs), about 1600 words for a block with the ziggurat's rare rejections;
/// 8192 leave a margin the rejections never reach, so steps never share draws.
const WORDS_PER_STEP: u128 = 8192;

/// The generator of particle block `block`'s Brownian draws at step `step`: the scene seed's
/// key, the block's stream, the step's stretch of words (ChaCha is counter-based: seeking is free).
pub(super) fn block_noise(key: &ChaCha8Rng, block: usize, step: u64) -> ChaCha8Rng {
    let mut rng = key.clone();
    rng.set_stream(BLOCK_STREAMS + block as u64);
    rng.set_word_pos(u128::from(step) * WORDS_PER_STEP);
    rng
}

pub(super) fn normals(rng: &mut ChaCha8Rng, on: bool) -> (f64, f64) {
    if on {
        (StandardNormal.sample(rng), StandardNormal.sample(rng))
    } else {
        (0.0, 0.0)
    }
}
