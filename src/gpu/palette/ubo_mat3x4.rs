//! `ubo-mat3x4`: ubo-dynamic with 48-byte entries, the top three rows of each affine skinning
//! matrix (`mat3x4 bones[MAX_BONES]`, shaders/skin_mat3x4.vert): 25% fewer bytes per frame, paid
//! for with a transposition on the host and a rebuild of the mat4 in the shader. Each palette still
//! sits in its own ring slice, selected by a dynamic offset.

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
        UploadStrategy::UboMat3x4,
        spec,
        vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        Encoding::AffineRows,
        shaders::SKIN_MAT3X4_VERT,
    )
}
