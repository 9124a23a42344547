//! The shadow pass of `SkinnedRenderer` (docs/architecture.md, "Shadows"): before the main
//! pass, each panel's mesh is drawn again, depth only, from the directional light into that
//! panel's shadow map; the main pass's fragment shaders then sample the map.
//!
//! The shadow pass draws the same geometry the main pass draws, through the same vertex shader,
//! vertex input and draw calls (`SkinnedRenderer::draw_mesh`): a palette strategy's shader skins
//! the mesh a second time, and a pre-skinned vertex stream (`cpu-skinning`) is drawn as it is by
//! its pass-through shader. Only set 0's dynamic offset differs: it selects the light's slice of
//! the scene ring, whose `view_proj` is the light's, in place of the camera's
//! (`SkinnedRenderer::record_shadow_maps` in `frame.rs`).
//!
//! Each frame in flight has its own maps, so frame `i`'s shadow pass never waits for frame
//! `i - 1`'s main pass; the barriers in `gpu::shadow_map` order each map's writes and reads.

use std::sync::Arc;

use ash::vk;

use crate::gpu::Context;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::error::GpuError;
use crate::gpu::pipeline::{
    DepthBias, DepthPipelineDesc, GraphicsPipelineDesc, Pipeline, VertexStage,
};
use crate::gpu::ring::UniformRing;
use crate::gpu::shadow_map::{
    ComparisonSampler, SHADOW_MAP_READ_LAYOUT, ShadowMap, shadow_map_format,
};
use crate::render::error::RenderResult;
use crate::render::light::{
    LightView, SHADOW_LIGHT_BINDING, SHADOW_MAP_BINDING, SHADOW_MAP_SIZE, ShadowUniforms,
};

use super::FRAMES_IN_FLIGHT;

/// The bias of the depth the shadow pass stores: a slope-scaled part for surfaces that the light
/// grazes, a constant one for the rest. The receiving shaders also move each point 1.5 texels
/// along its normal (`shaders/shadow.glsl`).
const SHADOW_DEPTH_BIAS: DepthBias = DepthBias {
    constant: 2.0,
    slope: 2.0,
};

/// The descriptor set layouts the shadow-receiving pipeline layouts hold: set 2, and an empty
/// set 1 for a deformation without a palette set (`cpu-skinning`), so set 2 keeps its number.
pub(super) struct ShadowSetLayouts {
    pub(super) shadow: DescriptorSetLayout,
    pub(super) placeholder: DescriptorSetLayout,
    /// The shadow maps' depth format and whether it filters linearly.
    format: vk::Format,
    linear: bool,
}

impl ShadowSetLayouts {
    pub(super) fn new(ctx: &Arc<Context>) -> RenderResult<ShadowSetLayouts> {
        let (format, linear) = shadow_map_format(ctx)?;
        let shadow = DescriptorSetLayout::new(
            ctx,
            "shadow set layout",
            &[
                descriptor::layout_binding(
                    SHADOW_MAP_BINDING,
                    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    vk::ShaderStageFlags::FRAGMENT,
                ),
                descriptor::layout_binding(
                    SHADOW_LIGHT_BINDING,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    vk::ShaderStageFlags::FRAGMENT,
                ),
            ],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let placeholder = DescriptorSetLayout::new(
            ctx,
            "empty palette set layout",
            &[],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        Ok(ShadowSetLayouts {
            shadow,
            placeholder,
            format,
            linear,
        })
    }

    /// The depth-only pipeline that draws a mesh pipeline's geometry into a shadow map: its
    /// vertex shader, vertex input and layout, no fragment stage, both faces (an open mesh's
    /// back faces cast shadows too), biased depth.
    pub(super) fn pipeline(
        &self,
        ctx: &Arc<Context>,
        name: &str,
        mesh: &GraphicsPipelineDesc<'_>,
    ) -> RenderResult<Pipeline> {
        Ok(Pipeline::depth_only(
            ctx,
            &DepthPipelineDesc {
                name,
                layout: mesh.layout,
                vertex: VertexStage {
                    specialization: None,
                    ..mesh.vertex
                },
                cull_mode: vk::CullModeFlags::NONE,
                depth_format: self.format,
                depth_bias: SHADOW_DEPTH_BIAS,
            },
        )?)
    }
}

/// The shadow maps of every frame in flight and panel, and what draws and samples them.
pub(super) struct ShadowPass {
    // Fields drop top to bottom: the pipeline and the sets' pool before the layouts, the sets
    // before the maps, sampler and buffers they point at.
    /// Panel 0's depth-only pipeline (the compared panel's is `ComparePanel::shadow_pipeline`).
    pub(super) pipeline: Pipeline,
    /// Set 2 of slot `s`, panel `p` at `s * panels + p`.
    sets: Vec<vk::DescriptorSet>,
    _pool: DescriptorPool,
    uniforms: UniformRing,
    /// Slot `s`, panel `p`'s map at `s * panels + p`.
    maps: Vec<ShadowMap>,
    _sampler: ComparisonSampler,
    /// The layout set 2 was allocated with, and the placeholder the pipeline layouts hold.
    _layouts: ShadowSetLayouts,
    panels: usize,
}

impl ShadowPass {
    /// Maps, rings and sets for `panels` panels, and panel 0's pipeline from its mesh pipeline.
    pub(super) fn new(
        ctx: &Arc<Context>,
        layouts: ShadowSetLayouts,
        panels: usize,
        mesh: &GraphicsPipelineDesc<'_>,
    ) -> RenderResult<ShadowPass> {
        let pipeline = layouts.pipeline(ctx, "shadow map pipeline", mesh)?;
        let count = FRAMES_IN_FLIGHT * panels;
        let maps = (0..count)
            .map(|i| {
                ShadowMap::new(
                    ctx,
                    &format!("shadow map {} panel {}", i / panels, i % panels),
                    SHADOW_MAP_SIZE,
                    layouts.format,
                )
            })
            .collect::<Result<Vec<_>, GpuError>>()?;
        let sampler = ComparisonSampler::new(ctx, "shadow map sampler", layouts.linear)?;
        // Each set points at its slot's slice, so the slices are plain uniform buffers.
        let uniforms = UniformRing::with_usage(
            ctx,
            "shadow light uniforms ring",
            std::mem::size_of::<ShadowUniforms>() as u64,
            FRAMES_IN_FLIGHT as u32,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            ctx.limits().min_uniform_buffer_offset_alignment,
        )?;
        let pool = DescriptorPool::new(
            ctx,
            "shadow descriptors",
            count as u32,
            &[
                descriptor::pool_size(vk::DescriptorType::COMBINED_IMAGE_SAMPLER, count as u32),
                descriptor::pool_size(vk::DescriptorType::UNIFORM_BUFFER, count as u32),
            ],
        )?;
        let mut sets = Vec::with_capacity(count);
        for (i, map) in maps.iter().enumerate() {
            let slot = (i / panels) as u32;
            let set = pool.allocate(
                &format!("shadow set {slot} panel {}", i % panels),
                &layouts.shadow,
            )?;
            descriptor::write_sampled_image(
                ctx,
                set,
                SHADOW_MAP_BINDING,
                map.depth.view(),
                sampler.raw(),
                SHADOW_MAP_READ_LAYOUT,
            );
            descriptor::write_buffer(
                ctx,
                set,
                SHADOW_LIGHT_BINDING,
                vk::DescriptorType::UNIFORM_BUFFER,
                uniforms.buffer().raw(),
                u64::from(uniforms.offset(slot)),
                uniforms.slice_size(),
            );
            sets.push(set);
        }
        Ok(ShadowPass {
            pipeline,
            sets,
            _pool: pool,
            uniforms,
            maps,
            _sampler: sampler,
            _layouts: layouts,
            panels,
        })
    }

    /// Writes the light's view of the frame into `slot`'s slice, for the main pass to sample
    /// the map with. The slot's fence has signalled.
    pub(super) fn write(&mut self, slot: u32, light: &LightView) -> RenderResult<()> {
        let uniforms = ShadowUniforms::new(light, SHADOW_MAP_SIZE);
        self.uniforms.write(slot, bytemuck::bytes_of(&uniforms))?;
        Ok(())
    }

    /// Set 2 of `slot`'s `panel`: its map and the light's uniforms.
    pub(super) fn set(&self, slot: usize, panel: u32) -> vk::DescriptorSet {
        self.sets[slot * self.panels + panel as usize]
    }

    /// Slot `slot`'s `panel`'s map.
    pub(super) fn map(&self, slot: usize, panel: u32) -> &ShadowMap {
        &self.maps[slot * self.panels + panel as usize]
    }
}
