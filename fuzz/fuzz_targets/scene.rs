//! The scene loader, TOML text to validated scene: any input gives a scene
//! or an error, never a panic. Meshes and textures resolve to the built-in
//! files only, so nothing on disk is read.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = mirage::Scene::from_toml(
            text,
            std::path::Path::new("fuzz.toml"),
            mirage::scene::Files::embedded(),
        );
    }
});
