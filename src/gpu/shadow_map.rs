//! A shadow map: a depth image that one pass renders from a light and a later pass samples with
//! depth comparison (docs/architecture.md, "Shadows"), with its comparison sampler and the two
//! barriers around the pass that writes it.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};
use super::image::{Image, Scope, transition};
use super::owned::Owned;
use super::pass::{cleared_depth_attachment, depth_clear_barrier};
use super::recorder::Recorder;

/// The layout the map is sampled in, between its pass and the next frame's.
pub const SHADOW_MAP_READ_LAYOUT: vk::ImageLayout = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;

/// The depth format of shadow maps on `ctx`, and whether it filters linearly: the first format
/// that can be both a depth attachment and a sampled image. `D16_UNORM` must support both.
pub fn shadow_map_format(ctx: &Context) -> GpuResult<(vk::Format, bool)> {
    let needed =
        vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT | vk::FormatFeatureFlags::SAMPLED_IMAGE;
    for format in [vk::Format::D32_SFLOAT, vk::Format::D16_UNORM] {
        // SAFETY: querying format properties of the context's physical device.
        let props = unsafe {
            ctx.instance()
                .get_physical_device_format_properties(ctx.physical_device(), format)
        };
        let features = props.optimal_tiling_features;
        if features.contains(needed) {
            let linear = features.contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR);
            return Ok((format, linear));
        }
    }
    Err(GpuError::Unsupported(
        "no depth format that can be attached and sampled, which shadow maps need".into(),
    ))
}

/// A comparison sampler: `texture(sampler2DShadow, (uv, ref))` returns the share of the texels
/// around `uv` whose stored depth `d` passes `ref <= d` (lit), filtered bilinearly where the
/// format allows (four texels weighted: the hardware part of PCF). Outside the map the border
/// is depth 1, so whatever the light's frustum does not reach is lit.
pub type ComparisonSampler = Owned<vk::Sampler>;

impl ComparisonSampler {
    pub fn new(ctx: &Arc<Context>, name: &str, linear: bool) -> GpuResult<ComparisonSampler> {
        let filter = if linear {
            vk::Filter::LINEAR
        } else {
            vk::Filter::NEAREST
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL)
            .min_lod(0.0)
            .max_lod(0.0);
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device().create_sampler(&info, None) }.call("vkCreateSampler")?;
        Ok(Owned::created(ctx, name, raw))
    }
}

/// A square depth image rendered as an attachment, then sampled.
pub struct ShadowMap {
    pub depth: Image,
}

impl ShadowMap {
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        size: u32,
        format: vk::Format,
    ) -> GpuResult<ShadowMap> {
        let max = ctx.limits().max_image_dimension2_d;
        if size == 0 || size > max {
            return Err(GpuError::Unsupported(format!(
                "a {size}x{size} shadow map is outside this device's 1..={max} pixels per side"
            )));
        }
        let depth = Image::new_2d(
            ctx,
            name,
            vk::Extent2D {
                width: size,
                height: size,
            },
            format,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            vk::ImageAspectFlags::DEPTH,
            1,
        )?;
        Ok(ShadowMap { depth })
    }

    /// Clears the map and begins a depth-only rendering pass into it; viewport and scissor cover
    /// the whole map.
    pub fn begin_pass(&self, rec: &Recorder<'_>) {
        let extent = self.depth.extent();
        // The previous use of this map was the fragment shader of a main pass (frame i - 2, this
        // slot's) sampling it, or nothing. Those reads must finish before the pass overwrites it
        // (write-after-read: an execution dependency, no access to make visible); then the
        // depth tests may read and write. Old contents are discarded (UNDEFINED): the pass clears.
        let barrier = [depth_clear_barrier(
            self.depth.raw(),
            vk::PipelineStageFlags2::FRAGMENT_SHADER,
            vk::AccessFlags2::NONE,
        )];
        // The map is kept (STORE): the main pass samples it.
        let depth = cleared_depth_attachment(self.depth.view(), vk::AttachmentStoreOp::STORE);
        rec.image_barriers(&barrier);
        rec.begin_rendering(extent, &[], &depth);
    }

    /// Ends the map's pass and makes its depth readable by the main pass's fragment shaders.
    pub fn end_pass(&self, rec: &Recorder<'_>) {
        // Read-after-write: the depth writes of the pass (early and late fragment tests) must be
        // done and visible before a fragment shader samples the map, which moves from the
        // attachment layout to the read-only layout its descriptor names.
        let depth_writes = Scope(
            Scope::DEPTH_TESTS.0,
            vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        );
        let sampled = Scope(
            vk::PipelineStageFlags2::FRAGMENT_SHADER,
            vk::AccessFlags2::SHADER_SAMPLED_READ,
        );
        let barrier = [transition(
            self.depth.raw(),
            vk::ImageAspectFlags::DEPTH,
            (depth_writes, sampled),
            (
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                SHADOW_MAP_READ_LAYOUT,
            ),
        )];
        rec.end_rendering();
        rec.image_barriers(&barrier);
    }

    pub fn size(&self) -> u32 {
        self.depth.extent().width
    }
}
