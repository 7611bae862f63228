//! One file per reflection / refraction technique (DESIGN.md). Planar mirrors
//! (`stencil`, `stencil-erase`, `texture`) are implemented; curved reflectors
//! and refractors still render with their local colour, and the renderer says
//! so once per scene.

pub mod interreflection;
pub mod stencil;
pub mod stencil_erase;
pub mod texture;

use glam::{Mat4, Vec3};

use super::draw::View;
use crate::scene::{ReflectTechnique, Scene};

/// A planar reflector, ready to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    /// Its index in `Scene::objects`.
    pub object: usize,
    /// A point on its plane.
    pub point: Vec3,
    /// Its unit normal (the side its front face looks to).
    pub normal: Vec3,
    /// Its material's `reflectance`.
    pub reflectance: Vec3,
    /// How it is drawn.
    pub technique: ReflectTechnique,
    /// World-space bounds, for culling.
    pub bounds: (Vec3, Vec3),
    /// `reflect.resolution`: the size of the image a texture mirror draws into.
    pub resolution: Option<u32>,
}

/// Every planar reflector of `scene`.
pub fn planar_mirrors(scene: &Scene) -> Vec<Mirror> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(object, o)| {
            let reflect = o.reflect?;
            let (point, normal) = reflect.plane?;
            reflect.technique.is_planar().then(|| Mirror {
                object,
                point: Vec3::from_array(point),
                normal: Vec3::from_array(normal),
                reflectance: scene.materials[o.material].reflectance,
                technique: reflect.technique,
                bounds: o.mesh.bounds(),
                resolution: reflect.resolution,
            })
        })
        .collect()
}

impl Mirror {
    /// Whether drawing this mirror's reflection can change the image: the eye is
    /// in front of it (from behind, the one-sided mirror is invisible) and part
    /// of it is inside the view volume.
    pub fn visible(&self, view: &View) -> bool {
        (view.eye - self.point).dot(self.normal) > 0.0 && in_view(view.clip_from_world, self.bounds)
    }
}

impl Mirror {
    /// Whether part of the mirror lies on the kept side of a clip plane.
    pub fn in_front_of(&self, plane: glam::Vec4) -> bool {
        corners(self.bounds)
            .iter()
            .any(|c| plane.dot(c.extend(1.0)) > 0.0)
    }
}

fn corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// False when all eight corners of `bounds` lie outside one plane of the view volume.
fn in_view(clip_from_world: Mat4, bounds: (Vec3, Vec3)) -> bool {
    let corners = corners(bounds).map(|c| clip_from_world * c.extend(1.0));
    let outside = |f: &dyn Fn(&glam::Vec4) -> bool| corners.iter().all(f);
    !(outside(&|c| c.x < -c.w)
        || outside(&|c| c.x > c.w)
        || outside(&|c| c.y < -c.w)
        || outside(&|c| c.y > c.w)
        || outside(&|c| c.z < 0.0)
        || outside(&|c| c.z > c.w))
}

/// Logs, once, which objects show only their local colour because their
/// technique does not exist yet.
pub fn announce_fallbacks(scene: &Scene) {
    let pending: Vec<String> = scene
        .optical_objects()
        .filter_map(|o| match (&o.reflect, &o.refract) {
            (Some(r), _) if !r.technique.is_planar() => {
                Some(format!("reflector `{}` ({})", o.name, r.technique))
            }
            (_, Some(r)) => Some(format!("refractor `{}` ({})", o.name, r.technique)),
            _ => None,
        })
        .collect();
    if !pending.is_empty() {
        log::warn!(
            "{} render with local colour only: their techniques are not implemented yet",
            pending.join(", ")
        );
    }
}
