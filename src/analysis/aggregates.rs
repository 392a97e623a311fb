//! Aggregates: groups of particles connected by contacts, unwrapped across periodic boundaries.
//!
//! Two particles are in contact when their surface gap `|c_i - c_j| - r_i - r_j` is at most
//! `tolerance * min(r_i, r_j)` (overlaps always count). The default relative tolerance
//! [`DEFAULT_CONTACT_TOLERANCE`] = 1e-3 is chosen to
//! - exceed the round-off of particle files printed with 6 significant digits for coordinates up
//!   to about 500 radii from the origin (relative 5e-7 of the coordinate, i.e. < 3e-4 r), and
//!   the residual gaps our engine leaves between particles it has joined;
//! - stay below physically distinct separations: a particle held in a DLVO secondary minimum a
//!   few nm from its neighbour (5 nm on a 1 um particle: 5e-3 r) is not counted as touching.
//!
//! Pairs are found with a cell grid ([`CellGrid`]), not all pairs; union-find joins them. When
//! the file gives an `aggregate` label per particle, the labels define the aggregates and only
//! contacts inside one aggregate are kept. In a periodic box contacts use the minimum image and
//! each aggregate is unwrapped before any geometry: a breadth-first walk over its contact graph
//! places each newly reached particle at the minimum image of the neighbour it was reached from.

use std::collections::{BTreeMap, VecDeque};

use crate::geom::{CellGrid, UnionFind, Vec3};
use crate::error::Error;
use crate::snapshot::ParticleSet;

/// Default contact tolerance: gap <= 1e-3 min(r_i, r_j). See the module documentation.
pub const DEFAULT_CONTACT_TOLERANCE: f64 = 1e-3;

/// A contact between two members of one aggregate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AggregateContact {
    /// Indices into the aggregate's `members` (and `positions`, `radii`), `a < b`.
    pub a: usize,
    pub b: usize,
    /// Surface gap `|c_a - c_b| - r_a - r_b` (negative: overlap), in the file's length unit.
    pub gap: f64,
}

/// One aggregate, ready for geometry: its own unwrapped coordinates and its contact graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    /// The file's label when it had an `aggregate` column; otherwise the aggregate's rank when
    /// aggregates are ordered by their lowest particle index (0, 1, 2, ...).
    pub label: u64,
    /// Indices into the [`ParticleSet`], ascending.
    pub members: Vec<usize>,
    /// Member centres, unwrapped (the aggregate is whole, not cut by periodic boundaries).
    pub positions: Vec<Vec3>,
    /// Member radii.
    pub radii: Vec<f64>,
    /// Contacts between members, each once.
    pub contacts: Vec<AggregateContact>,
}

impl Aggregate {
    pub fn len(&self) -> usize {
        self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }
}

/// A contact between particles `i < j` of a set, with the separation `d = c_j - c_i`
/// (minimum image in periodic boxes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleContact {
    pub i: usize,
    pub j: usize,
    pub gap: f64,
    pub separation: Vec3,
}

/// Every contact in `set` (gap <= `tolerance` min(r_i, r_j)), sorted by (i, j).
///
/// Errors ([`Error::Input`]) when the tolerance is negative or not finite, or when a periodic
/// box is shorter than twice the largest contact distance (the minimum image would not be
/// unique).
pub fn find_contacts(set: &ParticleSet, tolerance: f64) -> Result<Vec<ParticleContact>, Error> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(Error::Input(format!(
            "contact tolerance {tolerance} is not allowed; give a finite relative gap >= 0 (default {DEFAULT_CONTACT_TOLERANCE})"
        )));
    }
    if set.is_empty() {
        return Ok(Vec::new());
    }
    let r_max = set.radii.iter().cloned().fold(0.0, f64::max);
    let cutoff = 2.0 * r_max + tolerance * r_max;
    if let Some(b) = &set.sim_box {
        let l = b.lengths();
        for k in 0..set.dim.count() {
            if b.periodic[k] && l[k] <= 2.0 * cutoff {
                return Err(Error::Input(format!(
                    "periodic box length {} along axis {k} must exceed twice the largest contact distance ({})",
                    l[k],
                    2.0 * cutoff
                )));
            }
        }
    }
    let grid = CellGrid::new(&set.positions, cutoff, set.sim_box.as_ref());
    let mut contacts = Vec::new();
    grid.for_each_pair(&set.positions, cutoff, |i, j, d| {
        let (ri, rj) = (set.radii[i], set.radii[j]);
        let gap = d.norm() - ri - rj;
        if gap <= tolerance * ri.min(rj) {
            contacts.push(ParticleContact {
                i,
                j,
                gap,
                separation: d,
            });
        }
    });
    contacts.sort_unstable_by_key(|c| (c.i, c.j));
    Ok(contacts)
}

/// The connected component of every particle of `set` under [`find_contacts`] at `tolerance`:
/// `labels[i] == labels[j]` when i and j belong to one aggregate. A label is the lowest particle
/// index of its component. Cheaper than [`find_aggregates`] when only membership is wanted.
pub fn component_labels(set: &ParticleSet, tolerance: f64) -> Result<Vec<usize>, Error> {
    let mut sets = UnionFind::new(set.len());
    for c in find_contacts(set, tolerance)? {
        sets.union(c.i, c.j);
    }
    let mut lowest = vec![usize::MAX; set.len()];
    for i in 0..set.len() {
        let root = sets.find(i);
        lowest[root] = lowest[root].min(i);
    }
    Ok((0..set.len()).map(|i| lowest[sets.find(i)]).collect())
}

/// [`component_labels`] with the pairs `links` (particle indices) joined too: pairs held apart
/// at a gap beyond the contact tolerance that belong to one aggregate (a run's pairs held in
/// secondary minima). Labels as there, the lowest particle index of each component.
pub fn linked_labels(set: &ParticleSet, tolerance: f64, links: &[(u32, u32)]) -> Result<Vec<usize>, Error> {
    let mut sets = UnionFind::new(set.len());
    for (i, label) in component_labels(set, tolerance)?.into_iter().enumerate() {
        sets.union(i, label);
    }
    for &(i, j) in links {
        sets.union(i as usize, j as usize);
    }
    let mut lowest = vec![usize::MAX; set.len()];
    for i in 0..set.len() {
        let root = sets.find(i);
        lowest[root] = lowest[root].min(i);
    }
    Ok((0..set.len()).map(|i| lowest[sets.find(i)]).collect())
}

/// The aggregates of `set`, from its labels when it has them, else from contacts at
/// `tolerance` (see [`find_contacts`]), unwrapped in periodic boxes. Ordered by label.
pub fn find_aggregates(set: &ParticleSet, tolerance: f64) -> Result<Vec<Aggregate>, Error> {
    let contacts = find_contacts(set, tolerance)?;
    let n = set.len();
    // Group members: by label, or by connected component of the contact graph.
    let groups: Vec<(u64, Vec<usize>)> = match &set.labels {
        Some(labels) => {
            let mut by_label: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
            for (i, &l) in labels.iter().enumerate() {
                by_label.entry(l).or_default().push(i);
            }
            by_label.into_iter().collect()
        }
        None => {
            let mut uf = UnionFind::new(n);
            for c in &contacts {
                uf.union(c.i, c.j);
            }
            let mut rank_of_root: Vec<Option<usize>> = vec![None; n];
            let mut groups: Vec<(u64, Vec<usize>)> = Vec::new();
            for i in 0..n {
                let root = uf.find(i);
                let g = *rank_of_root[root].get_or_insert_with(|| {
                    groups.push((groups.len() as u64, Vec::new()));
                    groups.len() - 1
                });
                groups[g].1.push(i);
            }
            groups
        }
    };
    // Which aggregate and local index each particle has.
    let mut group_of = vec![0usize; n];
    let mut local = vec![0usize; n];
    for (g, (_, members)) in groups.iter().enumerate() {
        for (k, &i) in members.iter().enumerate() {
            group_of[i] = g;
            local[i] = k;
        }
    }
    let mut aggregates: Vec<Aggregate> = groups
        .into_iter()
        .map(|(label, members)| Aggregate {
            label,
            positions: Vec::with_capacity(members.len()),
            radii: members.iter().map(|&i| set.radii[i]).collect(),
            contacts: Vec::new(),
            members,
        })
        .collect();
    // Adjacency (global indices) with separations, for unwrapping.
    let mut adjacency: Vec<Vec<(usize, Vec3)>> = vec![Vec::new(); n];
    for c in &contacts {
        if group_of[c.i] != group_of[c.j] {
            continue; // labels say these touching particles belong to different aggregates
        }
        let agg = &mut aggregates[group_of[c.i]];
        let (a, b) = (local[c.i], local[c.j]);
        agg.contacts.push(AggregateContact {
            a: a.min(b),
            b: a.max(b),
            gap: c.gap,
        });
        adjacency[c.i].push((c.j, c.separation));
        adjacency[c.j].push((c.i, -c.separation));
    }
    let periodic = set
        .sim_box
        .as_ref()
        .is_some_and(|b| b.periodic.iter().any(|&p| p));
    let mut placed: Vec<Option<Vec3>> = vec![None; n];
    let mut queue = VecDeque::new();
    for agg in &mut aggregates {
        if !periodic {
            agg.positions
                .extend(agg.members.iter().map(|&i| set.positions[i]));
            continue;
        }
        let sim_box = set.sim_box.as_ref().expect("periodic implies a box");
        let first = agg.members[0];
        for &root in &agg.members {
            if placed[root].is_some() {
                continue;
            }
            // A labelled aggregate may be several contact components: each further one starts
            // at the minimum image of its root relative to the aggregate's first particle.
            let start = match placed[first] {
                None => set.positions[root],
                Some(p0) => p0 + sim_box.minimum_image(&set.positions[first], &set.positions[root]),
            };
            placed[root] = Some(start);
            queue.push_back(root);
            while let Some(i) = queue.pop_front() {
                let pi = placed[i].expect("queued particles are placed");
                for &(j, d) in &adjacency[i] {
                    if placed[j].is_none() {
                        placed[j] = Some(pi + d);
                        queue.push_back(j);
                    }
                }
            }
        }
        agg.positions.extend(
            agg.members
                .iter()
                .map(|&i| placed[i].expect("every member is placed")),
        );
    }
    Ok(aggregates)
}
