//! Getting static data (meshes, index lists) into device-local buffers.
//!
//! Host-visible staging, then `vkCmdCopyBuffer`, then a barrier that makes the copy visible to
//! the stage that reads the data. On lavapipe every memory type is device-local and host-visible,
//! so staging is pure overhead there, but on a discrete GPU it is how data reaches fast memory.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::command::CommandPool;
use super::context::Context;
use super::error::GpuResult;
use super::image::Scope;

/// What a static buffer is for: its usage, and the reads the upload's barrier makes the copy
/// visible to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StaticUse {
    pub usage: vk::BufferUsageFlags,
    pub reader: Scope,
}

impl StaticUse {
    /// Vertex attributes, fetched by the vertex input.
    pub const VERTICES: StaticUse = StaticUse {
        usage: vk::BufferUsageFlags::VERTEX_BUFFER,
        reader: Scope(
            vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT,
            vk::AccessFlags2::VERTEX_ATTRIBUTE_READ,
        ),
    };
    /// 32-bit indices, fetched by the index input.
    pub const INDICES: StaticUse = StaticUse {
        usage: vk::BufferUsageFlags::INDEX_BUFFER,
        reader: Scope(
            vk::PipelineStageFlags2::INDEX_INPUT,
            vk::AccessFlags2::INDEX_READ,
        ),
    };
}

/// Creates a device-local buffer holding `bytes`, ready for `used`'s reads.
pub fn upload_static(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    name: &str,
    bytes: &[u8],
    used: StaticUse,
) -> GpuResult<Buffer> {
    let size = bytes.len() as u64;
    let staging = Buffer::staging(ctx, name, bytes)?;
    let buffer = Buffer::new(
        ctx,
        name,
        size,
        used.usage | vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuOnly,
    )?;
    pool.run_once_with(&format!("upload {name}"), |rec| {
        let region = vk::BufferCopy::default().size(size);
        // The copy's writes must be visible to whoever reads the buffer next (vertex input,
        // index fetch or a shader); host writes to staging are made visible by the submit itself.
        let copied = Scope(
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        let barrier = [buffer.barrier(0, vk::WHOLE_SIZE, (copied, used.reader))];
        rec.copy_buffer(&staging, &buffer, &[region])?;
        rec.buffer_barriers(&barrier);
        Ok(())
    })?;
    Ok(buffer)
}

/// Views a slice of plain-old-data values as bytes for upload.
pub fn as_bytes<T: bytemuck::Pod>(values: &[T]) -> &[u8] {
    bytemuck::cast_slice(values)
}
