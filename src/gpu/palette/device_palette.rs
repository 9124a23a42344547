//! The shared core of the strategies whose shader reads device-local memory that a transfer
//! command fills (staging-copy, update-buffer): the device-local buffer with one slice per
//! (frame slot, instance), its dynamic uniform descriptor, and the two barriers around the
//! transfer. `OnDevice` joins it to a strategy's host half (`HostHalf`: where the host writes
//! and the transfer command), and is the strategy's `PaletteSource`.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;
use gpu_allocator::MemoryLocation;

use super::encoding::Encoding;
use super::layout::{PaletteLayout, offset_alignment};
use super::{FrameBinding, Palette, PaletteSource, PaletteSpec, UploadStrategy, one_palette_set};
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::descriptor::BufferSet;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::image::Scope;
use crate::gpu::recorder::Recorder;

struct DevicePalette {
    spec: PaletteSpec,
    /// Each palette on minUniformBufferOffsetAlignment, so that a dynamic offset selects it.
    layout: PaletteLayout,
    buffer: Buffer,
    sets: BufferSet,
    /// Palettes the host wrote per frame slot: the transfer moves only those.
    written: Vec<u32>,
}

impl DevicePalette {
    /// The device half of `strategy` (staging-copy or update-buffer), whose table row gives the
    /// name, the descriptor type and the entry encoding.
    fn new(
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
        let sets = one_palette_set(ctx, name, &spec, kind, buffer.raw(), &layout)?;
        Ok(DevicePalette {
            spec,
            layout,
            buffer,
            sets,
            written: vec![0; spec.frames as usize],
        })
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.sets.layout()
    }

    /// Notes that the host wrote `instances` palettes for frame `frame`, for its transfer.
    fn wrote(&mut self, frame: u32, instances: u32) {
        self.written[self.layout.frame_slot(frame) as usize] = instances;
    }

    /// Records `transfer`, which writes frame slot `frame`'s region (the palettes the host
    /// wrote for it) at `transfer_stage`, between the two barriers that region needs; nothing
    /// when the host wrote none.
    fn transfer(
        &self,
        rec: &Recorder<'_>,
        frame: u32,
        transfer_stage: vk::PipelineStageFlags2,
        transfer: impl FnOnce(Region<'_>) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let slot = self.layout.frame_slot(frame) as usize;
        let instances = self.written[slot];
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
        transfer(Region {
            buffer: &self.buffer,
            slot,
            offset,
            size,
        })?;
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

    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) {
        let offset = self.layout.offset(at.frame, instance) as u32;
        at.rec
            .bind_descriptor_sets(at.layout, self.spec.set, &[self.sets.set()], &[offset]);
    }
}

/// The part of the device buffer one frame's transfer writes, and its barriers guard: the
/// palettes the host wrote for frame slot `slot`, `size` bytes from byte `offset`.
#[derive(Clone, Copy)]
pub(super) struct Region<'a> {
    pub(super) buffer: &'a Buffer,
    pub(super) slot: usize,
    pub(super) offset: u64,
    pub(super) size: u64,
}

/// What a strategy on device-local memory adds to `DevicePalette`: where the host writes the
/// palettes, and the transfer command that moves a frame's into the device buffer.
pub(super) trait HostHalf {
    /// The strategy's row of the properties table.
    const STRATEGY: UploadStrategy;
    /// The stage the transfer command runs at, for the barriers around it.
    const TRANSFER_STAGE: vk::PipelineStageFlags2;

    /// Writes frame slot `frame`'s palettes where the transfer reads them; returns how many
    /// palettes `palettes` holds.
    fn write(&mut self, layout: &PaletteLayout, frame: u32, palettes: &[Mat4]) -> GpuResult<u32>;

    /// Records the transfer that fills `to` (between `DevicePalette::transfer`'s barriers).
    fn record(&self, rec: &Recorder<'_>, to: Region<'_>) -> GpuResult<()>;

    /// The property flags of the memory the host writes.
    fn memory_properties(&self, device: &Buffer) -> vk::MemoryPropertyFlags;
}

/// A strategy whose shader reads device-local memory: the device half every such strategy
/// shares, and the strategy's own host half.
pub(super) struct OnDevice<H> {
    device: DevicePalette,
    host: H,
}

impl<H: HostHalf> OnDevice<H> {
    /// The device half of `H::STRATEGY` for `spec`, and the host half `host` makes for its
    /// layout.
    pub(super) fn new(
        ctx: &Arc<Context>,
        spec: PaletteSpec,
        host: impl FnOnce(&PaletteLayout) -> GpuResult<H>,
    ) -> GpuResult<OnDevice<H>> {
        let device = DevicePalette::new(ctx, H::STRATEGY, spec)?;
        let host = host(&device.layout)?;
        Ok(OnDevice { device, host })
    }
}

impl<H: HostHalf> PaletteSource for OnDevice<H> {
    fn palette(&self) -> Palette {
        Palette::Matrices(H::STRATEGY)
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.device.set_layout()
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = self.host.write(&self.device.layout, frame, palettes)?;
        self.device.wrote(frame, instances);
        Ok(())
    }

    fn record_transfers(&self, rec: &Recorder<'_>, frame: u32) -> GpuResult<()> {
        let to = |region: Region<'_>| self.host.record(rec, region);
        self.device.transfer(rec, frame, H::TRANSFER_STAGE, to)
    }

    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()> {
        self.device.bind_instance(at, instance);
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.host.memory_properties(&self.device.buffer)
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.device.layout.payload(instances)
    }
}
