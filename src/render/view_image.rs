//! An offscreen image of one virtual scene: what the `texture` mirror and
//! planar refraction draw a portal's view into before the main pass. Both
//! surfaces read it only at their own window position (scaled to the
//! image), so only the part of it under the portal's screen bounds is drawn.

use std::sync::Arc;

use ash::vk;
use glam::Vec3;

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
    /// scope. `node` is one the camera sees: only the part of the image its
    /// portal's surface can read (`read_rect`) is drawn, and where that is
    /// small only that part cleared; the rest keeps what it held.
    pub fn record(&self, frame: &Frame, node: &PathNode) {
        let extent = self.color.desc().extent;
        let scissor = frame
            .portal(node)
            .and_then(|p| read_rect(frame, p.bounds, extent))
            // A render area may not be empty: an empty one draws the whole image.
            .filter(|r| r.extent.width > 0 && r.extent.height > 0);
        // The clears are cut to the scissor only where it is small: lavapipe
        // clears a whole image fast, in its rasterizer threads, and a part of
        // one much more slowly per pixel. Measured at 1280×720 (texture
        // mirrors' images): a third of the image cleared alone, 11.7–12.5 ms
        // against 9.4–9.7 for the whole; a fifth, 1.9–2.5 against 3.9.
        let area = scissor.filter(|r| {
            4 * u64::from(r.extent.width) * u64::from(r.extent.height)
                <= u64::from(extent.width) * u64::from(extent.height)
        });
        let rec = Recorder {
            extent,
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

/// The part of an image of size `image` a surface with world `bounds`,
/// seen by the camera, can read at its window position: its screen bounds
/// (`Recorder::narrowed_to`, a pixel wider than its projected corners),
/// scaled to the image, two texels wider each way for a bilinear lookup;
/// `None` (all of it) where the bounds cannot be known from the corners.
fn read_rect(frame: &Frame, bounds: (Vec3, Vec3), image: vk::Extent2D) -> Option<vk::Rect2D> {
    let screen = frame.rec.narrowed_to(&frame.camera.view, bounds).scissor?;
    Some(scaled(screen, frame.rec.extent, image))
}

/// `rect` of an image of size `from`, scaled to one of size `to`, two
/// pixels wider each way, within `to`.
fn scaled(rect: vk::Rect2D, from: vk::Extent2D, to: vk::Extent2D) -> vk::Rect2D {
    let span = |start: i32, len: u32, from: u32, to: u32| {
        let scale = |v: i64| v as f64 * f64::from(to) / f64::from(from.max(1));
        let lo = scale(i64::from(start)).floor() as i64 - 2;
        let hi = scale(i64::from(start) + i64::from(len)).ceil() as i64 + 2;
        let (lo, hi) = (lo.clamp(0, i64::from(to)), hi.clamp(0, i64::from(to)));
        (lo as i32, (hi - lo) as u32)
    };
    let (x, width) = span(rect.offset.x, rect.extent.width, from.width, to.width);
    let (y, height) = span(rect.offset.y, rect.extent.height, from.height, to.height);
    vk::Rect2D {
        offset: vk::Offset2D { x, y },
        extent: vk::Extent2D { width, height },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x: i32, y: i32, width: u32, height: u32) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D { x, y },
            extent: vk::Extent2D { width, height },
        }
    }

    fn size(width: u32, height: u32) -> vk::Extent2D {
        vk::Extent2D { width, height }
    }

    #[test]
    fn a_read_rect_is_the_scaled_bounds_two_texels_wider_within_the_image() {
        let frame = size(320, 180);
        // Same size: two pixels more each way.
        assert_eq!(
            scaled(rect(10, 20, 30, 40), frame, frame),
            rect(8, 18, 34, 44)
        );
        // At the image's edges it stops there.
        assert_eq!(
            scaled(rect(0, 1, 320, 179), frame, frame),
            rect(0, 0, 320, 180)
        );
        // Into a square of 97: x by 97/320, y by 97/180, rounded outwards
        // (30.3..60.9 to 30..61, 26.9..59.3 to 26..60), then two more each way.
        let r = scaled(rect(100, 50, 101, 60), frame, size(97, 97));
        assert_eq!(r, rect(28, 24, 35, 38));
        // Both texels a bilinear lookup at a pixel centre inside the
        // bounds reads lie in it, along x and along y.
        let axes = [
            (100..201, 320.0, r.offset.x, r.extent.width),
            (50..110, 180.0, r.offset.y, r.extent.height),
        ];
        for (pixels, from, first, len) in axes {
            for p in pixels {
                let t = ((f64::from(p) + 0.5) / from * 97.0 - 0.5).floor() as i32;
                assert!(
                    t >= first && t + 1 < first + len as i32,
                    "pixel {p} of {from}: texel {t}"
                );
            }
        }
    }
}
