//! From scene text to a validated [`Scene`]: parse with key paths, then check
//! every value that could break either renderer. Every error names the file
//! and the key.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{EulerRot, Mat4, Quat, Vec3};

use super::files::Files;
use super::mesh::Mesh;
use super::schema::{LightType, MaterialSection, ObjectSection, PrimitiveKind, SceneFile, TechniqueSection};
use super::{obj, primitives, texture, Camera, Light, LightKind, Material, Object, Reflect, ReflectTechnique, Refract};
use super::{RefractTechnique, RenderSettings, Scene, MAX_IMAGE_SIDE};
use crate::error::{Error, Result};

/// Most tessellation segments a round primitive may ask for.
pub const MAX_SEGMENTS: u32 = 1024;

pub(super) fn build(text: &str, source: &Path, files: &Files) -> Result<Scene> {
    let file = parse(text, source)?;
    let mut b = Builder { source, files, materials: Vec::new(), textures: Vec::new(), by_name: HashMap::new(), texture_ids: HashMap::new() };
    let render = b.render(&file)?;
    let camera = b.camera(&file)?;
    let lights = file.lights.iter().enumerate().map(|(i, l)| b.light(i, l)).collect::<Result<Vec<_>>>()?;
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
    Ok(Scene { source: source.to_path_buf(), render, camera, lights, materials: b.materials, textures: b.textures, objects })
}

/// Deserializes with `serde_path_to_error` so a type error names its key, and
/// adds the line the TOML parser points at.
fn parse(text: &str, source: &Path) -> Result<SceneFile> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let line = inner.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let mut message = inner.message().to_string();
        if message.contains("untagged enum Scale") {
            message = "expected a number or an array of 3 numbers".into();
        }
        // serde names the Rust type it wanted; the user wrote TOML.
        if let Some(at) = message.find("expected struct ") {
            message = format!("{}expected a table", &message[..at]);
        }
        let key = if path == "." || path.is_empty() { "scene".to_string() } else { path };
        let message = match line {
            Some(line) => format!("{message} (line {line})"),
            None => message,
        };
        Error::input(source, key, message)
    })
}

struct Builder<'a> {
    source: &'a Path,
    files: &'a Files,
    materials: Vec<Material>,
    textures: Vec<texture::Texture>,
    /// Scene material name (or `obj:mtl` key) -> index.
    by_name: HashMap<String, usize>,
    /// Resolved texture path -> index, so shared textures are decoded once.
    texture_ids: HashMap<PathBuf, usize>,
}

impl Builder<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::input(self.source, key, message)
    }

    fn finite(&self, key: &str, v: f32) -> Result<f32> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, format!("{v} is not a finite number")))
        }
    }

    fn vec3(&self, key: &str, v: [f32; 3]) -> Result<Vec3> {
        for x in v {
            self.finite(key, x)?;
        }
        Ok(Vec3::from_array(v))
    }

    fn color(&self, key: &str, v: [f32; 3]) -> Result<Vec3> {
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
        Ok(RenderSettings {
            width: r.width,
            height: r.height,
            background: self.color("render.background", r.background)?,
            ambient: self.color("render.ambient", r.ambient)?,
            bounces: r.bounces,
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
        if (target - eye).length() < 1e-6 {
            return Err(self.err("camera.target", "equals camera.eye: the view direction is undefined"));
        }
        if up.length() < 1e-6 {
            return Err(self.err("camera.up", "has zero length"));
        }
        if (target - eye).normalize().cross(up.normalize()).length() < 1e-4 {
            return Err(self.err("camera.up", "is parallel to the view direction (target - eye)"));
        }
        if !(fov_y > 0.0 && fov_y < 180.0) {
            return Err(self.err("camera.fov_y", format!("{fov_y} must be between 0 and 180 degrees (exclusive)")));
        }
        if near <= 0.0 {
            return Err(self.err("camera.near", format!("{near} must be greater than 0")));
        }
        if far <= near {
            return Err(self.err("camera.far", format!("{far} must be greater than camera.near ({near})")));
        }
        Ok(Camera { eye, target, up, fov_y, near, far })
    }

    fn light(&self, i: usize, l: &super::schema::LightSection) -> Result<Light> {
        let key = |k: &str| format!("light[{i}].{k}");
        let kind = match l.kind {
            LightType::Point => {
                if l.direction.is_some() {
                    return Err(self.err(key("direction"), "a point light has a position, not a direction"));
                }
                let p = l.position.ok_or_else(|| self.err(key("position"), "a point light needs a position"))?;
                LightKind::Point(self.vec3(&key("position"), p)?)
            }
            LightType::Directional => {
                if l.position.is_some() {
                    return Err(self.err(key("position"), "a directional light has a direction, not a position"));
                }
                let d = l.direction.ok_or_else(|| self.err(key("direction"), "a directional light needs a direction"))?;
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
        Ok(Light { kind, color: self.color(&key("color"), l.color)?, intensity })
    }

    /// `texture_base` is the directory (relative to `files`) texture paths are
    /// relative to: "" for scene materials, the OBJ's directory for MTL ones.
    fn material(&mut self, key: &str, name: &str, m: &MaterialSection, files: &Files, texture_base: &str) -> Result<Material> {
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
            Some(rel) => Some(self.texture(&k("texture"), files, &Path::new(texture_base).join(rel).to_string_lossy())?),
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
        let bytes = files.read(rel).map_err(|e| self.err(key, format!("cannot read texture {}: {e}", path.display())))?;
        let tex = texture::decode(path.clone(), &bytes).map_err(|e| self.err(key, format!("texture {}: {e}", path.display())))?;
        self.textures.push(tex);
        self.texture_ids.insert(path, self.textures.len() - 1);
        Ok(self.textures.len() - 1)
    }

    fn object(&mut self, i: usize, o: &ObjectSection) -> Result<Vec<Object>> {
        let key = |k: &str| format!("object[{i}].{k}");
        let name = o.name.clone().unwrap_or_else(|| format!("object[{i}]"));
        let model = self.model_matrix(i, o)?;
        let scene_material = match &o.material {
            Some(m) => Some(*self.by_name.get(m).ok_or_else(|| {
                let mut known: Vec<&str> = self.by_name.keys().filter(|k| !k.contains(':')).map(String::as_str).collect();
                known.sort();
                self.err(key("material"), format!("no material named `{m}` (defined: {})", if known.is_empty() { "none".to_string() } else { known.join(", ") }))
            })?),
            None => None,
        };
        let parts: Vec<(String, Mesh, Option<usize>)> = match (&o.mesh, o.primitive) {
            (Some(_), Some(_)) => return Err(self.err(key("primitive"), "give either `mesh` or `primitive`, not both")),
            (None, None) => return Err(self.err(key("mesh"), "an object needs a `mesh` or a `primitive`")),
            (None, Some(kind)) => vec![(name.clone(), self.primitive(i, kind, o.segments)?, scene_material)],
            (Some(rel), None) => {
                if o.segments.is_some() {
                    return Err(self.err(key("segments"), "only applies to sphere, cylinder and torus primitives"));
                }
                self.obj_parts(i, &name, rel, scene_material)?
            }
        };
        let multiple = parts.len() > 1;
        let mut objects = Vec::new();
        for (part_name, mesh, material) in parts {
            let mesh_key = if o.mesh.is_some() { key("mesh") } else { key("primitive") };
            check_mesh(&mesh).map_err(|m| self.err(&mesh_key, format!("{part_name}: {m}")))?;
            let mesh = mesh.transformed(model);
            check_mesh(&mesh).map_err(|m| self.err(key("scale"), format!("{part_name}: after the transform, {m}")))?;
            let material = match material {
                Some(m) => m,
                None => self.default_material(),
            };
            let plane = mesh.plane().map(|(p, n)| (p.to_array(), n.to_array()));
            let reflect = match &o.reflect {
                Some(t) => Some(Reflect {
                    technique: ReflectTechnique::for_object(t.technique.as_deref(), plane.is_some()).map_err(|m| self.err(key("reflect.technique"), format!("{name}: {m}")))?,
                    resolution: self.resolution(&key("reflect.resolution"), t)?,
                    plane,
                }),
                None => None,
            };
            let refract = match &o.refract {
                Some(t) => Some(Refract {
                    technique: RefractTechnique::for_object(t.technique.as_deref(), plane.is_some()).map_err(|m| self.err(key("refract.technique"), format!("{name}: {m}")))?,
                    resolution: self.resolution(&key("refract.resolution"), t)?,
                    plane,
                }),
                None => None,
            };
            if reflect.is_some() && refract.is_some() {
                return Err(self.err(key("refract"), "an object is a reflector or a refractor, not both (a refractor reflects through its material's `reflectance`)"));
            }
            let name = if multiple { format!("{name}/{part_name}") } else { name.clone() };
            objects.push(Object { name, mesh, material, reflect, refract });
        }
        Ok(objects)
    }

    fn resolution(&self, key: &str, t: &TechniqueSection) -> Result<Option<u32>> {
        match t.resolution {
            Some(r) if !(1..=MAX_IMAGE_SIDE).contains(&r) => Err(self.err(key, format!("{r} is out of range 1..={MAX_IMAGE_SIDE}"))),
            r => Ok(r),
        }
    }

    fn model_matrix(&self, i: usize, o: &ObjectSection) -> Result<Mat4> {
        let t = self.vec3(&format!("object[{i}].translate"), o.translate)?;
        let r = self.vec3(&format!("object[{i}].rotate"), o.rotate)?;
        let s = self.vec3(&format!("object[{i}].scale"), o.scale.to_array())?;
        if s.abs().min_element() < 1e-8 {
            return Err(self.err(format!("object[{i}].scale"), format!("{:?} has a zero component: the object would be flat", s.to_array())));
        }
        // T · Rz · Ry · Rx · S: rotations apply about X first, then Y, then Z.
        let rot = Quat::from_euler(EulerRot::ZYX, r.z.to_radians(), r.y.to_radians(), r.x.to_radians());
        Ok(Mat4::from_scale_rotation_translation(s, rot, t))
    }

    fn primitive(&self, i: usize, kind: PrimitiveKind, segments: Option<u32>) -> Result<Mesh> {
        let round = matches!(kind, PrimitiveKind::Sphere | PrimitiveKind::Cylinder | PrimitiveKind::Torus);
        if segments.is_some() && !round {
            return Err(self.err(format!("object[{i}].segments"), "only applies to sphere, cylinder and torus primitives"));
        }
        let segments = segments.unwrap_or(primitives::DEFAULT_SEGMENTS);
        if !(3..=MAX_SEGMENTS).contains(&segments) {
            return Err(self.err(format!("object[{i}].segments"), format!("{segments} is out of range 3..={MAX_SEGMENTS}")));
        }
        Ok(match kind {
            PrimitiveKind::Plane => primitives::plane(),
            PrimitiveKind::Cube => primitives::cube(),
            PrimitiveKind::Sphere => primitives::sphere(segments),
            PrimitiveKind::Cylinder => primitives::cylinder(segments),
            PrimitiveKind::Torus => primitives::torus(segments),
        })
    }

    fn obj_parts(&mut self, i: usize, name: &str, rel: &str, scene_material: Option<usize>) -> Result<Vec<(String, Mesh, Option<usize>)>> {
        let key = format!("object[{i}].mesh");
        let file = obj::load(self.files, rel).map_err(|m| self.err(&key, m))?;
        let obj_dir = Path::new(rel).parent().map(|p| p.to_string_lossy().into_owned()).unwrap_or_default();
        let mut out = Vec::new();
        for part in file.parts {
            let material = match (scene_material, part.material) {
                (Some(m), _) => Some(m),
                (None, None) => None,
                (None, Some(id)) => {
                    let mtls = file.materials.as_ref().map_err(|m| self.err(&key, format!("{name}: {m}")))?;
                    let mtl = mtls.get(id).ok_or_else(|| self.err(&key, format!("{name}: material #{id} is not in its MTL file")))?;
                    Some(self.mtl_material(&key, rel, &obj_dir, mtl)?)
                }
            };
            out.push((part.name, part.mesh, material));
        }
        Ok(out)
    }

    /// The scene material for an MTL entry (Kd, Ks, Ns, Ke, map_Kd), made once per file and name.
    fn mtl_material(&mut self, key: &str, rel: &str, obj_dir: &str, mtl: &tobj::Material) -> Result<usize> {
        let id = format!("{rel}:{}", mtl.name);
        if let Some(&m) = self.by_name.get(&id) {
            return Ok(m);
        }
        let d = MaterialSection::default();
        let section = MaterialSection {
            diffuse: mtl.diffuse.unwrap_or(d.diffuse),
            specular: mtl.specular.unwrap_or(d.specular),
            shininess: mtl.shininess.unwrap_or(d.shininess),
            emissive: mtl.emissive.unwrap_or(d.emissive),
            texture: mtl.diffuse_texture.clone(),
            ..d
        };
        let files = self.files.clone();
        let material = self.material(&format!("{key} (MTL material `{}`)", mtl.name), &id, &section, &files, obj_dir)?;
        self.materials.push(material);
        self.by_name.insert(id, self.materials.len() - 1);
        Ok(self.materials.len() - 1)
    }

    fn default_material(&mut self) -> usize {
        if let Some(&m) = self.by_name.get(":default") {
            return m;
        }
        self.materials.push(Material::default());
        self.by_name.insert(":default".into(), self.materials.len() - 1);
        self.materials.len() - 1
    }
}

/// Rejects what would break a renderer: empty meshes, non-finite data, indices
/// out of range and zero-area triangles.
pub fn check_mesh(mesh: &Mesh) -> std::result::Result<(), String> {
    if mesh.indices.is_empty() || mesh.positions.is_empty() {
        return Err("the mesh is empty".into());
    }
    if mesh.normals.len() != mesh.positions.len() || mesh.uvs.len() != mesh.positions.len() {
        return Err(format!(
            "{} positions but {} normals and {} uvs",
            mesh.positions.len(),
            mesh.normals.len(),
            mesh.uvs.len()
        ));
    }
    if mesh.indices.len() % 3 != 0 {
        return Err("the index count is not a multiple of 3".into());
    }
    if let Some(i) = mesh.indices.iter().find(|&&i| i as usize >= mesh.positions.len()) {
        return Err(format!("index {i} is out of range ({} vertices)", mesh.positions.len()));
    }
    let finite = mesh.positions.iter().chain(&mesh.normals).all(|v| v.is_finite()) && mesh.uvs.iter().all(|v| v.is_finite());
    if !finite {
        return Err("it has non-finite vertex data".into());
    }
    let (lo, hi) = mesh.bounds();
    let size = (hi - lo).length();
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.triangle(t);
        if (b - a).cross(c - a).length() <= 1e-12 * size * size {
            return Err(format!("triangle {t} has zero area"));
        }
    }
    if mesh.normals.iter().any(|n| n.length_squared() < 0.5) {
        return Err("a vertex normal has zero length".into());
    }
    Ok(())
}
