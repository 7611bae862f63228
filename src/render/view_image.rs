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

    /// The image's size.
    pub fn extent(&self) -> vk::Extent2D {
        self.color.desc().extent
    }

    /// Renders what `node`'s view sees (with the portals of its subtree, by
    /// the stencil recursion) into the image, cleared to the background
    /// first, and leaves the colour ready for sampling. Outside a rendering
    /// scope. With a `scissor`, only that part of the image is drawn, and
    /// where it is small only that part cleared (the rest keeps what it
    /// held): for a reader that reads nothing else.
    pub fn record(&self, frame: &Frame, node: &PathNode, scissor: Option<vk::Rect2D>) {
        // A render area may not be empty: an empty one draws the whole image.
        let scissor = scissor.filter(|r| r.extent.width > 0 && r.extent.height > 0);
        // The clears are cut to the scissor only where it is small: lavapipe
        // clears a whole image fast, in its rasterizer threads, and a part of
        // one much more slowly per pixel. Measured at 1280×720 (texture
        // mirrors' images): a third of the image cleared alone, 11.7–12.5 ms
        // against 9.4–9.7 for the whole; a fifth, 1.9–2.5 against 3.9.
        let area = scissor.filter(|r| {
            let e = self.color.desc().extent;
            4 * u64::from(r.extent.width) * u64::from(r.extent.height)
                <= u64::from(e.width) * u64::from(e.height)
        });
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
            area,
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
