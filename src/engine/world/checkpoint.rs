//! Checkpoints: the whole state of a [`World`], written whole, from which a run continues
//! exactly.
//!
//! Rapier's own state (contact warm-start impulses, broad-phase and island bookkeeping, arena
//! handles) is not captured. Instead the Rapier world is rebuilt from our state at every
//! checkpoint ([`World::rebuild_physics`]): bodies inserted afresh in particle order, ghosts in
//! their sorted order, warm-start caches empty. An uninterrupted run rebuilds at the same steps as
//! a resumed one, so both continue bit for bit from the same state. Captured: the step, the
//! Brownian stream (ChaCha8 seed, stream and word position), unwrapped and wrapped positions,
//! velocities, angular velocities, orientations, displacements since the start, the last
//! step's contacts (rolling resistance and the force models read them) and every contact model's
//! declared per-pair history ([`PairHistory`]: the spring-dashpot's tangential springs, the
//! surface forces' bonds of the last step), saved alike by name (version 5). Versions 2-4 are
//! still read: version 3 kept the tangential springs and version 4 the bonds in fields of their own.
//!
//! The file is a little-endian binary: magic, version, then length-prefixed fields; every f64 is
//! stored as its bits, so nothing is lost to decimal printing.
//!
//! Length: over 500 lines with its tests, which sit beside the format they check (restore, rebuild,
//! old versions, refusals); the codec itself is about 350.

use super::World;
use crate::error::{Error, Result};
use crate::forces::PairHistory;
use crate::forces::spring_dashpot::TANGENTIAL_HISTORY;
use crate::forces::surface_forces::BOND_HISTORY;
use crate::scene::ResolvedScene;
use crate::snapshot::Contact;
use crate::geom::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d_f64::prelude::*;
use std::path::Path;

const MAGIC: &[u8; 12] = b"FLOCDEMCKPT\0";
const VERSION: u32 = 5;
/// Largest checkpoint read, bytes: the memory a run may need at most (16 GiB,
/// [`crate::scene::limits::MAX_BYTES`]). A checkpoint holds a small part of its run's memory
/// (about 200 bytes per particle with its contacts, against the 2048 the limit counts), so every
/// run flocdem starts writes a smaller one; `/dev/zero` or a foreign file is refused on its magic.
pub const MAX_CHECKPOINT_BYTES: u64 = crate::scene::limits::MAX_BYTES as u64;
/// Version 2 files (no tangential springs) are still read: their runs had no spring-dashpot contact.
const OLDEST_VERSION: u32 = 2;

/// The state of a world between steps.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldState {
    pub step: u64,
    pub rng_seed: [u8; 32],
    pub rng_stream: u64,
    pub rng_word_pos: u128,
    pub species: Vec<u32>,
    pub radii: Vec<f64>,
    pub positions: Vec<Vec3>,
    pub unwrapped: Vec<Vec3>,
    pub velocities: Vec<Vec3>,
    pub angular_velocities: Vec<Vec3>,
    pub displacements: Vec<Vec3>,
    /// Unit quaternions `[w, x, y, z]`.
    pub orientations: Vec<[f64; 4]>,
    pub contacts: Vec<Contact>,
    /// The per-pair history each contact model of the world declares, in the world's model
    /// order (empty histories included).
    pub pair_histories: Vec<PairHistory>,
}

/// A checkpoint file: the resolved scene, how many snapshots (and timeseries rows) were written,
/// and the world's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    pub scene_toml: String,
    pub snapshots: u64,
    /// What the run's recorder had written and gathered, as JSON (output row counts, the
    /// analysis history for the final plots): opaque to the engine.
    pub run_state: String,
    pub world: WorldState,
}

impl World {
    /// The state now (between steps).
    pub fn capture(&self) -> WorldState {
        WorldState {
            step: self.step,
            rng_seed: self.rng.get_seed(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: self.rng.get_word_pos(),
            species: self.props.iter().map(|p| p.species).collect(),
            radii: self.radii.clone(),
            positions: self.positions.clone(),
            unwrapped: self.unwrapped.clone(),
            velocities: self.velocities.clone(),
            angular_velocities: self.angular_velocities.clone(),
            displacements: self.displacements.clone(),
            orientations: self.orientations.iter().map(|q| [q.w, q.x, q.y, q.z]).collect(),
            contacts: self.contacts.clone(),
            pair_histories: self.history_models().iter().map(|m| m.pair_history()).collect(),
        }
    }

    /// The world of a resolved scene in the state captured, with its Rapier world rebuilt.
    pub fn restore(scene: &ResolvedScene, state: &WorldState, file: &Path) -> Result<World> {
        let n = state.positions.len();
        let lengths = [
            state.species.len(),
            state.radii.len(),
            state.unwrapped.len(),
            state.velocities.len(),
            state.angular_velocities.len(),
            state.displacements.len(),
            state.orientations.len(),
        ];
        if lengths.iter().any(|&l| l != n) || state.species.iter().any(|&s| s as usize >= scene.species.len()) {
            return Err(Error::input(file, "checkpoint: per-particle records disagree in length or species"));
        }
        let out_of_range = |i: u32, j: u32| i == j || i.max(j) as usize >= n;
        if state.contacts.iter().any(|c| out_of_range(c.i, c.j))
            || state.pair_histories.iter().any(|h| h.records.iter().any(|r| out_of_range(r.0, r.1) || r.2.len() != h.width))
        {
            return Err(Error::input(file, format!("checkpoint: a contact or pair record names a pair outside the {n} particles")));
        }
        let init = super::InitialParticles {
            species: state.species.clone(),
            radii: state.radii.clone(),
            positions: state.unwrapped.clone(),
            velocities: state.velocities.clone(),
        };
        let mut world = World::with_particles(scene, init, file)?;
        world.step = state.step;
        let mut rng = ChaCha8Rng::from_seed(state.rng_seed);
        rng.set_stream(state.rng_stream);
        rng.set_word_pos(state.rng_word_pos);
        world.rng = rng;
        world.positions = state.positions.clone();
        world.unwrapped = state.unwrapped.clone();
        world.velocities = state.velocities.clone();
        world.angular_velocities = state.angular_velocities.clone();
        world.displacements = state.displacements.clone();
        world.orientations = state.orientations.iter().map(|q| Rotation::from_xyzw(q[1], q[2], q[3], q[0])).collect();
        world.contacts = state.contacts.clone();
        for history in &state.pair_histories {
            let models = world.history_models_mut();
            let Some(model) = models.into_iter().find(|m| m.history_name() == history.name) else {
                if history.records.is_empty() {
                    continue; // an older file's empty field for a model this scene does not have
                }
                return Err(Error::input(file, format!("checkpoint: pair history `{}` belongs to no contact model of this scene", history.name)));
            };
            if model.history_width() != history.width {
                return Err(Error::input(file, format!("checkpoint: pair history `{}` has {} values per pair", history.name, history.width)));
            }
            model.set_pair_history(history);
        }
        world.rebuild_physics();
        Ok(world)
    }

    /// Replaces the Rapier world by a fresh one built from our state alone: the same bodies,
    /// walls and ghosts, with empty warm-start caches. Called at every checkpoint, by the run
    /// that writes it and by the run that resumes from it.
    pub fn rebuild_physics(&mut self) {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        physics.integration_parameters = self.physics.integration_parameters;
        let n = self.bodies.len();
        let mut bodies = Vec::with_capacity(n);
        for i in 0..n {
            let (body, collider) = super::particle_body(
                &self.props[i],
                &self.translation_steps[i],
                &self.rotation_steps[i],
                self.unwrapped[i],
                self.planar,
                &self.scene,
                i as u128,
                super::particle_groups(!self.rapier_pairs()),
            );
            let h = super::insert_particle(&mut physics, body, collider, self.colliders());
            physics.bodies[h].set_rotation(self.orientations[i], false);
            bodies.push(h);
        }
        if self.routing.walls() == Some(crate::engine::contacts::ContactSolver::Rapier) {
            let r_max = self.radii.iter().copied().fold(0.0, f64::max);
            super::add_walls(&mut physics, &self.sim_box, self.planar, r_max, &self.scene);
        }
        self.physics = physics;
        self.bodies = bodies;
        if let Some(surface) = &mut self.surface {
            surface.forget_neighbours();
        }
        if let Some(images) = &self.images {
            self.images = Some(crate::engine::periodic::PeriodicImages::new(&self.sim_box, images.margin(), images.skin()));
        }
        self.update_images();
    }
}

struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    fn vecs(&mut self, v: &[Vec3]) {
        self.len(v.len());
        for p in v {
            (0..3).for_each(|k| self.f64(p[k]));
        }
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

type Short = std::result::Result<(), ()>;

impl Reader<'_> {
    fn take(&mut self, n: usize) -> std::result::Result<&[u8], ()> {
        let end = self.at.checked_add(n).ok_or(())?;
        let s = self.bytes.get(self.at..end).ok_or(())?;
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> std::result::Result<u32, ()> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> std::result::Result<u64, ()> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> std::result::Result<f64, ()> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// A count of records of `size` bytes each, checked against what is left.
    fn len(&mut self, size: usize) -> std::result::Result<usize, ()> {
        let n = self.u64()?;
        if n.checked_mul(size as u64).is_none_or(|b| b > (self.bytes.len() - self.at) as u64) {
            return Err(());
        }
        Ok(n as usize)
    }
    fn vecs(&mut self) -> std::result::Result<Vec<Vec3>, ()> {
        let n = self.len(24)?;
        (0..n).map(|_| Ok(Vec3::new(self.f64()?, self.f64()?, self.f64()?))).collect()
    }
    /// Pair records (i, j, `width` values).
    fn records(&mut self, width: usize) -> std::result::Result<Vec<(u32, u32, Vec<f64>)>, ()> {
        let n = self.len(8 + 8 * width)?;
        (0..n)
            .map(|_| Ok((self.u32()?, self.u32()?, (0..width).map(|_| self.f64()).collect::<std::result::Result<_, ()>>()?)))
            .collect()
    }
    fn done(&self) -> Short {
        if self.at == self.bytes.len() { Ok(()) } else { Err(()) }
    }
}

impl Checkpoint {
    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.0.extend_from_slice(MAGIC);
        w.u32(VERSION);
        w.len(self.scene_toml.len());
        w.0.extend_from_slice(self.scene_toml.as_bytes());
        w.u64(self.snapshots);
        w.len(self.run_state.len());
        w.0.extend_from_slice(self.run_state.as_bytes());
        let s = &self.world;
        w.u64(s.step);
        w.0.extend_from_slice(&s.rng_seed);
        w.u64(s.rng_stream);
        w.0.extend_from_slice(&s.rng_word_pos.to_le_bytes());
        w.len(s.species.len());
        s.species.iter().for_each(|&x| w.u32(x));
        w.len(s.radii.len());
        s.radii.iter().for_each(|&x| w.f64(x));
        for v in [&s.positions, &s.unwrapped, &s.velocities, &s.angular_velocities, &s.displacements] {
            w.vecs(v);
        }
        w.len(s.orientations.len());
        s.orientations.iter().for_each(|q| q.iter().for_each(|&x| w.f64(x)));
        w.len(s.contacts.len());
        for c in &s.contacts {
            w.u32(c.i);
            w.u32(c.j);
            w.f64(c.gap);
            w.f64(c.normal_force);
        }
        w.len(s.pair_histories.len());
        for h in &s.pair_histories {
            w.len(h.name.len());
            w.0.extend_from_slice(h.name.as_bytes());
            w.len(h.width);
            w.len(h.records.len());
            for (i, j, values) in &h.records {
                w.u32(*i);
                w.u32(*j);
                values.iter().for_each(|&x| w.f64(x));
            }
        }
        w.0
    }

    /// Reads the bytes of [`Checkpoint::encode`]; `file` names them in the error.
    pub fn decode(bytes: &[u8], file: &Path) -> Result<Checkpoint> {
        let bad = || Error::input(file, "not a flocdem checkpoint of this version (truncated or foreign file)");
        let mut r = Reader { bytes, at: 0 };
        (|| -> std::result::Result<Checkpoint, ()> {
            if r.take(MAGIC.len())? != MAGIC {
                return Err(());
            }
            let version = r.u32()?;
            if !(OLDEST_VERSION..=VERSION).contains(&version) {
                return Err(());
            }
            let n = r.len(1)?;
            let scene_toml = String::from_utf8(r.take(n)?.to_vec()).map_err(|_| ())?;
            let snapshots = r.u64()?;
            let n = r.len(1)?;
            let run_state = String::from_utf8(r.take(n)?.to_vec()).map_err(|_| ())?;
            let step = r.u64()?;
            let rng_seed: [u8; 32] = r.take(32)?.try_into().unwrap();
            let rng_stream = r.u64()?;
            let rng_word_pos = u128::from_le_bytes(r.take(16)?.try_into().unwrap());
            let n = r.len(4)?;
            let species = (0..n).map(|_| r.u32()).collect::<std::result::Result<_, _>>()?;
            let n = r.len(8)?;
            let radii = (0..n).map(|_| r.f64()).collect::<std::result::Result<_, _>>()?;
            let positions = r.vecs()?;
            let unwrapped = r.vecs()?;
            let velocities = r.vecs()?;
            let angular_velocities = r.vecs()?;
            let displacements = r.vecs()?;
            let n = r.len(32)?;
            let orientations = (0..n)
                .map(|_| Ok([r.f64()?, r.f64()?, r.f64()?, r.f64()?]))
                .collect::<std::result::Result<_, ()>>()?;
            let n = r.len(24)?;
            let contacts = (0..n)
                .map(|_| Ok(Contact { i: r.u32()?, j: r.u32()?, gap: r.f64()?, normal_force: r.f64()? }))
                .collect::<std::result::Result<_, ()>>()?;
            let mut pair_histories = Vec::new();
            if version >= 5 {
                let count = r.len(24)?;
                for _ in 0..count {
                    let n = r.len(1)?;
                    let name = String::from_utf8(r.take(n)?.to_vec()).map_err(|_| ())?;
                    let width = r.u64()?;
                    if width > 64 {
                        return Err(());
                    }
                    let width = width as usize;
                    pair_histories.push(PairHistory { name, width, records: r.records(width)? });
                }
            } else {
                // Versions 3 and 4 kept the two histories in fields of their own.
                if version >= 3 {
                    pair_histories.push(PairHistory { name: TANGENTIAL_HISTORY.to_string(), width: 3, records: r.records(3)? });
                }
                if version >= 4 {
                    pair_histories.push(PairHistory { name: BOND_HISTORY.to_string(), width: 1, records: r.records(1)? });
                }
            }
            r.done()?;
            Ok(Checkpoint {
                scene_toml,
                snapshots,
                run_state,
                world: WorldState {
                    step,
                    rng_seed,
                    rng_stream,
                    rng_word_pos,
                    species,
                    radii,
                    positions,
                    unwrapped,
                    velocities,
                    angular_velocities,
                    displacements,
                    orientations,
                    contacts,
                    pair_histories,
                },
            })
        })()
        .map_err(|_| bad())
    }

    /// Writes the checkpoint atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::files::write_atomically(path, &self.encode())
    }

    /// Reads a checkpoint file, at most [`MAX_CHECKPOINT_BYTES`] of it.
    pub fn read(path: &Path) -> Result<Checkpoint> {
        let bytes = crate::files::read_bounded_binary(path, MAX_CHECKPOINT_BYTES, MAGIC, "give the checkpoint.bin of a flocdem run")?;
        Checkpoint::decode(&bytes, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn scene() -> ResolvedScene {
        let text = "[[species]]\ncount = 30\nvolume_fraction = 0.2\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nplanar = true\n[run]\nsteps = 40\n";
        Scene::parse(text, Path::new("s.toml")).unwrap().resolve(Path::new("s.toml")).unwrap()
    }

    #[test]
    fn a_checkpoint_decodes_to_what_was_encoded_and_refuses_truncation() {
        let scene = scene();
        let mut world = World::new(&scene, Path::new("s.toml")).unwrap();
        for _ in 0..7 {
            world.step().unwrap();
        }
        let c = Checkpoint { scene_toml: scene.to_toml(), snapshots: 3, run_state: "{\"rows\": 4}".into(), world: world.capture() };
        let bytes = c.encode();
        assert_eq!(Checkpoint::decode(&bytes, Path::new("c")).unwrap(), c);
        for cut in [0, 11, bytes.len() / 2, bytes.len() - 1] {
            assert!(Checkpoint::decode(&bytes[..cut], Path::new("c")).is_err(), "cut at {cut}");
        }
    }

    #[test]
    fn a_version_4_file_restores_its_bonds_into_the_declared_history() {
        let scene = attracting_scene(60, 0.3, "[domain]\nplanar = true");
        let mut world = World::new(&scene, Path::new("s.toml")).unwrap();
        for _ in 0..150 {
            world.step().unwrap();
        }
        let state = world.capture();
        let bonds = state.pair_histories.iter().find(|h| h.name == BOND_HISTORY).unwrap().clone();
        assert!(!bonds.records.is_empty(), "no bonds to carry");
        let v5 = Checkpoint { scene_toml: scene.to_toml(), snapshots: 0, run_state: "{}".into(), world: state.clone() }.encode();
        // Version 4 ends with its own two fields instead of the named histories: no tangential
        // springs (count 0), then the bonds as (i, j, force).
        let tail = 8 + (8 + BOND_HISTORY.len() + 8 + 8 + 16 * bonds.records.len());
        let mut v4 = v5[..v5.len() - tail].to_vec();
        v4[12..16].copy_from_slice(&4u32.to_le_bytes());
        v4.extend_from_slice(&0u64.to_le_bytes());
        v4.extend_from_slice(&(bonds.records.len() as u64).to_le_bytes());
        for (i, j, f) in &bonds.records {
            v4.extend_from_slice(&i.to_le_bytes());
            v4.extend_from_slice(&j.to_le_bytes());
            v4.extend_from_slice(&f[0].to_bits().to_le_bytes());
        }
        let old = Checkpoint::decode(&v4, Path::new("c")).unwrap().world;
        let restored = World::restore(&scene, &old, Path::new("c")).unwrap();
        assert_eq!(restored.capture().pair_histories, state.pair_histories);
    }

    #[test]
    fn a_checkpoint_naming_a_pair_outside_the_particles_is_refused_not_a_panic() {
        let scene = attracting_scene(60, 0.3, "[domain]\nplanar = true");
        let mut world = World::new(&scene, Path::new("s.toml")).unwrap();
        for _ in 0..50 {
            world.step().unwrap();
        }
        let mut contact = world.capture();
        assert!(!contact.contacts.is_empty());
        contact.contacts[0].j = 60;
        let mut history = world.capture();
        history.pair_histories[0].records.push((3, 1000, vec![0.0]));
        for state in [contact, history] {
            let e = World::restore(&scene, &state, Path::new("c")).err().expect("refused");
            assert!(e.to_string().contains("outside the 60 particles"), "{e}");
        }
    }

    /// A planar scene in which every pair attracts (van der Waals and JKR bonds, pH 2.5, 0.1 M):
    /// `count` cells at area fraction `fraction`, with `extra` sections.
    fn attracting_scene(count: usize, fraction: f64, extra: &str) -> ResolvedScene {
        let text = format!(
            "[[species]]\ncount = {count}\nvolume_fraction = {fraction}\nradius = 0.5e-6\ndensity = 1080.0\n{extra}\n[chemistry]\npH = 2.5\nionic_strength_mol_per_l = 0.1\n[interactions.vdw]\nenabled = true\n[interactions.jkr]\nenabled = true\nwork_of_adhesion = 1e-3\n[run]\nsteps = 400\n"
        );
        Scene::parse(&text, Path::new("s.toml")).unwrap().resolve(Path::new("s.toml")).unwrap()
    }

    /// Checkpoints `original` (through the file's bytes), rebuilds it as a checkpointing run does,
    /// restores a second world from the bytes, and checks that both step alike for `steps` steps.
    fn assert_restored_steps_exactly(scene: &ResolvedScene, mut original: World, steps: usize) {
        let file = Path::new("s.toml");
        let state = original.capture();
        let bytes = Checkpoint { scene_toml: scene.to_toml(), snapshots: 0, run_state: "{}".into(), world: state.clone() }.encode();
        let decoded = Checkpoint::decode(&bytes, file).unwrap().world;
        assert_eq!(decoded, state);
        original.rebuild_physics();
        let mut restored = World::restore(scene, &decoded, file).unwrap();
        for _ in 0..steps {
            original.step().unwrap();
            restored.step().unwrap();
        }
        assert_eq!(original.capture(), restored.capture());
    }

    #[test]
    fn a_restored_world_steps_exactly_as_the_rebuilt_original() {
        let scene = scene();
        let mut original = World::new(&scene, Path::new("s.toml")).unwrap();
        for _ in 0..10 {
            original.step().unwrap();
        }
        assert_restored_steps_exactly(&scene, original, 20);
    }

    #[test]
    fn a_restored_world_with_bonds_steps_exactly_as_the_rebuilt_original() {
        // Bonds stick from the step after they form: a restored world must know which bonds the
        // last step had (and their forces, the warm start), or its next step differs.
        let scene = attracting_scene(60, 0.3, "[domain]\nplanar = true");
        let mut original = World::new(&scene, Path::new("s.toml")).unwrap();
        for _ in 0..300 {
            original.step().unwrap();
        }
        assert!(original.surface.as_ref().unwrap().bond_count() > 5, "too few bonds to test");
        assert_restored_steps_exactly(&scene, original, 50);
    }

    #[test]
    fn a_restored_world_holding_pairs_in_secondary_minima_steps_as_the_original_left_alone() {
        // 150 cells at 30 % in a plane, 10 mM, -15 mV: a 4.8 kT secondary minimum behind a 13 kT
        // barrier, which the encounter model holds pairs in, drawing for each watched pair in the
        // neighbour list's order. The original keeps the list it built steps ago; the restored
        // world builds its own: both must be in the pairs' order (a list in the cells' order at
        // its build made a resumed run differ, tests/resume.rs).
        let text = "[[species]]\nname = \"cells\"\ncount = 150\nvolume_fraction = 0.3\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nplanar = true\n[chemistry]\nionic_strength_mol_per_l = 0.01\n[chemistry.species.cells]\nzeta = -0.015\n[interactions]\n[run]\nsteps = 2000\ndt = 2e-5\nseed = 3\n";
        let scene = Scene::parse(text, Path::new("s.toml")).unwrap().resolve(Path::new("s.toml")).unwrap();
        let mut original = World::new(&scene, Path::new("s.toml")).unwrap();
        for _ in 0..1000 {
            original.step().unwrap();
        }
        assert!(original.held_pairs().len() > 20, "too few held pairs to test: {}", original.held_pairs().len());
        // Restored at twenty points: the lists differ in order only until the original's next
        // build, a few steps, so one point alone may not see it.
        for point in 0..20 {
            let state = original.capture();
            let mut restored = World::restore(&scene, &state, Path::new("s.toml")).unwrap();
            for _ in 0..50 {
                original.step().unwrap();
                restored.step().unwrap();
            }
            assert_eq!(original.held_pairs(), restored.held_pairs(), "restored at point {point}");
            assert!(original.capture() == restored.capture(), "restored at point {point}: other states");
        }
    }

    #[test]
    fn a_rebuild_keeps_who_solves_the_contacts() {
        // Every pair attracts: the surface forces take all contacts, and in a periodic box the
        // particles have no Rapier collider, before and after a rebuild; with walls too (the
        // walls are constraints of the bond solve, and Rapier has no wall collider either).
        for (boundary, colliders) in [("periodic", 0), ("walls", 0)] {
            let scene = attracting_scene(30, 0.2, &format!("[domain]\nplanar = true\nboundary = \"{boundary}\""));
            let mut world = World::new(&scene, Path::new("s.toml")).unwrap();
            assert!(world.surface.as_ref().unwrap().owns_contacts());
            assert_eq!(world.surface.as_ref().unwrap().owns_walls(), boundary == "walls");
            assert_eq!(world.physics.colliders.len(), 0, "{boundary}: no collider at all");
            let particle_colliders = |w: &World| w.physics.colliders.iter().filter(|(_, c)| c.user_data != u128::MAX).count();
            let groups = |w: &World| {
                w.physics.colliders.iter().filter(|(_, c)| c.user_data != u128::MAX).map(|(_, c)| c.collision_groups()).collect::<Vec<_>>()
            };
            assert_eq!(particle_colliders(&world), colliders, "{boundary}");
            let before = groups(&world);
            world.rebuild_physics();
            assert_eq!(particle_colliders(&world), colliders, "{boundary} after the rebuild");
            assert_eq!(groups(&world), before, "{boundary}: collision groups changed by the rebuild");
            assert!(before.iter().all(|g| *g == super::super::particle_groups(true)), "{boundary}: particles pair in Rapier");
        }
        // The guards are inelastic: with a restitution, Rapier keeps the particle pairs.
        // With walls, Rapier then keeps the walls too: 30 particle colliders and 4 walls.
        let scene = attracting_scene(30, 0.2, "[domain]\nplanar = true\nboundary = \"walls\"\n[contact]\nrestitution = 0.5");
        let mut world = World::new(&scene, Path::new("s.toml")).unwrap();
        assert!(!world.surface.as_ref().unwrap().owns_contacts() && !world.surface.as_ref().unwrap().owns_walls());
        assert!(world.rapier_pairs());
        for _ in 0..2 {
            assert_eq!(world.physics.colliders.len(), 34);
            world.rebuild_physics();
        }
    }
}
