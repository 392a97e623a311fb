//! Initial placement: radii drawn per species, centres by random sequential addition without overlap.

use crate::error::{Error, Result};
use crate::scene::{Boundary, RadiusDistribution, RadiusSpec, ResolvedScene};
use crate::geom::{SimBox, Vec3};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, LogNormal, Normal, StandardNormal};
use std::collections::HashMap;
use std::path::Path;

/// Tries per particle before placement gives up: random sequential addition jams near a volume
/// fraction of 0.38 (3D) or an area fraction of 0.547 (2D); well below that a free spot is found
/// in a few tries.
const TRIES_PER_PARTICLE: usize = 20_000;

/// Draws one radius.
pub fn draw_radius<R: Rng>(spec: &RadiusSpec, rng: &mut R) -> f64 {
    let (lo, hi) = (spec.lower_bound(), spec.upper_bound());
    loop {
        let r = match *spec {
            RadiusSpec::Value(r) => return r,
            RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma }) => {
                // The same draw as `LogNormal::sample`, with its z-score kept: inside the 4-sigma
                // cut a draw can fall outside [lo, hi] by round-off only (exp(ln m) need not be
                // m), and with sigma = 0 every draw would, so it is clamped, not redrawn.
                let z: f64 = StandardNormal.sample(rng);
                let r = LogNormal::new(median.ln(), sigma).expect("checked sigma").from_zscore(z);
                if z.abs() <= 4.0 {
                    return r.clamp(lo, hi);
                }
                r
            }
            RadiusSpec::Distribution(RadiusDistribution::Normal { mean, std }) => {
                Normal::new(mean, std).expect("checked std").sample(rng)
            }
            RadiusSpec::Distribution(RadiusDistribution::Uniform { min, max }) => {
                if max > min { rng.random_range(min..=max) } else { min }
            }
        };
        // Draws beyond the 4-sigma bounds the box and cells were sized for are redrawn.
        if r >= lo && r <= hi && r > 0.0 {
            return r;
        }
    }
}

/// Placed particles: species index, radius and centre, larger particles first.
pub struct Placement {
    pub species: Vec<u32>,
    pub radii: Vec<f64>,
    pub positions: Vec<Vec3>,
}

/// A grid of cells, each at least one largest diameter wide and a whole number of them per box edge
/// (so that periodic wrap-around maps neighbours to neighbours), for overlap tests during placement.
struct Grid {
    lo: Vec3,
    cell: Vec3,
    counts: [i64; 3],
    periodic: [bool; 3],
    cells: HashMap<[i64; 3], Vec<usize>>,
}

impl Grid {
    fn new(sim_box: &SimBox, min_cell: f64) -> Self {
        let l = sim_box.lengths();
        let mut counts = [1i64; 3];
        let mut cell = Vec3::repeat(1.0);
        for a in 0..3 {
            if l[a] > 0.0 {
                counts[a] = ((l[a] / min_cell).floor() as i64).max(1);
                cell[a] = l[a] / counts[a] as f64;
            }
        }
        Grid { lo: sim_box.lo, cell, counts, periodic: sim_box.periodic, cells: HashMap::new() }
    }

    fn key(&self, p: &Vec3) -> [i64; 3] {
        let mut k = [0i64; 3];
        for a in 0..3 {
            k[a] = (((p[a] - self.lo[a]) / self.cell[a]).floor() as i64).clamp(0, self.counts[a] - 1);
        }
        k
    }

    /// The cell `key + offset`, wrapped along periodic axes.
    fn neighbour(&self, key: [i64; 3], offset: [i64; 3]) -> [i64; 3] {
        let mut c = key;
        for a in 0..3 {
            c[a] += offset[a];
            if self.periodic[a] {
                c[a] = c[a].rem_euclid(self.counts[a]);
            }
        }
        c
    }
}

/// Places every particle of a resolved scene; `rng` drives radii and positions.
pub fn place<R: Rng>(scene: &ResolvedScene, sim_box: &SimBox, rng: &mut R, file: &Path) -> Result<Placement> {
    let planar = scene.is_planar();
    let mut drawn: Vec<(u32, f64)> = Vec::new();
    for (s, species) in scene.species.iter().enumerate() {
        let n = species.count.expect("resolved count");
        for _ in 0..n {
            drawn.push((s as u32, draw_radius(&species.radius, rng)));
        }
    }
    // Largest first: they are the hardest to fit once the box fills.
    drawn.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let r_max = drawn.first().map_or(0.0, |d| d.1);
    let mut grid = Grid::new(sim_box, 2.0 * r_max);
    let lengths = sim_box.lengths();
    let walls = scene.domain.boundary != Boundary::Periodic;
    let vessel = scene.domain.vessel();
    let container = scene.domain.mesh.as_ref().map(|m| m.inside());
    let mut positions: Vec<Vec3> = Vec::with_capacity(drawn.len());
    let reach = 1i64;
    for (k, &(species, r)) in drawn.iter().enumerate() {
        let mut placed = None;
        for _ in 0..TRIES_PER_PARTICLE {
            let mut p = Vec3::zeros();
            for a in 0..if planar { 2 } else { 3 } {
                // Against walls the whole sphere stays inside the box.
                let (lo, hi) = if walls { (r, lengths[a] - r) } else { (0.0, lengths[a]) };
                p[a] = sim_box.lo[a] + rng.random_range(lo..hi);
            }
            // In a vessel, a try outside its side is a try lost (pi/4 of the box is inside); in a
            // container mesh, a try outside it or closer to its wall than the radius.
            if vessel.is_some_and(|v| !v.holds(&p, r)) || container.as_ref().is_some_and(|c| !c.holds(&p, r)) {
                continue;
            }
            let key = grid.key(&p);
            let mut free = true;
            'search: for dx in -reach..=reach {
                for dy in -reach..=reach {
                    for dz in if planar { 0..=0 } else { -reach..=reach } {
                        let c = grid.neighbour(key, [dx, dy, dz]);
                        if let Some(list) = grid.cells.get(&c) {
                            for &j in list {
                                let d = sim_box.minimum_image(&p, &positions[j]).norm();
                                if d < r + drawn[j].1 {
                                    free = false;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            if free {
                placed = Some(p);
                break;
            }
        }
        let Some(p) = placed else {
            let fraction: f64 = scene.species.iter().map(|s| s.volume_fraction.unwrap_or(0.0)).sum();
            return Err(Error::input(
                file,
                format!(
                    "species[{species}]: could not place particle {} of {} without overlap ({} tries) at total {} fraction {fraction:.3}; random placement jams near {}: lower the fraction or enlarge domain.size",
                    k + 1,
                    drawn.len(),
                    TRIES_PER_PARTICLE,
                    if planar { "area" } else { "volume" },
                    if planar { "0.55" } else { "0.38" },
                ),
            ));
        };
        grid.cells.entry(grid.key(&p)).or_default().push(k);
        positions.push(p);
    }
    // Number the particles along a Morton (Z-order) curve over the placement cells: neighbours in
    // space become neighbours in memory, which keeps Rapier's and our per-particle loops in cache.
    let mut order: Vec<usize> = (0..positions.len()).collect();
    let keys: Vec<u64> = positions.iter().map(|p| morton_key(grid.key(p))).collect();
    order.sort_by_key(|&k| (keys[k], k));
    Ok(Placement {
        species: order.iter().map(|&k| drawn[k].0).collect(),
        radii: order.iter().map(|&k| drawn[k].1).collect(),
        positions: order.iter().map(|&k| positions[k]).collect(),
    })
}

/// Interleaves the low 21 bits of three cell indices into a Morton code.
fn morton_key(cell: [i64; 3]) -> u64 {
    fn spread(v: i64) -> u64 {
        let mut x = (v as u64) & 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
        x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
        x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
        x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
        (x | (x << 2)) & 0x1249_2492_4924_9249
    }
    spread(cell[0]) | (spread(cell[1]) << 1) | (spread(cell[2]) << 2)
}
