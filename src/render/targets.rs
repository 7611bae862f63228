//! The images one frame renders into, and the buffer it is read back through.

use std::sync::Arc;

use ash::vk;

use super::encode::Encoder;
use crate::error::Result;
use crate::gpu::descriptors::DescriptorSet;
use crate::gpu::{readback, Buffer, Context, Image, ImageDesc};

/// Attachments of one size: linear HDR colour and depth-stencil for the passes,
/// the 8-bit output the encode pass writes, and a readback buffer.
pub struct FrameTargets {
    /// Linear colour every pass draws and blends into.
    pub hdr: Image,
    /// Depth and 8-bit stencil.
    pub depth: Image,
    /// 8-bit sRGB-encoded result.
    pub output: Image,
    /// Host-visible copy of `output`.
    pub readback: Buffer,
    /// The encode pass's view of `hdr`.
    pub encode_set: DescriptorSet,
}

impl FrameTargets {
    /// Targets of `width` × `height`.
    pub fn new(
        ctx: &Arc<Context>,
        encoder: &Encoder,
        width: u32,
        height: u32,
    ) -> Result<FrameTargets> {
        let hdr = Image::new(
            ctx,
            "frame hdr",
            ImageDesc::hdr_target(width, height, ctx.hdr_format()),
        )?;
        let depth = Image::new(
            ctx,
            "frame depth",
            ImageDesc::depth_stencil(width, height, ctx.depth_format()),
        )?;
        let output = Image::new(ctx, "frame output", ImageDesc::output_target(width, height))?;
        let readback = readback::readback_buffer(ctx, &output)?;
        let encode_set = encoder.bind(&hdr)?;
        Ok(FrameTargets {
            hdr,
            depth,
            output,
            readback,
            encode_set,
        })
    }

    /// Their size.
    pub fn extent(&self) -> vk::Extent2D {
        self.hdr.desc().extent
    }
}
