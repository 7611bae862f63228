//! The one primitive every technique shares: draw the scene as seen through a
//! transform, with a clip plane, a stencil state and a front face.

use ash::vk;
use glam::{Mat4, Vec3, Vec4};

use super::gpu_data::{Push, NO_CLIP};
use super::pipelines::Pipelines;
use super::resources::SceneResources;
use super::state::{self, Depth, Stencil};
use crate::gpu::pipeline::{Pipeline, PipelineLayout};
use crate::optics::{plane_equation, reflection_matrix};
use crate::scene::Camera;

/// How the scene is seen in one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// World (real positions) to clip space.
    pub clip_from_world: Mat4,
    /// The eye the shading sees from.
    pub eye: Vec3,
    /// Real geometry with plane · (p, 1) < 0 is clipped away.
    pub clip_plane: Vec4,
    /// Which winding faces the viewer.
    pub front_face: vk::FrontFace,
}

impl View {
    /// The camera's own view.
    pub fn camera(camera: &Camera, aspect: f32) -> View {
        View {
            clip_from_world: camera.projection(aspect) * camera.view(),
            eye: camera.eye,
            clip_plane: NO_CLIP,
            front_face: vk::FrontFace::COUNTER_CLOCKWISE,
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
            front_face: match self.front_face {
                vk::FrontFace::COUNTER_CLOCKWISE => vk::FrontFace::CLOCKWISE,
                _ => vk::FrontFace::COUNTER_CLOCKWISE,
            },
        }
    }
}

/// Records draws into one command buffer for one render target.
pub struct Recorder<'a> {
    /// The device.
    pub device: &'a ash::Device,
    /// The command buffer (recording, inside a rendering scope).
    pub cmd: vk::CommandBuffer,
    /// Scene geometry and descriptor set.
    pub resources: &'a SceneResources,
    /// All pipelines.
    pub pipelines: &'a Pipelines,
    /// Size of the render target.
    pub extent: vk::Extent2D,
    /// Draw calls recorded so far.
    pub draws: &'a std::cell::Cell<u32>,
}

impl Recorder<'_> {
    /// Sets viewport, culling, the front face, depth and stencil state.
    pub fn state(&self, front_face: vk::FrontFace, depth: Depth, stencil: Stencil) {
        state::record(
            self.device,
            self.cmd,
            self.extent,
            front_face,
            depth,
            stencil,
        );
    }

    /// Sets the blend constants (the weight of what is behind a blended surface).
    pub fn blend_constants(&self, weight: Vec3) {
        // SAFETY: cmd is recording; every pipeline declares blend constants dynamic.
        unsafe {
            self.device
                .cmd_set_blend_constants(self.cmd, &weight.extend(0.0).to_array())
        };
    }

    /// Binds a scene pipeline with its set 0, vertex and index buffers.
    pub fn bind(&self, pipeline: &Pipeline, layout: &PipelineLayout) {
        let r = self.resources;
        // SAFETY: cmd is recording inside a rendering scope compatible with the pipeline.
        unsafe {
            self.device.cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.handle(),
            );
            self.device.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout.handle(),
                0,
                &[r.set.handle()],
                &[],
            );
            self.device
                .cmd_bind_vertex_buffers(self.cmd, 0, &[r.vertices.handle()], &[0]);
            self.device.cmd_bind_index_buffer(
                self.cmd,
                r.indices.handle(),
                0,
                vk::IndexType::UINT32,
            );
        }
    }

    /// Draws scene object `object` as `view` sees it, with the bound pipeline of `layout`.
    pub fn draw(&self, layout: &PipelineLayout, object: usize, view: &View) {
        let draw = self.resources.draws[object];
        let push = Push {
            clip_from_world: view.clip_from_world,
            clip_plane: view.clip_plane,
            eye: view.eye,
            material: draw.material,
        };
        // SAFETY: a scene pipeline of `layout` is bound; the push block matches it.
        unsafe {
            self.device.cmd_push_constants(
                self.cmd,
                layout.handle(),
                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                0,
                &push.bytes(),
            );
            self.device.cmd_draw_indexed(
                self.cmd,
                draw.index_count,
                1,
                draw.first_index,
                draw.vertex_offset,
                0,
            );
        }
        self.draws.set(self.draws.get() + 1);
    }

    /// Draws every object for which `keep` is true, shaded, as `view` sees it.
    pub fn draw_scene(&self, view: &View, keep: impl Fn(usize) -> bool) {
        self.bind(&self.pipelines.shaded, &self.pipelines.scene_layout);
        for object in (0..self.resources.draws.len()).filter(|&o| keep(o)) {
            self.draw(&self.pipelines.scene_layout, object, view);
        }
    }

    /// Covers the viewport at the far plane with `color` and far depth (as
    /// the depth state allows), wherever the stencil state lets it.
    pub fn fill(&self, color: Vec3) {
        self.fill_with(&self.pipelines.fill, color);
    }

    /// Resets depth to the far plane wherever the stencil state lets it.
    pub fn fill_depth(&self) {
        self.fill_with(&self.pipelines.fill_depth, Vec3::ZERO);
    }

    fn fill_with(&self, pipeline: &Pipeline, color: Vec3) {
        let bytes: Vec<u8> = color
            .extend(1.0)
            .to_array()
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        // SAFETY: cmd is recording inside a rendering scope compatible with the fill pipeline.
        unsafe {
            self.device.cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.handle(),
            );
            self.device.cmd_push_constants(
                self.cmd,
                self.pipelines.fill_layout.handle(),
                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                0,
                &bytes,
            );
            // The full-screen triangle's winding depends on the viewport flip; never cull it.
            self.device
                .cmd_set_cull_mode(self.cmd, vk::CullModeFlags::NONE);
            self.device.cmd_draw(self.cmd, 3, 1, 0, 0);
            self.device
                .cmd_set_cull_mode(self.cmd, vk::CullModeFlags::BACK);
        }
        self.draws.set(self.draws.get() + 1);
    }
}
