//! The palette of dual quaternion skinning (`--skinning dqs`): each bone's unit dual quaternion,
//! 2 vec4 = 32 bytes against 64 for a mat4, in a persistently mapped ring read as a uniform
//! buffer (`vec4 dq[2 * MAX_BONES]`, shaders/skin_dqs.vert) and selected by a dynamic offset,
//! exactly as `ubo-dynamic` does with matrices.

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
        UploadStrategy::UboDualQuat,
        spec,
        vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        Encoding::DualQuat,
        shaders::SKIN_DQS_VERT,
    )
}
