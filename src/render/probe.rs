//! Probes: objects drawn through an environment cube map rendered live from
//! their centre every frame — closed refractors (`envmap-vertex`,
//! `envmap-pixel`) and curved reflectors drawn with `envmap`. Unlike portals
//! they show no virtual view of their own; the cube map's six faces are
//! extra roots of the path tree, so mirrors seen in a cube map recurse.

use glam::Vec3;

use super::portal::{Kind, Portal, PortalTransform};
use crate::scene::{ReflectTechnique, RefractTechnique, Scene};

/// `refract.resolution` / `reflect.resolution` when the scene gives none.
pub const DEFAULT_CUBE_SIZE: u32 = 256;

/// An object drawn through its cube map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// Its index in `Scene::objects`; it is drawn as every piece of that
    /// object (a curved reflector's sheets are pieces of their own).
    pub object: usize,
    /// The technique that draws it.
    pub technique: Kind,
    /// Where the cube map is taken from: the centre of its bounds.
    pub centre: Vec3,
    /// Half its bounds' diagonal.
    pub radius: f32,
    /// Cube face size in texels.
    pub resolution: u32,
    /// Its material's index of refraction (refractors).
    pub ior: f32,
}

impl Probe {
    /// Whether `point` may be inside the object: within its bounding sphere
    /// (conservative; grown by a thousandth for rounding).
    pub fn may_hold(&self, point: Vec3) -> bool {
        point.distance(self.centre) <= self.radius * 1.001
    }

    /// The cube-map probe (`envmap`) of a curved reflector, from the portals
    /// of its sheets (at least one): centred in their bounds as
    /// [`probes`] centres one, a cube of their map size.
    pub fn of_curved(sheets: &[Portal]) -> Probe {
        let first = &sheets[0];
        let (lo, hi) = sheets.iter().fold(first.bounds, |(lo, hi), p| {
            (lo.min(p.bounds.0), hi.max(p.bounds.1))
        });
        let resolution = match first.transform {
            PortalTransform::Curved(c) => c.map_size,
            _ => DEFAULT_CUBE_SIZE,
        };
        let (centre, radius) = ((lo + hi) * 0.5, (hi - lo).length() * 0.5);
        Probe {
            object: first.object,
            technique: first.technique,
            centre,
            radius,
            resolution,
            ior: 1.0,
        }
    }

    /// Whether what it shows is a reflection (and so needs a bounce).
    pub fn reflects(&self) -> bool {
        matches!(self.technique, Kind::Reflect(_))
    }
}

/// Every object of `scene` that a cube-map technique draws.
pub fn probes(scene: &Scene) -> Vec<Probe> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(object, o)| {
            let (technique, resolution) = match (o.reflect, o.refract) {
                (Some(r), _) if r.technique == ReflectTechnique::Envmap => {
                    (Kind::Reflect(r.technique), r.resolution)
                }
                (_, Some(r))
                    if matches!(
                        r.technique,
                        RefractTechnique::EnvmapVertex | RefractTechnique::EnvmapPixel
                    ) =>
                {
                    (Kind::Refract(r.technique), r.resolution)
                }
                _ => return None,
            };
            let (lo, hi) = o.mesh.bounds();
            Some(Probe {
                object,
                technique,
                centre: (lo + hi) * 0.5,
                radius: (hi - lo).length() * 0.5,
                resolution: resolution.unwrap_or(DEFAULT_CUBE_SIZE),
                ior: scene.materials[o.material].ior,
            })
        })
        .collect()
}
