//! The relative rotational mobility of the two branches that a spanning-tree bond joins: how far
//! the bond rolls per unit rolling torque over a step (rad/(N m)) when the rest of its cluster is
//! held rigid, so that each side moves as one rigid body (free-draining drag, overdamped or not:
//! each particle enters by its step's displacement per force).
//!
//! A sticking bond keeps its two particles' material points at the contact together (no
//! separation, no slip): instantaneously a ball joint at the contact point P. With P's velocity V
//! and the two sides' angular velocities, side A's particle k moves at V + Omega_A x s_k
//! (s_k = r_k - P), so A's resistance about P is, in 3x3 blocks,
//!
//! ```text
//!   [ Z I    -[S]x ]    Z = sum zeta_k,  S = sum zeta_k s_k,
//!   [ [S]x    J    ]    J = sum zeta_k (|s_k|^2 I - s_k s_k^T) + sum zeta_r,k I,
//! ```
//!
//! and equal and opposite torques +-tau on the two sides with no net force give the relative
//! rotation omega = Omega_B - Omega_A = M tau with
//!
//! ```text
//!   M = J_A^-1 + J_B^-1 + G K^-1 G^T,   G = J_A^-1 [S_A]x - J_B^-1 [S_B]x,
//!   K = (Z_A + Z_B) I + [S_A]x J_A^-1 [S_A]x + [S_B]x J_B^-1 [S_B]x
//! ```
//!
//! (eliminating the two angular velocities, then V: the first two terms are the mobility with P
//! pinned, the third what P's freedom to move adds). For a free dimer of equal spheres this is
//! the pure counter-rotation about the centres, 2/zeta_r per tangential component (unequal
//! spheres would slip counter-rotating, and roll more slowly); a
//! cell on a branch of far larger drag rolls about the contact point on a branch that hardly
//! moves, 1/(zeta a^2 + zeta_r). Held other bonds make it a lower bound on the mobility of a
//! bond among freely rolling neighbours, as the pair's own formula was an upper bound that did
//! not see the branches at all.
//!
//! A side's sums come from subtree sums over the spanning tree (zeroth, first and second moments
//! of the drag, and the rotational drag), so a cluster's bonds all cost O(cluster).

use crate::geom::Vec3;
use nalgebra::Matrix3;

/// Drag sums of a set of particles, in the frame of the cluster's relative positions: total drag
/// (per step: force per displacement), first and second moments of it, total rotational drag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DragSums {
    zeta: f64,
    first: Vec3,
    second: Matrix3<f64>,
    zeta_r: f64,
}

impl DragSums {
    pub(super) fn zero() -> Self {
        DragSums { zeta: 0.0, first: Vec3::zeros(), second: Matrix3::zeros(), zeta_r: 0.0 }
    }

    /// One particle at `r` of translational and rotational drag `zeta` and `zeta_r`.
    pub(super) fn particle(r: Vec3, zeta: f64, zeta_r: f64) -> Self {
        DragSums { zeta, first: r * zeta, second: r * r.transpose() * zeta, zeta_r }
    }

    pub(super) fn add(&mut self, other: &DragSums) {
        self.zeta += other.zeta;
        self.first += other.first;
        self.second += other.second;
        self.zeta_r += other.zeta_r;
    }

    /// The sums of the particles in `self` that are not in `part` (a subset of them).
    pub(super) fn without(&self, part: &DragSums) -> DragSums {
        DragSums { zeta: self.zeta - part.zeta, first: self.first - part.first, second: self.second - part.second, zeta_r: self.zeta_r - part.zeta_r }
    }

    /// About the point `p`: the first moment S and the rotational resistance J (module doc).
    fn about(&self, p: &Vec3) -> (Vec3, Matrix3<f64>) {
        let s = self.first - p * self.zeta;
        let q = self.second - self.first * p.transpose() - p * self.first.transpose() + p * p.transpose() * self.zeta;
        (s, Matrix3::identity() * (q.trace() + self.zeta_r) - q)
    }
}

/// The relative rotation of side `b` against side `a` per equal and opposite torque (on b, minus
/// it on a) about their joint at `contact`; `None` if a side's rotational resistance or the
/// joint's translational one cannot be inverted (no drag).
pub(super) fn relative_rotation_mobility(a: &DragSums, b: &DragSums, contact: &Vec3) -> Option<Matrix3<f64>> {
    let ((sa, ja), (sb, jb)) = (a.about(contact), b.about(contact));
    let (ja_inv, jb_inv) = (ja.try_inverse()?, jb.try_inverse()?);
    let (xa, xb) = (sa.cross_matrix(), sb.cross_matrix());
    let k = Matrix3::identity() * (a.zeta + b.zeta) + xa * ja_inv * xa + xb * jb_inv * xb;
    let g = ja_inv * xa - jb_inv * xb;
    Some(ja_inv + jb_inv + g * k.try_inverse()? * g.transpose())
}

/// The scalar rolling mobility of a bond of unit normal `n` from its relative rotation mobility
/// `m`: about z when `planar`; else the mean over the tangent plane, with the twist about `n`
/// held (a twisting constraint torque along n) when `twist_held`, free otherwise.
pub(super) fn rolling_mobility(m: &Matrix3<f64>, n: &Vec3, planar: bool, twist_held: bool) -> f64 {
    if planar {
        return m[(2, 2)];
    }
    let mn = m * n;
    let held = if twist_held { m - mn * mn.transpose() / n.dot(&mn) } else { *m };
    0.5 * (held.trace() - n.dot(&(held * n)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stokes drags of a sphere of radius `a` in a fluid of viscosity 1 (per unit time).
    fn sphere(r: Vec3, a: f64) -> DragSums {
        let pi = std::f64::consts::PI;
        DragSums::particle(r, 6.0 * pi * a, 8.0 * pi * a * a * a)
    }

    /// The same mobility by another route: each side a free rigid body (6 velocities about the
    /// origin, resistance summed over its spheres), joined by the Lagrange multiplier of the
    /// equal velocity of their material points at `contact`; the saddle-point system is solved
    /// as a whole for unit torques along x, y and z.
    fn by_multipliers(a: &[(Vec3, f64)], b: &[(Vec3, f64)], contact: Vec3) -> Matrix3<f64> {
        let pi = std::f64::consts::PI;
        let mut system = nalgebra::DMatrix::<f64>::zeros(15, 15);
        for (side, spheres) in [a, b].into_iter().enumerate() {
            let o = 6 * side;
            for &(r, radius) in spheres {
                // Velocity of the sphere's centre: v + omega x r = v - [r]x omega.
                let (zeta, zeta_r) = (6.0 * pi * radius, 8.0 * pi * radius.powi(3));
                let mut map = nalgebra::DMatrix::<f64>::zeros(3, 6);
                map.view_mut((0, 0), (3, 3)).copy_from(&Matrix3::identity());
                map.view_mut((0, 3), (3, 3)).copy_from(&-r.cross_matrix());
                let mut block = map.transpose() * &map * zeta;
                for d in 3..6 {
                    block[(d, d)] += zeta_r;
                }
                let mut view = system.view_mut((o, o), (6, 6));
                view += block;
            }
            // Material velocity at the contact, + for b and - for a.
            let sign = if side == 0 { -1.0 } else { 1.0 };
            let mut c = nalgebra::DMatrix::<f64>::zeros(3, 6);
            c.view_mut((0, 0), (3, 3)).copy_from(&(Matrix3::identity() * sign));
            c.view_mut((0, 3), (3, 3)).copy_from(&(-contact.cross_matrix() * sign));
            system.view_mut((12, o), (3, 6)).copy_from(&c);
            system.view_mut((o, 12), (6, 3)).copy_from(&c.transpose());
        }
        let lu = system.lu();
        let mut m = Matrix3::zeros();
        for axis in 0..3 {
            let mut rhs = nalgebra::DVector::<f64>::zeros(15);
            rhs[9 + axis] = 1.0;
            rhs[3 + axis] = -1.0;
            let q = lu.solve(&rhs).unwrap();
            for d in 0..3 {
                m[(d, axis)] = q[9 + d] - q[3 + d];
            }
        }
        m
    }

    fn sums(spheres: &[(Vec3, f64)]) -> DragSums {
        let mut total = DragSums::zero();
        for &(r, a) in spheres {
            total.add(&sphere(r, a));
        }
        total
    }

    #[test]
    fn a_free_dimer_of_equal_spheres_counter_rotates_about_its_centres() {
        // Rolling of an equal dimer is pure counter-rotation, 2/zeta_r per tangential component;
        // twisting is 1/zeta_r,i + 1/zeta_r,j for any radii.
        let pi = std::f64::consts::PI;
        let (n, t, origin) = (Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.8, 0.0, -0.6), Vec3::new(0.3, -0.2, 1.0));
        for (ai, aj) in [(1.0, 1.0), (0.5, 2.0)] {
            let (a, b) = (sphere(origin, ai), sphere(origin + n * (ai + aj), aj));
            let m = relative_rotation_mobility(&a, &b, &(origin + n * ai)).unwrap();
            let exact = 1.0 / (8.0 * pi * ai * ai * ai) + 1.0 / (8.0 * pi * aj * aj * aj);
            let twist = n.dot(&(m * n));
            assert!((twist / exact - 1.0).abs() < 1e-12, "twist {ai}/{aj}: {twist} against {exact}");
            if ai == aj {
                for (got, what) in [(t.dot(&(m * t)), "rolling"), (rolling_mobility(&m, &n, false, true), "mean")] {
                    assert!((got / exact - 1.0).abs() < 1e-12, "{what}: {got} against {exact}");
                }
            }
        }
    }

    #[test]
    fn the_mobility_matches_rigid_bodies_joined_by_a_multiplier() {
        // Unequal dimer (counter-rotation would slip at the contact), a cell on a planar chain
        // and two bent 3D branches, against the saddle-point solve.
        let x = |v: f64| Vec3::new(v, 0.0, 0.0);
        let cases: Vec<(Vec<(Vec3, f64)>, Vec<(Vec3, f64)>, Vec3)> = vec![
            (vec![(x(0.0), 0.5)], vec![(x(2.5), 2.0)], x(0.5)),
            (vec![(x(0.0), 1.0)], (1..6).map(|k| (x(2.0 * k as f64), 1.0)).collect(), x(1.0)),
            (
                vec![(Vec3::new(0.0, 0.0, 0.0), 1.0), (Vec3::new(-1.2, 1.6, 0.0), 1.0), (Vec3::new(-1.2, 1.6, 2.0), 1.0)],
                vec![(Vec3::new(2.0, 0.0, 0.0), 1.0), (Vec3::new(2.0, 1.2, 1.6), 1.0), (Vec3::new(4.0, 1.2, 1.6), 1.5)],
                x(1.0),
            ),
        ];
        for (a, b, contact) in cases {
            let m = relative_rotation_mobility(&sums(&a), &sums(&b), &contact).unwrap();
            let reference = by_multipliers(&a, &b, contact);
            assert!((m - reference).norm() < 1e-10 * reference.norm(), "{m} against {reference}");
        }
    }

    #[test]
    fn a_cell_on_a_heavy_branch_rolls_about_the_contact() {
        // Side b: a sphere of drag 1e9 times a cell's, which barely moves. Side a: a unit sphere
        // turning about the contact point, resistance zeta a^2 + zeta_r = 14 pi.
        let pi = std::f64::consts::PI;
        let a = sphere(Vec3::zeros(), 1.0);
        let mut b = sphere(Vec3::new(2.0, 0.0, 0.0), 1.0);
        b.zeta *= 1e9;
        b.first *= 1e9;
        b.second *= 1e9;
        b.zeta_r *= 1e9;
        let m = relative_rotation_mobility(&a, &b, &Vec3::new(1.0, 0.0, 0.0)).unwrap();
        let got = rolling_mobility(&m, &Vec3::x(), true, true);
        assert!((got * 14.0 * pi - 1.0).abs() < 1e-6, "{got} against {}", 1.0 / (14.0 * pi));
    }

    #[test]
    fn subtracting_a_part_leaves_the_rest() {
        let (p, q) = (sphere(Vec3::new(1.0, 2.0, 3.0), 0.5), sphere(Vec3::new(-1.0, 0.5, 0.0), 1.5));
        let mut both = p;
        both.add(&q);
        let rest = both.without(&p);
        assert!((rest.second - q.second).norm() < 1e-12 && (rest.first - q.first).norm() < 1e-12);
        assert!((rest.zeta - q.zeta).abs() < 1e-12 && (rest.zeta_r - q.zeta_r).abs() < 1e-12);
    }
}
