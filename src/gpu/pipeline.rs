//! Pipeline layouts, graphics pipelines for dynamic rendering (no render passes) and compute
//! pipelines.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuResult, VkCall};
use super::owned::Owned;
use super::shaders::ShaderModule;

pub type PipelineLayout = Owned<vk::PipelineLayout>;

impl PipelineLayout {
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        set_layouts: &[vk::DescriptorSetLayout],
        push_constants: &[vk::PushConstantRange],
    ) -> GpuResult<PipelineLayout> {
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(set_layouts)
            .push_constant_ranges(push_constants);
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device().create_pipeline_layout(&info, None) }
            .call("vkCreatePipelineLayout")?;
        Ok(Owned::created(ctx, name, raw))
    }
}

/// The vertex side of a pipeline: the vertex shader, its specialization and the vertex input
/// it reads. A mesh's shadow pass reuses its main pass's (`DepthPipelineDesc`).
#[derive(Clone, Copy)]
pub struct VertexStage<'a> {
    pub shader: &'a ShaderModule,
    pub specialization: Option<&'a vk::SpecializationInfo<'a>>,
    pub bindings: &'a [vk::VertexInputBindingDescription],
    pub attributes: &'a [vk::VertexInputAttributeDescription],
}

/// Everything that varies between marionette's graphics pipelines.
pub struct GraphicsPipelineDesc<'a> {
    pub name: &'a str,
    pub layout: &'a PipelineLayout,
    pub vertex: VertexStage<'a>,
    pub fragment: &'a ShaderModule,
    pub topology: vk::PrimitiveTopology,
    pub cull_mode: vk::CullModeFlags,
    pub depth_test: bool,
    pub depth_write: bool,
    pub color_format: vk::Format,
    pub depth_format: vk::Format,
    /// Drop every primitive after the vertex stage (vertex-throughput measurements).
    pub rasterizer_discard: bool,
}

/// A depth-only pipeline (`Pipeline::depth_only`): the vertex side of a mesh pipeline, drawing
/// into a depth attachment alone.
pub struct DepthPipelineDesc<'a> {
    pub name: &'a str,
    pub layout: &'a PipelineLayout,
    pub vertex: VertexStage<'a>,
    pub cull_mode: vk::CullModeFlags,
    pub depth_format: vk::Format,
    pub depth_bias: DepthBias,
}

/// `depth = z + constant * r + slope * max(|dz/dx|, |dz/dy|)`, r the format's smallest
/// resolvable difference: what keeps a surface from shadowing itself where the map's texels
/// are coarser than its slope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthBias {
    pub constant: f32,
    pub slope: f32,
}

/// The front face of every pipeline. The projections flip Y (Vulkan's NDC points down), which
/// mirrors the winding on screen: counter-clockwise OBJ faces seen from outside arrive clockwise
/// in framebuffer space.
const FRONT_FACE: vk::FrontFace = vk::FrontFace::COUNTER_CLOCKWISE;

/// What varies between the pipelines `Pipeline::create` builds.
struct FixedFunction<'a> {
    layout: &'a PipelineLayout,
    stages: &'a [vk::PipelineShaderStageCreateInfo<'a>],
    vertex: VertexStage<'a>,
    topology: vk::PrimitiveTopology,
    raster: vk::PipelineRasterizationStateCreateInfo<'a>,
    depth: vk::PipelineDepthStencilStateCreateInfo<'a>,
    /// None without colour attachments.
    blend: Option<vk::PipelineColorBlendStateCreateInfo<'a>>,
    rendering: vk::PipelineRenderingCreateInfo<'a>,
}

pub type Pipeline = Owned<vk::Pipeline>;

impl Pipeline {
    pub fn graphics(ctx: &Arc<Context>, desc: &GraphicsPipelineDesc<'_>) -> GpuResult<Pipeline> {
        let stages = [
            vertex_stage(&desc.vertex),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(desc.fragment.raw())
                .name(c"main"),
        ];
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .rasterizer_discard_enable(desc.rasterizer_discard)
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(desc.cull_mode)
            .front_face(FRONT_FACE)
            .line_width(1.0);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_test)
            .depth_write_enable(desc.depth_write)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(false)
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let color_formats = [desc.color_format];
        let rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(desc.depth_format);
        let fixed = FixedFunction {
            layout: desc.layout,
            stages: &stages,
            vertex: desc.vertex,
            topology: desc.topology,
            raster,
            depth,
            blend: Some(blend),
            rendering,
        };
        Pipeline::create(ctx, desc.name, &fixed)
    }

    /// A depth-only pipeline: a vertex stage and no fragment stage or colour attachment, depth
    /// tested and written with a slope-scaled bias (a shadow map's pass, docs/architecture.md,
    /// "Shadows").
    pub fn depth_only(ctx: &Arc<Context>, desc: &DepthPipelineDesc<'_>) -> GpuResult<Pipeline> {
        let stages = [vertex_stage(&desc.vertex)];
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(desc.cull_mode)
            .front_face(FRONT_FACE)
            .depth_bias_enable(true)
            .depth_bias_constant_factor(desc.depth_bias.constant)
            .depth_bias_slope_factor(desc.depth_bias.slope)
            .line_width(1.0);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let rendering =
            vk::PipelineRenderingCreateInfo::default().depth_attachment_format(desc.depth_format);
        let fixed = FixedFunction {
            layout: desc.layout,
            stages: &stages,
            vertex: desc.vertex,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            raster,
            depth,
            blend: None,
            rendering,
        };
        Pipeline::create(ctx, desc.name, &fixed)
    }

    /// The state every pipeline here shares (dynamic viewport and scissor, one sample) around
    /// what `desc` varies, then `vkCreateGraphicsPipelines`.
    fn create(ctx: &Arc<Context>, name: &str, desc: &FixedFunction<'_>) -> GpuResult<Pipeline> {
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(desc.vertex.bindings)
            .vertex_attribute_descriptions(desc.vertex.attributes);
        let input_assembly =
            vk::PipelineInputAssemblyStateCreateInfo::default().topology(desc.topology);
        // Viewport and scissor are dynamic, so one pipeline serves every target size.
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let mut rendering = desc.rendering;
        let mut info = vk::GraphicsPipelineCreateInfo::default()
            .stages(desc.stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&desc.raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&desc.depth)
            .dynamic_state(&dynamic)
            .layout(desc.layout.raw())
            .push_next(&mut rendering);
        if let Some(blend) = &desc.blend {
            info = info.color_blend_state(blend);
        }
        // SAFETY: all referenced state lives across the call; the pipeline is destroyed in Drop.
        let created = unsafe {
            ctx.device()
                .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
        };
        Pipeline::single(ctx, name, created, "vkCreateGraphicsPipelines")
    }

    /// A compute pipeline running `shader`'s `main` with `layout`.
    pub fn compute(
        ctx: &Arc<Context>,
        name: &str,
        layout: &PipelineLayout,
        shader: &ShaderModule,
    ) -> GpuResult<Pipeline> {
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(shader.raw())
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout.raw());
        // SAFETY: the module and layout are alive across the call; destroyed in Drop.
        let created = unsafe {
            ctx.device()
                .create_compute_pipelines(vk::PipelineCache::null(), &[info], None)
        };
        Pipeline::single(ctx, name, created, "vkCreateComputePipelines")
    }

    /// The one pipeline that `call` (a `vkCreate*Pipelines` given one create info) made,
    /// named `name`; its error when it failed (no pipeline is left to destroy then).
    fn single(
        ctx: &Arc<Context>,
        name: &str,
        created: Result<Vec<vk::Pipeline>, (Vec<vk::Pipeline>, vk::Result)>,
        call: &'static str,
    ) -> GpuResult<Pipeline> {
        let pipelines = created.map_err(|(_, result)| result).call(call)?;
        Ok(Owned::created(ctx, name, pipelines[0]))
    }
}

/// The vertex stage of `vertex.shader`'s `main`, specialized by `vertex.specialization`.
fn vertex_stage<'a>(vertex: &VertexStage<'a>) -> vk::PipelineShaderStageCreateInfo<'a> {
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::VERTEX)
        .module(vertex.shader.raw())
        .name(c"main");
    match vertex.specialization {
        Some(spec) => stage.specialization_info(spec),
        None => stage,
    }
}

/// Vertex-rate binding `binding` whose records are `stride` bytes apart.
pub fn vertex_binding(binding: u32, stride: usize) -> vk::VertexInputBindingDescription {
    vk::VertexInputBindingDescription {
        binding,
        stride: stride as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }
}

/// Shader input `location`, read from `binding` as `format` at byte `offset` of each record.
pub fn vertex_attribute(
    location: u32,
    binding: u32,
    format: vk::Format,
    offset: usize,
) -> vk::VertexInputAttributeDescription {
    vk::VertexInputAttributeDescription {
        location,
        binding,
        format,
        offset: offset as u32,
    }
}
