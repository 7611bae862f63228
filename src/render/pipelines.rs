//! The pipelines every technique shares, built once per renderer. Each is the
//! plain scene shader (or the full-screen triangle) with a different output
//! state, or, where the device sets the colour output per draw, one scene
//! pipeline per shading variant for every output; depth, stencil, culling
//! and winding are dynamic and set per step.
//! Pipelines of one technique only live in that technique's file.

use std::sync::Arc;

use ash::vk;

use super::draw::Pass;
use super::gpu_data::PUSH_SIZE;
use super::resources::{SceneResources, SCENE_VERTEX};
use super::shading::Shading;
use super::view::{VertexProgram, View};
use crate::error::Result;
use crate::gpu::descriptors::SetLayout;
use crate::gpu::pipeline::{AttachmentOutput, Blend, GraphicsDesc, Pipeline, PipelineLayout};
use crate::gpu::shaders::spirv;
use crate::gpu::Context;

/// What a renderer's scene can draw, whatever technique the viewer later
/// switches its objects to: which pipelines it needs made. Only a planar
/// refractor makes exact-refraction views, only a curved reflector curved
/// views and explosion maps, only a cube-map object or a curved reflector
/// (which can be switched to `envmap`) cube maps; planar mirrors, which the
/// viewer can add to any scene, are always drawable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    /// Planar refractors.
    pub refraction: bool,
    /// Curved reflectors.
    pub curved: bool,
    /// Cube maps.
    pub cube_maps: bool,
}

/// The pipelines and layouts of one renderer.
pub struct Pipelines {
    /// Set 1 of every scene draw: the frame's views, at a dynamic offset.
    pub view_set_layout: SetLayout,
    /// Layout of every scene draw: set 0 = scene data, set 1 = the view,
    /// push = [`super::Push`].
    pub scene_layout: PipelineLayout,
    /// Scene draws through linear views.
    pub linear: ScenePipelines,
    /// Scene draws through exact-refraction views (`VertexProgram::RefractExact`),
    /// where the scene has planar refractors.
    pub refract_exact: Option<ScenePipelines>,
    /// Scene draws through curved reflectors (the three curved programs),
    /// where the scene has curved reflectors.
    pub curved: Option<ScenePipelines>,
    /// The placement pass of `interpolated` and `explosion` views (scene
    /// layout): each subdivided vertex moved once, on every core, before
    /// the main pass draws it (`shaders/curved/place.comp`); where the
    /// scene has curved reflectors.
    pub place: Option<Pipeline>,
    /// What the scene can draw: the pipelines made.
    pub needs: Needs,
    /// Layout of full-screen fills: push = one vec4 colour.
    pub fill_layout: PipelineLayout,
    /// A flat colour at the far plane over the whole viewport.
    pub fill: Pipeline,
    /// The same without colour writes: resets depth only.
    pub fill_depth: Pipeline,
    /// The commands that set a scene pass's colour output, where the scene
    /// pipelines leave it dynamic ([`ScenePipelines::pass`]).
    pub dynamic_output: Option<ash::ext::extended_dynamic_state3::Device>,
}

/// The three ways the scene is drawn, for one vertex program.
pub struct ScenePipelines {
    /// Shaded, opaque, per shading variant ([`ScenePipelines::shaded`]).
    /// Where the context sets the colour output per draw
    /// ([`Context::dynamic_output`]), these also draw the other two passes.
    shaded: [Option<Pipeline>; Shading::COUNT],
    /// The other two passes' own pipelines; `None` where the shaded ones
    /// draw them.
    fixed: Option<FixedOutput>,
}

/// The pipelines of the passes whose colour output is not the shaded
/// pass's, where that output is part of the pipeline.
struct FixedOutput {
    /// No colour writes: stencil marking and depth-only draws.
    mark: Pipeline,
    /// Shaded, out = local + blend constant × what is there (a portal's
    /// surface over its virtual scene), per shading variant.
    surface: [Option<Pipeline>; Shading::COUNT],
}

impl ScenePipelines {
    /// With `variants`, a shaded and a surface pipeline for each shading
    /// variant the scene's materials use; without, one of each that shades
    /// every term ([`Shading::ALL`]). Where the output is dynamic, only the
    /// shaded ones, and the one for [`Shading::ALL`] in any case (the stencil
    /// marks draw with it): a pass's blending and write mask are then set
    /// when it is bound ([`Recorder::bind_scene`](super::draw::Recorder::bind_scene)),
    /// the same states the separate pipelines hold. The showcase then makes
    /// 6 scene pipelines instead of 15 (docs/performance.md, change 35).
    fn new(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        layout: &PipelineLayout,
        (vertex, fragment): (&'static [u8], &'static [u8]),
        variants: bool,
    ) -> Result<ScenePipelines> {
        let hdr = [ctx.hdr_format()];
        let dynamic = ctx.dynamic_output().is_some();
        let make = |pass: Pass, variant| {
            let AttachmentOutput { write, blend } = pass.output();
            let desc = GraphicsDesc {
                vertex,
                constants: resources.shading_constants(variant),
                ..scene_desc(ctx, resources, &hdr, fragment, write, blend)
            };
            if dynamic {
                Pipeline::graphics_dynamic_output(ctx, layout, &desc)
            } else {
                Pipeline::graphics(ctx, layout, &desc)
            }
        };
        let wanted = |i: usize| {
            if variants {
                resources.used_shadings[i]
            } else {
                i == Shading::ALL.index()
            }
        };
        let mut shaded: [Option<Pipeline>; Shading::COUNT] = Default::default();
        // The mark pass draws with the variant for all terms: it must exist.
        let all = Shading::ALL.index();
        for i in (0..Shading::COUNT).filter(|&i| wanted(i) || (dynamic && i == all)) {
            shaded[i] = Some(make(Pass::Shaded, Shading::from_index(i))?);
        }
        let fixed = if dynamic {
            None
        } else {
            let mut surface: [Option<Pipeline>; Shading::COUNT] = Default::default();
            for i in (0..Shading::COUNT).filter(|&i| wanted(i)) {
                surface[i] = Some(make(Pass::Surface, Shading::from_index(i))?);
            }
            Some(FixedOutput {
                mark: make(Pass::Mark, Shading::ALL)?,
                surface,
            })
        };
        Ok(ScenePipelines { shaded, fixed })
    }

    /// The pipeline that draws `pass` with `variant`, and the colour output
    /// to set after binding it where that is dynamic (`None`: the pipeline
    /// holds it).
    pub fn pass(&self, pass: Pass, variant: Shading) -> (&Pipeline, Option<AttachmentOutput>) {
        // Marks shade nothing: they draw with the variant for all terms.
        let variant = if pass == Pass::Mark {
            Shading::ALL
        } else {
            variant
        };
        match (&self.fixed, pass) {
            (None, _) => (self.shaded(variant), Some(pass.output())),
            (Some(_), Pass::Shaded) => (self.shaded(variant), None),
            (Some(fixed), Pass::Mark) => (&fixed.mark, None),
            (Some(fixed), Pass::Surface) => (pick(&fixed.surface, variant), None),
        }
    }

    /// The shaded pipeline of `variant` (or of [`Shading::ALL`] where the
    /// set has no pipeline of its own for it).
    pub fn shaded(&self, variant: Shading) -> &Pipeline {
        pick(&self.shaded, variant)
    }
}

fn pick(pipelines: &[Option<Pipeline>; Shading::COUNT], variant: Shading) -> &Pipeline {
    pipelines[variant.index()]
        .as_ref()
        .or(pipelines[Shading::ALL.index()].as_ref())
        .expect("a scene pipeline set holds every variant its scene uses, or the one for all")
}

/// The layouts the techniques' own pipelines are made with, and what the
/// scene needs: what [`Pipelines::new`] hands the step it runs beside its
/// slowest pipeline.
pub struct Layouts<'a> {
    /// Set 1 of every scene pipeline: the view.
    pub view_set: &'a SetLayout,
    /// Sets 0 and 1 and the scene push block.
    pub scene: &'a PipelineLayout,
    /// What the scene can draw.
    pub needs: Needs,
}

impl Pipelines {
    /// Builds those `needs` asks for, for the context's HDR and depth
    /// formats, and runs `beside` (the techniques' own pipelines) on this
    /// thread while the placement pass's pipeline, the slowest, is made on
    /// another.
    pub fn new<T>(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        needs: Needs,
        beside: impl FnOnce(&Layouts) -> Result<T>,
    ) -> Result<(Pipelines, T)> {
        // Binding 1: the frame's explosion maps, which curved views read;
        // binding 2: their placed vertices, as the placement pass writes
        // them, and binding 3 as the curved vertex program reads them.
        let view_set_layout = SetLayout::new(
            ctx,
            &[
                (vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC, 1),
                (vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 1),
                (vk::DescriptorType::STORAGE_BUFFER, 1),
                (vk::DescriptorType::UNIFORM_TEXEL_BUFFER, 1),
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
        // lavapipe compiles a pipeline on the thread that creates it (a
        // graphics one 2-7 ms, the placement pass about 60 ms, even from
        // Mesa's shader cache): the linear views' variants and the
        // placement pass are made on threads of their own while this one
        // makes the rest, then `beside` (a pipeline cache is internally
        // synchronized).
        let (linear, place, refract_exact, curved, extra) = std::thread::scope(|s| {
            let linear = s.spawn(|| set((spirv::BASE_SCENE_VERT, spirv::BASE_SCENE_FRAG), true));
            let place = s.spawn(|| {
                needs
                    .curved
                    .then(|| Pipeline::compute(ctx, &scene_layout, spirv::CURVED_PLACE_COMP))
                    .transpose()
            });
            // One set shading every term, where the scene has such views.
            let one = |wanted: bool, shaders| wanted.then(|| set(shaders, false)).transpose();
            let refract_exact = one(
                needs.refraction,
                (spirv::REFRACTION_EXACT_VERT, spirv::REFRACTION_EXACT_FRAG),
            );
            let curved = one(
                needs.curved,
                (spirv::CURVED_VIRTUAL_VERT, spirv::REFRACTION_EXACT_FRAG),
            );
            let extra = beside(&Layouts {
                view_set: &view_set_layout,
                scene: &scene_layout,
                needs,
            });
            (join(linear), join(place), refract_exact, curved, extra)
        });
        let (linear, place, refract_exact, curved) = (linear?, place?, refract_exact?, curved?);
        let extra = extra?;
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
        let pipelines = Pipelines {
            place,
            needs,
            view_set_layout,
            scene_layout,
            linear,
            refract_exact,
            curved,
            fill_layout,
            fill,
            fill_depth,
            dynamic_output: ctx.dynamic_output().cloned(),
        };
        Ok((pipelines, extra))
    }
}

/// What `handle`'s thread returned (its panic goes on here).
fn join<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    handle
        .join()
        .unwrap_or_else(|p| std::panic::resume_unwind(p))
}

impl Pipelines {
    /// The scene pipelines for `view`'s vertex program. Only a planar
    /// refractor makes an exact-refraction view and only a curved
    /// reflector a curved one, and their pipelines are made where the
    /// scene has them ([`Needs`]).
    pub fn of(&self, view: &View) -> &ScenePipelines {
        let set = match view.program {
            VertexProgram::Linear => return &self.linear,
            VertexProgram::RefractExact => self.refract_exact.as_ref(),
            VertexProgram::CurvedFacets
            | VertexProgram::CurvedInterpolated
            | VertexProgram::CurvedExplosion => self.curved.as_ref(),
        };
        set.expect("a non-linear view's pipelines are made for every scene that can have one")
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
