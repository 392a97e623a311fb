//! Scene loader: any bytes are parsed and resolved; an error is fine, a panic is a bug. A scene
//! that resolves must also re-resolve from its own resolved TOML (what --resume relies on).
#![no_main]

use flocdem::scene::Scene;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let file = Path::new("fuzz.toml");
    let Ok(scene) = Scene::parse(text, file) else { return };
    if let Ok(resolved) = scene.resolve(file) {
        let again = Scene::parse(&resolved.to_toml(), file).expect("a resolved scene parses");
        let again = again.resolve(file).expect("a resolved scene resolves");
        assert_eq!(again.to_toml(), resolved.to_toml(), "resolving is idempotent");
    }
});
