//! `texture`: the virtual scene rendered into an image of its own, then mapped
//! onto the mirror with projective texture coordinates, so the mirror's outline
//! clips the reflection.

use std::sync::Arc;

use ash::vk;

use super::interreflection::{Exclusions, Paths};
use super::Mirror;
use crate::error::Result;
use crate::gpu::commands::{transition, Transition};
use crate::gpu::descriptors::DescriptorSet;
use crate::gpu::{Context, Image, ImageDesc};
use crate::render::draw::{Recorder, View};
use crate::render::pipelines::Pipelines;

/// The offscreen image (and depth) one texture mirror's reflection is drawn into.
pub struct MirrorTarget {
    /// The mirror's object index.
    pub object: usize,
    /// Linear colour of the virtual scene.
    pub color: Image,
    /// Its depth.
    pub depth: Image,
    /// Set 1 of the mirror pipeline: `color`, sampled bilinearly.
    pub set: DescriptorSet,
}

impl MirrorTarget {
    /// An image of `width` × `height` for mirror `object`.
    pub fn new(
        ctx: &Arc<Context>,
        pipelines: &Pipelines,
        object: usize,
        width: u32,
        height: u32,
    ) -> Result<MirrorTarget> {
        let color = Image::new(
            ctx,
            "mirror texture",
            ImageDesc::hdr_target(width, height, ctx.hdr_format()),
        )?;
        let depth = Image::new(
            ctx,
            "mirror depth",
            ImageDesc::depth_stencil(width, height, ctx.depth_format()),
        )?;
        let set = DescriptorSet::new(ctx, &pipelines.reflection_set_layout)?;
        set.write_textures(0, pipelines.reflection_sampler.handle(), &[color.view()]);
        Ok(MirrorTarget {
            object,
            color,
            depth,
            set,
        })
    }
}

/// Step 1, before the main pass: render the virtual scene (through R, clipped
/// to the real side of the mirror plane, winding flipped) into the mirror's
/// image with the main camera's projection, so image and window coordinates
/// correspond. Mirrors inside it reflect `remaining` more times by the
/// stencil recursion. The image is left ready for sampling.
pub fn record_virtual(
    rec: &Recorder,
    paths: &Paths,
    target: &MirrorTarget,
    mirror: &Mirror,
    virtual_view: &View,
    remaining: u32,
) {
    let (device, cmd) = (rec.device, rec.cmd);
    let color = (target.color.handle(), target.color.desc().full_range());
    transition(device, cmd, color.0, color.1, Transition::COLOR_ATTACHMENT);
    let depth = (target.depth.handle(), target.depth.desc().full_range());
    transition(
        device,
        cmd,
        depth.0,
        depth.1,
        Transition::DEPTH_STENCIL_ATTACHMENT,
    );
    crate::render::begin_rendering(device, cmd, &target.color, &target.depth, paths.background);
    paths.draw_region(
        rec,
        virtual_view,
        Some(mirror.object),
        0,
        1,
        remaining,
        Exclusions::NONE,
    );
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

/// Step 2, in the main pass after the real scene's depth: draw the mirror,
/// each fragment looking up its own window position in the image (local
/// colour plus `reflectance` × the reflection).
pub fn draw_surface(rec: &Recorder, target: &MirrorTarget, mirror: &Mirror, view: &View) {
    let p = rec.pipelines;
    rec.bind(&p.mirror, &p.mirror_layout);
    // SAFETY: the mirror pipeline is bound; set 1 matches its layout.
    unsafe {
        rec.device.cmd_bind_descriptor_sets(
            rec.cmd,
            vk::PipelineBindPoint::GRAPHICS,
            p.mirror_layout.handle(),
            1,
            &[target.set.handle()],
            &[],
        );
    }
    rec.draw(&p.mirror_layout, mirror.object, view);
}
