//! One frame, step by step: mirror images, mirror regions, the real scene,
//! the sRGB encode and the copy back.

use std::cell::{Cell, RefCell};

use ash::vk;
use glam::Vec3;

use super::draw::{Recorder, View};
use super::state::{Depth, Stencil};
use super::targets::FrameTargets;
use super::techniques::interreflection::{Exclusions, FrameStats, Paths, MAX_PATHS};
use super::techniques::{stencil_erase, texture};
use super::Renderer;
use crate::error::{Error, Result};
use crate::gpu::commands::{transition, Transition};
use crate::gpu::{readback, Image};
use crate::scene::ReflectTechnique;

impl Renderer {
    /// Records a whole frame; with `readback`, also the copy to the host buffer
    /// (else the output is left in TRANSFER_SRC_OPTIMAL for a blit).
    pub(super) fn record_frame(
        &self,
        cmd: vk::CommandBuffer,
        targets: &FrameTargets,
        readback: bool,
    ) -> Result<FrameStats> {
        let device = self.ctx.device();
        let extent = targets.extent();
        let view = View::camera(&self.camera, extent.width as f32 / extent.height as f32);
        let stats = RefCell::new(FrameStats::default());
        let draws = Cell::new(0);
        let paths = Paths {
            mirrors: &self.mirrors,
            background: self.background,
            corrections: self.corrections,
            stats: &stats,
        };
        let rec = Recorder {
            device,
            cmd,
            resources: &self.resources,
            pipelines: &self.pipelines,
            extent,
            draws: &draws,
        };
        let bounces = self.bounces;
        let planned = paths.plan(&view, None, bounces, MAX_PATHS);
        if planned > MAX_PATHS {
            return Err(Error::Usage(format!(
                "bounces = {bounces}: the mirrors in view make more than {MAX_PATHS} mirror paths per frame \
                 (the count grows exponentially when three or more mirrors see each other); lower the bounces"
            )));
        }
        // The mirrors the camera sees, nearest first; none at bounces = 0 (then
        // mirrors show their local colour only).
        let top = if bounces == 0 {
            Vec::new()
        } else {
            paths.children(&view, None, |_| true)
        };
        // `stencil-erase` has one bounce; deeper, its mirrors recurse like `stencil` ones.
        let erased = |o: usize| {
            bounces == 1
                && top
                    .iter()
                    .any(|(m, _)| m.object == o && m.technique == ReflectTechnique::StencilErase)
        };
        let textured =
            |o: usize| targets.mirror(o).is_some() && top.iter().any(|(m, _)| m.object == o);
        let timer = targets.timer.as_ref();
        targets.timed.set(timer.is_some());
        if let Some(t) = timer {
            t.start(cmd);
        }
        // 1. Each texture mirror's virtual scene, into its own image.
        for (mirror, virtual_view) in &top {
            if let Some(target) = targets.mirror(mirror.object) {
                let offscreen = Recorder {
                    extent: target.color.desc().extent,
                    ..rec
                };
                texture::record_virtual(
                    &offscreen,
                    &paths,
                    target,
                    mirror,
                    virtual_view,
                    bounces - 1,
                );
            }
        }
        if let Some(t) = timer {
            t.end_of(cmd, 0);
        }
        // 2. The main pass: clear to the background, far depth, stencil 0.
        attachments_writable(device, cmd, targets);
        begin_rendering(device, cmd, &targets.hdr, &targets.depth, self.background);
        // 3. `stencil-erase` mirrors, nearest first, each finishing its region
        //    (they need the untouched image around them, so they go first).
        for (mirror, virtual_view) in top.iter().filter(|(m, _)| erased(m.object)) {
            paths.count_path(1);
            stencil_erase::record(&rec, mirror, &view, virtual_view, self.background);
        }
        // 4. The real scene through the main camera, with the reflections of the
        //    `stencil` mirrors it contains, recursively.
        let skip = Exclusions {
            finished: &erased,
            custom: &textured,
        };
        paths.draw_region(&rec, &view, None, 0, 0, bounces, skip);
        // 5. Texture mirrors, each looking up its image.
        rec.state(view.front_face, Depth::OPAQUE, Stencil::OFF);
        for (mirror, _) in &top {
            if let Some(target) = targets.mirror(mirror.object) {
                texture::draw_surface(&rec, target, mirror, &view);
            }
        }
        // SAFETY: rendering began in begin_rendering.
        unsafe { device.cmd_end_rendering(cmd) };
        if let Some(t) = timer {
            t.end_of(cmd, 1);
        }
        // 6. Linear HDR to exact 8-bit sRGB, then back to the host.
        let hdr = (targets.hdr.handle(), targets.hdr.desc().full_range());
        transition(
            device,
            cmd,
            hdr.0,
            hdr.1,
            Transition::COLOR_ATTACHMENT_TO_SAMPLED,
        );
        self.encoder
            .record(cmd, &targets.encode_set, &targets.output);
        if let Some(t) = timer {
            t.end_of(cmd, 2);
        }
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
                // A copy back to the host, or the viewer's blit to the swapchain.
                dst_stage: vk::PipelineStageFlags2::COPY | vk::PipelineStageFlags2::BLIT,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
            },
        );
        if readback {
            readback::record_copy(device, cmd, &targets.output, &targets.readback);
        }
        let mut stats = stats.into_inner();
        stats.draws = draws.get();
        Ok(stats)
    }
}

/// The main pass's attachments, from "don't care" to writable.
fn attachments_writable(device: &ash::Device, cmd: vk::CommandBuffer, targets: &FrameTargets) {
    for image in [&targets.hdr, &targets.output] {
        transition(
            device,
            cmd,
            image.handle(),
            image.desc().full_range(),
            Transition::COLOR_ATTACHMENT,
        );
    }
    let depth = &targets.depth;
    transition(
        device,
        cmd,
        depth.handle(),
        depth.desc().full_range(),
        Transition::DEPTH_STENCIL_ATTACHMENT,
    );
}

/// Begins dynamic rendering into one colour attachment `view` (in
/// COLOR_ATTACHMENT_OPTIMAL) of `extent`, without depth: full-screen passes
/// and overlays.
pub fn begin_color_rendering(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    view: vk::ImageView,
    extent: vk::Extent2D,
    load: vk::AttachmentLoadOp,
) {
    let color = [vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(load)
        .store_op(vk::AttachmentStoreOp::STORE)];
    let info = vk::RenderingInfo::default()
        .render_area(vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        })
        .layer_count(1)
        .color_attachments(&color);
    // SAFETY: cmd is recording; the caller has the view's image in the named layout.
    unsafe { device.cmd_begin_rendering(cmd, &info) };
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
