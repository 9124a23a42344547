//! `ssbo-dynamic`: ubo-dynamic with a storage buffer. Each instance's palette in its own slice
//! of a persistently mapped ring, read as `readonly buffer Bones { mat4 bones[]; }` (std430,
//! shaders/skin_ssbo.vert), selected by a dynamic offset aligned to `minStorageBufferOffsetAlignment`.
//! Storage buffers have no 64 KiB range limit, and on many GPUs a different (often slower) read path.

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

pub struct SsboDynamic {
    palette: DynamicPalette,
}

impl SsboDynamic {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<SsboDynamic> {
        Ok(SsboDynamic {
            palette: DynamicPalette::new(
                ctx,
                "ssbo-dynamic palette",
                spec,
                vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
                Encoding::Mat4,
            )?,
        })
    }
}

impl PaletteSource for SsboDynamic {
    fn strategy(&self) -> UploadStrategy {
        UploadStrategy::SsboDynamic
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.palette.set_layout()
    }

    fn vertex_shader(&self) -> &'static [u8] {
        shaders::SKIN_SSBO_VERT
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
