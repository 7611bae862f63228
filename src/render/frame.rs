//! One frame, step by step: mirror images, mirror regions, the real scene,
//! the sRGB encode and the copy back.

use ash::vk;
use glam::Vec3;

use super::draw::{Recorder, View};
use super::state::{Depth, Stencil};
use super::targets::FrameTargets;
use super::techniques::{stencil, stencil_erase, texture, Mirror};
use super::Renderer;
use crate::gpu::commands::{transition, Transition};
use crate::gpu::{readback, Image};
use crate::scene::ReflectTechnique;

impl Renderer {
    pub(super) fn record_frame(&self, cmd: vk::CommandBuffer, targets: &FrameTargets) {
        let device = self.ctx.device();
        let extent = targets.extent();
        let view = View::camera(&self.camera, extent.width as f32 / extent.height as f32);
        let mirrors = self.mirrors_to_draw(&view);
        let rec = Recorder {
            device,
            cmd,
            resources: &self.resources,
            pipelines: &self.pipelines,
            extent,
        };
        // 1. Each texture mirror's virtual scene, into its own image.
        for (mirror, virtual_view) in &mirrors {
            let Some(target) = targets.mirror(mirror.object) else {
                continue;
            };
            let offscreen = Recorder {
                extent: target.color.desc().extent,
                ..rec
            };
            texture::record_virtual(&offscreen, target, mirror, virtual_view, self.background);
        }
        // 2. The main pass: clear to the background, far depth, stencil 0.
        attachments_writable(device, cmd, targets);
        begin_rendering(device, cmd, &targets.hdr, &targets.depth, self.background);
        // 3. Stencil mirrors, nearest first, each finishing its region.
        for (mirror, virtual_view) in &mirrors {
            match mirror.technique {
                ReflectTechnique::Stencil => stencil::record(&rec, mirror, &view, virtual_view),
                ReflectTechnique::StencilErase => {
                    stencil_erase::record(&rec, mirror, &view, virtual_view, self.background)
                }
                _ => {}
            }
        }
        // 4. The real scene, opaque, through the main camera: everything but the
        //    finished stencil mirrors; texture mirrors look up their images.
        rec.state(view.front_face, Depth::OPAQUE, Stencil::OFF);
        let finished = |o: usize| {
            mirrors
                .iter()
                .any(|(m, _)| m.object == o && m.technique != ReflectTechnique::Texture)
        };
        let textured =
            |o: usize| targets.mirror(o).is_some() && mirrors.iter().any(|(m, _)| m.object == o);
        rec.draw_scene(&view, |o| !finished(o) && !textured(o));
        for (mirror, _) in &mirrors {
            if let Some(target) = targets.mirror(mirror.object) {
                texture::draw_surface(&rec, target, mirror, &view);
            }
        }
        // SAFETY: rendering began in begin_rendering.
        unsafe { device.cmd_end_rendering(cmd) };
        // 5. Linear HDR to exact 8-bit sRGB, then back to the host.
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

    /// The mirrors whose reflections this frame draws, nearest first (so that
    /// where two overlap on screen the nearer one finishes its region first),
    /// each with the view of its virtual scene. None when `bounces` is 0: then
    /// mirrors show their local colour only. Mirrors seen from behind or outside
    /// the view cost nothing.
    fn mirrors_to_draw(&self, view: &View) -> Vec<(Mirror, View)> {
        if self.bounces == 0 {
            return Vec::new();
        }
        let mut mirrors: Vec<Mirror> = self
            .mirrors
            .iter()
            .filter(|m| m.visible(view))
            .copied()
            .collect();
        let distance = |m: &Mirror| ((m.bounds.0 + m.bounds.1) * 0.5 - view.eye).length();
        mirrors.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
        mirrors
            .into_iter()
            .map(|m| {
                let mut virtual_view = view.reflected(m.point, m.normal);
                if !self.corrections.clip_plane {
                    virtual_view.clip_plane = super::NO_CLIP;
                }
                if !self.corrections.flip_winding {
                    virtual_view.front_face = view.front_face;
                }
                (m, virtual_view)
            })
            .collect()
    }
}

/// The main pass's attachments, from "don't care" to writable.
fn attachments_writable(device: &ash::Device, cmd: vk::CommandBuffer, targets: &FrameTargets) {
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
}

/// Begins dynamic rendering into `color` and `depth` (depth + stencil), cleared
/// to the linear `background`, far depth and stencil 0.
pub fn begin_rendering(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    color: &Image,
    depth: &Image,
    background: Vec3,
) {
    let bg = background;
    let color_attachment = [vk::RenderingAttachmentInfo::default()
        .image_view(color.view())
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [bg.x, bg.y, bg.z, 1.0],
            },
        })];
    let depth_attachment = vk::RenderingAttachmentInfo::default()
        .image_view(depth.view())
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
            extent: color.desc().extent,
        })
        .layer_count(1)
        .color_attachments(&color_attachment)
        .depth_attachment(&depth_attachment)
        .stencil_attachment(&depth_attachment);
    // SAFETY: cmd is recording; the attachments are in the layouts named above.
    unsafe { device.cmd_begin_rendering(cmd, &info) };
}
