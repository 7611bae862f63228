//! The scene file as written: serde structs that mirror docs/scene-format.md one to
//! one. Unknown keys are errors (`deny_unknown_fields`); defaults are the
//! contract's. `scene/mod.rs` turns this into a validated [`crate::Scene`].

use std::collections::BTreeMap;

use serde::Deserialize;

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default)]
    pub render: RenderSection,
    pub camera: CameraSection,
    #[serde(default, rename = "light")]
    pub lights: Vec<LightSection>,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialSection>,
    #[serde(default, rename = "object")]
    pub objects: Vec<ObjectSection>,
}

/// `[render]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSection {
    pub width: u32,
    pub height: u32,
    #[serde(deserialize_with = "three")]
    pub background: [f32; 3],
    #[serde(deserialize_with = "three")]
    pub ambient: [f32; 3],
    pub bounces: u32,
    pub max_edge: Option<f32>,
}

impl Default for RenderSection {
    fn default() -> Self {
        RenderSection {
            width: 960,
            height: 540,
            background: [0.02, 0.02, 0.03],
            ambient: [0.05; 3],
            bounces: 1,
            max_edge: None,
        }
    }
}

/// `[camera]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    #[serde(deserialize_with = "three")]
    pub eye: [f32; 3],
    #[serde(deserialize_with = "three")]
    pub target: [f32; 3],
    #[serde(default = "up", deserialize_with = "three")]
    pub up: [f32; 3],
    #[serde(default = "fov_y")]
    pub fov_y: f32,
    #[serde(default = "near")]
    pub near: f32,
    #[serde(default = "far")]
    pub far: f32,
}

fn up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn fov_y() -> f32 {
    45.0
}
fn near() -> f32 {
    0.05
}
fn far() -> f32 {
    200.0
}
fn one3() -> [f32; 3] {
    [1.0; 3]
}
fn one() -> f32 {
    1.0
}

/// `type = "point" | "directional"`
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LightType {
    Point,
    Directional,
}

/// `[[light]]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSection {
    #[serde(rename = "type")]
    pub kind: LightType,
    #[serde(deserialize_with = "three_opt", default)]
    pub position: Option<[f32; 3]>,
    #[serde(deserialize_with = "three_opt", default)]
    pub direction: Option<[f32; 3]>,
    #[serde(default = "one3", deserialize_with = "three")]
    pub color: [f32; 3],
    #[serde(default = "one")]
    pub intensity: f32,
}

/// `[materials.NAME]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialSection {
    #[serde(deserialize_with = "three")]
    pub diffuse: [f32; 3],
    #[serde(deserialize_with = "three")]
    pub specular: [f32; 3],
    pub shininess: f32,
    #[serde(deserialize_with = "three")]
    pub emissive: [f32; 3],
    pub texture: Option<String>,
    #[serde(deserialize_with = "three")]
    pub reflectance: [f32; 3],
    #[serde(deserialize_with = "three")]
    pub transmittance: [f32; 3],
    pub ior: f32,
    pub fresnel: bool,
}

impl Default for MaterialSection {
    fn default() -> Self {
        MaterialSection {
            diffuse: [0.8; 3],
            specular: [0.0; 3],
            shininess: 32.0,
            emissive: [0.0; 3],
            texture: None,
            reflectance: [0.0; 3],
            transmittance: [0.0; 3],
            ior: 1.5,
            fresnel: false,
        }
    }
}

/// `primitive = "..."`
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum PrimitiveKind {
    Plane,
    Cube,
    Sphere,
    Cylinder,
    Torus,
}

/// `scale = 2.0` or `scale = [1, 2, 1]`
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

impl Default for Scale {
    fn default() -> Self {
        Scale::Uniform(1.0)
    }
}

impl Scale {
    pub fn to_array(self) -> [f32; 3] {
        match self {
            Scale::Uniform(s) => [s; 3],
            Scale::PerAxis(a) => a,
        }
    }
}

/// `[[object]]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSection {
    pub name: Option<String>,
    pub mesh: Option<String>,
    pub primitive: Option<PrimitiveKind>,
    pub segments: Option<u32>,
    pub material: Option<String>,
    #[serde(default, deserialize_with = "three")]
    pub translate: [f32; 3],
    #[serde(default, deserialize_with = "three")]
    pub rotate: [f32; 3],
    #[serde(default)]
    pub scale: Scale,
    pub reflect: Option<TechniqueSection>,
    pub refract: Option<TechniqueSection>,
}

/// `[object.reflect]` / `[object.refract]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TechniqueSection {
    pub technique: Option<String>,
    pub resolution: Option<u32>,
}

/// Three numbers, exactly: serde's `[f32; 3]` reads the first three of a
/// longer TOML array and drops the rest without a word (`translate = [0, 1,
/// 0, 100]` was taken as `[0, 1, 0]`), while a shorter one is refused.
fn three<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    struct Three;
    impl<'de> serde::de::Visitor<'de> for Three {
        type Value = [f32; 3];
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an array of length 3")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<[f32; 3], A::Error> {
            let mut v = [0.0; 3];
            for (i, x) in v.iter_mut().enumerate() {
                *x = seq
                    .next_element()?
                    .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
            }
            // Count what is left, so the message says how long it was.
            let mut n = 3;
            while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                n += 1;
            }
            if n > 3 {
                return Err(serde::de::Error::invalid_length(n, &self));
            }
            Ok(v)
        }
    }
    d.deserialize_seq(Three)
}

/// [`three`] for a key that may be left out.
fn three_opt<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    three(d).map(Some)
}
