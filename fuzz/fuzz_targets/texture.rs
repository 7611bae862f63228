//! The texture path: the input is a texture file (PNG, JPEG or anything the
//! decoder may sniff) used by a material. Any input gives a scene or an
//! error, never a panic.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

fn dir() -> &'static std::path::Path {
    static DIR: OnceLock<std::path::PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("mirage-fuzz-texture-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

const SCENE: &str = "[camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n\
                     [materials.t]\ntexture = \"t.png\"\n\
                     [[object]]\nprimitive = \"cube\"\nmaterial = \"t\"\n";

fuzz_target!(|data: &[u8]| {
    let d = dir();
    std::fs::write(d.join("t.png"), data).unwrap();
    let _ = mirage::Scene::from_toml(
        SCENE,
        &d.join("fuzz.toml"),
        mirage::scene::Files::disk(d),
    );
});
