//! The shared core of the strategies whose shader reads device-local memory that a transfer
//! command fills (staging-copy, update-buffer): the device-local buffer with one slice per
//! (frame slot, instance), its dynamic uniform descriptor, and the two barriers around the
//! transfer.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::PaletteSpec;
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::align_up;

const KIND: vk::DescriptorType = vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC;

pub(super) struct DevicePalette {
    pub(super) spec: PaletteSpec,
    pub(super) buffer: Buffer,
    /// Distance between palettes: one palette rounded up to minUniformBufferOffsetAlignment.
    pub(super) stride: u64,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    layout: DescriptorSetLayout,
}

impl DevicePalette {
    pub(super) fn new(
        ctx: &Arc<Context>,
        name: &str,
        spec: PaletteSpec,
    ) -> GpuResult<DevicePalette> {
        let limits = ctx.limits();
        let palette_bytes = u64::from(spec.entries) * 64;
        if spec.entries > spec.max_entries
            || palette_bytes > u64::from(limits.max_uniform_buffer_range)
        {
            return Err(GpuError::Unsupported(format!(
                "{name}: {} entries exceed the uniform block ({} entries) or maxUniformBufferRange ({} bytes)",
                spec.entries, spec.max_entries, limits.max_uniform_buffer_range
            )));
        }
        let stride = align_up(palette_bytes, limits.min_uniform_buffer_offset_alignment);
        let buffer = Buffer::new(
            ctx,
            &format!("{name} device-local palettes"),
            stride * u64::from(spec.frames * spec.instances),
            vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let layout = DescriptorSetLayout::new(
            ctx,
            &format!("{name} set layout"),
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(spec.binding)
                .descriptor_type(KIND)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX)],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let pool = DescriptorPool::new(
            ctx,
            &format!("{name} descriptors"),
            1,
            &[vk::DescriptorPoolSize {
                ty: KIND,
                descriptor_count: 1,
            }],
        )?;
        let set = pool.allocate(&format!("{name} set"), &layout)?;
        descriptor::write_buffer(ctx, set, spec.binding, KIND, buffer.raw(), 0, palette_bytes);
        Ok(DevicePalette {
            spec,
            buffer,
            stride,
            set,
            _pool: pool,
            layout,
        })
    }

    pub(super) fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.layout.raw()
    }

    /// Byte offset of palette `instance` of frame slot `frame`.
    pub(super) fn offset(&self, frame: u32, instance: u32) -> u64 {
        u64::from((frame % self.spec.frames) * self.spec.instances + instance) * self.stride
    }

    /// Bytes of frame slot `frame`'s region for `instances` palettes (padding between them included).
    pub(super) fn frame_span(&self, instances: u32) -> u64 {
        u64::from(instances.saturating_sub(1)) * self.stride + u64::from(self.spec.entries) * 64
    }

    /// Before the transfer overwrites frame slot `frame`'s region: the vertex shaders of the
    /// frame that last read it (two frames ago) must be done (write-after-read). The host's
    /// fence wait already ordered that submission before this one; the barrier states the
    /// hazard on the queue itself, which is what synchronization validation checks.
    pub(super) fn before_transfer(
        &self,
        rec: &Recorder<'_>,
        frame: u32,
        instances: u32,
        transfer_stage: vk::PipelineStageFlags2,
    ) {
        let barrier = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::VERTEX_SHADER)
            .src_access_mask(vk::AccessFlags2::NONE)
            .dst_stage_mask(transfer_stage)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .buffer(self.buffer.raw())
            .offset(self.offset(frame, 0))
            .size(self.frame_span(instances))];
        rec.buffer_barriers(&barrier);
    }

    /// After the transfer: its writes must be visible to this frame's vertex shaders' uniform
    /// reads (read-after-write).
    pub(super) fn after_transfer(
        &self,
        rec: &Recorder<'_>,
        frame: u32,
        instances: u32,
        transfer_stage: vk::PipelineStageFlags2,
    ) {
        let barrier = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(transfer_stage)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::VERTEX_SHADER)
            .dst_access_mask(vk::AccessFlags2::UNIFORM_READ)
            .buffer(self.buffer.raw())
            .offset(self.offset(frame, 0))
            .size(self.frame_span(instances))];
        rec.buffer_barriers(&barrier);
    }

    pub(super) fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        frame: u32,
        instance: u32,
    ) {
        let offset = self.offset(frame, instance) as u32;
        rec.bind_descriptor_sets(layout, self.spec.set, &[self.set], &[offset]);
    }
}
