//! The pipelines every technique shares, built once per renderer. Each is the
//! plain scene shader (or the full-screen triangle) with a different output
//! state; depth, stencil, culling and winding are dynamic and set per step.
//! Pipelines of one technique only live in that technique's file.

use std::sync::Arc;

use ash::vk;

use super::gpu_data::PUSH_SIZE;
use super::resources::{SceneResources, SCENE_VERTEX};
use super::shading::Shading;
use super::view::{VertexProgram, View};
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
    /// Scene draws through linear views.
    pub linear: ScenePipelines,
    /// Scene draws through exact-refraction views (`VertexProgram::RefractExact`).
    pub refract_exact: ScenePipelines,
    /// Scene draws through curved reflectors (the three curved programs).
    pub curved: ScenePipelines,
    /// The placement pass of `interpolated` and `explosion` views (scene
    /// layout): each subdivided vertex moved once, on every core, before
    /// the main pass draws it (`shaders/curved/place.comp`).
    pub place: Pipeline,
    /// Layout of full-screen fills: push = one vec4 colour.
    pub fill_layout: PipelineLayout,
    /// A flat colour at the far plane over the whole viewport.
    pub fill: Pipeline,
    /// The same without colour writes: resets depth only.
    pub fill_depth: Pipeline,
}

/// The three ways the scene is drawn, for one vertex program.
pub struct ScenePipelines {
    /// Shaded, opaque, per shading variant ([`ScenePipelines::shaded`]).
    shaded: [Option<Pipeline>; Shading::COUNT],
    /// No colour writes: stencil marking and depth-only draws.
    pub mark: Pipeline,
    /// Shaded, out = local + blend constant × what is there (a portal's
    /// surface over its virtual scene), per shading variant.
    surface: [Option<Pipeline>; Shading::COUNT],
}

impl ScenePipelines {
    /// With `variants`, a shaded and a surface pipeline for each shading
    /// variant the scene's materials use; without, one of each that shades
    /// every term ([`Shading::ALL`]).
    fn new(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        layout: &PipelineLayout,
        (vertex, fragment): (&'static [u8], &'static [u8]),
        variants: bool,
    ) -> Result<ScenePipelines> {
        let hdr = [ctx.hdr_format()];
        let make = |color_write, blend, variant| {
            let desc = GraphicsDesc {
                vertex,
                constants: resources.shading_constants(variant),
                ..scene_desc(ctx, resources, &hdr, fragment, color_write, blend)
            };
            Pipeline::graphics(ctx, layout, &desc)
        };
        let wanted = |i: usize| {
            if variants {
                resources.used_shadings[i]
            } else {
                i == Shading::ALL.index()
            }
        };
        let mut shaded: [Option<Pipeline>; Shading::COUNT] = Default::default();
        let mut surface: [Option<Pipeline>; Shading::COUNT] = Default::default();
        for i in (0..Shading::COUNT).filter(|&i| wanted(i)) {
            let variant = Shading::from_index(i);
            shaded[i] = Some(make(true, Blend::Off, variant)?);
            surface[i] = Some(make(true, Blend::AddScaledDestination, variant)?);
        }
        Ok(ScenePipelines {
            shaded,
            mark: make(false, Blend::Off, Shading::ALL)?,
            surface,
        })
    }

    /// The shaded pipeline for a material of shading `variant`: its own, or
    /// the one that shades every term where this set has no variants.
    pub fn shaded(&self, variant: Shading) -> &Pipeline {
        pick(&self.shaded, variant)
    }

    /// The surface pipeline for a material of shading `variant`.
    pub fn surface(&self, variant: Shading) -> &Pipeline {
        pick(&self.surface, variant)
    }
}

fn pick(pipelines: &[Option<Pipeline>; Shading::COUNT], variant: Shading) -> &Pipeline {
    pipelines[variant.index()]
        .as_ref()
        .or(pipelines[Shading::ALL.index()].as_ref())
        .expect("a scene pipeline set holds every variant its scene uses, or the one for all")
}

impl Pipelines {
    /// Builds them for the context's HDR and depth formats.
    pub fn new(ctx: &Arc<Context>, resources: &SceneResources) -> Result<Pipelines> {
        // Binding 1: the frame's explosion maps, which curved views read;
        // binding 2: their placed vertices.
        let view_set_layout = SetLayout::new(
            ctx,
            &[
                (vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC, 1),
                (vk::DescriptorType::STORAGE_BUFFER, 1),
                (vk::DescriptorType::STORAGE_BUFFER, 1),
            ],
        )?;
        let scene_layout =
            PipelineLayout::new(ctx, &[&resources.set_layout, &view_set_layout], PUSH_SIZE)?;
        let hdr = [ctx.hdr_format()];
        // Variants only where fragments are most of the cost: curved views
        // are vertex-bound, and each pipeline is time at start-up.
        let set = |shaders, variants| {
            ScenePipelines::new(ctx, resources, &scene_layout, shaders, variants)
        };
        // lavapipe compiles a pipeline on the creating thread (5-6 ms each,
        // even from Mesa's shader cache): the linear views' variants are made
        // on a second thread while this one makes the rest (a pipeline cache
        // is internally synchronized).
        let (linear, refract_exact, curved) = std::thread::scope(|s| {
            let linear = s.spawn(|| set((spirv::BASE_SCENE_VERT, spirv::BASE_SCENE_FRAG), true));
            let refract_exact = set(
                (spirv::REFRACTION_EXACT_VERT, spirv::REFRACTION_EXACT_FRAG),
                false,
            );
            let curved = set(
                (spirv::CURVED_VIRTUAL_VERT, spirv::REFRACTION_EXACT_FRAG),
                false,
            );
            let linear = linear
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p));
            (linear, refract_exact, curved)
        });
        let (linear, refract_exact, curved) = (linear?, refract_exact?, curved?);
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
            constants: &[],
        };
        let fill = Pipeline::graphics(ctx, &fill_layout, &fill_desc(true))?;
        let fill_depth = Pipeline::graphics(ctx, &fill_layout, &fill_desc(false))?;
        let place = Pipeline::compute(ctx, &scene_layout, spirv::CURVED_PLACE_COMP)?;
        Ok(Pipelines {
            place,
            view_set_layout,
            scene_layout,
            linear,
            refract_exact,
            curved,
            fill_layout,
            fill,
            fill_depth,
        })
    }
}

impl Pipelines {
    /// The scene pipelines for `view`'s vertex program.
    pub fn of(&self, view: &View) -> &ScenePipelines {
        match view.program {
            VertexProgram::Linear => &self.linear,
            VertexProgram::RefractExact => &self.refract_exact,
            VertexProgram::CurvedFacets
            | VertexProgram::CurvedInterpolated
            | VertexProgram::CurvedExplosion => &self.curved,
        }
    }
}

/// A pipeline that draws scene geometry into the HDR colour and depth-stencil
/// targets with the base vertex shader and `fragment` (a technique replaces
/// what it needs, such as the vertex shader), specialized for the scene's
/// lights and every shading term (`SceneResources::shading_constants`).
pub fn scene_desc<'a>(
    ctx: &Context,
    resources: &'a SceneResources,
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
        constants: resources.shading_constants(Shading::ALL),
    }
}
