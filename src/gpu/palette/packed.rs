//! Every instance's palette back to back, without padding, in one storage-buffer range per
//! frame slot: a persistently mapped ring with one slice per frame in flight, one descriptor
//! that covers a whole frame's palettes, and a dynamic offset that picks the frame. A shader
//! finds instance `i`'s bone `k` at `bones[i * entries + k]`.
//!
//! `ssbo-indexed` (the first bone pushed per draw) and `instanced` (`gl_InstanceIndex` of one
//! draw), both in `indexed.rs`, and the compute pre-skinning (`crate::gpu::compute_skin`, the workgroup's instance)
//! read their palettes this way; they differ only in how a shader learns its instance.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::PaletteSpec;
use super::encoding::Encoding;
use super::layout::PaletteLayout;
use crate::gpu::buffer::Buffer;
use crate::gpu::context::Context;
use crate::gpu::descriptor::BufferSet;
use crate::gpu::error::GpuResult;
use crate::gpu::ring::UniformRing;

/// The descriptor type of every packed palette: the dynamic offset selects the frame slot.
const KIND: vk::DescriptorType = vk::DescriptorType::STORAGE_BUFFER_DYNAMIC;

/// Each entry a column-major mat4 (`mat4 bones[]`, std430: 64 bytes).
const ENCODING: Encoding = Encoding::Mat4;

pub struct PackedPalettes {
    /// The palettes of a frame slot back to back: alignment 1, no padding between them.
    layout: PaletteLayout,
    /// One slice per frame slot, holding `spec.instances` palettes; the ring aligns the slices.
    ring: UniformRing,
    sets: BufferSet,
}

impl PackedPalettes {
    /// The palettes `spec` asks for, readable by the shader `stages` at `spec.binding`.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        spec: &PaletteSpec,
        stages: vk::ShaderStageFlags,
    ) -> GpuResult<PackedPalettes> {
        let layout = PaletteLayout::of(spec, ENCODING, 1);
        let frame_bytes = layout.payload(spec.instances);
        let ring = UniformRing::new(
            ctx,
            &format!("{name} palettes"),
            frame_bytes,
            spec.frames,
            KIND,
        )?;
        // The descriptor covers a whole frame's palettes; the dynamic offset picks the frame.
        let sets = BufferSet::new(
            ctx,
            name,
            spec.binding,
            KIND,
            stages,
            ring.buffer().raw(),
            frame_bytes,
        )?;
        Ok(PackedPalettes { layout, ring, sets })
    }

    pub fn layout(&self) -> &PaletteLayout {
        &self.layout
    }

    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.sets.layout()
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.sets.set()
    }

    /// The dynamic offset that selects frame `frame`'s palettes.
    pub fn dynamic_offset(&self, frame: u32) -> u32 {
        self.ring.offset(self.layout.frame_slot(frame))
    }

    pub fn buffer(&self) -> &Buffer {
        self.ring.buffer()
    }

    /// Writes frame slot `frame`'s palettes: `palettes` holds 1 to `instances` palettes of
    /// `entries` matrices each, back to back, which is already their layout in the slice.
    pub fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = self.layout.count(palettes)?;
        let len = self.layout.payload(instances);
        let slot = self.layout.frame_slot(frame);
        let dst = self.ring.slice_mut(slot)?;
        self.layout
            .scatter(ENCODING, palettes, &mut dst[..len as usize]);
        self.ring.flush(slot, len)
    }

    /// Bytes the host writes for `instances` palettes (payload, no padding).
    pub fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.layout.payload(instances)
    }
}
