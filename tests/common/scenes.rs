//! Scene text the run tests (tests/pipeline.rs, tests/resume.rs) build their scenes from.

/// The opening of a scene named `name`: `count` cells (species `cells`, radius 0.5 um, density
/// 1080 kg/m^3) at volume (area) fraction `fraction`, then a `[domain]` table holding `domain`
/// (for instance `planar = true`). The caller appends its other tables.
pub fn cells(name: &str, count: usize, fraction: f64, domain: &str) -> String {
    format!(
        r#"
name = "{name}"
[[species]]
name = "cells"
count = {count}
volume_fraction = {fraction}
radius = 0.5e-6
density = 1080.0
[domain]
{domain}
"#
    )
}
