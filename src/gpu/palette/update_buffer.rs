//! `update-buffer`: the palettes travel inside the command buffer. The host packs the frame's
//! palettes (with the device's offset alignment between them) into memory of its own, and
//! recording turns them into `vkCmdUpdateBuffer` calls of at most 65536 bytes each (the Vulkan
//! limit) into a device-local uniform buffer; the driver copies the bytes into the command
//! buffer while recording. Meant for small, infrequent updates: a frame of 1024 palettes of 1024
//! bones is a thousand such calls.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::device_palette::DevicePalette;
use super::{FrameBinding, Palette, PaletteSource, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;
use crate::gpu::recorder::{Recorder, UPDATE_BUFFER_MAX_BYTES};

pub struct UpdateBuffer {
    device: DevicePalette,
    /// Per frame slot, the packed bytes of its palettes, laid out as in the device buffer.
    packed: Vec<Vec<u8>>,
}

impl UpdateBuffer {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<UpdateBuffer> {
        let device = DevicePalette::new(ctx, UploadStrategy::UpdateBuffer, spec)?;
        let span = device.layout.frame_span(spec.instances) as usize;
        Ok(UpdateBuffer {
            device,
            packed: vec![vec![0; span]; spec.frames as usize],
        })
    }
}

impl PaletteSource for UpdateBuffer {
    fn palette(&self) -> Palette {
        Palette::Matrices(UploadStrategy::UpdateBuffer)
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.device.set_layout()
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let layout = self.device.layout;
        let instances = layout.count(palettes)?;
        let slot = layout.frame_slot(frame) as usize;
        let encoding = self.palette().properties().encoding;
        layout.scatter(encoding, palettes, &mut self.packed[slot]);
        self.device.wrote(frame, instances);
        Ok(())
    }

    fn record_transfers(&self, rec: &Recorder<'_>, frame: u32) -> GpuResult<()> {
        let layout = self.device.layout;
        let slot = layout.frame_slot(frame) as usize;
        // vkCmdUpdateBuffer is a transfer command (the clear stage in synchronization2's terms);
        // ALL_TRANSFER names it whichever transfer stage a driver files it under.
        let stage = vk::PipelineStageFlags2::ALL_TRANSFER;
        let base = layout.offset(frame, 0);
        self.device.transfer(rec, frame, stage, |instances| {
            let span = layout.frame_span(instances) as usize;
            // Every piece is a multiple of 4 bytes: palettes are 64-byte matrices and the
            // stride is a multiple of the (power-of-two) offset alignment.
            for (k, piece) in self.packed[slot][..span]
                .chunks(UPDATE_BUFFER_MAX_BYTES)
                .enumerate()
            {
                let offset = base + (k * UPDATE_BUFFER_MAX_BYTES) as u64;
                rec.update_buffer(&self.device.buffer, offset, piece)?;
            }
            Ok(())
        })
    }

    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()> {
        self.device.bind_instance(at, instance);
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        // The host writes ordinary memory; the device buffer is what the shader reads.
        self.device.buffer.memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.device.layout.payload(instances)
    }
}
