//! Scenes and worlds for the validation cases: built in code, so validation needs no files.

use crate::engine::{InitialParticles, World};
use crate::error::{Error, Result};
use crate::theory::dlvo::DlvoPair;
use crate::scene::{ResolvedScene, Scene};
use crate::geom::Vec3;
use std::path::Path;

/// Radius, density, viscosity and temperature of the validation particle: a 1 um cell in water.
pub const RADIUS: f64 = 0.5e-6;
pub const DENSITY: f64 = 1050.0;
pub const VISCOSITY: f64 = 0.89e-3;
pub const TEMPERATURE: f64 = 298.15;

/// The name validation scenes carry in messages.
pub fn file() -> &'static Path {
    Path::new("validation scene")
}

/// Parses and resolves scene text.
pub fn scene(text: &str) -> Result<ResolvedScene> {
    Scene::parse(text, file())?.resolve(file())
}

/// The pair law of the scene's first species pair (its surface interactions resolved as a
/// run would resolve them); an input error when the scene has none on.
pub fn first_pair_law(s: &ResolvedScene) -> Result<DlvoPair> {
    let (_, interactions) = s
        .surface_interactions()
        .map_err(|e| Error::Runtime(format!("validation scene: {}: {}", e.key, e.message)))?;
    interactions
        .map(|i| i.pairs[0].law)
        .ok_or_else(|| Error::Input("validation scene: surface interactions must be on".into()))
}

/// A world of one species of radius `radius` at the given positions.
pub fn world_with(scene: &ResolvedScene, positions: Vec<Vec3>, radius: f64) -> Result<World> {
    let n = positions.len();
    World::with_particles(
        scene,
        InitialParticles { species: vec![0; n], radii: vec![radius; n], positions, velocities: Vec::new() },
        file(),
    )
}

/// `n` sites of a square (planar) or cubic lattice of spacing `spacing`, starting half a spacing in.
pub fn lattice(n: usize, spacing: f64, planar: bool) -> Vec<Vec3> {
    let per_side = if planar { (n as f64).sqrt().ceil() as usize } else { (n as f64).cbrt().ceil() as usize };
    let mut p = Vec::with_capacity(n);
    'fill: for k in 0..if planar { 1 } else { per_side } {
        for j in 0..per_side {
            for i in 0..per_side {
                if p.len() == n {
                    break 'fill;
                }
                let z = if planar { 0.0 } else { (k as f64 + 0.5) * spacing };
                p.push(Vec3::new((i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing, z));
            }
        }
    }
    p
}

/// A periodic box of `n` free particles on a lattice 40 radii apart (none meet within a case),
/// gravity off, with `dt` (None: auto) and `extra` scene text.
pub fn dilute(n: usize, planar: bool, dt: Option<f64>, extra: &str) -> Result<(ResolvedScene, Vec<Vec3>)> {
    let spacing = 40.0 * RADIUS;
    let positions = lattice(n, spacing, planar);
    let per_side = if planar { (n as f64).sqrt().ceil() } else { (n as f64).cbrt().ceil() };
    let edge = per_side * spacing;
    let size = if planar { format!("[{edge:e}, {edge:e}]") } else { format!("[{edge:e}, {edge:e}, {edge:e}]") };
    let dt = dt.map_or("\"auto\"".to_string(), |d| format!("{d:e}"));
    let text = format!(
        r#"
        [[species]]
        volume_fraction = 1e-5
        radius = {RADIUS:e}
        density = {DENSITY}
        [fluid]
        viscosity = {VISCOSITY:e}
        temperature = {TEMPERATURE}
        [gravity]
        enabled = false
        [domain]
        planar = {planar}
        size = {size}
        [run]
        dt = {dt}
        steps = 1000
        seed = 11
        {extra}
        "#
    );
    Ok((scene(&text)?, positions))
}
