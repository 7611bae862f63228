//! The pipelines every technique shares, built once per renderer. Each is the
//! plain scene shader (or the full-screen triangle) with a different output
//! state; depth, stencil, culling and winding are dynamic and set per step.
//! Pipelines of one technique only live in that technique's file.

use std::sync::Arc;

use ash::vk;

use super::gpu_data::PUSH_SIZE;
use super::resources::{SceneResources, SCENE_VERTEX};
use crate::error::Result;
use crate::gpu::descriptors::SetLayout;
use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::shaders::spirv;
use crate::gpu::Context;

/// The pipelines and layouts of one renderer.
pub struct Pipelines {
    /// Set 1 of every scene draw: the frame's views, at a dynamic offset.
    pub view_set_layout: SetLayout,
    /// Layout of every scene draw: set 0 = scene data, set 1 = the view,
    /// push = [`super::Push`].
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
}

impl Pipelines {
    /// Builds them for the context's HDR and depth formats.
    pub fn new(ctx: &Arc<Context>, resources: &SceneResources) -> Result<Pipelines> {
        let view_set_layout =
            SetLayout::new(ctx, &[(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC, 1)])?;
        let scene_layout =
            PipelineLayout::new(ctx, &[&resources.set_layout, &view_set_layout], PUSH_SIZE)?;
        let hdr = [ctx.hdr_format()];
        let scene =
            |fragment, color_write, blend| scene_desc(ctx, &hdr, fragment, color_write, blend);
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
        Ok(Pipelines {
            view_set_layout,
            scene_layout,
            shaded,
            mark,
            surface,
            fill_layout,
            fill,
            fill_depth,
        })
    }
}

/// A pipeline that draws scene geometry into the HDR colour and depth-stencil
/// targets with the base vertex shader and `fragment` (a technique replaces
/// what it needs, such as the vertex shader).
pub fn scene_desc<'a>(
    ctx: &Context,
    hdr: &'a [vk::Format; 1],
    fragment: &'static [u8],
    color_write: bool,
    blend: Blend,
) -> GraphicsDesc<'a> {
    GraphicsDesc {
        vertex: spirv::BASE_SCENE_VERT,
        fragment,
        vertices: Some(SCENE_VERTEX),
        color_formats: hdr,
        depth_format: Some(ctx.depth_format()),
        color_write,
        blend,
        per_attachment: &[],
        view_mask: 0,
    }
}
