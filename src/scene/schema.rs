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
    pub background: [f32; 3],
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
    pub eye: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "up")]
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
    pub position: Option<[f32; 3]>,
    pub direction: Option<[f32; 3]>,
    #[serde(default = "one3")]
    pub color: [f32; 3],
    #[serde(default = "one")]
    pub intensity: f32,
}

/// `[materials.NAME]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialSection {
    pub diffuse: [f32; 3],
    pub specular: [f32; 3],
    pub shininess: f32,
    pub emissive: [f32; 3],
    pub texture: Option<String>,
    pub reflectance: [f32; 3],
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
    #[serde(default)]
    pub translate: [f32; 3],
    #[serde(default)]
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
