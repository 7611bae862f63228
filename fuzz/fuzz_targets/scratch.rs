//! What the file-based targets share: a scratch directory of this process,
//! and loading a scene from it.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// This process's scratch directory, made on first use.
pub fn dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("mirage-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// Loads `scene` (text) as if it were a file in [`dir`]; errors are fine,
/// panics are what the fuzzer looks for.
pub fn load(scene: &str) {
    let d = dir();
    let _ = mirage::Scene::from_toml(scene, &d.join("fuzz.toml"), mirage::scene::Files::disk(d));
}
