//! Capture sets: which scenes to capture and, per scene, the matrix of
//! techniques, bounces, sizes and camera paths (docs/capture.md). Parsed and
//! checked before anything is rendered; a bad set is exit 2, naming the file
//! and key.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use crate::error::{Error, Result};
use crate::scene::{deserialize_toml, Camera, ReflectTechnique, RefractTechnique, Scene};

/// A capture-set file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    #[serde(default)]
    defaults: Matrix,
    #[serde(default, rename = "scene")]
    scenes: Vec<SceneEntry>,
}

/// The matrix keys, in `[defaults]` or a `[[scene]]`.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Matrix {
    reflect: Option<Vec<String>>,
    refract: Option<Vec<String>>,
    bounces: Option<Vec<u32>>,
    sizes: Option<Vec<String>>,
    cameras: Option<Vec<toml::Value>>,
    max_flip: Option<f32>,
}

/// `[[scene]]`: a scene file and its own matrix keys.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneEntry {
    file: String,
    reflect: Option<Vec<String>>,
    refract: Option<Vec<String>>,
    bounces: Option<Vec<u32>>,
    sizes: Option<Vec<String>>,
    cameras: Option<Vec<toml::Value>>,
    max_flip: Option<f32>,
}

/// A camera path of a capture matrix.
#[derive(Debug, Clone, PartialEq)]
pub enum CameraPath {
    /// The scene's camera.
    Scene,
    /// `{ orbit = N }`: N frames around the scene camera's target, about its
    /// up axis, a full turn in equal steps (frame 0 is the scene's camera).
    Orbit(u32),
    /// `{ keyframes = [...], frames = N }`: N frames along the keyframes,
    /// eye, target and field of view interpolated linearly, the first and the
    /// last frame on the first and the last keyframe.
    Keyframes(Vec<Keyframe>, u32),
}

/// One keyframe: where the eye is, what it looks at, its field of view
/// (the scene's when not given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keyframe {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y: Option<f32>,
}

/// One scene of a set and its matrix, checked.
#[derive(Debug, Clone)]
pub struct SceneSpec {
    /// The scene file, resolved next to the set file.
    pub file: PathBuf,
    /// Its key in the set (`scene[2]`), for messages.
    pub key: String,
    /// `--reflect` values to capture (`None`: the scene's own techniques).
    pub reflect: Vec<Option<ReflectTechnique>>,
    /// `--refract` values to capture (`None`: the scene's own).
    pub refract: Vec<Option<RefractTechnique>>,
    /// Bounce counts (`None`: the scene's).
    pub bounces: Vec<Option<u32>>,
    /// Sizes (`None`: the scene's).
    pub sizes: Vec<Option<(u32, u32)>>,
    /// Camera paths.
    pub cameras: Vec<CameraPath>,
    /// The FLIP mean `mirage diff` allows for these captures.
    pub max_flip: Option<f32>,
    /// The matrix keys this scene took from `[defaults]` (`reflect`, ...),
    /// so that an error in one names `defaults.KEY`.
    pub inherited: Vec<&'static str>,
}

impl SceneSpec {
    /// Where matrix key `name` of this scene was set: `scene[i].NAME`, or
    /// `defaults.NAME` when it came from `[defaults]`.
    pub fn key_of(&self, name: &str) -> String {
        if self.inherited.contains(&name) {
            format!("defaults.{name}")
        } else {
            format!("{}.{name}", self.key)
        }
    }
}

/// One image to capture.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// Its file name in the output directory (stable: made of the scene
    /// file's name and the matrix values).
    pub name: String,
    /// Which [`SceneSpec`] it belongs to.
    pub spec: usize,
    /// `--reflect` (None: the scene's techniques).
    pub reflect: Option<ReflectTechnique>,
    /// `--refract` (None: the scene's).
    pub refract: Option<RefractTechnique>,
    /// Bounces (None: the scene's).
    pub bounces: Option<u32>,
    /// Size (None: the scene's).
    pub size: Option<(u32, u32)>,
    /// The camera used.
    pub camera: Camera,
    /// What camera it is, in words (`scene`, `orbit 3/8`, `keyframes[1] 2/5`).
    pub camera_label: String,
    /// Which entry of its scene's `cameras` list made it (0 for the scene's
    /// own camera when the list is left out).
    pub camera_path: usize,
    /// Threshold for `mirage diff`.
    pub max_flip: Option<f32>,
}

/// A checked capture set.
#[derive(Debug, Clone)]
pub struct CaptureSet {
    /// The set file.
    pub source: PathBuf,
    /// Its scenes, in file order.
    pub scenes: Vec<SceneSpec>,
}

impl CaptureSet {
    /// Reads and checks the capture set `path`.
    pub fn load(path: &Path) -> Result<CaptureSet> {
        let text = crate::scene::read_text_file(path, "capture set")?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        CaptureSet::parse(&text, path, &dir)
    }

    /// Checks capture-set `text` (from `source`), scene paths relative to `dir`.
    pub fn parse(text: &str, source: &Path, dir: &Path) -> Result<CaptureSet> {
        let file: SetFile = deserialize_toml(text, source)?;
        let err = |key: String, message: String| Error::input(source, key, message);
        if file.scenes.is_empty() {
            return Err(err(
                "scene".into(),
                "the set names no scene: add a [[scene]] with file = \"...\"".into(),
            ));
        }
        // `[defaults]` is checked on its own, so that its errors name it
        // rather than the first scene that inherits it.
        spec(&file.defaults, PathBuf::new(), "defaults".into()).map_err(|(k, m)| err(k, m))?;
        let mut stems: HashMap<String, usize> = HashMap::new();
        let mut scenes = Vec::with_capacity(file.scenes.len());
        for (i, entry) in file.scenes.iter().enumerate() {
            let key = format!("scene[{i}]");
            let path = dir.join(&entry.file);
            match std::fs::metadata(&path) {
                Ok(m) if m.is_file() => {}
                Ok(_) => {
                    return Err(err(
                        format!("{key}.file"),
                        format!(
                            "{} is not a regular file (a directory, FIFO or device cannot be read as a scene)",
                            path.display()
                        ),
                    ))
                }
                Err(e) => {
                    return Err(err(
                        format!("{key}.file"),
                        format!("no scene file {}: {e}", path.display()),
                    ))
                }
            }
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Some(j) = stems.insert(stem.clone(), i) {
                return Err(err(
                    format!("{key}.file"),
                    format!(
                        "scene[{j}] is also named `{stem}`: their captures' file names would clash"
                    ),
                ));
            }
            let d = &file.defaults;
            let m = Matrix {
                reflect: entry.reflect.clone().or_else(|| d.reflect.clone()),
                refract: entry.refract.clone().or_else(|| d.refract.clone()),
                bounces: entry.bounces.clone().or_else(|| d.bounces.clone()),
                sizes: entry.sizes.clone().or_else(|| d.sizes.clone()),
                cameras: entry.cameras.clone().or_else(|| d.cameras.clone()),
                max_flip: entry.max_flip.or(d.max_flip),
            };
            let mut spec = spec(&m, path, key).map_err(|(k, m)| err(k, m))?;
            spec.inherited = [
                ("reflect", entry.reflect.is_none() && d.reflect.is_some()),
                ("refract", entry.refract.is_none() && d.refract.is_some()),
                ("bounces", entry.bounces.is_none() && d.bounces.is_some()),
                ("sizes", entry.sizes.is_none() && d.sizes.is_some()),
                ("cameras", entry.cameras.is_none() && d.cameras.is_some()),
            ]
            .into_iter()
            .filter_map(|(k, from_defaults)| from_defaults.then_some(k))
            .collect();
            scenes.push(spec);
        }
        Ok(CaptureSet {
            source: source.to_path_buf(),
            scenes,
        })
    }
}

type KeyError = (String, String);

/// Checks one scene's merged matrix.
fn spec(m: &Matrix, file: PathBuf, key: String) -> std::result::Result<SceneSpec, KeyError> {
    let k = |name: &str| format!("{key}.{name}");
    let list = |name: &str,
                v: &Option<Vec<String>>|
     -> std::result::Result<Option<Vec<String>>, KeyError> {
        match v {
            Some(v) if v.is_empty() => Err((
                k(name),
                "an empty list captures nothing: leave the key out for the scene's own value"
                    .into(),
            )),
            v => Ok(v.clone()),
        }
    };
    let reflect = match list("reflect", &m.reflect)? {
        None => vec![None],
        Some(v) => v
            .iter()
            .map(|s| {
                ReflectTechnique::parse(s)
                    .map(Some)
                    .map_err(|e| (k("reflect"), e))
            })
            .collect::<std::result::Result<_, _>>()?,
    };
    let refract = match list("refract", &m.refract)? {
        None => vec![None],
        Some(v) => v
            .iter()
            .map(|s| match RefractTechnique::parse(s) {
                Ok(t) if t.is_planar() => Ok(Some(t)),
                Ok(_) => Err((k("refract"), format!("`{s}` is not a planar-refraction technique (virtual-eye, exact), which is what --refract sets"))),
                Err(e) => Err((k("refract"), e)),
            })
            .collect::<std::result::Result<_, _>>()?,
    };
    let bounces = match &m.bounces {
        None => vec![None],
        Some(v) if v.is_empty() => {
            return Err((k("bounces"), "an empty list captures nothing".into()))
        }
        Some(v) => {
            if let Some(b) = v.iter().find(|&&b| b > crate::scene::MAX_BOUNCES) {
                return Err((
                    k("bounces"),
                    format!(
                        "{b} is over the most bounces, {}",
                        crate::scene::MAX_BOUNCES
                    ),
                ));
            }
            v.iter().map(|&b| Some(b)).collect()
        }
    };
    let sizes = match list("sizes", &m.sizes)? {
        None => vec![None],
        Some(v) => v
            .iter()
            .map(|s| parse_size(s).map(Some).map_err(|e| (k("sizes"), e)))
            .collect::<std::result::Result<_, _>>()?,
    };
    let cameras = match &m.cameras {
        None => vec![CameraPath::Scene],
        Some(v) if v.is_empty() => {
            return Err((k("cameras"), "an empty list captures nothing".into()))
        }
        Some(v) => v
            .iter()
            .enumerate()
            .map(|(i, c)| camera_path(c).map_err(|e| (format!("{key}.cameras[{i}]"), e)))
            .collect::<std::result::Result<_, _>>()?,
    };
    if let Some(f) = m.max_flip.filter(|f| !(0.0..=1.0).contains(f)) {
        return Err((k("max_flip"), format!("{f}: FLIP lies between 0 and 1")));
    }
    Ok(SceneSpec {
        file,
        key,
        reflect,
        refract,
        bounces,
        sizes,
        cameras,
        max_flip: m.max_flip,
        inherited: Vec::new(),
    })
}

/// `WxH`, each side 1 to the largest image side.
pub fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not a size WxH, e.g. 320x180");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    let max = crate::scene::MAX_IMAGE_SIDE;
    if !(1..=max).contains(&w) || !(1..=max).contains(&h) {
        return Err(format!("{s}: width and height must be between 1 and {max}"));
    }
    Ok((w, h))
}

/// `"scene"`, `{ orbit = N }` or `{ keyframes = [...], frames = N }`.
fn camera_path(v: &toml::Value) -> std::result::Result<CameraPath, String> {
    const WANTED: &str = "expected \"scene\", { orbit = N } or { keyframes = [{ eye = [..], target = [..] }, ...], frames = N }";
    match v {
        toml::Value::String(s) if s == "scene" => Ok(CameraPath::Scene),
        toml::Value::Table(t) => {
            let frames = |key: &str| -> std::result::Result<u32, String> {
                match t.get(key) {
                    Some(toml::Value::Integer(n)) if (1..=10_000).contains(n) => Ok(*n as u32),
                    Some(_) => Err(format!(
                        "`{key}` must be a whole number of frames, 1 to 10000"
                    )),
                    None => Err(format!("`{key}` is missing: {WANTED}")),
                }
            };
            if let Some(extra) = t
                .keys()
                .find(|k| !["orbit", "keyframes", "frames"].contains(&k.as_str()))
            {
                return Err(format!("unknown key `{extra}`: {WANTED}"));
            }
            match (t.contains_key("orbit"), t.get("keyframes")) {
                (true, None) if !t.contains_key("frames") => {
                    Ok(CameraPath::Orbit(frames("orbit")?))
                }
                (false, Some(toml::Value::Array(keys))) => {
                    let n = frames("frames")?;
                    let keys = keys
                        .iter()
                        .enumerate()
                        .map(|(i, k)| keyframe(k).map_err(|e| format!("keyframes[{i}]: {e}")))
                        .collect::<std::result::Result<Vec<_>, _>>()?;
                    if keys.len() < 2 && n > 1 {
                        return Err("a path of several frames needs at least two keyframes".into());
                    }
                    if keys.len() > 1 && n == 1 {
                        // Its one frame would be the first keyframe: the
                        // others would be dropped without a word.
                        return Err(format!(
                            "`frames = 1` shows only the first of its {} keyframes: give `frames` of at least 2 (the path from the first to the last), or one keyframe",
                            keys.len()
                        ));
                    }
                    if keys.is_empty() {
                        return Err("`keyframes` is empty".into());
                    }
                    Ok(CameraPath::Keyframes(keys, n))
                }
                _ => Err(WANTED.into()),
            }
        }
        _ => Err(WANTED.into()),
    }
}

fn keyframe(v: &toml::Value) -> std::result::Result<Keyframe, String> {
    let t = v
        .as_table()
        .ok_or("expected a table { eye = [..], target = [..] }")?;
    if let Some(extra) = t
        .keys()
        .find(|k| !["eye", "target", "fov_y"].contains(&k.as_str()))
    {
        return Err(format!("unknown key `{extra}` (eye, target, fov_y)"));
    }
    let vec3 = |key: &str| -> std::result::Result<Vec3, String> {
        let a = t
            .get(key)
            .and_then(|v| v.as_array())
            .filter(|a| a.len() == 3)
            .ok_or(format!("`{key}` must be an array of 3 numbers"))?;
        let f: Vec<f32> = a
            .iter()
            .map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
            .map(|x| x.map(|x| x as f32).filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .ok_or(format!("`{key}` must be an array of 3 finite numbers"))?;
        Ok(Vec3::new(f[0], f[1], f[2]))
    };
    let (eye, target) = (vec3("eye")?, vec3("target")?);
    if (eye - target).length() < 1e-6 {
        return Err("`eye` and `target` are the same point".into());
    }
    let fov_y = match t.get("fov_y") {
        None => None,
        Some(v) => match v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) {
            Some(f) if f > 0.0 && f < 180.0 => Some(f as f32),
            _ => return Err("`fov_y` must be a number of degrees between 0 and 180".into()),
        },
    };
    Ok(Keyframe { eye, target, fov_y })
}

impl SceneSpec {
    /// Every capture of this scene (index `spec` in its set), in matrix
    /// order: reflect, refract, bounces, size, camera, frame.
    pub fn captures(&self, spec: usize, scene: &Scene) -> Vec<Capture> {
        let stem = self
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut out = Vec::new();
        for &reflect in &self.reflect {
            for &refract in &self.refract {
                for &bounces in &self.bounces {
                    for &size in &self.sizes {
                        for (c, path) in self.cameras.iter().enumerate() {
                            for (suffix, label, camera) in frames(path, c, &scene.camera) {
                                let mut name = stem.clone();
                                if let Some(t) = reflect {
                                    name += &format!("-{t}");
                                }
                                if let Some(t) = refract {
                                    name += &format!("-{t}");
                                }
                                if let Some(b) = bounces {
                                    name += &format!("-b{b}");
                                }
                                if let Some((w, h)) = size {
                                    name += &format!("-{w}x{h}");
                                }
                                out.push(Capture {
                                    name: format!("{name}{suffix}.png"),
                                    spec,
                                    reflect,
                                    refract,
                                    bounces,
                                    size,
                                    camera,
                                    camera_label: label,
                                    camera_path: c,
                                    max_flip: self.max_flip,
                                });
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

/// The frames of camera path `path` (entry `index` of its list): file-name
/// suffix, label and camera.
fn frames(path: &CameraPath, index: usize, base: &Camera) -> Vec<(String, String, Camera)> {
    match path {
        CameraPath::Scene => vec![(String::new(), "scene".into(), *base)],
        CameraPath::Orbit(n) => (0..*n)
            .map(|i| {
                let angle = std::f32::consts::TAU * i as f32 / *n as f32;
                let axis = base.up.normalize_or(Vec3::Y);
                let eye = base.target
                    + glam::Quat::from_axis_angle(axis, angle) * (base.eye - base.target);
                (
                    format!("-orbit{n}-{i:03}"),
                    format!("orbit {}/{n}", i + 1),
                    Camera { eye, ..*base },
                )
            })
            .collect(),
        CameraPath::Keyframes(keys, n) => (0..*n)
            .map(|i| {
                let u = if *n > 1 {
                    i as f32 / (*n - 1) as f32
                } else {
                    0.0
                };
                let span = u * (keys.len() - 1) as f32;
                let k = (span.floor() as usize).min(keys.len().saturating_sub(2));
                let (a, b) = (keys[k], keys[(k + 1).min(keys.len() - 1)]);
                let f = span - k as f32;
                let fov = |key: Keyframe| key.fov_y.unwrap_or(base.fov_y);
                (
                    format!("-path{index}-{i:03}"),
                    format!("keyframes[{index}] {}/{n}", i + 1),
                    Camera {
                        eye: a.eye.lerp(b.eye, f),
                        target: a.target.lerp(b.target, f),
                        fov_y: fov(a) + (fov(b) - fov(a)) * f,
                        ..*base
                    },
                )
            })
            .collect(),
    }
}

/// Whether capture `name` is in shard `k` of `n` (1-based): a stable share
/// by a hash of the name, so that adding a capture moves no other.
pub fn in_shard(name: &str, (k, n): (u32, u32)) -> bool {
    // FNV-1a: stable across runs, platforms and Rust versions.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h % u64::from(n) == u64::from(k - 1)
}
