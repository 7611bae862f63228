//! Scenes: the TOML format of `docs/scene-format.md` loaded into a validated
//! [`Scene`] that both the rasterizer and the reference ray tracer read.

pub mod camera;
pub mod files;
pub mod mesh;
mod obj;
mod objects;
pub mod primitives;
mod schema;
mod sheets;
pub mod technique;
pub mod texture;
mod validate;
pub use validate::deserialize_toml;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

pub use camera::Camera;
pub use files::Files;
pub use mesh::Mesh;
pub use technique::{Reflect, ReflectTechnique, Refract, RefractTechnique};
pub use texture::Texture;
pub use validate::MAX_BOUNCES;

use crate::error::{Error, Result};

/// Largest image side `[render]` or `--size` may ask for.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Distinct textures one scene may use: 16 is the smallest sampler count
/// every Vulkan device supports (`MAX_TEXTURES` in scene_data.glsl). The
/// reference tracer has no such limit but refuses the same scenes, so that
/// both renderers take exactly the same files.
pub const MAX_TEXTURES: usize = 16;

/// `[render]`: output size and global shading terms.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Linear colour of pixels that see nothing.
    pub background: Vec3,
    /// Ambient term, multiplied by each surface's diffuse colour.
    pub ambient: Vec3,
    /// Most mirror reflections along one eye path.
    pub bounces: u32,
    /// Longest triangle edge, in scene units, of the geometry that passes
    /// moving vertices non-linearly draw (exact planar refraction); `None`:
    /// 1/64 of the scene's bounding-box diagonal.
    pub max_edge: Option<f32>,
}

/// Where a light is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// A point light at this position.
    Point(Vec3),
    /// A directional light travelling along this unit direction.
    Directional(Vec3),
}

/// A light: position or direction, and its radiance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Point or directional.
    pub kind: LightKind,
    /// Linear colour.
    pub color: Vec3,
    /// Multiplies `color`.
    pub intensity: f32,
}

/// A resolved material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name for messages (`red`, or `gem.obj:Gold` for MTL materials).
    pub name: String,
    /// Diffuse colour.
    pub diffuse: Vec3,
    /// Specular colour.
    pub specular: Vec3,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Emitted colour.
    pub emissive: Vec3,
    /// Index into [`Scene::textures`] that multiplies `diffuse`.
    pub texture: Option<usize>,
    /// Mirror strength, used on reflectors.
    pub reflectance: Vec3,
    /// Transmission strength, used on refractors.
    pub transmittance: Vec3,
    /// Index of refraction, used on refractors.
    pub ior: f32,
    /// Weight reflection and transmission by exact dielectric Fresnel.
    pub fresnel: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: "default".into(),
            diffuse: Vec3::splat(0.8),
            specular: Vec3::ZERO,
            shininess: 32.0,
            emissive: Vec3::ZERO,
            texture: None,
            reflectance: Vec3::ZERO,
            transmittance: Vec3::ZERO,
            ior: 1.5,
            fresnel: false,
        }
    }
}

/// One object: world-space geometry and how it is shaded.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Name for messages.
    pub name: String,
    /// Geometry, already in world space.
    pub mesh: Mesh,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Present: the object is a reflector.
    pub reflect: Option<Reflect>,
    /// Present: the object is a refractor.
    pub refract: Option<Refract>,
    /// Its triangles in runs, in order: the sheets of a curved reflector
    /// (parts of one curvature sign, which the loader makes contiguous), one
    /// run of every triangle for any other object.
    pub sheets: Vec<std::ops::Range<usize>>,
}

/// Reads the text file `path` (a `what`: scene, capture set), or says why
/// not, naming the file.
pub fn read_text_file(path: &Path, what: &str) -> Result<String> {
    let bytes = crate::output::read_limited(path, crate::output::MAX_SCENE_BYTES)
        .map_err(|e| Error::input(path, "file", format!("cannot read the {what}: {e}")))?;
    String::from_utf8(bytes).map_err(|_| {
        Error::input(
            path,
            "file",
            format!("cannot read the {what}: it is not UTF-8 text"),
        )
    })
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file it came from (for messages).
    pub source: PathBuf,
    /// SHA-256 (hex) of the scene text and every file it read: equal
    /// digests, equal inputs (overrides such as `set_size` not included).
    pub digest: String,
    /// `[render]`.
    pub render: RenderSettings,
    /// `[camera]`.
    pub camera: Camera,
    /// `[[light]]`s.
    pub lights: Vec<Light>,
    /// All materials objects use.
    pub materials: Vec<Material>,
    /// All textures materials use.
    pub textures: Vec<Texture>,
    /// `[[object]]`s (an OBJ with several MTL materials becomes several objects).
    pub objects: Vec<Object>,
}

impl Scene {
    /// Loads a scene file; relative paths inside it are resolved next to it.
    pub fn load(path: &Path) -> Result<Scene> {
        let text = read_text_file(path, "scene")?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Scene::from_toml(&text, path, Files::disk(dir))
    }

    /// The built-in showcase scene (compiled into the binary).
    pub fn showcase() -> Result<Scene> {
        Scene::from_toml(
            files::SHOWCASE_TOML,
            Path::new(files::SHOWCASE_NAME),
            Files::embedded(),
        )
    }

    /// Parses and validates scene text. `source` names it in messages; `files`
    /// resolves the meshes and textures it refers to.
    pub fn from_toml(text: &str, source: &Path, files: Files) -> Result<Scene> {
        validate::build(text, source, &files)
    }

    /// Overrides the output size (as `--size WxH` does).
    pub fn set_size(&mut self, width: u32, height: u32) -> Result<()> {
        if !(1..=MAX_IMAGE_SIDE).contains(&width) || !(1..=MAX_IMAGE_SIDE).contains(&height) {
            return Err(Error::Usage(format!(
                "--size {width}x{height}: width and height must be between 1 and {MAX_IMAGE_SIDE}"
            )));
        }
        self.render.width = width;
        self.render.height = height;
        Ok(())
    }

    /// Overrides the most mirror reflections per path (as `--bounces N` does),
    /// under the same rule as `[render] bounces` ([`check_bounces`]).
    pub fn set_bounces(&mut self, bounces: u32) -> Result<()> {
        check_bounces(bounces, planar_mirror_count(&self.objects))
            .map_err(|m| Error::Usage(format!("--bounces {m}")))?;
        self.render.bounces = bounces;
        Ok(())
    }

    /// Draws every reflector `technique` fits with it (as `--reflect`
    /// does): a planar technique applies to the planar reflectors, a curved
    /// one to the curved reflectors.
    pub fn set_reflect_technique(&mut self, technique: ReflectTechnique) {
        for reflect in self.objects.iter_mut().filter_map(|o| o.reflect.as_mut()) {
            if reflect.plane.is_some() == technique.is_planar() {
                reflect.technique = technique;
            }
        }
    }

    /// The box around every object.
    pub fn bounds(&self) -> (glam::Vec3, glam::Vec3) {
        self.objects.iter().map(|o| o.mesh.bounds()).fold(
            (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
            |(lo, hi), (a, b)| (lo.min(a), hi.max(b)),
        )
    }

    /// Draws every planar refractor with `technique` (as `--refract` does).
    pub fn set_planar_refraction(&mut self, technique: RefractTechnique) {
        for refract in self.objects.iter_mut().filter_map(|o| o.refract.as_mut()) {
            if refract.plane.is_some() {
                refract.technique = technique;
            }
        }
    }

    /// Draws every refractor `technique` fits with it: a planar technique
    /// applies to the planar refractors, a cube-map one to the closed ones.
    pub fn set_refract_technique(&mut self, technique: RefractTechnique) {
        for refract in self.objects.iter_mut().filter_map(|o| o.refract.as_mut()) {
            if refract.plane.is_some() == technique.is_planar() {
                refract.technique = technique;
            }
        }
    }

    /// Why `technique` would change nothing here (no reflector of its kind,
    /// planar or curved), if it would: what `--reflect` and a capture set's
    /// `reflect` refuse.
    pub fn reflect_fits(&self, technique: ReflectTechnique) -> std::result::Result<(), String> {
        let mut reflects = self.objects.iter().filter_map(|o| o.reflect.as_ref());
        if reflects.any(|r| r.plane.is_some() == technique.is_planar()) {
            return Ok(());
        }
        let kind = if technique.is_planar() {
            "planar mirror"
        } else {
            "curved reflector"
        };
        Err(format!(
            "{} has no {kind} for it to apply to",
            self.source.display()
        ))
    }

    /// Why a planar-refraction technique would change nothing here (no
    /// planar refractor), if it would.
    pub fn planar_refraction_fits(&self) -> std::result::Result<(), String> {
        let mut refracts = self.objects.iter().filter_map(|o| o.refract.as_ref());
        if refracts.any(|r| r.plane.is_some()) {
            return Ok(());
        }
        Err(format!(
            "{} has no planar refractor for it to apply to",
            self.source.display()
        ))
    }

    /// Objects with a `[reflect]` or `[refract]` section.
    pub fn optical_objects(&self) -> impl Iterator<Item = &Object> {
        self.objects
            .iter()
            .filter(|o| o.reflect.is_some() || o.refract.is_some())
    }
}

/// The one rule on `bounces`: with two or more planar mirrors, interreflection
/// counts reflections in the stencil value's 6 level bits. (One mirror never
/// sees itself, so alone it allows any number.) Checked when a scene loads and
/// again when a renderer is given another count.
pub fn check_bounces(bounces: u32, planar_mirrors: usize) -> std::result::Result<(), String> {
    if planar_mirrors >= 2 && bounces > MAX_BOUNCES {
        return Err(format!(
            "{bounces}: with {planar_mirrors} planar mirrors, interreflection counts reflections in the \
             stencil value's 6 level bits, so at most {MAX_BOUNCES} are possible"
        ));
    }
    Ok(())
}

/// The planar mirrors [`check_bounces`] counts: reflectors with a plane,
/// whatever their technique, so loading and `--bounces` agree on one count.
fn planar_mirror_count(objects: &[Object]) -> usize {
    objects
        .iter()
        .filter(|o| o.reflect.is_some_and(|r| r.plane.is_some()))
        .count()
}

/// Interleaved vertex as uploaded to the GPU.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    /// World-space position.
    pub position: [f32; 3],
    /// World-space unit normal.
    pub normal: [f32; 3],
    /// Texture coordinate.
    pub uv: [f32; 2],
}

impl Mesh {
    /// The interleaved vertices of this mesh.
    pub fn vertices(&self) -> Vec<Vertex> {
        self.positions
            .iter()
            .zip(&self.normals)
            .zip(&self.uvs)
            .map(|((p, n), uv): ((&Vec3, &Vec3), &Vec2)| Vertex {
                position: p.to_array(),
                normal: n.to_array(),
                uv: uv.to_array(),
            })
            .collect()
    }
}
