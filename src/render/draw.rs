//! The one primitive every technique shares: draw the scene as seen from a
//! node of the path tree (its view: a vertex program and its parameters,
//! with a clip plane and a front face), with a stencil state.

use ash::vk;
use glam::{Vec3, Vec4};

use super::gpu_data::Push;
use super::paths::PathNode;
use super::pipelines::Pipelines;
use super::portal;
use super::resources::{Piece, SceneResources};
use super::screen::{intersect, screen_rect};
use super::shading::Shading;
use super::state::{self, Depth, Stencil};
use super::view::{VertexProgram, View};
use crate::gpu::descriptors::DescriptorSet;
use crate::gpu::pipeline::{set_output, AttachmentOutput, Blend, Pipeline, PipelineLayout};

/// Which of a vertex program's scene pipelines to draw with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Shaded, opaque.
    Shaded,
    /// Stencil and depth only.
    Mark,
    /// Shaded, blended over what is there with the blend constants.
    Surface,
}

impl Pass {
    /// How the pass's fragments reach the colour target: the state its own
    /// pipeline holds, or that is set when a pipeline with dynamic output
    /// is bound for it ([`ScenePipelines::pass`](super::pipelines::ScenePipelines::pass)).
    pub fn output(self) -> AttachmentOutput {
        let (write, blend) = match self {
            Pass::Shaded => (true, Blend::Off),
            Pass::Mark => (false, Blend::Off),
            Pass::Surface => (true, Blend::AddScaledDestination),
        };
        AttachmentOutput { write, blend }
    }
}

/// Records draws into one command buffer for one render target.
#[derive(Clone, Copy)]
pub struct Recorder<'a> {
    /// The device.
    pub device: &'a ash::Device,
    /// The command buffer (recording, inside a rendering scope).
    pub cmd: vk::CommandBuffer,
    /// Scene geometry and descriptor set.
    pub resources: &'a SceneResources,
    /// What can be drawn: every object, or its pieces where portals split it.
    pub pieces: &'a [Piece],
    /// Set 1: the frame's view buffer, read at a dynamic offset per view.
    pub views: &'a DescriptorSet,
    /// Bytes between two views in that buffer.
    pub view_stride: u32,
    /// All pipelines.
    pub pipelines: &'a Pipelines,
    /// Size of the area drawn into (the whole target, or one cube face of an atlas).
    pub extent: vk::Extent2D,
    /// Where that area starts in the target.
    pub origin: vk::Offset2D,
    /// Draw calls recorded so far.
    pub draws: &'a std::cell::Cell<u32>,
    /// The frame's explosion maps (set 1, binding 1), which the curved
    /// technique fills before the main pass.
    pub maps: vk::Buffer,
    /// Where in that area drawing can change pixels: None for all of it, or
    /// the screen bounds of the stencil region being drawn
    /// ([`Recorder::narrowed_to`]), so that the rasterizer skips the rest.
    pub scissor: Option<vk::Rect2D>,
}

impl Recorder<'_> {
    /// Sets viewport, culling, the front face, depth and stencil state.
    pub fn state(&self, front_face: vk::FrontFace, depth: Depth, stencil: Stencil) {
        let area = self.area();
        let scissor = self.scissor.unwrap_or(area);
        state::record(
            self.device,
            self.cmd,
            area,
            scissor,
            front_face,
            depth,
            stencil,
        );
    }

    /// The whole area drawn into.
    pub fn area(&self) -> vk::Rect2D {
        vk::Rect2D {
            offset: self.origin,
            extent: self.extent,
        }
    }

    /// This recorder with its scissor narrowed to where `bounds` (world
    /// space) can appear in `view`: the pixels their projected corners span,
    /// within the current scissor. Unchanged where that cannot be known from
    /// the corners: a non-linear view, or bounds reaching behind the eye.
    /// Everything drawn in a portal's stencil region lies inside the portal,
    /// so narrowing to its bounds changes no pixel; it only saves the
    /// rasterizer the rest of the screen, which a full-screen fill or a deep
    /// region would otherwise cost in full.
    pub fn narrowed_to(&self, view: &View, bounds: (Vec3, Vec3)) -> Recorder<'_> {
        let current = self.scissor.unwrap_or(self.area());
        let Some(rect) = screen_rect(view, bounds, self.area()) else {
            return *self;
        };
        Recorder {
            scissor: Some(intersect(current, rect)),
            ..*self
        }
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

    /// Binds the scene pipeline of `pass` for `node`'s vertex program and
    /// shading `variant` (which the mark pass ignores), with the geometry
    /// that program draws (the subdivided copy for non-linear programs).
    pub fn bind_scene(&self, node: &PathNode, pass: Pass, variant: Shading) {
        let set = self.pipelines.of(&node.view);
        let (pipeline, output) = set.pass(pass, variant);
        self.bind(pipeline, &self.pipelines.scene_layout);
        if let Some(output) = output {
            // A set leaves the output dynamic only where the context has
            // these commands (ScenePipelines::new).
            let commands = self.pipelines.dynamic_output.as_ref();
            set_output(
                commands.expect("dynamic output without its commands"),
                self.cmd,
                output,
            );
        }
        if let (true, Some(fine)) = (node.view.program.uses_fine_geometry(), &self.resources.fine) {
            // SAFETY: cmd is recording; the buffers outlive the frame.
            unsafe {
                self.device
                    .cmd_bind_vertex_buffers(self.cmd, 0, &[fine.vertices.handle()], &[0]);
                self.device.cmd_bind_index_buffer(
                    self.cmd,
                    fine.indices.handle(),
                    0,
                    vk::IndexType::UINT32,
                );
            }
        }
    }

    /// The shading variant of piece `piece`'s material.
    pub fn shading(&self, piece: usize) -> Shading {
        self.resources.material_shading[self.pieces[piece].material as usize]
    }

    /// The range of the index buffer bound for `node` that draws `piece`:
    /// through a view whose program bends edges, its subdivided copy.
    fn range(&self, piece: usize, node: &PathNode) -> Option<Piece> {
        let coarse = self.pieces[piece];
        match (node.view.program.uses_fine_geometry(), &self.resources.fine) {
            (true, Some(fine)) => Some(fine.piece(&self.resources.objects[coarse.object], &coarse)),
            _ => Some(coarse),
        }
    }

    /// The pieces of object `object` (several where portals split it).
    pub fn pieces_of(&self, object: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.pieces.len()).filter(move |&p| self.pieces[p].object == object)
    }

    /// Draws piece `piece` as `node`'s view sees it, with the bound pipeline
    /// of `layout`.
    pub fn draw(&self, layout: &PipelineLayout, piece: usize, node: &PathNode) {
        self.draw_with(layout, piece, node, [0; 3]);
    }

    /// [`Recorder::draw`] with `extra` words for a technique's own shader.
    pub fn draw_with(
        &self,
        layout: &PipelineLayout,
        piece: usize,
        node: &PathNode,
        extra: [u32; 3],
    ) {
        let Some(draw) = self.range(piece, node) else {
            return;
        };
        let push = Push {
            material: draw.material,
            extra,
        };
        self.bind_view(layout, node, push);
        // SAFETY: a scene pipeline of `layout` is bound with its sets and push block.
        unsafe {
            self.device.cmd_draw_indexed(
                self.cmd,
                draw.index_count,
                node.view.instances(),
                draw.first_index,
                draw.vertex_offset,
                0,
            );
        }
        self.draws.set(self.draws.get() + 1);
    }

    /// Binds set 1 at `node`'s view and pushes `push`, for a pipeline of `layout`.
    fn bind_view(&self, layout: &PipelineLayout, node: &PathNode, push: Push) {
        // SAFETY: a pipeline of `layout` is bound; set 1 and the push block
        // match it, and the offset lies inside the view buffer (the frame's
        // targets were sized for every node of the path tree).
        unsafe {
            self.device.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout.handle(),
                1,
                &[self.views.handle()],
                &[node.slot * self.view_stride],
            );
            self.device.cmd_push_constants(
                self.cmd,
                layout.handle(),
                crate::gpu::descriptors::STAGES,
                0,
                &push.bytes(),
            );
        }
    }

    /// Draws `vertices` vertices that `pipeline` (of the scene layout, no
    /// vertex input) makes itself from the scene's sets, as `node`'s view.
    pub fn draw_generated(
        &self,
        pipeline: &Pipeline,
        node: &PathNode,
        extra: [u32; 3],
        vertices: u32,
    ) {
        let layout = &self.pipelines.scene_layout;
        self.bind(pipeline, layout);
        self.bind_view(layout, node, Push { material: 0, extra });
        // SAFETY: `pipeline` is bound with its sets and push block; it reads no vertex buffer.
        unsafe { self.device.cmd_draw(self.cmd, vertices, 1, 0, 0) };
        self.draws.set(self.draws.get() + 1);
    }

    /// The pieces for which `keep` is true that `node`'s view draws.
    fn drawable<'s>(
        &'s self,
        node: &'s PathNode,
        keep: impl Fn(usize) -> bool + 's,
    ) -> impl Iterator<Item = usize> + 's {
        // A split can leave a piece empty; it costs no draw. Neither does an
        // object behind the view's clip plane (a mirror sees only what is in
        // front of it), nor one wholly outside a linear view's volume (a
        // cube face sees about a sixth of the scene). Every vertex program
        // clips the real position, so the clip plane culls in all of them;
        // non-linear programs move vertices, so their volume culls nothing.
        let view = &node.view;
        let linear = view.program == VertexProgram::Linear;
        // Nor, in a mirror seen in a curved reflector, one outside the shaft
        // from the reflector through the mirror (`shaft.rs`).
        let seen = move |p: usize| {
            let bounds = self.resources.bounds[self.pieces[p].object];
            !behind(view.clip_plane, bounds)
                && (!linear || portal::in_view(view.clip_from_world, bounds))
                && node
                    .shaft
                    .as_ref()
                    .is_none_or(|s| s.may_hold(view.pre, bounds))
        };
        let drawable = move |p: usize| self.pieces[p].index_count > 0 && keep(p) && seen(p);
        (0..self.pieces.len()).filter(move |&p| drawable(p))
    }

    /// Draws every piece for which `keep` is true, shaded, as `node`'s view
    /// sees it, in order, each with its material's shading variant.
    pub fn draw_scene(&self, node: &PathNode, keep: impl Fn(usize) -> bool) {
        let set = self.pipelines.of(&node.view);
        let mut bound = None;
        for piece in self.drawable(node, keep) {
            let variant = self.shading(piece);
            let pipeline = set.shaded(variant).handle();
            match bound {
                None => self.bind_scene(node, Pass::Shaded, variant),
                // Sets, push layout and buffers stay bound: only the pipeline changes.
                // SAFETY: cmd is recording inside the scope the scene pipelines match.
                Some(b) if b != pipeline => unsafe {
                    self.device.cmd_bind_pipeline(
                        self.cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        pipeline,
                    )
                },
                Some(_) => {}
            }
            bound = Some(pipeline);
            self.draw(&self.pipelines.scene_layout, piece, node);
        }
    }

    /// Sets the cull mode (after [`Recorder::state`], which culls back faces).
    pub fn cull(&self, mode: vk::CullModeFlags) {
        // SAFETY: cmd is recording; every pipeline declares the cull mode dynamic.
        unsafe { self.device.cmd_set_cull_mode(self.cmd, mode) };
    }

    /// Covers the viewport at the far plane with `color` and far depth (as
    /// the depth state allows), wherever the stencil state lets it.
    pub fn fill(&self, color: Vec4) {
        self.fill_with(&self.pipelines.fill, color);
    }

    /// Resets depth to the far plane wherever the stencil state lets it.
    pub fn fill_depth(&self) {
        self.fill_with(&self.pipelines.fill_depth, Vec4::ZERO);
    }

    fn fill_with(&self, pipeline: &Pipeline, color: Vec4) {
        let bytes: Vec<u8> = color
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
                crate::gpu::descriptors::STAGES,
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

/// How far in front of a view's clip plane geometry still counts as lying in
/// it, in scene units.
const IN_PLANE: f32 = 1e-4;

/// Whether all of `bounds` lies where `plane` · (p, 1) < 0 (clipped away) or
/// in the plane itself. A mirror's view starts at the mirror: what lies in
/// its plane, such as the other face of a double-sided mirror, cannot be seen
/// in it, yet would pass the clip test and cover the whole reflection.
fn behind(plane: Vec4, bounds: (Vec3, Vec3)) -> bool {
    all_below(plane, bounds, IN_PLANE)
}

/// Whether all of `bounds` lies strictly where `plane` · (p, 1) < 0, so that
/// the clip distance every vertex program computes from the real position
/// discards it whatever the program does with it.
pub fn wholly_clipped(plane: Vec4, bounds: (Vec3, Vec3)) -> bool {
    all_below(plane, bounds, 0.0)
}

fn all_below(plane: Vec4, bounds: (Vec3, Vec3), level: f32) -> bool {
    portal::corners(bounds)
        .iter()
        .all(|c| plane.dot(c.extend(1.0)) < level)
}
