//! `ssbo-dynamic`: ubo-dynamic with a storage buffer. Each instance's palette in its own slice
//! of a persistently mapped ring, read as `readonly buffer Bones { mat4 bones[]; }` (std430,
//! shaders/skin_ssbo.vert), selected by a dynamic offset aligned to `minStorageBufferOffsetAlignment`.
//! Storage buffers have no 64 KiB range limit, and on many GPUs a different (often slower) read path.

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
        UploadStrategy::SsboDynamic,
        spec,
        vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
        Encoding::Mat4,
        shaders::SKIN_SSBO_VERT,
    )
}
