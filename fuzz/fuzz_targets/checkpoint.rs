//! Checkpoint reader: any bytes through `Checkpoint::decode`, then as `flocdem run --resume`
//! goes on: the scene it carries parsed and resolved, the world restored from the state and
//! stepped once. An error is fine, a panic, abort or hang is a bug; what decodes encodes to the
//! same bytes (current version).
#![no_main]

use flocdem::engine::{Checkpoint, World};
use flocdem::scene::Scene;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let file = Path::new("checkpoint.bin");
    let Ok(checkpoint) = Checkpoint::decode(data, file) else { return };
    // Versions 2-4 are read but written as the current one.
    if data.get(12..16) == Some(&5u32.to_le_bytes()[..]) {
        assert_eq!(checkpoint.encode(), data, "a decoded checkpoint encodes to its bytes");
    }
    let Ok(scene) = Scene::parse(&checkpoint.scene_toml, file) else { return };
    let Ok(scene) = scene.resolve(file) else { return };
    if scene.to_toml() != checkpoint.scene_toml {
        return; // refused by the resume
    }
    if let Ok(mut world) = World::restore(&scene, &checkpoint.world, file) {
        let _ = world.step();
    }
});
