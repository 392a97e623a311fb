//! Which rule sets a scene's step, and how scene.resolved.toml records it.

/// The step a scene runs at and the rule that chose it (recorded in scene.resolved.toml).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeStepChoice {
    /// The step (s).
    pub dt: f64,
    /// "given", "brownian", "interaction_range" or "contact".
    pub rule: &'static str,
    /// The Brownian rule's step (s), [`super::brownian_dt`].
    pub brownian_dt: f64,
    /// The step resolving the surface forces' range (s), if any surface force is on.
    pub interaction_dt: Option<f64>,
    /// The spring-dashpot contact's step (s): 1/50 of the shortest undamped contact time, if that model is on.
    pub contact_dt: Option<f64>,
    pub resolve_interactions: bool,
    pub resolve_encounters: bool,
}

impl TimeStepChoice {
    /// One TOML comment line stating the rule, for scene.resolved.toml.
    pub fn as_comment(&self) -> String {
        let range = match self.interaction_dt {
            Some(t) => format!("{t:.4e} s"),
            None => "none (no surface force)".to_string(),
        };
        let why = match self.rule {
            "given" => "run.dt given".to_string(),
            "interaction_range" if self.resolve_encounters => {
                "auto with resolve_encounters = true: the step resolving open encounters is the smaller".to_string()
            }
            "interaction_range" => "auto with resolve_interactions = true: the interaction range's step is the smaller".to_string(),
            "contact" => "auto: the spring-dashpot contact's step (1/50 of the shortest contact time) is the smaller".to_string(),
            _ if self.resolve_encounters => "auto with resolve_encounters = true: the Brownian step is the smaller".to_string(),
            _ if self.resolve_interactions => "auto with resolve_interactions = true: the Brownian step is the smaller".to_string(),
            _ => "auto: the Brownian step (resolve_interactions = false; approaches inside the interaction range are not resolved, capture and bonds are handled by the limiter and implicit bonds)".to_string(),
        };
        let contact = match self.contact_dt {
            Some(t) => format!(", spring-dashpot contact rule {t:.4e} s"),
            None => String::new(),
        };
        format!(
            "# run.dt = {:.6e} s, rule {}: {why}; Brownian rule {:.4e} s, interaction-range rule {range}{contact}\n",
            self.dt, self.rule, self.brownian_dt
        )
    }
}

/// The auto rule's step and its name: the interaction range's step where it is asked for
/// (`resolve_interactions`) and shorter than the Brownian one, else the Brownian step.
pub fn auto_choice(brownian_dt: f64, interaction_dt: Option<f64>, resolve_interactions: bool) -> (f64, &'static str) {
    match interaction_dt {
        Some(t) if resolve_interactions && t < brownian_dt => (t, "interaction_range"),
        _ => (brownian_dt, "brownian"),
    }
}
