//! The final pass: linear HDR colour to exact 8-bit sRGB (see
//! `shaders/base/encode.frag` for why the driver's sRGB formats are not used).

use std::sync::Arc;

use ash::vk;

use super::state::{self, Depth, Stencil};
use crate::error::Result;
use crate::gpu::descriptors::{DescriptorSet, SetLayout};
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::rendering::{self, AttachmentSet, ColorAttachment, ColorLoad};
use crate::gpu::shaders::spirv;
use crate::gpu::{Context, Image, Sampler};

/// The encode pipeline, built once per renderer.
pub struct Encoder {
    ctx: Arc<Context>,
    set_layout: SetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
    sampler: Sampler,
}

impl Encoder {
    /// Builds the pipeline for an output image of `output_format`.
    pub fn new(ctx: &Arc<Context>, output_format: vk::Format) -> Result<Encoder> {
        let set_layout = SetLayout::new(ctx, &[(vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1)])?;
        let layout = PipelineLayout::new(ctx, &[&set_layout], 4)?;
        let pipeline = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                vertex: spirv::BASE_FULLSCREEN_VERT,
                fragment: spirv::BASE_ENCODE_FRAG,
                vertices: None,
                color_formats: &[output_format],
                depth_format: None,
                color_write: true,
                blend: Blend::Off,
                per_attachment: &[],
                view_mask: 0,
            },
        )?;
        Ok(Encoder {
            ctx: ctx.clone(),
            set_layout,
            layout,
            pipeline,
            sampler: Sampler::nearest_clamp(ctx)?,
        })
    }

    /// A descriptor set that reads `hdr` (in SHADER_READ_ONLY_OPTIMAL).
    pub fn bind(&self, hdr: &Image) -> Result<DescriptorSet> {
        let set = DescriptorSet::new(&self.ctx, &self.set_layout)?;
        set.write_textures(0, self.sampler.handle(), &[hdr.view()]);
        Ok(set)
    }

    /// Records the pass into `output` (in COLOR_ATTACHMENT_OPTIMAL), reading through `set`.
    pub fn record(&self, cmd: vk::CommandBuffer, set: &DescriptorSet, output: &Image) {
        let device = self.ctx.device();
        let extent = output.desc().extent;
        let colors = [ColorAttachment::new(output.view(), ColorLoad::Discard)];
        rendering::begin_rendering(device, cmd, &AttachmentSet::new(extent, &colors));
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent,
        };
        state::record(
            device,
            cmd,
            area,
            area,
            vk::FrontFace::COUNTER_CLOCKWISE,
            Depth::OFF,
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
