//! `ssbo-indexed`: every instance's palette back to back in one storage buffer range per frame
//! slot, bound once per frame (one dynamic offset); each draw pushes the index of its first bone
//! as a push constant (shaders/skin_ssbo_indexed.vert). One descriptor bind per frame instead of
//! one per draw, and no per-palette alignment padding.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::encoding::Encoding;
use super::{PaletteSource, PaletteSpec, UploadStrategy, check_palette_len};
use crate::gpu::context::Context;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::error::GpuResult;
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;
use crate::gpu::shaders;

const KIND: vk::DescriptorType = vk::DescriptorType::STORAGE_BUFFER_DYNAMIC;

pub struct SsboIndexed {
    spec: PaletteSpec,
    /// One slice per frame slot, holding `spec.instances` palettes.
    ring: UniformRing,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    layout: DescriptorSetLayout,
}

impl SsboIndexed {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<SsboIndexed> {
        let frame_bytes = u64::from(spec.instances) * u64::from(spec.entries) * 64;
        let ring = UniformRing::new(ctx, "ssbo-indexed palettes", frame_bytes, spec.frames, KIND)?;
        let layout = DescriptorSetLayout::new(
            ctx,
            "ssbo-indexed set layout",
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(spec.binding)
                .descriptor_type(KIND)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX)],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let pool = DescriptorPool::new(
            ctx,
            "ssbo-indexed descriptors",
            1,
            &[vk::DescriptorPoolSize {
                ty: KIND,
                descriptor_count: 1,
            }],
        )?;
        let set = pool.allocate("ssbo-indexed set", &layout)?;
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
        Ok(SsboIndexed {
            spec,
            ring,
            set,
            _pool: pool,
            layout,
        })
    }
}

impl PaletteSource for SsboIndexed {
    fn strategy(&self) -> UploadStrategy {
        UploadStrategy::SsboIndexed
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.layout.raw()
    }

    fn vertex_shader(&self) -> &'static [u8] {
        shaders::SKIN_SSBO_INDEXED_VERT
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = check_palette_len(&self.spec, palettes)?;
        let len = u64::from(instances) * u64::from(self.spec.entries) * 64;
        let slot = frame % self.spec.frames;
        let dst = self.ring.slice_mut(slot)?;
        Encoding::Mat4.encode(palettes, &mut dst[..len as usize]);
        self.ring.flush(slot, len)
    }

    fn bind_frame(&self, rec: &Recorder<'_>, layout: &PipelineLayout, frame: u32) {
        let offset = self.ring.offset(frame % self.spec.frames);
        rec.bind_descriptor_sets(layout, self.spec.set, &[self.set], &[offset]);
    }

    fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        _frame: u32,
        instance: u32,
    ) -> GpuResult<()> {
        let bone_base = instance * self.spec.entries;
        rec.push_constants(
            layout,
            self.spec.push_stages,
            self.spec.push_offset,
            &bone_base.to_ne_bytes(),
        );
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        u64::from(instances) * u64::from(self.spec.entries) * 64
    }
}
