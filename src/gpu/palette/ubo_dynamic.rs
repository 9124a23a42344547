//! `ubo-dynamic`, the default: each instance's palette in its own slice of a persistently mapped
//! ring, read as a uniform buffer (`mat4 bones[MAX_BONES]`, shaders/skin.vert); a draw selects
//! its slice with a dynamic offset, aligned to `minUniformBufferOffsetAlignment`. No copy: the
//! host writes where the shader reads.

use std::sync::Arc;

use ash::vk;

use super::dynamic_palette::DynamicPalette;
use super::{Encoding, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;
use crate::gpu::shaders;

pub(super) fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<DynamicPalette> {
    DynamicPalette::new(
        ctx,
        UploadStrategy::UboDynamic,
        spec,
        vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        Encoding::Mat4,
        shaders::SKIN_VERT,
    )
}
