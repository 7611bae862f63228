//! What a capture run will do, worked out and checked before any device is
//! opened or any directory made: the set, each scene, every capture's name,
//! camera and technique, and what each capture and the contact sheet would
//! replace. Every error here is bad input (exit 2).

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use super::index::Failure;
use super::set::{in_shard, Capture, CaptureSet, SceneSpec};
use super::{index_path, CaptureOptions};
use crate::error::{Error, Result};
use crate::Scene;

/// A checked capture run.
pub struct Plan {
    /// The set.
    pub set: CaptureSet,
    /// Per scene that loaded: its index in the set, the scene and the
    /// captures of this shard.
    pub scenes: Vec<(usize, Scene, Vec<Capture>)>,
    /// Scenes that did not load: reported as failed captures, the others
    /// still run.
    pub failures: Vec<Failure>,
}

/// Loads and checks everything `options` asks for.
pub fn plan(options: &CaptureOptions) -> Result<Plan> {
    let set = CaptureSet::load(&options.set)?;
    let out = &options.out;
    if out.exists() && !out.is_dir() {
        return Err(Error::Usage(format!(
            "{}: the output directory is not a directory",
            out.display()
        )));
    }
    // Refused now rather than after every image is rendered.
    crate::output::check_replaceable(&index_path(out))?;
    let mut loaded = Vec::new();
    let mut failures = Vec::new();
    for (i, spec) in set.scenes.iter().enumerate() {
        match Scene::load(&spec.file) {
            Ok(scene) => {
                check_techniques(&set.source, spec, &scene)?;
                let all = spec.captures(i, &scene);
                check_cameras(&set.source, spec, &scene, &all)?;
                loaded.push((i, scene, all));
            }
            Err(e) => {
                // The failure is named by the scene file; its message need
                // not say the file again ("failed: s.toml: s.toml: ...").
                let name = spec.file.display().to_string();
                let error = e.to_string();
                let error = match error.strip_prefix(&format!("{name}: ")) {
                    Some(rest) => rest.to_string(),
                    None => error,
                };
                failures.push(Failure { name, error });
            }
        }
    }
    check_names(&set, &loaded)?;
    check_outputs(&set, &loaded, options)?;
    let scenes = loaded
        .into_iter()
        .map(|(i, scene, all)| {
            let mine = all
                .into_iter()
                .filter(|c| in_shard(&c.name, options.shard))
                .collect();
            (i, scene, mine)
        })
        .collect();
    Ok(Plan {
        set,
        scenes,
        failures,
    })
}

/// As with `--reflect` and `--refract`: a technique that fits no object of
/// the scene would capture the scene's own image under its name.
fn check_techniques(source: &Path, spec: &SceneSpec, scene: &Scene) -> Result<()> {
    let err = |key: &str, why: String| {
        Error::input(
            source,
            spec.key_of(key),
            format!("{why} ({} takes it)", spec.key),
        )
    };
    for t in spec.reflect.iter().flatten() {
        scene
            .reflect_fits(*t)
            .map_err(|why| err("reflect", format!("`{t}`: {why}")))?;
    }
    for t in spec.refract.iter().flatten() {
        scene
            .planar_refraction_fits()
            .map_err(|why| err("refract", format!("`{t}`: {why}")))?;
    }
    Ok(())
}

/// A camera path's frames are cameras the scene file never checked: a
/// keyframe may put the eye on the target, or look along the scene's up.
fn check_cameras(source: &Path, spec: &SceneSpec, scene: &Scene, all: &[Capture]) -> Result<()> {
    for c in all.iter().filter(|c| c.camera != scene.camera) {
        if let Err((key, why)) = c.camera.check() {
            // The key names the path (`cameras[1]`); the label, which says
            // `keyframes[1] 1/2` for its first frame, would read as a
            // keyframe's index there.
            return Err(Error::input(
                source,
                format!("{}[{}]", spec.key_of("cameras"), c.camera_path),
                format!(
                    "the frame of {} ({}): camera.{key} {why}",
                    c.name, c.camera_label
                ),
            ));
        }
    }
    Ok(())
}

/// Names are unique across the set: `a.toml` with bounces 0 and a scene
/// file `a-b0.toml` both make `a-b0.png`.
fn check_names(set: &CaptureSet, loaded: &[(usize, Scene, Vec<Capture>)]) -> Result<()> {
    let mut names: HashMap<&str, &str> = HashMap::new();
    for (i, _, all) in loaded {
        let key = &set.scenes[*i].key;
        for c in all {
            if let Some(other) = names.insert(&c.name, key) {
                let why = if other == key {
                    "a value or camera path listed twice?".to_string()
                } else {
                    format!("{other} makes it too")
                };
                return Err(Error::input(
                    &set.source,
                    key,
                    format!("two captures would both be named {} ({why})", c.name),
                ));
            }
        }
    }
    Ok(())
}

/// No capture may replace a file any scene of the set reads (its scene
/// file, its textures) or the set itself, nor the contact sheet a capture
/// or the index.
fn check_outputs(
    set: &CaptureSet,
    loaded: &[(usize, Scene, Vec<Capture>)],
    options: &CaptureOptions,
) -> Result<()> {
    let mut reads: Vec<&Path> = vec![set.source.as_path()];
    for (i, scene, _) in loaded {
        reads.push(&set.scenes[*i].file);
        reads.extend(scene.textures.iter().map(|t| t.path.as_path()));
    }
    let outputs: Vec<PathBuf> = loaded
        .iter()
        .flat_map(|(_, _, all)| all.iter().map(|c| options.out.join(&c.name)))
        .collect();
    for path in &outputs {
        crate::output::check_not_input(path, "capture", &reads)?;
    }
    if let Some(sheet) = &options.sheet {
        let index = index_path(&options.out);
        let written: Vec<&Path> = outputs
            .iter()
            .map(PathBuf::as_path)
            .chain(std::iter::once(index.as_path()))
            .collect();
        // By name (most do not exist yet), and by file (links to those that do).
        if let Some(clash) = written.iter().find(|p| same_place(sheet, p)) {
            return Err(Error::Usage(format!(
                "{}: the contact sheet would replace {}, which this capture writes; name another file",
                sheet.display(),
                clash.display()
            )));
        }
        crate::output::check_not_input(sheet, "contact sheet", &written)?;
    }
    Ok(())
}

/// Whether `a` and `b` name one place, where either may not exist yet:
/// their absolute forms with `.` and `..` taken out.
fn same_place(a: &Path, b: &Path) -> bool {
    let lexical = |p: &Path| -> Option<PathBuf> {
        let mut out = PathBuf::new();
        for part in std::path::absolute(p).ok()?.components() {
            match part {
                Component::CurDir => {}
                Component::ParentDir => {
                    out.pop();
                }
                other => out.push(other),
            }
        }
        Some(out)
    };
    lexical(a).is_some_and(|x| Some(x) == lexical(b))
}
