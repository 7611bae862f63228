//! Portals: the surfaces a virtual scene is seen through. A portal is a draw
//! range (a whole object, or a range of its triangles), the clip plane its
//! virtual scene is cut by, and how it turns a view into its virtual view.
//! The path tree (`paths.rs`) and the stencil levels (`state.rs`) work on
//! portals only; what technique draws a portal is a tag they pass through.

use std::ops::Range;

use glam::{Mat4, Vec3, Vec4};

use super::resources::Piece;
use super::view::{CurvedReflector, VertexProgram, View};
use crate::error::{Error, Result};
use crate::optics::virtual_eye_map;
use crate::scene::{ReflectTechnique, RefractTechnique, Scene};

/// The technique that draws a portal where the camera sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A reflector's technique (`reflect.technique`).
    Reflect(ReflectTechnique),
    /// A refractor's technique (`refract.technique`); every portal of a
    /// planar refractor (its refraction, its surface reflection and its
    /// total internal reflection) carries it.
    Refract(RefractTechnique),
}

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
    /// Refraction through the interface through `point`, `normal` on the
    /// air side, a medium of index `ior` behind it.
    Refract {
        /// A point on the plane.
        point: Vec3,
        /// Its unit normal, towards the air side.
        normal: Vec3,
        /// The medium's index of refraction.
        ior: f32,
    },
    /// Reflection in a curved reflector, vertex by vertex (its technique
    /// picks the vertex program).
    Curved(CurvedReflector),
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
    /// The weight of its virtual scene where a constant weight is used
    /// (the stencil recursion): `reflectance`, or `transmittance` for a
    /// refraction.
    pub weight: Vec3,
    /// Which technique draws it where the camera sees it.
    pub technique: Kind,
    /// Seen from both sides (a refractor's interface).
    pub two_sided: bool,
    /// Drawn only where the camera itself sees it: a refractor's surface
    /// reflection, which needs a per-pixel Fresnel weight that only its
    /// technique's own pass applies.
    pub camera_only: bool,
    /// A refractor's total internal reflection: the mirror image its
    /// refracted term shows beyond the critical angle, seen from the denser
    /// side (inside a medium of `ior` > 1). A reflection that counts no bounce (the scene format: a
    /// refracted term redirected by total internal reflection does not
    /// count), so it is drawn even at `bounces` = 0; only for refractors
    /// without Fresnel (with it, the refracted term is 0 there). `Some`
    /// holds the medium's index of refraction, which decides where total
    /// internal reflection can happen.
    pub internal: Option<f32>,
    /// World-space bounds of its triangles, for culling.
    pub bounds: (Vec3, Vec3),
    /// `reflect.resolution`: the size of an offscreen image, where one is used.
    pub resolution: Option<u32>,
}

impl Portal {
    /// The plane the portal lies in, as (point, unit normal of its front);
    /// a curved reflector has none: its centre and a zero normal.
    pub fn plane(&self) -> (Vec3, Vec3) {
        match self.transform {
            PortalTransform::Reflect { point, normal }
            | PortalTransform::Refract { point, normal, .. } => (point, normal),
            PortalTransform::Curved(c) => (c.centre, Vec3::ZERO),
        }
    }

    /// Whether it is a planar mirror (not a refractor's surface
    /// reflection, not a curved reflector).
    pub fn is_planar_mirror(&self) -> bool {
        matches!(self.technique, Kind::Reflect(t) if t.is_planar())
    }

    /// Whether its virtual scene is a reflection (and so counts against
    /// `render.bounces`); refractions do not count.
    pub fn reflects(&self) -> bool {
        self.internal.is_none()
            && matches!(
                self.transform,
                PortalTransform::Reflect { .. } | PortalTransform::Curved(_)
            )
    }

    /// The plane's normal on the side of `eye`.
    pub fn normal_towards(&self, eye: Vec3) -> Vec3 {
        let (point, normal) = self.plane();
        if (eye - point).dot(normal) >= 0.0 {
            normal
        } else {
            -normal
        }
    }

    /// The virtual view of `view` through this portal; `bending` false draws
    /// a refraction straight through (the "no bending" baseline). `None`
    /// when the portal cannot be followed from this view (a refraction
    /// inside a non-linear view).
    pub fn virtual_view(&self, view: &View, bending: bool) -> Option<View> {
        match self.transform {
            // Its program is not composed with another non-linear one: a
            // curved reflector seen in a curved reflector (or through exact
            // refraction) shows its local colour.
            PortalTransform::Curved(c) => view.is_linear().then(|| {
                let program = match self.technique {
                    Kind::Reflect(ReflectTechnique::Facets) => VertexProgram::CurvedFacets,
                    Kind::Reflect(ReflectTechnique::Interpolated) => {
                        VertexProgram::CurvedInterpolated
                    }
                    _ => VertexProgram::CurvedExplosion,
                };
                view.curved(program, &c)
            }),
            PortalTransform::Reflect { point, .. } => {
                Some(view.reflected(point, self.normal_towards(view.eye)))
            }
            PortalTransform::Refract { point, ior, .. } => {
                if !view.is_linear() {
                    return None;
                }
                let normal = self.normal_towards(view.eye);
                // In the air (on the normal's side) light enters the medium.
                let eta = match (bending, normal == self.plane().1) {
                    (false, _) => 1.0,
                    (true, true) => 1.0 / ior,
                    (true, false) => ior,
                };
                match self.technique {
                    Kind::Refract(RefractTechnique::Exact) => {
                        Some(view.refracted_exact(point, normal, eta))
                    }
                    _ => {
                        let s = self.central_point(view, normal, eta);
                        let a = virtual_eye_map(view.eye, s, normal, eta).unwrap_or(Mat4::IDENTITY);
                        Some(view.refracted_virtual_eye(point, normal, a))
                    }
                }
            }
        }
    }

    /// The point of the interface whose eye ray `virtual-eye` makes exact:
    /// where the view's central ray meets the plane, kept inside the
    /// portal's bounds (else the bounds' centre on the plane); where that
    /// ray would be totally internally reflected, the point in the same
    /// direction whose ray meets the plane at 0.8 of the critical angle.
    fn central_point(&self, view: &View, normal: Vec3, eta: f32) -> Vec3 {
        let (point, _) = self.plane();
        let (origin, dir) = view.central_ray();
        let denom = dir.dot(normal);
        let centre = (self.bounds.0 + self.bounds.1) * 0.5;
        let hit = if denom < -1e-6 {
            let t = (point - origin).dot(normal) / denom;
            origin + t * dir
        } else {
            centre
        };
        let s = self.onto_plane(hit.clamp(self.bounds.0, self.bounds.1));
        // Past the critical angle (an eye in the medium looking beyond
        // Snell's window) nothing refracts along that ray: take the ray in
        // the same direction around the eye's perpendicular at 0.8 of the
        // critical angle. Inside the window the whole air side is squeezed
        // towards its rim, so what stands beside the water is seen there
        // (0.8 was the best of 0 to 0.9 in steps of 0.1 on pool_under:
        // FLIP 0.021, against 0.031 at the perpendicular).
        let foot = self.onto_plane(view.eye);
        let height = (view.eye - foot).length();
        let along = s - foot;
        let incidence = along.length().atan2(height);
        let critical = if eta > 1.0 {
            (1.0 / eta).asin()
        } else {
            f32::INFINITY
        };
        if incidence < critical * 0.999 || along.length() < 1e-6 {
            s
        } else {
            foot + along.normalize() * height * (0.8 * critical).tan()
        }
    }

    /// Whether drawing this portal's virtual scene can change the image: the
    /// eye is in front of it (from behind, a one-sided surface is invisible)
    /// and part of it is inside the view volume.
    pub fn visible(&self, view: &View) -> bool {
        // In a curved reflector a portal can be seen from any side and in
        // any direction (the reflection bends the view volume): the stencil
        // decides. A curved portal itself is a closed surface: some of it
        // faces any eye outside it.
        if view.program.is_curved() {
            return true;
        }
        if let PortalTransform::Curved(_) = self.transform {
            return in_view(view.clip_from_world, self.bounds);
        }
        let (point, normal) = self.plane();
        let side = (view.eye - point).dot(normal);
        let facing = match (self.internal, self.two_sided) {
            // From the denser side only: the medium's for ior > 1, the
            // air's for ior < 1 (none at 1).
            (Some(ior), _) => {
                let denser = (ior > 1.0 && side < 0.0) || (ior < 1.0 && side > 0.0);
                denser && self.past_critical(view.eye, ior)
            }
            (None, true) => true,
            (None, false) => side > 0.0,
        };
        facing && in_view(view.clip_from_world, self.bounds)
    }

    /// Whether an eye on the denser side sees some of the portal beyond the
    /// critical angle, where total internal reflection happens. Incidence
    /// grows with the distance from the eye's foot on the plane, so the
    /// corners of the bounds, brought onto the plane, are the farthest the
    /// portal reaches.
    fn past_critical(&self, eye: Vec3, ior: f32) -> bool {
        let foot = self.onto_plane(eye);
        let height = (eye - foot).length();
        let critical = ior.min(1.0 / ior).asin();
        corners(self.bounds)
            .iter()
            .any(|c| (self.onto_plane(*c) - foot).length().atan2(height) > critical)
    }

    /// `p` moved along the normal onto the portal's plane.
    fn onto_plane(&self, p: Vec3) -> Vec3 {
        let (point, normal) = self.plane();
        p - (p - point).dot(normal) * normal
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
                weight: scene.materials[o.material].reflectance,
                technique: Kind::Reflect(reflect.technique),
                two_sided: false,
                camera_only: false,
                internal: None,
                bounds: o.mesh.bounds(),
                resolution: reflect.resolution,
            })
        })
        .collect()
}

/// Every planar refractor of `scene` as two whole-object portals on the
/// same piece: its refraction, and its surface reflection; and without
/// Fresnel a third, its total internal reflection ([`Portal::internal`]).
pub fn planar_refractors(scene: &Scene) -> Vec<Portal> {
    let mut out = Vec::new();
    for (object, o) in scene.objects.iter().enumerate() {
        let Some(refract) = o.refract else { continue };
        let Some((point, normal)) = refract.plane else {
            continue;
        };
        if !refract.technique.is_planar() {
            continue;
        }
        let material = &scene.materials[o.material];
        let (point, normal) = (Vec3::from_array(point), Vec3::from_array(normal));
        let portal = Portal {
            object,
            piece: object,
            transform: PortalTransform::Refract {
                point,
                normal,
                ior: material.ior,
            },
            weight: material.transmittance,
            technique: Kind::Refract(refract.technique),
            two_sided: true,
            camera_only: false,
            internal: None,
            bounds: o.mesh.bounds(),
            resolution: refract.resolution,
        };
        out.push(portal);
        out.push(Portal {
            transform: PortalTransform::Reflect { point, normal },
            weight: material.reflectance,
            camera_only: true,
            ..portal
        });
        if !material.fresnel {
            out.push(Portal {
                transform: PortalTransform::Reflect { point, normal },
                camera_only: true,
                internal: Some(material.ior),
                ..portal
            });
        }
    }
    out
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
        weight: scene.materials[o.material].reflectance,
        technique: Kind::Reflect(technique),
        two_sided: false,
        camera_only: false,
        internal: None,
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

/// The eight corners of a box.
pub fn corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// False when all eight corners of `bounds` lie outside one plane of the view volume.
pub fn in_view(clip_from_world: Mat4, bounds: (Vec3, Vec3)) -> bool {
    let corners = corners(bounds).map(|c| clip_from_world * c.extend(1.0));
    let outside = |f: &dyn Fn(&Vec4) -> bool| corners.iter().all(f);
    !(outside(&|c| c.x < -c.w)
        || outside(&|c| c.x > c.w)
        || outside(&|c| c.y < -c.w)
        || outside(&|c| c.y > c.w)
        || outside(&|c| c.z < 0.0)
        || outside(&|c| c.z > c.w))
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::scene::Camera;

    /// The total internal reflection portal of a water plane at y = 0 of
    /// half-width `half`, ior 1.33.
    fn internal(half: f32) -> Portal {
        Portal {
            object: 0,
            piece: 0,
            transform: PortalTransform::Reflect {
                point: Vec3::ZERO,
                normal: Vec3::Y,
            },
            weight: Vec3::ONE,
            technique: Kind::Refract(RefractTechnique::Exact),
            two_sided: true,
            camera_only: true,
            internal: Some(1.33),
            bounds: (Vec3::new(-half, 0.0, -half), Vec3::new(half, 0.0, half)),
            resolution: None,
        }
    }

    fn looking_up_from(y: f32) -> View {
        let camera = Camera {
            eye: Vec3::new(0.0, y, 0.0),
            target: Vec3::new(0.0, 0.0, -0.01),
            up: Vec3::Z,
            fov_y: 120.0,
            near: 0.01,
            far: 100.0,
        };
        View::camera(&camera, 1.0)
    }

    /// Drawn only where total internal reflection can be seen: from the
    /// water, and where some of the plane lies past the critical angle
    /// (48.8° for 1.33: a plane 1 m under the surface sees past it beyond
    /// 1.14 m from its foot).
    #[test]
    fn internal_reflection_only_from_the_water_past_the_critical_angle() {
        let under = looking_up_from(-1.0);
        assert!(internal(4.0).visible(&under));
        assert!(
            !internal(0.5).visible(&under),
            "all of it inside Snell's window"
        );
        assert!(
            !internal(4.0).visible(&looking_up_from(1.0)),
            "from the air"
        );
        // It counts no bounce.
        assert!(!internal(4.0).reflects());
    }
}
