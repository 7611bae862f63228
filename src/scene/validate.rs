//! From scene text to a validated [`Scene`]: parse with key paths, then check
//! every value that could break either renderer. Every error names the file
//! and the key.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::files::Files;
use super::schema::{LightSection, LightType, MaterialSection, SceneFile};
use super::{texture, Camera, Light, LightKind, Material, RenderSettings, Scene, MAX_IMAGE_SIDE};
use crate::error::{Error, Result};

/// The largest coordinate of a position (camera, light, translation): beyond
/// it a 32-bit float's step is over a centimetre, and directions computed
/// from such points lose their precision.
pub const MAX_COORD: f32 = 1e5;
/// The narrowest `camera.fov_y`, in degrees.
pub const MIN_FOV_Y: f32 = 0.01;
/// The largest `camera.far / camera.near`: at 1e5 the 32-bit depth buffer
/// still resolves a few millimetres at ten units with the default far plane.
pub const MAX_DEPTH_RATIO: f32 = 1e5;

/// Most mirror reflections per path between planar mirrors: the portal
/// levels of the stencil value (`render::state::layout`, bits 0–5), which
/// leaves bit 6 for refractor regions and bit 7 for finished regions.
pub const MAX_BOUNCES: u32 = 63;

/// Why `p` is too far out to render, if it is (a coordinate beyond
/// [`MAX_COORD`]).
pub(super) fn beyond_reach(p: Vec3) -> Option<String> {
    (p.abs().max_element() > MAX_COORD).then(|| {
        format!("{p} is beyond ±{MAX_COORD:e}: 32-bit floats there are too coarse to render")
    })
}

pub(super) fn build(text: &str, source: &Path, files: &Files) -> Result<Scene> {
    let file = parse(text, source)?;
    let mut b = Builder {
        source,
        files,
        materials: Vec::new(),
        textures: Vec::new(),
        by_name: HashMap::new(),
        texture_ids: HashMap::new(),
    };
    let render = b.render(&file)?;
    let camera = b.camera(&file)?;
    let lights = file
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| b.light(i, l))
        .collect::<Result<Vec<_>>>()?;
    for (name, m) in &file.materials {
        let key = format!("materials.{name}");
        let material = b.material(&key, name, m, &Files::clone(files), "")?;
        b.by_name.insert(name.clone(), b.materials.len());
        b.materials.push(material);
    }
    let mut objects = Vec::new();
    for (i, o) in file.objects.iter().enumerate() {
        objects.extend(b.object(i, o)?);
    }
    super::check_bounces(render.bounces, super::planar_mirror_count(&objects))
        .map_err(|m| b.err("render.bounces", m))?;
    Ok(Scene {
        digest: files.digest(text),
        source: source.to_path_buf(),
        render,
        camera,
        lights,
        materials: b.materials,
        textures: b.textures,
        objects,
    })
}

/// Deserializes with `serde_path_to_error` so a type error names its key, and
/// adds the line the TOML parser points at.
fn parse(text: &str, source: &Path) -> Result<SceneFile> {
    deserialize_toml(text, source)
}

/// Deserializes TOML `text` (from `source`) into `T`; errors name the file,
/// the key and the line (scene files, capture sets).
pub fn deserialize_toml<T: serde::de::DeserializeOwned>(text: &str, source: &Path) -> Result<T> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let line = inner
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let mut message = inner.message().to_string();
        if message.contains("untagged enum Scale") {
            message = "expected a number or an array of 3 numbers".into();
        }
        // serde names the Rust type it wanted; the user wrote TOML.
        if let Some(at) = message.find("expected struct ") {
            message = format!("{}expected a table", &message[..at]);
        }
        let key = if path == "." || path.is_empty() {
            "scene".to_string()
        } else {
            path
        };
        let message = match line {
            Some(line) => format!("{message} (line {line})"),
            None => message,
        };
        Error::input(source, key, message)
    })
}

pub(super) struct Builder<'a> {
    pub(super) source: &'a Path,
    pub(super) files: &'a Files,
    pub(super) materials: Vec<Material>,
    pub(super) textures: Vec<texture::Texture>,
    /// Scene material name (or `obj:mtl` key) -> index.
    pub(super) by_name: HashMap<String, usize>,
    /// Resolved texture path -> index, so shared textures are decoded once.
    pub(super) texture_ids: HashMap<PathBuf, usize>,
}

impl Builder<'_> {
    pub(super) fn err(&self, key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::input(self.source, key, message)
    }

    pub(super) fn finite(&self, key: &str, v: f32) -> Result<f32> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(
                key,
                format!("{v} is not a finite number (32-bit floats end at ±3.4e38)"),
            ))
        }
    }

    pub(super) fn vec3(&self, key: &str, v: [f32; 3]) -> Result<Vec3> {
        for x in v {
            self.finite(key, x)?;
        }
        Ok(Vec3::from_array(v))
    }

    pub(super) fn color(&self, key: &str, v: [f32; 3]) -> Result<Vec3> {
        let c = self.vec3(key, v)?;
        if c.min_element() < 0.0 {
            return Err(self.err(key, format!("colour {v:?} has a negative component")));
        }
        Ok(c)
    }

    fn render(&self, file: &SceneFile) -> Result<RenderSettings> {
        let r = &file.render;
        for (key, v) in [("render.width", r.width), ("render.height", r.height)] {
            if !(1..=MAX_IMAGE_SIDE).contains(&v) {
                return Err(self.err(key, format!("{v} is out of range 1..={MAX_IMAGE_SIDE}")));
            }
        }
        let max_edge = match r.max_edge {
            Some(e) if !(e.is_finite() && e > 0.0) => {
                return Err(self.err("render.max_edge", format!("{e} must be a positive length")));
            }
            other => other,
        };
        Ok(RenderSettings {
            width: r.width,
            height: r.height,
            background: self.color("render.background", r.background)?,
            ambient: self.color("render.ambient", r.ambient)?,
            bounces: r.bounces,
            max_edge,
        })
    }

    fn camera(&self, file: &SceneFile) -> Result<Camera> {
        let c = &file.camera;
        let eye = self.vec3("camera.eye", c.eye)?;
        let target = self.vec3("camera.target", c.target)?;
        let up = self.vec3("camera.up", c.up)?;
        let fov_y = self.finite("camera.fov_y", c.fov_y)?;
        let near = self.finite("camera.near", c.near)?;
        let far = self.finite("camera.far", c.far)?;
        let camera = Camera {
            eye,
            target,
            up,
            fov_y,
            near,
            far,
        };
        camera
            .check()
            .map_err(|(key, message)| self.err(format!("camera.{key}"), message))?;
        Ok(camera)
    }

    /// Refuses a position with a coordinate beyond [`MAX_COORD`].
    pub(super) fn within_reach(&self, key: &str, p: glam::Vec3) -> Result<()> {
        match beyond_reach(p) {
            Some(why) => Err(self.err(key, why)),
            None => Ok(()),
        }
    }

    fn light(&self, i: usize, l: &LightSection) -> Result<Light> {
        let key = |k: &str| format!("light[{i}].{k}");
        let kind = match l.kind {
            LightType::Point => {
                if l.direction.is_some() {
                    return Err(self.err(
                        key("direction"),
                        "a point light has a position, not a direction",
                    ));
                }
                let p = l
                    .position
                    .ok_or_else(|| self.err(key("position"), "a point light needs a position"))?;
                let p = self.vec3(&key("position"), p)?;
                self.within_reach(&key("position"), p)?;
                LightKind::Point(p)
            }
            LightType::Directional => {
                if l.position.is_some() {
                    return Err(self.err(
                        key("position"),
                        "a directional light has a direction, not a position",
                    ));
                }
                let d = l.direction.ok_or_else(|| {
                    self.err(key("direction"), "a directional light needs a direction")
                })?;
                let d = self.vec3(&key("direction"), d)?;
                if d.length() < 1e-6 {
                    return Err(self.err(key("direction"), "has zero length"));
                }
                LightKind::Directional(d.normalize())
            }
        };
        let intensity = self.finite(&key("intensity"), l.intensity)?;
        if intensity < 0.0 {
            return Err(self.err(key("intensity"), format!("{intensity} is negative")));
        }
        Ok(Light {
            kind,
            color: self.color(&key("color"), l.color)?,
            intensity,
        })
    }

    /// `texture_base` is the directory (relative to `files`) texture paths are
    /// relative to: "" for scene materials, the OBJ's directory for MTL ones.
    pub(super) fn material(
        &mut self,
        key: &str,
        name: &str,
        m: &MaterialSection,
        files: &Files,
        texture_base: &str,
    ) -> Result<Material> {
        let k = |f: &str| format!("{key}.{f}");
        let shininess = self.finite(&k("shininess"), m.shininess)?;
        if shininess < 0.0 {
            return Err(self.err(k("shininess"), format!("{shininess} is negative")));
        }
        let ior = self.finite(&k("ior"), m.ior)?;
        if ior <= 0.0 {
            return Err(self.err(k("ior"), format!("{ior} must be greater than 0")));
        }
        let texture = match &m.texture {
            None => None,
            Some(rel) => Some(self.texture(
                &k("texture"),
                files,
                &Path::new(texture_base).join(rel).to_string_lossy(),
            )?),
        };
        Ok(Material {
            name: name.to_string(),
            diffuse: self.color(&k("diffuse"), m.diffuse)?,
            specular: self.color(&k("specular"), m.specular)?,
            shininess,
            emissive: self.color(&k("emissive"), m.emissive)?,
            texture,
            reflectance: self.color(&k("reflectance"), m.reflectance)?,
            transmittance: self.color(&k("transmittance"), m.transmittance)?,
            ior,
            fresnel: m.fresnel,
        })
    }

    fn texture(&mut self, key: &str, files: &Files, rel: &str) -> Result<usize> {
        let path = files.display(rel);
        if let Some(&i) = self.texture_ids.get(&path) {
            return Ok(i);
        }
        if self.textures.len() == super::MAX_TEXTURES {
            return Err(self.err(
                key,
                format!(
                    "texture {}: a scene may use at most {} distinct textures",
                    path.display(),
                    super::MAX_TEXTURES
                ),
            ));
        }
        let bytes = files
            .read(rel, crate::output::MAX_TEXTURE_BYTES)
            .map_err(|e| self.err(key, format!("cannot read texture {}: {e}", path.display())))?;
        let tex = texture::decode(path.clone(), &bytes)
            .map_err(|e| self.err(key, format!("texture {}: {e}", path.display())))?;
        self.textures.push(tex);
        self.texture_ids.insert(path, self.textures.len() - 1);
        Ok(self.textures.len() - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{primitives, ReflectTechnique, RefractTechnique};
    use glam::Mat4;

    fn scene(body: &str) -> Result<Scene> {
        let text = format!("[camera]\neye = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n{body}");
        build(&text, Path::new("t.toml"), &Files::disk("."))
    }

    #[test]
    fn defaults_are_the_contracts() {
        let s = scene("").unwrap();
        assert_eq!(
            (s.render.width, s.render.height, s.render.bounces),
            (960, 540, 1)
        );
        assert_eq!(s.render.background, Vec3::new(0.02, 0.02, 0.03));
        assert_eq!(
            (s.camera.up, s.camera.fov_y, s.camera.near, s.camera.far),
            (Vec3::Y, 45.0, 0.05, 200.0)
        );
    }

    #[test]
    fn model_matrix_is_t_rz_ry_rx_s() {
        let s = scene("[[object]]\nprimitive = \"cube\"\ntranslate = [1.0, 2.0, 3.0]\nrotate = [30.0, 40.0, 50.0]\nscale = [1.0, 2.0, 3.0]\n").unwrap();
        let (rx, ry, rz) = (30f32.to_radians(), 40f32.to_radians(), 50f32.to_radians());
        let expected = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0))
            * Mat4::from_rotation_z(rz)
            * Mat4::from_rotation_y(ry)
            * Mat4::from_rotation_x(rx)
            * Mat4::from_scale(Vec3::new(1.0, 2.0, 3.0));
        let cube = primitives::cube();
        for (got, p) in s.objects[0].mesh.positions.iter().zip(&cube.positions) {
            assert!((*got - expected.transform_point3(*p)).length() < 1e-5);
        }
    }

    #[test]
    fn obj_materials_split_objects_and_default_grey_is_shared() {
        let s = scene("[[object]]\nmesh = \"scenes/meshes/gem.obj\"\n[[object]]\nprimitive = \"cube\"\n[[object]]\nprimitive = \"sphere\"\n").unwrap();
        let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "object[0]/crown",
                "object[0]/pavilion",
                "object[1]",
                "object[2]"
            ]
        );
        assert_eq!(
            s.materials[s.objects[0].material].diffuse,
            Vec3::new(0.75, 0.55, 0.15)
        );
        assert_eq!(s.objects[2].material, s.objects[3].material);
        assert_eq!(s.materials[s.objects[2].material], Material::default());
    }

    #[test]
    fn techniques_default_by_shape() {
        let s = scene("[[object]]\nprimitive = \"plane\"\n[object.reflect]\n[[object]]\nprimitive = \"sphere\"\n[object.reflect]\n[[object]]\nprimitive = \"sphere\"\n[object.refract]\n").unwrap();
        assert_eq!(
            s.objects[0].reflect.unwrap().technique,
            ReflectTechnique::Stencil
        );
        assert_eq!(
            s.objects[1].reflect.unwrap().technique,
            ReflectTechnique::Explosion
        );
        assert_eq!(
            s.objects[2].refract.unwrap().technique,
            RefractTechnique::EnvmapPixel
        );
    }

    #[test]
    fn the_bounces_flag_follows_the_loading_rule() {
        let mirror = "[[object]]\nprimitive = \"plane\"\n[object.reflect]\n";
        let mut one = scene(mirror).unwrap();
        one.set_bounces(1000).unwrap();
        assert_eq!(one.render.bounces, 1000, "one mirror never sees itself");
        let mut two = scene(&mirror.repeat(2)).unwrap();
        two.set_bounces(MAX_BOUNCES).unwrap();
        let e = two.set_bounces(MAX_BOUNCES + 1).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.to_string().starts_with(&format!(
                "--bounces {}: with 2 planar mirrors",
                MAX_BOUNCES + 1
            )),
            "{e}"
        );
        assert_eq!(
            two.render.bounces, MAX_BOUNCES,
            "a refused count is not kept"
        );
    }

    #[test]
    fn errors_name_file_and_key() {
        let e = scene("[[object]]\nprimitive = \"cube\"\nmaterial = \"nope\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.toml: object[0].material:"), "{e}");
        let e = scene("[camera.extra]\n").unwrap_err().to_string();
        assert!(e.contains("t.toml") && e.contains("camera"), "{e}");
    }
}
