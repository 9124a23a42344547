//! The shared core of the dynamic-offset strategies (ubo-dynamic, ssbo-dynamic, ubo-mat3x4):
//! a persistently mapped ring with one slice per (frame slot, instance), one descriptor set
//! whose single dynamic descriptor covers one palette, and a dynamic offset per draw that
//! selects the slice.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::encoding::{Encoding, scatter};
use super::{PaletteSource, PaletteSpec, UploadStrategy, check_palette_len};
use crate::gpu::context::Context;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;

/// One implementation for the three strategies; each strategy's file says what it chooses
/// (descriptor type, entry encoding, shader).
pub(super) struct DynamicPalette {
    strategy: UploadStrategy,
    shader: &'static [u8],
    spec: PaletteSpec,
    encoding: Encoding,
    ring: UniformRing,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    layout: DescriptorSetLayout,
}

impl DynamicPalette {
    /// `kind` is `UNIFORM_BUFFER_DYNAMIC` or `STORAGE_BUFFER_DYNAMIC`; `shader` is the vertex
    /// shader that reads the palette in that form.
    pub(super) fn new(
        ctx: &Arc<Context>,
        strategy: UploadStrategy,
        spec: PaletteSpec,
        kind: vk::DescriptorType,
        encoding: Encoding,
        shader: &'static [u8],
    ) -> GpuResult<DynamicPalette> {
        let name = &format!("{} palette", strategy.name());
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
            strategy,
            shader,
            spec,
            encoding,
            ring,
            set,
            _pool: pool,
            layout,
        })
    }

    fn slot(&self, frame: u32, instance: u32) -> u32 {
        (frame % self.spec.frames) * self.spec.instances + instance
    }
}

impl PaletteSource for DynamicPalette {
    fn strategy(&self) -> UploadStrategy {
        self.strategy
    }

    fn vertex_shader(&self) -> &'static [u8] {
        self.shader
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.layout.raw()
    }

    /// Writes every instance's palette into its slice and flushes the frame's slices at once.
    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = check_palette_len(&self.spec, palettes)?;
        let first = self.slot(frame, 0);
        let stride = self.ring.stride() as usize;
        let entries = self.spec.entries as usize;
        let dst = self.ring.slices_mut(first, instances)?;
        scatter(self.encoding, palettes, entries, stride, dst);
        self.ring.flush_slices(first, instances)
    }

    fn bind_instance(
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

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        u64::from(instances) * u64::from(self.spec.entries) * self.encoding.entry_bytes() as u64
    }
}
