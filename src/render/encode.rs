//! The final pass: linear HDR colour to 8-bit sRGB, rounded exactly as the
//! reference ray tracer rounds, by a table lookup ([`super::srgb`]; see
//! `shaders/include/encode.glsl` for why the driver's sRGB formats are not
//! used).
//!
//! Only pixels where something was drawn are encoded: the pass tests the
//! frame's depth, and everywhere it is still at the far plane (the clear, or
//! a region reset to the background) the output is cleared to the encoded
//! background instead. Every draw of the main pass that writes colour also
//! writes depth, and the only colour written at the far plane is the
//! background itself, so this is the same image for a fraction of the cost
//! where the background shows (the encode pass is most of an empty frame's
//! time on lavapipe). The encoded background itself comes from the pass,
//! run once on a 1×1 image ([`Encoder::encode_on_device`]), so it is exactly
//! what the pass would have written.

use std::sync::Arc;

use ash::vk;

use glam::Vec4;

use super::state::{self, Depth, Stencil};
use crate::error::{Error, Result};
use crate::gpu::buffer::{Buffer, TexelView};
use crate::gpu::commands::{submit_once, transition, Transition};
use crate::gpu::descriptors::{DescriptorSet, SetLayout};
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::rendering::{
    self, AttachmentSet, ColorAttachment, ColorLoad, DepthAttachment, DepthLoad,
};
use crate::gpu::shaders::spirv;
use crate::gpu::{readback, Context, Image, ImageDesc};

/// Where the encode pass runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coverage {
    /// Every pixel.
    All,
    /// Only where the depth is nearer than the far plane, within `rect`;
    /// elsewhere the output is cleared to `clear` (the encoded background,
    /// each channel k / 255).
    Drawn {
        /// What the pixels nothing was drawn on get.
        clear: [f32; 4],
        /// Where anything can have been drawn (`screen::drawn_rect`).
        rect: vk::Rect2D,
    },
}

/// Depth tested but not written, passing where the stored depth is nearer
/// than the full-screen triangle's (at the far plane): where something was drawn.
const DRAWN: Depth = Depth {
    test: true,
    write: false,
    compare: vk::CompareOp::GREATER,
};

/// The encode pipeline, built once per renderer.
pub struct Encoder {
    ctx: Arc<Context>,
    set_layout: SetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
    /// The encode table (`srgb::table`), as the pass reads it; `_table`
    /// holds its memory.
    steps: TexelView,
    _table: Buffer,
}

impl Encoder {
    /// Builds the pipeline for an output image of `output_format`, with the
    /// frame's depth-stencil attachment of `depth_format`.
    pub fn new(
        ctx: &Arc<Context>,
        output_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Encoder> {
        let set_layout = SetLayout::new(
            ctx,
            &[
                (vk::DescriptorType::STORAGE_IMAGE, 1),
                (vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 1),
            ],
        )?;
        let table = Buffer::with_data(
            ctx,
            "sRGB encode table",
            &super::srgb::table_bytes(),
            vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
        )?;
        let steps = TexelView::new(ctx, &table, vk::Format::R32_UINT)?;
        // The shader names the HDR target's format (a storage image's
        // format qualifier): RGBA32F, or RGBA16F where measured.
        let fragment = if ctx.hdr_format() == vk::Format::R16G16B16A16_SFLOAT {
            spirv::BASE_ENCODE_RGBA16F_FRAG
        } else {
            spirv::BASE_ENCODE_FRAG
        };
        let layout = PipelineLayout::new(ctx, &[&set_layout], 4)?;
        let pipeline = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                vertex: spirv::BASE_FULLSCREEN_VERT,
                fragment,
                vertices: None,
                color_formats: &[output_format],
                depth_format: Some(depth_format),
                color_write: true,
                blend: Blend::Off,
                per_attachment: &[],
                view_mask: 0,
                constants: &[],
            },
        )?;
        Ok(Encoder {
            ctx: ctx.clone(),
            set_layout,
            layout,
            pipeline,
            steps,
            _table: table,
        })
    }

    /// A descriptor set that reads `hdr` (made with
    /// [`ImageDesc::frame_hdr_target`], read in the GENERAL layout).
    pub fn bind(&self, hdr: &Image) -> Result<DescriptorSet> {
        let set = DescriptorSet::new(&self.ctx, &self.set_layout)?;
        set.write_storage_image(0, hdr.view());
        set.write_texel_buffer(1, self.steps.handle());
        Ok(set)
    }

    /// Records the pass into `output` (in COLOR_ATTACHMENT_OPTIMAL), reading
    /// through `set`, over the pixels `coverage` says; `depth` is the
    /// frame's depth-stencil image (in DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    /// its writes made visible to fragment tests).
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        set: &DescriptorSet,
        output: &Image,
        depth: &Image,
        coverage: Coverage,
    ) {
        let device = self.ctx.device();
        let extent = output.desc().extent;
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        };
        let (load, depth_state, scissor) = match coverage {
            Coverage::All => (ColorLoad::Discard, Depth::OFF, area),
            Coverage::Drawn { clear, rect } => (ColorLoad::Clear(clear), DRAWN, rect),
        };
        let colors = [ColorAttachment::new(output.view(), load)];
        let depth_attachment = DepthAttachment {
            view: depth.view(),
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            load: DepthLoad::Keep,
            store: false,
            stencil: true,
        };
        let set_of = AttachmentSet::new(extent, &colors).with_depth(depth_attachment);
        rendering::begin_rendering(device, cmd, &set_of);
        state::record(
            device,
            cmd,
            area,
            scissor,
            vk::FrontFace::COUNTER_CLOCKWISE,
            depth_state,
            Stencil::OFF,
        );
        // SAFETY: the pipeline matches this rendering scope; the set matches its layout.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.handle());
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.handle(),
                0,
                &[set.handle()],
                &[],
            );
            // The full-screen triangle winds clockwise under the flipped viewport; never cull it.
            device.cmd_set_cull_mode(cmd, vk::CullModeFlags::NONE);
            device.cmd_draw(cmd, 3, 1, 0, 0);
            device.cmd_end_rendering(cmd);
        }
    }
}

impl Encoder {
    /// The output the pass writes for a pixel of linear colour `color`, as
    /// the clear value of an 8-bit UNORM image (each channel k / 255): run
    /// through the pass itself on a 1×1 image cleared to `color`, so that
    /// it is exactly what the pass computes on this device.
    pub fn encode_on_device(&self, color: Vec4) -> Result<[f32; 4]> {
        let ctx = &self.ctx;
        let hdr = Image::new(
            ctx,
            "encode probe hdr",
            ImageDesc::frame_hdr_target(1, 1, ctx.hdr_format()),
        )?;
        let depth = Image::new(
            ctx,
            "encode probe depth",
            ImageDesc::depth_stencil(1, 1, ctx.depth_format()),
        )?;
        let output = Image::new(ctx, "encode probe output", ImageDesc::output_target(1, 1))?;
        let buffer = readback::readback_buffer(ctx, &output)?;
        let set = self.bind(&hdr)?;
        submit_once(ctx, "encoding the background", |cmd| {
            let device = ctx.device();
            super::frame::attachments_writable(device, cmd, [&hdr, &output, &depth]);
            super::begin_rendering(device, cmd, &hdr, &depth, color, super::Scope::Image, None);
            rendering::end_rendering(device, cmd);
            let range = hdr.desc().full_range();
            transition(
                device,
                cmd,
                hdr.handle(),
                range,
                Transition::COLOR_ATTACHMENT_TO_STORAGE_READ,
            );
            self.record(cmd, &set, &output, &depth, Coverage::All);
            let range = output.desc().full_range();
            transition(
                device,
                cmd,
                output.handle(),
                range,
                Transition::OUTPUT_TO_TRANSFER,
            );
            readback::record_copy(device, cmd, &output, &buffer);
            Ok(())
        })?;
        let bytes = buffer.read()?;
        let texel: [u8; 4] =
            bytes
                .get(..4)
                .and_then(|b| b.try_into().ok())
                .ok_or(Error::Vulkan {
                    context: "reading back the encoded background",
                    result: vk::Result::ERROR_UNKNOWN,
                })?;
        Ok(texel.map(|k| f32::from(k) / 255.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::color::linear_to_srgb;
    use crate::render::srgb::first_where;

    /// The pass on the device rounds as the reference does: on both sides
    /// of every step of the code (the first value of each code and the
    /// value just below it, on the grid of the HDR target's format), and
    /// for values outside [0, 1].
    #[test]
    fn the_pass_encodes_as_the_reference_at_every_step() {
        let Some(ctx) = crate::gpu::context::validated_test_context() else {
            return;
        };
        let counts = ctx.validation();
        let encoder = Encoder::new(
            &ctx,
            ImageDesc::output_target(1, 1).format,
            ctx.depth_format(),
        )
        .unwrap();
        // A half float is a float with the low 13 bits of its mantissa
        // clear (every step lies above the smallest normal half).
        let grid = if ctx.hdr_format() == vk::Format::R16G16B16A16_SFLOAT {
            1 << 13
        } else {
            1
        };
        let mut values = vec![
            -1.0,
            -0.0,
            0.0,
            f32::MIN_POSITIVE / 2.0,
            1e-5,
            1.0,
            1.5,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
        ];
        for code in 1..=255u8 {
            // The first value on the grid that encodes to `code` or more,
            // found from linear_to_srgb itself (not from the table).
            let at = |k: u32| f32::from_bits(k * grid);
            let up = first_where(0, 1.0f32.to_bits() / grid, |k| {
                linear_to_srgb(at(k)) >= code
            });
            values.extend([at(up - 1), at(up)]);
        }
        for rgb in values.chunks(3) {
            let c: [f32; 3] = std::array::from_fn(|k| rgb.get(k).copied().unwrap_or(0.0));
            let got = encoder
                .encode_on_device(Vec4::new(c[0], c[1], c[2], 1.0))
                .unwrap();
            for (value, code) in c.into_iter().zip(got) {
                let code = (code * 255.0).round() as u8;
                assert_eq!(code, linear_to_srgb(value), "{value:e}");
            }
        }
        drop((encoder, ctx));
        assert_eq!(counts.total(), 0, "validation messages");
    }
}
