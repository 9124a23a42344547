//! `ubo-mat3x4`: ubo-dynamic with 48-byte entries, the top three rows of each affine skinning
//! matrix (`mat3x4 bones[MAX_BONES]`, shaders/skin_mat3x4.vert): 25% fewer bytes per frame, paid
//! for with a transposition on the host and a rebuild of the mat4 in the shader. Each palette still
//! sits in its own ring slice, selected by a dynamic offset.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::dynamic_palette::DynamicPalette;
use super::{Encoding, PaletteSource, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::shaders;

pub struct UboMat3x4 {
    palette: DynamicPalette,
}

impl UboMat3x4 {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<UboMat3x4> {
        Ok(UboMat3x4 {
            palette: DynamicPalette::new(
                ctx,
                "ubo-mat3x4 palette",
                spec,
                vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                Encoding::AffineRows,
            )?,
        })
    }
}

impl PaletteSource for UboMat3x4 {
    fn strategy(&self) -> UploadStrategy {
        UploadStrategy::UboMat3x4
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.palette.set_layout()
    }

    fn vertex_shader(&self) -> &'static [u8] {
        shaders::SKIN_MAT3X4_VERT
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        self.palette.write(frame, palettes)
    }

    fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        frame: u32,
        instance: u32,
    ) -> GpuResult<()> {
        self.palette.bind_instance(rec, layout, frame, instance)
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.palette.memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.palette.bytes_per_frame(instances)
    }
}
