//! `staging-copy`: the host writes the palettes into a host-visible staging ring, and the
//! command buffer copies the frame's region into a device-local uniform buffer
//! (`vkCmdCopyBuffer`) before the pass. The path to fast memory on a discrete GPU, where
//! host-visible memory is read over the bus; on lavapipe, whose one memory type is both, the copy
//! is pure overhead (docs/profiling.md).
//!
//! Synchronization: host writes to the staging ring are visible to the copy through the submit
//! itself (a queue submission makes earlier host writes available); barriers order the copy
//! after the last reads of the device region and before this frame's vertex shaders.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::device_palette::DevicePalette;
use super::{FrameBinding, Palette, PaletteSource, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;

pub struct StagingCopy {
    device: DevicePalette,
    /// Host-visible; the same slice layout as the device-local buffer, so one copy moves a frame.
    staging: UniformRing,
}

impl StagingCopy {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<StagingCopy> {
        let device = DevicePalette::new(ctx, UploadStrategy::StagingCopy, spec)?;
        let layout = device.layout;
        // Aligned to the device buffer's stride, so that its slices sit where the device
        // buffer's do and one copy moves a frame.
        let staging = UniformRing::with_usage(
            ctx,
            "staging-copy staging ring",
            layout.palette_bytes(),
            layout.slots(),
            vk::BufferUsageFlags::TRANSFER_SRC,
            layout.stride(),
        )?;
        Ok(StagingCopy { device, staging })
    }
}

impl PaletteSource for StagingCopy {
    fn palette(&self) -> Palette {
        Palette::Matrices(UploadStrategy::StagingCopy)
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.device.set_layout()
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let layout = self.device.layout;
        let encoding = self.palette().properties().encoding;
        let instances = layout.write_ring(&mut self.staging, frame, encoding, palettes)?;
        self.device.wrote(frame, instances);
        Ok(())
    }

    fn record_transfers(&self, rec: &Recorder<'_>, frame: u32) -> GpuResult<()> {
        let layout = self.device.layout;
        let stage = vk::PipelineStageFlags2::COPY;
        let offset = layout.offset(frame, 0);
        self.device.transfer(rec, frame, stage, |instances| {
            let region = vk::BufferCopy::default()
                .src_offset(offset)
                .dst_offset(offset)
                .size(layout.frame_span(instances));
            rec.copy_buffer(self.staging.buffer(), &self.device.buffer, &[region])
        })
    }

    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()> {
        self.device.bind_instance(at, instance);
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.staging.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.device.layout.payload(instances)
    }
}
