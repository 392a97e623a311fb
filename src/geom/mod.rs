//! The geometry floor: vectors, the simulation box with its minimum image, the cell grid for
//! neighbour pairs and one union-find. Every layer above (forces, engine, analysis, io) stands on
//! these; they import nothing of the crate but each other (docs/architecture.md).

mod cell_grid;
mod union_find;

pub use cell_grid::CellGrid;
pub use union_find::UnionFind;

use nalgebra::Vector3;

/// A position or vector in SI units (or, for particle files, the file's own length unit).
pub type Vec3 = Vector3<f64>;

/// Spatial dimension of a scene or particle file. Planar (2D) sets keep z = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Dim {
    Two,
    Three,
}

impl Dim {
    /// 2 or 3.
    pub fn count(self) -> usize {
        match self {
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }
}

/// An axis-aligned simulation box `[lo, hi)`, periodic or not along each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBox {
    pub lo: Vec3,
    pub hi: Vec3,
    pub periodic: [bool; 3],
}

impl SimBox {
    /// Edge lengths `hi - lo`.
    pub fn lengths(&self) -> Vec3 {
        self.hi - self.lo
    }

    /// The minimum-image separation `b - a` along periodic axes; plain difference elsewhere.
    pub fn minimum_image(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = b - a;
        let l = self.lengths();
        for k in 0..3 {
            if self.periodic[k] {
                d[k] -= l[k] * (d[k] / l[k]).round();
            }
        }
        d
    }

    /// `p` mapped into `[lo, hi)` along periodic axes.
    pub fn wrap(&self, p: &Vec3) -> Vec3 {
        let mut q = *p;
        let l = self.lengths();
        for k in 0..3 {
            if self.periodic[k] {
                q[k] = self.lo[k] + (q[k] - self.lo[k]).rem_euclid(l[k]);
                // rem_euclid can return l itself for tiny negative inputs.
                if q[k] >= self.hi[k] {
                    q[k] = self.lo[k];
                }
            }
        }
        q
    }
}
