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
        target.image.record(frame, node);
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
