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
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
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
    set: vk::DescriptorSet,
    // The pool (which frees the set) drops before the layout the set was allocated with.
    _pool: DescriptorPool,
    set_layout: DescriptorSetLayout,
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
        let set_layout = DescriptorSetLayout::new(
            ctx,
            &format!("{name} set layout"),
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(spec.binding)
                .descriptor_type(KIND)
                .descriptor_count(1)
                .stage_flags(stages)],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let pool = DescriptorPool::new(
            ctx,
            &format!("{name} descriptors"),
            1,
            &[vk::DescriptorPoolSize {
                ty: KIND,
                descriptor_count: 1,
            }],
        )?;
        let set = pool.allocate(&format!("{name} set"), &set_layout)?;
        // The descriptor covers a whole frame's palettes; the dynamic offset picks the frame.
        descriptor::write_buffer(
            ctx,
            set,
            spec.binding,
            KIND,
            ring.buffer().raw(),
            0,
            frame_bytes,
        );
        Ok(PackedPalettes {
            layout,
            ring,
            set,
            _pool: pool,
            set_layout,
        })
    }

    pub fn layout(&self) -> &PaletteLayout {
        &self.layout
    }

    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout.raw()
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.set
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
