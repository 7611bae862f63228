//! `index.json`: what a capture run wrote, one entry per image, read back
//! by the next run (to skip what has not changed) and by `mirage diff`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Largest index file read (a set of a hundred thousand captures fits).
const MAX_INDEX_BYTES: u64 = 256 << 20;

/// One captured image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// File name, in the directory of the index.
    pub name: String,
    /// The scene file, as the capture set names it.
    pub scene: String,
    /// SHA-256 of the scene file and every file it reads.
    pub scene_digest: String,
    /// `--reflect` value, if the set gave one.
    pub reflect: Option<String>,
    /// `--refract` value, if the set gave one.
    pub refract: Option<String>,
    /// Bounces rendered.
    pub bounces: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The camera, in words (`scene`, `orbit 3/8`, `keyframes[0] 2/5`).
    pub camera: String,
    /// Milliseconds from the start of recording to the readback.
    pub render_ms: f64,
    /// SHA-256 of the PNG file.
    pub hash: String,
    /// SHA-256 of everything the image depends on (scene digest, matrix
    /// values, camera, mirage version, driver): equal inputs, equal image.
    pub inputs: String,
    /// The FLIP mean `mirage diff` allows, from the capture set.
    pub max_flip: Option<f32>,
    /// mirage's version.
    pub mirage: String,
    /// The Vulkan device and driver.
    pub driver: String,
}

/// A capture that could not be made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The capture's file name, or the scene file when it did not load.
    pub name: String,
    /// Why.
    pub error: String,
}

/// The whole index.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Index {
    /// The capture set it came from.
    pub set: String,
    /// `K/N` when one shard of the set was captured.
    pub shard: Option<String>,
    /// Captured images, by name.
    pub captures: Vec<Entry>,
    /// Captures that failed.
    pub failures: Vec<Failure>,
}

impl Index {
    /// Reads `path`; errors name the file.
    pub fn load(path: &Path) -> Result<Index> {
        let bytes = crate::output::read_bounded(path, MAX_INDEX_BYTES)?;
        let index: Index = serde_json::from_slice(&bytes)
            .map_err(|e| Error::input(path, "index", format!("not a mirage capture index: {e}")))?;
        // A capture set refuses a threshold outside FLIP's range; an edited
        // index must not bring one in (-1 would fail every image, 7 pass any).
        if let Some((e, m)) = index.captures.iter().find_map(|e| {
            e.max_flip
                .filter(|m| !(0.0..=1.0).contains(m))
                .map(|m| (e, m))
        }) {
            return Err(Error::input(
                path,
                "captures.max_flip",
                format!("{}: {m} is not a FLIP mean (0 to 1)", e.name),
            ));
        }
        Ok(index)
    }

    /// Writes it to `path` (whole or not at all).
    pub fn save(&self, path: &Path) -> Result<()> {
        self.stage(path)?.commit()
    }

    /// Writes it next to `path`, to be renamed into place by
    /// [`Staged::commit`](crate::output::Staged::commit).
    pub fn stage(&self, path: &Path) -> Result<crate::output::Staged> {
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::Usage(format!("cannot encode the index: {e}")))?;
        text.push('\n');
        crate::output::stage_bytes(path, text.as_bytes())
    }
}

/// A file name without a directory part: an index cannot point outside its
/// own directory, which `diff --bless` writes into and `capture` removes
/// stale images from.
pub fn plain_name(name: &str) -> bool {
    let mut parts = Path::new(name).components();
    matches!(parts.next(), Some(std::path::Component::Normal(_))) && parts.next().is_none()
}
