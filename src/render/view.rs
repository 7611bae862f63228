//! Views: how a pass sees the scene. A view is a vertex program plus its
//! parameters; the linear program (one matrix) covers the camera, every
//! planar mirror and `virtual-eye` refraction. Per-vertex programs (exact
//! planar refraction) move each vertex non-linearly: they are vertex-shader
//! variants chosen by [`VertexProgram`], reading the same
//! [`super::layouts::VIEW`] block with their parameters in `params`.

use ash::vk;
use glam::{Mat4, Vec3, Vec4};

use super::layouts::{LayoutWriter, VIEW};
use crate::optics::{cube_face_clip, plane_equation, reflection_matrix};
use crate::scene::Camera;

/// A clip plane that keeps everything.
pub const NO_CLIP: Vec4 = Vec4::new(0.0, 0.0, 0.0, 1.0);

/// How a view's vertex shader places a world-space vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VertexProgram {
    /// `clip_from_world * p`: the camera, planar mirrors, `virtual-eye`.
    #[default]
    Linear,
    /// Exact planar refraction: `p' = pre * p` is moved to where the eye
    /// sees it through the interface in `params` (Snell's law solved per
    /// vertex), then `clip_from_world` applies.
    RefractExact,
    /// A curved reflector's `facets`: one instance of the scene per
    /// reflector triangle, each mirrored in the triangle's plane and
    /// clipped to it.
    CurvedFacets,
    /// A curved reflector's `interpolated`: each vertex mirrored in the
    /// tangent plane of its reflection point on the smooth surface, every
    /// triangle tried.
    CurvedInterpolated,
    /// A curved reflector's `explosion`: the same, with the triangle found
    /// in the view's two explosion maps.
    CurvedExplosion,
}

impl VertexProgram {
    /// The code the vertex shader reads in `program.x`.
    pub fn code(self) -> u32 {
        match self {
            VertexProgram::Linear => 0,
            VertexProgram::RefractExact => 1,
            VertexProgram::CurvedFacets => 2,
            VertexProgram::CurvedInterpolated => 3,
            VertexProgram::CurvedExplosion => 4,
        }
    }

    /// Whether its vertices are placed by the placement pass before they
    /// are drawn (`shaders/curved/place.comp`): the smooth curved programs.
    pub fn places_first(self) -> bool {
        matches!(
            self,
            VertexProgram::CurvedInterpolated | VertexProgram::CurvedExplosion
        )
    }

    /// Whether it reflects in a curved reflector.
    pub fn is_curved(self) -> bool {
        matches!(
            self,
            VertexProgram::CurvedFacets
                | VertexProgram::CurvedInterpolated
                | VertexProgram::CurvedExplosion
        )
    }

    /// Whether it draws the subdivided geometry: programs that bend a
    /// straight edge into a curve. `facets` mirrors each vertex in a plane,
    /// which keeps edges straight.
    pub fn uses_fine_geometry(self) -> bool {
        matches!(
            self,
            VertexProgram::RefractExact
                | VertexProgram::CurvedInterpolated
                | VertexProgram::CurvedExplosion
        )
    }
}

/// A curved reflector as its vertex programs see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvedReflector {
    /// The centre of its bounds: the explosion maps' centre.
    pub centre: Vec3,
    /// The near map's sphere: half its bounds' diagonal.
    pub near: f32,
    /// The far map's sphere: reaching the farthest corner of the scene.
    pub far: f32,
    /// Its first triangle in the curved-triangle buffer.
    pub first: u32,
    /// Its triangle count.
    pub count: u32,
    /// Explosion map side in texels (`reflect.resolution`).
    pub map_size: u32,
}

/// How the scene is seen in one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// How vertices are placed (and which pipeline variant draws this view).
    pub program: VertexProgram,
    /// World (real positions) to clip space; for non-linear programs, what
    /// applies after the program (the projection and view).
    pub clip_from_world: Mat4,
    /// Non-linear programs: what applies to a vertex before the program
    /// (identity, or the reflections of mirrors seen inside a refraction).
    pub pre: Mat4,
    /// The eye the shading sees from; for `RefractExact`, the real eye the
    /// program refracts towards (each vertex is shaded from its own
    /// crossing of the interface).
    pub eye: Vec3,
    /// Real geometry with plane · (p, 1) < 0 is clipped away.
    pub clip_plane: Vec4,
    /// Which winding faces the viewer.
    pub front_face: vk::FrontFace,
    /// Parameters of per-vertex programs.
    pub params: [Vec4; 2],
    /// Whether fragments store their distance from `eye` in alpha (cube
    /// maps, for parallax-corrected lookups); inherited by virtual views,
    /// whose eye is the centre's image.
    pub distance: bool,
    /// Curved programs: first triangle, triangle count, first word of the
    /// view's explosion maps (given by the path tree), map side.
    pub curved: [u32; 4],
    /// `interpolated` and `explosion` views: the view's slot in the frame's
    /// placed vertices (given by the path tree), which the placement pass
    /// writes and the curved vertex program reads.
    pub placed: u32,
}

impl View {
    /// The camera's own view.
    pub fn camera(camera: &Camera, aspect: f32) -> View {
        View {
            program: VertexProgram::Linear,
            clip_from_world: camera.projection(aspect) * camera.view(),
            pre: Mat4::IDENTITY,
            eye: camera.eye,
            clip_plane: NO_CLIP,
            front_face: vk::FrontFace::COUNTER_CLOCKWISE,
            params: [Vec4::ZERO; 2],
            distance: false,
            curved: [0; 4],
            placed: 0,
        }
    }

    /// Face `face` of a cube map centred on `centre` (layer order and
    /// orientation as Vulkan samples them, `optics::cube_face_clip`), storing
    /// distances; its basis is mirrored, so front faces wind clockwise.
    pub fn cube_face(centre: Vec3, face: usize, near: f32, far: f32) -> View {
        View {
            program: VertexProgram::Linear,
            clip_from_world: cube_face_clip(centre, face, near, far),
            pre: Mat4::IDENTITY,
            eye: centre,
            clip_plane: NO_CLIP,
            front_face: vk::FrontFace::CLOCKWISE,
            params: [Vec4::ZERO; 2],
            distance: true,
            curved: [0; 4],
            placed: 0,
        }
    }

    /// Whether one matrix places every vertex.
    pub fn is_linear(&self) -> bool {
        self.program == VertexProgram::Linear
    }

    /// The virtual scene of a planar mirror through `point` with unit `normal`
    /// (on the side this view's eye is): everything drawn through the
    /// reflection matrix R, lit as seen from the reflected eye, real geometry
    /// behind the mirror clipped away, and the front face flipped because
    /// det R = −1 turns counter-clockwise into clockwise on screen. Inside a
    /// non-linear view, R joins the part applied before its program.
    pub fn reflected(&self, point: Vec3, normal: Vec3) -> View {
        let r = reflection_matrix(point, normal);
        let plane = plane_equation(point, normal);
        let front_face = flip(self.front_face);
        if self.is_linear() {
            View {
                clip_from_world: self.clip_from_world * r,
                eye: r.transform_point3(self.eye),
                clip_plane: plane,
                front_face,
                ..*self
            }
        } else {
            // The mirror lies in the space the program sees (after `pre`);
            // its plane, as a clip plane for real positions, is carried back.
            let plane = self.pre.transpose() * plane;
            View {
                pre: self.pre * r,
                clip_plane: plane,
                front_face,
                ..*self
            }
        }
    }

    /// The refracted scene of a planar interface through `point`, `normal`
    /// facing this view's eye, `eta` = n(eye side) / n(far side), seen
    /// through the affine `virtual-eye` map `a` (see
    /// `optics::virtual_eye_map`): drawn through A, lit from A⁻¹·eye, real
    /// geometry on the eye's side clipped away, front face unchanged (det A > 0).
    pub fn refracted_virtual_eye(&self, point: Vec3, normal: Vec3, a: Mat4) -> View {
        View {
            clip_from_world: self.clip_from_world * a,
            eye: a.inverse().transform_point3(self.eye),
            clip_plane: plane_equation(point, -normal),
            ..*self
        }
    }

    /// The refracted scene of the same interface, every vertex moved to
    /// where the eye sees it (the `RefractExact` program). Only a linear
    /// view can refract this way: the program is not composed with another.
    pub fn refracted_exact(&self, point: Vec3, normal: Vec3, eta: f32) -> View {
        View {
            program: VertexProgram::RefractExact,
            pre: Mat4::IDENTITY,
            clip_plane: plane_equation(point, -normal),
            params: [point.extend(eta), normal.extend(0.0)],
            ..*self
        }
    }

    /// The virtual scene of a curved reflector drawn by `program` (one of
    /// the curved ones), seen by this linear view: every vertex placed by
    /// the program for this view's eye, then through this view's matrix;
    /// the front face flipped as in a plane mirror. Its `eye`, for the
    /// portals it contains, is the reflector's centre, from where they are
    /// seen; the program's eye is in `params`.
    pub fn curved(&self, program: VertexProgram, r: &CurvedReflector) -> View {
        View {
            program,
            pre: Mat4::IDENTITY,
            eye: r.centre,
            clip_plane: NO_CLIP,
            front_face: flip(self.front_face),
            params: [self.eye.extend(r.near), r.centre.extend(r.far)],
            curved: [r.first, r.count, 0, r.map_size],
            ..*self
        }
    }

    /// Instances of each piece a draw through this view makes: one per
    /// reflector triangle for `facets`.
    pub fn instances(&self) -> u32 {
        match self.program {
            VertexProgram::CurvedFacets => self.curved[1],
            _ => 1,
        }
    }

    /// Words of explosion maps this view needs (two maps of side² texels).
    pub fn map_words(&self) -> u64 {
        match self.program {
            VertexProgram::CurvedExplosion => 2 * u64::from(self.curved[3]).pow(2),
            _ => 0,
        }
    }

    /// Appends this view's `ViewData` block to `bytes`; false if the writer
    /// does not follow [`VIEW`] (a programming error the unit tests catch).
    pub fn write(&self, bytes: &mut Vec<u8>) -> bool {
        let mut w = LayoutWriter::new(VIEW, bytes);
        w.mat4("clip_from_world", self.clip_from_world.to_cols_array())
            .mat4("pre", self.pre.to_cols_array())
            .mat4("pre_inverse", self.pre.inverse().to_cols_array())
            .vec4("clip_plane", self.clip_plane.to_array())
            .vec4("eye", self.eye.extend(0.0).to_array())
            .uvec4(
                "program",
                [
                    self.program.code(),
                    u32::from(self.distance),
                    self.placed,
                    0,
                ],
            )
            .vec4("params0", self.params[0].to_array())
            .vec4("params1", self.params[1].to_array())
            .uvec4("curved", self.curved);
        w.complete()
    }

    /// The eye ray through the centre of the image, as (origin, unit direction).
    pub fn central_ray(&self) -> (Vec3, Vec3) {
        let inv = self.clip_from_world.inverse();
        let far = inv.project_point3(Vec3::new(0.0, 0.0, 1.0));
        (self.eye, (far - self.eye).normalize_or_zero())
    }
}

/// The other winding.
pub fn flip(face: vk::FrontFace) -> vk::FrontFace {
    match face {
        vk::FrontFace::COUNTER_CLOCKWISE => vk::FrontFace::CLOCKWISE,
        _ => vk::FrontFace::COUNTER_CLOCKWISE,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::layouts::block_size;

    #[test]
    fn view_block_follows_the_layout_table() {
        let camera = Camera {
            eye: Vec3::new(0.0, 1.5, 5.0),
            target: Vec3::Y,
            up: Vec3::Y,
            fov_y: 45.0,
            near: 0.05,
            far: 200.0,
        };
        let view = View::camera(&camera, 16.0 / 9.0);
        let mut bytes = Vec::new();
        assert!(view.write(&mut bytes));
        assert_eq!(bytes.len(), block_size(VIEW));
        // The matrix comes first, column-major, as GLSL reads a mat4.
        let first = f32::from_le_bytes(bytes[0..4].try_into().unwrap());
        assert_eq!(first, view.clip_from_world.col(0).x);
        // The central ray looks at the target.
        let (o, d) = view.central_ray();
        assert!((d - (camera.target - o).normalize()).length() < 1e-4);
    }
}
