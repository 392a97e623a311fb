//! The bond solve's constraints grouped into islands: sets of bonds and guards joined through
//! shared particles. A Gauss-Seidel correction moves only its own pair's particles, so islands
//! share nothing and each is swept to its own convergence
//! ([`super::SurfaceForces::hold_bonds`]): a step's small clusters stop after a sweep or two
//! instead of being swept as often as its slowest aggregate needs. Within an island the
//! constraints keep their order, so each island's sweeps are the global sweeps' restricted to it.

use crate::geom::UnionFind;

/// The islands of one step's constraints, with buffers kept between steps.
#[derive(Debug, Default)]
pub struct SweepIslands {
    /// Sets over the particles, all singletons between calls.
    sets: UnionFind,
    particles: usize,
    /// Particles some constraint touched this step (isolated again at the next call).
    touched: Vec<u32>,
    /// Island of each set's root particle this step, or `u32::MAX`.
    island_of_root: Vec<u32>,
    /// Each constraint's island.
    island: Vec<u32>,
    /// Constraint indices grouped by island, in increasing order within one.
    order: Vec<u32>,
    /// Island k's constraints: `order[starts[k]..starts[k + 1]]`.
    starts: Vec<usize>,
}

impl SweepIslands {
    /// Groups the constraints, given as the particle pairs they join in their sweep order, over
    /// `n` particles. Islands are numbered by their first constraint.
    pub fn group(&mut self, n: usize, pairs: &[(u32, u32)]) {
        if self.particles != n {
            self.sets = UnionFind::new(n);
            self.island_of_root = vec![u32::MAX; n];
            self.particles = n;
            self.touched.clear();
        }
        for &x in &self.touched {
            self.sets.isolate(x as usize);
        }
        self.touched.clear();
        for &(i, j) in pairs {
            self.touched.extend([i, j]);
            self.sets.union(i as usize, j as usize);
        }
        self.island.clear();
        self.starts.clear();
        for &(i, _) in pairs {
            let root = self.sets.find(i as usize);
            if self.island_of_root[root] == u32::MAX {
                self.island_of_root[root] = self.starts.len() as u32;
                self.starts.push(0);
            }
            let k = self.island_of_root[root];
            self.island.push(k);
            self.starts[k as usize] += 1;
        }
        // Counts to starts, then a stable counting sort of the constraints by island.
        let mut total = 0;
        for s in &mut self.starts {
            (*s, total) = (total, total + *s);
        }
        self.starts.push(total);
        self.order.clear();
        self.order.resize(total, 0);
        let mut next = self.starts.clone();
        for (c, &k) in self.island.iter().enumerate() {
            self.order[next[k as usize]] = c as u32;
            next[k as usize] += 1;
        }
        for &x in &self.touched {
            self.island_of_root[x as usize] = u32::MAX;
        }
    }

    /// The number of islands.
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Island `k`'s constraints (indices into the pairs given to [`Self::group`]), in order.
    pub fn members(&self, k: usize) -> &[u32] {
        &self.order[self.starts[k]..self.starts[k + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::SweepIslands;

    /// Islands by brute force: constraints joined by a shared particle, closed transitively.
    fn reference(pairs: &[(u32, u32)]) -> Vec<Vec<u32>> {
        let mut label: Vec<usize> = (0..pairs.len()).collect();
        loop {
            let mut changed = false;
            for a in 0..pairs.len() {
                for b in 0..pairs.len() {
                    let (p, q) = (pairs[a], pairs[b]);
                    let share = p.0 == q.0 || p.0 == q.1 || p.1 == q.0 || p.1 == q.1;
                    if share && label[b] > label[a] {
                        label[b] = label[a];
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let mut firsts: Vec<usize> = label.clone();
        firsts.sort_unstable();
        firsts.dedup();
        firsts.iter().map(|&l| (0..pairs.len() as u32).filter(|&c| label[c as usize] == l).collect()).collect()
    }

    #[test]
    fn islands_are_the_connected_sets_of_constraints_in_order_and_the_buffers_reset() {
        let mut islands = SweepIslands::default();
        let steps: [&[(u32, u32)]; 3] = [
            &[(0, 1), (5, 6), (1, 2), (7, 8), (2, 0), (6, 9), (3, 4)],
            // The next step joins what was apart and parts what was joined.
            &[(1, 5), (0, 1), (8, 9), (2, 3), (9, 7)],
            &[],
        ];
        for pairs in steps {
            islands.group(10, pairs);
            let got: Vec<Vec<u32>> = (0..islands.len()).map(|k| islands.members(k).to_vec()).collect();
            assert_eq!(got, reference(pairs), "{pairs:?}");
        }
        islands.group(10, &[(4, 3)]);
        assert_eq!((islands.len(), islands.members(0)), (1, &[0u32][..]));
    }
}
