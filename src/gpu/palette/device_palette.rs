//! The shared core of the strategies whose shader reads device-local memory that a transfer
//! command fills (staging-copy, update-buffer): the device-local buffer with one slice per
//! (frame slot, instance), its dynamic uniform descriptor, and the two barriers around the
//! transfer.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::encoding::Encoding;
use super::layout::{PaletteLayout, offset_alignment};
use super::{FrameBinding, PaletteSpec, UploadStrategy};
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::descriptor::BufferSet;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::image::Scope;
use crate::gpu::recorder::Recorder;

pub(super) struct DevicePalette {
    pub(super) spec: PaletteSpec,
    /// Each palette on minUniformBufferOffsetAlignment, so that a dynamic offset selects it.
    pub(super) layout: PaletteLayout,
    pub(super) buffer: Buffer,
    sets: BufferSet,
    /// Palettes the host wrote per frame slot: the transfer moves only those.
    written: Vec<u32>,
}

impl DevicePalette {
    /// The device half of `strategy` (staging-copy or update-buffer), whose table row gives the
    /// name, the descriptor type and the entry encoding.
    pub(super) fn new(
        ctx: &Arc<Context>,
        strategy: UploadStrategy,
        spec: PaletteSpec,
    ) -> GpuResult<DevicePalette> {
        let props = strategy.properties();
        let (name, kind) = (props.name, props.descriptor);
        debug_assert_eq!(props.encoding, Encoding::Mat4);
        let limits = ctx.limits();
        let layout = PaletteLayout::of(&spec, props.encoding, offset_alignment(limits, kind));
        if spec.entries > spec.max_entries
            || layout.palette_bytes() > u64::from(limits.max_uniform_buffer_range)
        {
            return Err(GpuError::Unsupported(format!(
                "{name}: {} entries exceed the uniform block ({} entries) or maxUniformBufferRange ({} bytes)",
                spec.entries, spec.max_entries, limits.max_uniform_buffer_range
            )));
        }
        let buffer = Buffer::new(
            ctx,
            &format!("{name} device-local palettes"),
            layout.buffer_bytes(),
            vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let sets = BufferSet::new(
            ctx,
            &name,
            spec.binding,
            kind,
            vk::ShaderStageFlags::VERTEX,
            buffer.raw(),
            layout.palette_bytes(),
        )?;
        Ok(DevicePalette {
            spec,
            layout,
            buffer,
            sets,
            written: vec![0; spec.frames as usize],
        })
    }

    pub(super) fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.sets.layout()
    }

    /// Notes that the host wrote `instances` palettes for frame `frame`, for its transfer.
    pub(super) fn wrote(&mut self, frame: u32, instances: u32) {
        self.written[self.layout.frame_slot(frame) as usize] = instances;
    }

    /// Records `transfer`, which writes frame slot `frame`'s region (the palettes the host
    /// wrote for it, whose count it is given) at `transfer_stage`, between the two barriers it
    /// needs; nothing when the host wrote none.
    pub(super) fn transfer(
        &self,
        rec: &Recorder<'_>,
        frame: u32,
        transfer_stage: vk::PipelineStageFlags2,
        transfer: impl FnOnce(u32) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let instances = self.written[self.layout.frame_slot(frame) as usize];
        if instances == 0 {
            return Ok(());
        }
        let (offset, size) = (
            self.layout.offset(frame, 0),
            self.layout.frame_span(instances),
        );
        let region = |scopes| self.buffer.barrier(offset, size, scopes);
        // Before the transfer overwrites the region: the vertex shaders of the frame that last
        // read it (two frames ago) must be done (write-after-read). The host's fence wait
        // already ordered that submission before this one; the barrier states the hazard on
        // the queue itself, which is what synchronization validation checks.
        let transfer_write = Scope(transfer_stage, vk::AccessFlags2::TRANSFER_WRITE);
        rec.buffer_barriers(&[region((
            Scope(
                vk::PipelineStageFlags2::VERTEX_SHADER,
                vk::AccessFlags2::NONE,
            ),
            transfer_write,
        ))]);
        transfer(instances)?;
        // After the transfer: its writes must be visible to this frame's vertex shaders'
        // uniform reads (read-after-write).
        rec.buffer_barriers(&[region((
            transfer_write,
            Scope(
                vk::PipelineStageFlags2::VERTEX_SHADER,
                vk::AccessFlags2::UNIFORM_READ,
            ),
        ))]);
        Ok(())
    }

    pub(super) fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) {
        let offset = self.layout.offset(at.frame, instance) as u32;
        at.rec
            .bind_descriptor_sets(at.layout, self.spec.set, &[self.sets.set()], &[offset]);
    }
}
