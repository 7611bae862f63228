//! `texture`: the virtual scene rendered into an image of its own, then mapped
//! onto the mirror with projective texture coordinates, so the mirror's outline
//! clips the reflection.

use std::any::Any;
use std::sync::Arc;

use ash::vk;

use super::{Frame, Role, Technique};
use crate::error::Result;
use crate::gpu::descriptors::{DescriptorSet, SetLayout};
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::shaders::spirv;
use crate::gpu::{Context, Sampler};
use crate::render::gpu_data::PUSH_SIZE;
use crate::render::paths::PathNode;
use crate::render::pipelines::{scene_desc, Layouts};
use crate::render::portal::Kind;
use crate::render::portal::Portal;
use crate::render::probe::Probe;
use crate::render::resources::SceneResources;
use crate::render::state::{Depth, Stencil};
use crate::render::view_image::ViewImage;
use crate::scene::ReflectTechnique;

/// The `texture` technique and its pipeline.
pub struct Texture {
    /// Set 2: the image of a mirror's virtual scene.
    reflection_set_layout: SetLayout,
    /// Set 0 scene data, set 1 the view, set 2 the reflection.
    layout: PipelineLayout,
    /// A mirror that looks up its reflection by projective texture coordinates.
    pipeline: Pipeline,
    /// Bilinear, clamped: how the mirror samples its reflection.
    sampler: Sampler,
}

/// The offscreen image one texture mirror's reflection is drawn into.
pub struct MirrorTarget {
    /// The mirror's index among the renderer's portals.
    pub portal: usize,
    /// The virtual scene.
    pub image: ViewImage,
    /// Set 2 of the mirror pipeline: the image's colour, sampled bilinearly.
    pub set: DescriptorSet,
}

/// The part of a mirror's image of size `image` its surface can read: the
/// mirror's screen bounds as the camera sees it (`Recorder::narrowed_to`,
/// a pixel wider than its projected corners), scaled to the image, two
/// texels wider each way for the bilinear lookup; `None` (all of it) where
/// the bounds cannot be known from the corners.
fn read_rect(frame: &Frame, mirror: &Portal, image: vk::Extent2D) -> Option<vk::Rect2D> {
    let screen = frame
        .rec
        .narrowed_to(&frame.camera.view, mirror.bounds)
        .scissor?;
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

/// The images of one frame slot, one per texture mirror.
struct MirrorTargets(Vec<MirrorTarget>);

impl MirrorTargets {
    fn of(targets: Option<&dyn Any>, portal: Option<usize>) -> Option<&MirrorTarget> {
        let all = targets?.downcast_ref::<MirrorTargets>()?;
        all.0.iter().find(|t| Some(t.portal) == portal)
    }
}

impl Texture {
    /// Builds the mirror pipeline.
    pub fn new(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        layouts: &Layouts,
    ) -> Result<Texture> {
        let reflection_set_layout =
            SetLayout::new(ctx, &[(vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1)])?;
        let layout = PipelineLayout::new(
            ctx,
            &[
                &resources.set_layout,
                layouts.view_set,
                &reflection_set_layout,
            ],
            PUSH_SIZE,
        )?;
        let hdr = [ctx.hdr_format()];
        let pipeline = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                vertex: spirv::TEXTURE_MIRROR_VERT,
                ..scene_desc(
                    ctx,
                    resources,
                    &hdr,
                    spirv::TEXTURE_MIRROR_FRAG,
                    true,
                    Blend::Off,
                )
            },
        )?;
        Ok(Texture {
            reflection_set_layout,
            layout,
            pipeline,
            sampler: Sampler::bilinear_clamp(ctx)?,
        })
    }

    /// An image of `width` × `height` for the mirror that is portal `portal`.
    fn target(
        &self,
        ctx: &Arc<Context>,
        portal: usize,
        width: u32,
        height: u32,
    ) -> Result<MirrorTarget> {
        let image = ViewImage::new(ctx, "mirror texture", width, height)?;
        let set = DescriptorSet::new(ctx, &self.reflection_set_layout)?;
        set.write_textures(0, self.sampler.handle(), &[image.color.view()]);
        Ok(MirrorTarget { portal, image, set })
    }
}

impl Technique for Texture {
    fn handles(&self, kind: Kind) -> bool {
        kind == Kind::Reflect(ReflectTechnique::Texture)
    }

    fn role(&self, _bounces: u32) -> Role {
        Role::Custom
    }

    /// An image of `reflect.resolution` squared per mirror, else of the frame size.
    fn targets(
        &self,
        ctx: &Arc<Context>,
        portals: &[(usize, &Portal)],
        _probes: &[(usize, &Probe)],
        extent: vk::Extent2D,
    ) -> Result<Option<Box<dyn Any>>> {
        let targets = portals
            .iter()
            .map(|&(i, p)| {
                let (w, h) = p
                    .resolution
                    .map_or((extent.width, extent.height), |r| (r, r));
                self.target(ctx, i, w, h)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Some(Box::new(MirrorTargets(targets))))
    }

    /// Step 1, before the main pass: render the virtual scene (through R,
    /// clipped to the real side of the mirror plane, winding flipped) into
    /// the mirror's image with the main camera's projection, so image and
    /// window coordinates correspond. Mirrors inside it reflect further by
    /// the stencil recursion. The image is left ready for sampling.
    fn offscreen(&self, frame: &Frame, node: &PathNode, targets: Option<&dyn Any>) {
        let Some(target) = MirrorTargets::of(targets, node.portal) else {
            return;
        };
        let read = frame
            .portal(node)
            .and_then(|p| read_rect(frame, p, target.image.extent()));
        target.image.record(frame, node, read);
    }

    /// Step 2, in the main pass after the real scene's depth: draw the
    /// mirror, each fragment looking up its own window position in the image
    /// (local colour plus `reflectance` × the reflection).
    fn after_scene(&self, frame: &Frame, node: &PathNode, targets: Option<&dyn Any>) {
        let (Some(target), Some(mirror)) =
            (MirrorTargets::of(targets, node.portal), frame.portal(node))
        else {
            return;
        };
        let rec = &frame.rec;
        let camera = frame.camera;
        rec.state(camera.view.front_face, Depth::OPAQUE, Stencil::OFF);
        rec.bind(&self.pipeline, &self.layout);
        target
            .set
            .bind_graphics(rec.cmd, self.layout.handle(), 2, &[]);
        rec.draw(&self.layout, mirror.piece, camera);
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
        // bounds reads lie in it.
        for (px, first, len) in [(100..201, r.offset.x, r.extent.width)] {
            for p in px {
                let t = ((f64::from(p) + 0.5) / 320.0 * 97.0 - 0.5).floor() as i32;
                assert!(
                    t >= first && t + 1 < first + len as i32,
                    "pixel {p}: texel {t}"
                );
            }
        }
    }
}
