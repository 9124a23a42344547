//! A persistently mapped ring of per-frame slices, one per frame in flight, bound with a
//! dynamic offset. It is how per-frame data (the bone palette, the scene uniforms) reaches the
//! GPU without a copy: the host writes the slice of frame `i % N` directly into mapped memory.
//!
//! Correctness rests on one rule: slice `k` is written only after the fence of the frame that
//! last read it has signalled. `FrameSlot` owners enforce it by waiting on their fence before
//! calling `write`. Non-coherent memory is flushed after each write.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::context::Context;
use super::error::{GpuError, GpuResult};

pub struct UniformRing {
    buffer: Buffer,
    slice_size: u64,
    stride: u64,
    slices: u32,
    kind: Option<vk::DescriptorType>,
}

/// Rounds `size` up to a multiple of `alignment` (a power of two, or 0/1 for none).
pub fn align_up(size: u64, alignment: u64) -> u64 {
    if alignment <= 1 {
        size
    } else {
        size.div_ceil(alignment) * alignment
    }
}

impl UniformRing {
    /// `slices` slices of `slice_size` bytes each, as uniform (`UNIFORM_BUFFER_DYNAMIC`) or storage
    /// (`STORAGE_BUFFER_DYNAMIC`) data. Each slice starts on the device's offset alignment.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        slice_size: u64,
        slices: u32,
        kind: vk::DescriptorType,
    ) -> GpuResult<UniformRing> {
        let limits = ctx.limits();
        let (usage, alignment, max_range) = match kind {
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC => (
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                limits.min_uniform_buffer_offset_alignment,
                u64::from(limits.max_uniform_buffer_range),
            ),
            vk::DescriptorType::STORAGE_BUFFER_DYNAMIC => (
                vk::BufferUsageFlags::STORAGE_BUFFER,
                limits.min_storage_buffer_offset_alignment,
                u64::from(limits.max_storage_buffer_range),
            ),
            other => {
                return Err(GpuError::Unsupported(format!(
                    "ring {name:?}: descriptor type {other:?}"
                )));
            }
        };
        if slice_size > max_range {
            return Err(GpuError::Unsupported(format!(
                "ring {name:?}: a slice of {slice_size} bytes exceeds this device's range limit of {max_range} bytes"
            )));
        }
        let mut ring = UniformRing::with_usage(ctx, name, slice_size, slices, usage, alignment)?;
        ring.kind = Some(kind);
        Ok(ring)
    }

    /// A ring for data that no descriptor type describes (vertex data, transfer sources): `usage`
    /// says what the buffer is for, `alignment` where each slice must start.
    pub fn with_usage(
        ctx: &Arc<Context>,
        name: &str,
        slice_size: u64,
        slices: u32,
        usage: vk::BufferUsageFlags,
        alignment: u64,
    ) -> GpuResult<UniformRing> {
        let stride = align_up(slice_size.max(1), alignment);
        let buffer = Buffer::new(
            ctx,
            name,
            stride * u64::from(slices.max(1)),
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        Ok(UniformRing {
            buffer,
            slice_size,
            stride,
            slices: slices.max(1),
            kind: None,
        })
    }

    pub fn buffer(&self) -> &Buffer {
        &self.buffer
    }

    pub fn slice_size(&self) -> u64 {
        self.slice_size
    }

    /// Distance between slices: the slice size rounded up to the offset alignment.
    pub fn stride(&self) -> u64 {
        self.stride
    }

    pub fn slices(&self) -> u32 {
        self.slices
    }

    /// The descriptor type the ring was made for (`None` for `with_usage` rings).
    pub fn descriptor_type(&self) -> Option<vk::DescriptorType> {
        self.kind
    }

    /// The dynamic offset that selects slice `slot`.
    pub fn offset(&self, slot: u32) -> u32 {
        (u64::from(slot % self.slices) * self.stride) as u32
    }

    /// Writes `bytes` at the start of slice `slot` and flushes them. The caller has waited for the
    /// fence of the frame that last read this slice.
    pub fn write(&mut self, slot: u32, bytes: &[u8]) -> GpuResult<()> {
        if bytes.len() as u64 > self.slice_size {
            return Err(GpuError::Unsupported(format!(
                "ring {:?}: {} bytes do not fit a {}-byte slice",
                self.buffer.name(),
                bytes.len(),
                self.slice_size
            )));
        }
        let offset = u64::from(self.offset(slot));
        self.buffer.write(offset, bytes)
    }

    /// The mapped bytes of slice `slot`, for callers that fill it in place; call `flush` after.
    pub fn slice_mut(&mut self, slot: u32) -> GpuResult<&mut [u8]> {
        let offset = self.offset(slot) as usize;
        let size = self.slice_size as usize;
        let name = self.buffer.name().to_owned();
        self.buffer
            .mapped()
            .map(|m| &mut m[offset..offset + size])
            .ok_or_else(|| GpuError::Unsupported(format!("ring {name:?} is not mapped")))
    }

    /// The mapped bytes of `count` consecutive slices from `first` on (padding included), for
    /// callers that fill several slices at once; call `flush_slices` after.
    pub fn slices_mut(&mut self, first: u32, count: u32) -> GpuResult<&mut [u8]> {
        let start = self.stride * u64::from(first);
        let end = self.stride * u64::from(first + count);
        let name = self.buffer.name().to_owned();
        if count == 0 || end > self.buffer.size() {
            return Err(GpuError::Unsupported(format!(
                "ring {name:?}: slices {first}..{} do not exist",
                first + count
            )));
        }
        self.buffer
            .mapped()
            .map(|m| &mut m[start as usize..end as usize])
            .ok_or_else(|| GpuError::Unsupported(format!("ring {name:?} is not mapped")))
    }

    /// Makes `count` slices from `first` on visible to the device (one flush for all of them).
    pub fn flush_slices(&self, first: u32, count: u32) -> GpuResult<()> {
        self.buffer.flush(
            self.stride * u64::from(first),
            self.stride * u64::from(count),
        )
    }

    /// Makes `len` bytes at the start of slice `slot` visible to the device (non-coherent memory).
    pub fn flush(&self, slot: u32, len: u64) -> GpuResult<()> {
        self.buffer.flush(u64::from(self.offset(slot)), len)
    }
}
