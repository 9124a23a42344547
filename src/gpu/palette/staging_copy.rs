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

use super::device_palette::{HostHalf, OnDevice, Region};
use super::layout::PaletteLayout;
use super::{PaletteSpec, UploadStrategy};
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;

/// The host half: a staging ring with the device buffer's slice layout, so one copy moves a
/// frame.
pub(super) struct StagingCopy {
    /// Host-visible; the same slice layout as the device-local buffer.
    staging: UniformRing,
}

impl StagingCopy {
    pub(super) fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<OnDevice<StagingCopy>> {
        OnDevice::new(ctx, spec, |layout| {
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
            Ok(StagingCopy { staging })
        })
    }
}

impl HostHalf for StagingCopy {
    const STRATEGY: UploadStrategy = UploadStrategy::StagingCopy;
    const TRANSFER_STAGE: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::COPY;

    fn write(&mut self, layout: &PaletteLayout, frame: u32, palettes: &[Mat4]) -> GpuResult<u32> {
        let encoding = Self::STRATEGY.properties().encoding;
        layout.write_ring(&mut self.staging, frame, encoding, palettes)
    }

    fn record(&self, rec: &Recorder<'_>, to: Region<'_>) -> GpuResult<()> {
        // The staging ring's slices sit where the device buffer's do: the same offsets.
        let region = vk::BufferCopy::default()
            .src_offset(to.offset)
            .dst_offset(to.offset)
            .size(to.size);
        rec.copy_buffer(self.staging.buffer(), to.buffer, &[region])
    }

    fn memory_properties(&self, _device: &Buffer) -> vk::MemoryPropertyFlags {
        self.staging.buffer().memory_properties()
    }
}
