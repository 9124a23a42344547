//! The upload half of `cpu-skinning`: skinned vertices, recomputed on the CPU every frame
//! (`crate::skin::batch`), written into a persistently mapped ring of vertex-buffer slices, one
//! per (frame slot, instance), and bound as vertex buffer 0 before each draw. The same ring
//! discipline as the palettes, with the mesh's whole vertex data in place of the palette.

use std::sync::Arc;

use ash::vk;

use super::layout::PaletteLayout;
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;

/// Slices start on 16 bytes: every vertex attribute format marionette uses is 4-byte aligned,
/// and 16 keeps each slice on a vec4 boundary.
const SLICE_ALIGNMENT: u64 = 16;

pub struct VertexStream {
    ring: UniformRing,
    /// The slots of the palettes' layout, each holding one instance's vertices as its one entry.
    layout: PaletteLayout,
}

impl VertexStream {
    /// `bytes_per_instance` bytes of vertex data for each of `instances` draws per frame.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        bytes_per_instance: u64,
        instances: u32,
        frames: u32,
    ) -> GpuResult<VertexStream> {
        let layout = PaletteLayout::new(frames, instances, 1, bytes_per_instance, SLICE_ALIGNMENT);
        let ring = UniformRing::with_usage(
            ctx,
            name,
            bytes_per_instance,
            layout.slots(),
            vk::BufferUsageFlags::VERTEX_BUFFER,
            SLICE_ALIGNMENT,
        )?;
        Ok(VertexStream { ring, layout })
    }

    /// Writes frame slot `frame`'s vertices: `bytes` holds one instance's data after another.
    pub fn write(&mut self, frame: u32, bytes: &[u8]) -> GpuResult<()> {
        let per = self.layout.palette_bytes() as usize;
        let instances = bytes.len() / per.max(1);
        if !bytes.len().is_multiple_of(per.max(1))
            || instances == 0
            || instances > self.layout.instances() as usize
        {
            return Err(GpuError::Unsupported(format!(
                "{} bytes are not 1 to {} instances of {per} bytes",
                bytes.len(),
                self.layout.instances()
            )));
        }
        let first = self.layout.slot(frame, 0);
        let stride = self.layout.stride() as usize;
        let dst = self.ring.slices_mut(first, instances as u32)?;
        if stride == per {
            dst[..bytes.len()].copy_from_slice(bytes);
        } else {
            for (i, chunk) in bytes.chunks_exact(per).enumerate() {
                dst[i * stride..i * stride + per].copy_from_slice(chunk);
            }
        }
        self.ring.flush_slices(first, instances as u32)
    }

    /// Binds instance `instance`'s vertices of frame slot `frame` as vertex buffer `binding`.
    pub fn bind_instance(&self, rec: &Recorder<'_>, binding: u32, frame: u32, instance: u32) {
        rec.bind_vertex_buffers(binding, &[self.instance_vertices(frame, instance)]);
    }

    /// Where instance `instance`'s vertices of frame slot `frame` lie: the buffer and the byte
    /// offset to bind it at.
    pub fn instance_vertices(&self, frame: u32, instance: u32) -> (&Buffer, u64) {
        (self.ring.buffer(), self.layout.offset(frame, instance))
    }

    pub fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    pub fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.layout.payload(instances)
    }
}
