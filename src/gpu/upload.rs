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

/// Creates a device-local buffer holding `bytes`, ready for `dst_stage`/`dst_access` reads.
pub fn upload_static(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    name: &str,
    bytes: &[u8],
    usage: vk::BufferUsageFlags,
    dst_stage: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
) -> GpuResult<Buffer> {
    let size = bytes.len() as u64;
    let staging = Buffer::staging(ctx, name, bytes)?;
    let buffer = Buffer::new(
        ctx,
        name,
        size,
        usage | vk::BufferUsageFlags::TRANSFER_DST,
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
        let barrier = [buffer.barrier(0, vk::WHOLE_SIZE, (copied, Scope(dst_stage, dst_access)))];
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

/// A device-local vertex buffer holding `bytes`, ready for vertex attribute fetch.
pub fn upload_vertices(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    name: &str,
    bytes: &[u8],
) -> GpuResult<Buffer> {
    upload_static(
        ctx,
        pool,
        name,
        bytes,
        vk::BufferUsageFlags::VERTEX_BUFFER,
        vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT,
        vk::AccessFlags2::VERTEX_ATTRIBUTE_READ,
    )
}

/// A device-local index buffer holding `indices`, ready for index fetch.
pub fn upload_indices(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    name: &str,
    indices: &[u32],
) -> GpuResult<Buffer> {
    upload_static(
        ctx,
        pool,
        name,
        as_bytes(indices),
        vk::BufferUsageFlags::INDEX_BUFFER,
        vk::PipelineStageFlags2::INDEX_INPUT,
        vk::AccessFlags2::INDEX_READ,
    )
}
