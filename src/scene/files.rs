//! Where a scene's relative paths are read from: the directory of the scene file,
//! or — for the built-in showcase — files compiled into the binary, so that
//! `mirage` works from any directory.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use sha2::{Digest, Sha256};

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

/// A source of the files a scene refers to, which remembers what was read
/// from it (clones share the record), so that a scene's digest covers every
/// file it depends on.
#[derive(Debug, Clone)]
pub struct Files {
    source: Source,
    read: ReadLog,
}

/// Every file read, by its path in the scene, with its SHA-256.
type ReadLog = Arc<Mutex<Vec<(String, [u8; 32])>>>;

#[derive(Debug, Clone)]
enum Source {
    Disk(PathBuf),
    Embedded,
}

impl Files {
    /// Paths relative to `dir` on disk.
    pub fn disk(dir: impl Into<PathBuf>) -> Files {
        Files::from(Source::Disk(dir.into()))
    }

    /// The files compiled into the binary (the showcase's).
    pub fn embedded() -> Files {
        Files::from(Source::Embedded)
    }

    fn from(source: Source) -> Files {
        Files {
            source,
            read: Arc::default(),
        }
    }

    /// SHA-256 (hex) of `text` and of every file read so far, with its
    /// path, in the order read: what a scene's pixels can depend on.
    pub(super) fn digest(&self, text: &str) -> String {
        let mut h = Sha256::new();
        h.update((text.len() as u64).to_le_bytes());
        h.update(text.as_bytes());
        for (rel, hash) in self.read.lock().map(|r| r.clone()).unwrap_or_default() {
            h.update((rel.len() as u64).to_le_bytes());
            h.update(rel.as_bytes());
            h.update(hash);
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The path to show in messages for `rel`.
    pub(super) fn display(&self, rel: &str) -> PathBuf {
        match &self.source {
            Source::Disk(dir) => dir.join(rel),
            Source::Embedded => Path::new("scenes").join(rel),
        }
    }

    /// Reads `rel`, and notes its hash for [`Files::digest`].
    /// Reads `rel`, at most `max` bytes of it (see [`crate::output::read_limited`]).
    pub(super) fn read(&self, rel: &str, max: u64) -> std::io::Result<Vec<u8>> {
        let bytes = self.read_uncounted(rel, max)?;
        if let Ok(mut read) = self.read.lock() {
            // A file read twice (an OBJ's MTL, for a second pass over the
            // OBJ) is one input: the digest stays what one read gives.
            let entry = (rel.to_string(), Sha256::digest(&bytes).into());
            if !read.contains(&entry) {
                read.push(entry);
            }
        }
        Ok(bytes)
    }

    fn read_uncounted(&self, rel: &str, max: u64) -> std::io::Result<Vec<u8>> {
        match &self.source {
            Source::Disk(dir) => crate::output::read_limited(&dir.join(rel), max),
            Source::Embedded => {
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
