//! `mirage accuracy`: every scene × every technique that applies to it,
//! rendered and compared with the reference ray tracer, as a markdown table
//! (`docs/accuracy.md` is its output for `scenes/`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use image::RgbImage;

use crate::compare::compare;
use crate::error::Result;
use crate::gpu::Context;
use crate::scene::{ReflectTechnique, RefractTechnique};
use crate::{Renderer, Scene};

/// The size `mirage accuracy` measures at unless `--size` says otherwise.
pub const DEFAULT_SIZE: (u32, u32) = (320, 180);

/// One technique applied to every object it fits (the others keep the
/// scene's own), or the scene as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Choice {
    /// The scene's own techniques (a scene without mirrors or refractors).
    Own,
    /// `--reflect`.
    Reflect(ReflectTechnique),
    /// A refract technique (planar or cube map).
    Refract(RefractTechnique),
}

impl std::fmt::Display for Choice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Choice::Own => write!(f, "(scene's own)"),
            Choice::Reflect(t) => write!(f, "reflect {t}"),
            Choice::Refract(t) => write!(f, "refract {t}"),
        }
    }
}

/// One measured row.
#[derive(Debug, Clone)]
pub struct Row {
    /// The scene file's name (no directory, no extension).
    pub scene: String,
    /// The technique.
    pub choice: Choice,
    /// FLIP mean against the reference.
    pub flip: f32,
    /// Share of pixels (0..=1) more than 32/255 off.
    pub over32: f64,
    /// Milliseconds for the frame (first frame of a new renderer,
    /// recording to readback).
    pub frame_ms: f64,
}

/// The techniques that apply to `scene`: every reflect technique of each
/// kind of reflector it has, every refract technique of each kind of
/// refractor, or the scene's own when it has neither.
pub fn choices(scene: &Scene) -> Vec<Choice> {
    let mut out = Vec::new();
    for t in ReflectTechnique::all() {
        let fits = scene
            .objects
            .iter()
            .filter_map(|o| o.reflect)
            .any(|r| r.plane.is_some() == t.is_planar());
        if fits {
            out.push(Choice::Reflect(t));
        }
    }
    for t in RefractTechnique::all() {
        let fits = scene
            .objects
            .iter()
            .filter_map(|o| o.refract)
            .any(|r| r.plane.is_some() == t.is_planar());
        if fits {
            out.push(Choice::Refract(t));
        }
    }
    if out.is_empty() {
        out.push(Choice::Own);
    }
    out
}

/// Loads the scene file `path` at `size`.
pub fn load(path: &Path, size: (u32, u32)) -> Result<Scene> {
    let mut scene = Scene::load(path)?;
    scene.set_size(size.0, size.1)?;
    Ok(scene)
}

/// Measures one choice on `scene` (loaded from `path`) against its
/// `reference` image.
pub fn measure_choice(
    ctx: &Arc<Context>,
    path: &Path,
    scene: &Scene,
    reference: &RgbImage,
    choice: Choice,
) -> Result<Row> {
    let mut s = scene.clone();
    match choice {
        Choice::Own => {}
        Choice::Reflect(t) => s.set_reflect_technique(t),
        Choice::Refract(t) => s.set_refract_technique(t),
    }
    let mut renderer = Renderer::with_context(ctx.clone(), &s)?;
    let start = Instant::now();
    let image = renderer.render()?;
    let frame_ms = start.elapsed().as_secs_f64() * 1e3;
    let m = compare(reference, &image)?;
    Ok(Row {
        scene: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        choice,
        flip: m.flip_mean,
        over32: m.over[2],
        frame_ms,
    })
}

/// The scene files of directory `dir` (`*.toml`), sorted. Anything of that
/// name but a directory is one: a FIFO or a device there is refused when
/// it is read, not skipped without a word. Hidden files and broken links
/// are not scenes (an editor's lock file, `.#wall_mirror.toml`, is both).
pub fn scene_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|source| crate::Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let hidden = p
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'));
            let broken_link = p.is_symlink() && std::fs::metadata(p).is_err();
            !hidden && !broken_link && !p.is_dir() && p.extension().is_some_and(|e| e == "toml")
        })
        .collect();
    files.sort();
    Ok(files)
}

/// The rows as a markdown table (FLIP to 5 decimals, share to 3, time to
/// whole milliseconds).
pub fn table(rows: &[Row]) -> String {
    let mut s =
        String::from("| scene | technique | FLIP | > 32/255 | frame ms |\n|---|---|---|---|---|\n");
    for r in rows {
        s += &format!(
            "| `{}` | {} | {:.5} | {:.3}% | {:.0} |\n",
            r.scene,
            r.choice,
            r.flip,
            r.over32 * 100.0,
            r.frame_ms
        );
    }
    s
}

/// The cells of each row of a table [`table`] wrote (scene, technique,
/// FLIP, share, frame ms), as text; other lines are skipped.
pub fn cells(table: &str) -> Vec<[String; 5]> {
    table
        .lines()
        .filter(|l| l.starts_with("| `"))
        .filter_map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            (cells.len() == 5).then(|| [0, 1, 2, 3, 4].map(|i| cells[i].to_string()))
        })
        .collect()
}

impl Choice {
    /// The technique's name (`scene` for [`Choice::Own`]).
    pub fn technique(&self) -> String {
        match self {
            Choice::Own => "scene".into(),
            Choice::Reflect(t) => t.to_string(),
            Choice::Refract(t) => t.to_string(),
        }
    }

    /// The choice [`Display`](std::fmt::Display) wrote as `text`.
    pub fn parse(text: &str) -> Option<Choice> {
        if text == "(scene's own)" {
            return Some(Choice::Own);
        }
        if let Some(t) = text.strip_prefix("reflect ") {
            return ReflectTechnique::parse(t).ok().map(Choice::Reflect);
        }
        text.strip_prefix("refract ")
            .and_then(|t| RefractTechnique::parse(t).ok())
            .map(Choice::Refract)
    }
}
