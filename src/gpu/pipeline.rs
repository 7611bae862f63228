//! Graphics pipelines for dynamic rendering. Everything the techniques toggle
//! between steps (cull mode, front face, depth and stencil state) is dynamic, so
//! each step's state is recorded visibly in the command buffer.

use std::sync::Arc;

use ash::vk;

use super::descriptors::SetLayout;
use super::shaders::ShaderModule;
use super::Context;
use crate::error::{Error, Result, VkContext};

/// The states every mirage pipeline leaves to the command buffer.
pub const DYNAMIC_STATES: &[vk::DynamicState] = &[
    vk::DynamicState::VIEWPORT,
    vk::DynamicState::SCISSOR,
    vk::DynamicState::CULL_MODE,
    vk::DynamicState::FRONT_FACE,
    vk::DynamicState::DEPTH_TEST_ENABLE,
    vk::DynamicState::DEPTH_WRITE_ENABLE,
    vk::DynamicState::DEPTH_COMPARE_OP,
    vk::DynamicState::STENCIL_TEST_ENABLE,
    vk::DynamicState::STENCIL_OP,
    vk::DynamicState::STENCIL_COMPARE_MASK,
    vk::DynamicState::STENCIL_WRITE_MASK,
    vk::DynamicState::STENCIL_REFERENCE,
    vk::DynamicState::BLEND_CONSTANTS,
];

/// The colour-output states of a pipeline made by
/// [`Pipeline::graphics_dynamic_output`], which [`set_output`] records.
const OUTPUT_STATES: &[vk::DynamicState] = &[
    vk::DynamicState::COLOR_BLEND_ENABLE_EXT,
    vk::DynamicState::COLOR_BLEND_EQUATION_EXT,
    vk::DynamicState::COLOR_WRITE_MASK_EXT,
];

/// Records `output` for colour attachment 0 of the draws that follow, with a
/// pipeline made by [`Pipeline::graphics_dynamic_output`] bound: the same
/// states [`Pipeline::graphics`] would have made part of the pipeline.
pub fn set_output(
    commands: &ash::ext::extended_dynamic_state3::Device,
    cmd: vk::CommandBuffer,
    output: AttachmentOutput,
) {
    let state = output.state();
    let equation = vk::ColorBlendEquationEXT {
        src_color_blend_factor: state.src_color_blend_factor,
        dst_color_blend_factor: state.dst_color_blend_factor,
        color_blend_op: state.color_blend_op,
        src_alpha_blend_factor: state.src_alpha_blend_factor,
        dst_alpha_blend_factor: state.dst_alpha_blend_factor,
        alpha_blend_op: state.alpha_blend_op,
    };
    // SAFETY: cmd is recording and the bound pipeline declares these states
    // dynamic (the caller's contract).
    unsafe {
        commands.cmd_set_color_blend_enable(cmd, 0, &[state.blend_enable]);
        commands.cmd_set_color_blend_equation(cmd, 0, &[equation]);
        commands.cmd_set_color_write_mask(cmd, 0, &[state.color_write_mask]);
    }
}

/// How a pipeline's output combines with the colour already there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blend {
    /// Replace it.
    Off,
    /// out = src + constant × dst: a surface's own colour plus a weighted
    /// fraction of what is behind it (a mirror's `reflectance` × its reflection).
    AddScaledDestination,
}

/// A pipeline layout.
pub struct PipelineLayout {
    ctx: Arc<Context>,
    layout: vk::PipelineLayout,
}

impl PipelineLayout {
    /// A layout with `sets` and one push-constant range of `push_size` bytes
    /// visible to every stage a pipeline here uses (`descriptors::STAGES`).
    pub fn new(ctx: &Arc<Context>, sets: &[&SetLayout], push_size: u32) -> Result<PipelineLayout> {
        let raw: Vec<vk::DescriptorSetLayout> = sets.iter().map(|s| s.handle()).collect();
        let ranges = [vk::PushConstantRange {
            stage_flags: crate::gpu::descriptors::STAGES,
            offset: 0,
            size: push_size,
        }];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&raw)
            .push_constant_ranges(&ranges);
        // SAFETY: valid create info.
        let layout = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_pipeline_layout(&info, None) })
            .ctx("creating a pipeline layout")?;
        Ok(PipelineLayout {
            ctx: ctx.clone(),
            layout,
        })
    }

    /// The raw handle.
    pub fn handle(&self) -> vk::PipelineLayout {
        self.layout
    }
}

impl Drop for PipelineLayout {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: no pending GPU work uses it.
        unsafe { self.ctx.device().destroy_pipeline_layout(self.layout, None) };
    }
}

/// One vertex buffer binding: its stride and `(location, format, offset)` attributes.
#[derive(Debug, Clone, Copy)]
pub struct VertexLayout {
    /// Bytes per vertex.
    pub stride: u32,
    /// `(location, format, offset)` per attribute.
    pub attributes: &'static [(u32, vk::Format, u32)],
}

/// What a graphics pipeline is, before it exists.
pub struct GraphicsDesc<'a> {
    /// Vertex shader SPIR-V.
    pub vertex: &'a [u8],
    /// Fragment shader SPIR-V.
    pub fragment: &'a [u8],
    /// Vertex input (None: the shader makes its own vertices).
    pub vertices: Option<VertexLayout>,
    /// Colour attachment formats, one per fragment output location (may be
    /// empty for depth-only passes).
    pub color_formats: &'a [vk::Format],
    /// Depth-stencil attachment format; `None` for passes without one.
    pub depth_format: Option<vk::Format>,
    /// Whether fragments write colour at all (false for stencil-marking
    /// passes), for every colour attachment unless `per_attachment` says otherwise.
    pub color_write: bool,
    /// Colour blending of every colour attachment unless `per_attachment`
    /// says otherwise.
    pub blend: Blend,
    /// Write enable and blending per colour attachment, one per entry of
    /// `color_formats`, replacing `color_write` and `blend`; empty: the same
    /// for all. Integer targets (IDs) next to a blended one need this, as
    /// integer formats cannot blend.
    pub per_attachment: &'a [AttachmentOutput],
    /// Views rendered at once with multiview (bit `i`: view `i`, the
    /// shader's `gl_ViewIndex`); 0 without multiview. Must equal the view
    /// mask of the rendering scope, and needs [`Context::multiview_feature`].
    pub view_mask: u32,
    /// Specialization constants 0, 1, … of both stages, in order (IDs a
    /// stage does not declare are ignored).
    pub constants: &'a [u32],
}

/// How fragments reach one colour attachment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AttachmentOutput {
    /// Whether colour is written at all.
    pub write: bool,
    /// How it combines with what is there.
    pub blend: Blend,
}

impl AttachmentOutput {
    /// Written, replacing what is there: what integer (ID) targets need.
    pub const REPLACE: AttachmentOutput = AttachmentOutput {
        write: true,
        blend: Blend::Off,
    };

    fn state(self) -> vk::PipelineColorBlendAttachmentState {
        let write_mask = if self.write {
            vk::ColorComponentFlags::RGBA
        } else {
            vk::ColorComponentFlags::empty()
        };
        let attachment =
            vk::PipelineColorBlendAttachmentState::default().color_write_mask(write_mask);
        match self.blend {
            Blend::Off => attachment,
            Blend::AddScaledDestination => attachment
                .blend_enable(true)
                .src_color_blend_factor(vk::BlendFactor::ONE)
                .dst_color_blend_factor(vk::BlendFactor::CONSTANT_COLOR)
                .color_blend_op(vk::BlendOp::ADD)
                .src_alpha_blend_factor(vk::BlendFactor::ONE)
                .dst_alpha_blend_factor(vk::BlendFactor::ZERO)
                .alpha_blend_op(vk::BlendOp::ADD),
        }
    }
}

impl GraphicsDesc<'_> {
    /// The blend state of each colour attachment.
    fn blend_states(&self) -> Result<Vec<vk::PipelineColorBlendAttachmentState>> {
        if self.per_attachment.is_empty() {
            let all = AttachmentOutput {
                write: self.color_write,
                blend: self.blend,
            };
            return Ok(vec![all.state(); self.color_formats.len()]);
        }
        if self.per_attachment.len() != self.color_formats.len() {
            return Err(Error::Usage(format!(
                "a pipeline with {} colour formats was given {} per-attachment outputs",
                self.color_formats.len(),
                self.per_attachment.len()
            )));
        }
        Ok(self.per_attachment.iter().map(|a| a.state()).collect())
    }
}

/// A graphics pipeline.
pub struct Pipeline {
    ctx: Arc<Context>,
    pipeline: vk::Pipeline,
}

impl Pipeline {
    /// Creates the pipeline `desc` describes with `layout`.
    pub fn graphics(
        ctx: &Arc<Context>,
        layout: &PipelineLayout,
        desc: &GraphicsDesc,
    ) -> Result<Pipeline> {
        Pipeline::graphics_with(ctx, layout, desc, false)
    }

    /// Creates the pipeline `desc` describes, its colour blending and write
    /// mask set per draw with [`set_output`] (`desc.color_write` and
    /// `desc.blend` are then only its creation defaults). Needs
    /// [`Context::dynamic_output`].
    pub fn graphics_dynamic_output(
        ctx: &Arc<Context>,
        layout: &PipelineLayout,
        desc: &GraphicsDesc,
    ) -> Result<Pipeline> {
        if ctx.dynamic_output().is_none() {
            return Err(Error::Usage(
                "a pipeline with dynamic colour output needs VK_EXT_extended_dynamic_state3".into(),
            ));
        }
        Pipeline::graphics_with(ctx, layout, desc, true)
    }

    fn graphics_with(
        ctx: &Arc<Context>,
        layout: &PipelineLayout,
        desc: &GraphicsDesc,
        dynamic_output: bool,
    ) -> Result<Pipeline> {
        let vs = ShaderModule::new(ctx, desc.vertex)?;
        let fs = ShaderModule::new(ctx, desc.fragment)?;
        let entries: Vec<vk::SpecializationMapEntry> = (0..desc.constants.len() as u32)
            .map(|id| vk::SpecializationMapEntry {
                constant_id: id,
                offset: 4 * id,
                size: 4,
            })
            .collect();
        let data: Vec<u8> = desc
            .constants
            .iter()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&data);
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs.handle())
                .name(c"main")
                .specialization_info(&specialization),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs.handle())
                .name(c"main")
                .specialization_info(&specialization),
        ];
        let bindings: Vec<vk::VertexInputBindingDescription> = desc
            .vertices
            .iter()
            .map(|v| vk::VertexInputBindingDescription {
                binding: 0,
                stride: v.stride,
                input_rate: vk::VertexInputRate::VERTEX,
            })
            .collect();
        let attributes: Vec<vk::VertexInputAttributeDescription> = desc
            .vertices
            .iter()
            .flat_map(|v| v.attributes.iter())
            .map(
                |&(location, format, offset)| vk::VertexInputAttributeDescription {
                    location,
                    binding: 0,
                    format,
                    offset,
                },
            )
            .collect();
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default();
        let blend_attachments = desc.blend_states()?;
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let states: Vec<vk::DynamicState> = DYNAMIC_STATES
            .iter()
            .chain(if dynamic_output { OUTPUT_STATES } else { &[] })
            .copied()
            .collect();
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .view_mask(desc.view_mask)
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED))
            .stencil_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout.handle())
            .push_next(&mut rendering);
        Pipeline::created(ctx, "creating a graphics pipeline", || {
            // SAFETY: every pointer in info lives until the call returns.
            unsafe {
                ctx.device()
                    .create_graphics_pipelines(ctx.pipeline_cache(), &[info], None)
            }
        })
    }

    /// The one pipeline `create` makes, after the fault-injection point
    /// every Vulkan object creation passes.
    fn created(
        ctx: &Arc<Context>,
        what: &'static str,
        create: impl FnOnce() -> std::result::Result<Vec<vk::Pipeline>, (Vec<vk::Pipeline>, vk::Result)>,
    ) -> Result<Pipeline> {
        let start = std::time::Instant::now();
        let pipeline = super::fault::create()
            .and_then(|()| create().map_err(|(_, result)| result))
            .ctx(what)?[0];
        log::trace!("{what}: {:.1?}", start.elapsed());
        Ok(Pipeline {
            ctx: ctx.clone(),
            pipeline,
        })
    }

    /// A compute pipeline running `spirv`'s `main`.
    pub fn compute(
        ctx: &Arc<Context>,
        layout: &PipelineLayout,
        spirv: &'static [u8],
    ) -> Result<Pipeline> {
        let module = ShaderModule::new(ctx, spirv)?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.handle())
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout.handle());
        Pipeline::created(ctx, "creating a compute pipeline", || {
            // SAFETY: every pointer in info lives until the call returns.
            unsafe {
                ctx.device()
                    .create_compute_pipelines(ctx.pipeline_cache(), &[info], None)
            }
        })
    }

    /// The raw handle.
    pub fn handle(&self) -> vk::Pipeline {
        self.pipeline
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: no pending GPU work uses it.
        unsafe { self.ctx.device().destroy_pipeline(self.pipeline, None) };
    }
}
