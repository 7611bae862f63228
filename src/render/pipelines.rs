//! Every pipeline a frame may use, built once per renderer. Each is the plain
//! scene shader (or the full-screen triangle) with a different output state;
//! depth, stencil, culling and winding are dynamic and set per step.

use std::sync::Arc;

use ash::vk;

use super::gpu_data::PUSH_SIZE;
use super::resources::{SceneResources, SCENE_VERTEX};
use crate::error::Result;
use crate::gpu::descriptors::SetLayout;
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::shaders::spirv;
use crate::gpu::{Context, Sampler};

/// The pipelines and layouts of one renderer.
pub struct Pipelines {
    /// Layout of every scene draw: set 0 = scene data, push = [`super::Push`].
    pub scene_layout: PipelineLayout,
    /// Shaded, opaque.
    pub shaded: Pipeline,
    /// No colour writes: stencil marking and depth-only draws.
    pub mark: Pipeline,
    /// Shaded, out = local + blend constant × what is there (a mirror's surface
    /// over its reflection).
    pub surface: Pipeline,
    /// Layout of full-screen fills: push = one vec4 colour.
    pub fill_layout: PipelineLayout,
    /// A flat colour at the far plane over the whole viewport.
    pub fill: Pipeline,
    /// The same without colour writes: resets depth only.
    pub fill_depth: Pipeline,
    /// Set 1 of texture mirrors: the image of their virtual scene.
    pub reflection_set_layout: SetLayout,
    /// Layout of texture mirrors: set 0 scene data, set 1 reflection.
    pub mirror_layout: PipelineLayout,
    /// A mirror that looks up its reflection by projective texture coordinates.
    pub mirror: Pipeline,
    /// Bilinear, clamped: how texture mirrors sample their reflection.
    pub reflection_sampler: Sampler,
}

impl Pipelines {
    /// Builds them for the context's HDR and depth formats.
    pub fn new(ctx: &Arc<Context>, resources: &SceneResources) -> Result<Pipelines> {
        let scene_layout = PipelineLayout::new(ctx, &[&resources.set_layout], PUSH_SIZE)?;
        let hdr = [ctx.hdr_format()];
        let scene = |fragment: &'static [u8], color_write: bool, blend: Blend| GraphicsDesc {
            vertex: spirv::BASE_SCENE_VERT,
            fragment,
            vertices: Some(SCENE_VERTEX),
            color_formats: &hdr,
            depth_format: Some(ctx.depth_format()),
            color_write,
            blend,
            per_attachment: &[],
            view_mask: 0,
        };
        let shaded = Pipeline::graphics(
            ctx,
            &scene_layout,
            &scene(spirv::BASE_SCENE_FRAG, true, Blend::Off),
        )?;
        let mark = Pipeline::graphics(
            ctx,
            &scene_layout,
            &scene(spirv::BASE_SCENE_FRAG, false, Blend::Off),
        )?;
        let surface = Pipeline::graphics(
            ctx,
            &scene_layout,
            &scene(spirv::BASE_SCENE_FRAG, true, Blend::AddScaledDestination),
        )?;
        let fill_layout = PipelineLayout::new(ctx, &[], 16)?;
        let fill_desc = |color_write| GraphicsDesc {
            vertex: spirv::BASE_FULLSCREEN_VERT,
            fragment: spirv::BASE_FILL_FRAG,
            vertices: None,
            color_formats: &hdr,
            depth_format: Some(ctx.depth_format()),
            color_write,
            blend: Blend::Off,
            per_attachment: &[],
            view_mask: 0,
        };
        let fill = Pipeline::graphics(ctx, &fill_layout, &fill_desc(true))?;
        let fill_depth = Pipeline::graphics(ctx, &fill_layout, &fill_desc(false))?;
        let reflection_set_layout =
            SetLayout::new(ctx, &[(vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1)])?;
        let mirror_layout = PipelineLayout::new(
            ctx,
            &[&resources.set_layout, &reflection_set_layout],
            PUSH_SIZE,
        )?;
        let mirror = Pipeline::graphics(
            ctx,
            &mirror_layout,
            &GraphicsDesc {
                vertex: spirv::TEXTURE_MIRROR_VERT,
                fragment: spirv::TEXTURE_MIRROR_FRAG,
                ..scene(spirv::TEXTURE_MIRROR_FRAG, true, Blend::Off)
            },
        )?;
        Ok(Pipelines {
            scene_layout,
            shaded,
            mark,
            surface,
            fill_layout,
            fill,
            fill_depth,
            reflection_set_layout,
            mirror_layout,
            mirror,
            reflection_sampler: Sampler::bilinear_clamp(ctx)?,
        })
    }
}
