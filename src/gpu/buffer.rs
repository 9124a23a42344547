//! Buffers and their memory. Host-visible buffers stay mapped for their whole life
//! (persistent mapping); writes and reads go through `write` and `read`, which flush or
//! invalidate when the memory is not host-coherent (lavapipe's is, many real GPUs' is not).

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::Allocation;

use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};
use super::image::Scope;

pub struct Buffer {
    ctx: Arc<Context>,
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
    name: String,
}

impl Buffer {
    /// Creates a buffer of `size` bytes in `location` (`CpuToGpu` and `GpuToCpu` come mapped).
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> GpuResult<Buffer> {
        if size == 0 {
            return Err(GpuError::Unsupported(format!("buffer {name:?}: zero size")));
        }
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is destroyed in Drop (or below on failure).
        let raw = unsafe { device.create_buffer(&info, None) }.call("vkCreateBuffer")?;
        // SAFETY: raw is a live buffer of this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let allocation = ctx
            .allocate(name, requirements, location, true, || {
                format!("buffer {name:?} ({size} bytes)")
            })
            .inspect_err(|_| {
                // SAFETY: raw has no memory bound and no other user.
                unsafe { device.destroy_buffer(raw, None) };
            })?;
        let buffer = Buffer {
            ctx: ctx.clone(),
            raw,
            allocation: Some(allocation),
            size,
            name: name.to_owned(),
        };
        let alloc = buffer.allocation();
        // SAFETY: the allocation satisfies the buffer's requirements and is not bound elsewhere.
        unsafe { device.bind_buffer_memory(raw, alloc.memory(), alloc.offset()) }
            .call("vkBindBufferMemory")?;
        ctx.name(raw, name);
        Ok(buffer)
    }

    /// A host-visible transfer source named `"{name} staging"`, holding `bytes`: where data
    /// waits for the copy into device-local memory (`upload`, `texture`).
    pub fn staging(ctx: &Arc<Context>, name: &str, bytes: &[u8]) -> GpuResult<Buffer> {
        let mut staging = Buffer::new(
            ctx,
            &format!("{name} staging"),
            bytes.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        staging.write(0, bytes)?;
        Ok(staging)
    }

    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// The barrier on bytes `[offset, offset + size)` of this buffer (`0, vk::WHOLE_SIZE`: all
    /// of it): once `scopes.0` is done and before `scopes.1` begins. The caller's comment names
    /// the hazard it orders.
    pub fn barrier(
        &self,
        offset: u64,
        size: u64,
        (src, dst): (Scope, Scope),
    ) -> vk::BufferMemoryBarrier2<'static> {
        vk::BufferMemoryBarrier2::default()
            .src_stage_mask(src.0)
            .src_access_mask(src.1)
            .dst_stage_mask(dst.0)
            .dst_access_mask(dst.1)
            .buffer(self.raw)
            .offset(offset)
            .size(size)
    }

    pub fn size(&self) -> u64 {
        self.size
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    fn allocation(&self) -> &Allocation {
        self.allocation.as_ref().expect("present until Drop")
    }

    /// The memory type's property flags (which kind of memory the allocator chose).
    pub fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.allocation().memory_properties()
    }

    pub fn is_coherent(&self) -> bool {
        self.memory_properties()
            .contains(vk::MemoryPropertyFlags::HOST_COHERENT)
    }

    /// The persistently mapped bytes; `None` for device-local memory.
    pub fn mapped(&mut self) -> Option<&mut [u8]> {
        self.allocation.as_mut()?.mapped_slice_mut()
    }

    /// Copies `bytes` to `offset` and makes them visible to the device (flush if non-coherent).
    pub fn write(&mut self, offset: u64, bytes: &[u8]) -> GpuResult<()> {
        let end = offset
            .checked_add(bytes.len() as u64)
            .filter(|&end| end <= self.size)
            .ok_or_else(|| {
                GpuError::Unsupported(format!(
                    "write of {} bytes at {offset} overruns buffer {:?} of {} bytes",
                    bytes.len(),
                    self.name,
                    self.size
                ))
            })?;
        let name = self.name.clone();
        let mapped = self
            .mapped()
            .ok_or_else(|| GpuError::Unsupported(format!("buffer {name:?} is not host-visible")))?;
        mapped[offset as usize..end as usize].copy_from_slice(bytes);
        self.flush(offset, bytes.len() as u64)
    }

    /// Makes host writes in `[offset, offset+len)` available to the device. A no-op on coherent memory.
    pub fn flush(&self, offset: u64, len: u64) -> GpuResult<()> {
        // SAFETY: the range lies within this buffer's mapped allocation (see atom_range).
        self.on_mapped_range(offset, len, |device, ranges| unsafe {
            device
                .flush_mapped_memory_ranges(ranges)
                .call("vkFlushMappedMemoryRanges")
        })
    }

    /// Makes device writes in `[offset, offset+len)` visible to the host. A no-op on coherent memory.
    pub fn invalidate(&self, offset: u64, len: u64) -> GpuResult<()> {
        // SAFETY: as in flush.
        self.on_mapped_range(offset, len, |device, ranges| unsafe {
            device
                .invalidate_mapped_memory_ranges(ranges)
                .call("vkInvalidateMappedMemoryRanges")
        })
    }

    /// Runs `call` (a flush or an invalidate) on the atom-aligned range around
    /// `[offset, offset+len)`; nothing on coherent memory or for an empty range.
    fn on_mapped_range(
        &self,
        offset: u64,
        len: u64,
        call: impl FnOnce(&ash::Device, &[vk::MappedMemoryRange<'static>]) -> GpuResult<()>,
    ) -> GpuResult<()> {
        if self.is_coherent() || len == 0 {
            return Ok(());
        }
        call(self.ctx.device(), &[self.atom_range(offset, len)])
    }

    /// Reads the mapped bytes after making device writes visible.
    pub fn read(&mut self) -> GpuResult<&[u8]> {
        self.invalidate(0, self.size)?;
        let (name, size) = (self.name.clone(), self.size as usize);
        // The allocation may be larger than the buffer; only the buffer's bytes are meaningful.
        self.mapped()
            .map(|m| &m[..size])
            .ok_or_else(|| GpuError::Unsupported(format!("buffer {name:?} is not host-visible")))
    }

    /// Flush and invalidate ranges must start and end on `nonCoherentAtomSize` multiples of the
    /// memory object. gpu-allocator's blocks are large and atom-aligned, so rounding outwards
    /// stays inside the block; a dedicated allocation ends exactly at its size, so there the
    /// range runs to the end (`WHOLE_SIZE`).
    fn atom_range(&self, offset: u64, len: u64) -> vk::MappedMemoryRange<'static> {
        let atom = self.ctx.limits().non_coherent_atom_size.max(1);
        let alloc = self.allocation();
        let start = alloc.offset() + offset;
        let aligned_start = start / atom * atom;
        let end = (start + len).div_ceil(atom) * atom;
        let size = if alloc.is_dedicated() {
            vk::WHOLE_SIZE
        } else {
            end - aligned_start
        };
        // SAFETY: reading the memory handle of a live allocation.
        let memory = unsafe { alloc.memory() };
        vk::MappedMemoryRange::default()
            .memory(memory)
            .offset(aligned_start)
            .size(size)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the buffer (frames wait on their
        // fences before dropping resources); the allocation is freed after the buffer.
        unsafe { self.ctx.device().destroy_buffer(self.raw, None) };
        if let Some(allocation) = self.allocation.take() {
            let _ = self.ctx.allocator().free(allocation);
        }
    }
}
