//! Where a scene's relative paths are read from: the directory of the scene file,
//! or — for the built-in showcase — files compiled into the binary, so that
//! `mirage` works from any directory.

use std::path::{Path, PathBuf};

/// The showcase scene file, compiled in.
pub const SHOWCASE_TOML: &str = include_str!("../../scenes/showcase.toml");

/// The name the built-in showcase is reported under.
pub const SHOWCASE_NAME: &str = "scenes/showcase.toml (built in)";

/// Files the showcase refers to, by the path the scene uses.
const EMBEDDED: &[(&str, &[u8])] = &[
    (
        "meshes/knot.obj",
        include_bytes!("../../scenes/meshes/knot.obj"),
    ),
    (
        "meshes/gem.obj",
        include_bytes!("../../scenes/meshes/gem.obj"),
    ),
    (
        "meshes/gem.mtl",
        include_bytes!("../../scenes/meshes/gem.mtl"),
    ),
    (
        "textures/checker.png",
        include_bytes!("../../scenes/textures/checker.png"),
    ),
];

/// A source of the files a scene refers to.
#[derive(Debug, Clone)]
pub enum Files {
    /// Paths relative to this directory on disk.
    Disk(PathBuf),
    /// The files compiled into the binary.
    Embedded,
}

impl Files {
    /// The path to show in messages for `rel`.
    pub(super) fn display(&self, rel: &str) -> PathBuf {
        match self {
            Files::Disk(dir) => dir.join(rel),
            Files::Embedded => Path::new("scenes").join(rel),
        }
    }

    /// Reads `rel`.
    pub(super) fn read(&self, rel: &str) -> std::io::Result<Vec<u8>> {
        match self {
            Files::Disk(dir) => std::fs::read(dir.join(rel)),
            Files::Embedded => {
                let wanted = normalize(rel);
                EMBEDDED
                    .iter()
                    .find(|(name, _)| *name == wanted)
                    .map(|(_, bytes)| bytes.to_vec())
                    .ok_or_else(|| {
                        std::io::Error::new(
                            std::io::ErrorKind::NotFound,
                            "not among the built-in files",
                        )
                    })
            }
        }
    }
}

/// `meshes/./a/../gem.mtl` -> `meshes/gem.mtl`, for looking up embedded files.
fn normalize(rel: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in rel.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            p => parts.push(p),
        }
    }
    parts.join("/")
}
