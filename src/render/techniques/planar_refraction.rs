//! Planar refraction: water, glass panes, aquarium walls — a planar
//! interface with a medium of `ior` behind it, seen from either side.
//!
//! Where the camera sees a refractor, the technique draws two virtual scenes
//! into frame-sized images before the main pass: the refracted scene (its
//! refraction portal) and the reflected scene (its reflection portal, while
//! bounces are left). The two refraction techniques differ only in the
//! refracted view (`portal.rs`, `view.rs`):
//!
//! - `virtual-eye`: the real scene through one affine map — the eye moved
//!   away from the plane and turned to look along the refracted central ray
//!   (`optics::virtual_eye_map`), exact for that ray, paraxial around it;
//! - `exact`: every vertex moved to where the eye really sees it, Snell's
//!   law solved per vertex (`shaders/refraction/exact.vert`) on geometry
//!   subdivided to `render.max_edge`, so long edges bend.
//!
//! Then, over the real scene, the refractor's surface combines them per
//! pixel (`shaders/refraction/surface.frag`): local colour, `transmittance`
//! × refracted and `reflectance` × reflected with Fresnel weights when
//! `fresnel = true`; beyond the critical angle (an eye under water) the
//! refracted term follows the mirrored ray — Snell's window.
//!
//! Without Fresnel, an eye inside the medium needs a third image: what its
//! refracted term shows beyond the critical angle is the mirrored ray, and
//! that redirection counts no bounce (the scene format), so it cannot be
//! the reflected image, which uses one (and is not drawn at `bounces` = 0).
//! The refractor's internal-reflection portal ([`Portal::internal`]) is
//! drawn there into an image of its own, with every bounce still left.
//!
//! Seen through another portal (a mirror that shows the water), a
//! refractor is drawn by the stencil recursion with a constant weight,
//! `transmittance`, and without its surface reflection.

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
use crate::render::portal::{Kind, Portal, PortalTransform};
use crate::render::probe::Probe;
use crate::render::resources::SceneResources;
use crate::render::state::{Depth, Stencil};
use crate::render::view_image::ViewImage;
use crate::scene::RefractTechnique;

/// The planar refraction techniques (`virtual-eye` and `exact`) and the
/// refractor surface's pipeline.
pub struct PlanarRefraction {
    /// Set 2: binding 0 the refracted image, binding 1 the reflected one,
    /// binding 2 the internally reflected one.
    images_layout: SetLayout,
    /// Set 0 scene data, set 1 the view, set 2 the images.
    layout: PipelineLayout,
    /// The surface: local colour plus the weighted images.
    surface: Pipeline,
    /// Unused by the shader (it fetches texels), but a sampled image needs one.
    sampler: Sampler,
}

/// One refractor's images in one frame slot.
struct RefractorTarget {
    /// The refractor's piece.
    piece: usize,
    /// Its refraction portal's index.
    refraction: usize,
    /// Its reflection portal's index.
    reflection: usize,
    /// Its total internal reflection portal's index, where it has one
    /// (no Fresnel).
    internal: Option<usize>,
    refracted: ViewImage,
    reflected: ViewImage,
    /// The internally reflected scene, where there is an internal portal.
    internally: Option<ViewImage>,
    /// Set 2 for each case, `[reflected drawn][internal drawn]`: an image
    /// not drawn this frame is replaced by the refracted one (the shader
    /// does not read it).
    sets: [[DescriptorSet; 2]; 2],
}

struct RefractorTargets(Vec<RefractorTarget>);

impl RefractorTargets {
    fn of(targets: Option<&dyn Any>) -> &[RefractorTarget] {
        targets
            .and_then(|t| t.downcast_ref::<RefractorTargets>())
            .map_or(&[], |t| &t.0)
    }
}

impl PlanarRefraction {
    /// Builds the surface pipeline.
    pub fn new(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        layouts: &Layouts,
    ) -> Result<PlanarRefraction> {
        let sampled = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1);
        let images_layout = SetLayout::new(ctx, &[sampled, sampled, sampled])?;
        let layout = PipelineLayout::new(
            ctx,
            &[&resources.set_layout, layouts.view_set, &images_layout],
            PUSH_SIZE,
        )?;
        let hdr = [ctx.hdr_format()];
        let surface = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                vertex: spirv::REFRACTION_SURFACE_VERT,
                ..scene_desc(
                    ctx,
                    resources,
                    &hdr,
                    spirv::REFRACTION_SURFACE_FRAG,
                    true,
                    Blend::Off,
                )
            },
        )?;
        Ok(PlanarRefraction {
            images_layout,
            layout,
            surface,
            sampler: Sampler::nearest_clamp(ctx)?,
        })
    }

    fn set(&self, ctx: &Arc<Context>, images: [&ViewImage; 3]) -> Result<DescriptorSet> {
        let set = DescriptorSet::new(ctx, &self.images_layout)?;
        for (binding, image) in images.into_iter().enumerate() {
            set.write_textures(binding as u32, self.sampler.handle(), &[image.color.view()]);
        }
        Ok(set)
    }
}

impl Technique for PlanarRefraction {
    fn handles(&self, kind: Kind) -> bool {
        matches!(
            kind,
            Kind::Refract(RefractTechnique::VirtualEye | RefractTechnique::Exact)
        )
    }

    fn role(&self, _bounces: u32) -> Role {
        Role::Custom
    }

    /// Two frame-sized images per refractor, refracted and reflected, and
    /// a third where it has an internal-reflection portal.
    fn targets(
        &self,
        ctx: &Arc<Context>,
        portals: &[(usize, &Portal)],
        _probes: &[(usize, &Probe)],
        extent: vk::Extent2D,
    ) -> Result<Option<Box<dyn Any>>> {
        let (w, h) = (extent.width, extent.height);
        let mut targets = Vec::new();
        for &(refraction, p) in portals {
            if !matches!(p.transform, PortalTransform::Refract { .. }) {
                continue;
            }
            let sibling = |internal: bool| {
                portals
                    .iter()
                    .find(|(i, q)| {
                        *i != refraction && q.piece == p.piece && q.internal.is_some() == internal
                    })
                    .map(|&(i, _)| i)
            };
            let Some(reflection) = sibling(false) else {
                continue;
            };
            let internal = sibling(true);
            let refracted = ViewImage::new(ctx, "refracted scene", w, h)?;
            let reflected = ViewImage::new(ctx, "reflected scene", w, h)?;
            let internally = internal
                .map(|_| ViewImage::new(ctx, "internally reflected scene", w, h))
                .transpose()?;
            let inner = internally.as_ref().unwrap_or(&refracted);
            let sets = [
                [
                    self.set(ctx, [&refracted, &refracted, &refracted])?,
                    self.set(ctx, [&refracted, &refracted, inner])?,
                ],
                [
                    self.set(ctx, [&refracted, &reflected, &refracted])?,
                    self.set(ctx, [&refracted, &reflected, inner])?,
                ],
            ];
            targets.push(RefractorTarget {
                piece: p.piece,
                refraction,
                reflection,
                internal,
                refracted,
                reflected,
                internally,
                sets,
            });
        }
        Ok(Some(Box::new(RefractorTargets(targets))))
    }

    /// Step 1, before the main pass: the refracted scene (clipped to the far
    /// side of the interface, front face unchanged) and the reflected scene
    /// (clipped to the eye's side, winding flipped), each with the portals
    /// inside it, into their images.
    fn offscreen(&self, frame: &Frame, node: &PathNode, targets: Option<&dyn Any>) {
        for t in RefractorTargets::of(targets) {
            if node.portal == Some(t.refraction) {
                t.refracted.record(frame, node);
            } else if node.portal == Some(t.reflection) {
                t.reflected.record(frame, node);
            } else if let Some(image) = t.internally.as_ref().filter(|_| node.portal == t.internal)
            {
                image.record(frame, node);
            }
        }
    }

    /// Step 2, in the main pass after the real scene's depth: the surface,
    /// from either side, combining the images per pixel.
    fn after_scene(&self, frame: &Frame, node: &PathNode, targets: Option<&dyn Any>) {
        let Some(t) = RefractorTargets::of(targets)
            .iter()
            .find(|t| node.portal == Some(t.refraction))
        else {
            return;
        };
        let Some(PortalTransform::Refract { ior, .. }) = frame.portal(node).map(|p| p.transform)
        else {
            return;
        };
        let drawn = |portal: Option<usize>| {
            portal.is_some() && frame.camera.children.iter().any(|c| c.portal == portal)
        };
        let reflected = drawn(Some(t.reflection));
        let internal = drawn(t.internal);
        let set = &t.sets[usize::from(reflected)][usize::from(internal)];
        let rec = &frame.rec;
        let camera = frame.camera;
        rec.state(camera.view.front_face, Depth::OPAQUE, Stencil::OFF);
        rec.cull(vk::CullModeFlags::NONE); // an interface is seen from either side
        rec.bind(&self.surface, &self.layout);
        set.bind_graphics(rec.cmd, self.layout.handle(), 2, &[]);
        let extra = [u32::from(reflected), ior.to_bits(), u32::from(internal)];
        rec.draw_with(&self.layout, t.piece, camera, extra);
    }
}
