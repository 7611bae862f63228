//! The OBJ/MTL path: the input is split at its first NUL byte into an OBJ
//! file and the MTL file it may name (`m.mtl`), loaded through a scene that
//! uses the mesh with a material of its own. Any input gives a scene or an
//! error, never a panic.
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

fn dir() -> &'static std::path::Path {
    static DIR: OnceLock<std::path::PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("mirage-fuzz-obj-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

const SCENE: &str = "[camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n\
                     [[object]]\nmesh = \"m.obj\"\n";

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let d = dir();
    std::fs::write(d.join("m.obj"), obj).unwrap();
    std::fs::write(d.join("m.mtl"), mtl).unwrap();
    let _ = mirage::Scene::from_toml(
        SCENE,
        &d.join("fuzz.toml"),
        mirage::scene::Files::disk(d),
    );
});
