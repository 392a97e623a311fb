//! Who solves each contact, decided in one place when a world is built: per pair of species and
//! for the walls, one of Rapier's constraint, the surface forces' implicit bond solve or the
//! spring-dashpot contact. The rest of the engine asks this routing instead of deriving it.
//!
//! The rule ([`ContactRouting::decide`]):
//! - `[contact] model = "spring_dashpot"`: the spring-dashpot takes every particle pair (the
//!   surface forces' bonds then only hold against separation);
//! - else, when the surface forces can take every pair (every pair of species present attracts)
//!   and the restitution is 0 (their guards are inelastic): the bond solve takes every pair, with
//!   friction, rolling and twisting resistance;
//! - else Rapier's constraint takes every pair.
//!
//! Walls are the bond solve's when it takes every particle pair, as constraints of the same
//! solve: the box faces of a walled scene as planes ([`crate::forces::plane_walls`]), a vessel's
//! surface (a cylinder's staves, floor and lid, or a container mesh, the triangles Rapier would
//! be given) as the plane through each reachable triangle's closest point
//! ([`crate::forces::container_walls`]). Particles then need no Rapier collider at all, and
//! Rapier is not stepped. Otherwise (a restitution above 0, Rapier's or the spring-dashpot's
//! pairs) the walls are Rapier's colliders. Today the rule gives one solver to
//! every pair of a scene; the routing is per species pair so that a scene can mix them once the
//! step can (a pair's solver then follows its species, with no other change to the callers).

use crate::scene::interactions::pair_index;

/// What bounds a scene's particles besides periodic faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Walls {
    None,
    /// The box faces (`boundary = "walls"`): planes the bond solve can take.
    Planes,
    /// A vessel of another shape (`boundary = "cylinder"` or `"mesh"`): a triangle surface.
    Vessel,
}

/// A contact solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactSolver {
    /// Rapier's impulse-based constraint.
    Rapier,
    /// The surface forces' implicit bond and guard solve ([`crate::forces::SurfaceForces`]).
    BondSolve,
    /// The explicit spring-dashpot contact ([`crate::forces::spring_dashpot`]).
    SpringDashpot,
}

impl ContactSolver {
    pub fn name(self) -> &'static str {
        match self {
            ContactSolver::Rapier => "rapier",
            ContactSolver::BondSolve => "bond_solve",
            ContactSolver::SpringDashpot => "spring_dashpot",
        }
    }
}

/// The solver of every species pair's contacts and of the walls'.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRouting {
    n_species: usize,
    /// One per species pair, in [`pair_index`] order.
    pairs: Vec<ContactSolver>,
    /// `None` without walls.
    walls: Option<ContactSolver>,
}

impl ContactRouting {
    /// The routing of a scene with `n_species` species: `spring_dashpot` when that model is on;
    /// `bonds_take_all` when the surface forces can take every pair and the restitution is 0;
    /// `walls` what bounds the domain (see the module doc for the rule).
    pub fn decide(n_species: usize, spring_dashpot: bool, bonds_take_all: bool, walls: Walls) -> ContactRouting {
        let solver = if spring_dashpot {
            ContactSolver::SpringDashpot
        } else if bonds_take_all {
            ContactSolver::BondSolve
        } else {
            ContactSolver::Rapier
        };
        let n_pairs = n_species * (n_species + 1) / 2;
        let walls = match walls {
            Walls::None => None,
            Walls::Planes | Walls::Vessel if solver == ContactSolver::BondSolve => Some(ContactSolver::BondSolve),
            Walls::Planes | Walls::Vessel => Some(ContactSolver::Rapier),
        };
        ContactRouting { n_species, pairs: vec![solver; n_pairs], walls }
    }

    /// The solver of contacts between species `a` and `b`.
    pub fn pair(&self, a: usize, b: usize) -> ContactSolver {
        self.pairs[pair_index(a, b, self.n_species)]
    }

    /// The solver of particle-wall contacts, `None` without walls.
    pub fn walls(&self) -> Option<ContactSolver> {
        self.walls
    }

    /// Whether any species pair is Rapier's (particle pairs then enter Rapier's narrow phase).
    pub fn rapier_pairs(&self) -> bool {
        self.pairs.contains(&ContactSolver::Rapier)
    }

    /// Whether every species pair is `solver`'s.
    pub fn all_pairs(&self, solver: ContactSolver) -> bool {
        self.pairs.iter().all(|&s| s == solver)
    }

    /// Whether particles need Rapier colliders: for Rapier's particle pairs or for Rapier's walls.
    pub fn colliders(&self) -> bool {
        self.rapier_pairs() || self.walls == Some(ContactSolver::Rapier)
    }

    /// One line for people: `a-b: solver, ...; walls: solver`, species named by `names`.
    pub fn describe(&self, names: &[String]) -> String {
        let mut parts = Vec::new();
        for a in 0..self.n_species {
            for b in a..self.n_species {
                let name = |k: usize| names.get(k).cloned().unwrap_or_else(|| format!("species{k}"));
                parts.push(format!("{}-{}: {}", name(a), name(b), self.pair(a, b).name()));
            }
        }
        let walls = self.walls.map_or("none".to_string(), |w| w.name().to_string());
        format!("{}; walls: {walls}", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_gives_each_pair_and_the_walls_their_solver() {
        let spring = ContactRouting::decide(2, true, true, Walls::Planes);
        assert!(spring.all_pairs(ContactSolver::SpringDashpot) && !spring.rapier_pairs());
        assert_eq!(spring.walls(), Some(ContactSolver::Rapier));
        assert!(spring.colliders(), "walls need colliders");
        let bonds = ContactRouting::decide(3, false, true, Walls::None);
        assert_eq!(bonds.pair(2, 0), ContactSolver::BondSolve);
        assert!(!bonds.colliders(), "no Rapier pair and no wall: no collider");
        let walled_bonds = ContactRouting::decide(2, false, true, Walls::Planes);
        assert_eq!(walled_bonds.walls(), Some(ContactSolver::BondSolve));
        assert!(!walled_bonds.colliders(), "walls in the bond solve: no collider");
        let rapier = ContactRouting::decide(1, false, false, Walls::Planes);
        assert!(rapier.rapier_pairs() && rapier.colliders());
        assert_eq!(rapier.walls(), Some(ContactSolver::Rapier), "Rapier's pairs keep Rapier's walls");
        let vessel = ContactRouting::decide(1, false, true, Walls::Vessel);
        assert_eq!(vessel.walls(), Some(ContactSolver::BondSolve), "a vessel in the bond solve");
        assert!(vessel.all_pairs(ContactSolver::BondSolve) && !vessel.colliders());
        let bouncing_vessel = ContactRouting::decide(1, false, false, Walls::Vessel);
        assert_eq!(bouncing_vessel.walls(), Some(ContactSolver::Rapier), "Rapier's pairs keep Rapier's vessel");
        let names = vec!["cells".to_string(), "clay".to_string()];
        assert_eq!(
            walled_bonds.describe(&names),
            "cells-cells: bond_solve, cells-clay: bond_solve, clay-clay: bond_solve; walls: bond_solve"
        );
    }
}
