//! The images one frame renders into, and the buffer it is read back through.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu::{readback, Buffer, Context, Image, ImageDesc};

/// Colour + depth-stencil attachments of one size, and a readback buffer.
pub struct FrameTargets {
    /// 8-bit sRGB colour: the GPU encodes the linear shading result on write.
    pub color: Image,
    /// Depth and 8-bit stencil.
    pub depth: Image,
    /// Host-visible copy of `color`.
    pub readback: Buffer,
}

impl FrameTargets {
    /// Targets of `width` × `height`.
    pub fn new(ctx: &Arc<Context>, width: u32, height: u32) -> Result<FrameTargets> {
        let color = Image::new(ctx, "frame color", ImageDesc::color_target(width, height))?;
        let depth = Image::new(
            ctx,
            "frame depth",
            ImageDesc::depth_stencil(width, height, ctx.depth_format()),
        )?;
        let readback = readback::readback_buffer(ctx, &color)?;
        Ok(FrameTargets {
            color,
            depth,
            readback,
        })
    }

    /// Their size.
    pub fn extent(&self) -> vk::Extent2D {
        self.color.desc().extent
    }
}
