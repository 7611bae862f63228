//! Views: how a pass sees the scene. A view is a vertex program plus its
//! parameters; the linear program (one matrix) covers the camera and every
//! planar mirror. Per-vertex programs (exact planar refraction, curved
//! reflection) move each vertex non-linearly: they are vertex-shader variants
//! chosen by [`VertexProgram`], reading the same [`VIEW`](super::layouts::VIEW)
//! block with their parameters in `params0`/`params1`.

use ash::vk;
use glam::{Mat4, Vec3, Vec4};

use super::layouts::{LayoutWriter, VIEW};
use crate::optics::{plane_equation, reflection_matrix};
use crate::scene::Camera;

/// A clip plane that keeps everything.
pub const NO_CLIP: Vec4 = Vec4::new(0.0, 0.0, 0.0, 1.0);

/// How a view's vertex shader places a world-space vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VertexProgram {
    /// `clip_from_world * p`: the camera, and any view through planar mirrors.
    #[default]
    Linear,
}

impl VertexProgram {
    /// The code the vertex shader reads in `program.x`.
    pub fn code(self) -> u32 {
        match self {
            VertexProgram::Linear => 0,
        }
    }
}

/// How the scene is seen in one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// How vertices are placed (and which pipeline variant draws this view).
    pub program: VertexProgram,
    /// World (real positions) to clip space; for non-linear programs, the
    /// part of the placement that stays linear (the projection).
    pub clip_from_world: Mat4,
    /// The eye the shading sees from.
    pub eye: Vec3,
    /// Real geometry with plane · (p, 1) < 0 is clipped away.
    pub clip_plane: Vec4,
    /// Which winding faces the viewer.
    pub front_face: vk::FrontFace,
    /// Parameters of per-vertex programs.
    pub params: [Vec4; 2],
}

impl View {
    /// The camera's own view.
    pub fn camera(camera: &Camera, aspect: f32) -> View {
        View {
            program: VertexProgram::Linear,
            clip_from_world: camera.projection(aspect) * camera.view(),
            eye: camera.eye,
            clip_plane: NO_CLIP,
            front_face: vk::FrontFace::COUNTER_CLOCKWISE,
            params: [Vec4::ZERO; 2],
        }
    }

    /// The virtual scene of a planar mirror through `point` with unit `normal`:
    /// everything drawn through the reflection matrix R, lit as seen from the
    /// reflected eye, real geometry behind the mirror clipped away, and the
    /// front face flipped because det R = −1 turns counter-clockwise into
    /// clockwise on screen.
    pub fn reflected(&self, point: Vec3, normal: Vec3) -> View {
        let r = reflection_matrix(point, normal);
        View {
            clip_from_world: self.clip_from_world * r,
            eye: r.transform_point3(self.eye),
            clip_plane: plane_equation(point, normal),
            front_face: flip(self.front_face),
            ..*self
        }
    }

    /// Appends this view's `ViewData` block to `bytes`; false if the writer
    /// does not follow [`VIEW`] (a programming error the unit tests catch).
    pub fn write(&self, bytes: &mut Vec<u8>) -> bool {
        let mut w = LayoutWriter::new(VIEW, bytes);
        w.mat4("clip_from_world", self.clip_from_world.to_cols_array())
            .vec4("clip_plane", self.clip_plane.to_array())
            .vec4("eye", self.eye.extend(0.0).to_array())
            .uvec4("program", [self.program.code(), 0, 0, 0])
            .vec4("params0", self.params[0].to_array())
            .vec4("params1", self.params[1].to_array());
        w.complete()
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
        let mut bytes = Vec::new();
        let camera = Camera {
            eye: Vec3::new(0.0, 1.5, 5.0),
            target: Vec3::Y,
            up: Vec3::Y,
            fov_y: 45.0,
            near: 0.05,
            far: 200.0,
        };
        let view = View::camera(&camera, 16.0 / 9.0);
        assert!(view.write(&mut bytes));
        assert_eq!(bytes.len(), block_size(VIEW));
        // The matrix comes first, column-major, as GLSL reads a mat4.
        let first = f32::from_le_bytes(bytes[0..4].try_into().unwrap());
        assert_eq!(first, view.clip_from_world.col(0).x);
    }
}
