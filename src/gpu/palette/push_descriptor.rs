//! `push-descriptor` (`VK_KHR_push_descriptor`): the palettes sit in a persistently mapped ring
//! as for ubo-dynamic, but no descriptor set exists: before each draw,
//! `vkCmdPushDescriptorSetKHR` writes the palette's buffer range straight into the command
//! buffer. Set 1's layout carries the PUSH_DESCRIPTOR flag, and its binding is a plain
//! (non-dynamic) uniform buffer, whose offset must still be a multiple of
//! `minUniformBufferOffsetAlignment`.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::encoding::{Encoding, scatter};
use super::{PaletteSource, PaletteSpec, UploadStrategy, check_palette_len};
use crate::gpu::context::Context;
use crate::gpu::descriptor::DescriptorSetLayout;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;
use crate::gpu::shaders;

const KIND: vk::DescriptorType = vk::DescriptorType::UNIFORM_BUFFER;

pub struct PushDescriptor {
    spec: PaletteSpec,
    /// One slice per (frame slot, instance), as in ubo-dynamic.
    ring: UniformRing,
    layout: DescriptorSetLayout,
}

impl PushDescriptor {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<PushDescriptor> {
        if spec.entries > spec.max_entries {
            return Err(GpuError::Unsupported(format!(
                "push-descriptor: {} entries, but the shader's uniform block holds {}",
                spec.entries, spec.max_entries
            )));
        }
        let palette_bytes = u64::from(spec.entries) * 64;
        let limits = ctx.limits();
        if palette_bytes > u64::from(limits.max_uniform_buffer_range) {
            return Err(GpuError::Unsupported(format!(
                "push-descriptor: a palette of {palette_bytes} bytes exceeds maxUniformBufferRange {}",
                limits.max_uniform_buffer_range
            )));
        }
        let ring = UniformRing::with_usage(
            ctx,
            "push-descriptor palettes",
            palette_bytes,
            spec.frames * spec.instances,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            limits.min_uniform_buffer_offset_alignment,
        )?;
        let layout = DescriptorSetLayout::new(
            ctx,
            "push-descriptor set layout",
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(spec.binding)
                .descriptor_type(KIND)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX)],
            vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR,
        )?;
        Ok(PushDescriptor { spec, ring, layout })
    }

    fn slot(&self, frame: u32, instance: u32) -> u32 {
        (frame % self.spec.frames) * self.spec.instances + instance
    }
}

impl PaletteSource for PushDescriptor {
    fn strategy(&self) -> UploadStrategy {
        UploadStrategy::PushDescriptor
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.layout.raw()
    }

    fn vertex_shader(&self) -> &'static [u8] {
        shaders::SKIN_VERT
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = check_palette_len(&self.spec, palettes)?;
        let first = self.slot(frame, 0);
        let stride = self.ring.stride() as usize;
        let dst = self.ring.slices_mut(first, instances)?;
        scatter(
            Encoding::Mat4,
            palettes,
            self.spec.entries as usize,
            stride,
            dst,
        );
        self.ring.flush_slices(first, instances)
    }

    fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        frame: u32,
        instance: u32,
    ) -> GpuResult<()> {
        let offset = u64::from(self.ring.offset(self.slot(frame, instance)));
        rec.push_buffer_descriptor(
            layout,
            self.spec.set,
            self.spec.binding,
            KIND,
            self.ring.buffer(),
            offset,
            self.ring.slice_size(),
        )
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        u64::from(instances) * u64::from(self.spec.entries) * 64
    }
}
