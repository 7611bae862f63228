//! Objects of a scene file: geometry from primitives or OBJ files, materials
//! from the scene or from MTL files, transforms, and reflect/refract settings.

use std::path::Path;

use glam::{EulerRot, Mat4, Quat};

use super::mesh::Mesh;
use super::schema::{MaterialSection, ObjectSection, PrimitiveKind, TechniqueSection};
use super::validate::Builder;
use super::{
    obj, primitives, Material, Object, Reflect, ReflectTechnique, Refract, RefractTechnique,
    MAX_IMAGE_SIDE,
};
use crate::error::Result;

/// Most tessellation segments a round primitive may ask for.
pub const MAX_SEGMENTS: u32 = 1024;

impl Builder<'_> {
    pub(super) fn object(&mut self, i: usize, o: &ObjectSection) -> Result<Vec<Object>> {
        let key = |k: &str| format!("object[{i}].{k}");
        let name = o.name.clone().unwrap_or_else(|| format!("object[{i}]"));
        let model = self.model_matrix(i, o)?;
        let scene_material = match &o.material {
            Some(m) => Some(*self.by_name.get(m).ok_or_else(|| {
                let mut known: Vec<&str> = self
                    .by_name
                    .keys()
                    .filter(|k| !k.contains(':'))
                    .map(String::as_str)
                    .collect();
                known.sort();
                self.err(
                    key("material"),
                    format!(
                        "no material named `{}` (defined: {})",
                        crate::error::shorten(m),
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    ),
                )
            })?),
            None => None,
        };
        let parts: Vec<(String, Mesh, Option<usize>)> = match (&o.mesh, o.primitive) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    key("primitive"),
                    "give either `mesh` or `primitive`, not both",
                ))
            }
            (None, None) => {
                return Err(self.err(key("mesh"), "an object needs a `mesh` or a `primitive`"))
            }
            (None, Some(kind)) => vec![(
                name.clone(),
                self.primitive(i, kind, o.segments)?,
                scene_material,
            )],
            (Some(rel), None) => {
                if o.segments.is_some() {
                    return Err(self.err(
                        key("segments"),
                        "only applies to sphere, cylinder and torus primitives",
                    ));
                }
                self.obj_parts(i, &name, rel, scene_material)?
            }
        };
        let multiple = parts.len() > 1;
        let mut objects = Vec::new();
        for (part_name, mesh, material) in parts {
            let mesh_key = if o.mesh.is_some() {
                key("mesh")
            } else {
                key("primitive")
            };
            // An OBJ's part is named with its file: tobj names a part
            // without `o` or `g` "unnamed_object".
            let part = match &o.mesh {
                Some(rel) => format!(
                    "{}, object `{part_name}`",
                    self.files.display(rel).display()
                ),
                None => part_name.clone(),
            };
            check_mesh(&mesh).map_err(|m| self.err(&mesh_key, format!("{part}: {m}")))?;
            let mesh = mesh.transformed(model);
            check_mesh(&mesh)
                .map_err(|m| self.err(key("scale"), format!("{part}: after the transform, {m}")))?;
            let material = match material {
                Some(m) => m,
                None => self.default_material(),
            };
            let plane = mesh.plane().map(|(p, n)| (p.to_array(), n.to_array()));
            let reflect = match &o.reflect {
                Some(t) => Some(Reflect {
                    technique: ReflectTechnique::for_object(
                        t.technique.as_deref(),
                        plane.is_some(),
                    )
                    .map_err(|m| self.err(key("reflect.technique"), format!("{name}: {m}")))?,
                    resolution: self.resolution(&key("reflect.resolution"), t)?,
                    plane,
                }),
                None => None,
            };
            let refract = match &o.refract {
                Some(t) => Some(Refract {
                    technique: RefractTechnique::for_object(
                        t.technique.as_deref(),
                        plane.is_some(),
                    )
                    .map_err(|m| self.err(key("refract.technique"), format!("{name}: {m}")))?,
                    resolution: self.resolution(&key("refract.resolution"), t)?,
                    plane,
                }),
                None => None,
            };
            if reflect.is_some() && refract.is_some() {
                return Err(self.err(key("refract"), "an object is a reflector or a refractor, not both (a refractor reflects through its material's `reflectance`)"));
            }
            let name = if multiple {
                format!("{name}/{part_name}")
            } else {
                name.clone()
            };
            let mut mesh = mesh;
            let sheets = if reflect.is_some() && plane.is_none() {
                mesh.sort_into_sheets()
            } else {
                std::iter::once(0..mesh.triangle_count()).collect()
            };
            objects.push(Object {
                name,
                mesh,
                sheets,
                material,
                reflect,
                refract,
            });
        }
        Ok(objects)
    }

    fn resolution(&self, key: &str, t: &TechniqueSection) -> Result<Option<u32>> {
        match t.resolution {
            Some(r) if !(1..=MAX_IMAGE_SIDE).contains(&r) => {
                Err(self.err(key, format!("{r} is out of range 1..={MAX_IMAGE_SIDE}")))
            }
            r => Ok(r),
        }
    }

    fn model_matrix(&self, i: usize, o: &ObjectSection) -> Result<Mat4> {
        let t = self.vec3(&format!("object[{i}].translate"), o.translate)?;
        self.within_reach(&format!("object[{i}].translate"), t)?;
        let r = self.vec3(&format!("object[{i}].rotate"), o.rotate)?;
        let s = self.vec3(&format!("object[{i}].scale"), o.scale.to_array())?;
        if s.abs().min_element() < 1e-8 {
            return Err(self.err(
                format!("object[{i}].scale"),
                format!(
                    "{:?} has a zero component (or one below 1e-8): the object would be flat",
                    s.to_array()
                ),
            ));
        }
        // Beyond this a unit primitive reaches past the coordinates 32-bit
        // floats can render (and its triangles' areas overflow).
        self.within_reach(&format!("object[{i}].scale"), s)?;
        // T · Rz · Ry · Rx · S: rotations apply about X first, then Y, then Z.
        let rot = Quat::from_euler(
            EulerRot::ZYX,
            r.z.to_radians(),
            r.y.to_radians(),
            r.x.to_radians(),
        );
        Ok(Mat4::from_scale_rotation_translation(s, rot, t))
    }

    fn primitive(&self, i: usize, kind: PrimitiveKind, segments: Option<u32>) -> Result<Mesh> {
        let round = matches!(
            kind,
            PrimitiveKind::Sphere | PrimitiveKind::Cylinder | PrimitiveKind::Torus
        );
        if segments.is_some() && !round {
            return Err(self.err(
                format!("object[{i}].segments"),
                "only applies to sphere, cylinder and torus primitives",
            ));
        }
        let segments = segments.unwrap_or(primitives::DEFAULT_SEGMENTS);
        if !(3..=MAX_SEGMENTS).contains(&segments) {
            return Err(self.err(
                format!("object[{i}].segments"),
                format!("{segments} is out of range 3..={MAX_SEGMENTS}"),
            ));
        }
        Ok(match kind {
            PrimitiveKind::Plane => primitives::plane(),
            PrimitiveKind::Cube => primitives::cube(),
            PrimitiveKind::Sphere => primitives::sphere(segments),
            PrimitiveKind::Cylinder => primitives::cylinder(segments),
            PrimitiveKind::Torus => primitives::torus(segments),
        })
    }

    fn obj_parts(
        &mut self,
        i: usize,
        name: &str,
        rel: &str,
        scene_material: Option<usize>,
    ) -> Result<Vec<(String, Mesh, Option<usize>)>> {
        let key = format!("object[{i}].mesh");
        let file = obj::load(self.files, rel).map_err(|m| self.err(&key, m))?;
        let obj_dir = Path::new(rel)
            .parent()
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let (None, Some(m)) = (scene_material, &file.unknown_material) {
            return Err(self.err(
                &key,
                format!("{name}: {m} (fix the name, or give the object a `material`)"),
            ));
        }
        if let (None, Err(m)) = (scene_material, &file.materials) {
            return Err(self.err(
                &key,
                format!("{name}: {m} (give the object a `material` to do without it)"),
            ));
        }
        let mut out = Vec::new();
        for part in file.parts {
            let material = match (scene_material, part.material) {
                (Some(m), _) => Some(m),
                (None, None) => None,
                (None, Some(id)) => {
                    let mtls = file
                        .materials
                        .as_ref()
                        .map_err(|m| self.err(&key, format!("{name}: {m}")))?;
                    let mtl = mtls.get(id).ok_or_else(|| {
                        self.err(
                            &key,
                            format!("{name}: material #{id} is not in its MTL file"),
                        )
                    })?;
                    Some(self.mtl_material(&key, rel, &obj_dir, mtl)?)
                }
            };
            out.push((part.name, part.mesh, material));
        }
        Ok(out)
    }

    /// The scene material for an MTL entry (Kd, Ks, Ns, Ke, map_Kd), made once per file and name.
    fn mtl_material(
        &mut self,
        key: &str,
        rel: &str,
        obj_dir: &str,
        mtl: &tobj::Material,
    ) -> Result<usize> {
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
        let material = self.material(
            &format!("{key} (MTL material `{}` of {rel})", mtl.name),
            &id,
            &section,
            &files,
            obj_dir,
        )?;
        self.materials.push(material);
        self.by_name.insert(id, self.materials.len() - 1);
        Ok(self.materials.len() - 1)
    }

    fn default_material(&mut self) -> usize {
        if let Some(&m) = self.by_name.get(":default") {
            return m;
        }
        self.materials.push(Material::default());
        self.by_name
            .insert(":default".into(), self.materials.len() - 1);
        self.materials.len() - 1
    }
}

/// Rejects what would break a renderer: empty meshes, non-finite data, indices
/// out of range and zero-area triangles.
fn check_mesh(mesh: &Mesh) -> std::result::Result<(), String> {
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
    if let Some(i) = mesh
        .indices
        .iter()
        .find(|&&i| i as usize >= mesh.positions.len())
    {
        return Err(format!(
            "index {i} is out of range ({} vertices)",
            mesh.positions.len()
        ));
    }
    let finite = mesh
        .positions
        .iter()
        .chain(&mesh.normals)
        .all(|v| v.is_finite())
        && mesh.uvs.iter().all(|v| v.is_finite());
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
