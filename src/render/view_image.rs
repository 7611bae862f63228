//! An offscreen image of one virtual scene: what the `texture` mirror and
//! planar refraction draw a portal's view into before the main pass.

use std::sync::Arc;

use ash::vk;

use super::techniques::interreflection::draw_region;
use super::techniques::Frame;
use crate::error::Result;
use crate::gpu::commands::{transition, Transition};
use crate::gpu::{Context, Image, ImageDesc};
use crate::render::draw::Recorder;
use crate::render::paths::PathNode;

/// Linear colour and depth-stencil of one view.
pub struct ViewImage {
    /// The virtual scene's linear colour (sampled afterwards).
    pub color: Image,
    /// Its depth and stencil.
    pub depth: Image,
}

impl ViewImage {
    /// An image of `width` × `height`.
    pub fn new(ctx: &Arc<Context>, name: &str, width: u32, height: u32) -> Result<ViewImage> {
        Ok(ViewImage {
            color: Image::new(
                ctx,
                name,
                ImageDesc::hdr_target(width, height, ctx.hdr_format()),
            )?,
            depth: Image::new(
                ctx,
                name,
                ImageDesc::depth_stencil(width, height, ctx.depth_format()),
            )?,
        })
    }

    /// Renders what `node`'s view sees (with the portals of its subtree, by
    /// the stencil recursion) into the image, cleared to the background
    /// first, and leaves the colour ready for sampling. Outside a rendering
    /// scope. With a `scissor`, only that part of the image is cleared and
    /// drawn (the rest keeps what it held): for a reader that reads nothing
    /// else.
    pub fn record(&self, frame: &Frame, node: &PathNode, scissor: Option<vk::Rect2D>) {
        let rec = Recorder {
            extent: self.color.desc().extent,
            scissor,
            ..frame.rec
        };
        let (device, cmd) = (rec.device, rec.cmd);
        let color = (self.color.handle(), self.color.desc().full_range());
        transition(device, cmd, color.0, color.1, Transition::COLOR_ATTACHMENT);
        let depth = (self.depth.handle(), self.depth.desc().full_range());
        transition(
            device,
            cmd,
            depth.0,
            depth.1,
            Transition::DEPTH_STENCIL_ATTACHMENT,
        );
        crate::render::begin_rendering(
            device,
            cmd,
            &self.color,
            &self.depth,
            frame.background,
            crate::render::Scope::Image,
            scissor,
        );
        draw_region(&Frame { rec, ..*frame }, node, 0, None);
        // SAFETY: rendering began above.
        unsafe { device.cmd_end_rendering(cmd) };
        transition(
            device,
            cmd,
            color.0,
            color.1,
            Transition::COLOR_ATTACHMENT_TO_SAMPLED,
        );
    }
}
