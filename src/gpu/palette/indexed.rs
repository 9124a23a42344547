//! The strategies that read every instance's palette from one storage range per frame slot
//! (`PackedPalettes`), bound once per frame (one dynamic offset), without per-palette padding.
//! They differ only in how a draw finds its instance's palette:
//! - `ssbo-indexed`: one draw per instance, each pushing the index of its first bone
//!   (shaders/skin_ssbo_indexed.vert): one descriptor bind per frame instead of one per draw;
//! - `instanced`: one `vkCmdDrawIndexed` with `instanceCount = N` for all of them, the palette
//!   length pushed once per frame; the vertex shader reads bone `k` of instance `i` at
//!   `bones[gl_InstanceIndex * bones_per_instance + k]` (shaders/skin_instanced.vert). Each
//!   instance's phase and grid place are in its palette, so nothing else is per instance: one
//!   bind, one push and one draw per frame, however many instances (docs/profiling.md).

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::packed::PackedPalettes;
use super::{FrameBinding, Palette, PaletteSource, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::error::GpuResult;

pub struct IndexedPalette {
    /// `ssbo-indexed` or `instanced`.
    strategy: UploadStrategy,
    spec: PaletteSpec,
    palettes: PackedPalettes,
}

impl IndexedPalette {
    pub fn new(
        ctx: &Arc<Context>,
        strategy: UploadStrategy,
        spec: PaletteSpec,
    ) -> GpuResult<IndexedPalette> {
        let palettes =
            PackedPalettes::new(ctx, strategy.name(), &spec, vk::ShaderStageFlags::VERTEX)?;
        Ok(IndexedPalette {
            strategy,
            spec,
            palettes,
        })
    }

    fn push(&self, at: FrameBinding<'_>, value: u32) {
        at.rec.push_constants(
            at.layout,
            self.spec.push_stages,
            self.spec.push_offset,
            &value.to_ne_bytes(),
        );
    }
}

impl PaletteSource for IndexedPalette {
    fn palette(&self) -> Palette {
        Palette::Matrices(self.strategy)
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.palettes.set_layout()
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        self.palettes.write(frame, palettes)
    }

    fn bind_frame(&self, at: FrameBinding<'_>) {
        let offset = self.palettes.dynamic_offset(at.frame);
        at.rec
            .bind_descriptor_sets(at.layout, self.spec.set, &[self.palettes.set()], &[offset]);
        if self.draws_every_instance_at_once() {
            self.push(at, self.palettes.layout().entries());
        }
    }

    fn draws_every_instance_at_once(&self) -> bool {
        self.strategy == UploadStrategy::Instanced
    }

    /// `ssbo-indexed` pushes the instance's first bone; `instanced` needs nothing per draw (its
    /// one draw's `gl_InstanceIndex` picks each palette).
    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()> {
        if !self.draws_every_instance_at_once() {
            self.push(at, instance * self.palettes.layout().entries());
        }
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.palettes.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.palettes.bytes_per_frame(instances)
    }
}
