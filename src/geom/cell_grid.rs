//! A cell grid for finding every pair of particle centres closer than a cutoff, with the minimum
//! image along periodic box axes. Cost O(N) for bounded density instead of all pairs. Occupied
//! cells are found through a table over the box of cell keys when that box is small (a packed or
//! periodic scene), else through a hash map, which keeps memory O(N) however sparse the particles
//! are (an ensemble spread over a large open domain).

use rustc_hash::FxHashMap as HashMap;

use crate::geom::{SimBox, Vec3};

/// Particle indices binned into cubic cells of edge >= the cutoff.
#[derive(Debug, Clone)]
pub struct CellGrid {
    /// Cell edge per axis (>= cutoff; on periodic axes the period divided into whole cells).
    edge: [f64; 3],
    cutoff: f64,
    origin: Vec3,
    /// Number of cells along each periodic axis (cells wrap there); unused on open axes.
    wrap_cells: [i64; 3],
    sim_box: Option<SimBox>,
    /// Particle indices sorted by cell; a cell's are `order[start..end]` of its run.
    order: Vec<u32>,
    cells: CellIndex,
    /// The occupied cells in key order, `(key, start, end)`: pairs are visited in this order, the
    /// same in every process (a HashMap's iteration order is not), so sums over pairs are too.
    runs: Vec<([i64; 3], u32, u32)>,
}

impl CellGrid {
    /// Bins `positions` into cells of edge at least `cutoff`. Along periodic axes of `sim_box` the
    /// positions are wrapped into the box and the cells wrap around it. `cutoff` must be positive
    /// and, on periodic axes, at most half the box length (so that the minimum image is the only
    /// image within reach; callers check and report this).
    pub fn new(positions: &[Vec3], cutoff: f64, sim_box: Option<&SimBox>) -> Self {
        let sim_box = sim_box.copied().filter(|b| b.periodic.iter().any(|&p| p));
        let mut edge = [cutoff; 3];
        let mut wrap_cells = [0i64; 3];
        let mut origin = Vec3::zeros();
        if let Some(b) = &sim_box {
            let l = b.lengths();
            for k in 0..3 {
                if b.periodic[k] {
                    // A whole number of cells per period, each at least the cutoff long.
                    let n = ((l[k] / cutoff).floor() as i64).max(1);
                    wrap_cells[k] = n;
                    edge[k] = l[k] / n as f64;
                    origin[k] = b.lo[k];
                }
            }
        }
        let mut grid = CellGrid {
            edge,
            cutoff,
            origin,
            wrap_cells,
            sim_box,
            order: Vec::new(),
            cells: CellIndex::Hashed(HashMap::default()),
            runs: Vec::new(),
        };
        use rayon::prelude::*;
        let keys: Vec<[i64; 3]> = positions.par_iter().with_min_len(CELLS_PER_TASK).map(|p| grid.key(p)).collect();
        let dense = Dense::spanning(&keys);
        let order: Vec<u32> = match &dense {
            // Cell codes in key order: sorting (code, index) sorts by (key, index).
            Some(d) => {
                let mut coded: Vec<(u64, u32)> = keys.par_iter().enumerate().with_min_len(CELLS_PER_TASK).map(|(i, k)| (d.code(k), i as u32)).collect();
                coded.par_sort_unstable();
                coded.into_iter().map(|(_, i)| i).collect()
            }
            None => {
                let mut order: Vec<u32> = (0..positions.len() as u32).collect();
                // (key, index) orders totally: any sort, on any threads, gives this order.
                order.par_sort_unstable_by_key(|&i| (keys[i as usize], i));
                order
            }
        };
        let mut start = 0usize;
        while start < order.len() {
            let key = keys[order[start] as usize];
            let mut end = start + 1;
            while end < order.len() && keys[order[end] as usize] == key {
                end += 1;
            }
            grid.runs.push((key, start as u32, end as u32));
            start = end;
        }
        grid.cells = match dense {
            Some(d) => {
                let mut run_of = vec![u32::MAX; d.cells];
                for (r, (key, _, _)) in grid.runs.iter().enumerate() {
                    run_of[d.code(key) as usize] = r as u32;
                }
                CellIndex::Dense(d, run_of)
            }
            None => CellIndex::Hashed(grid.runs.iter().enumerate().map(|(r, &(key, _, _))| (key, r as u32)).collect()),
        };
        grid.order = order;
        grid
    }

    /// The run (start, end into `order`) of cell `key`, if occupied.
    fn cell(&self, key: &[i64; 3]) -> Option<(u32, u32)> {
        let r = match &self.cells {
            CellIndex::Dense(d, run_of) => *run_of.get(d.index(key)?)?,
            CellIndex::Hashed(map) => *map.get(key)?,
        };
        let &(_, s, e) = self.runs.get(r as usize)?;
        Some((s, e))
    }

    fn key(&self, p: &Vec3) -> [i64; 3] {
        let q = match &self.sim_box {
            Some(b) => b.wrap(p),
            None => *p,
        };
        std::array::from_fn(|k| {
            let c = ((q[k] - self.origin[k]) / self.edge[k]).floor() as i64;
            if self.wrap_cells[k] > 0 {
                c.rem_euclid(self.wrap_cells[k])
            } else {
                c
            }
        })
    }

    /// The separation `b - a`: minimum image along periodic axes.
    pub fn separation(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        match &self.sim_box {
            Some(bx) => bx.minimum_image(a, b),
            None => b - a,
        }
    }

    /// Calls `f(i, j, d)` once for every pair `i < j` whose centre separation `d = x_j - x_i`
    /// (minimum image) is shorter than `cutoff` (at most the cutoff the grid was built with).
    pub fn for_each_pair(&self, positions: &[Vec3], cutoff: f64, mut f: impl FnMut(usize, usize, Vec3)) {
        for run in &self.runs {
            self.pairs_from_run(run, positions, cutoff, &mut f);
        }
    }

    /// What `f(i, j, d)` keeps of every pair [`CellGrid::for_each_pair`] visits, in the order it
    /// visits them, computed in parallel over blocks of cells (the result does not depend on
    /// the threads).
    pub fn collect_pairs<T: Send>(
        &self,
        positions: &[Vec3],
        cutoff: f64,
        f: impl Fn(usize, usize, Vec3) -> Option<T> + Sync,
    ) -> Vec<T> {
        use rayon::prelude::*;
        let blocks: Vec<Vec<T>> = self
            .runs
            .par_chunks(CELLS_PER_TASK)
            .map(|runs| {
                let mut kept = Vec::new();
                for run in runs {
                    self.pairs_from_run(run, positions, cutoff, &mut |i, j, d| kept.extend(f(i, j, d)));
                }
                kept
            })
            .collect();
        blocks.into_iter().flatten().collect()
    }

    /// The pairs of one occupied cell with itself and the neighbouring cells of higher key.
    fn pairs_from_run(&self, &(key, s, e): &([i64; 3], u32, u32), positions: &[Vec3], cutoff: f64, f: &mut impl FnMut(usize, usize, Vec3)) {
        debug_assert!(cutoff <= self.cutoff * (1.0 + 1e-12));
        let cutoff2 = cutoff * cutoff;
        let mut neighbour_keys: [[i64; 3]; 27] = [[0; 3]; 27];
        let mut count = 0;
        let short_period = self.wrap_cells.iter().any(|&n| n > 0 && n < 3);
        let key = &key;
        // Each axis's three neighbouring cells, wrapped on periodic axes (the key is in 0..n).
        let along = |a: usize| -> [i64; 3] {
            std::array::from_fn(|o| {
                let (c, n) = (key[a] + o as i64 - 1, self.wrap_cells[a]);
                if n == 0 {
                    c
                } else if c < 0 {
                    c + n
                } else if c >= n {
                    c - n
                } else {
                    c
                }
            })
        };
        let (xs, ys, zs) = (along(0), along(1), along(2));
        for x in xs {
            for y in ys {
                for z in zs {
                    let nk = [x, y, z];
                    // Fewer than three cells per period: offsets -1 and +1 name one cell.
                    if !short_period || !neighbour_keys[..count].contains(&nk) {
                        neighbour_keys[count] = nk;
                        count += 1;
                    }
                }
            }
        }
        let members = &self.order[s as usize..e as usize];
        for nk in &neighbour_keys[..count] {
            // Each unordered pair of cells once, from the lower key (neighbourhood is
            // symmetric, also through the periodic wrap).
            if nk < key {
                continue;
            }
            let Some((ns, ne)) = self.cell(nk) else {
                continue;
            };
            let others = &self.order[ns as usize..ne as usize];
            let same_cell = nk == key;
            for &i in members {
                for &j in others {
                    if same_cell && i >= j {
                        continue;
                    }
                    let (lo, hi) = if i < j { (i, j) } else { (j, i) };
                    let d = self.separation(&positions[lo as usize], &positions[hi as usize]);
                    if d.norm_squared() < cutoff2 {
                        f(lo as usize, hi as usize, d);
                    }
                }
            }
        }
    }
}

/// How a cell's key finds its run: a table over the box of occupied keys when it has at most
/// [`DENSE_CELLS_PER_PARTICLE`] cells per particle (a lookup and no hashing: the hash map's
/// inserts, serial, had been half of the grid's build time), else a hash map (an ensemble spread
/// sparsely over a large open domain).
#[derive(Debug, Clone)]
enum CellIndex {
    /// The run of each cell of the box, `u32::MAX` if empty.
    Dense(Dense, Vec<u32>),
    Hashed(HashMap<[i64; 3], u32>),
}

/// Most cells per particle (plus [`DENSE_MIN_CELLS`]) for a dense table (4 bytes per cell): 1e4
/// spheres of 0.5 um at 1 % volume in a periodic box occupy about 1 cell in 30.
const DENSE_CELLS_PER_PARTICLE: u128 = 64;
const DENSE_MIN_CELLS: u128 = 4096;

/// The box of occupied cell keys, `lo` to `lo + dims - 1` per axis, numbered in key order.
#[derive(Debug, Clone, Copy)]
struct Dense {
    lo: [i64; 3],
    dims: [i64; 3],
    cells: usize,
}

impl Dense {
    /// The box of `keys`, if small enough for a table.
    fn spanning(keys: &[[i64; 3]]) -> Option<Dense> {
        use rayon::prelude::*;
        if keys.is_empty() {
            return None;
        }
        type Bounds = ([i64; 3], [i64; 3]);
        let widen = |(l1, h1): Bounds, (l2, h2): Bounds| -> Bounds {
            (std::array::from_fn(|a| l1[a].min(l2[a])), std::array::from_fn(|a| h1[a].max(h2[a])))
        };
        let (lo, hi) = keys.par_iter().with_min_len(CELLS_PER_TASK).map(|&k| (k, k)).reduce(|| ([i64::MAX; 3], [i64::MIN; 3]), widen);
        let span = |a: usize| (hi[a] as i128 - lo[a] as i128 + 1) as u128;
        let cells = span(0).checked_mul(span(1))?.checked_mul(span(2))?;
        (cells <= DENSE_CELLS_PER_PARTICLE * keys.len() as u128 + DENSE_MIN_CELLS)
            .then(|| Dense { lo, dims: std::array::from_fn(|a| span(a) as i64), cells: cells as usize })
    }

    /// The table index of `key`, if inside the box.
    fn index(&self, key: &[i64; 3]) -> Option<usize> {
        let mut code = 0usize;
        for a in 0..3 {
            let c = key[a].checked_sub(self.lo[a])?;
            if c < 0 || c >= self.dims[a] {
                return None;
            }
            code = code * self.dims[a] as usize + c as usize;
        }
        Some(code)
    }

    /// The index of a key inside the box (increasing with the key's lexicographic order).
    fn code(&self, key: &[i64; 3]) -> u64 {
        self.index(key).expect("a key of the box") as u64
    }
}

/// Occupied cells per rayon task in [`CellGrid::collect_pairs`].
const CELLS_PER_TASK: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_pairs(p: &[Vec3], cutoff: f64, b: Option<&SimBox>) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let d = match b {
                    Some(b) => b.minimum_image(&p[i], &p[j]),
                    None => p[j] - p[i],
                };
                if d.norm() < cutoff {
                    out.push((i, j));
                }
            }
        }
        out
    }

    fn lcg_points(n: usize, scale: f64) -> Vec<Vec3> {
        let mut s: u64 = 12345;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| Vec3::new(next() * scale, next() * scale, next() * scale))
            .collect()
    }

    #[test]
    fn collected_pairs_come_in_the_order_the_serial_visit_gives() {
        let p = lcg_points(3000, 20.0);
        let b = SimBox { lo: Vec3::zeros(), hi: Vec3::new(20.0, 20.0, 20.0), periodic: [true, true, true] };
        let g = CellGrid::new(&p, 1.3, Some(&b));
        let mut serial = Vec::new();
        g.for_each_pair(&p, 1.3, |i, j, _| serial.push((i, j)));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let parallel = pool.install(|| g.collect_pairs(&p, 1.3, |i, j, _| Some((i, j))));
        assert!(serial.len() > 1000, "{} pairs", serial.len());
        assert_eq!(parallel, serial);
    }

    #[test]
    fn grid_pairs_equal_all_pairs_in_open_space() {
        let p = lcg_points(400, 10.0);
        let g = CellGrid::new(&p, 1.3, None);
        let mut got = Vec::new();
        g.for_each_pair(&p, 1.3, |i, j, _| got.push((i, j)));
        got.sort();
        assert_eq!(got, brute_pairs(&p, 1.3, None));
    }

    #[test]
    fn cells_spread_sparsely_are_hashed_and_give_the_same_pairs_as_a_table() {
        let p = lcg_points(400, 10.0);
        let far: Vec<Vec3> = p.iter().enumerate().map(|(k, q)| if k % 2 == 0 { *q } else { q + Vec3::new(1e6, -3e5, 0.0) }).collect();
        for (points, hashed) in [(&p, false), (&far, true)] {
            let g = CellGrid::new(points, 1.3, None);
            assert_eq!(matches!(g.cells, CellIndex::Hashed(_)), hashed);
            let mut got = Vec::new();
            g.for_each_pair(points, 1.3, |i, j, _| got.push((i, j)));
            got.sort();
            assert_eq!(got, brute_pairs(points, 1.3, None), "hashed {hashed}");
            assert!(got.len() > 100, "{} pairs", got.len());
        }
    }

    #[test]
    fn grid_pairs_equal_minimum_image_pairs_in_periodic_box() {
        let p = lcg_points(400, 10.0);
        for periodic in [[true, true, true], [true, false, true]] {
            let b = SimBox {
                lo: Vec3::zeros(),
                hi: Vec3::new(10.0, 10.0, 10.0),
                periodic,
            };
            // 2.6 gives three cells per period, 4.9 only two (offsets -1 and +1 coincide).
            for cutoff in [2.6, 4.9] {
                let g = CellGrid::new(&p, cutoff, Some(&b));
                let mut got = Vec::new();
                g.for_each_pair(&p, cutoff, |i, j, _| got.push((i, j)));
                got.sort();
                assert_eq!(got, brute_pairs(&p, cutoff, Some(&b)));
            }
        }
    }
}
