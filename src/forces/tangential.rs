//! The tangential, rolling and twisting law every contact model shares: a contact resists the
//! relative motion of its two surfaces in the tangent plane (slip, capped by Coulomb friction
//! mu F_n), their relative rolling (relative rotation without its part along the normal, capped
//! at mu_r R* F_n, Ai et al. 2011 model A) and their relative twist (the part along the normal,
//! with the same cap). Rapier's contacts get rolling resistance from [`super::RollingResistance`],
//! the bond solve all three from `bond_solve::hold_tangential`, the spring-dashpot its friction;
//! each applies these pieces in its own update (implicit one-shot, Gauss-Seidel, explicit spring).

use crate::geom::Vec3;

/// The part of `v` in the plane normal to the unit vector `n`.
pub fn tangential_part(v: Vec3, n: &Vec3) -> Vec3 {
    v - n * n.dot(&v)
}

/// `v` shortened to length `cap` when longer (a Coulomb or rolling cap), else `v`.
pub fn within(v: Vec3, cap: f64) -> Vec3 {
    let size = v.norm();
    if size > cap { v * (cap / size) } else { v }
}

/// The largest rolling (and twisting) torque, N m: mu_r R* times the contact's normal load `load`
/// (N), with R* = r_i r_j / (r_i + r_j) the pair's effective radius `r_star` (m).
pub fn rolling_cap(mu_r: f64, r_star: f64, load: f64) -> f64 {
    mu_r * r_star * load
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pieces_split_and_cap_as_the_law_says() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        let v = Vec3::new(3.0, 4.0, 7.0);
        assert_eq!(tangential_part(v, &n), Vec3::new(3.0, 4.0, 0.0));
        assert_eq!(within(Vec3::new(3.0, 4.0, 0.0), 10.0), Vec3::new(3.0, 4.0, 0.0));
        let capped = within(Vec3::new(3.0, 4.0, 0.0), 2.5);
        assert!((capped.norm() - 2.5).abs() < 1e-15 && (capped.x / capped.y - 0.75).abs() < 1e-15);
        assert_eq!(rolling_cap(0.1, 0.25e-6, 2e-9), 0.1 * 0.25e-6 * 2e-9);
    }
}
