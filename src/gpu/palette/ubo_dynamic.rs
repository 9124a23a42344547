//! `ubo-dynamic`, the default: each instance's palette in its own slice of a persistently mapped
//! ring, read as a uniform buffer (`mat4 bones[MAX_BONES]`, shaders/skin.vert); a draw selects
//! its slice with a dynamic offset, aligned to `minUniformBufferOffsetAlignment`. No copy: the
//! host writes where the shader reads.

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

pub struct UboDynamic {
    palette: DynamicPalette,
}

impl UboDynamic {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<UboDynamic> {
        Ok(UboDynamic {
            palette: DynamicPalette::new(
                ctx,
                "ubo-dynamic palette",
                spec,
                vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                Encoding::Mat4,
            )?,
        })
    }
}

impl PaletteSource for UboDynamic {
    fn strategy(&self) -> UploadStrategy {
        UploadStrategy::UboDynamic
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.palette.set_layout()
    }

    fn vertex_shader(&self) -> &'static [u8] {
        shaders::SKIN_VERT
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
