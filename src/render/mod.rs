//! The renderer: GPU resources built once per scene, then per frame each pass
//! records "draw the scene as seen through this transform".

mod encode;
mod gpu_data;
mod resources;
pub mod state;
mod targets;
pub mod techniques;

use std::sync::Arc;

use ash::vk;
use glam::{Mat4, Vec3};
use image::RgbImage;

use encode::Encoder;
pub use gpu_data::{Push, NO_CLIP};
use resources::SceneResources;
use state::{Depth, Stencil};
use targets::FrameTargets;

use crate::error::{Error, Result};
use crate::gpu::commands::{submit_once, transition, Transition};
use crate::gpu::validation::validation_requested_by_env;
use crate::gpu::{readback, Context, ContextOptions, ImageDesc, ValidationCounts};
use crate::scene::{Camera, Scene};

/// How to create a [`Renderer`].
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Turn on the Khronos validation layer (also on when `MIRAGE_VALIDATION=1`).
    pub validation: bool,
    /// Device index or name substring (else `MIRAGE_DEVICE`, else a discrete GPU).
    pub device: Option<String>,
}

/// Renders one scene, headless, as often as asked.
pub struct Renderer {
    ctx: Arc<Context>,
    resources: SceneResources,
    encoder: Encoder,
    targets: Option<FrameTargets>,
    camera: Camera,
    background: Vec3,
    size: (u32, u32),
}

impl Renderer {
    /// Creates a Vulkan context and uploads `scene`.
    pub fn new(scene: &Scene, options: &RenderOptions) -> Result<Renderer> {
        let ctx = Context::new(&ContextOptions {
            validation: options.validation || validation_requested_by_env(),
            device: options.device.clone(),
        })?;
        Renderer::with_context(ctx, scene)
    }

    /// Uploads `scene` to an existing context.
    pub fn with_context(ctx: Arc<Context>, scene: &Scene) -> Result<Renderer> {
        let resources = SceneResources::new(&ctx, scene, ctx.hdr_format())?;
        let encoder = Encoder::new(&ctx, ImageDesc::output_target(1, 1).format)?;
        techniques::announce_fallbacks(scene);
        Ok(Renderer {
            ctx,
            resources,
            encoder,
            targets: None,
            camera: scene.camera,
            background: scene.render.background,
            size: (scene.render.width, scene.render.height),
        })
    }

    /// The Vulkan context.
    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    /// Validation message counts of this renderer's context.
    pub fn validation(&self) -> Arc<ValidationCounts> {
        self.ctx.validation()
    }

    /// Replaces the camera for later frames.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    /// Changes the output size for later frames.
    pub fn set_size(&mut self, width: u32, height: u32) {
        self.size = (width, height);
    }

    /// Renders one frame and reads it back as 8-bit sRGB.
    pub fn render(&mut self) -> Result<RgbImage> {
        let (width, height) = self.size;
        let max = self.ctx.limits().max_image_dimension2_d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::Usage(format!(
                "{width}x{height}: width and height must be between 1 and this device's maximum image size {max}"
            )));
        }
        if self
            .targets
            .as_ref()
            .is_some_and(|t| t.extent() != vk::Extent2D { width, height })
        {
            self.targets = None; // free the old size before allocating the new one
        }
        let targets = match self.targets.take() {
            Some(t) => t,
            None => FrameTargets::new(&self.ctx, &self.encoder, width, height)?,
        };
        let result = submit_once(&self.ctx, "rendering a frame", |cmd| {
            self.record_frame(cmd, &targets);
            Ok(())
        })
        .and_then(|()| read_rgb(&targets, width, height));
        self.targets = Some(targets);
        result
    }

    fn record_frame(&self, cmd: vk::CommandBuffer, targets: &FrameTargets) {
        let device = self.ctx.device();
        let extent = targets.extent();
        // 1. Attachments from "don't care" to writable.
        let color_write = Transition {
            old: vk::ImageLayout::UNDEFINED,
            new: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            // Waits for the previous frame's reads of the image (encode pass, copy).
            src_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER | vk::PipelineStageFlags2::COPY,
            src_access: vk::AccessFlags2::NONE,
            dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
                | vk::AccessFlags2::COLOR_ATTACHMENT_READ,
        };
        transition(
            device,
            cmd,
            targets.hdr.handle(),
            targets.hdr.desc().full_range(),
            color_write,
        );
        transition(
            device,
            cmd,
            targets.output.handle(),
            targets.output.desc().full_range(),
            color_write,
        );
        transition(
            device,
            cmd,
            targets.depth.handle(),
            targets.depth.desc().full_range(),
            Transition {
                old: vk::ImageLayout::UNDEFINED,
                new: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                    | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                dst_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
            },
        );
        // 2. Clear to the background, far depth, stencil 0.
        self.begin_rendering(cmd, targets);
        // 3. The real scene, opaque, through the main camera.
        state::record(
            device,
            cmd,
            extent,
            vk::FrontFace::COUNTER_CLOCKWISE,
            Depth::OPAQUE,
            Stencil::OFF,
        );
        let aspect = extent.width as f32 / extent.height as f32;
        let clip_from_world = self.camera.projection(aspect) * self.camera.view();
        self.draw_scene(cmd, clip_from_world, self.camera.eye);
        // SAFETY: rendering began in begin_rendering.
        unsafe { device.cmd_end_rendering(cmd) };
        // 4. Linear HDR to exact 8-bit sRGB.
        transition(
            device,
            cmd,
            targets.hdr.handle(),
            targets.hdr.desc().full_range(),
            Transition {
                old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                new: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                dst_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
                dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
            },
        );
        self.encoder
            .record(cmd, &targets.encode_set, &targets.output);
        // 5. Copy the output back to the host.
        transition(
            device,
            cmd,
            targets.output.handle(),
            targets.output.desc().full_range(),
            Transition {
                old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
            },
        );
        readback::record_copy(device, cmd, &targets.output, &targets.readback);
    }

    fn begin_rendering(&self, cmd: vk::CommandBuffer, targets: &FrameTargets) {
        let bg = self.background;
        let color = [vk::RenderingAttachmentInfo::default()
            .image_view(targets.hdr.view())
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            // The background is linear, like everything in the HDR target.
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue {
                    float32: [bg.x, bg.y, bg.z, 1.0],
                },
            })];
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(targets.depth.view())
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
        let info = vk::RenderingInfo::default()
            .render_area(vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: targets.extent(),
            })
            .layer_count(1)
            .color_attachments(&color)
            .depth_attachment(&depth)
            .stencil_attachment(&depth);
        // SAFETY: cmd is recording; the attachments are in the layouts named above.
        unsafe { self.ctx.device().cmd_begin_rendering(cmd, &info) };
    }

    /// Draws every object shaded, through `clip_from_world`, lit as seen from `eye`.
    fn draw_scene(&self, cmd: vk::CommandBuffer, clip_from_world: Mat4, eye: Vec3) {
        let device = self.ctx.device();
        let r = &self.resources;
        // SAFETY: cmd is recording inside a rendering scope whose formats match the pipeline.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, r.shaded.handle());
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                r.layout.handle(),
                0,
                &[r.set.handle()],
                &[],
            );
            device.cmd_bind_vertex_buffers(cmd, 0, &[r.vertices.handle()], &[0]);
            device.cmd_bind_index_buffer(cmd, r.indices.handle(), 0, vk::IndexType::UINT32);
        }
        for draw in &r.draws {
            let push = Push {
                clip_from_world,
                clip_plane: NO_CLIP,
                eye,
                material: draw.material,
            };
            // SAFETY: as above; the push block is PUSH_SIZE bytes as the layout declares.
            unsafe {
                device.cmd_push_constants(
                    cmd,
                    r.layout.handle(),
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    &push.bytes(),
                );
                device.cmd_draw_indexed(
                    cmd,
                    draw.index_count,
                    1,
                    draw.first_index,
                    draw.vertex_offset,
                    0,
                );
            }
        }
    }
}

/// The frame just rendered into `targets`, without its alpha channel.
fn read_rgb(targets: &FrameTargets, width: u32, height: u32) -> Result<RgbImage> {
    let rgba = targets.readback.read()?;
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    RgbImage::from_raw(width, height, rgb).ok_or(Error::Vulkan {
        context: "reading back a frame of the wrong size",
        result: vk::Result::ERROR_UNKNOWN,
    })
}

/// Renders `scene` once with a fresh renderer.
pub fn render_to_image(scene: &Scene, options: &RenderOptions) -> Result<RgbImage> {
    Renderer::new(scene, options)?.render()
}
