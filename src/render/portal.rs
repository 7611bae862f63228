//! Portals: the surfaces a virtual scene is seen through. A portal is a draw
//! range (a whole object, or a range of its triangles), the clip plane its
//! virtual scene is cut by, and how it turns a view into its virtual view.
//! The path tree (`paths.rs`) and the stencil levels (`state.rs`) work on
//! portals only; what technique draws a portal is a tag they pass through.

use std::ops::Range;

use glam::{Mat4, Vec3, Vec4};

use super::resources::Piece;
use super::view::View;
use crate::error::{Error, Result};
use crate::scene::{ReflectTechnique, Scene};

/// How a portal turns the view that sees it into its virtual view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PortalTransform {
    /// Reflection in the plane through `point` with unit `normal` (the
    /// side the surface's front face looks to).
    Reflect {
        /// A point on the plane.
        point: Vec3,
        /// Its unit normal.
        normal: Vec3,
    },
}

/// A surface that shows a virtual scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Portal {
    /// The scene object it belongs to (`Scene::objects` index).
    pub object: usize,
    /// The drawable piece it is (`Renderer` pieces index): the whole object
    /// or a range of its triangles.
    pub piece: usize,
    /// How its virtual view is made.
    pub transform: PortalTransform,
    /// Its material's `reflectance`: the weight of the virtual scene.
    pub reflectance: Vec3,
    /// Which technique draws it where it is seen from the camera.
    pub technique: ReflectTechnique,
    /// World-space bounds of its triangles, for culling.
    pub bounds: (Vec3, Vec3),
    /// `reflect.resolution`: the size of an offscreen image, where one is used.
    pub resolution: Option<u32>,
}

impl Portal {
    /// The plane the portal lies in, as (point, unit normal facing its front).
    pub fn plane(&self) -> (Vec3, Vec3) {
        match self.transform {
            PortalTransform::Reflect { point, normal } => (point, normal),
        }
    }

    /// The virtual view of `view` through this portal.
    pub fn virtual_view(&self, view: &View) -> View {
        match self.transform {
            PortalTransform::Reflect { point, normal } => view.reflected(point, normal),
        }
    }

    /// Whether drawing this portal's virtual scene can change the image: the
    /// eye is in front of it (from behind, the one-sided surface is invisible)
    /// and part of it is inside the view volume.
    pub fn visible(&self, view: &View) -> bool {
        let (point, normal) = self.plane();
        (view.eye - point).dot(normal) > 0.0 && in_view(view.clip_from_world, self.bounds)
    }

    /// Whether part of the portal lies on the kept side of a clip plane.
    pub fn in_front_of(&self, plane: Vec4) -> bool {
        corners(self.bounds)
            .iter()
            .any(|c| plane.dot(c.extend(1.0)) > 0.0)
    }
}

/// Every planar reflector of `scene` as a whole-object portal; object `o` is
/// piece `o` (before any triangle-range portal splits an object).
pub fn planar_mirrors(scene: &Scene) -> Vec<Portal> {
    scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(object, o)| {
            let reflect = o.reflect?;
            let (point, normal) = reflect.plane?;
            reflect.technique.is_planar().then(|| Portal {
                object,
                piece: object,
                transform: PortalTransform::Reflect {
                    point: Vec3::from_array(point),
                    normal: Vec3::from_array(normal),
                },
                reflectance: scene.materials[o.material].reflectance,
                technique: reflect.technique,
                bounds: o.mesh.bounds(),
                resolution: reflect.resolution,
            })
        })
        .collect()
}

/// A planar mirror made of triangles `triangles` of `object` (which need
/// not be a reflector in the scene file), drawn with `technique`; its
/// weight is the object's material `reflectance`. The piece index is left
/// for the caller, which splits the object's draw.
pub fn triangle_mirror(
    scene: &Scene,
    object: usize,
    triangles: Range<usize>,
    technique: ReflectTechnique,
) -> Result<Portal> {
    let o = scene
        .objects
        .get(object)
        .ok_or_else(|| Error::Usage(format!("no object {object} in the scene")))?;
    let count = o.mesh.triangle_count();
    if triangles.is_empty() || triangles.end > count {
        return Err(Error::Usage(format!(
            "object `{}`: triangles {triangles:?} are not a non-empty range of its {count}",
            o.name
        )));
    }
    if !technique.is_planar() {
        return Err(Error::Usage(format!(
            "a triangle-range portal is planar; `{technique}` is not a planar technique"
        )));
    }
    let part = o.mesh.triangle_range(triangles);
    let (point, normal) = part.plane().ok_or_else(|| {
        Error::Usage(format!(
            "object `{}`: the triangles of a planar portal must lie in one plane",
            o.name
        ))
    })?;
    Ok(Portal {
        object,
        piece: usize::MAX,
        transform: PortalTransform::Reflect { point, normal },
        reflectance: scene.materials[o.material].reflectance,
        technique,
        bounds: part.bounds(),
        resolution: None,
    })
}

/// Takes triangles `triangles` (counted within the object whose whole piece
/// is `whole`) out of the piece that holds them, as a piece of their own,
/// and returns its index; what remains of the holding piece stays in its
/// place, with the part after the range as a new piece. Pieces in `taken`
/// (other portals) are never split: `None` if no other piece holds them.
pub fn split_piece(
    pieces: &mut Vec<Piece>,
    whole: Piece,
    triangles: Range<usize>,
    taken: &[usize],
) -> Option<usize> {
    let start = whole.first_index + 3 * triangles.start as u32;
    let end = whole.first_index + 3 * triangles.end as u32;
    let holder = (0..pieces.len()).find(|i| {
        let p = &pieces[*i];
        !taken.contains(i)
            && p.object == whole.object
            && p.first_index <= start
            && end <= p.first_index + p.index_count
    })?;
    let base = pieces[holder];
    pieces[holder] = Piece {
        index_count: start - base.first_index,
        ..base
    };
    let after = Piece {
        first_index: end,
        index_count: base.first_index + base.index_count - end,
        ..base
    };
    if after.index_count > 0 {
        pieces.push(after);
    }
    pieces.push(Piece {
        first_index: start,
        index_count: end - start,
        ..base
    });
    Some(pieces.len() - 1)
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
    let outside = |f: &dyn Fn(&Vec4) -> bool| corners.iter().all(f);
    !(outside(&|c| c.x < -c.w)
        || outside(&|c| c.x > c.w)
        || outside(&|c| c.y < -c.w)
        || outside(&|c| c.y > c.w)
        || outside(&|c| c.z < 0.0)
        || outside(&|c| c.z > c.w))
}
