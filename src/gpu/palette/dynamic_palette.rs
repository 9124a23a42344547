//! The shared core of the dynamic-offset strategies (ubo-dynamic, ssbo-dynamic, ubo-mat3x4):
//! a persistently mapped ring with one slice per (frame slot, instance), one descriptor set
//! whose single dynamic descriptor covers one palette, and a dynamic offset per draw that
//! selects the slice.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::encoding::{Encoding, scatter};
use super::{PaletteSpec, check_palette_len};
use crate::gpu::context::Context;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;

pub(super) struct DynamicPalette {
    spec: PaletteSpec,
    encoding: Encoding,
    ring: UniformRing,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    layout: DescriptorSetLayout,
}

impl DynamicPalette {
    /// `kind` is `UNIFORM_BUFFER_DYNAMIC` or `STORAGE_BUFFER_DYNAMIC`.
    pub(super) fn new(
        ctx: &Arc<Context>,
        name: &str,
        spec: PaletteSpec,
        kind: vk::DescriptorType,
        encoding: Encoding,
    ) -> GpuResult<DynamicPalette> {
        let palette_bytes = u64::from(spec.entries) * encoding.entry_bytes() as u64;
        if kind == vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC && spec.entries > spec.max_entries {
            return Err(GpuError::Unsupported(format!(
                "{name}: {} entries, but the shader's uniform block holds {}",
                spec.entries, spec.max_entries
            )));
        }
        // UniformRing checks the slice against the device's range limit and aligns each slice
        // to the device's offset alignment.
        let ring = UniformRing::new(
            ctx,
            &format!("{name} ring"),
            palette_bytes,
            spec.frames * spec.instances,
            kind,
        )?;
        let layout = DescriptorSetLayout::new(
            ctx,
            &format!("{name} set layout"),
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(spec.binding)
                .descriptor_type(kind)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX)],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let pool = DescriptorPool::new(
            ctx,
            &format!("{name} descriptors"),
            1,
            &[vk::DescriptorPoolSize {
                ty: kind,
                descriptor_count: 1,
            }],
        )?;
        let set = pool.allocate(&format!("{name} set"), &layout)?;
        // The descriptor covers one palette; the dynamic offset chooses which.
        descriptor::write_buffer(
            ctx,
            set,
            spec.binding,
            kind,
            ring.buffer().raw(),
            0,
            palette_bytes,
        );
        Ok(DynamicPalette {
            spec,
            encoding,
            ring,
            set,
            _pool: pool,
            layout,
        })
    }

    pub(super) fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.layout.raw()
    }

    fn slot(&self, frame: u32, instance: u32) -> u32 {
        (frame % self.spec.frames) * self.spec.instances + instance
    }

    /// Writes every instance's palette into its slice and flushes the frame's slices at once.
    pub(super) fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = check_palette_len(&self.spec, palettes)?;
        let first = self.slot(frame, 0);
        let stride = self.ring.stride() as usize;
        let entries = self.spec.entries as usize;
        let dst = self.ring.slices_mut(first, instances)?;
        scatter(self.encoding, palettes, entries, stride, dst);
        self.ring.flush_slices(first, instances)
    }

    pub(super) fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        frame: u32,
        instance: u32,
    ) -> GpuResult<()> {
        let offset = self.ring.offset(self.slot(frame, instance));
        rec.bind_descriptor_sets(layout, self.spec.set, &[self.set], &[offset]);
        Ok(())
    }

    pub(super) fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    pub(super) fn bytes_per_frame(&self, instances: u32) -> u64 {
        u64::from(instances) * u64::from(self.spec.entries) * self.encoding.entry_bytes() as u64
    }
}
