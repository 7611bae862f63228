//! The technique names of docs/scene-format.md and which objects they fit.

use std::fmt;

/// `reflect.technique`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReflectTechnique {
    /// Planar: stencil-clipped virtual scene.
    Stencil,
    /// Planar: the stencil-erase algorithm.
    StencilErase,
    /// Planar: render to texture, projective texture coordinates.
    Texture,
    /// Curved: cube-map reflection.
    Envmap,
    /// Curved: per-facet planar mirrors.
    Facets,
    /// Curved: interpolated normals.
    Interpolated,
    /// Curved: explosion maps.
    Explosion,
}

/// `refract.technique`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RefractTechnique {
    /// Planar: the virtual-eye approximation.
    VirtualEye,
    /// Planar: exact per-vertex refraction.
    Exact,
    /// Closed mesh: cube map, refraction per vertex.
    EnvmapVertex,
    /// Closed mesh: cube map, refraction per pixel.
    EnvmapPixel,
}

const REFLECT_NAMES: &[(&str, ReflectTechnique, bool)] = &[
    ("stencil", ReflectTechnique::Stencil, true),
    ("stencil-erase", ReflectTechnique::StencilErase, true),
    ("texture", ReflectTechnique::Texture, true),
    ("envmap", ReflectTechnique::Envmap, false),
    ("facets", ReflectTechnique::Facets, false),
    ("interpolated", ReflectTechnique::Interpolated, false),
    ("explosion", ReflectTechnique::Explosion, false),
];

const REFRACT_NAMES: &[(&str, RefractTechnique, bool)] = &[
    ("virtual-eye", RefractTechnique::VirtualEye, true),
    ("exact", RefractTechnique::Exact, true),
    ("envmap-vertex", RefractTechnique::EnvmapVertex, false),
    ("envmap-pixel", RefractTechnique::EnvmapPixel, false),
];

fn lookup<T: Copy>(table: &[(&str, T, bool)], name: &str) -> Result<(T, bool), String> {
    table
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|&(_, t, planar)| (t, planar))
        .ok_or_else(|| {
            let names: Vec<&str> = table.iter().map(|(n, _, _)| *n).collect();
            format!(
                "unknown technique `{name}`; expected one of: {}",
                names.join(", ")
            )
        })
}

fn fit_error(kind: &str, name: &str, planar: bool, table: &[(&str, impl Copy, bool)]) -> String {
    let shape = if planar { "planar" } else { "curved" };
    let fitting: Vec<&str> = table
        .iter()
        .filter(|e| e.2 == planar)
        .map(|e| e.0)
        .collect();
    format!("{kind} technique `{name}` does not fit this {shape} object; for a {shape} object use one of: {}", fitting.join(", "))
}

impl ReflectTechnique {
    /// Parses `name` for an object that is `planar` (or not), or says why not.
    pub(super) fn for_object(name: Option<&str>, planar: bool) -> Result<ReflectTechnique, String> {
        let Some(name) = name else {
            return Ok(if planar {
                ReflectTechnique::Stencil
            } else {
                ReflectTechnique::Explosion
            });
        };
        let (technique, wants_planar) = lookup(REFLECT_NAMES, name)?;
        if wants_planar != planar {
            return Err(fit_error("reflect", name, planar, REFLECT_NAMES));
        }
        Ok(technique)
    }

    /// Every reflect technique, in the scene format's order.
    pub fn all() -> impl Iterator<Item = ReflectTechnique> {
        REFLECT_NAMES.iter().map(|e| e.1)
    }

    /// Parses a name without an object (for `--reflect`).
    pub fn parse(name: &str) -> Result<ReflectTechnique, String> {
        lookup(REFLECT_NAMES, name).map(|(t, _)| t)
    }

    /// Whether this technique is for planar reflectors.
    pub fn is_planar(self) -> bool {
        REFLECT_NAMES.iter().any(|e| e.1 == self && e.2)
    }
}

impl RefractTechnique {
    /// Every refract technique, in the scene format's order.
    pub fn all() -> impl Iterator<Item = RefractTechnique> {
        REFRACT_NAMES.iter().map(|e| e.1)
    }

    /// Parses a name without an object (for `--refract`).
    pub fn parse(name: &str) -> Result<RefractTechnique, String> {
        lookup(REFRACT_NAMES, name).map(|(t, _)| t)
    }

    /// Whether this technique is for planar refractors.
    pub fn is_planar(self) -> bool {
        REFRACT_NAMES.iter().any(|e| e.1 == self && e.2)
    }

    /// Parses `name` for an object that is `planar` (or not), or says why not.
    pub(super) fn for_object(name: Option<&str>, planar: bool) -> Result<RefractTechnique, String> {
        let Some(name) = name else {
            return Ok(if planar {
                RefractTechnique::VirtualEye
            } else {
                RefractTechnique::EnvmapPixel
            });
        };
        let (technique, wants_planar) = lookup(REFRACT_NAMES, name)?;
        if wants_planar != planar {
            return Err(fit_error("refract", name, planar, REFRACT_NAMES));
        }
        Ok(technique)
    }
}

impl fmt::Display for ReflectTechnique {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = REFLECT_NAMES
            .iter()
            .find(|e| e.1 == *self)
            .map_or("?", |e| e.0);
        f.write_str(name)
    }
}

impl fmt::Display for RefractTechnique {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = REFRACT_NAMES
            .iter()
            .find(|e| e.1 == *self)
            .map_or("?", |e| e.0);
        f.write_str(name)
    }
}

/// `[object.reflect]`, resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reflect {
    /// The technique.
    pub technique: ReflectTechnique,
    /// Texture / cube / explosion map size, where one is used.
    pub resolution: Option<u32>,
    /// The mirror plane `(point, unit normal)` when the reflector is planar.
    pub plane: Option<([f32; 3], [f32; 3])>,
}

/// `[object.refract]`, resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refract {
    /// The technique.
    pub technique: RefractTechnique,
    /// Map size, where one is used.
    pub resolution: Option<u32>,
    /// The interface plane `(point, unit normal)` when the refractor is planar.
    pub plane: Option<([f32; 3], [f32; 3])>,
}
