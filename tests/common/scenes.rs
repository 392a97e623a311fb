//! Scene text the run tests (tests/pipeline.rs, tests/resume.rs, tests/plane_walls.rs,
//! tests/vessel.rs) build their scenes from.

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

/// `count` heavy adhesive spheres (0.5 um, 4000 kg/m^3: they settle at 2.4 um/s; 0.1 M and
/// -5 mV, so every pair attracts and the bond solve takes the pairs) in a domain of `boundary`
/// and edges `size` (TOML array, m), run seed `seed`: tests/plane_walls.rs and tests/vessel.rs.
pub fn settling_adhesive(count: usize, boundary: &str, size: &str, seed: u64) -> String {
    settling_adhesive_in(count, &format!("boundary = \"{boundary}\"\nsize = {size}"), seed)
}

/// [`settling_adhesive`] with the `[domain]` section's lines given (a container mesh, say).
pub fn settling_adhesive_in(count: usize, domain: &str, seed: u64) -> String {
    format!(
        r#"
[[species]]
count = {count}
radius = 0.5e-6
density = 4000.0
[domain]
{domain}
[chemistry]
ionic_strength_mol_per_l = 0.1
[chemistry.species.species0]
zeta = -0.005
[interactions.jkr]
work_of_adhesion = 1e-3
[run]
dt = "auto"
duration = 1.0
seed = {seed}
"#
    )
}

/// `cells` cells (0.5 um, 1050 kg/m^3, -18 mV) and `clay` clay particles (1 um, 2650 kg/m^3,
/// +20 mV) in a cylindrical vessel `edge` (m) across and tall, at 10 mM with the default
/// interactions: the cells repel each other behind a barrier and pair in their secondary
/// minimum, the clay collects them (tests/vessel.rs, tests/threads.rs). The caller appends
/// `[run]`.
pub fn cells_and_clay_in_a_vessel(name: &str, cells: usize, clay: usize, edge: f64) -> String {
    format!(
        r#"
name = "{name}"
[[species]]
name = "cells"
radius = 0.5e-6
density = 1050
count = {cells}
[[species]]
name = "clay"
radius = 1e-6
density = 2650
count = {clay}
[domain]
boundary = "cylinder"
size = [{edge:e}, {edge:e}, {edge:e}]
[chemistry]
ionic_strength_mol_per_l = 0.01
[chemistry.species.cells]
zeta = -0.018
[chemistry.species.clay]
zeta = 0.020
[interactions]
"#
    )
}
