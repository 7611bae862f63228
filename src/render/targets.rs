//! The images one frame renders into, and the buffer it is read back through.

use std::sync::Arc;

use ash::vk;

use std::cell::Cell;

use super::encode::Encoder;
use super::pipelines::Pipelines;
use super::techniques::texture::MirrorTarget;
use super::techniques::Mirror;
use super::timing::PassTimer;
use crate::error::Result;
use crate::gpu::descriptors::DescriptorSet;
use crate::gpu::{readback, Buffer, Context, Image, ImageDesc};
use crate::scene::ReflectTechnique;

/// Attachments of one size: linear HDR colour and depth-stencil for the passes,
/// the 8-bit output the encode pass writes, a readback buffer, and the images
/// of texture mirrors.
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
    /// One image per texture mirror, in `mirrors` order.
    pub mirrors: Vec<MirrorTarget>,
    /// GPU timestamps of the passes (when the queue supports them).
    pub timer: Option<PassTimer>,
    /// Whether `timer` holds a recorded frame.
    pub timed: Cell<bool>,
}

impl FrameTargets {
    /// Targets of `width` × `height`. Texture mirrors get an image of
    /// `reflect.resolution` squared, else of the frame size.
    pub fn new(
        ctx: &Arc<Context>,
        encoder: &Encoder,
        pipelines: &Pipelines,
        mirrors: &[Mirror],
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
        let mirrors = mirrors
            .iter()
            .filter(|m| m.technique == ReflectTechnique::Texture)
            .map(|m| {
                let (w, h) = m.resolution.map_or((width, height), |r| (r, r));
                MirrorTarget::new(ctx, pipelines, m.object, w, h)
            })
            .collect::<Result<Vec<_>>>()?;
        let timer = PassTimer::new(ctx)?;
        Ok(FrameTargets {
            hdr,
            depth,
            output,
            readback,
            encode_set,
            mirrors,
            timer,
            timed: Cell::new(false),
        })
    }

    /// The image of texture mirror `object`, if it is one.
    pub fn mirror(&self, object: usize) -> Option<&MirrorTarget> {
        self.mirrors.iter().find(|t| t.object == object)
    }

    /// Their size.
    pub fn extent(&self) -> vk::Extent2D {
        self.hdr.desc().extent
    }
}
