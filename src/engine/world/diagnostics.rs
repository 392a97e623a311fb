//! What a run reports when it cannot go on: overlaps beyond the scene's limit and blow-ups, with
//! the particle, the step and the largest force term on it.

use super::*;

impl World {
    pub(super) fn check_overlaps(&mut self) -> Result<()> {
        for k in 0..self.contacts.len() {
            let c = self.contacts[k];
            let (ri, rj) = (self.props[c.i as usize].radius, self.props[c.j as usize].radius);
            let r_star = ri * rj / (ri + rj);
            if -c.gap > self.max_overlap_fraction * r_star {
                return Err(self.blow_up(
                    c.i as usize,
                    format!(
                        "it overlaps particle {} by {:.3e} m = {:.1} % of R* (contact.max_overlap allows {:.1} %)",
                        c.j,
                        -c.gap,
                        -100.0 * c.gap / r_star,
                        100.0 * self.max_overlap_fraction
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The run-stopping error for particle `i`, naming the step and the largest force term on it.
    pub(super) fn blow_up(&mut self, i: usize, what: String) -> Error {
        let mut terms: Vec<(String, f64)> = Vec::new();
        let mut models = std::mem::take(&mut self.models);
        let mut surface = self.surface.take();
        let ctx = self.force_context();
        let n = self.bodies.len();
        for model in all_models(&mut models, &mut surface) {
            // Each model alone, into scratch buffers: the failing state is left as it is.
            let mut f = vec![Vec3::zeros(); n];
            let mut t = vec![Vec3::zeros(); n];
            model.accumulate(&ctx, &mut f, &mut t);
            terms.push((model.name().to_string(), f[i].norm()));
        }
        (self.models, self.surface) = (models, surface);
        if let Some(spring) = &self.spring {
            // A copy: its pass updates the tangential history, which stays as it failed.
            let mut model = spring.clone();
            let mut f = vec![Vec3::zeros(); n];
            let mut t = vec![Vec3::zeros(); n];
            model.accumulate(&self.force_context(), &mut f, &mut t);
            terms.push((model.name().to_string(), f[i].norm()));
        }
        let p = &self.props[i];
        terms.push(("drag".to_string(), p.gamma * self.velocities[i].norm()));
        if self.brownian {
            terms.push(("brownian (rms)".to_string(), (2.0 * p.gamma * self.kt / self.dt).sqrt()));
        }
        let contact = self
            .contacts
            .iter()
            .filter(|c| c.i as usize == i || c.j as usize == i)
            .map(|c| c.normal_force)
            .fold(0.0, f64::max);
        terms.push(("contact".to_string(), contact));
        // A non-finite term is the culprit; otherwise the largest.
        let (name, value) = terms
            .iter()
            .find(|t| !t.1.is_finite())
            .or_else(|| terms.iter().max_by(|a, b| a.1.total_cmp(&b.1)))
            .cloned()
            .unwrap_or_else(|| ("none".to_string(), 0.0));
        Error::Runtime(format!(
            "blow-up at step {} (t = {:.6e} s): particle {i}: {what}; largest force term on it: {name} {value:.3e} N",
            self.step,
            self.time()
        ))
    }
}
