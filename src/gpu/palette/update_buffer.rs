//! `update-buffer`: the palettes travel inside the command buffer. The host packs the frame's
//! palettes (with the device's offset alignment between them) into memory of its own, and
//! recording turns them into `vkCmdUpdateBuffer` calls of at most 65536 bytes each (the Vulkan
//! limit) into a device-local uniform buffer; the driver copies the bytes into the command
//! buffer while recording. Meant for small, infrequent updates: a frame of 1024 palettes of 1024
//! bones is a thousand such calls.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::device_palette::{HostHalf, OnDevice, Region};
use super::layout::PaletteLayout;
use super::{PaletteSpec, UploadStrategy};
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;
use crate::gpu::recorder::{Recorder, UPDATE_BUFFER_MAX_BYTES};

/// The host half: the packed bytes of each frame slot, recorded into the command buffer.
pub(super) struct UpdateBuffer {
    /// Per frame slot, the packed bytes of its palettes, laid out as in the device buffer.
    packed: Vec<Vec<u8>>,
}

impl UpdateBuffer {
    pub(super) fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<OnDevice<UpdateBuffer>> {
        OnDevice::new(ctx, spec, |layout| {
            let span = layout.frame_span(spec.instances) as usize;
            Ok(UpdateBuffer {
                packed: vec![vec![0; span]; spec.frames as usize],
            })
        })
    }
}

impl HostHalf for UpdateBuffer {
    const STRATEGY: UploadStrategy = UploadStrategy::UpdateBuffer;
    // vkCmdUpdateBuffer is a transfer command (the clear stage in synchronization2's terms);
    // ALL_TRANSFER names it whichever transfer stage a driver files it under.
    const TRANSFER_STAGE: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::ALL_TRANSFER;

    fn write(&mut self, layout: &PaletteLayout, frame: u32, palettes: &[Mat4]) -> GpuResult<u32> {
        let instances = layout.count(palettes)?;
        let slot = layout.frame_slot(frame) as usize;
        let encoding = Self::STRATEGY.properties().encoding;
        layout.scatter(encoding, palettes, &mut self.packed[slot]);
        Ok(instances)
    }

    fn record(&self, rec: &Recorder<'_>, to: Region<'_>) -> GpuResult<()> {
        // Every piece is a multiple of 4 bytes: palettes are 64-byte matrices and the
        // stride is a multiple of the (power-of-two) offset alignment.
        let packed = &self.packed[to.slot][..to.size as usize];
        for (k, piece) in packed.chunks(UPDATE_BUFFER_MAX_BYTES).enumerate() {
            let offset = to.offset + (k * UPDATE_BUFFER_MAX_BYTES) as u64;
            rec.update_buffer(to.buffer, offset, piece)?;
        }
        Ok(())
    }

    fn memory_properties(&self, device: &Buffer) -> vk::MemoryPropertyFlags {
        // The host writes ordinary memory; the device buffer is what the shader reads.
        device.memory_properties()
    }
}
