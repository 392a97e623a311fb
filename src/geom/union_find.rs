//! Disjoint sets: aggregates from contacts, pieces and patches of the 3D surface, clusters joined
//! across periodic faces.

/// Disjoint sets over `0..n` with path halving and union by size. Only membership is defined:
/// which element is a set's root is not (callers label sets by their own rule, e.g. lowest index).
#[derive(Debug, Clone, Default)]
pub struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    pub fn new(n: usize) -> Self {
        UnionFind { parent: (0..n).collect(), size: vec![1; n] }
    }

    /// The root of `x`'s set.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Joins the sets of `a` and `b`; whether they were apart.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
        true
    }

    /// Makes `x` a set of its own again. Sound only when every element whose path may lead
    /// through `x` is isolated too (a caller reusing the structure for a subset of elements
    /// isolates all of them before its unions).
    pub fn isolate(&mut self, x: usize) {
        self.parent[x] = x;
        self.size[x] = 1;
    }

    /// The number of elements in `x`'s set.
    pub fn set_size(&mut self, x: usize) -> usize {
        let root = self.find(x);
        self.size[root]
    }
}

#[cfg(test)]
mod tests {
    use super::UnionFind;

    #[test]
    fn unions_give_the_components_and_their_sizes() {
        let mut sets = UnionFind::new(6);
        assert!(sets.union(0, 1));
        assert!(sets.union(2, 3));
        assert!(sets.union(1, 3));
        assert!(!sets.union(0, 2), "already one set");
        let root = sets.find(0);
        assert!((0..4).all(|k| sets.find(k) == root));
        assert_ne!(sets.find(4), root);
        assert_ne!(sets.find(4), sets.find(5));
        assert_eq!(sets.set_size(3), 4);
        assert_eq!(sets.set_size(5), 1);
    }
}
