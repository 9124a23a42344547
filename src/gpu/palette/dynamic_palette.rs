//! The dynamic-offset palettes (`ubo-dynamic`, `ssbo-dynamic`, `ubo-mat3x4` and the dual
//! quaternions of `--skinning dqs`): a persistently mapped ring with one slice per (frame slot,
//! instance), one descriptor set whose single dynamic descriptor covers one palette, and a
//! dynamic offset per draw that selects the slice. The host writes where the shader reads; no
//! copy. The four differ only in their row of the properties table: the descriptor type
//! (uniform or storage buffer), the entry encoding and the shader.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::layout::{PaletteLayout, offset_alignment};
use super::{FrameBinding, Palette, PaletteSource, PaletteSpec, one_palette_set};
use crate::gpu::context::Context;
use crate::gpu::descriptor::BufferSet;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::ring::UniformRing;

pub(super) struct DynamicPalette {
    palette: Palette,
    spec: PaletteSpec,
    layout: PaletteLayout,
    ring: UniformRing,
    sets: BufferSet,
}

impl DynamicPalette {
    pub(super) fn new(
        ctx: &Arc<Context>,
        palette: Palette,
        spec: PaletteSpec,
    ) -> GpuResult<DynamicPalette> {
        let props = palette.properties();
        let kind = props.descriptor;
        let name = &format!("{} palette", props.name);
        if kind == vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC && spec.entries > spec.max_entries {
            return Err(GpuError::Unsupported(format!(
                "{name}: {} entries, but the shader's uniform block holds {}",
                spec.entries, spec.max_entries
            )));
        }
        let layout = PaletteLayout::of(&spec, props.encoding, offset_alignment(ctx.limits(), kind));
        // UniformRing checks the slice against the device's range limit and aligns each slice
        // to the same offset alignment, so its slices are the layout's slots.
        let ring = UniformRing::new(
            ctx,
            &format!("{name} ring"),
            layout.palette_bytes(),
            layout.slots(),
            kind,
        )?;
        debug_assert_eq!(ring.stride(), layout.stride());
        // The descriptor covers one palette; the dynamic offset chooses which.
        let sets = one_palette_set(ctx, name, &spec, kind, ring.buffer().raw(), &layout)?;
        Ok(DynamicPalette {
            palette,
            spec,
            layout,
            ring,
            sets,
        })
    }
}

impl PaletteSource for DynamicPalette {
    fn palette(&self) -> Palette {
        self.palette
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.sets.layout()
    }

    /// Writes every instance's palette into its slice and flushes the frame's slices at once.
    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let encoding = self.palette.properties().encoding;
        self.layout
            .write_ring(&mut self.ring, frame, encoding, palettes)?;
        Ok(())
    }

    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()> {
        let offset = self.ring.offset(self.layout.slot(at.frame, instance));
        at.rec
            .bind_descriptor_sets(at.layout, self.spec.set, &[self.sets.set()], &[offset]);
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.layout.payload(instances)
    }
}
